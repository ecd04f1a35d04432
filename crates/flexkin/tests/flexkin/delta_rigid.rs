//! Rigid Delta kinematics against hand-derived truth and round trips.
#![allow(clippy::needless_range_loop)] // index loops over the three arms

use std::f64::consts::PI;

use flexkin::delta::{DeltaGeometry, IkBranch};
use nalgebra::Vector3;
use proptest::prelude::*;

/// Motor angles of the paper's excitation (eq. 40 as read in docs/design.md §2):
/// `q_a,k(t) = 0.5 sin(2π f_k t)`, f = 3, 2.25, 3.6 Hz.
fn excitation(t: f64) -> [f64; 3] {
    let f = [3.0, 2.25, 3.6];
    [0, 1, 2].map(|k| 0.5 * (2.0 * PI * f[k] * t).sin())
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Acceptance 1. With all motor angles 0 the upper arms are horizontal: every elbow is at radius
/// a + L = 0.100 + 0.150 = 0.250 m, z = 0. By symmetry the TCP is on the axis; the platform joints
/// are at radius r = 0.040 m, so each lower link spans 0.250 − 0.040 = 0.210 m horizontally and
/// the TCP height is z = −√(l_T² − 0.21²) = −√(0.16 − 0.0441) = −√0.1159 = −0.340441 m.
#[test]
fn home_pose_matches_hand_derivation() {
    let g = DeltaGeometry::paper();
    let p = g.forward([0.0; 3]).unwrap();
    assert!(p.x.abs() < 1e-6 && p.y.abs() < 1e-6, "{p:?}");
    assert!((p.z - (-0.340441)).abs() < 1e-6, "{p:?}");
    let exact = -(0.4f64 * 0.4 - 0.21 * 0.21).sqrt();
    assert!((p - Vector3::new(0.0, 0.0, exact)).norm() < 1e-15, "{p:?}");

    // Passive angles at home, by hand: the link runs from the elbow to the joint along
    // (−0.21, 0, −0.340441) in each arm frame, so α = 0 and
    // q_na = atan2(0.340441, −0.21) = π − atan(0.340441 / 0.21) (> 0: elbow out).
    let pa = g.passive_angles([0.0; 3], [0.0; 3], &p).unwrap();
    let qna = PI - (-exact / 0.21).atan();
    for a in pa {
        assert!(a.alpha.abs() < 1e-15, "{a:?}");
        assert!((a.q_na - qna).abs() < 1e-14, "{a:?} vs {qna}");
    }
}

#[test]
fn paper_preset_is_the_validated_table_1_geometry() {
    let g = DeltaGeometry::paper();
    let v = DeltaGeometry::new(
        0.100,
        0.150,
        0.400,
        0.040,
        [0.0, 2.0 * PI / 3.0, 4.0 * PI / 3.0],
    )
    .unwrap();
    assert_eq!(g, v);
    assert_eq!(
        (
            g.base_radius(),
            g.upper_arm(),
            g.lower_arm(),
            g.platform_radius()
        ),
        (0.100, 0.150, 0.400, 0.040)
    );
}

/// Motor angle rotated by one arm's symmetry: rotating the motor angles cyclically rotates the TCP
/// by 2π/3 about z (independent check of the per-arm frames).
#[test]
fn threefold_symmetry() {
    let g = DeltaGeometry::paper();
    let q = [0.3, -0.2, 0.45];
    let p = g.forward(q).unwrap();
    let pr = g.forward([q[2], q[0], q[1]]).unwrap();
    let (s, c) = (2.0 * PI / 3.0).sin_cos();
    let rot = Vector3::new(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
    assert!((pr - rot).norm() < 1e-15, "{pr:?} vs {rot:?}");
}

/// The excitation's TCP range is the one docs/design.md §2 quotes (≈0.29, 0.28, 0.13 m).
#[test]
fn excitation_tcp_range() {
    let g = DeltaGeometry::paper();
    let (lo, hi) = tcp_range(&g);
    let span = hi - lo;
    for (k, want) in [0.29, 0.28, 0.13].iter().enumerate() {
        assert!(
            (span[k] - want).abs() < 0.01,
            "axis {k}: {} vs {want}",
            span[k]
        );
    }
}

fn tcp_range(g: &DeltaGeometry) -> (Vector3<f64>, Vector3<f64>) {
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for k in 0..=5000 {
        let p = g.forward(excitation(k as f64 * 1e-3)).unwrap();
        lo = lo.inf(&p);
        hi = hi.sup(&p);
    }
    (lo, hi)
}

/// Acceptance 2: the trajectory (1001 samples), a 11³ grid of motor angles over the excitation's
/// range [−0.5, 0.5]³ and a 11³ box of TCP positions 5% beyond the excitation's TCP range.
#[test]
fn round_trips_over_the_excited_workspace() {
    let g = DeltaGeometry::paper();
    let mut n = 0;
    let mut worst_q: f64 = 0.0;
    let mut worst_p: f64 = 0.0;
    let mut check_q = |q: [f64; 3]| {
        let p = g.forward(q).unwrap();
        let q2 = g.inverse(&p).unwrap();
        worst_q = worst_q.max(max_abs_diff(&q, &q2));
        n += 1;
    };
    for k in 0..=1000 {
        check_q(excitation(k as f64 * 5e-3));
    }
    for i in 0..11 {
        for j in 0..11 {
            for k in 0..11 {
                let q = [i, j, k].map(|m| -0.5 + 0.1 * m as f64);
                check_q(q);
            }
        }
    }
    let (lo, hi) = tcp_range(&g);
    let mid = (lo + hi) * 0.5;
    let half = (hi - lo) * 0.55;
    let mut boxed = 0;
    for i in 0..11 {
        for j in 0..11 {
            for k in 0..11 {
                let f = Vector3::new(i, j, k).map(|m| -1.0 + 0.2 * m as f64);
                let p = mid + half.component_mul(&f);
                let q = g.inverse(&p).unwrap();
                let p2 = g.forward(q).unwrap();
                worst_p = worst_p.max((p - p2).amax());
                // IK of the ElbowIn branch is a different motor solution for the same TCP.
                let qi = g.inverse_flex(&p, [0.0; 3], IkBranch::ElbowIn).unwrap();
                assert!(max_abs_diff(&q, &qi) > 0.1);
                // and the branch convention holds everywhere: q_na > 0 out, < 0 in
                let out = g.passive_angles(q, [0.0; 3], &p).unwrap();
                let inn = g.passive_angles(qi, [0.0; 3], &p).unwrap();
                for i in 0..3 {
                    assert!(out[i].q_na > 0.0 && inn[i].q_na < 0.0, "{out:?} {inn:?}");
                }
                worst_p = worst_p.max((p - g.forward(qi).unwrap()).amax());
                boxed += 1;
            }
        }
    }
    println!(
        "round trips: {n} motor sets, {boxed} TCP poses; worst |Δq| = {worst_q:e} rad, worst |Δp| = {worst_p:e} m"
    );
    assert!(n + boxed >= 1000);
    assert!(worst_q < 1e-12, "{worst_q:e}");
    assert!(worst_p < 1e-12, "{worst_p:e}");
}

/// The branch convention: ElbowOut has q_na in (0, π), ElbowIn in (−π, 0), and the loop closes
/// through the passive angles (link_end reaches the platform joint).
#[test]
fn branches_and_passive_angles_close_the_loop() {
    let g = DeltaGeometry::paper();
    let p = Vector3::new(0.05, -0.08, -0.31);
    for (branch, sign) in [(IkBranch::ElbowOut, 1.0), (IkBranch::ElbowIn, -1.0)] {
        let q = g.inverse_flex(&p, [0.0; 3], branch).unwrap();
        let pa = g.passive_angles(q, [0.0; 3], &p).unwrap();
        for i in 0..3 {
            assert!(pa[i].q_na * sign > 0.0, "{branch:?} {pa:?}");
            let end = g.link_end(i, q[i], pa[i].q_na, pa[i].alpha, 0.0).unwrap();
            assert!((end - g.platform_joint(i, &p).unwrap()).norm() < 1e-15);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn prop_ik_of_fk(q0 in -0.6f64..0.6, q1 in -0.6f64..0.6, q2 in -0.6f64..0.6) {
        let g = DeltaGeometry::paper();
        let q = [q0, q1, q2];
        let p = g.forward(q).unwrap();
        let q2 = g.inverse(&p).unwrap();
        prop_assert!(max_abs_diff(&q, &q2) < 1e-12, "{:?} {:?}", q, q2);
    }

    #[test]
    fn prop_fk_of_ik(x in -0.17f64..0.17, y in -0.17f64..0.17, z in -0.43f64..-0.27) {
        let g = DeltaGeometry::paper();
        let p = Vector3::new(x, y, z);
        // Corners of this box may be out of reach: then IK must say so, never return junk.
        match g.inverse(&p) {
            Ok(q) => {
                let p2 = g.forward(q).unwrap();
                prop_assert!((p - p2).amax() < 1e-12, "{:?} {:?}", p, p2);
            }
            Err(e) => prop_assert!(matches!(e, flexkin::delta::DeltaError::Unreachable { .. }), "{e}"),
        }
    }
}
