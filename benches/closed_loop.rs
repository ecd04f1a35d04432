//! Per-control-cycle cost of the closed-loop sensor (`flexkin::closed_loop`): one call
//! of `LoopSensor::estimate` (positions, rates and accelerations of every link and of the TCP,
//! platform tilt included) for each sensing arrangement and model, stepping through consecutive
//! 1 kHz samples so the warm start is what a controller gets.
//!
//! Every cycle also predicts its state from the last three, checks the innovation
//! and the distance from the prediction and estimates the loop Jacobian's condition (one
//! inverse-iteration step); the refresh (full-Newton phase) runs only when the warm-started
//! phase hits its cap. The "held" rows run `estimate_or_hold` on the same trajectory with a
//! garbage platform/tip-slope reading on one link every 100th sample (1 % faults: refused,
//! held, then the coast and re-acquisition) — the failure path's cost per cycle on average.
//!
//! The "observer in the loop" rows run `LoopObserver::estimate_or_hold` (the sensor at
//! position level, then one `ModeObserver` per link and mode; the sensor guide's observer rows),
//! and one row the bare `ModeObserver::update`.
//!
//! The platform-IMU arrangements (D1, D2, E1) run the dense solver only (the structured one
//! assumes the platform's whole pose unknown); their readings add the platform rotation of C's
//! solution with its central-difference rates. The trajectory crosses the arms' vertical planes,
//! where E (and D2's second mode) cannot see the bending: those cycles fail or are flagged, and
//! their cost is in the mean. One row is the IMU channel's own cost per cycle
//! (`ImuChannel::read`: attitude update and the rotation vector's rates).
//!
//! Each variant runs twice in the same run: with the structured solver (the default,
//! `LoopSolver::Structured`) and with the dense reference it replaced (`LoopSolver::Dense`).
//! Instruction counts: see `main` (`FLEXKIN_CALLGRIND`).
//!
//! Run: `cargo bench --bench closed_loop`. The inputs are one period (4 s) of the paper's
//! excitation (eq. 40 as read in docs/design.md §2) with a 43 Hz tip-slope oscillation of 30 mrad
//! (the pinned-pinned f1, amplitude of the reference's deflections); the joint readings the other
//! arrangements need are those arrangement C's solution implies, so every variant sees a
//! consistent robot. Baseline in the same run: the paper-style cycle (constant gain + eq. 42 +
//! TCP velocity, `DeltaGeometry::forward_flex` + `tcp_velocity`).
// Index loops read the parallel per-link arrays of the readings.
#![allow(clippy::needless_range_loop)]

use criterion::{Criterion, criterion_group};
use flexkin::closed_loop::{
    Arrangement, JointReadings, LinkShape, LoopObserver, LoopOptions, LoopSensor, LoopSolver,
};
use flexkin::delta::DeltaGeometry;
use flexkin::encoder::ModeObserver;
use flexkin::imu::{GyroAttitude, ImuChannel};
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

type Cycle = (JointReadings, JointReadings, JointReadings);

fn trajectory() -> Vec<Cycle> {
    let f = [3.0, 2.25, 3.6];
    let wf = 2.0 * PI * 43.0;
    let n = 4000;
    let g = DeltaGeometry::paper();
    let mut c = LoopSensor::new(
        g,
        LinkShape::<1>::pinned_pinned(g.lower_arm()).expect("shape"),
        Arrangement::RootTangentSlope,
    )
    .expect("sensor");
    let mut out = Vec::with_capacity(n);
    for s in 0..n {
        let t = s as f64 * 1e-3;
        let (mut x, mut v, mut a) = (
            JointReadings::default(),
            JointReadings::default(),
            JointReadings::default(),
        );
        for i in 0..3 {
            let w = 2.0 * PI * f[i];
            let (sn, cs) = (w * t).sin_cos();
            x.motor[i] = 0.5 * sn;
            v.motor[i] = 0.5 * w * cs;
            a.motor[i] = -0.5 * w * w * sn;
            let (sn, cs) = (wf * t + i as f64).sin_cos();
            x.tip_slope[i] = 0.03 * sn;
            v.tip_slope[i] = 0.03 * wf * cs;
            a.tip_slope[i] = -0.03 * wf * wf * sn;
        }
        let e = c.estimate(&x, &v, &a).expect("trajectory");
        for i in 0..3 {
            x.platform[i] = e.joints[i][3];
            x.elbow[i] = e.joints[i][0];
        }
        x.platform_rotation = e.platform_rotation.into();
        out.push((x, v, a));
    }
    // The platform rotation's rates: central differences along the trajectory (1 ms).
    for s in 1..n - 1 {
        for j in 0..3 {
            let (p, m, z) = (
                out[s + 1].0.platform_rotation[j],
                out[s - 1].0.platform_rotation[j],
                out[s].0.platform_rotation[j],
            );
            out[s].1.platform_rotation[j] = (p - m) / 2e-3;
            out[s].2.platform_rotation[j] = (p - 2.0 * z + m) / 1e-6;
        }
    }
    out
}

fn sensor<const K: usize>(arr: Arrangement, solver: LoopSolver) -> LoopSensor<K> {
    let g = DeltaGeometry::paper();
    let mut opts = LoopOptions::default();
    opts.solver = solver;
    LoopSensor::new(
        g,
        LinkShape::<K>::pinned_pinned(g.lower_arm()).expect("shape"),
        arr,
    )
    .and_then(|s| s.with_options(opts))
    .expect("sensor")
}

/// The two solvers of each variant, interleaved in one run: structured (the default) and the
/// dense reference.
fn run<const K: usize>(c: &mut Criterion, name: &str, arr: Arrangement, traj: &[Cycle]) {
    for (solver, tag) in [
        (LoopSolver::Structured, "structured"),
        (LoopSolver::Dense, "dense reference"),
    ] {
        run_one::<K>(c, &format!("{name} [{tag}]"), arr, solver, traj);
    }
}

fn run_one<const K: usize>(
    c: &mut Criterion,
    name: &str,
    arr: Arrangement,
    solver: LoopSolver,
    traj: &[Cycle],
) {
    let mut s = sensor::<K>(arr, solver);
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (x, v, a) = &traj[k];
            k = (k + 1) % traj.len();
            black_box(s.estimate(black_box(x), black_box(v), black_box(a)))
        })
    });
}

/// The sensor with the observer in the loop ([`LoopObserver`]): the cycle the sensor guide's
/// observer rows run (positions from the readings, rates from a `ModeObserver` per link and
/// mode; zero reading rates passed, as in a controller without differentiators).
fn run_observed<const K: usize>(c: &mut Criterion, name: &str, arr: Arrangement, traj: &[Cycle]) {
    let s = sensor::<K>(arr, LoopSolver::Structured);
    // The paper platen's pinned-pinned ω_k = k² · 272 rad/s, ζ_k = k · 0.014; 2^20-count
    // measurement variance through the sensor (≈ 4e-8 m rms); the forcing noise the sensor guide
    // chooses on the paper run.
    let base = 272.0;
    let obs = core::array::from_fn(|_| {
        core::array::from_fn(|k| {
            let w = base * ((k + 1) * (k + 1)) as f64;
            ModeObserver::new(w, 0.014 * (k + 1) as f64, 1000.0, 1.6e-15, 3.16e8).expect("observer")
        })
    });
    let mut o = LoopObserver::new(s, obs);
    let zero = JointReadings::default();
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (x, _, _) = &traj[k];
            k = (k + 1) % traj.len();
            black_box(o.estimate_or_hold(black_box(x), &zero, &zero))
        })
    });
}

/// `estimate_or_hold` with 1 % garbage samples (module docs).
fn run_held<const K: usize>(c: &mut Criterion, name: &str, arr: Arrangement, traj: &[Cycle]) {
    let mut s = sensor::<K>(arr, LoopSolver::Structured);
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let (x, v, a) = &traj[k];
            let mut x = *x;
            if k % 100 == 50 {
                x.platform[1] += 0.7;
                x.tip_slope[1] += 0.4;
            }
            k = (k + 1) % traj.len();
            black_box(s.estimate_or_hold(black_box(&x), black_box(v), black_box(a)))
        })
    });
}

fn bench(c: &mut Criterion) {
    let traj = trajectory();
    run::<1>(
        c,
        "closed_loop/A1 platform encoder, 1 mode",
        Arrangement::PlatformJoint,
        &traj,
    );
    run::<1>(
        c,
        "closed_loop/A'1 elbow encoder, 1 mode",
        Arrangement::Elbow,
        &traj,
    );
    run::<1>(
        c,
        "closed_loop/B1 platform + elbow, 1 mode (least squares)",
        Arrangement::PlatformAndElbow,
        &traj,
    );
    run::<2>(
        c,
        "closed_loop/B2 platform + elbow, 2 modes",
        Arrangement::PlatformAndElbow,
        &traj,
    );
    run::<1>(
        c,
        "closed_loop/C1 root-tangent slope, 1 mode",
        Arrangement::RootTangentSlope,
        &traj,
    );
    run_one::<1>(
        c,
        "closed_loop/D1 platform encoder + IMU, 1 mode (least squares) [dense]",
        Arrangement::PlatformJointAndImu,
        LoopSolver::Dense,
        &traj,
    );
    run_one::<2>(
        c,
        "closed_loop/D2 platform encoder + IMU, 2 modes [dense]",
        Arrangement::PlatformJointAndImu,
        LoopSolver::Dense,
        &traj,
    );
    run_one::<1>(
        c,
        "closed_loop/E1 IMU only, 1 mode [dense]",
        Arrangement::Imu,
        LoopSolver::Dense,
        &traj,
    );
    let mut imu = ImuChannel::new(GyroAttitude::new([0.0; 3], 1000.0).expect("attitude"));
    let mut k = 0;
    c.bench_function("closed_loop/one ImuChannel read (attitude + rates)", |b| {
        b.iter(|| {
            k = (k + 1) % traj.len();
            if k == 0 {
                // One trajectory period integrates back near the start: re-align there.
                imu = ImuChannel::new(GyroAttitude::new([0.0; 3], 1000.0).expect("attitude"));
            }
            let r = traj[k].1.platform_rotation;
            black_box(imu.read(black_box(r)))
        })
    });
    run_held::<1>(
        c,
        "closed_loop/A1 held, 1 % garbage samples",
        Arrangement::PlatformJoint,
        &traj,
    );
    run_held::<2>(
        c,
        "closed_loop/B2 held, 1 % garbage samples",
        Arrangement::PlatformAndElbow,
        &traj,
    );
    run_observed::<2>(
        c,
        "closed_loop/B2 observer in the loop (positions + 6 mode observers)",
        Arrangement::PlatformAndElbow,
        &traj,
    );
    run_observed::<1>(
        c,
        "closed_loop/A'1 observer in the loop (positions + 3 mode observers)",
        Arrangement::Elbow,
        &traj,
    );
    let mut mo = ModeObserver::new(272.0, 0.014, 1000.0, 1.6e-15, 3.16e8).expect("observer");
    let mut k = 0;
    c.bench_function("closed_loop/one ModeObserver update", |b| {
        b.iter(|| {
            k = (k + 1) % traj.len();
            black_box(mo.update(black_box(1e-3 * traj[k].0.tip_slope[0])))
        })
    });
    let g = DeltaGeometry::paper();
    let mut k = 0;
    c.bench_function(
        "closed_loop/baseline: constant gain + eq. 42 + TCP velocity",
        |b| {
            b.iter(|| {
                let (x, v, _) = &traj[k];
                k = (k + 1) % traj.len();
                let d = x.tip_slope.map(|t| 0.2 * t);
                let dd = v.tip_slope.map(|t| 0.2 * t);
                let pose = g.forward_flex(black_box(x.motor), d).expect("pose");
                black_box(pose.tcp_velocity(&g, v.motor, dd))
            })
        },
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    targets = bench
}

/// `FLEXKIN_CALLGRIND=<variant>[,dense]` (A1, A'1, B1, B2, C1, D1, D2, E1; `dense` for the
/// reference solver, which D and E always use):
/// run that variant's 4000 cycles once inside [`counted`] and exit, for
/// `valgrind --tool=callgrind --toggle-collect='*counted*'` (instructions per cycle = the
/// collected count / 4000).
fn main() {
    if let Ok(v) = std::env::var("FLEXKIN_CALLGRIND") {
        let traj = trajectory();
        let (variant, solver) = match v.split_once(',') {
            Some((variant, "dense")) => (variant, LoopSolver::Dense),
            _ => (v.as_str(), LoopSolver::Structured),
        };
        let n = match variant {
            "A1" => counted::<1>(Arrangement::PlatformJoint, solver, &traj),
            "A'1" => counted::<1>(Arrangement::Elbow, solver, &traj),
            "B1" => counted::<1>(Arrangement::PlatformAndElbow, solver, &traj),
            "B2" => counted::<2>(Arrangement::PlatformAndElbow, solver, &traj),
            "C1" => counted::<1>(Arrangement::RootTangentSlope, solver, &traj),
            "D1" => counted::<1>(Arrangement::PlatformJointAndImu, solver, &traj),
            "D2" => counted::<2>(Arrangement::PlatformJointAndImu, solver, &traj),
            "E1" => counted::<1>(Arrangement::Imu, solver, &traj),
            other => panic!("FLEXKIN_CALLGRIND: unknown variant {other}"),
        };
        println!("{v}: {n} cycles");
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}

#[inline(never)]
fn counted<const K: usize>(arr: Arrangement, solver: LoopSolver, traj: &[Cycle]) -> usize {
    let mut s = sensor::<K>(arr, solver);
    for (x, v, a) in traj {
        // D and E fail where the trajectory crosses an arm's plane; the count is the cost.
        let _ = black_box(s.estimate(black_box(x), black_box(v), black_box(a)));
    }
    traj.len()
}
