//! The recorded rates and accelerations are the time derivatives of the recorded positions at
//! the same instant, on both backends.
//!
//! Physics: a recorded `x_rate` must be `dx/dt` at the sample's time `t`, not at `t − dt/2`.
//! Rapier integrates by symplectic Euler (`v_{k+1} = v_k + a h`, `x_{k+1} = x_k + v_{k+1} h`), so
//! the velocity it holds after a step is the mean over that step: read at `t_k` as if it were
//! `v(t_k)` it lags by half a step, an error `a·dt/2` — on the paper run ≈ 0.05 m/s of a 1.8 m/s
//! tip-deflection rate (3 %), of first order in `dt`. Two independent truths:
//!
//! - the motors are prescribed, `q = A sin ωt`: the recorded rate and acceleration must be
//!   `Aω cos ωt`, `−Aω² sin ωt` at the sample time to the stencils' truncation,
//!   `(ω dt)⁴/30 ≈ 1e-12` relative for the rate (measured ≤ 1.4e-11; 1.9e-3 before) and
//!   `(ω dt)⁴/90` for the acceleration, amplified by the round-off of a second difference over
//!   one step (measured ≤ 4.7e-10; 3.8e-3 before);
//! - every link's tip deflection `δ` recorded at 2.5 kHz (two steps per sample), differenced
//!   with the fourth-order central stencil (truncation `(ω h)⁴/30`: 0.1 % at the second
//!   pinned-pinned mode, `h = 0.4 ms`), must equal its recorded rate, and the rate's difference
//!   its acceleration.

use flexkin_sim::{Config, DeltaBackend, DeltaConfig, MotorProfile, simulate};

/// Recording rate, Hz: two rapier steps per sample, so a central difference of the recorded
/// positions spans four steps and is not the recorder's own one-step difference.
const RATE: f64 = 2500.0;

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn run(backend: DeltaBackend) -> (DeltaConfig, flexkin_sim::Record) {
    let c = DeltaConfig {
        duration: 0.6,
        sample_rate: RATE,
        backend,
        ..Default::default()
    };
    let r = simulate(&Config::Delta(c.clone())).unwrap();
    (c, r)
}

#[test]
fn prescribed_motor_rates_are_the_derivatives_at_the_sample_time() {
    for backend in [DeltaBackend::Rapier, DeltaBackend::Reduced] {
        let (c, r) = run(backend);
        let t = r.get("t").unwrap();
        for (i, m) in c.motors.iter().enumerate() {
            let MotorProfile::Sine {
                amplitude: a,
                frequency_hz: f,
                phase,
                ..
            } = *m
            else {
                unreachable!("the paper's motors are sines")
            };
            let w = std::f64::consts::TAU * f;
            let rate = r.get(&format!("l{}_motor_angle_rate", i + 1)).unwrap();
            let acc = r.get(&format!("l{}_motor_angle_acc", i + 1)).unwrap();
            let (mut er, mut ea) = (0.0f64, 0.0f64);
            // From the third sample: the first two use one-sided stencils.
            for k in 2..t.len() {
                let ph = w * t[k] + phase;
                er = er.max((rate[k] - a * w * ph.cos()).abs() / (a * w));
                ea = ea.max((acc[k] + a * w * w * ph.sin()).abs() / (a * w * w));
            }
            eprintln!(
                "{backend:?} motor {}: rate {er:.2e}, acceleration {ea:.2e}",
                i + 1
            );
            assert!(
                er < 1e-8 && ea < 1e-8,
                "{backend:?} motor {}: rate error {er:.2e}, acceleration error {ea:.2e} of the amplitude",
                i + 1
            );
        }
    }
}

#[test]
fn link_rates_are_the_derivatives_of_the_recorded_deflections() {
    for backend in [DeltaBackend::Rapier, DeltaBackend::Reduced] {
        let (_, r) = run(backend);
        let h = 1.0 / RATE;
        for i in 1..=3 {
            let x = r.get(&format!("l{i}_tip_deflection")).unwrap();
            let v = r.get(&format!("l{i}_tip_deflection_rate")).unwrap();
            let a = r.get(&format!("l{i}_tip_deflection_acc")).unwrap();
            let (mut ev, mut ea) = (0.0f64, 0.0f64);
            // Fourth-order central difference: truncation (ω h)⁴/30, 0.1 % at mode 2's 1.1e3 rad/s.
            let d = |y: &[f64], k: usize| {
                (-y[k + 2] + 8.0 * y[k + 1] - 8.0 * y[k - 1] + y[k - 2]) / (12.0 * h)
            };
            for k in 2..x.len() - 2 {
                ev = ev.max((d(x, k) - v[k]).abs());
                ea = ea.max((d(v, k) - a[k]).abs());
            }
            let (ev, ea) = (ev / max_abs(v), ea / max_abs(a));
            eprintln!("{backend:?} link {i}: |dδ/dt − δ̇| {ev:.2e}, |dδ̇/dt − δ̈| {ea:.2e} of max");
            assert!(
                ev < 1e-2 && ea < 6e-2,
                "{backend:?} link {i}: rate off the deflection's derivative by {:.2} %, \
                 acceleration off the rate's by {:.2} % of their max",
                100.0 * ev,
                100.0 * ea
            );
        }
    }
}

#[test]
#[ignore = "a measurement, not a check: the reference's substep convergence (crates/flexkin-sim/README.md)"]
fn measure_step_convergence() {
    let dur: f64 = std::env::var("DUR")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2.0);
    let run = |dt: f64, substeps: usize| {
        let c = DeltaConfig {
            duration: dur,
            sample_rate: 1000.0,
            dt,
            substeps,
            ..Default::default()
        };
        simulate(&Config::Delta(c)).unwrap()
    };
    // The same outer step, so the recorded rates use the same stencils: only the substep h
    // changes (rapier's time-step error is set by h, its numerical damping ζ ≈ ω h / 2).
    let fine = run(2e-4, 64);
    for (dt, ss) in [(2e-4, 8), (2e-4, 16), (2e-4, 32)] {
        let r = run(dt, ss);
        for q in ["", "_rate", "_acc"] {
            let mut worst = 0.0f64;
            for i in 1..=3 {
                let col = format!("l{i}_tip_deflection{q}");
                let (a, b) = (r.get(&col).unwrap(), fine.get(&col).unwrap());
                let e = a
                    .iter()
                    .zip(b)
                    .map(|(p, q)| (p - q).abs())
                    .fold(0.0f64, f64::max);
                worst = worst.max(e / max_abs(b));
            }
            eprintln!(
                "dt {dt:e} substeps {ss}: tip_deflection{q} worst link {:.2} %",
                100.0 * worst
            );
        }
    }
}
