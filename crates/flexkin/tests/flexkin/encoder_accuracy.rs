//! The Savitzky–Golay differentiator on quantised encoder signals of a
//! known two-tone signal (platen f1 = 15.4 Hz, f2 = 96.6 Hz; 1e-2 and 1e-3 rad), errors against
//! the analytic derivatives, bounded by tolerances derived from the resolution (`(q/2)‖c‖₁`) and
//! the filter's analytic frequency response (bias) — nothing fitted to the output.
//!
//! Run with `--nocapture` to print the table that the rustdoc of `flexkin::encoder` and the
//! README quote.
// Index loops over DOFs and samples mirror the maths.
#![allow(clippy::needless_range_loop)]
use crate::encoder_support;

use encoder_support::*;
use flexkin::encoder::SavitzkyGolay;

fn check(label: &str, st: &Stats) {
    let fp = 1e-9; // floating-point slack, relative to the bound
    // Quantisation part: rigorous worst case |Σ cᵢ eᵢ| ≤ (q/2)‖c‖₁.
    assert!(
        st.q_rate_max <= st.rate_qbound * (1.0 + fp),
        "{label}: rate q-part"
    );
    assert!(
        st.q_acc_max <= st.acc_qbound * (1.0 + fp),
        "{label}: acc q-part"
    );
    // Total: bias (analytic frequency response) + quantisation bound.
    assert!(
        st.rate_max <= (st.rate_bias + st.rate_qbound) * (1.0 + fp),
        "{label}: rate"
    );
    assert!(
        st.acc_max <= (st.acc_bias + st.acc_qbound) * (1.0 + fp),
        "{label}: acc"
    );
    // White-noise model of quantisation, σ = q/√12 through ‖c‖₂: RMS within ±25%.
    for (m, p) in [(st.q_rate_rms, st.rate_qrms), (st.q_acc_rms, st.acc_qrms)] {
        assert!(
            (0.75..1.25).contains(&(m / p)),
            "{label}: rms {m:.3e} vs white-noise prediction {p:.3e}"
        );
    }
}

#[test]
fn acceptance_5_differentiator_errors_table() {
    // Peak magnitudes of the signal's rate and acceleration (sum of the two amplitudes).
    let (w1, w2) = (std::f64::consts::TAU * F1, std::f64::consts::TAU * F2);
    let rate_amp = A1 * w1 + A2 * w2;
    let acc_amp = A1 * w1 * w1 + A2 * w2 * w2;
    println!(
        "| counts/rev | f_s | SG (N, order, lag) | delay | rate max err, rad/s (bound) | % of {rate_amp:.3} | acc max err, rad/s² (bound) | % of {acc_amp:.0} | quantisation-only acc rms: meas / pred |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let mut rows = Vec::new();
    for bits in [16u32, 20, 23] {
        let cpr = 1u64 << bits;
        rows.push((bits, 1000.0, "9, 4, 4", run::<9>(cpr, 1000.0, 4, 4, 1.0)));
        rows.push((bits, 1000.0, "7, 4, 3", run::<7>(cpr, 1000.0, 4, 3, 1.0)));
        rows.push((
            bits,
            10000.0,
            "41, 4, 20",
            run::<41>(cpr, 10000.0, 4, 20, 1.0),
        ));
        rows.push((
            bits,
            10000.0,
            "21, 4, 10",
            run::<21>(cpr, 10000.0, 4, 10, 1.0),
        ));
    }
    for (bits, fs, filt, st) in &rows {
        println!(
            "| 2^{bits} | {} kHz | {filt} | {:.1} ms | {:.2e} ({:.2e}) | {:.2}% | {:.2e} ({:.2e}) | {:.2}% | {:.2e} / {:.2e} |",
            fs / 1000.0,
            st.delay * 1e3,
            st.rate_max,
            st.rate_bias + st.rate_qbound,
            100.0 * st.rate_max / rate_amp,
            st.acc_max,
            st.acc_bias + st.acc_qbound,
            100.0 * st.acc_max / acc_amp,
            st.q_acc_rms,
            st.acc_qrms
        );
        check(&format!("2^{bits} {fs} {filt}"), st);
    }
    // Finer resolution never makes the quantisation part worse (same filter, same signal).
    for k in 0..4 {
        assert!(rows[k].3.q_acc_rms > rows[k + 4].3.q_acc_rms);
        assert!(rows[k + 4].3.q_acc_rms > rows[k + 8].3.q_acc_rms);
    }
}

/// The causal (lag 0) filter has no delay but a far larger noise gain and bias: quantify it.
#[test]
fn causal_filter_costs_noise_and_bias() {
    let centred = run::<7>(1 << 20, 1000.0, 4, 3, 0.5);
    let causal = run::<7>(1 << 20, 1000.0, 4, 0, 0.5);
    println!("centred {centred:?}\ncausal {causal:?}");
    check("causal", &causal);
    assert_eq!(causal.delay, 0.0);
    println!(
        "N=7 p=4 1 kHz 2^20: acc noise gain causal/centred {:.2}, acc bias causal {:.3e} vs centred {:.3e} rad/s²",
        causal.acc_qrms / centred.acc_qrms,
        causal.acc_bias,
        centred.acc_bias
    );
    assert!(causal.acc_qrms > centred.acc_qrms && causal.rate_qrms > centred.rate_qrms);
}

/// Exactness on polynomials (independent truth: analytic derivatives of a quartic).
#[test]
fn savitzky_golay_exact_on_quartic() {
    let q = 1e-9; // rad per count: counts carry the polynomial to ~1e-9 rad
    let fs = 2000.0;
    let mut sg = SavitzkyGolay::<11>::new(q, fs, 4, 2).unwrap();
    let p = |t: f64| {
        [
            (((0.3 * t - 0.2) * t + 0.5) * t - 1.0) * t + 0.1,
            ((1.2 * t - 0.6) * t + 1.0) * t - 1.0,
            (3.6 * t - 1.2) * t + 1.0,
        ]
    };
    let mut last = None;
    for i in 0..40 {
        let t = i as f64 / fs;
        // Exact integer counts of a polynomial whose values are multiples of q: scale by 1/q.
        let counts = (p(t)[0] / q).round() as i64;
        last = sg.push(counts).map(|d| (t, d));
    }
    let (t, d) = last.unwrap();
    let tr = p(t - d.delay);
    // Residual is quantisation (≤ q/2 per sample) through the filter: bound it.
    let wc = sg.noise_gains(flexkin::encoder::NoiseCriterion::WorstCase);
    assert!(
        (d.angle - tr[0]).abs()
            <= 0.5
                * q
                * sg.coefficients(0)
                    .unwrap()
                    .iter()
                    .map(|c| c.abs())
                    .sum::<f64>()
                + 1e-12
    );
    assert!((d.rate - tr[1]).abs() <= 0.5 * q * wc.rate * 1.000001);
    assert!((d.acceleration - tr[2]).abs() <= 0.5 * q * wc.acceleration * 1.000001);
    assert!((d.delay - 2.0 / fs).abs() < 1e-15);
}

/// Bandwidth and delay as documented: the centred 9-tap quartic at 1 kHz.
#[test]
fn bandwidth_and_delay() {
    let sg = SavitzkyGolay::<9>::new(1e-6, 1000.0, 4, 4).unwrap();
    assert!((sg.delay() - 4e-3).abs() < 1e-15);
    let b1 = sg.bandwidth(1, 0.01).unwrap();
    let b2 = sg.bandwidth(2, 0.01).unwrap();
    println!("N=9 p=4 1 kHz: 1% bandwidth rate {b1:.1} Hz, acc {b2:.1} Hz");
    // At the bandwidth the relative error is exactly the tolerance, below it smaller.
    let w = std::f64::consts::TAU * b2;
    assert!((sg.response_error(2, w).unwrap() / (w * w) - 0.01).abs() < 1e-6);
    let w = 0.5 * w;
    assert!(sg.response_error(2, w).unwrap() / (w * w) < 0.01);
    assert!(b2 > 20.0 && b2 < 200.0);
}
