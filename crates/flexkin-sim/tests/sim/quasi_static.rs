//! The Delta's dynamics against its d'Alembert quasi-static bound (module docs of
//! `flexkin_sim::validation`): the paper preset, gravity on and off.
//!
//! Physics: at each instant the motors are locked and every body carries `m (g − a_rigid)` (and
//! its inertia torque) from the rigid kinematics of the prescribed motion; the same simulator run
//! to rest gives the quasi-static bending. The inertial load's content lies below ≈ 11 Hz and the
//! loop's lowest mode near 43 Hz, so the dynamic bending low-passed at 20 Hz (zero phase) must lie
//! in [1.00, 1.30] × the quasi-static one wherever that is ≥ 2 mm: above it by the dynamic
//! amplification, never below it. A reference that drops the links' own inertial load (a motor
//! driven by overwriting its velocity) fell 11–24 % below the bound.
//!
//! The same run checks that the motors follow their prescription at every sample.

use flexkin_sim::validation::{QuasiStaticOptions, dalembert_check, lowpass_zero_phase};
use flexkin_sim::{Config, DeltaConfig, simulate};

/// Instants near the bending peaks of the paper preset and between them, s.
const INSTANTS: [f64; 5] = [0.34, 0.75, 0.90, 1.18, 1.87];

fn check(gravity: bool) {
    let cfg = DeltaConfig {
        duration: 2.1,
        gravity,
        ..Default::default()
    };
    let rec = simulate(&Config::Delta(cfg.clone())).unwrap();
    let t = rec.get("t").unwrap();
    for i in 0..3 {
        let q = rec.get(&format!("l{}_motor_angle", i + 1)).unwrap();
        let worst = t
            .iter()
            .zip(q)
            .map(|(&tk, &qk)| (qk - cfg.motors[i].angle(tk)).abs())
            .fold(0.0, f64::max);
        assert!(
            worst <= 1e-6,
            "motor {} off its prescription by {worst:e} rad",
            i + 1
        );
    }
    let opts = QuasiStaticOptions::default();
    let out = dalembert_check(&cfg, &rec, &INSTANTS, &opts).unwrap();
    let mut rated = 0;
    for r in &out.rows {
        eprintln!(
            "gravity {gravity}: t = {:.2} s link {}: quasi-static {:+.3} mm, dynamic (20 Hz) {:+.3} mm, ratio {:?}",
            r.t,
            r.link,
            r.quasi_static * 1e3,
            r.dynamic_lowpassed * 1e3,
            r.ratio
        );
    }
    for qs in &out.solutions {
        eprintln!(
            "t = {} s: drift {:e} m, tilt {:.4} rad",
            qs.t, qs.drift, qs.platform_rotation
        );
        assert!(
            qs.drift < 1e-7,
            "quasi-static run at {} s not at rest: drift {:e} m",
            qs.t,
            qs.drift
        );
    }
    for r in &out.rows {
        if let Some(ratio) = r.ratio {
            rated += 1;
            assert!(
                (1.0..=1.3).contains(&ratio),
                "gravity {gravity}, t = {} s, link {}: low-passed dynamic / quasi-static = {ratio:.3} \
                 ({:.3} mm / {:.3} mm) outside [1.00, 1.30]",
                r.t,
                r.link,
                r.dynamic_lowpassed * 1e3,
                r.quasi_static * 1e3
            );
        }
    }
    assert!(
        rated >= 5,
        "only {rated} link-instants reach 2 mm: the check has no teeth"
    );
}

#[test]
fn paper_preset_gravity_on_is_at_or_above_its_quasi_static_bound() {
    check(true);
}

#[test]
fn paper_preset_gravity_off_is_at_or_above_its_quasi_static_bound() {
    check(false);
}

/// The low-pass against its analytic response: 4th-order Butterworth run twice, `|H|² =
/// 1 / (1 + (f/fc)^8)`, zero phase.
#[test]
fn lowpass_has_the_butterworth_gain_and_no_phase() {
    let dt = 1e-3;
    let n = 4000;
    for (f, expected) in [
        (2.0, 1.0),
        (10.0, 1.0 / (1.0 + 0.5f64.powi(8))),
        (20.0, 0.5),
        (44.0, 1.0 / (1.0 + 2.2f64.powi(8))),
    ] {
        let w = std::f64::consts::TAU * f;
        let x: Vec<f64> = (0..n).map(|k| (w * k as f64 * dt).sin()).collect();
        let y = lowpass_zero_phase(&x, dt, 20.0);
        // Fit a sin + b cos over the middle half: gain √(a² + b²), phase atan2(b, a).
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (k, yk) in y.iter().enumerate().take(3 * n / 4).skip(n / 4) {
            let (s, c) = (w * k as f64 * dt).sin_cos();
            ss += s * s;
            sc += s * c;
            cc += c * c;
            ys += yk * s;
            yc += yk * c;
        }
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        let gain = a.hypot(b);
        eprintln!("f = {f}: gain {gain} expected {expected} phase {b}");
        // The bilinear transform warps frequency slightly: 1 % of the gain at these f.
        assert!(
            (gain - expected).abs() < 0.01 * expected.max(0.01),
            "f = {f} Hz: gain {gain}, expected {expected}"
        );
        assert!(b.abs() < 1e-6 + 1e-3 * gain, "f = {f} Hz: phase term {b}");
    }
    // A slow ramp passes unchanged, ends included (odd-reflection padding).
    let x: Vec<f64> = (0..1000).map(|k| 1.0 + 0.3 * k as f64 * dt).collect();
    let y = lowpass_zero_phase(&x, dt, 20.0);
    let worst = x
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-8, "ramp changed by {worst:e}");
}
