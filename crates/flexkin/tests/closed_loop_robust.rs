//! The closed-loop sensor as a controller uses it (issue 17): convergence that cannot stall,
//! the failure contract (typed error, state kept, hold-and-mark, recovery without `reset`),
//! the conditioning estimate against an independent SVD, encoder faults injected into a run,
//! and property tests over random consistent and inconsistent readings.
//!
//! Runs are synthetic robots of the sensor's own model: arrangement C's solution for motor
//! sines and a 43 Hz tip-slope oscillation (the pinned-pinned f1) gives every joint angle the
//! other arrangements read, so the truth is known exactly.
#![allow(clippy::needless_range_loop)]

use flexkin::closed_loop::{
    Arrangement, COAST_SAMPLES, JointReadings, LinkShape, LoopError, LoopOptions, LoopSensor,
    RESIDUAL_FLOOR, SampleStatus,
};
use flexkin::delta::DeltaGeometry;
use std::f64::consts::PI;

type Cycle = (JointReadings, JointReadings, JointReadings);

/// A consistent run: motor angles `amp sin(2π f t)`, tip slopes `slope sin(2π 43 t + i)`, all
/// readings from arrangement C's solution. Returns the cycles and the true deflections.
fn run(n: usize, amp: f64, slope: f64) -> (Vec<Cycle>, Vec<[f64; 3]>) {
    let f = [3.0, 2.25, 3.6];
    let wf = 2.0 * PI * 43.0;
    let g = DeltaGeometry::paper();
    let mut c = sensor::<1>(Arrangement::RootTangentSlope);
    let mut out = Vec::with_capacity(n);
    let mut truth = Vec::with_capacity(n);
    for s in 0..n {
        let t = s as f64 * 1e-3;
        let (mut x, mut v, mut a) = Cycle::default();
        for i in 0..3 {
            let w = 2.0 * PI * f[i];
            let (sn, cs) = (w * t).sin_cos();
            x.motor[i] = amp * sn;
            v.motor[i] = amp * w * cs;
            a.motor[i] = -amp * w * w * sn;
            let (sn, cs) = (wf * t + i as f64).sin_cos();
            x.tip_slope[i] = slope * sn;
            v.tip_slope[i] = slope * wf * cs;
            a.tip_slope[i] = -slope * wf * wf * sn;
        }
        let e = c.estimate(&x, &v, &a).expect("trajectory");
        for i in 0..3 {
            x.platform[i] = e.joints[i][3];
            x.elbow[i] = e.joints[i][0];
            // Rates of the implied readings: φ̇ = q̇_a + q̇_na is not returned; central
            // differences below fill them.
        }
        out.push((x, v, a));
        truth.push(e.deflection);
        let _ = g;
    }
    // Rates and accelerations of the implied readings (φ, q_na) by central differences of the
    // exact solutions (second order, 1 ms): the sensor's positions do not depend on them.
    for s in 1..n - 1 {
        for i in 0..3 {
            let (p0, p1, p2) = (out[s - 1].0, out[s].0, out[s + 1].0);
            out[s].1.platform[i] = (p2.platform[i] - p0.platform[i]) / 2e-3;
            out[s].2.platform[i] = (p2.platform[i] - 2.0 * p1.platform[i] + p0.platform[i]) / 1e-6;
            out[s].1.elbow[i] = (p2.elbow[i] - p0.elbow[i]) / 2e-3;
            out[s].2.elbow[i] = (p2.elbow[i] - 2.0 * p1.elbow[i] + p0.elbow[i]) / 1e-6;
        }
    }
    (out, truth)
}

fn sensor<const K: usize>(arr: Arrangement) -> LoopSensor<K> {
    let g = DeltaGeometry::paper();
    LoopSensor::new(
        g,
        LinkShape::<K>::pinned_pinned(g.lower_arm()).unwrap(),
        arr,
    )
    .unwrap()
}

fn max_err(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

#[test]
fn a_step_tolerance_below_round_off_ends_at_the_residual_floor() {
    // With tolerances no step can meet, the old iteration could only fail; now every cycle of
    // a square arrangement stops at the residual floor with the same solution.
    let (cycles, truth) = run(60, 0.5, 0.03);
    let mut opts = LoopOptions::default();
    opts.position_tolerance = 1e-30;
    opts.angle_tolerance = 1e-30;
    for arr in [Arrangement::PlatformJoint, Arrangement::RootTangentSlope] {
        let mut tight = sensor::<1>(arr).with_options(opts).unwrap();
        let mut normal = sensor::<1>(arr);
        for (k, (x, v, a)) in cycles.iter().enumerate() {
            let e = tight
                .estimate(x, v, a)
                .unwrap_or_else(|e| panic!("{arr:?} {k}: {e}"));
            let n = normal.estimate(x, v, a).unwrap();
            assert!(e.quality.at_residual_floor, "{arr:?} {k}: {:?}", e.quality);
            assert!(e.residual <= RESIDUAL_FLOOR);
            assert!(e.quality.residual_position <= RESIDUAL_FLOOR * 0.4);
            assert!(max_err(&e.deflection, &n.deflection) < 1e-12);
            assert!(max_err(&e.deflection, &truth[k]) < 1e-11, "{arr:?} {k}");
        }
    }
}

#[test]
fn the_warm_factor_is_refreshed_before_giving_up() {
    // One warm iteration cannot solve a bent pose from the rigid start; the full-Newton phase
    // (same cap) then runs, and with a cap of 4 the cycle converges on fresh factors.
    let (cycles, truth) = run(3, 0.4, 0.03);
    let mut opts = LoopOptions::default();
    opts.max_iterations = 4;
    let mut s = sensor::<1>(Arrangement::PlatformJoint)
        .with_options(opts)
        .unwrap();
    let (x, v, a) = &cycles[0];
    let e = s.estimate(x, v, a).unwrap();
    assert!(e.quality.refreshes >= 1, "{:?}", e.quality);
    assert!(max_err(&e.deflection, &truth[0]) < 1e-11);
    // A cap of 1 cannot: the typed error counts both phases' iterations.
    opts.max_iterations = 1;
    let mut s = sensor::<1>(Arrangement::PlatformJoint)
        .with_options(opts)
        .unwrap();
    match s.estimate(x, v, a) {
        Err(LoopError::NotConverged { iterations, step }) => {
            assert_eq!(iterations, 2);
            assert!(step.is_finite());
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_condition_estimate_is_stable_and_orders_the_arrangements() {
    // (Against an independent SVD: the module's unit test.) The public contract: finite, ≥ 1,
    // smooth from cycle to cycle on a smooth run, and larger for A than for B2 at the same
    // poses (B2 observes the modes through two encoders per link).
    let (cycles, _) = run(200, 0.5, 0.03);
    let mut a = sensor::<1>(Arrangement::PlatformJoint);
    let mut b = sensor::<2>(Arrangement::PlatformAndElbow);
    let mut prev = None::<f64>;
    for (x, v, acc) in &cycles {
        let ea = a.estimate(x, v, acc).unwrap();
        let eb = b.estimate(x, v, acc).unwrap();
        let (ka, kb) = (ea.quality.condition, eb.quality.condition);
        assert!(ka.is_finite() && ka >= 1.0 && kb >= 1.0);
        assert!(ka > kb, "A {ka} B2 {kb}");
        if let Some(p) = prev {
            assert!((ka / p - 1.0).abs() < 0.05, "{p} -> {ka}");
        }
        prev = Some(ka);
    }
}

#[test]
fn a_failed_cycle_is_held_and_a_later_good_one_recovers_without_reset() {
    let (cycles, truth) = run(80, 0.5, 0.03);
    for arr in [
        Arrangement::PlatformJoint,
        Arrangement::PlatformAndElbow,
        Arrangement::RootTangentSlope,
    ] {
        let mut s = sensor::<1>(arr);
        let mut statuses = Vec::new();
        let mut last_good = None;
        for (k, (x, v, a)) in cycles.iter().enumerate() {
            let mut x = *x;
            if (30..33).contains(&k) {
                // Garbage on every channel of link 2: a reading no robot produces.
                x.platform[1] += 0.8;
                x.elbow[1] -= 0.6;
                x.tip_slope[1] += 0.5;
            }
            let (e, st) = s.estimate_or_hold(&x, v, a).unwrap();
            assert!(
                e.deflection
                    .iter()
                    .chain(e.tcp.iter())
                    .all(|v| v.is_finite())
            );
            if let SampleStatus::Held(err) = st {
                assert_eq!(
                    Some(e),
                    last_good,
                    "{arr:?} {k}: held estimate must be the last good"
                );
                assert!(!matches!(err, LoopError::NonFinite { .. }));
            } else {
                last_good = Some(e);
                assert!(
                    max_err(&e.deflection, &truth[k]) < 1e-10,
                    "{arr:?} {k} {st:?}"
                );
            }
            statuses.push(st);
        }
        assert!(
            matches!(statuses[30], SampleStatus::Held(_)),
            "{arr:?} {:?}",
            statuses[30]
        );
        // Recovery: the prediction coasts over at most COAST_SAMPLES failed cycles (refusing
        // what it cannot explain), then the sensor re-acquires from a cold start.
        let first_good = 33
            + statuses[33..]
                .iter()
                .position(|s| !matches!(s, SampleStatus::Held(_)))
                .unwrap();
        assert!(first_good <= 30 + 3 + COAST_SAMPLES, "{arr:?} {first_good}");
        assert!(
            statuses[first_good..]
                .iter()
                .all(|s| !matches!(s, SampleStatus::Held(_)))
        );
        assert!(
            matches!(statuses[79], SampleStatus::Ok),
            "{arr:?} {:?}",
            statuses[79]
        );
    }
}

#[test]
fn a_solution_far_from_the_prediction_is_refused_as_a_branch_jump() {
    // The check can fail: with a jump tolerance below the extrapolation error of a 43 Hz
    // oscillation every checked cycle is refused, typed, and the state kept.
    let (cycles, _) = run(10, 0.5, 0.03);
    let mut opts = LoopOptions::default();
    opts.jump_tolerance = 1e-12;
    let mut s = sensor::<1>(Arrangement::PlatformJoint)
        .with_options(opts)
        .unwrap();
    let mut statuses = Vec::new();
    for (x, v, a) in &cycles {
        statuses.push(s.estimate_or_hold(x, v, a).unwrap().1);
    }
    // Three cycles build the history; the first checked one is refused as a jump; the held
    // ones after it are refused too (jump, or innovation once the coast drifts).
    assert!(statuses[..3].iter().all(|s| *s == SampleStatus::Unchecked));
    match statuses[3] {
        SampleStatus::Held(LoopError::BranchJump { distance }) => {
            assert!(distance > 1e-12 && distance < 1e-2, "{distance}")
        }
        other => panic!("{other:?}"),
    }
    assert!(
        statuses[4..4 + COAST_SAMPLES]
            .iter()
            .all(|s| matches!(s, SampleStatus::Held(_))),
        "{statuses:?}"
    );
    // Then it re-acquires from a cold start, unchecked: reported, not silent.
    assert_eq!(statuses[4 + COAST_SAMPLES], SampleStatus::Unchecked);
}
