//! The reduced-order Delta (`backend = "reduced"`), a second method for the same discrete
//! physics as the rapier reference: the chain's spring angles restricted to a polynomial Ritz
//! space, the loop closed exactly, Lagrange's equations in the modal coordinates, RK4.
//!
//! Independent truths: energy conservation (no damping, motors still, gravity on: nothing does
//! work, so kinetic + elastic + gravitational energy is constant); the static solution, which the
//! polynomial space of degree 2 holds exactly (tip moment, tip force, uniform load), so it must
//! equal the reference's at rest; convergence with the number of modes; and agreement with the
//! rapier reference in dynamics once rapier's own time-step error is made small (substeps 32).

use flexkin_sim::{Config, DeltaBackend, DeltaConfig, MotorProfile, Record, simulate};

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

fn rms_diff(a: &Record, b: &Record, col: &str) -> (f64, f64) {
    let (x, y) = (a.get(col).unwrap(), b.get(col).unwrap());
    let d: Vec<f64> = x.iter().zip(y).map(|(p, q)| p - q).collect();
    (rms(&d), rms(y))
}

fn still(gravity: bool, damping_ratio: f64, duration: f64) -> DeltaConfig {
    DeltaConfig {
        motors: [0.3, -0.2, 0.1].map(|angle| MotorProfile::Constant { angle }),
        consistent_initial_velocity: false,
        gravity,
        damping_ratio,
        duration,
        ..Default::default()
    }
}

fn reduced(cfg: &DeltaConfig, modes: usize) -> Record {
    simulate(&Config::Delta(DeltaConfig {
        backend: DeltaBackend::Reduced,
        reduced_modes: modes,
        ..cfg.clone()
    }))
    .unwrap()
}

#[test]
fn reduced_conserves_energy_without_damping() {
    // Gravity switched on at t = 0 on straight links: the links ring about their sag.
    let r = reduced(&still(true, 0.0, 0.05), 3);
    let e = r.get("energy").unwrap();
    let ke = r.get("energy_kinetic").unwrap();
    let ke_max = ke.iter().cloned().fold(0.0, f64::max);
    let drift = e.iter().map(|v| (v - e[0]).abs()).fold(0.0, f64::max);
    eprintln!("max kinetic {ke_max:e} J, energy drift {drift:e} J");
    assert!(ke_max > 1e-7, "the links did not move ({ke_max:e} J)");
    assert!(
        drift < 1e-4 * ke_max,
        "energy drifts by {drift:e} J against a swing of {ke_max:e} J"
    );
}

#[test]
fn reduced_statics_equal_the_reference_at_rest() {
    let cfg = still(true, 0.1, 0.3);
    let a = simulate(&Config::Delta(cfg.clone())).unwrap();
    let b = reduced(&cfg, 3);
    let k = a.len() - 1;
    for col in [
        "l1_tip_deflection",
        "l2_tip_deflection",
        "l3_tip_deflection",
    ] {
        let (x, y) = (a.get(col).unwrap()[k], b.get(col).unwrap()[k]);
        eprintln!("{col}: reference {x:e} m, reduced {y:e} m");
        assert!(x.abs() > 1e-4);
        assert!((x - y).abs() < 1e-4 * x.abs(), "{col}: {x:e} vs {y:e}");
    }
    let (x, y) = (
        a.get("platform_rot_angle").unwrap()[k],
        b.get("platform_rot_angle").unwrap()[k],
    );
    eprintln!("tilt: reference {x:e} rad, reduced {y:e} rad");
    assert!((x - y).abs() < 5e-3 * x.abs(), "tilt {x:e} vs {y:e}");
    for c in ["tcp_x", "tcp_y", "tcp_z"] {
        let (x, y) = (a.get(c).unwrap()[k], b.get(c).unwrap()[k]);
        assert!((x - y).abs() < 1e-7, "{c}: {x} vs {y}");
    }
}

#[test]
fn reduced_converges_with_modes_and_follows_the_time_converged_reference() {
    let cfg = DeltaConfig {
        duration: 0.3,
        ..Default::default()
    };
    let reference = simulate(&Config::Delta(DeltaConfig {
        substeps: 32,
        ..cfg.clone()
    }))
    .unwrap();
    let r2 = reduced(&cfg, 2);
    let r3 = reduced(&cfg, 3);
    let r4 = reduced(&cfg, 4);
    for i in 1..=3 {
        let col = format!("l{i}_tip_deflection");
        let (d2, s) = rms_diff(&r2, &r4, &col);
        let (d3, _) = rms_diff(&r3, &r4, &col);
        let (dr, sr) = rms_diff(&r3, &reference, &col);
        eprintln!(
            "{col}: 2 vs 4 modes {:.3} %, 3 vs 4 modes {:.3} %, 3 modes vs rapier (substeps 32) {:.3} %",
            100.0 * d2 / s,
            100.0 * d3 / s,
            100.0 * dr / sr
        );
        assert!(
            d3 < 0.2 * d2,
            "{col}: no convergence with the modes ({d2:e}, {d3:e})"
        );
        assert!(
            d3 < 0.005 * s,
            "{col}: 3 modes {d3:e} off 4 against rms {s:e}"
        );
        assert!(
            dr < 0.015 * sr,
            "{col}: {dr:e} off the reference against rms {sr:e}"
        );
    }
    for c in ["tcp_x", "tcp_y", "tcp_z"] {
        let (x, y) = (r3.get(c).unwrap(), reference.get(c).unwrap());
        let worst = x
            .iter()
            .zip(y)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        eprintln!("{c}: max difference {worst:e} m");
        assert!(worst < 5e-6, "{c}: {worst:e} m");
    }
}

#[test]
fn reduced_settings_out_of_range_are_refused_naming_the_field() {
    let field = |cfg: DeltaConfig| match Config::Delta(cfg).validate() {
        Err(flexkin_sim::SimError::InvalidConfig { field, .. }) => field,
        other => panic!("expected an invalid-config error, got {other:?}"),
    };
    let base = DeltaConfig {
        backend: DeltaBackend::Reduced,
        ..Default::default()
    };
    assert_eq!(
        field(DeltaConfig {
            reduced_modes: 0,
            ..base.clone()
        }),
        "reduced_modes"
    );
    assert_eq!(
        field(DeltaConfig {
            reduced_modes: 13,
            ..base.clone()
        }),
        "reduced_modes"
    );
    // 5 s at 1e-9 s would be 5e9 RK4 steps: refused before it runs.
    assert_eq!(
        field(DeltaConfig {
            reduced_dt: 1e-9,
            ..base.clone()
        }),
        "reduced_dt"
    );
    // The step must divide the sample period.
    assert_eq!(
        field(DeltaConfig {
            reduced_dt: 3e-4,
            ..base
        }),
        "reduced_dt"
    );
}

#[test]
fn reduced_half_millisecond_step_is_converged_in_time() {
    // RK4 at 5e-4 s (the largest step dividing the 1 ms sample period inside the stability limit
    // of the stiffest retained loop mode, unit test in reduced/dynamics.rs) against 1e-4 s.
    let cfg = DeltaConfig {
        duration: 0.3,
        ..Default::default()
    };
    let step = |dt: f64| {
        simulate(&Config::Delta(DeltaConfig {
            backend: DeltaBackend::Reduced,
            reduced_dt: dt,
            ..cfg.clone()
        }))
        .unwrap()
    };
    let (coarse, fine) = (step(5e-4), step(1e-4));
    for i in 1..=3 {
        let col = format!("l{i}_tip_deflection");
        let (d, s) = rms_diff(&coarse, &fine, &col);
        eprintln!("{col}: 5e-4 s vs 1e-4 s {:.2e} of the rms", d / s);
        assert!(s > 1e-4, "{col}: no signal ({s:e} m)");
        assert!(d < 1e-3 * s, "{col}: {d:e} against rms {s:e}");
    }
}

/// RK4 is stable for an undamped mode only while `ω dt < 2√2`; a step beyond it for the stiffest
/// mode of the linearised loop (≈ 505 Hz with three modes: ω · 1 ms ≈ 3.2) is refused before it
/// records a diverging run, naming `reduced_dt`; the default step is inside the limit.
#[test]
fn a_step_beyond_rk4_stability_is_refused_naming_reduced_dt() {
    let cfg = DeltaConfig {
        backend: DeltaBackend::Reduced,
        reduced_modes: 3,
        reduced_dt: 1e-3,
        duration: 0.01,
        ..Default::default()
    };
    match flexkin_sim::simulate(&Config::Delta(cfg.clone())) {
        Err(flexkin_sim::SimError::InvalidConfig { field, reason }) => {
            assert_eq!(field, "reduced_dt", "{reason}");
            assert!(reason.contains("stability"), "{reason}");
        }
        other => panic!("expected reduced_dt refused, got {:?}", other.map(|_| ())),
    }
    let ok = DeltaConfig {
        reduced_dt: DeltaConfig::default().reduced_dt,
        ..cfg
    };
    assert!(flexkin_sim::simulate(&Config::Delta(ok)).is_ok());
}
