//! The paper's robot as a robot file gives exactly the core's paper geometry and the simulator's
//! paper preset, and a first link frequency that matches the analytic Euler–Bernoulli value.

use std::f64::consts::PI;

use flexkin::closed_loop::{Arrangement, Reading};
use flexkin::delta::DeltaGeometry;
use flexkin_robot::{LinkSection, Robot, Sensor};
use flexkin_sim::DeltaConfig;

use crate::{PAPER, TWO_PLATEN};

#[test]
fn paper_file_gives_the_cores_paper_geometry_exactly() {
    let r = Robot::from_toml_str(PAPER, "paper.toml").unwrap();
    // Bit for bit: the file's decimals parse to the same doubles as DeltaGeometry::paper()'s.
    assert_eq!(r.geometry, DeltaGeometry::paper());
    assert_eq!(r.arrangement, Arrangement::PlatformAndElbow);
    assert_eq!(r.modes, 2);
    assert!(matches!(r.sensor, Sensor::Two(_)));
    assert_eq!(r.channels.len(), 9);
    let c = r.channel(Reading::Elbow, 2).unwrap();
    assert_eq!(c.name, "q_na3");
    assert_eq!(c.counts_per_rev, 1 << 20);
    // The model's angle of a count: 2^18 counts of a 2^20-count encoder are a quarter turn.
    assert_eq!(c.angle(1 << 18), PI / 2.0);
}

#[test]
fn paper_file_gives_the_simulators_paper_preset_exactly() {
    // The simulator's own defaults are the paper's Table 1/2 robot: the robot block written into
    // the simulator's config must leave the paper preset unchanged.
    let r = Robot::from_toml_str(PAPER, "paper.toml").unwrap();
    let preset = DeltaConfig::default();
    let c = r.delta_config(&preset).unwrap();
    assert_eq!(c, preset);
}

/// `(β_1 L)²` of a uniform Euler–Bernoulli beam: π² pinned-pinned, 1.875104068711961² clamped-free.
fn analytic_f1(ei: f64, rho_a: f64, l: f64, beta_l: f64) -> f64 {
    beta_l * beta_l * (ei / (rho_a * l.powi(4))).sqrt() / (2.0 * PI)
}

#[test]
fn first_link_frequency_matches_euler_bernoulli() {
    let r = Robot::from_toml_str(PAPER, "paper.toml").unwrap();
    // EI and ρA from the paper's numbers, by hand: E b h³/12 and ρ b h.
    let (ei, rho_a) = (
        71.0e9 * 0.015 * 0.003_f64.powi(3) / 12.0,
        2740.0 * 0.015 * 0.003,
    );
    assert!((r.link.ei() - ei).abs() <= 1e-12 * ei);
    assert!((r.link.rho_a() - rho_a).abs() <= 1e-12 * rho_a);
    let check = r.check(7).unwrap();
    let f1 = check.frequencies_hz[0];
    let exact = analytic_f1(ei, rho_a, 0.400, PI);
    // 10 cubic Hermite elements: the frequency error falls as h⁴, ~1e-6 here; 1e-5 allowed.
    let rel = (f1 - exact) / exact;
    eprintln!("pinned-pinned f1 = {f1:.6} Hz, analytic {exact:.6} Hz, rel {rel:.2e}");
    assert!(rel.abs() < 1e-5, "f1 {f1} vs {exact}");
    // The FEM is a Rayleigh–Ritz bound from above.
    assert!(f1 >= exact * (1.0 - 1e-12));
    // The sensor's mode-1 gain: pinned-pinned tip deflection / tip slope = L/2 exactly
    // (LinkShape docs), and mode 2 does not turn the tip.
    let [s1, d1] = check.mode_gains[0];
    assert!((d1 / s1 - 0.200).abs() < 1e-9, "{}", d1 / s1);
    assert!(check.mode_gains[1][0].abs() < 1e-9);
    // The constant gain of the pinned-pinned modal model, seen from the root tangent: L/2 too.
    let g = check.constant_gain.unwrap();
    assert!((g - 0.200).abs() < 1e-4, "{g}");

    // Clamped-free, 3 elements (the paper's model): the README's g = 0.29059 m/rad, and f1
    // against (1.8751)².
    let cf = PAPER
        .replace(
            "boundary = \"pinned-pinned\"",
            "boundary = \"clamped-free\"",
        )
        .replace("elements = 10", "elements = 3")
        .replace(
            "arrangement = \"platform-and-elbow\"",
            "arrangement = \"B\"",
        );
    let r = Robot::from_toml_str(&cf, "cf.toml").unwrap();
    let check = r.check(1).unwrap();
    let exact = analytic_f1(ei, rho_a, 0.400, 1.875_104_068_711_961);
    let rel = (check.frequencies_hz[0] - exact) / exact;
    eprintln!(
        "clamped-free (3 el.) f1 = {:.6} Hz, analytic {exact:.6} Hz, rel {rel:.2e}",
        check.frequencies_hz[0]
    );
    // 3 elements: 1.0e-4 measured; 2e-4 allowed, and an upper bound as every Rayleigh–Ritz value.
    assert!(rel.abs() < 2e-4 && rel >= 0.0, "{rel}");
    let g = check.constant_gain.unwrap();
    assert!((g - 0.29059).abs() < 5e-6, "{g}");
}

#[test]
fn paper_workspace_grid_is_reachable() {
    let r = Robot::from_toml_str(PAPER, "paper.toml").unwrap();
    let reach = r.reachability(7);
    assert_eq!(reach.total, 343);
    assert_eq!(
        reach.reachable + reach.no_assembly + reach.singular + reach.other,
        343
    );
    // Every motor angle within ±0.5 rad assembles on the paper's robot (its excitation runs there).
    assert_eq!(reach.reachable, 343);
    // The TCP below the base: z < 0 everywhere; the symmetric grid gives a box symmetric in y.
    assert!(reach.tcp_box[2][1] < 0.0);
    assert!((reach.tcp_box[1][0] + reach.tcp_box[1][1]).abs() < 1e-12);
}

#[test]
fn two_platen_robot_with_other_dimensions_parses() {
    let r = Robot::from_toml_str(TWO_PLATEN, "two_platen.toml").unwrap();
    assert_eq!(r.link.platens, 2);
    assert_eq!(r.geometry.base_radius(), 0.120);
    assert_eq!(r.geometry.lower_arm(), 0.450);
    let LinkSection::Rectangular {
        width, thickness, ..
    } = r.link.section
    else {
        panic!("section form expected")
    };
    // Two platens: EI and ρA double, the frequencies do not change (sim LinkSpec docs).
    let one = 71.0e9 * width * thickness.powi(3) / 12.0;
    assert!((r.link.ei() - 2.0 * one).abs() <= 1e-12 * one);
    let one_platen = Robot::from_toml_str(
        &TWO_PLATEN.replace("platens = 2", "platens = 1"),
        "one.toml",
    )
    .unwrap();
    let (f2, f1) = (r.check(3).unwrap(), one_platen.check(3).unwrap());
    for (a, b) in f2.frequencies_hz.iter().zip(&f1.frequencies_hz) {
        assert!((a - b).abs() <= 1e-9 * b, "{a} vs {b}");
    }
    assert!((r.link.mass() - 2.0 * one_platen.link.mass()).abs() < 1e-15);
    let exact = analytic_f1(r.link.ei(), r.link.rho_a(), 0.450, PI);
    assert!(((f2.frequencies_hz[0] - exact) / exact).abs() < 1e-5);
    // Into the simulator's config: its LinkSpec carries the platens and gives the same EI.
    let c = r.delta_config(&DeltaConfig::default()).unwrap();
    assert_eq!(c.link.platens, 2);
    assert!((c.link.ei() - r.link.ei()).abs() <= 1e-12 * r.link.ei());
    assert_eq!(c.geometry.upper_arm_length, 0.180);
    assert_eq!(c.sample_rate, 1000.0);
}
