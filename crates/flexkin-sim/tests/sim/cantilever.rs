//! the clamped cantilever against Euler–Bernoulli theory.
use crate::common;

use flexkin_sim::{CantileverConfig, Config, simulate};

const P: f64 = 0.005; // N: tip deflection ≈ 4.5e-5 m = 1.1e-4 L, geometrically linear

fn static_run(n: usize) -> (f64, f64, f64, f64) {
    let c = CantileverConfig {
        segments: n,
        dt: 1e-3,
        duration: 1.0,
        sample_rate: 10.0,
        tip_load: P,
        damping_ratio: 1.0,
        ..Default::default()
    };
    let r = simulate(&Config::Cantilever(c.clone())).unwrap();
    let (ei, l) = (c.link.ei(), c.link.length);
    let w = *r.get("tip_deflection").unwrap().last().unwrap();
    let th = *r.get("tip_slope").unwrap().last().unwrap();
    let rate = r.get("tip_deflection_rate").unwrap().last().unwrap().abs();
    (
        w / (P * l.powi(3) / (3.0 * ei)) - 1.0,
        th / (P * l * l / (2.0 * ei)) - 1.0,
        rate,
        w,
    )
}

#[test]
fn static_tip_load_matches_beam_theory_and_converges_in_n() {
    let mut prev = f64::INFINITY;
    for n in [5, 10, 20] {
        let (ew, eth, rate, w) = static_run(n);
        eprintln!("N = {n}: tip deflection error {ew:+.3e}, tip slope error {eth:+.3e}, w = {w:e}");
        assert!(rate < 1e-9, "not settled: rate {rate}");
        assert!(ew.abs() < prev, "error must shrink with N");
        prev = ew.abs();
        if n == 20 {
            assert!(ew.abs() < 1e-3, "N = 20 tip deflection error {ew}");
            assert!(eth.abs() < 1e-3, "N = 20 tip slope error {eth}");
        }
    }
}

fn pluck(n: usize, dt: f64, duration: f64, zeta: f64) -> (flexkin_sim::Record, CantileverConfig) {
    let c = CantileverConfig {
        segments: n,
        dt,
        duration,
        sample_rate: 1.0 / dt,
        initial_tip_load: P,
        damping_ratio: zeta,
        ..Default::default()
    };
    (simulate(&Config::Cantilever(c.clone())).unwrap(), c)
}

/// f1 from the tip deflection, f2 from the tip deflection acceleration (the static-shape pluck
/// puts comparable accelerations in modes 1 and 2).
fn frequencies(n: usize, dt: f64) -> (f64, f64) {
    let (r, c) = pluck(n, dt, 1.0, 0.0);
    let w = r.get("tip_deflection").unwrap();
    let a = r.get("tip_deflection_acc").unwrap();
    let f1a = c.link.clamped_free_omega(0) / std::f64::consts::TAU;
    let f2a = c.link.clamped_free_omega(1) / std::f64::consts::TAU;
    let f1 = common::peak_frequency(w, dt, 0.7 * f1a, 1.3 * f1a);
    let f2 = common::peak_frequency(&a[1..], dt, 0.8 * f2a, 1.2 * f2a);
    (f1 / f1a - 1.0, f2 / f2a - 1.0)
}

#[test]
fn pluck_frequencies_match_beam_theory_and_converge() {
    let (e1, e2) = frequencies(20, 1e-4);
    eprintln!("N = 20, dt = 1e-4: f1 error {e1:+.3e}, f2 error {e2:+.3e}");
    assert!(e1.abs() < 2e-3 && e2.abs() < 2e-3);
    let (e1c, e2c) = frequencies(10, 1e-4);
    eprintln!("N = 10, dt = 1e-4: f1 error {e1c:+.3e}, f2 error {e2c:+.3e}");
    assert!(
        e1.abs() < e1c.abs() && e2.abs() < e2c.abs(),
        "errors must shrink with N"
    );
    let (e1d, e2d) = frequencies(20, 1e-3);
    eprintln!("N = 20, dt = 1e-3: f1 error {e1d:+.3e}, f2 error {e2d:+.3e}");
    assert!(e2.abs() < e2d.abs(), "f2 error must shrink with dt");
}

#[test]
fn undamped_pluck_energy_never_grows() {
    // 5 s horizon at N = 10 to keep the test to seconds (the N = 20 run is reported in the README).
    let (r, _) = pluck(10, 1e-4, 5.0, 0.0);
    let e = r.get("energy").unwrap();
    let e0 = e[0];
    let emax = e.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    eprintln!(
        "E0 = {e0:e} J, max E / E0 − 1 = {:+.3e}, E(5 s)/E0 = {:.4}",
        emax / e0 - 1.0,
        e.last().unwrap() / e0
    );
    assert!(emax <= e0 * (1.0 + 1e-3));
}

#[test]
fn damped_decay_matches_reported_zeta() {
    let zeta = 0.02;
    let dt = 1e-4;
    let (r, c) = pluck(10, dt, 1.5, zeta);
    let w = r.get("tip_deflection").unwrap();
    // mode-1 peaks after the faster higher modes have died out
    let pk: Vec<(usize, f64)> = common::peaks(w)
        .into_iter()
        .filter(|(i, _)| *i as f64 * dt > 0.2)
        .collect();
    assert!(pk.len() > 8);
    let (i0, a0) = pk[0];
    let (i1, a1) = *pk.last().unwrap();
    let cycles = (pk.len() - 1) as f64;
    let delta = (a0 / a1).ln() / cycles;
    let zeta_meas =
        delta / (4.0 * std::f64::consts::PI * std::f64::consts::PI + delta * delta).sqrt();
    let reported = r.metadata["derived"]["total_zeta1"].as_f64().unwrap();
    let omega1 = c.link.clamped_free_omega(0);
    eprintln!(
        "peaks {i0}..{i1}: measured ζ1 = {zeta_meas:.5}, reported total ζ1 = {reported:.5} (set {zeta}, numerical {:.5})",
        omega1 * dt / 8.0
    );
    assert!((zeta_meas / reported - 1.0).abs() < 0.1);
}
