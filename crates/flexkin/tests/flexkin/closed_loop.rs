//! The closed-loop sensor (`flexkin::closed_loop`) against independent truth.
//!
//! * Link shape: the exact pinned-pinned modes `w_c = a sin(kπx/L)` (chord frame). Seen from the
//!   root tangent mode 1 has tip deflection `−πa`, tip slope `−2πa/L` (ratio `L/2`) and, from the
//!   chord, mid-span deflection / end slope `L/π`; mode 2 moves the tip by `−2πa` without turning
//!   it; the inextensible link foreshortens by `½∫θ² = 3π²a²/(4L)` (mode 1). The FEM pinned-pinned
//!   model must give the same shapes.
//! * Loop closure, rigid limit: zero amplitudes must reproduce the closed-form rigid forward
//!   kinematics and passive angles of `flexkin::delta` (a different algorithm), with no tilt.
//! * Symmetric bending at home (α = 0 on every arm, equal amplitudes): no tilt by symmetry, and
//!   the TCP must equal the three-sphere closed form with lower arm `X(a)` and deflection `Z(a)`.
//! * Tilt at first order: bending about the link axis `Rz(α) y` rotates the tip by `−θ` about it;
//!   the elbow joints (about the arm's `y` and the link's `z`) cannot take its component along
//!   the elbow frame's `x`, `θ sin α`, so the platform must: `ρ · x_F = θ sin α` per arm.
//! * Arrangements agree: the readings C's solution implies (φ, q_na) fed to A, A′ and B give
//!   back the same amplitudes and TCP; with its platform rotation (an ideal IMU), D and E too.
//! * The IMU alone (E) sees link i's bending only through the tilt `θ_i sin α_i`: singular at
//!   `α_i = 0` (the TCP in arm i's vertical plane; every arm on the robot's axis), its condition
//!   growing as `1/sin α` toward it.
//! * What one encoder reads of two modes (A vs A′): the chord is fixed by the motors to first
//!   order, the elbow encoder turns with the root tangent and the platform encoder with the tip
//!   tangent. Relative to the chord, mode 1 turns the root by `πa₁/L` and the tip by `−πa₁/L`,
//!   mode 2 both by `2πa₂/L`; the tip deflection from the root tangent is `δ = −π a₁ − 2π a₂`,
//!   i.e. `−L` × the root's turn for any mix. So a one-mode sensor on the elbow (A′) gets `δ` of
//!   a two-mode state to first order, and one on the platform joint (A) reads
//!   `a₁ − 2a₂` and misses by `−2δ₂` (the platform's tilt, also first order, shifts both a little).
//! * Rates and accelerations from the implicit-function theorem agree with central differences
//!   of the solved positions along a smooth trajectory.
#![allow(clippy::needless_range_loop)]

use flexkin::closed_loop::{Arrangement, JointReadings, LinkShape, LoopError, LoopSensor};
use flexkin::delta::DeltaGeometry;
use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::solve_dense;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

const L: f64 = 0.4;

fn rd(q: [f64; 3], slope: [f64; 3]) -> JointReadings {
    JointReadings {
        motor: q,
        tip_slope: slope,
        ..Default::default()
    }
}

#[test]
fn pinned_pinned_shape_matches_the_sine_modes() {
    let s = LinkShape::<2>::pinned_pinned(L).unwrap();
    let a = 1e-3;
    let t1 = s.tip(&[a, 0.0]);
    // Root-tangent description of a sin(πx/L): δ = −πa (+ O(a³)), θ = −2πa/L.
    assert!((t1.slope + 2.0 * PI * a / L).abs() < 1e-15, "{t1:?}");
    assert!((t1.z + PI * a).abs() < 1e-4 * PI * a, "{t1:?}");
    assert!((t1.z / t1.slope - L / 2.0).abs() < 1e-4 * L);
    // Foreshortening ½∫θ² = 3π²a²/(4L) (to O(a⁴)).
    let fs = 3.0 * PI * PI * a * a / (4.0 * L);
    assert!(((L - t1.x) - fs).abs() < 1e-4 * fs, "{} vs {fs}", L - t1.x);
    // Chord-frame end slope θ − atan(δ/X) = −πa/L: mid-span a over it is L/π.
    let chord_end = t1.slope - (t1.z / t1.x).atan();
    assert!(
        (a / chord_end + L / PI).abs() < 1e-5 * L,
        "{}",
        a / chord_end
    );
    // Mode 2: tip moves by −2πa, no tip slope relative to the root tangent.
    let t2 = s.tip(&[0.0, a]);
    assert!(t2.slope.abs() < 1e-15);
    assert!((t2.z + 2.0 * PI * a).abs() < 5e-4 * 2.0 * PI * a, "{t2:?}");
}

#[test]
fn fem_pinned_pinned_shapes_equal_the_analytic_ones() {
    let sec = Section::rectangular(71e9, 2740.0, 0.015, 0.003).unwrap();
    let link = Link::uniform(L, sec, 40, Boundary::PinnedPinned).unwrap();
    let modal = solve_dense(&link, Some(4)).unwrap();
    let fem = LinkShape::<2>::from_modal(&link, &modal).unwrap();
    let exact = LinkShape::<2>::pinned_pinned(L).unwrap();
    for a in [[1e-3, 0.0], [0.0, 1e-3], [2e-3, -5e-4]] {
        let (f, e) = (fem.tip(&a), exact.tip(&a));
        assert!(
            (f.z - e.z).abs() < 3e-5 * e.z.abs().max(1e-4),
            "{f:?} {e:?}"
        );
        assert!(
            (f.slope - e.slope).abs() < 3e-5 * e.slope.abs().max(1e-3),
            "{f:?} {e:?}"
        );
        assert!((f.x - e.x).abs() < 5e-5 * (L - e.x), "{f:?} {e:?}");
    }
    // A free-free model has only two flexible modes among the first four: asking for more fails.
    let ff = Link::uniform(L, sec, 10, Boundary::FreeFree).unwrap();
    let m = solve_dense(&ff, Some(3)).unwrap();
    assert!(matches!(
        LinkShape::<2>::from_modal(&ff, &m),
        Err(LoopError::Underdetermined { .. })
    ));
}

fn sensor<const K: usize>(arr: Arrangement) -> LoopSensor<K> {
    LoopSensor::new(
        DeltaGeometry::paper(),
        LinkShape::<K>::pinned_pinned(L).unwrap(),
        arr,
    )
    .unwrap()
}

#[test]
fn rigid_limit_is_the_closed_form_kinematics() {
    let g = DeltaGeometry::paper();
    for q in [[0.0, 0.0, 0.0], [0.3, -0.2, 0.45], [-0.4, 0.5, 0.1]] {
        let mut s = sensor::<1>(Arrangement::RootTangentSlope);
        let zero = JointReadings::default();
        let e = s.estimate(&rd(q, [0.0; 3]), &zero, &zero).unwrap();
        let p = g.forward(q).unwrap();
        let pa = g.passive_angles(q, [0.0; 3], &p).unwrap();
        assert!((e.tcp - p).amax() < 1e-12, "{} vs {p}", e.tcp);
        assert!(e.platform_rotation.amax() < 1e-12);
        for i in 0..3 {
            assert!((e.joints[i][0] - pa[i].q_na).abs() < 1e-10);
            assert!((e.joints[i][1] - pa[i].alpha).abs() < 1e-10);
            assert!((e.joints[i][3] - (q[i] + pa[i].q_na)).abs() < 1e-10);
            assert_eq!(e.deflection[i], 0.0);
        }
    }
}

#[test]
fn symmetric_bending_at_home_is_the_three_sphere_solution() {
    let theta = 0.03;
    let mut s = sensor::<1>(Arrangement::RootTangentSlope);
    let zero = JointReadings::default();
    let e = s.estimate(&rd([0.0; 3], [theta; 3]), &zero, &zero).unwrap();
    assert!(
        e.platform_rotation.amax() < 1e-12,
        "{}",
        e.platform_rotation
    );
    let shape = LinkShape::<1>::pinned_pinned(L).unwrap();
    let tip = shape.tip(&[theta / shape.tip_slope_per_amplitude()[0]]);
    assert!((tip.slope - theta).abs() < 1e-15);
    let g = DeltaGeometry::paper();
    let g2 = DeltaGeometry::new(
        g.base_radius(),
        g.upper_arm(),
        tip.x,
        g.platform_radius(),
        g.beta(),
    )
    .unwrap();
    let p = g2.forward_flex([0.0; 3], [tip.z; 3]).unwrap().p;
    assert!((e.tcp - p).amax() < 1e-12, "{} vs {p}", e.tcp);
    for i in 0..3 {
        assert!((e.deflection[i] - tip.z).abs() < 1e-15);
    }
}

fn ry(q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

#[test]
fn platform_tilt_takes_the_bending_component_the_elbow_cannot() {
    let g = DeltaGeometry::paper();
    let q = [0.35, -0.25, 0.1];
    let theta = [2e-6, -1.5e-6, 1e-6];
    let mut s = sensor::<1>(Arrangement::RootTangentSlope);
    let zero = JointReadings::default();
    let e = s.estimate(&rd(q, theta), &zero, &zero).unwrap();
    let mut worst = 0.0f64;
    for i in 0..3 {
        let alpha = e.joints[i][1];
        assert!(alpha.abs() > 0.05, "pose must have α ≠ 0 (α = {alpha})");
        let f = g.arm_frame(i).unwrap() * ry(q[i] + e.joints[i][0]);
        let x_f: Vector3<f64> = f.column(0).into();
        let expect = theta[i] * alpha.sin();
        let got = e.platform_rotation.dot(&x_f);
        worst = worst.max((got - expect).abs() / 2e-6);
    }
    assert!(worst < 1e-4, "relative first-order mismatch {worst}");
    assert!(e.platform_rotation.norm() > 1e-7);
}

#[test]
fn arrangements_recover_the_same_state() {
    let q = [0.3, -0.15, 0.42];
    let theta = [0.02, -0.03, 0.015];
    let zero = JointReadings::default();
    let mut c = sensor::<1>(Arrangement::RootTangentSlope);
    let ec = c.estimate(&rd(q, theta), &zero, &zero).unwrap();
    let readings = JointReadings {
        motor: q,
        platform: [0, 1, 2].map(|i| ec.joints[i][3]),
        elbow: [0, 1, 2].map(|i| ec.joints[i][0]),
        tip_slope: [0.0; 3],
        platform_rotation: [0.0; 3],
    };
    let mut a = sensor::<1>(Arrangement::PlatformJoint);
    let mut a_elbow = sensor::<1>(Arrangement::Elbow);
    let mut b1 = sensor::<1>(Arrangement::PlatformAndElbow);
    let mut b2 = sensor::<2>(Arrangement::PlatformAndElbow);
    let ea = a.estimate(&readings, &zero, &zero).unwrap();
    let ee = a_elbow.estimate(&readings, &zero, &zero).unwrap();
    let eb1 = b1.estimate(&readings, &zero, &zero).unwrap();
    let eb2 = b2.estimate(&readings, &zero, &zero).unwrap();
    for i in 0..3 {
        assert!(
            (ea.tip_slope[i] - theta[i]).abs() < 1e-9,
            "A {:?}",
            ea.tip_slope
        );
        assert!(
            (ee.tip_slope[i] - theta[i]).abs() < 1e-9,
            "A′ {:?}",
            ee.tip_slope
        );
        assert!((ee.joints[i][3] - readings.platform[i]).abs() < 1e-9);
        assert!(
            (eb1.tip_slope[i] - theta[i]).abs() < 1e-9,
            "B1 {:?}",
            eb1.tip_slope
        );
        assert!(
            (eb2.tip_slope[i] - theta[i]).abs() < 1e-9,
            "B2 {:?}",
            eb2.tip_slope
        );
        assert!(
            eb2.amplitudes[i][1].abs() < 1e-9,
            "no second mode was put in"
        );
        assert!((ea.deflection[i] - ec.deflection[i]).abs() < 1e-10);
    }
    for (tcp, rot) in [
        (ea.tcp, ea.platform_rotation),
        (ee.tcp, ee.platform_rotation),
        (eb1.tcp, eb1.platform_rotation),
        (eb2.tcp, eb2.platform_rotation),
    ] {
        assert!((tcp - ec.tcp).amax() < 1e-10);
        assert!((rot - ec.platform_rotation).amax() < 1e-9);
    }
    // The least-squares arrangement fits a consistent reading exactly.
    assert!(eb1.residual < 1e-10, "{}", eb1.residual);
}

#[test]
fn the_elbow_encoder_reads_the_tip_deflection_of_two_modes_the_platform_encoder_does_not() {
    // A two-mode state: C's one-mode solution with its elbow reading turned by 1.5 mrad, solved
    // by B2 (square: any near-consistent φ, q_na give a state), which puts ~0.3 mm into mode 2.
    let q = [0.2, -0.1, 0.3];
    let zero = JointReadings::default();
    let mut c = sensor::<1>(Arrangement::RootTangentSlope);
    let ec = c
        .estimate(&rd(q, [0.008, -0.006, 0.01]), &zero, &zero)
        .unwrap();
    let readings = JointReadings {
        motor: q,
        platform: [0, 1, 2].map(|i| ec.joints[i][3]),
        elbow: [0, 1, 2].map(|i| ec.joints[i][0] + 1.5e-3),
        tip_slope: [0.0; 3],
        platform_rotation: [0.0; 3],
    };
    let mut b2 = sensor::<2>(Arrangement::PlatformAndElbow);
    let truth = b2.estimate(&readings, &zero, &zero).unwrap();
    let mut a = sensor::<1>(Arrangement::PlatformJoint);
    let mut e = sensor::<1>(Arrangement::Elbow);
    let ea = a.estimate(&readings, &zero, &zero).unwrap();
    let ee = e.estimate(&readings, &zero, &zero).unwrap();
    for i in 0..3 {
        let d2 = -2.0 * PI * truth.amplitudes[i][1];
        assert!(d2.abs() > 1e-4, "mode 2 carries {d2} m");
        let (err_a, err_e) = (
            ea.deflection[i] - truth.deflection[i],
            ee.deflection[i] - truth.deflection[i],
        );
        // A′: a fraction of δ₂ (measured 0.1, 4.5, 13 % on the three links: what is left is the
        // platform tilt's first-order shift of the chord, which the argument neglects).
        assert!(
            err_e.abs() < 0.2 * d2.abs(),
            "A′ link {i}: {err_e} vs δ₂ {d2}"
        );
        // A: the chord argument's miss −2δ₂ (measured −2.3, −1.5, −2.8 δ₂, the tilt again):
        // more than mode 2 carries, against its sign, and over ten times A′'s.
        assert!(
            err_a / d2 < -1.0 && err_e.abs() < 0.1 * err_a.abs(),
            "A link {i}: {err_a} vs −2δ₂ {}",
            -2.0 * d2
        );
    }
}

#[test]
fn imu_arrangements_recover_the_state_whose_readings_they_get() {
    // Independent truth: the state C solves from given tip slopes (one mode) and the two-mode
    // state B2 solves from turned elbow readings. Their platform rotation is what an ideal IMU
    // reads; with it D (φ + ρ, one or two modes) and E (ρ only) must give back the same
    // amplitudes, TCP and joints: the loop closure is the same, only the unknowns differ.
    let q = [0.3, -0.15, 0.42];
    let theta = [0.02, -0.03, 0.015];
    let zero = JointReadings::default();
    let mut c = sensor::<1>(Arrangement::RootTangentSlope);
    let ec = c.estimate(&rd(q, theta), &zero, &zero).unwrap();
    assert!(
        ec.platform_rotation.amax() > 1e-3,
        "the state tilts the platform"
    );
    let readings = JointReadings {
        motor: q,
        platform: [0, 1, 2].map(|i| ec.joints[i][3]),
        platform_rotation: ec.platform_rotation.into(),
        ..Default::default()
    };
    let mut d1 = sensor::<1>(Arrangement::PlatformJointAndImu);
    let mut e1 = sensor::<1>(Arrangement::Imu);
    assert_eq!((d1.unknowns(), e1.unknowns()), (15, 18));
    assert!(d1.dense() && e1.dense(), "D and E run the dense solver");
    let ed = d1.estimate(&readings, &zero, &zero).unwrap();
    let ee = e1.estimate(&readings, &zero, &zero).unwrap();
    for (name, e) in [("D1", &ed), ("E", &ee)] {
        for i in 0..3 {
            assert!(
                (e.tip_slope[i] - theta[i]).abs() < 1e-9,
                "{name}: {:?}",
                e.tip_slope
            );
            for k in 0..4 {
                assert!((e.joints[i][k] - ec.joints[i][k]).abs() < 1e-9, "{name}");
            }
        }
        assert!((e.tcp - ec.tcp).amax() < 1e-10, "{name}");
        assert_eq!(
            e.platform_rotation, ec.platform_rotation,
            "{name}: ρ is read"
        );
    }
    assert!(
        ed.residual < 1e-10,
        "consistent readings fit exactly: {}",
        ed.residual
    );

    // Two modes: B2's state from a turned elbow reading (≈ 0.3 mm in mode 2).
    let mut b2 = sensor::<2>(Arrangement::PlatformAndElbow);
    let two = JointReadings {
        elbow: [0, 1, 2].map(|i| ec.joints[i][0] + 1.5e-3),
        ..readings
    };
    let truth = b2.estimate(&two, &zero, &zero).unwrap();
    let mut d2 = sensor::<2>(Arrangement::PlatformJointAndImu);
    let e2 = d2
        .estimate(
            &JointReadings {
                platform_rotation: truth.platform_rotation.into(),
                ..two
            },
            &zero,
            &zero,
        )
        .unwrap();
    for i in 0..3 {
        assert!(truth.amplitudes[i][1].abs() > 1e-5, "mode 2 is excited");
        for k in 0..2 {
            assert!(
                (e2.amplitudes[i][k] - truth.amplitudes[i][k]).abs() < 1e-10,
                "D2 link {i} mode {k}: {:?} vs {:?}",
                e2.amplitudes,
                truth.amplitudes
            );
        }
    }
    // E has one reading per platform axis: a second mode would be 21 unknowns.
    assert!(matches!(
        LoopSensor::new(
            DeltaGeometry::paper(),
            LinkShape::<2>::pinned_pinned(L).unwrap(),
            Arrangement::Imu,
        ),
        Err(LoopError::Underdetermined { unknowns: 21, .. })
    ));
}

#[test]
fn the_imu_alone_cannot_see_bending_that_does_not_tilt_the_platform() {
    // Theory (module docs, tilt at first order): arm i's bending turns the tip about the link's
    // axis, and only its component θ_i sin α_i along the elbow frame's x reaches the platform.
    // With α_i = 0 — the TCP in arm i's vertical plane, e.g. q₂ = q₃ for arm 1; on every arm
    // with the TCP on the robot's axis, any equal motor angles — the IMU reads nothing of link
    // i's bending: E's loop is singular there, and its condition grows as 1/sin α approaching
    // it. D with one mode keeps the platform encoders and stays well conditioned; D with two
    // modes loses link i's second mode the same way (its first mode then only from φ).
    let zero = JointReadings::default();
    let cond = |arr: Arrangement, k2: bool, q: [f64; 3]| -> f64 {
        let r = JointReadings {
            motor: q,
            ..Default::default()
        };
        // The rigid state's readings: φ = q_a + q_na, no tilt.
        let g = DeltaGeometry::paper();
        let p = g.forward(q).unwrap();
        let pa = g.passive_angles(q, [0.0; 3], &p).unwrap();
        let r = JointReadings {
            platform: [0, 1, 2].map(|i| q[i] + pa[i].q_na),
            ..r
        };
        let out = if k2 {
            let mut s = sensor::<2>(arr);
            s.estimate(&r, &zero, &zero).map(|e| e.quality.condition)
        } else {
            let mut s = sensor::<1>(arr);
            s.estimate(&r, &zero, &zero).map(|e| e.quality.condition)
        };
        match out {
            Ok(c) => c,
            Err(LoopError::Singular) => f64::INFINITY,
            Err(e) => panic!("{arr:?} at {q:?}: {e}"),
        }
    };
    let limit = flexkin::closed_loop::LoopOptions::default().condition_limit;
    let base = [0.3, -0.15, 0.42];
    let mut prev = None;
    for s in [1.0, 0.1, 0.01] {
        // Off the axis by s: α shrinks with s.
        let q = [0, 1, 2].map(|i| 0.1 + s * base[i]);
        let ke = cond(Arrangement::Imu, false, q);
        let kd = cond(Arrangement::PlatformJointAndImu, false, q);
        let kd2 = cond(Arrangement::PlatformJointAndImu, true, q);
        eprintln!("s {s}: condition E {ke:.3e}, D1 {kd:.3e}, D2 {kd2:.3e}");
        assert!(kd < 1e4, "D1 stays well conditioned: {kd:e}");
        if let Some((pe, pd2)) = prev {
            // Ten times closer to the axis, about ten times worse conditioned.
            let (re, rd2) = (ke / pe, kd2 / pd2);
            assert!((5.0..20.0).contains(&re), "E: ×{re}");
            assert!((5.0..20.0).contains(&rd2), "D2: ×{rd2}");
        }
        prev = Some((ke, kd2));
    }
    // On the axis: refused or flagged, never a silent estimate.
    for (arr, k2) in [
        (Arrangement::Imu, false),
        (Arrangement::PlatformJointAndImu, true),
    ] {
        let k = cond(arr, k2, [0.1; 3]);
        assert!(
            k > limit,
            "{arr:?} on the axis: condition {k:e} within the limit {limit:e}"
        );
    }
    assert!(cond(Arrangement::PlatformJointAndImu, false, [0.1; 3]) < 1e4);
    // One arm's plane: q₂ = q₃ puts the TCP in arm 1's plane (α₁ = 0 by symmetry) while arms 2
    // and 3 keep their tilt. Approaching it, E's condition still grows as 1/sin α₁.
    let mut prev = None;
    for s in [0.1, 0.01, 0.001] {
        let q = [0.3, 0.1 - 0.1 * s, 0.1 + 0.1 * s];
        let ke = cond(Arrangement::Imu, false, q);
        eprintln!("arm 1's plane, s {s}: condition E {ke:.3e}");
        if let Some(pe) = prev {
            let r = ke / pe;
            assert!((5.0..20.0).contains(&r), "E near arm 1's plane: ×{r}");
        }
        prev = Some(ke);
    }
    let k = cond(Arrangement::Imu, false, [0.3, 0.1, 0.1]);
    assert!(k > limit, "E in arm 1's plane: condition {k:e}");
}

#[test]
fn one_elbow_encoder_fixes_one_mode_not_two() {
    // One reading per link: 6 + 3 · (α, ψ, φ, a₁, a₂) = 21 unknowns for 18 equations.
    assert!(matches!(
        LoopSensor::new(
            DeltaGeometry::paper(),
            LinkShape::<2>::pinned_pinned(L).unwrap(),
            Arrangement::Elbow,
        ),
        Err(LoopError::Underdetermined { unknowns: 21, .. })
    ));
    assert_eq!(sensor::<1>(Arrangement::Elbow).unknowns(), 18);
}

/// A smooth trajectory: motor angles and tip slopes as sines.
fn traj(t: f64) -> (JointReadings, JointReadings, JointReadings) {
    let w = [2.0 * PI * 3.0, 2.0 * PI * 2.25, 2.0 * PI * 3.6];
    let wt = 2.0 * PI * 40.0;
    let (mut x, mut v, mut a) = Default::default();
    let set = |x: &mut JointReadings, v: &mut JointReadings, a: &mut JointReadings| {
        for i in 0..3 {
            let (s, c) = (w[i] * t).sin_cos();
            x.motor[i] = 0.4 * s;
            v.motor[i] = 0.4 * w[i] * c;
            a.motor[i] = -0.4 * w[i] * w[i] * s;
            let ph = i as f64;
            let (s, c) = (wt * t + ph).sin_cos();
            x.tip_slope[i] = 0.03 * s;
            v.tip_slope[i] = 0.03 * wt * c;
            a.tip_slope[i] = -0.03 * wt * wt * s;
        }
    };
    set(&mut x, &mut v, &mut a);
    (x, v, a)
}

#[test]
fn rates_and_accelerations_match_central_differences() {
    let h = 1e-5;
    for t in [0.013, 0.21, 0.377] {
        let mut s = sensor::<1>(Arrangement::RootTangentSlope);
        let est = |s: &mut LoopSensor<1>, t: f64| {
            let (x, v, a) = traj(t);
            s.estimate(&x, &v, &a).unwrap()
        };
        let e0 = est(&mut s, t);
        let ep = est(&mut s, t + h);
        let em = est(&mut s, t - h);
        let fd_v = (ep.tcp - em.tcp) / (2.0 * h);
        let fd_a = (ep.tcp - e0.tcp * 2.0 + em.tcp) / (h * h);
        let sv = e0.tcp_rate.amax();
        assert!(
            (e0.tcp_rate - fd_v).amax() < 1e-5 * sv,
            "v {} vs {fd_v}",
            e0.tcp_rate
        );
        assert!(
            (e0.tcp_acc - fd_a).amax() < 1e-3 * e0.tcp_acc.amax(),
            "a {} vs {fd_a}",
            e0.tcp_acc
        );
        for i in 0..3 {
            let dv = (ep.deflection[i] - em.deflection[i]) / (2.0 * h);
            let da = (ep.deflection[i] - 2.0 * e0.deflection[i] + em.deflection[i]) / (h * h);
            assert!(
                (e0.deflection_rate[i] - dv).abs() < 1e-5 * dv.abs().max(1e-3),
                "{} vs {dv}",
                e0.deflection_rate[i]
            );
            assert!(
                (e0.deflection_acc[i] - da).abs() < 1e-3 * da.abs().max(1.0),
                "{} vs {da}",
                e0.deflection_acc[i]
            );
        }
    }
}

#[test]
fn bad_input_is_refused_and_the_state_kept() {
    let g = DeltaGeometry::paper();
    assert!(matches!(
        LoopSensor::new(
            g,
            LinkShape::<2>::pinned_pinned(L).unwrap(),
            Arrangement::PlatformJoint
        ),
        Err(LoopError::Underdetermined { .. })
    ));
    assert!(matches!(
        LoopSensor::new(
            g,
            LinkShape::<2>::pinned_pinned(L).unwrap(),
            Arrangement::RootTangentSlope
        ),
        Err(LoopError::Underdetermined { .. })
    ));
    assert!(matches!(
        LoopSensor::new(
            g,
            LinkShape::<1>::pinned_pinned(0.3).unwrap(),
            Arrangement::PlatformJoint
        ),
        Err(LoopError::InvalidParameter { .. })
    ));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(LinkShape::<1>::pinned_pinned(bad).is_err());
    }
    let mut s = sensor::<1>(Arrangement::PlatformJoint);
    let zero = JointReadings::default();
    let mut r = JointReadings::default();
    let p0 = g.forward([0.0; 3]).unwrap();
    let pa = g.passive_angles([0.0; 3], [0.0; 3], &p0).unwrap();
    r.platform = [0, 1, 2].map(|i| pa[i].q_na);
    let good = s.estimate(&r, &zero, &zero).unwrap();
    let mut nan = r;
    nan.platform[1] = f64::NAN;
    assert!(matches!(
        s.estimate(&nan, &zero, &zero),
        Err(LoopError::NonFinite { .. })
    ));
    let mut nan_rate = zero;
    nan_rate.motor[2] = f64::INFINITY;
    assert!(matches!(
        s.estimate(&r, &nan_rate, &zero),
        Err(LoopError::NonFinite { .. })
    ));
    // A reading no robot can produce (platform joint 1 rad off): an error, never a NaN.
    let mut wild = r;
    wild.platform[0] += 1.0;
    match s.estimate(&wild, &zero, &zero) {
        Err(LoopError::NotConverged { .. } | LoopError::Singular) => {}
        Ok(e) => assert!(e.tcp.iter().all(|v| v.is_finite()) && e.residual < 1e-9),
        Err(e) => panic!("unexpected {e}"),
    }
    s.reset();
    // The failed cycles left the state alone: the same reading gives the same answer.
    let again = s.estimate(&r, &zero, &zero).unwrap();
    assert!((again.tcp - good.tcp).amax() < 1e-14);
    assert_eq!(again.deflection, good.deflection);
}
