//! Reference simulator cost per simulated second: the paper preset
//! (`Config::paper()`, a flexible Delta, three links) and a single hub-driven link, versus the
//! number of segments N per link and the time step dt.
//!
//! Each measurement simulates `RUN` seconds; the time per simulated second is the reported time
//! divided by `RUN` (criterion's throughput line reports "elements" = simulated milliseconds per
//! second). Few samples and short runs keep `cargo bench --bench simulator` to a few minutes.
//!
//! The reduced-order backend (`backend = "reduced"`) runs the whole 5 s paper preset per
//! measurement (group `reduced_paper_5s`: 2, 3 and 4 modes per link at RK4 step 5e-4 s, and 3
//! modes at the 1e-4 s default), beside the rapier group.
//!
//! `FLEXKIN_REDUCED_TABLE=1 cargo bench --bench simulator` first prints the table of
//! BENCHMARKS.md's reduced-model section and skips criterion: one full 5 s paper run of rapier at
//! 8 (default), 16 and 32 substeps and of the reduced runs of `REDUCED_RUNS`, in the same
//! process, with each run's wall time and its tip-deflection rms difference (percent of the rms
//! signal, worst link) and worst TCP difference against rapier at 32 substeps. Several minutes.

use criterion::{BenchmarkId, Criterion, Throughput};
use flexkin_sim::{Config, DeltaBackend, DeltaConfig, HubConfig, Record, simulate};
use std::hint::black_box;
use std::time::Duration;

/// Simulated time per measured run, s.
const RUN: f64 = 0.05;

fn delta(segments: usize, dt: f64) -> Config {
    Config::Delta(DeltaConfig {
        segments,
        dt,
        duration: RUN,
        ..DeltaConfig::default()
    })
}

fn hub(segments: usize, dt: f64) -> Config {
    Config::Hub(HubConfig {
        segments,
        dt,
        duration: RUN,
        ..HubConfig::default()
    })
}

fn bench_sim(c: &mut Criterion) {
    let mut grp = c.benchmark_group("simulate_0.05s");
    grp.sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements((RUN * 1000.0).round() as u64));
    let d0 = DeltaConfig::default();
    // The paper preset at its defaults (segments, dt, substeps), only shortened.
    let paper = delta(d0.segments, d0.dt);
    simulate(&paper).expect("paper preset runs");
    grp.bench_function("delta_paper_defaults", |b| {
        b.iter(|| black_box(simulate(black_box(&paper)).map(|r| r.len())))
    });
    for &n in &[5usize, 10, 20] {
        let cfg = delta(n, d0.dt);
        grp.bench_with_input(BenchmarkId::new("delta_segments", n), &cfg, |b, cfg| {
            b.iter(|| black_box(simulate(cfg).map(|r| r.len())))
        });
        let cfg = hub(n, d0.dt);
        grp.bench_with_input(BenchmarkId::new("hub_link_segments", n), &cfg, |b, cfg| {
            b.iter(|| black_box(simulate(cfg).map(|r| r.len())))
        });
    }
    for &dt in &[1.0e-4, 2.0e-4, 5.0e-4] {
        let cfg = delta(d0.segments, dt);
        grp.bench_with_input(
            BenchmarkId::new("delta_dt_us", (dt * 1e6).round() as u64),
            &cfg,
            |b, cfg| b.iter(|| black_box(simulate(cfg).map(|r| r.len()))),
        );
    }
    grp.finish();
}

/// The 5 s paper preset on the reduced backend with `modes` per link and RK4 step `dt`.
fn reduced_paper(modes: usize, dt: f64) -> Config {
    let Config::Delta(d) = Config::paper() else {
        unreachable!("the paper preset is a Delta")
    };
    Config::Delta(DeltaConfig {
        backend: DeltaBackend::Reduced,
        reduced_modes: modes,
        reduced_dt: dt,
        ..d
    })
}

/// The reduced runs measured: (modes, RK4 step). 5e-4 s is the largest step dividing the 1 ms
/// sample period inside RK4's stability limit for the stiffest retained loop mode (BENCHMARKS.md);
/// 1e-4 s is the `reduced_dt` default.
const REDUCED_RUNS: [(usize, f64); 4] = [(2, 5e-4), (3, 5e-4), (4, 5e-4), (3, 1e-4)];

fn bench_reduced(c: &mut Criterion) {
    let mut grp = c.benchmark_group("reduced_paper_5s");
    grp.sample_size(10)
        .warm_up_time(Duration::from_millis(1))
        .measurement_time(Duration::from_secs(5))
        .throughput(Throughput::Elements(5000));
    for (modes, dt) in REDUCED_RUNS {
        let cfg = reduced_paper(modes, dt);
        simulate(&cfg).expect("reduced paper preset runs");
        let id = format!("modes_{modes}_dt_{}us", (dt * 1e6).round());
        grp.bench_with_input(BenchmarkId::from_parameter(id), &cfg, |b, cfg| {
            b.iter(|| black_box(simulate(cfg).map(|r| r.len())))
        });
    }
    grp.finish();
}

fn wall(r: &Record) -> f64 {
    r.metadata["wall_time_s"].as_f64().unwrap_or(f64::NAN)
}

/// Worst link's tip-deflection rms difference in percent of the reference's rms, and the worst
/// TCP coordinate difference in m.
fn against(a: &Record, reference: &Record) -> (f64, f64) {
    let rms = |x: &mut dyn Iterator<Item = f64>| {
        let (s, n) = x.fold((0.0, 0usize), |(s, n), v| (s + v * v, n + 1));
        (s / n as f64).sqrt()
    };
    let mut tip: f64 = 0.0;
    for i in 1..=3 {
        let col = format!("l{i}_tip_deflection");
        let (x, y) = (a.get(&col).unwrap(), reference.get(&col).unwrap());
        let d = rms(&mut x.iter().zip(y).map(|(p, q)| p - q));
        tip = tip.max(100.0 * d / rms(&mut y.iter().copied()));
    }
    let mut tcp: f64 = 0.0;
    for c in ["tcp_x", "tcp_y", "tcp_z"] {
        let (x, y) = (a.get(c).unwrap(), reference.get(c).unwrap());
        tcp = x.iter().zip(y).fold(tcp, |m, (p, q)| m.max((p - q).abs()));
    }
    (tip, tcp)
}

fn table() {
    let Config::Delta(d) = Config::paper() else {
        unreachable!("the paper preset is a Delta")
    };
    let rapier = |substeps: usize| {
        simulate(&Config::Delta(DeltaConfig {
            substeps,
            ..d.clone()
        }))
        .expect("rapier paper run")
    };
    let reference = rapier(32);
    println!("5 s paper preset; accuracy against rapier at 32 substeps");
    println!("| run | wall s | tip rms diff % (worst link) | TCP max diff µm |");
    println!("|---|---|---|---|");
    let row = |name: String, r: &Record| {
        let (tip, tcp) = against(r, &reference);
        println!("| {name} | {:.3} | {tip:.2} | {:.1} |", wall(r), 1e6 * tcp);
    };
    for substeps in [8usize, 16] {
        row(format!("rapier, {substeps} substeps"), &rapier(substeps));
    }
    println!("| rapier, 32 substeps | {:.3} | — | — |", wall(&reference));
    for (modes, dt) in REDUCED_RUNS {
        let r = simulate(&reduced_paper(modes, dt)).expect("reduced paper run");
        row(format!("reduced, {modes} modes, dt {dt:e} s"), &r);
    }
}

fn main() {
    if std::env::var_os("FLEXKIN_REDUCED_TABLE").is_some() {
        table();
        return;
    }
    let mut c = Criterion::default().configure_from_args();
    bench_sim(&mut c);
    bench_reduced(&mut c);
    c.final_summary();
}
