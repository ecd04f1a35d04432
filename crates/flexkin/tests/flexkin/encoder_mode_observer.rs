//! The forced-mode observer against analytic motions of a damped oscillator.
//!
//! Physics: a mode `ä + 2ζωȧ + ω²a = f` driven by a smooth force has the closed-form response
//! `a = A sin Ωt` for `f = (ω² − Ω²) A sin Ωt + 2ζωΩ A cos Ωt`, and without force the free decay
//! `a = e^{−ζωt} cos ω_d t`. The observer is told ω and ζ, not f; measured every sample with
//! 2^20-count-like noise, it must give ȧ and ä at the newest sample (no delay) within a few per
//! cent of the motion once settled, and its discretisation must be the exact one.

use flexkin::encoder::{EncoderError, ModeObserver};

const FS: f64 = 1000.0;
const OMEGA: f64 = 272.0; // the paper platen's first pinned-pinned mode, rad/s
const ZETA: f64 = 0.014;

/// Deterministic noise of standard deviation `sigma` (uniform, like quantisation).
fn noise(k: usize, sigma: f64) -> f64 {
    let x = ((k as u64)
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407)
        >> 11) as f64
        / (1u64 << 53) as f64;
    (x - 0.5) * sigma * 12f64.sqrt()
}

fn run(
    obs: &mut ModeObserver,
    a: impl Fn(f64) -> [f64; 3],
    sigma: f64,
    settle: usize,
    n: usize,
) -> [f64; 2] {
    let (mut er, mut ea, mut mr, mut ma) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..n {
        let t = k as f64 / FS;
        let [x, xd, xdd] = a(t);
        let e = obs.update(x + noise(k, sigma)).unwrap();
        mr = mr.max(xd.abs());
        ma = ma.max(xdd.abs());
        if k >= settle {
            er = er.max((e.rate - xd).abs());
            ea = ea.max((e.acceleration - xdd).abs());
        }
    }
    [er / mr, ea / ma]
}

#[test]
fn a_forced_mode_is_followed_at_the_newest_sample_without_knowing_the_force() {
    // 20 Hz forcing of a 43 Hz mode, 1 mm: below resonance, as the robot drives its links.
    let (amp, big) = (1e-3, 2.0 * std::f64::consts::PI * 20.0);
    let motion = |t: f64| {
        let (s, c) = (big * t).sin_cos();
        [amp * s, amp * big * c, -amp * big * big * s]
    };
    // Noise-free the error is the observer's bias on a force it does not know (measured 2.9 %
    // of the acceleration); with a 2^20
    // encoder's q/√12 through the loop's ≈ 0.1 m/rad (4e-8 m) the noise it passes adds to it.
    for (sigma, rate_tol, acc_tol) in [(4e-11, 0.002, 0.05), (4e-8, 0.01, 0.10)] {
        let mut obs = ModeObserver::new(OMEGA, ZETA, FS, sigma * sigma, 1e8).unwrap();
        let [r, a] = run(&mut obs, motion, sigma, 300, 2000);
        assert!(
            r < rate_tol && a < acc_tol,
            "sigma {sigma:e}: rate {r:.2e}, acceleration {a:.2e}"
        );
    }
}

#[test]
fn a_free_vibration_at_the_mode_frequency_is_followed_with_no_force() {
    let wd = OMEGA * (1.0 - ZETA * ZETA).sqrt();
    let motion = |t: f64| {
        // a = e^{−ζωt} cos ω_d t and its exact derivatives.
        let (s, c) = (wd * t).sin_cos();
        let e = (-ZETA * OMEGA * t).exp() * 5e-3;
        let zw = ZETA * OMEGA;
        let x = e * c;
        let xd = e * (-zw * c - wd * s);
        let xdd = e * ((zw * zw - wd * wd) * c + 2.0 * zw * wd * s);
        [x, xd, xdd]
    };
    let sigma = 4e-8;
    let mut obs = ModeObserver::new(OMEGA, ZETA, FS, sigma * sigma, 1e8).unwrap();
    // The first sample sets ȧ = 0 against ω·5 mm: judged after the start-up transient.
    let [r, a] = run(&mut obs, motion, sigma, 100, 1000);
    assert!(r < 0.01 && a < 0.01, "rate {r:.2e}, acceleration {a:.2e}");
}

#[test]
fn with_exact_measurements_a_free_mode_leaves_no_innovation() {
    // The discretisation is exact: a free oscillation measured without noise is predicted by
    // the transition alone, so once the force estimate has died out the innovation is round-off.
    let wd = OMEGA * (1.0 - ZETA * ZETA).sqrt();
    let mut obs = ModeObserver::new(OMEGA, ZETA, FS, 1e-20, 1e2).unwrap();
    let mut worst = 0.0f64;
    for k in 0..3000 {
        let t = k as f64 / FS;
        let y = 1e-3 * (-ZETA * OMEGA * t).exp() * (wd * t).cos();
        // Start from the exact state: the first update sets a; ȧ(0) = −ζω a(0) is small.
        let e = obs.update(y).unwrap();
        if k > 2000 {
            worst = worst.max(e.innovation.abs());
        }
    }
    // a(t) is ≈ 5e-5 m by then; an inexact transition would leave innovations of its error.
    assert!(worst < 1e-12, "innovation {worst:e} m");
}

#[test]
fn coasting_without_measurements_follows_the_free_mode() {
    // Once locked onto a free oscillation (force estimate ≈ 0), prediction alone is the exact
    // transition: 200 samples (0.2 s, ≈ 9 periods) with no measurement stay on the analytic
    // decay `e^{−ζωt} cos ω_d t`, and the next measurement's innovation is as small.
    let wd = OMEGA * (1.0 - ZETA * ZETA).sqrt();
    let a = |t: f64| 1e-3 * (-ZETA * OMEGA * t).exp() * (wd * t).cos();
    let mut obs = ModeObserver::new(OMEGA, ZETA, FS, 1e-20, 1e2).unwrap();
    assert!(
        obs.predict().is_none(),
        "nothing to predict before a measurement"
    );
    for k in 0..2000 {
        obs.update(a(k as f64 / FS)).unwrap();
    }
    let mut worst = 0.0f64;
    for k in 2000..2200 {
        let e = obs.predict().unwrap();
        assert_eq!(e.innovation, 0.0);
        worst = worst.max((e.value - a(k as f64 / FS)).abs());
    }
    let after = obs.update(a(2200.0 / FS)).unwrap();
    // a(t) ≈ 1.5e-4 m here; a drifting prediction would be off by a fraction of that.
    assert!(worst < 1e-11, "coasting off by {worst:e} m");
    assert!(after.innovation.abs() < 1e-11, "{}", after.innovation);
}

#[test]
fn bad_parameters_are_refused_by_name() {
    let bad = [
        ModeObserver::new(f64::NAN, ZETA, FS, 1e-12, 1e8),
        ModeObserver::new(OMEGA * 20.0, ZETA, FS, 1e-12, 1e8),
        ModeObserver::new(OMEGA, 1.0, FS, 1e-12, 1e8),
        ModeObserver::new(OMEGA, ZETA, 0.0, 1e-12, 1e8),
        ModeObserver::new(OMEGA, ZETA, FS, 0.0, 1e8),
        ModeObserver::new(OMEGA, ZETA, FS, 1e-12, -1.0),
    ];
    for (i, b) in bad.into_iter().enumerate() {
        assert!(
            matches!(
                b,
                Err(EncoderError::InvalidParameter(_) | EncoderError::InvalidRange(_))
            ),
            "case {i}: {b:?}"
        );
    }
    let mut obs = ModeObserver::new(OMEGA, ZETA, FS, 1e-12, 1e8).unwrap();
    obs.update(1e-3).unwrap();
    assert_eq!(obs.update(f64::NAN), Err(EncoderError::NonFiniteAngle));
    // The state was kept: the next good sample continues from it.
    assert!(obs.update(1e-3).unwrap().value.is_finite());
}

/// Found by a probe of the C ABI: `zeta = 1` was refused with "damping ratio (0 <= zeta < 1)
/// must be finite and > 0" (ζ = 0 is allowed), and a Riccati failure blamed `accel_noise,
/// noise_counts, quantum` — parameters the mode observer does not have. Each message now says
/// only what holds.
#[test]
fn refusals_say_the_range_that_holds_and_name_only_this_observers_parameters() {
    let e = ModeObserver::new(272.0, 1.0, 1000.0, 1.6e-15, 3.16e8)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("zeta") && e.contains("< 1") && !e.contains("> 0"),
        "{e}"
    );
    assert!(ModeObserver::new(272.0, 0.0, 1000.0, 1.6e-15, 3.16e8).is_ok());
    let e = ModeObserver::new(-1.0, 0.01, 1000.0, 1.6e-15, 3.16e8)
        .unwrap_err()
        .to_string();
    assert!(e.contains(">= 0") && !e.contains("> 0 "), "{e}");
    let e = ModeObserver::new(272.0, 0.01, 1000.0, 1.6e-15, 1e-300)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("forcing_noise") && !e.contains("noise_counts"),
        "{e}"
    );
}

/// Found by a probe of the Python API: finite but absurd measurements (±1e308 m) drove the
/// observer's state to infinity and its estimates to inf/NaN, returned as numbers. The update
/// that would overflow is refused and the state kept, so the next sane measurement continues.
#[test]
fn an_update_that_would_overflow_is_refused_and_the_state_kept() {
    let new = || ModeObserver::new(272.0, 0.014, 1000.0, 1.6e-15, 3.16e8).unwrap();
    let mut o = new();
    o.update(0.0).unwrap();
    o.update(1e-4).unwrap();
    for y in [1e308, 1e308] {
        match o.update(y) {
            Err(EncoderError::InvalidRange(what)) => assert!(what.contains("overflow"), "{what}"),
            other => panic!("{other:?}"),
        }
    }
    // Kept: the next sane sample continues as if the refused ones had not come.
    let mut fresh = new();
    fresh.update(0.0).unwrap();
    fresh.update(1e-4).unwrap();
    assert_eq!(o.update(2e-4).unwrap(), fresh.update(2e-4).unwrap());
    // Whatever an update returns is finite.
    for y in [-1e308, 1e308, 3e307] {
        if let Ok(e) = o.update(y) {
            let v = [e.value, e.rate, e.acceleration, e.force, e.innovation];
            assert!(v.iter().all(|x| x.is_finite()), "{e:?}");
        }
    }
}
