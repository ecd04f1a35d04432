//! Flexible direct kinematics (paper eq. 41–42): the closed form against the Newton solve of the
//! nine loop-closure equations, and against hand derivations.
#![allow(clippy::needless_range_loop)] // index loops over the three arms

use flexkin::delta::{DeltaGeometry, NewtonOptions, PassiveAngles};
use nalgebra::Vector3;
use proptest::prelude::*;

/// Closed form vs Newton for one input; returns (|Δp|∞ in m, |Δpassive|∞ in rad).
fn compare(g: &DeltaGeometry, q: [f64; 3], d: [f64; 3]) -> (f64, f64) {
    let cf = g.forward_flex(q, d).unwrap();
    let nw = g
        .forward_flex_newton(q, d, &NewtonOptions::default())
        .unwrap();
    let pa = g.passive_angles(q, d, &cf.p).unwrap();
    let mut dang: f64 = 0.0;
    for i in 0..3 {
        dang = dang
            .max((pa[i].q_na - nw.passive[i].q_na).abs())
            .max((pa[i].alpha - nw.passive[i].alpha).abs());
    }
    ((cf.p - nw.p).amax(), dang)
}

/// δ = 5 mm on every link at home, by hand: the effective link length is
/// √(0.4² + 0.005²) and the TCP drops to z = −√(0.4² + 0.005² − 0.21²) = −√0.115925,
/// 36.7 µm below the rigid home (docs/design.md §3: second order in δ).
#[test]
fn home_with_equal_deflections_by_hand() {
    let g = DeltaGeometry::paper();
    let p = g.forward_flex([0.0; 3], [0.005; 3]).unwrap().p;
    let z = -(0.4f64 * 0.4 + 0.005 * 0.005 - 0.21 * 0.21).sqrt();
    assert!((p - Vector3::new(0.0, 0.0, z)).norm() < 1e-15, "{p:?}");
    let drop = -(0.4f64 * 0.4 - 0.21 * 0.21).sqrt() - z;
    assert!((drop - 36.7e-6).abs() < 0.1e-6, "{drop:e}");
    // and the Newton solve of eq. 41 lands on the same point
    let nw = g
        .forward_flex_newton([0.0; 3], [0.005; 3], &NewtonOptions::default())
        .unwrap();
    assert!((nw.p - p).amax() < 1e-15);
}

/// Acceptance 3 (grid): motor angles over the excitation's range, deflections −20…20 mm in every
/// combination of 5 values per link.
#[test]
fn closed_form_matches_newton_over_grid() {
    let g = DeltaGeometry::paper();
    let ds = [-0.02, -0.007, 0.0, 0.011, 0.02];
    let qs = [
        [0.0, 0.0, 0.0],
        [0.5, -0.5, 0.2],
        [-0.5, -0.5, -0.5],
        [0.45, 0.3, -0.4],
        [-0.2, 0.5, 0.5],
    ];
    let (mut wp, mut wa): (f64, f64) = (0.0, 0.0);
    let mut n = 0;
    for q in qs {
        for a in ds {
            for b in ds {
                for c in ds {
                    let (dp, da) = compare(&g, q, [a, b, c]);
                    wp = wp.max(dp);
                    wa = wa.max(da);
                    n += 1;
                }
            }
        }
    }
    println!(
        "{n} cases: worst |p_cf − p_newton| = {wp:e} m, worst passive-angle diff = {wa:e} rad"
    );
    assert!(wp < 1e-12, "{wp:e}");
    assert!(wa < 1e-12, "{wa:e}");
}

/// δ = 0: the closed form is the rigid FK (same value), and Newton with zero deflection converges
/// to it from a guess far from the solution (home guess for a distant pose).
#[test]
fn zero_deflection_is_rigid() {
    let g = DeltaGeometry::paper();
    for q in [[0.0, 0.0, 0.0], [0.5, -0.5, 0.2], [-0.3, 0.1, 0.45]] {
        let rigid = g.forward(q).unwrap();
        assert_eq!(g.forward_flex(q, [0.0; 3]).unwrap().p, rigid);
        let p_home = g.forward([0.0; 3]).unwrap();
        let pa_home = g.passive_angles([0.0; 3], [0.0; 3], &p_home).unwrap();
        let nw = g
            .forward_flex_newton_from(q, [0.0; 3], &p_home, &pa_home, &NewtonOptions::default())
            .unwrap();
        assert!((nw.p - rigid).amax() < 1e-13, "{:?} vs {rigid:?}", nw.p);
        if q != [0.0; 3] {
            assert!(nw.iterations >= 3, "started far away: {}", nw.iterations);
        }
    }
}

/// The deflected link end of eq. 42, rebuilt from the passive angles, reaches the platform joint.
#[test]
fn eq42_link_end_closes_with_passive_angles() {
    let g = DeltaGeometry::paper();
    let q = [0.2, -0.35, 0.41];
    let d = [0.015, -0.02, 0.004];
    let p = g.forward_flex(q, d).unwrap().p;
    let pa: [PassiveAngles; 3] = g.passive_angles(q, d, &p).unwrap();
    for i in 0..3 {
        let end = g.link_end(i, q[i], pa[i].q_na, pa[i].alpha, d[i]).unwrap();
        assert!(
            (end - g.platform_joint(i, &p).unwrap()).amax() < 1e-15,
            "arm {i}"
        );
        // Deflection is along the link frame's +z: a positive δ moves the end along that axis.
        let z4 = g
            .link_frame(i, q[i], pa[i].q_na, pa[i].alpha)
            .unwrap()
            .column(2)
            .into_owned();
        let end_rigid = g.link_end(i, q[i], pa[i].q_na, pa[i].alpha, 0.0).unwrap();
        assert!(((end - end_rigid) - z4 * d[i]).amax() < 1e-15);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]
    #[test]
    fn prop_closed_form_matches_newton(
        q0 in -0.5f64..0.5, q1 in -0.5f64..0.5, q2 in -0.5f64..0.5,
        d0 in -0.02f64..0.02, d1 in -0.02f64..0.02, d2 in -0.02f64..0.02,
    ) {
        let g = DeltaGeometry::paper();
        let (dp, da) = compare(&g, [q0, q1, q2], [d0, d1, d2]);
        prop_assert!(dp < 1e-12, "{dp:e}");
        prop_assert!(da < 1e-12, "{da:e}");
    }
}
