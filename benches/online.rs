//! Per-control-cycle cost of the online path: estimator step, the full Delta cycle
//! against the Newton solve of eq. 41, the differentiators, and rigid IK/FK/Jacobian.
//!
//! Run: `cargo bench --bench online`. Inputs vary from call to call (a table of 64 poses along
//! the paper's excitation) so that nothing is constant-folded; results pass through
//! `black_box`.

use criterion::{Criterion, criterion_group, criterion_main};
use flexkin::delta::{DeltaGeometry, NewtonOptions};
use flexkin::encoder::{Encoder, ModalKalman, OscillatorMode, SavitzkyGolay};
use flexkin::estimator::{Estimator, Sample, TipSensor, tip_slope_gains};
use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::solve_dense;
use std::f64::consts::PI;
use std::hint::black_box;
use std::time::Duration;

/// Paper platen (docs/design.md §3): AW5083, 0.400 × 0.015 × 0.003 m, clamped-free, 3 elements.
fn platen_link() -> Link {
    let sec = Section::rectangular(71e9, 2740.0, 0.015, 0.003).expect("valid section");
    Link::uniform(0.400, sec, 3, Boundary::ClampedFree).expect("valid link")
}

/// 64 samples of the paper excitation (docs/design.md §2, eq. 40 reading): motor angles, their rates,
/// and a tip-slope signal of a few mrad at the first mode.
struct Inputs {
    q: Vec<[f64; 3]>,
    qdot: Vec<[f64; 3]>,
    slope: Vec<[f64; 3]>,
    slope_rate: Vec<[f64; 3]>,
    slope_acc: Vec<[f64; 3]>,
}

fn inputs() -> Inputs {
    let f = [3.0, 2.25, 3.6];
    let w1 = 2.0 * PI * 15.42;
    let n = 64;
    let mut inp = Inputs {
        q: Vec::new(),
        qdot: Vec::new(),
        slope: Vec::new(),
        slope_rate: Vec::new(),
        slope_acc: Vec::new(),
    };
    for s in 0..n {
        let t = s as f64 * 5.0 / n as f64;
        inp.q.push(f.map(|fk| 0.5 * (2.0 * PI * fk * t).sin()));
        inp.qdot
            .push(f.map(|fk| 0.5 * 2.0 * PI * fk * (2.0 * PI * fk * t).cos()));
        let ph = [0.0, 1.0, 2.0];
        inp.slope.push(ph.map(|p| 3e-3 * (w1 * t + p).sin()));
        inp.slope_rate
            .push(ph.map(|p| 3e-3 * w1 * (w1 * t + p).cos()));
        inp.slope_acc
            .push(ph.map(|p| -3e-3 * w1 * w1 * (w1 * t + p).sin()));
    }
    inp
}

fn bench_estimator(c: &mut Criterion) {
    let model = solve_dense(&platen_link(), None).expect("modal");
    let g = tip_slope_gains(&model, 0).expect("gains");
    let tip: TipSensor = g.to_tip_sensor().expect("tip sensor");
    let mut est: Estimator<8, 1> = g.to_estimator().expect("estimator");
    let inp = inputs();
    let mut grp = c.benchmark_group("estimator_step");
    let mut i = 0usize;
    grp.bench_function("tip_sensor/position", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(tip.deflection(black_box(inp.slope[i][0])))
        })
    });
    grp.bench_function("tip_sensor/pos_rate_acc", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(tip.kinematics(
                black_box(inp.slope[i][0]),
                black_box(inp.slope_rate[i][0]),
                black_box(inp.slope_acc[i][0]),
            ))
        })
    });
    grp.bench_function("estimator_8x1/position", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let s = Sample::position([black_box(inp.slope[i][0])]);
            black_box(est.step(&s).map(|e| e.position[6]))
        })
    });
    grp.bench_function("estimator_8x1/pos_rate_acc", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let s = Sample {
                position: [black_box(inp.slope[i][0])],
                rate: Some([black_box(inp.slope_rate[i][0])]),
                acceleration: Some([black_box(inp.slope_acc[i][0])]),
            };
            black_box(est.step(&s).map(|e| e.position[6]))
        })
    });
    grp.finish();
}

fn bench_delta_cycle(c: &mut Criterion) {
    let geo = DeltaGeometry::paper();
    let model = solve_dense(&platen_link(), None).expect("modal");
    let g = tip_slope_gains(&model, 0).expect("gains");
    let tip = g.to_tip_sensor().expect("tip sensor");
    let est: Estimator<8, 1> = g.to_estimator().expect("estimator");
    let inp = inputs();
    let opts = NewtonOptions::default();
    // Sanity (not a timed test): both methods agree on every input used below.
    for s in 0..64 {
        let d = inp.slope[s].map(|th| tip.deflection(th).expect("finite"));
        let a = geo.forward_flex(inp.q[s], d).expect("closed form").p;
        let b = geo
            .forward_flex_newton(inp.q[s], d, &opts)
            .expect("newton")
            .p;
        assert!((a - b).norm() < 1e-9, "closed form and Newton disagree");
        let dd = inp.slope_rate[s].map(|th| tip.deflection(th).expect("finite"));
        let pose = geo.forward_flex(inp.q[s], d).expect("closed form");
        let v = pose.tcp_velocity(&geo, inp.qdot[s], dd).expect("velocity");
        let (pose_f, v_f) = geo
            .forward_flex_velocity(inp.q[s], d, inp.qdot[s], dd)
            .expect("fused");
        assert!(
            (pose_f.p - pose.p).norm() < 1e-15 && (v_f - v).norm() < 1e-12 * v.norm().max(1.0),
            "fused and two-step paths disagree"
        );
    }
    let mut grp = c.benchmark_group("delta_cycle");
    let mut i = 0usize;
    // Three TipSensor estimates (δ, δ̇) + closed-form flexible DKP (eq. 42) + TCP velocity.
    grp.bench_function("tip_sensor+closed_form+tcp_velocity", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let th = black_box(inp.slope[i]);
            let thd = black_box(inp.slope_rate[i]);
            let q = black_box(inp.q[i]);
            let qd = black_box(inp.qdot[i]);
            let mut d = [0.0; 3];
            let mut dd = [0.0; 3];
            for k in 0..3 {
                let kin = tip.kinematics(th[k], thd[k], 0.0)?;
                d[k] = kin.deflection;
                dd[k] = kin.rate;
            }
            let pose = geo.forward_flex(q, d)?;
            let v = pose.tcp_velocity(&geo, qd, dd)?;
            black_box(Ok::<_, Box<dyn std::error::Error>>((pose.p, v)))
        })
    });
    // The same cycle with the general 8×1 estimator per link (full nodal state, rates).
    grp.bench_function("estimator_8x1+closed_form+tcp_velocity", |b| {
        let mut ests = [est, est, est];
        b.iter(|| {
            i = (i + 1) & 63;
            let th = black_box(inp.slope[i]);
            let thd = black_box(inp.slope_rate[i]);
            let q = black_box(inp.q[i]);
            let qd = black_box(inp.qdot[i]);
            let mut d = [0.0; 3];
            let mut dd = [0.0; 3];
            for k in 0..3 {
                let e = ests[k].step(&Sample {
                    position: [th[k]],
                    rate: Some([thd[k]]),
                    acceleration: None,
                })?;
                d[k] = e.tip_deflection();
                dd[k] = e.tip_deflection_rate().unwrap_or(0.0);
            }
            let pose = geo.forward_flex(q, d)?;
            let v = pose.tcp_velocity(&geo, qd, dd)?;
            black_box(Ok::<_, Box<dyn std::error::Error>>((pose.p, v)))
        })
    });
    // Baseline: the generic way, Newton on the nine loop-closure equations (eq. 41) from the
    // rigid solution, then the same TCP velocity from the closed-form pose.
    grp.bench_function("baseline_newton_eq41", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let th = black_box(inp.slope[i]);
            let q = black_box(inp.q[i]);
            let mut d = [0.0; 3];
            for k in 0..3 {
                d[k] = tip.deflection(th[k])?;
            }
            let sol = geo.forward_flex_newton(q, d, &opts)?;
            black_box(Ok::<_, Box<dyn std::error::Error>>(sol.p))
        })
    });
    // The same cycle with δ, δ̇ through `TipSensor::deflection` (the rate uses the same gain,
    // eq. 4), one checked multiply per quantity.
    grp.bench_function("tip_sensor_deflection+closed_form+tcp_velocity", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let th = black_box(inp.slope[i]);
            let thd = black_box(inp.slope_rate[i]);
            let q = black_box(inp.q[i]);
            let qd = black_box(inp.qdot[i]);
            let mut d = [0.0; 3];
            let mut dd = [0.0; 3];
            for k in 0..3 {
                d[k] = tip.deflection(th[k])?;
                dd[k] = tip.deflection(thd[k])?;
            }
            let pose = geo.forward_flex(q, d)?;
            let v = pose.tcp_velocity(&geo, qd, dd)?;
            black_box(Ok::<_, Box<dyn std::error::Error>>((pose.p, v)))
        })
    });
    // The same cycle through the fused entry point (`forward_flex_velocity`: the velocity's
    // chain runs beside the square root of eq. 42 instead of after it).
    grp.bench_function("tip_sensor_deflection+forward_flex_velocity", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let th = black_box(inp.slope[i]);
            let thd = black_box(inp.slope_rate[i]);
            let q = black_box(inp.q[i]);
            let qd = black_box(inp.qdot[i]);
            let mut d = [0.0; 3];
            let mut dd = [0.0; 3];
            for k in 0..3 {
                d[k] = tip.deflection(th[k])?;
                dd[k] = tip.deflection(thd[k])?;
            }
            let (pose, v) = geo.forward_flex_velocity(q, d, qd, dd)?;
            black_box(Ok::<_, Box<dyn std::error::Error>>((pose.p, v)))
        })
    });
    grp.bench_function("closed_form+tcp_velocity", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            let q = black_box(inp.q[i]);
            let qd = black_box(inp.qdot[i]);
            let d = black_box([1e-3, -2e-3, 5e-4]);
            let dd = black_box([1e-1, -2e-1, 5e-2]);
            let pose = geo.forward_flex(q, d)?;
            let v = pose.tcp_velocity(&geo, qd, dd)?;
            black_box(Ok::<_, Box<dyn std::error::Error>>((pose.p, v)))
        })
    });
    grp.bench_function("closed_form_only", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(geo.forward_flex(black_box(inp.q[i]), black_box([1e-3, -2e-3, 5e-4])))
        })
    });
    grp.finish();
}

fn bench_differentiators(c: &mut Criterion) {
    let model = solve_dense(&platen_link(), None).expect("modal");
    let enc = Encoder::new(1 << 20, 1000.0).expect("encoder");
    let counts: Vec<i64> = (0..1024)
        .map(|s| {
            let t = s as f64 * 1e-3;
            (1e-2 * (model.omega[0] * t).sin() / enc.quantum()).round() as i64
        })
        .collect();
    let mut grp = c.benchmark_group("differentiator_step");
    let mut i = 0usize;
    let mut sg9 = SavitzkyGolay::<9>::for_encoder(&enc, 4, 4).expect("sg");
    grp.bench_function("savitzky_golay_9_order4", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(sg9.push(black_box(counts[i])))
        })
    });
    let mut sg41 = SavitzkyGolay::<41>::for_encoder(&enc, 4, 20).expect("sg");
    grp.bench_function("savitzky_golay_41_order4", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(sg41.push(black_box(counts[i])))
        })
    });
    let modes = [model.omega[0], model.omega[1]].map(|omega| OscillatorMode {
        omega,
        zeta: 0.0,
        accel_noise: 0.1,
    });
    let mut kf = ModalKalman::<4>::new(&modes, enc.quantum(), 1000.0, 0.0).expect("kalman");
    grp.bench_function("modal_kalman_2_modes", |b| {
        b.iter(|| {
            i = (i + 1) & 1023;
            black_box(kf.push(black_box(counts[i])))
        })
    });
    grp.finish();
}

fn bench_rigid(c: &mut Criterion) {
    let geo = DeltaGeometry::paper();
    let inp = inputs();
    let tcp: Vec<_> = inp.q.iter().map(|&q| geo.forward(q).expect("fk")).collect();
    let poses: Vec<_> = inp
        .q
        .iter()
        .map(|&q| geo.forward_flex(q, [0.0; 3]).expect("fk"))
        .collect();
    let mut grp = c.benchmark_group("rigid_kinematics");
    let mut i = 0usize;
    grp.bench_function("inverse", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(geo.inverse(black_box(&tcp[i])))
        })
    });
    grp.bench_function("forward", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(geo.forward(black_box(inp.q[i])))
        })
    });
    grp.bench_function("jacobians", |b| {
        b.iter(|| {
            i = (i + 1) & 63;
            black_box(black_box(&poses[i]).jacobians(&geo))
        })
    });
    grp.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
}

criterion_group! {
    name = online;
    config = config();
    targets = bench_estimator, bench_delta_cycle, bench_differentiators, bench_rigid
}
criterion_main!(online);
