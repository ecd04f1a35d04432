//! The hub's angular acceleration must bend the link, in both formulations of the hub
//! (regression: a kinematic hub joint driven by overwriting its velocity alone left the link
//! straight — tip deflection ~1e-19 m with gravity off; `drive.rs` adds the inertial loads).
//!
//! Independent truth, quasi-static Euler–Bernoulli: in the hub frame a segment at radius `R + x`
//! carries the Euler load `−m α×r = +ρA α (R + x) ẑ` per unit length (α = θ̈ about +y). A
//! cantilever under `q0 + q1 x` has tip deflection `q0 L⁴/(8EI) + 11 q1 L⁵/(120 EI)` (uniform
//! load, plus the linearly increasing load that is zero at the root), so
//! `w_tip(t) = ρA α(t) (R L⁴/8 + 11 L⁵/120) / EI`. For a slow hub, f = 0.25 Hz = f1/60, the
//! dynamic amplification is 1 + (f/f1)² ≈ 1.0003 and the free vibration left by the start is
//! ~f/f1 ≈ 1.6 % of the quasi-static amplitude; the chain's discretisation error at N = 12 is
//! ≈ 0.4 % (docs/design.md §7). Centrifugal stiffening is (ω/ω1)² < 1e-4. Tolerance: 4 % of the peak.

use flexkin_sim::{Config, HubConfig, HubDrive, simulate};

#[test]
fn slow_hub_bends_the_link_quasi_statically() {
    for drive in [HubDrive::Joint, HubDrive::HubFrame] {
        slow_hub(drive);
    }
}

fn slow_hub(drive: HubDrive) {
    let cfg = HubConfig {
        drive,
        duration: 1.0,
        amplitude: 0.5,
        frequency_hz: 0.25,
        gravity: false,
        ..HubConfig::default()
    };
    let rec = simulate(&Config::Hub(cfg.clone())).unwrap();
    let t = rec.get("t").unwrap();
    let w = rec.get("tip_deflection").unwrap();
    let hub = rec.get("hub_angle").unwrap();
    let (l, r) = (cfg.link.length, cfg.hub_radius);
    let c = cfg.link.rho_a() * (r * l.powi(4) / 8.0 + 11.0 * l.powi(5) / 120.0) / cfg.link.ei();
    let om = std::f64::consts::TAU * cfg.frequency_hz;
    let mut peak: f64 = 0.0;
    let mut worst: f64 = 0.0;
    let mut angle_err: f64 = 0.0;
    for ((&tk, &wk), &hk) in t.iter().zip(w).zip(hub) {
        angle_err = angle_err.max((hk - cfg.amplitude * (om * tk).sin()).abs());
        if tk < 0.2 {
            continue;
        }
        let alpha = -cfg.amplitude * om * om * (om * tk).sin();
        let expected = c * alpha;
        peak = peak.max(expected.abs());
        worst = worst.max((wk - expected).abs());
    }
    assert!(
        angle_err <= 1e-6,
        "{drive:?}: hub angle off its prescription by {angle_err:e} rad"
    );
    assert!(peak > 1e-5, "expected peak {peak}");
    assert!(
        worst < 0.04 * peak,
        "{drive:?}: max error {worst:e} m against a peak of {peak:e} m"
    );
}
