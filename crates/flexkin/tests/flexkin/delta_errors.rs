//! Typed errors of the Delta kinematics: invalid geometry, non-finite
//! inputs, unreachable poses at the workspace boundary, no intersection, and singularities at
//! configurations known to be singular.
#![allow(clippy::needless_range_loop)] // index loops over the three arms

use std::f64::consts::PI;

use flexkin::delta::{DeltaError, DeltaGeometry, NewtonOptions};
use nalgebra::Vector3;

const BETA: [f64; 3] = [0.0, 2.0 * PI / 3.0, 4.0 * PI / 3.0];

#[test]
fn invalid_geometry_is_rejected() {
    for (a, l1, l2, r) in [
        (0.0, 0.15, 0.4, 0.04),
        (0.1, -0.15, 0.4, 0.04),
        (0.1, 0.15, f64::NAN, 0.04),
        (0.1, 0.15, 0.4, f64::INFINITY),
    ] {
        let e = DeltaGeometry::new(a, l1, l2, r, BETA).unwrap_err();
        assert!(matches!(e, DeltaError::InvalidGeometry { .. }), "{e}");
    }
    for beta in [[0.0, 0.0, 1.0], [0.0, 2.0, f64::NAN], [0.0, 2.0 * PI, 3.0]] {
        let e = DeltaGeometry::new(0.1, 0.15, 0.4, 0.04, beta).unwrap_err();
        assert!(
            matches!(
                e,
                DeltaError::InvalidGeometry {
                    parameter: "beta",
                    ..
                }
            ),
            "{e}"
        );
    }
    for tol in [0.0, -1.0, 1.0, f64::NAN] {
        assert!(DeltaGeometry::paper().with_singular_tolerance(tol).is_err());
    }
}

#[test]
fn non_finite_inputs_are_rejected() {
    let g = DeltaGeometry::paper();
    let nf = |e: DeltaError| matches!(e, DeltaError::NonFinite { .. });
    assert!(nf(g.forward([0.0, f64::NAN, 0.0]).unwrap_err()));
    assert!(nf(g
        .forward_flex([0.0; 3], [f64::INFINITY, 0.0, 0.0])
        .unwrap_err()));
    assert!(nf(g
        .forward_flex([f64::INFINITY, f64::NEG_INFINITY, 0.0], [0.0; 3])
        .unwrap_err()));
    assert!(nf(g
        .inverse(&Vector3::new(0.0, f64::NAN, -0.3))
        .unwrap_err()));
    let p = g.forward([0.0; 3]).unwrap();
    assert!(nf(g
        .passive_angles([0.0; 3], [0.0, 0.0, f64::NAN], &p)
        .unwrap_err()));
    assert!(nf(g.link_chords([f64::NAN; 3], &p).unwrap_err()));
    assert!(nf(g
        .forward_flex_newton([0.0; 3], [f64::NAN; 3], &NewtonOptions::default())
        .unwrap_err()));
    let pose = g.forward_flex([0.0; 3], [0.0; 3]).unwrap();
    assert!(nf(pose
        .tcp_velocity(&g, [f64::NAN, 0.0, 0.0], [0.0; 3])
        .unwrap_err()));
    assert!(nf(pose
        .tcp_acceleration(&g, [0.0; 3], [0.0; 3], [0.0; 3], [f64::NAN; 3])
        .unwrap_err()));
    assert!(nf(pose
        .motor_rates(&g, &Vector3::new(f64::NAN, 0.0, 0.0), [0.0; 3])
        .unwrap_err()));
}

/// The fully stretched configuration: every upper arm and lower link aligned, the platform
/// straight below the base centre at distance L + l_T = 0.55 m from each shoulder, with the
/// shoulder–joint horizontal offset a − r = 0.06 m, so z* = −√(0.55² − 0.06²). It is the
/// workspace boundary and an inverse (serial) singularity.
#[test]
fn fully_stretched_arms_boundary_and_inverse_singularity() {
    let g = DeltaGeometry::paper();
    let z_star = -(0.55f64 * 0.55 - 0.06 * 0.06).sqrt();
    // 1 nm beyond: unreachable.
    let e = g
        .inverse(&Vector3::new(0.0, 0.0, z_star - 1e-9))
        .unwrap_err();
    assert_eq!(e, DeltaError::Unreachable { arm: 0 });
    // 1e-14 m inside: reachable, and the upper arm–link angle is ≈ √(2·0.55·1e-14 / (0.15·0.4))
    // ≈ 4e-7 rad, below the 1e-6 tolerance: the inverse velocity map is singular.
    let p = Vector3::new(0.0, 0.0, z_star + 1e-14);
    let q = g.inverse(&p).unwrap();
    let pose = g.pose(q, [0.0; 3], &p).unwrap();
    let s = pose.singularity(&g);
    for m in s.inverse {
        assert!(m < 1e-6, "{s:?}");
    }
    // Not a direct singularity: each unit chord tilts from the vertical by sin θ = 0.06/0.55,
    // so |det| = (3√3/2) sin²θ cos θ (the home-pose derivation of delta_diff.rs) ≈ 0.031.
    let (st, ct) = (0.06 / 0.55, -z_star / 0.55);
    let direct = 1.5 * 3f64.sqrt() * st * st * ct;
    // (1e-6: the link is 4e-7 rad off the upper arm's line, which tilts the chord by ~1e-7.)
    assert!((s.direct - direct).abs() < 1e-6, "{s:?} vs {direct}");
    let e = pose
        .motor_rates(&g, &Vector3::new(0.0, 0.0, -0.1), [0.0; 3])
        .unwrap_err();
    assert!(
        matches!(e, DeltaError::Singular { measure, tolerance } if measure < tolerance),
        "{e}"
    );
    // The forward map is still regular there: the TCP velocity exists.
    assert!(pose.tcp_velocity(&g, [1.0, 0.0, 0.0], [0.0; 3]).is_ok());
    // An unreachable pose off the axis names the arm that cannot reach it (arm 1 lies toward −x).
    let e = g.inverse(&Vector3::new(0.45, 0.0, -0.3)).unwrap_err();
    assert!(matches!(e, DeltaError::Unreachable { arm: 1 | 2 }), "{e}");
}

/// A direct (parallel) singularity with a short lower link, l_T = 0.2 m (other dimensions as in
/// Table 1). With equal motor angles q the sphere centres form an equilateral triangle of
/// circumradius (a − r) + L cos q around the axis; at cos q* = (0.2 − 0.06)/0.15 = 14/15 it equals
/// l_T, the spheres touch in the plane of the centres, the three links are coplanar (horizontal)
/// and the platform gains a degree of freedom.
#[test]
fn coplanar_links_direct_singularity() {
    let g = DeltaGeometry::new(0.1, 0.15, 0.2, 0.04, BETA).unwrap();
    let qs = (14.0f64 / 15.0).acos();
    // exactly at the singularity: FK reports it
    let e = g.forward([qs; 3]).unwrap_err();
    assert!(matches!(e, DeltaError::Singular { .. }), "{e}");
    // arms slightly up (larger circumradius than l_T): no assembly
    assert_eq!(
        g.forward([qs - 1e-3; 3]).unwrap_err(),
        DeltaError::NoIntersection
    );
    // slightly down: regular, platform below the centres' plane
    let p = g.forward([qs + 1e-3; 3]).unwrap();
    assert!(p.z < -0.15 * (qs + 1e-3).sin());
    // the singular state itself (platform on the axis at the elbows' height): Jacobian refused
    let p_sing = Vector3::new(0.0, 0.0, -0.15 * qs.sin());
    let pose = g.pose([qs; 3], [0.0; 3], &p_sing).unwrap();
    assert!(pose.singularity(&g).direct < 1e-12);
    assert!(matches!(
        pose.jacobians(&g).unwrap_err(),
        DeltaError::Singular { .. }
    ));
    assert!(matches!(
        pose.tcp_velocity(&g, [1.0, 0.0, 0.0], [0.0; 3])
            .unwrap_err(),
        DeltaError::Singular { .. }
    ));
    // the tolerance is dimensionless: the same robot scaled ×10 is singular at the same angles
    let g10 = DeltaGeometry::new(1.0, 1.5, 2.0, 0.4, BETA).unwrap();
    assert!(matches!(
        g10.forward([qs; 3]).unwrap_err(),
        DeltaError::Singular { .. }
    ));
    assert!(g10.forward([qs + 1e-3; 3]).is_ok());
}

/// Links shorter than the spread of the elbows: no intersection. With a = 0.3, L = 0.15,
/// r = 0.04 and q = 0 the sphere centres lie on a circle of radius a − r + L = 0.41 m, beyond the
/// lower-link length l_T = 0.1 m.
#[test]
fn short_links_no_intersection() {
    // Paper robot with the arms raised (q = −π/2: centres at radius 0.06, z = 0.15): reachable.
    assert!(DeltaGeometry::paper().forward([-PI / 2.0; 3]).is_ok());
    let short = DeltaGeometry::new(0.3, 0.15, 0.1, 0.04, BETA).unwrap();
    assert_eq!(
        short.forward([0.0; 3]).unwrap_err(),
        DeltaError::NoIntersection
    );
}

#[test]
fn newton_reports_non_convergence() {
    let g = DeltaGeometry::paper();
    let opts = NewtonOptions {
        max_iterations: 1,
        ..NewtonOptions::default()
    };
    let e = g
        .forward_flex_newton([0.4, -0.3, 0.2], [0.02; 3], &opts)
        .unwrap_err();
    assert!(
        matches!(e, DeltaError::NotConverged { iterations: 1, .. }),
        "{e}"
    );
}

#[test]
fn errors_display_and_are_std_errors() {
    let errs = [
        DeltaError::InvalidGeometry {
            parameter: "x",
            value: 1.0,
        },
        DeltaError::NonFinite { argument: "q" },
        DeltaError::Unreachable { arm: 2 },
        DeltaError::NoIntersection,
        DeltaError::Singular {
            measure: 1e-8,
            tolerance: 1e-6,
        },
        DeltaError::NotConverged {
            iterations: 3,
            residual: 1.0,
        },
    ];
    for e in errs {
        let b: Box<dyn std::error::Error> = Box::new(e);
        assert!(!b.to_string().is_empty());
    }
}

#[test]
fn arm_index_out_of_range_is_an_error() {
    let g = DeltaGeometry::paper();
    let p = Vector3::new(0.0, 0.0, -0.3);
    assert_eq!(
        g.arm_frame(3).unwrap_err(),
        DeltaError::NoSuchArm { arm: 3 }
    );
    assert_eq!(g.shoulder(7).unwrap_err(), DeltaError::NoSuchArm { arm: 7 });
    assert_eq!(
        g.elbow(3, 0.0).unwrap_err(),
        DeltaError::NoSuchArm { arm: 3 }
    );
    assert_eq!(
        g.platform_joint(3, &p).unwrap_err(),
        DeltaError::NoSuchArm { arm: 3 }
    );
    assert_eq!(
        g.link_frame(3, 0.0, 0.0, 0.0).unwrap_err(),
        DeltaError::NoSuchArm { arm: 3 }
    );
    assert_eq!(
        g.link_end(3, 0.0, 0.0, 0.0, 0.0).unwrap_err(),
        DeltaError::NoSuchArm { arm: 3 }
    );
    assert!(matches!(
        g.elbow(0, f64::NAN).unwrap_err(),
        DeltaError::NonFinite { .. }
    ));
    // the valid ones agree with the definitions of the module docs
    let (s, c) = (2.0 * PI / 3.0).sin_cos();
    assert!((g.shoulder(1).unwrap() - Vector3::new(0.1 * c, 0.1 * s, 0.0)).amax() < 1e-16);
    let e = g.elbow(1, 0.3).unwrap();
    let h = 0.1 + 0.15 * 0.3f64.cos();
    assert!((e - Vector3::new(h * c, h * s, -0.15 * 0.3f64.sin())).amax() < 1e-16);
}

/// Finite but absurd inputs that overflow intermediate results give an error, never a NaN.
#[test]
fn overflowing_inputs_give_errors_not_nan() {
    let g = DeltaGeometry::paper();
    for d in [[1e200, 0.0, 0.0], [1e200; 3], [0.0, -1e160, 0.0]] {
        assert!(g.forward_flex([0.0; 3], d).is_err(), "{d:?}");
        assert!(
            g.forward_flex_newton([0.0; 3], d, &NewtonOptions::default())
                .is_err()
        );
    }
    assert!(
        g.forward([1e300, 1e300, 1e300])
            .is_ok_and(|p| p.iter().all(|v| v.is_finite()))
    );
    assert!(g.inverse(&Vector3::new(1e200, 0.0, -0.3)).is_err());
    assert!(g.inverse(&Vector3::new(0.0, 0.0, -1e300)).is_err());
    let pose = g.forward_flex([0.0; 3], [0.0; 3]).unwrap();
    let fin = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
    for r in [1e307, 1e308, -1e300] {
        let v = pose.tcp_velocity(&g, [r, r, 0.0], [0.0; 3]);
        assert!(v.is_err() || fin(&v.unwrap()), "{r}");
    }
    let a = pose.tcp_acceleration(&g, [1e160, 0.0, 0.0], [0.0; 3], [0.0; 3], [0.0; 3]);
    assert!(a.is_err() || a.is_ok_and(|(v, a)| fin(&v) && fin(&a)));
    assert!(
        pose.motor_rates(&g, &Vector3::new(1e308, 1e308, 1e308), [0.0; 3])
            .is_err()
    );
    assert!(
        g.pose([0.0; 3], [0.0; 3], &Vector3::new(1e200, 0.0, 0.0))
            .is_err()
    );
    let pa = g.passive_angles([0.0; 3], [0.0; 3], &Vector3::new(1e300, 1e300, 0.0));
    assert!(
        pa.is_err()
            || pa
                .unwrap()
                .iter()
                .all(|a| a.q_na.is_finite() && a.alpha.is_finite())
    );
}

/// An inextensible link's tip cannot move its own length or more off the root tangent, but
/// eq. 42's sphere radius `√(l_T² + δ²)` takes any `δ`: found by a probe of the C ABI, whose
/// paper sensor (`δ = g θ`, g = 0.2 m/rad) turned tip slopes of ±20 rad into δ = 4 m on a
/// 0.4 m link and returned OK with a TCP 4 m below the base. Refused now, naming the arm,
/// by the position and the velocity forms alike.
#[test]
fn a_deflection_of_the_link_length_or_more_is_refused() {
    let g = DeltaGeometry::paper();
    let l = g.lower_arm();
    let q = [0.1, -0.05, 0.2];
    assert!(g.forward_flex(q, [0.0, 0.02, -0.03]).is_ok());
    for (arm, d) in [(0, l), (1, -l), (2, 10.0 * l)] {
        let mut delta = [0.0; 3];
        delta[arm] = d;
        for r in [
            g.forward_flex(q, delta).map(|_| ()),
            g.forward_flex_velocity(q, delta, [0.0; 3], [0.0; 3])
                .map(|_| ()),
        ] {
            match r {
                Err(DeltaError::DeflectionTooLarge {
                    arm: a,
                    deflection,
                    limit,
                }) => {
                    assert_eq!((a, deflection, limit), (arm, d, l));
                }
                other => panic!("arm {arm}, δ = {d}: {other:?}"),
            }
        }
    }
    let e = g.forward_flex(q, [0.0, 0.0, 4.0]).unwrap_err().to_string();
    assert!(e.contains("arm 2") && e.contains("4"), "{e}");
}
