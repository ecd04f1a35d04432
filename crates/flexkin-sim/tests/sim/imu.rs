//! The recorded platform IMU reads what a gyroscope and an accelerometer fixed to the platform
//! centre read, in the platform's frame, on both backends.
//!
//! Physics (independent of the recorder's formulas; rotation matrices by Rodrigues here):
//!
//! - **Gyroscope.** A body turning at the body-frame angular velocity `ω_b` has `Ṙ = R [ω_b]×`.
//!   Integrating the recorded `imu_gyro_*` from the recorded first attitude must give back the
//!   recorded attitude `platform_rot_*` along the whole run. Read in the wrong frame (world for
//!   body) the integral drifts off by about `|ρ| |ω|`, i.e. percent of the tilt for the paper
//!   run's 0.1 rad tilts; a rotation-vector rate taken for the angular velocity likewise.
//! - **Rotation-vector rate.** The recorded `platform_rot_*_rate` must be the derivative of
//!   `platform_rot_*` (the reduced backend writes it from its angular velocity, `J_l⁻¹ ω`).
//! - **Accelerometer.** The specific force is `f = Rᵀ (a − g)`: over a run, the world-frame
//!   mean of `R f` is `(v(T) − v(0))/T − g`, i.e. `+9.81 ẑ` (the platform's support pushes up)
//!   plus the mean acceleration — with gravity; the mean acceleration alone without.

use flexkin_sim::{Config, DeltaBackend, DeltaConfig, Record, simulate};

/// Two steps per sample, as in `recorded_rates.rs`.
const RATE: f64 = 2500.0;

type V = [f64; 3];
type M = [[f64; 3]; 3];

fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn mul(a: &M, b: &M) -> M {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

fn apply(a: &M, v: V) -> V {
    [0, 1, 2].map(|i| (0..3).map(|k| a[i][k] * v[k]).sum())
}

/// `exp([v]×)` by Rodrigues.
fn exp(v: V) -> M {
    let t = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let mut r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    if t < 1e-300 {
        return r;
    }
    let k = v.map(|x| x / t);
    let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
    let kx2 = mul(&kx, &kx);
    let (s, c) = t.sin_cos();
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] += s * kx[i][j] + (1.0 - c) * kx2[i][j];
        }
    }
    r
}

fn col3(r: &Record, prefix: &str, suffix: &str) -> [Vec<f64>; 3] {
    ["x", "y", "z"].map(|a| r.get(&format!("{prefix}{a}{suffix}")).unwrap().to_vec())
}

fn run(backend: DeltaBackend, gravity: bool) -> Record {
    simulate(&Config::Delta(DeltaConfig {
        duration: 0.6,
        sample_rate: RATE,
        backend,
        gravity,
        ..Default::default()
    }))
    .unwrap()
}

#[test]
fn integrated_gyro_gives_back_the_recorded_attitude() {
    for backend in [DeltaBackend::Rapier, DeltaBackend::Reduced] {
        let r = run(backend, true);
        let rho = col3(&r, "platform_rot_", "");
        let w = col3(&r, "imu_gyro_", "");
        let n = rho[0].len();
        let h = 1.0 / RATE;
        let at = |c: &[Vec<f64>; 3], k: usize| [c[0][k], c[1][k], c[2][k]];
        // R_{k+1} = R_k exp(h ω̄ + h²/12 ω_k × ω_{k+1}): fourth order for a smooth ω.
        let mut rk = exp(at(&rho, 0));
        let (mut worst, mut peak) = (0.0f64, 0.0f64);
        for k in 0..n - 1 {
            let (a, b) = (at(&w, k), at(&w, k + 1));
            let c = cross(a, b);
            let inc = [0, 1, 2].map(|i| h * 0.5 * (a[i] + b[i]) + h * h / 12.0 * c[i]);
            rk = mul(&rk, &exp(inc));
            // Attitude error: the angle of R_true R_kᵀ, to first order the skew part.
            let rt = exp(at(&rho, k + 1));
            let mut e = [[0.0; 3]; 3];
            for i in 0..3 {
                for j in 0..3 {
                    e[i][j] = (0..3).map(|m| rt[i][m] * rk[j][m]).sum();
                }
            }
            let err = 0.5
                * ((e[2][1] - e[1][2]).powi(2)
                    + (e[0][2] - e[2][0]).powi(2)
                    + (e[1][0] - e[0][1]).powi(2))
                .sqrt();
            worst = worst.max(err);
            peak = peak.max(at(&rho, k + 1).iter().map(|x| x * x).sum::<f64>().sqrt());
        }
        eprintln!(
            "{backend:?}: integrated gyro off the recorded attitude by {worst:.2e} rad (peak tilt {peak:.3e} rad)"
        );
        assert!(peak > 1e-3, "{backend:?}: the run must tilt the platform");
        assert!(
            worst < 2e-3 * peak,
            "{backend:?}: integrated gyro off by {worst:.2e} rad, {:.2} % of the peak tilt",
            100.0 * worst / peak
        );
    }
}

#[test]
fn recorded_rotation_vector_rate_is_its_derivative() {
    for backend in [DeltaBackend::Rapier, DeltaBackend::Reduced] {
        let r = run(backend, true);
        let rho = col3(&r, "platform_rot_", "");
        let rate = col3(&r, "platform_rot_", "_rate");
        let h = 1.0 / RATE;
        let (mut worst, mut peak) = (0.0f64, 0.0f64);
        for a in 0..3 {
            let x = &rho[a];
            for k in 2..x.len() - 2 {
                let d = (-x[k + 2] + 8.0 * x[k + 1] - 8.0 * x[k - 1] + x[k - 2]) / (12.0 * h);
                worst = worst.max((d - rate[a][k]).abs());
                peak = peak.max(rate[a][k].abs());
            }
        }
        eprintln!(
            "{backend:?}: rotation-vector rate off its difference by {worst:.2e} of peak {peak:.2e} rad/s"
        );
        assert!(
            worst < 1e-2 * peak,
            "{backend:?}: {:.2} % of the peak rate",
            100.0 * worst / peak
        );
    }
}

#[test]
fn accelerometer_mean_is_the_mean_acceleration_minus_gravity() {
    for backend in [DeltaBackend::Rapier, DeltaBackend::Reduced] {
        for gravity in [true, false] {
            let r = run(backend, gravity);
            let rho = col3(&r, "platform_rot_", "");
            let f = col3(&r, "imu_accel_", "");
            let v = col3(&r, "tcp_", "_rate");
            let t = r.get("t").unwrap();
            let n = t.len();
            // Trapezoidal mean of R f over the run.
            let mut mean = [0.0; 3];
            for k in 0..n - 1 {
                for (j, wgt) in [(k, 0.5), (k + 1, 0.5)] {
                    let rf = apply(
                        &exp([rho[0][j], rho[1][j], rho[2][j]]),
                        [f[0][j], f[1][j], f[2][j]],
                    );
                    for i in 0..3 {
                        mean[i] += wgt * rf[i] * (t[k + 1] - t[k]);
                    }
                }
            }
            let span = t[n - 1] - t[0];
            let g = if gravity { 9.81 } else { 0.0 };
            let expect = [0, 1, 2].map(|i| (v[i][n - 1] - v[i][0]) / span + [0.0, 0.0, g][i]);
            let err = (0..3)
                .map(|i| (mean[i] / span - expect[i]).abs())
                .fold(0.0f64, f64::max);
            eprintln!(
                "{backend:?}, gravity {gravity}: mean R f {:?}, expected {expect:?}",
                mean.map(|m| m / span)
            );
            // The trapezoid's error over 1500 samples of a ~100 m/s² signal: well under 0.01.
            assert!(
                err < 1e-2,
                "{backend:?}, gravity {gravity}: off by {err:.3e} m/s²"
            );
        }
    }
}
