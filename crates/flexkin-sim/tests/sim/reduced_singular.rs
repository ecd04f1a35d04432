//! The reduced backend at the edge of its coordinates: a constraint singularity of the loop.
//!
//! Physics: the reduced model takes the links' modal coordinates as its only coordinates and
//! solves the loop closure for everything else (passive joints, platform pose). That is possible
//! while the closure Jacobian `A` (loop equations against those unknowns) is regular. The
//! single-beam lower links with a universal joint at each end hold the platform's orientation
//! only through the links' bending; under the sweep's hardest excitation (A = 0.5 rad at
//! f = 6 Hz, the motors at 6, 4.5, 7.2 Hz, ≈ 1000 rad/s² peak) the links bend so far that the
//! three legs' constraints on the platform's rotation become dependent: `A` loses rank, the
//! platform's orientation is no longer fixed by the shapes, and the platform turns over. The
//! rapier reference — an independent method with every body's coordinates — shows it: its
//! platform tilts through 0.3 rad and then past 1 rad within ≈ 20 ms. The reduced model must
//! follow rapier up to there and then stop with a typed error saying so, at the same instant,
//! independent of its time step — not run on, and not claim an "unreachable initial pose".
//!
//! A guard: the same frequency at A = 0.3 rad stays clear of the singularity (rapier's tilt
//! ≤ 0.1 rad) and must run through, agreeing with rapier.

use flexkin_sim::{Config, DeltaBackend, DeltaConfig, MotorProfile, Record, SimError, simulate};

/// The sweep study's run `(A, f)` (`flexkin-cli` `plan::sweep_motors`, ratios 1, 0.75, 1.2) on
/// `backend`, reduced step 5e-4 s as `reproduce` uses it.
fn sweep(a: f64, f: f64, backend: DeltaBackend, duration: f64) -> DeltaConfig {
    DeltaConfig {
        motors: [1.0, 0.75, 1.2].map(|r| MotorProfile::Sine {
            offset: 0.0,
            amplitude: a,
            frequency_hz: f * r,
            phase: 0.0,
        }),
        duration,
        backend,
        reduced_dt: 5e-4,
        ..Default::default()
    }
}

fn run(cfg: &DeltaConfig) -> Result<Record, SimError> {
    simulate(&Config::Delta(cfg.clone()))
}

/// First recorded time at which `col` reaches `level`, s.
fn first_at(rec: &Record, col: &str, level: f64) -> Option<f64> {
    let t = rec.get("t").unwrap();
    rec.get(col)
        .unwrap()
        .iter()
        .position(|v| v.abs() >= level)
        .map(|k| t[k])
}

/// rms of `a − b` in `col` over the common samples, and the rms of `b`.
fn rms_diff(a: &Record, b: &Record, col: &str) -> (f64, f64) {
    let (x, y) = (a.get(col).unwrap(), b.get(col).unwrap());
    let n = x.len().min(y.len());
    let d = (0..n).map(|k| (x[k] - y[k]).powi(2)).sum::<f64>() / n as f64;
    let s = (0..n).map(|k| y[k].powi(2)).sum::<f64>() / n as f64;
    (d.sqrt(), s.sqrt())
}

#[test]
fn reduced_stops_at_the_loop_singularity_where_rapier_turns_the_platform_over() {
    let rapier = run(&sweep(0.5, 6.0, DeltaBackend::Rapier, 0.22)).unwrap();
    let onset = first_at(&rapier, "platform_rot_angle", 0.3).expect("rapier's platform tilts");
    let over = first_at(&rapier, "platform_rot_angle", 1.0).expect("rapier's platform turns over");
    eprintln!("rapier: platform tilt 0.3 rad at {onset} s, 1 rad at {over} s");
    assert!(
        over - onset < 0.03,
        "a slow tilt, not a singularity: {onset} → {over} s"
    );

    for dt in [5e-4, 1e-4] {
        let cfg = DeltaConfig {
            reduced_dt: dt,
            ..sweep(0.5, 6.0, DeltaBackend::Reduced, 0.22)
        };
        match run(&cfg) {
            Err(SimError::Singular { t, what }) => {
                eprintln!("reduced, dt {dt} s: stopped at {t} s: {what}");
                assert!(
                    (onset - 0.01..=over).contains(&t),
                    "dt {dt} s: stopped at {t} s, rapier tilts over between {onset} and {over} s"
                );
                assert!(what.contains("conditioning"), "{what}");
            }
            other => panic!(
                "dt {dt} s: expected the singularity reported, got {:?}",
                other.map(|r| r.len())
            ),
        }
    }

    // Up to shortly before the singularity the reduced model follows rapier.
    let before = run(&sweep(0.5, 6.0, DeltaBackend::Reduced, 0.16)).unwrap();
    for col in [
        "l1_tip_deflection",
        "l2_tip_deflection",
        "l3_tip_deflection",
        "platform_rot_angle",
    ] {
        let (d, s) = rms_diff(&before, &rapier, col);
        eprintln!(
            "0–0.16 s, {col}: rms difference {:.2} % of rms {s:.3e}",
            100.0 * d / s
        );
        assert!(d < 0.1 * s, "{col}: rms difference {d:e} against rms {s:e}");
    }
}

#[test]
fn reduced_runs_through_the_same_frequency_clear_of_the_singularity() {
    let (a, f, duration) = (0.3, 6.0, 0.5);
    let rapier = run(&sweep(a, f, DeltaBackend::Rapier, duration)).unwrap();
    let reduced = run(&sweep(a, f, DeltaBackend::Reduced, duration)).unwrap();
    for (name, rec) in [("rapier", &rapier), ("reduced", &reduced)] {
        let tilt = rec
            .get("platform_rot_angle")
            .unwrap()
            .iter()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        eprintln!("{name}: max platform tilt {tilt:.4} rad");
        assert!(tilt < 0.1, "{name}: tilt {tilt} rad");
    }
    for i in 1..=3 {
        let col = format!("l{i}_tip_deflection");
        let (d, s) = rms_diff(&reduced, &rapier, &col);
        eprintln!(
            "{col}: rms difference {:.2} % of rms {s:.3e} m",
            100.0 * d / s
        );
        assert!(s > 1e-3, "{col}: no signal");
        assert!(d < 0.1 * s, "{col}: {d:e} against rms {s:e}");
    }
}
