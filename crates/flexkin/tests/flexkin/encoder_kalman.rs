//! The modal Kalman observer (no delay) on quantised encoder signals of the two-tone tip slope:
//! errors bounded by its frequency response at the signal's true frequencies (which captures a
//! model-frequency mismatch) plus the worst-case quantisation through its impulse response; and
//! mode separation from one sensor, fixing the paper's sensor's mode-2 error.
// Index loops over samples mirror the maths.
#![allow(clippy::needless_range_loop)]
use crate::encoder_support;
use crate::estimator_support;

use encoder_support::{A1, A2, F1, F2, theta};
use flexkin::encoder::{
    Encoder, EncoderError, KalmanOutput, ModalKalman, NoiseCriterion, OscillatorMode,
};
use flexkin::estimator::tip_slope_gains;
use std::f64::consts::TAU;

fn observer(model_w: [f64; 2], sa: f64, q: f64, fs: f64) -> ModalKalman<4> {
    let modes = model_w.map(|omega| OscillatorMode {
        omega,
        zeta: 0.0,
        accel_noise: sa,
    });
    ModalKalman::<4>::new(&modes, q, fs, 0.0).unwrap()
}

struct KStats {
    rate_max: f64,
    acc_max: f64,
    rate_bound: f64,
    acc_bound: f64,
    q_acc_rms: f64,
    q_acc_rms_pred: f64,
    settle: f64,
}

/// Runs 1 s of the signal after the observer's settling time (to 1e-9).
fn run(model_w: [f64; 2], sa: f64, cpr: u64, fs: f64) -> KStats {
    let mut enc = Encoder::new(cpr, fs).unwrap();
    let q = enc.quantum();
    let mut kf = observer(model_w, sa, q, fs);
    let mut exact = kf; // same gains, fed the unquantised angle
    let skip = kf.settling_samples(1e-9).unwrap();
    let n = skip + fs as usize;
    let (mut rm, mut am, mut qa2, mut cnt) = (0.0f64, 0.0f64, 0.0, 0usize);
    for i in 0..n {
        let t = i as f64 / fs;
        let th = theta(t);
        let d = kf.push(enc.read(th[0]).unwrap());
        let de = exact.update(th[0]).unwrap();
        if i >= skip {
            rm = rm.max((d.rate - th[1]).abs());
            am = am.max((d.acceleration - th[2]).abs());
            qa2 += (d.acceleration - de.acceleration).powi(2);
            cnt += 1;
        }
    }
    let (w1, w2) = (TAU * F1, TAU * F2);
    let bias = |d| A1 * kf.response_error(d, w1).unwrap() + A2 * kf.response_error(d, w2).unwrap();
    let wc = kf.noise_gains(NoiseCriterion::WorstCase);
    let rms = kf.noise_gains(NoiseCriterion::Rms);
    KStats {
        rate_max: rm,
        acc_max: am,
        rate_bound: bias(1) + 0.5 * q * wc.rate,
        acc_bound: bias(2) + 0.5 * q * wc.acceleration,
        q_acc_rms: (qa2 / cnt as f64).sqrt(),
        q_acc_rms_pred: q / 12f64.sqrt() * rms.acceleration,
        settle: skip as f64 / fs,
    }
}

#[test]
fn kalman_errors_table_and_bounds() {
    let fem = estimator_support::platen();
    let rate_amp = A1 * TAU * F1 + A2 * TAU * F2;
    let acc_amp = A1 * (TAU * F1).powi(2) + A2 * (TAU * F2).powi(2);
    println!(
        "| counts/rev | f_s | model frequencies | settling (1e-9) | rate max err, rad/s (bound) | % of {rate_amp:.3} | acc max err, rad/s² (bound) | % of {acc_amp:.0} | quantisation-only acc rms: meas / pred |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for bits in [16u32, 20, 23] {
        for fs in [1000.0, 10000.0] {
            for (name, w) in [
                ("FEM 3-el 15.42, 96.94 Hz", [fem.omega[0], fem.omega[1]]),
                ("exact 15.4, 96.6 Hz", [TAU * F1, TAU * F2]),
            ] {
                let st = run(w, 0.1, 1 << bits, fs);
                println!(
                    "| 2^{bits} | {} kHz | {name} | {:.0} ms | {:.2e} ({:.2e}) | {:.2}% | {:.2e} ({:.2e}) | {:.2}% | {:.2e} / {:.2e} |",
                    fs / 1000.0,
                    st.settle * 1e3,
                    st.rate_max,
                    st.rate_bound,
                    100.0 * st.rate_max / rate_amp,
                    st.acc_max,
                    st.acc_bound,
                    100.0 * st.acc_max / acc_amp,
                    st.q_acc_rms,
                    st.q_acc_rms_pred
                );
                let label = format!("2^{bits} {fs} {name}");
                assert!(st.rate_max <= st.rate_bound * (1.0 + 1e-6), "{label}: rate");
                assert!(st.acc_max <= st.acc_bound * (1.0 + 1e-6), "{label}: acc");
                let r = st.q_acc_rms / st.q_acc_rms_pred;
                assert!((0.75..1.25).contains(&r), "{label}: rms ratio {r}");
            }
        }
    }
}

/// Exact sinusoid at a modelled frequency, no quantisation to speak of: the observer converges to
/// zero error (its frequency response equals (iω)ᵈ at the modes, as a Kalman filter on a
/// noiseless oscillator must).
#[test]
fn kalman_is_unbiased_at_modelled_frequencies() {
    let (w1, w2) = (TAU * 15.4, TAU * 96.6);
    let kf = observer([w1, w2], 0.1, 1e-9, 5000.0);
    for w in [w1, w2] {
        for d in 0..3 {
            let e = kf.response_error(d, w).unwrap() / w.powi(d as i32);
            assert!(e < 1e-8, "d {d} ω {w}: rel error {e}");
        }
    }
    // Away from the modes it is biased: that is the bandwidth limit.
    assert!(kf.response_error(2, TAU * 50.0).unwrap() / (TAU * 50.0f64).powi(2) > 1e-3);
    // Mode outputs separate the tones: mode 1 passes ω1 and rejects ω2, and vice versa.
    let mag = |out, w| {
        let (re, im) = kf.frequency_response(out, w).unwrap();
        (re * re + im * im).sqrt()
    };
    assert!((mag(KalmanOutput::Mode(0, 0), w1) - 1.0).abs() < 1e-8);
    assert!(mag(KalmanOutput::Mode(0, 0), w2) < 1e-8);
    assert!(mag(KalmanOutput::Mode(1, 0), w1) < 1e-8);
    assert!((mag(KalmanOutput::Mode(1, 0), w2) - 1.0).abs() < 1e-8);
}

/// One tip-slope encoder, two-mode observer: mode 1's share through the mode-1 gain and mode 2's
/// through the mode-2 gain removes the error that dominates the paper's one-gain sensor when
/// mode 2 is excited (compare `encoder_pipeline.rs`: 134% acceleration error).
#[test]
fn mode_separation_fixes_mode_two_error() {
    let m = estimator_support::platen();
    let g1 = tip_slope_gains(&m, 0).unwrap().tip_deflection_gains()[0];
    let g2 = tip_slope_gains(&m, 1).unwrap().tip_deflection_gains()[0];
    let (x1, x2) = (m.shape(0), m.shape(1));
    let (w1, w2) = (m.omega[0], m.omega[1]);
    let (a1, a2) = (1e-2 / x1[7], 1e-3 / x2[7]);
    let fs = 10_000.0;
    let mut enc = Encoder::new(1 << 20, fs).unwrap();
    let q = enc.quantum();
    let mut kf = observer([w1, w2], 0.1, q, fs);
    let skip = kf.settling_samples(1e-9).unwrap();
    let (mut e_sep, mut e_one, mut tmax) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
    for i in 0..skip + 10_000 {
        let t = i as f64 / fs;
        let (s1, c1) = (w1 * t).sin_cos();
        let (s2, c2) = (w2 * t + 0.7).sin_cos();
        let th = a1 * x1[7] * s1 + a2 * x2[7] * s2;
        let de = [
            a1 * x1[6] * s1 + a2 * x2[6] * s2,
            a1 * x1[6] * w1 * c1 + a2 * x2[6] * w2 * c2,
            -a1 * x1[6] * w1 * w1 * s1 - a2 * x2[6] * w2 * w2 * s2,
        ];
        let d = kf.push(enc.read(th).unwrap());
        let (m1, m2) = (kf.mode(0).unwrap(), kf.mode(1).unwrap());
        if i >= skip {
            let one = [d.angle, d.rate, d.acceleration];
            for k in 0..3 {
                let sep = g1 * m1[k] + g2 * m2[k];
                e_sep[k] = e_sep[k].max((sep - de[k]).abs());
                e_one[k] = e_one[k].max((g1 * one[k] - de[k]).abs());
                tmax[k] = tmax[k].max(de[k].abs());
            }
        }
    }
    // Bound for the separated estimate: quantisation through each mode's output, times |g_k|
    // (the observer is unbiased at both modelled frequencies, tested above).
    for (k, name) in ["deflection", "rate", "acceleration"].iter().enumerate() {
        let qb = 0.5
            * q
            * (g1.abs()
                * kf.noise_gain(KalmanOutput::Mode(0, k), NoiseCriterion::WorstCase)
                    .unwrap()
                + g2.abs()
                    * kf.noise_gain(KalmanOutput::Mode(1, k), NoiseCriterion::WorstCase)
                        .unwrap());
        let bias = (0..2)
            .map(|j| {
                let w = [w1, w2][j];
                let amp = [a1 * x1[7], a2 * x2[7]][j];
                let ideal = [g1, g2][j];
                let (r1, i1) = kf.frequency_response(KalmanOutput::Mode(0, k), w).unwrap();
                let (r2, i2) = kf.frequency_response(KalmanOutput::Mode(1, k), w).unwrap();
                // (iω)^k times the right gain is the ideal response of the combined output.
                let (ir, ii) = match k {
                    0 => (ideal, 0.0),
                    1 => (0.0, ideal * w),
                    _ => (-ideal * w * w, 0.0),
                };
                let (re, im) = (g1 * r1 + g2 * r2 - ir, g1 * i1 + g2 * i2 - ii);
                amp * (re * re + im * im).sqrt()
            })
            .sum::<f64>();
        println!(
            "tip {name}: separated max error {:.3e} ({:.3}%, bound {:.3e}); one-gain {:.3e} ({:.1}%)",
            e_sep[k],
            100.0 * e_sep[k] / tmax[k],
            bias + qb,
            e_one[k],
            100.0 * e_one[k] / tmax[k]
        );
        assert!(e_sep[k] <= (bias + qb) * (1.0 + 1e-6), "{name}");
        assert!(e_sep[k] < 0.05 * e_one[k], "{name}: separation must help");
    }
}

#[test]
fn kalman_rejects_bad_input() {
    let ok = OscillatorMode {
        omega: 100.0,
        zeta: 0.01,
        accel_noise: 0.1,
    };
    let mk = |m: OscillatorMode| ModalKalman::<2>::new(&[m], 1e-6, 1000.0, 0.0);
    assert!(mk(ok).is_ok());
    for bad in [f64::NAN, f64::INFINITY, -1.0] {
        assert!(mk(OscillatorMode { omega: bad, ..ok }).is_err());
        assert!(mk(OscillatorMode { zeta: bad, ..ok }).is_err());
        assert!(
            mk(OscillatorMode {
                accel_noise: bad,
                ..ok
            })
            .is_err()
        );
        assert!(ModalKalman::<2>::new(&[ok], bad, 1000.0, 0.0).is_err());
        assert!(ModalKalman::<2>::new(&[ok], 1e-6, bad, 0.0).is_err());
        assert!(ModalKalman::<2>::new(&[ok], 1e-6, 1000.0, bad).is_err());
    }
    assert!(mk(OscillatorMode { zeta: 1.0, ..ok }).is_err());
    assert!(
        mk(OscillatorMode {
            accel_noise: 0.0,
            ..ok
        })
        .is_err()
    );
    // Above Nyquist.
    assert!(
        mk(OscillatorMode {
            omega: TAU * 600.0,
            ..ok
        })
        .is_err()
    );
    // Wrong mode count for S.
    assert!(ModalKalman::<4>::new(&[ok], 1e-6, 1000.0, 0.0).is_err());
    assert!(ModalKalman::<3>::new(&[ok], 1e-6, 1000.0, 0.0).is_err());
    // Rigid (ω = 0) and damped modes are accepted.
    assert!(mk(OscillatorMode { omega: 0.0, ..ok }).is_ok());
    let mut kf = mk(ok).unwrap();
    kf.push(5);
    let before = kf;
    assert_eq!(kf.update(f64::NAN), Err(EncoderError::NonFiniteAngle));
    assert_eq!(kf, before);
    assert!(kf.mode(1).is_none());
    assert!(
        kf.frequency_response(KalmanOutput::Mode(1, 0), 1.0)
            .is_none()
    );
    assert!(kf.frequency_response(KalmanOutput::Total(3), 1.0).is_none());
    assert!(
        kf.frequency_response(KalmanOutput::Total(0), f64::NAN)
            .is_none()
    );
    assert!(kf.settling_samples(0.0).is_none());
}
