//! Reference simulator cost per simulated second: the paper preset
//! (`Config::paper()`, a flexible Delta, three links) and a single hub-driven link, versus the
//! number of segments N per link and the time step dt.
//!
//! Each measurement simulates `RUN` seconds; the time per simulated second is the reported time
//! divided by `RUN` (criterion's throughput line reports "elements" = simulated milliseconds per
//! second). Few samples and short runs keep `cargo bench --bench simulator` to a few minutes.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use flexkin_sim::{Config, DeltaConfig, HubConfig, simulate};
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

criterion_group!(simulator, bench_sim);
criterion_main!(simulator);
