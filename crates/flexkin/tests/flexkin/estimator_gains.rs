//! Gains of the virtual sensor on the platen (docs/design.md §3), against
//! independent truth (analytic beam, exact modal superpositions, analytic curvature).
// Index loops over DOFs and samples mirror the maths.
#![allow(clippy::needless_range_loop)]
use crate::estimator_support;

use estimator_support::*;
use flexkin::estimator::{
    Estimator, GainError, Measurement, Sample, TipSensor, design_gains, tip_slope_gains,
};

const TIP_DEFL: usize = 6; // 3 elements: node 3, DOF 2·3
const TIP_SLOPE: usize = 7;

#[test]
fn platen_model_matches_design_cross_checks() {
    let m = platen();
    let f = m.frequencies_hz();
    assert!((f[0] - 15.42).abs() < 0.01, "f1 = {}", f[0]);
    // Analytic clamped-free (β L)² √(EI/ρA L⁴): 3 elements are stiff by < 0.4% on modes 1–2.
    for (i, bl) in [1.87510407f64, 4.69409113, 7.85475744].iter().enumerate() {
        let w = bl * bl * (ei() / (rho_a() * L.powi(4))).sqrt();
        println!(
            "mode {i}: FEM {:.4} Hz, analytic {:.4} Hz, {:+.3}%",
            m.omega[i] / std::f64::consts::TAU,
            w / std::f64::consts::TAU,
            100.0 * (m.omega[i] / w - 1.0)
        );
        assert!(m.omega[i] >= w * (1.0 - 1e-12), "FEM must be stiff");
    }
    let w2 = 4.69409113f64.powi(2) * (ei() / (rho_a() * L.powi(4))).sqrt();
    assert!(
        (f[1] / (w2 / std::f64::consts::TAU) - 1.0).abs() < 4e-3,
        "f2 = {}",
        f[1]
    );
}

/// Acceptance 1: tip deflection gain 0.29059 m/rad, every nodal gain the mode-shape ratio.
#[test]
fn acceptance_1_tip_slope_gains_are_mode_ratios() {
    let m = platen();
    let g = tip_slope_gains(&m, 0).unwrap();
    let gtip = g.tip_deflection_gains()[0];
    println!("tip deflection gain {gtip:.6} m/rad = {:.5} L", gtip / L);
    assert!((gtip - 0.29059).abs() < 5e-6, "gain {gtip}");
    // Continuous-beam mode 1: 0.7265 L; 3-element FEM within 0.05%.
    let analytic = analytic_mode1_ratio(L);
    assert!((analytic / L - 0.7265).abs() < 5e-5, "{}", analytic / L);
    assert!(rel(gtip, analytic) < 5e-4);
    let x1 = m.shape(0);
    for d in 0..8 {
        let expect = x1[d] / x1[TIP_SLOPE];
        assert!(
            (g.gain(d, 0).unwrap() - expect).abs() <= 1e-14 * expect.abs().max(1.0),
            "dof {d}"
        );
    }
    assert_eq!(g.gain(0, 0), Some(0.0));
    assert_eq!(g.gain(TIP_SLOPE, 0), Some(1.0));
    assert_eq!(g.gain(8, 0), None);
    assert_eq!(g.gain(0, 1), None);
    let ts = g.to_tip_sensor().unwrap();
    assert_eq!(ts.gain(), gtip);
}

/// Acceptance 2a: a motion that is exactly mode 1 is recovered exactly (1e-12), with rates and
/// accelerations, by the full estimator and by the tip sensor.
#[test]
fn acceptance_2_pure_mode_one_motion_is_exact() {
    let m = platen();
    let g = tip_slope_gains(&m, 0).unwrap();
    let mut est: Estimator<8, 1> = g.to_estimator().unwrap();
    let ts: TipSensor = g.to_tip_sensor().unwrap();
    let x1 = m.shape(0).to_vec();
    // Arbitrary time history ε(t) = a sin(ωt) + b t³ + c, with analytic derivatives.
    for i in 0..200 {
        let t = i as f64 * 1.3e-3;
        let (a, b, c, w) = (0.37, -2.1, 0.05, 97.0);
        let e = a * (w * t).sin() + b * t * t * t + c;
        let ed = a * w * (w * t).cos() + 3.0 * b * t * t;
        let edd = -a * w * w * (w * t).sin() + 6.0 * b * t;
        let q: Vec<f64> = x1.iter().map(|x| x * e).collect();
        let qd: Vec<f64> = x1.iter().map(|x| x * ed).collect();
        let qdd: Vec<f64> = x1.iter().map(|x| x * edd).collect();
        let s = Sample {
            position: [q[TIP_SLOPE]],
            rate: Some([qd[TIP_SLOPE]]),
            acceleration: Some([qdd[TIP_SLOPE]]),
        };
        let out = *est.step(&s).unwrap();
        let (r, a_) = (out.rate.unwrap(), out.acceleration.unwrap());
        let scale = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for d in 0..8 {
            assert!(
                (out.position[d] - q[d]).abs() <= 1e-12 * scale(&q),
                "pos {d}"
            );
            assert!((r[d] - qd[d]).abs() <= 1e-12 * scale(&qd), "rate {d}");
            assert!((a_[d] - qdd[d]).abs() <= 1e-12 * scale(&qdd), "acc {d}");
        }
        let k = ts
            .kinematics(q[TIP_SLOPE], qd[TIP_SLOPE], qdd[TIP_SLOPE])
            .unwrap();
        assert!(rel(k.deflection, q[TIP_DEFL]) < 1e-12 || q[TIP_DEFL].abs() < 1e-300);
        assert!(rel(k.rate, qd[TIP_DEFL]) < 1e-12);
        assert!(rel(k.acceleration, qdd[TIP_DEFL]) < 1e-12);
        assert_eq!(out.tip_deflection(), out.position[TIP_DEFL]);
        assert_eq!(ts.deflection(q[TIP_SLOPE]).unwrap(), k.deflection);
    }
}

/// Acceptance 2b: static tip load on the cantilever (analytic w = P x²(3L − x)/6EI). The mode-1
/// tip-slope estimate overestimates the tip by exactly `1.5·g/L − 1` (g the model's mode ratio),
/// ≈ +9% (1.5 · 0.7265 − 1 = 0.0898 for the continuous beam).
#[test]
fn acceptance_2_static_tip_load_error_is_the_mode_one_prediction() {
    let m = platen();
    let g = tip_slope_gains(&m, 0).unwrap();
    let p = 0.5; // N
    let (w_tip, th_tip, _) = tip_load(p, L, ei(), L);
    assert!(rel(w_tip, p * L.powi(3) / (3.0 * ei())) < 1e-15);
    assert!(rel(th_tip, p * L * L / (2.0 * ei())) < 1e-15);
    let est = g.estimate(&[th_tip]).unwrap();
    let err = (est[TIP_DEFL] - w_tip) / w_tip;
    let x1 = m.shape(0);
    let ratio = x1[TIP_DEFL] / x1[TIP_SLOPE];
    let predicted = 1.5 * ratio / L - 1.0;
    println!(
        "static tip load: estimate {:.6e} m vs exact {:.6e} m, error {:+.4}% (predicted {:+.4}%)",
        est[TIP_DEFL],
        w_tip,
        100.0 * err,
        100.0 * predicted
    );
    assert!((err - predicted).abs() < 1e-12, "{err} vs {predicted}");
    // The model's limit, pinned: ≈ +8.97% (continuous beam 1.5·0.72650 − 1 = 0.08975).
    assert!((err - (1.5 * analytic_mode1_ratio(L) / L - 1.0)).abs() < 1e-3);
    assert!((err - 0.0898).abs() < 5e-4);
    // Every node: the estimate is X1[j]/X1[tip slope] · θ_L, the static truth differs from it by
    // the shape mismatch; both pinned from the model and the analytic curve.
    let truth = tip_load_dofs(p, &m);
    for d in 2..8 {
        let pred = x1[d] / x1[TIP_SLOPE] * th_tip;
        assert!((est[d] - pred).abs() <= 1e-14 * pred.abs());
        let e = est[d] - truth[d];
        assert!((e - (pred - truth[d])).abs() <= 1e-14 * truth[d].abs());
    }
    // The slope estimate at the tip is exact by construction.
    assert!(rel(est[TIP_SLOPE], th_tip) < 1e-15);
}

/// Acceptance 3: two modes from two sensors recover a mode 1 + 2 motion exactly; one mode leaves
/// the projection residual; an unobserved retained mode is refused.
#[test]
fn acceptance_3_two_modes_two_sensors() {
    let m = platen();
    let sensors = [
        Measurement::Slope { node: 3 },
        Measurement::Deflection { node: 1 },
    ];
    let g2 = design_gains(&m, &[0, 1], &sensors).unwrap();
    println!("r = 2, condition {:.3}", g2.condition());
    let (x1, x2) = (m.shape(0), m.shape(1));
    let mut est: Estimator<8, 2> = g2.to_estimator().unwrap();
    let g1 = tip_slope_gains(&m, 0).unwrap();
    for &(a, b) in &[(1.0, 0.3), (-0.02, 0.7), (0.0, 1.0), (3.0, -1e-3)] {
        let q: Vec<f64> = (0..8).map(|d| a * x1[d] + b * x2[d]).collect();
        let y: Vec<f64> = sensors
            .iter()
            .map(|s| s.read(&m.node_x, &q).unwrap())
            .collect();
        assert_eq!(y[0], q[TIP_SLOPE]);
        assert_eq!(y[1], q[2]);
        let out = est.step(&Sample::position([y[0], y[1]])).unwrap();
        let scale = q.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        for d in 0..8 {
            assert!((out.position[d] - q[d]).abs() <= 1e-10 * scale, "dof {d}");
        }
        // One mode: error is the oblique projection residual b·(X2 − X1·X2[ts]/X1[ts]).
        let e1 = g1.estimate(&[q[TIP_SLOPE]]).unwrap();
        for d in 0..8 {
            let resid = b * (x2[d] - x1[d] * x2[TIP_SLOPE] / x1[TIP_SLOPE]);
            assert!(((q[d] - e1[d]) - resid).abs() <= 1e-12 * scale, "dof {d}");
        }
    }

    // Sensors both at nodes of mode 2: deflection at its vibration node, strain at its
    // curvature zero. For r = 2 the set cannot see mode 2 → refused with ModeNotObserved.
    let x_node = bisect(0.5 * L, L, |x| {
        Measurement::DeflectionAt { x }.read(&m.node_x, x2).unwrap()
    });
    let c = H / 2.0;
    let x_infl = bisect(0.0, 0.8 * L, |x| curvature(&m, x2, x));
    println!(
        "mode 2: vibration node at {:.4} L, curvature zero at {:.4} L",
        x_node / L,
        x_infl / L
    );
    let bad = [
        Measurement::DeflectionAt { x: x_node },
        Measurement::Strain {
            x: x_infl,
            half_thickness: c,
        },
    ];
    let err = design_gains(&m, &[0, 1], &bad).unwrap_err();
    assert!(
        matches!(err, GainError::ModeNotObserved { mode: 1, .. }),
        "{err:?}"
    );
    let text = err.to_string();
    assert!(text.contains("mode 1") && text.contains("node"), "{text}");
    // The same set is fine for mode 1 alone (k > r least squares).
    assert!(design_gains(&m, &[0], &bad).is_ok());
    // Mode 2 alone from a sensor at its node: refused too.
    assert!(matches!(
        design_gains(&m, &[1], &bad[..1]),
        Err(GainError::ModeNotObserved { mode: 1, .. })
    ));
    // Tip slope + one sensor at a node of mode 2 is well posed (mode 2 seen through the tip
    // slope) and still exact.
    let mixed = [Measurement::Slope { node: 3 }, bad[0]];
    let gm = design_gains(&m, &[0, 1], &mixed).unwrap();
    let q: Vec<f64> = (0..8).map(|d| 0.4 * x1[d] - 0.9 * x2[d]).collect();
    let y: Vec<f64> = mixed
        .iter()
        .map(|s| s.read(&m.node_x, &q).unwrap())
        .collect();
    let e = gm.estimate(&y).unwrap();
    for d in 0..8 {
        assert!((e[d] - q[d]).abs() < 1e-10 * 0.9 * x2.iter().fold(0.0f64, |s, v| s.max(v.abs())));
    }
    // Duplicate sensors cannot separate two modes: ill-conditioned.
    let dup = [
        Measurement::Slope { node: 3 },
        Measurement::Slope { node: 3 },
    ];
    assert!(matches!(
        design_gains(&m, &[0, 1], &dup),
        Err(GainError::IllConditioned { .. })
    ));
}

fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> f64) -> f64 {
    let fa = f(a);
    assert!(fa * f(b) < 0.0, "no sign change");
    for _ in 0..200 {
        let mid = 0.5 * (a + b);
        if (f(mid) > 0.0) == (fa > 0.0) {
            a = mid;
        } else {
            b = mid;
        }
    }
    0.5 * (a + b)
}

/// Acceptance 4: a strain gauge reading computed from the analytic curvature of the static
/// cantilever gives the same tip-deflection estimate as the equivalent slope reading under the
/// mode-1 assumption (1e-9).
#[test]
fn acceptance_4_strain_gauge_equals_equivalent_slope() {
    let m = platen();
    let p = 0.8;
    let c = H / 2.0;
    let truth = tip_load_dofs(p, &m);
    let slope = tip_slope_gains(&m, 0).unwrap();
    let x1 = m.shape(0);
    for &xg in &[0.0, 0.05, 0.1, 0.2, 0.3] {
        let sensor = Measurement::Strain {
            x: xg,
            half_thickness: c,
        };
        let g = design_gains(&m, &[0], &[sensor]).unwrap();
        let (_, _, w2) = tip_load(p, L, ei(), xg);
        let strain = -c * w2; // analytic surface strain, +z face
        // The Hermite interpolation is exact for the cubic static solution.
        assert!(rel(sensor.read(&m.node_x, &truth).unwrap(), strain) < 1e-12);
        let d_strain = g.estimate(&[strain]).unwrap()[TIP_DEFL];
        // Equivalent slope: the tip slope of the mode-1 motion with this strain (test's own
        // curvature of X1 from the textbook shape functions).
        let eps1 = strain / (-c * curvature(&m, x1, xg));
        let theta_eq = eps1 * x1[TIP_SLOPE];
        let d_slope = slope.estimate(&[theta_eq]).unwrap()[TIP_DEFL];
        println!(
            "gauge at {:.3} m: strain {strain:.4e}, tip estimate {d_strain:.6e} m (slope-equivalent {d_slope:.6e}, truth {:.6e})",
            xg, truth[TIP_DEFL]
        );
        assert!(rel(d_strain, d_slope) < 1e-9, "{d_strain} vs {d_slope}");
        // Strain estimate error vs truth equals the mode-1 prediction X1[tip]·ε/(−c X1'') − w_L.
        assert!(rel(d_strain, x1[TIP_DEFL] * eps1) < 1e-12);
    }
}
