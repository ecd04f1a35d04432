//! The closed-loop sensor as a controller uses it: convergence that cannot stall,
//! the failure contract (typed error, state kept, hold-and-mark, recovery without `reset`),
//! the conditioning estimate against an independent SVD, encoder faults injected into a run,
//! and property tests over random consistent and inconsistent readings.
//!
//! Runs are synthetic robots of the sensor's own model: arrangement C's solution for motor
//! sines and a 43 Hz tip-slope oscillation (the pinned-pinned f1) gives every joint angle the
//! other arrangements read, so the truth is known exactly.
#![allow(clippy::needless_range_loop)]

use flexkin::closed_loop::{
    Arrangement, COAST_SAMPLES, Channel, JointReadings, LinkShape, LoopError, LoopOptions,
    LoopSensor, RESIDUAL_FLOOR, Reading, SampleStatus,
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

#[test]
fn a_solution_bending_a_link_beyond_the_model_is_refused_and_the_state_kept() {
    // A tip slope θ of the pinned-pinned mode 1 bends the link by δ = θ L / 2 (ratio L/2): at
    // θ = 0.03 rad and L = 0.4 m, 6 mm = 0.015 L. With the limit at 0.01 L the solution is
    // refused as out of the model's range, naming the link; the state stays the last good one,
    // so a reading within range then gives what a fresh sensor gives.
    let l = DeltaGeometry::paper().lower_arm();
    let q = [0.3, -0.15, 0.42];
    let zero = JointReadings::default();
    let at = |theta: [f64; 3]| JointReadings {
        motor: q,
        tip_slope: theta,
        ..Default::default()
    };
    let mut opts = LoopOptions::default();
    opts.deflection_limit = 0.01;
    let mut s = sensor::<1>(Arrangement::RootTangentSlope)
        .with_options(opts)
        .unwrap();
    let small = at([0.005, -0.004, 0.003]);
    s.estimate(&small, &zero, &zero).unwrap();
    match s.estimate(&at([0.005, 0.03, 0.003]), &zero, &zero) {
        Err(LoopError::OutOfRange {
            link: 1,
            deflection,
            limit,
        }) => {
            assert!((deflection - 0.03 * l / 2.0).abs() < 1e-4, "{deflection}");
            assert!((limit - 0.01 * l).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    let kept = s.estimate(&small, &zero, &zero).unwrap();
    let fresh = sensor::<1>(Arrangement::RootTangentSlope)
        .estimate(&small, &zero, &zero)
        .unwrap();
    assert!(max_err(&kept.deflection, &fresh.deflection) < 1e-12);
    // The default limit, 0.1 L, lets the same reading through.
    assert!(
        sensor::<1>(Arrangement::RootTangentSlope)
            .estimate(&at([0.005, 0.03, 0.003]), &zero, &zero)
            .is_ok()
    );
    for bad in [0.0, -1.0, f64::NAN] {
        let mut o = LoopOptions::default();
        o.deflection_limit = bad;
        assert!(matches!(
            sensor::<1>(Arrangement::RootTangentSlope).with_options(o),
            Err(LoopError::InvalidParameter {
                parameter: "deflection_limit",
                ..
            })
        ));
    }
}

// ---------------------------------------------------------------------------------------------
// Encoder faults injected into a run.

/// Quantum of the 2^20-count encoders of the fault runs, rad.
const QUANTUM: f64 = 2.0 * PI / (1u64 << 20) as f64;

fn quantise(x: f64) -> f64 {
    (x / QUANTUM).round() * QUANTUM
}

#[derive(Clone, Copy, Debug)]
enum Fault {
    /// The channel repeats the value of the sample before the fault.
    Stuck,
    /// Missed counts: the channel reads this many counts low until the index pulse restores it.
    CountJump(i64),
    /// One sample lost: the driver repeats the previous value for one sample.
    Dropped,
    /// The channel returns values uniform in [−π, π).
    Garbage,
}

fn get(r: &JointReadings, c: Reading, i: usize) -> f64 {
    match c {
        Reading::Motor => r.motor[i],
        Reading::Platform => r.platform[i],
        Reading::Elbow => r.elbow[i],
        _ => r.tip_slope[i],
    }
}

fn put(r: &mut JointReadings, c: Reading, i: usize, v: f64) {
    match c {
        Reading::Motor => r.motor[i] = v,
        Reading::Platform => r.platform[i] = v,
        Reading::Elbow => r.elbow[i] = v,
        _ => r.tip_slope[i] = v,
    }
}

/// Outcome of one fault run: statuses and deflection errors of the faulted and fault-free runs.
struct FaultRun {
    status: Vec<SampleStatus>,
    err: Vec<f64>,
    clean_err: Vec<f64>,
}

#[allow(clippy::too_many_arguments)]
fn fault_run<const K: usize>(
    arr: Arrangement,
    channel: Reading,
    link: usize,
    fault: Fault,
    k0: usize,
    k1: usize,
    cycles: &[Cycle],
    truth: &[[f64; 3]],
) -> FaultRun {
    let mut s = sensor::<K>(arr);
    let mut clean = sensor::<K>(arr);
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let (mut status, mut err, mut clean_err) = (Vec::new(), Vec::new(), Vec::new());
    let q = |r: &JointReadings| {
        let mut o = *r;
        for i in 0..3 {
            for c in [
                Reading::Motor,
                Reading::Platform,
                Reading::Elbow,
                Reading::TipSlope,
            ] {
                put(&mut o, c, i, quantise(get(r, c, i)));
            }
        }
        o
    };
    for k in 0..cycles.len() {
        let (x, v, a) = &cycles[k];
        let xq = q(x);
        let mut xf = xq;
        if (k0..k1).contains(&k) {
            let value = match fault {
                Fault::Stuck => get(&q(&cycles[k0 - 1].0), channel, link),
                Fault::CountJump(n) => get(&xq, channel, link) - n as f64 * QUANTUM,
                Fault::Dropped => get(&q(&cycles[k - 1].0), channel, link),
                Fault::Garbage => {
                    rng ^= rng << 13;
                    rng ^= rng >> 7;
                    rng ^= rng << 17;
                    quantise((rng >> 11) as f64 / (1u64 << 53) as f64 * 2.0 * PI - PI)
                }
            };
            put(&mut xf, channel, link, value);
        }
        let (e, st) = s.estimate_or_hold(&xf, v, a).expect("a good first sample");
        assert!(
            e.deflection
                .iter()
                .chain(e.tcp.iter())
                .all(|v| v.is_finite())
        );
        let (c, _) = clean.estimate_or_hold(&xq, v, a).unwrap();
        status.push(st);
        err.push(max_err(&e.deflection, &truth[k]));
        clean_err.push(max_err(&c.deflection, &truth[k]));
    }
    FaultRun {
        status,
        err,
        clean_err,
    }
}

/// The sample of the fastest motion of a channel in `from..to` (where a stale value matters).
fn fastest(cycles: &[Cycle], channel: Reading, link: usize, from: usize, to: usize) -> usize {
    (from..to)
        .max_by(|&a, &b| {
            let r = |k: usize| {
                (get(&cycles[k].0, channel, link) - get(&cycles[k - 1].0, channel, link)).abs()
            };
            r(a).total_cmp(&r(b))
        })
        .unwrap()
}

/// Acceptance: detected at the fault's first sample or the next — for B with the
/// faulty channel named — and, from 10 ms after the fault ends on, back within 1.5× the
/// fault-free error (and never held).
fn check_fault<const K: usize>(arr: Arrangement, channel: Reading, fault: Fault, length: usize) {
    let (cycles, truth) = run(400, 0.5, 0.03);
    let link = 1;
    let k0 = fastest(&cycles, channel, link, 100, 250);
    let k1 = k0 + length;
    let r = fault_run::<K>(arr, channel, link, fault, k0, k1, &cycles, &truth);
    // B must refuse it as inconsistent and name the channel; A and C report it as an
    // unexplained residual (inconsistent) or a cycle that cannot be solved near the prediction.
    let detected = (k0..k0 + 2).find_map(|k| match r.status[k] {
        SampleStatus::Held(LoopError::Inconsistent { channel: c, .. }) => Some((k, c)),
        SampleStatus::Held(LoopError::NotConverged { .. } | LoopError::BranchJump { .. })
            if arr != Arrangement::PlatformAndElbow =>
        {
            Some((k, None::<Channel>))
        }
        _ => None,
    });
    let (k_det, named) = detected.unwrap_or_else(|| {
        panic!(
            "{arr:?} {channel:?} {fault:?} at {k0}: not detected: {:?}",
            &r.status[k0..k0 + 2]
        )
    });
    if arr == Arrangement::PlatformAndElbow {
        let c = named.unwrap_or_else(|| panic!("{fault:?}: B must name the channel"));
        assert_eq!((c.reading, c.link), (channel, link), "{fault:?}");
    }
    let window = k1 + 10..k1 + 60;
    let clean = window.clone().map(|k| r.clean_err[k]).fold(0.0, f64::max);
    let worst = window.clone().map(|k| r.err[k]).fold(0.0, f64::max);
    println!(
        "{arr:?} K={K} {channel:?} {fault:?} at {k0}..{k1}: detected at {k_det} ({:?}); \
         error after +10 ms {worst:.3e} m, fault-free {clean:.3e} m; held {} samples",
        named,
        r.status
            .iter()
            .filter(|s| matches!(s, SampleStatus::Held(_)))
            .count()
    );
    assert!(
        worst <= 1.5 * clean + 1e-12,
        "{arr:?} {fault:?}: {worst:e} vs {clean:e}"
    );
    assert!(
        window
            .clone()
            .all(|k| !matches!(r.status[k], SampleStatus::Held(_))),
        "{arr:?} {fault:?} still held after the fault"
    );
}

const FAULT_CASES: [(Arrangement, Reading, usize); 4] = [
    (Arrangement::PlatformJoint, Reading::Platform, 1),
    (Arrangement::PlatformAndElbow, Reading::Platform, 2),
    (Arrangement::PlatformAndElbow, Reading::Elbow, 2),
    (Arrangement::RootTangentSlope, Reading::TipSlope, 1),
];

fn each_case(fault: Fault, length: usize) {
    for (arr, channel, k) in FAULT_CASES {
        if k == 1 {
            check_fault::<1>(arr, channel, fault, length);
        } else {
            check_fault::<2>(arr, channel, fault, length);
            check_fault::<1>(arr, channel, fault, length);
        }
    }
}

#[test]
fn a_stuck_channel_is_detected_and_recovered_from() {
    each_case(Fault::Stuck, 20);
}

#[test]
fn a_count_jump_is_detected_and_recovered_from() {
    // 2000 counts of a 2^20 encoder = 12 mrad, until the index pulse restores the count.
    each_case(Fault::CountJump(2000), 20);
}

#[test]
fn a_dropped_sample_is_detected_and_recovered_from() {
    each_case(Fault::Dropped, 1);
}

#[test]
fn a_garbage_channel_is_detected_and_recovered_from() {
    each_case(Fault::Garbage, 5);
}

// ---------------------------------------------------------------------------------------------
// Property tests (bounded and derandomised — a fixed seed, so CI runs the same cases — ≈ 3 s: 128 consistent states × 4 sensors × 2 starts, 256
// inconsistent reading sets × 3 arrangements).

mod properties {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    /// A consistent robot state of the sensor's own model: arrangement C's solution for motor
    /// angles `q` and tip slopes `theta` (amplitudes up to 30 mrad of slope, ≈ 6 mm of tip
    /// deflection: the reference's range), with every joint angle the others read.
    fn state(q: [f64; 3], theta: [f64; 3]) -> Option<(JointReadings, [f64; 3], [f64; 3])> {
        let mut c = sensor::<1>(Arrangement::RootTangentSlope);
        let zero = JointReadings::default();
        let x = JointReadings {
            motor: q,
            tip_slope: theta,
            ..Default::default()
        };
        let e = c.estimate(&x, &zero, &zero).ok()?;
        let r = JointReadings {
            motor: q,
            platform: [0, 1, 2].map(|i| e.joints[i][3]),
            elbow: [0, 1, 2].map(|i| e.joints[i][0]),
            tip_slope: theta,
            platform_rotation: [0.0; 3],
        };
        Some((r, e.deflection, [e.tcp.x, e.tcp.y, e.tcp.z]))
    }

    /// Recovery of a consistent state. B and C: to round-off, always. A (one reading per link):
    /// its loop closure has other solutions near the edge of the motor range, and a cold start
    /// (or a warm start one sample after it) can land on one; such a cycle must not be reported
    /// `Ok` — it is refused (typed error), flagged ill-conditioned, or `Unchecked` (no
    /// prediction yet: the only mark a cold start has; see the README). Returns whether A took
    /// one of these ways out.
    fn recovers<const K: usize>(
        arr: Arrangement,
        start: Option<&JointReadings>,
        r: &JointReadings,
        defl: &[f64; 3],
        tcp: &[f64; 3],
    ) -> Result<bool, TestCaseError> {
        let zero = JointReadings::default();
        let mut s = sensor::<K>(arr);
        let lenient = arr == Arrangement::PlatformJoint;
        if let Some(r0) = start {
            match s.estimate(r0, &zero, &zero) {
                Ok(_) => {}
                Err(_) if lenient => return Ok(true),
                Err(e) => return Err(TestCaseError::fail(format!("{arr:?} warm-up: {e}"))),
            }
        }
        let e = match s.estimate(r, &zero, &zero) {
            Ok(e) => e,
            Err(_) if lenient => return Ok(true),
            Err(e) => return Err(TestCaseError::fail(format!("{arr:?} K={K}: {e}"))),
        };
        prop_assert!(e.quality.condition >= 1.0 && e.quality.condition.is_finite());
        let err = max_err(&e.deflection, defl).max(max_err(&[e.tcp.x, e.tcp.y, e.tcp.z], tcp));
        if err < 1e-11 {
            if K == 2 {
                prop_assert!(e.amplitudes.iter().all(|a| a[K - 1].abs() < 1e-11));
            }
            return Ok(false);
        }
        prop_assert!(
            lenient && s.status(&e) != SampleStatus::Ok,
            "{arr:?} K={K}: off by {err:e} m, status {:?}, κ {}",
            s.status(&e),
            e.quality.condition
        );
        Ok(true)
    }

    #[test]
    fn a_cold_start_off_the_true_state_is_refused_or_flagged() {
        // Near the edge of the motor range A's loop closure has other solutions: the random
        // search found cold starts that land off the true state (up to 18 mm, κ ≈ 960, below
        // the ill-conditioning limit). A deterministic scan of that corner must find some (else
        // this test cannot fail); none may be reported Ok (`recovers`).
        let mut off = 0;
        let mut total = 0;
        for a in [0.44, 0.48, 0.52] {
            for b in [-0.44, -0.48] {
                for c in [0.55, 0.59] {
                    for t in [0.02, 0.03] {
                        let (q, theta) = ([a, b, c], [t, t, -t]);
                        let Some((r, defl, tcp)) = state(q, theta) else {
                            continue;
                        };
                        total += 1;
                        if recovers::<1>(Arrangement::PlatformJoint, None, &r, &defl, &tcp)
                            .unwrap_or_else(|e| panic!("{q:?} {theta:?}: {e}"))
                        {
                            off += 1;
                        }
                    }
                }
            }
        }
        println!(
            "A1 cold start off the true state (refused, flagged or unchecked): {off} of {total}"
        );
        assert!(off > 0 && total > 20, "{off} of {total}");
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 128, failure_persistence: None, rng_seed: RngSeed::Fixed(17), ..ProptestConfig::default() })]

        #[test]
        fn consistent_states_are_recovered_cold_and_warm(
            q in prop::array::uniform3(-0.5f64..0.6),
            theta in prop::array::uniform3(-0.03f64..0.03),
            dq in prop::array::uniform3(-0.011f64..0.011),
            dtheta in prop::array::uniform3(-0.0016f64..0.0016),
        ) {
            let Some((r, defl, tcp)) = state(q, theta) else {
                return Err(TestCaseError::reject("no rigid pose"));
            };
            // Warm start one 1 kHz sample away (motor rates ≤ 11 rad/s, slope rates ≤ 1.6 rad/s).
            let q0 = [0, 1, 2].map(|i| q[i] - dq[i]);
            let t0 = [0, 1, 2].map(|i| theta[i] - dtheta[i]);
            let Some((r0, _, _)) = state(q0, t0) else {
                return Err(TestCaseError::reject("no rigid pose"));
            };
            for start in [None, Some(&r0)] {
                if recovers::<1>(Arrangement::PlatformJoint, start, &r, &defl, &tcp)? {
                    println!("A1 refused or flagged at q = {q:?}, θ = {theta:?}, warm: {}", start.is_some());
                }
                recovers::<1>(Arrangement::PlatformAndElbow, start, &r, &defl, &tcp)?;
                recovers::<2>(Arrangement::PlatformAndElbow, start, &r, &defl, &tcp)?;
                recovers::<1>(Arrangement::RootTangentSlope, start, &r, &defl, &tcp)?;
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, rng_seed: RngSeed::Fixed(17), ..ProptestConfig::default() })]

        #[test]
        fn inconsistent_readings_give_a_typed_error_or_a_solution_never_a_nan(
            q in prop::array::uniform3(-0.5f64..0.6),
            garbage in prop::array::uniform3(-3.2f64..3.2),
            which in 0usize..3,
            warm in any::<bool>(),
        ) {
            let Some((r, _, _)) = state(q, [0.0; 3]) else {
                return Err(TestCaseError::reject("no rigid pose"));
            };
            let zero = JointReadings::default();
            let mut bad = r;
            bad.platform[which] = garbage[0];
            bad.elbow[which] = garbage[1];
            bad.tip_slope[which] = 0.3 * garbage[2];
            for arr in [
                Arrangement::PlatformJoint,
                Arrangement::PlatformAndElbow,
                Arrangement::RootTangentSlope,
            ] {
                let mut s = sensor::<1>(arr);
                if warm {
                    s.estimate(&r, &zero, &zero).map_err(|e| TestCaseError::fail(format!("{e}")))?;
                }
                // Bounded by the iteration cap, asserted below (two phases of at most 12
                // iterations each), not by a clock that a busy machine would make flaky.
                let out = s.estimate(&bad, &zero, &zero);
                let refused = out.is_err();
                match out {
                    Ok(e) => {
                        // A solution of the equations (the garbage may be a valid reading of a
                        // wildly bent robot): finite, at round-off, within the iteration cap.
                        prop_assert!(e.deflection.iter().chain(e.tcp.iter()).all(|v| v.is_finite()));
                        prop_assert!(arr == Arrangement::PlatformAndElbow || e.residual < 1e-9);
                        prop_assert!(e.iterations <= 24);
                    }
                    Err(LoopError::NotConverged { iterations, step }) => {
                        prop_assert!(iterations <= 24 && !step.is_nan());
                    }
                    // A wildly bent solution beyond the mode model's range: refused, typed.
                    Err(
                        LoopError::Singular
                        | LoopError::Kinematics(_)
                        | LoopError::OutOfRange { .. },
                    ) => {}
                    Err(e) => prop_assert!(false, "unexpected {e}"),
                }
                // A refused cycle keeps the state: the consistent reading gives the same answer
                // again. (An accepted wild solution moves it; then only "typed error or
                // solution" holds, checked above.)
                if warm && refused {
                    let again = s.estimate(&r, &zero, &zero).map_err(|e| TestCaseError::fail(format!("{arr:?} after: {e}")))?;
                    prop_assert!(again.deflection.iter().all(|d| d.abs() < 1e-11));
                }
            }
        }
    }
}

/// Found by a probe of the C ABI: a finite but absurd motor rate (1e155 rad/s and beyond)
/// overflowed the rates' right-hand side and was reported as a singular loop Jacobian, which
/// sends a user looking for a singular pose. It is an overflow of the reading rates: said so,
/// by both solvers.
#[test]
fn overflowing_reading_rates_are_reported_as_such_not_as_a_singular_pose() {
    let (cycles, _) = run(10, 0.5, 0.03);
    for solver in [
        flexkin::closed_loop::LoopSolver::Structured,
        flexkin::closed_loop::LoopSolver::Dense,
    ] {
        let mut opts = LoopOptions::default();
        opts.solver = solver;
        let warm = || {
            let mut s = sensor::<1>(Arrangement::PlatformJoint)
                .with_options(opts)
                .unwrap();
            for (x, v, a) in &cycles[..5] {
                s.estimate(x, v, a).unwrap();
            }
            s
        };
        let (x, v, a) = cycles[5];
        for huge in [1e155, 1e300] {
            let mut s = warm();
            let mut v2 = v;
            v2.motor[1] = huge;
            match s.estimate(&x, &v2, &a) {
                Err(LoopError::NonFinite { argument }) => {
                    assert!(
                        argument.contains("overflow"),
                        "{solver:?} {huge:e}: {argument}"
                    )
                }
                other => panic!("{solver:?} {huge:e}: {other:?}"),
            }
            // The next sample is solved as usual.
            let (x6, v6, a6) = &cycles[6];
            assert!(
                s.estimate(x6, v6, a6).is_ok(),
                "{solver:?}: the cycle after"
            );
            // Accelerations enter linearly: huge but finite ones give huge but finite
            // results; whatever the outcome, never a singular pose.
            let mut s = warm();
            let mut a2 = a;
            a2.motor[1] = huge;
            let r = s.estimate(&x, &v, &a2);
            assert!(
                !matches!(r, Err(LoopError::Singular)),
                "{solver:?} acceleration {huge:e}"
            );
        }
    }
}
