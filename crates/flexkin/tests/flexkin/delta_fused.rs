//! `DeltaGeometry::forward_flex_velocity` (the fused closed-form FK + TCP velocity of the
//! online cycle) against the two-step path it replaces (`forward_flex` then
//! `DeltaPose::tcp_velocity`), against central finite differences of `forward_flex` (an
//! independent truth for the velocity), and for the same errors.
#![allow(clippy::needless_range_loop)] // index loops over the three arms

use std::f64::consts::PI;

use flexkin::delta::{DeltaError, DeltaGeometry};
use nalgebra::Vector3;

const BETA: [f64; 3] = [0.0, 2.0 * PI / 3.0, 4.0 * PI / 3.0];

/// Deterministic uniform numbers in [−1, 1) (64-bit LCG, top 53 bits).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
    fn v3(&mut self, scale: f64) -> [f64; 3] {
        [
            scale * self.next(),
            scale * self.next(),
            scale * self.next(),
        ]
    }
}

fn same_kind(a: &DeltaError, b: &DeltaError) -> bool {
    core::mem::discriminant(a) == core::mem::discriminant(b)
}

/// Compares the fused and the two-step path on `count` random states; returns how many were
/// regular (both succeeded) and how many were errors (both failed the same way).
fn compare(
    g: &DeltaGeometry,
    rng: &mut Lcg,
    count: usize,
    q_span: f64,
    d_span: f64,
) -> (usize, usize) {
    let (mut ok, mut err) = (0, 0);
    for _ in 0..count {
        let q = rng.v3(q_span).map(|x| x + 0.3);
        let d = rng.v3(d_span);
        let qd = rng.v3(20.0);
        let dd = rng.v3(2.0);
        let two_step = g
            .forward_flex(q, d)
            .and_then(|pose| pose.tcp_velocity(g, qd, dd).map(|v| (pose, v)));
        let fused = g.forward_flex_velocity(q, d, qd, dd);
        match (two_step, fused) {
            (Ok((p1, v1)), Ok((p2, v2))) => {
                // The pose is computed by the same expressions: equal to round-off.
                assert!((p1.p - p2.p).amax() <= 1e-15, "{q:?} {d:?}");
                for i in 0..3 {
                    assert!((p1.chords[i] - p2.chords[i]).amax() <= 1e-15);
                }
                assert_eq!(p1.delta, p2.delta);
                // The velocity is the same quantity by a different expansion: compare at
                // round-off relative to the size of its terms |J_q||q̇| + |J_δ||δ̇|.
                let j = p1.jacobians(g).unwrap();
                let scale = j.jq.abs() * Vector3::from(qd.map(f64::abs))
                    + j.jdelta.abs() * Vector3::from(dd.map(f64::abs));
                let dv = v1 - v2;
                for k in 0..3 {
                    assert!(
                        dv[k].abs() <= 1e-12 * scale.amax(),
                        "q {q:?} d {d:?}: {v1:?} vs {v2:?} (scale {scale:?})"
                    );
                }
                // And the fused pose works with the rest of the API.
                let v3 = p2.tcp_velocity(g, qd, dd).unwrap();
                assert!((v3 - v1).amax() <= 1e-12 * scale.amax());
                ok += 1;
            }
            (Err(e1), Err(e2)) => {
                assert!(same_kind(&e1, &e2), "{q:?} {d:?}: {e1} vs {e2}");
                err += 1;
            }
            (a, b) => panic!("q {q:?} d {d:?}: two-step {a:?}, fused {b:?}"),
        }
    }
    (ok, err)
}

#[test]
fn fused_equals_two_step_over_the_workspace() {
    let mut rng = Lcg(7);
    let g = DeltaGeometry::paper();
    // Motor angles 0.3 ± 1.2 rad and deflections up to ±2 cm: all regular.
    let (ok, _) = compare(&g, &mut rng, 20_000, 1.2, 0.02);
    assert!(ok > 19_000, "{ok}");
    // A coarser tolerance makes singular states common: both paths must refuse the same ones.
    let g = g.with_singular_tolerance(0.3).unwrap();
    let (ok, err) = compare(&g, &mut rng, 20_000, 1.5, 0.02);
    assert!(ok > 1000 && err > 1000, "{ok} {err}");
    // Short links: the spheres often miss.
    let g = DeltaGeometry::new(0.1, 0.15, 0.2, 0.04, BETA).unwrap();
    let (ok, err) = compare(&g, &mut rng, 20_000, 1.5, 0.02);
    assert!(ok > 1000 && err > 1000, "{ok} {err}");
}

#[test]
fn fused_velocity_matches_finite_differences() {
    let mut rng = Lcg(11);
    let g = DeltaGeometry::paper();
    let h = 1e-6;
    for _ in 0..500 {
        let q = rng.v3(1.0).map(|x| x + 0.3);
        let d = rng.v3(0.02);
        let qd = rng.v3(10.0);
        let dd = rng.v3(1.0);
        let (pose, v) = g.forward_flex_velocity(q, d, qd, dd).unwrap();
        let at = |s: f64| {
            let qs = [0, 1, 2].map(|i| q[i] + s * qd[i]);
            let ds = [0, 1, 2].map(|i| d[i] + s * dd[i]);
            g.forward_flex(qs, ds).unwrap().p
        };
        let fd = (at(h) - at(-h)) / (2.0 * h);
        // Truncation O(h² p''') ~ 1e-10 m/s, round-off ~ 1e-16 · 0.5 m / 1e-6 s ~ 1e-10 m/s.
        assert!(
            (fd - v).amax() <= 1e-7 * v.amax().max(1.0),
            "{q:?}: {v:?} vs {fd:?}"
        );
        assert_eq!(pose.p, at(0.0));
    }
}

#[test]
fn fused_errors() {
    let g = DeltaGeometry::paper();
    let nf = |e: DeltaError| matches!(e, DeltaError::NonFinite { .. });
    let z = [0.0; 3];
    assert!(nf(g
        .forward_flex_velocity([0.0, f64::NAN, 0.0], z, z, z)
        .unwrap_err()));
    assert!(nf(g
        .forward_flex_velocity(z, [f64::INFINITY, 0.0, 0.0], z, z)
        .unwrap_err()));
    assert!(nf(g
        .forward_flex_velocity(z, z, [f64::NAN, 0.0, 0.0], z)
        .unwrap_err()));
    assert!(nf(g
        .forward_flex_velocity(z, z, z, [0.0, 0.0, f64::NEG_INFINITY])
        .unwrap_err()));
    // Overflowing deflections or rates: an error or a finite result, never NaN.
    for d in [[1e200, 0.0, 0.0], [1e200; 3], [0.0, -1e160, 0.0]] {
        assert!(g.forward_flex_velocity(z, d, z, z).is_err(), "{d:?}");
    }
    for r in [1e307, 1e308, -1e300] {
        let out = g.forward_flex_velocity(z, z, [r, r, 0.0], [r, 0.0, 0.0]);
        assert!(
            out.is_err() || out.is_ok_and(|(_, v)| v.iter().all(|x| x.is_finite())),
            "{r}"
        );
    }
    // The coplanar direct singularity of a short-link robot (see delta_errors.rs): at q* the
    // spheres touch in the centres' plane, just above it they miss.
    let short = DeltaGeometry::new(0.1, 0.15, 0.2, 0.04, BETA).unwrap();
    let qs = (14.0f64 / 15.0).acos();
    assert!(matches!(
        short
            .forward_flex_velocity([qs; 3], z, [1.0, 0.0, 0.0], z)
            .unwrap_err(),
        DeltaError::Singular { .. }
    ));
    assert_eq!(
        short
            .forward_flex_velocity([qs - 1e-3; 3], z, z, z)
            .unwrap_err(),
        DeltaError::NoIntersection
    );
    assert!(short.forward_flex_velocity([qs + 1e-3; 3], z, z, z).is_ok());
}
