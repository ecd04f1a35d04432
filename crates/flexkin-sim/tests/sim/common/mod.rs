//! Signal analysis helpers for the tests (independent of the simulator).
#![allow(dead_code)]

use std::f64::consts::TAU;

/// |DTFT| of the Hann-windowed, mean-removed signal at frequency `f` (Hz).
pub fn hann_dtft(x: &[f64], dt: f64, f: f64) -> f64 {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let w = 0.5 - 0.5 * (TAU * k as f64 / (n - 1) as f64).cos();
        let ph = TAU * f * k as f64 * dt;
        re += w * (v - mean) * ph.cos();
        im -= w * (v - mean) * ph.sin();
    }
    (re * re + im * im).sqrt()
}

/// Frequency (Hz) of the largest spectral peak of `x` within [f_lo, f_hi]: a coarse scan of the
/// windowed DTFT, then golden-section refinement of its maximum.
pub fn peak_frequency(x: &[f64], dt: f64, f_lo: f64, f_hi: f64) -> f64 {
    let t = x.len() as f64 * dt;
    let df = 0.25 / t;
    let mut best = (f_lo, 0.0);
    let mut f = f_lo;
    while f <= f_hi {
        let a = hann_dtft(x, dt, f);
        if a > best.1 {
            best = (f, a);
        }
        f += df;
    }
    let (mut a, mut b) = (best.0 - df, best.0 + df);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..60 {
        let c = b - g * (b - a);
        let d = a + g * (b - a);
        if hann_dtft(x, dt, c) > hann_dtft(x, dt, d) {
            b = d;
        } else {
            a = c;
        }
    }
    0.5 * (a + b)
}

/// Local maxima of |x| (strict), as (index, value).
pub fn peaks(x: &[f64]) -> Vec<(usize, f64)> {
    (1..x.len() - 1)
        .filter(|&i| x[i] > x[i - 1] && x[i] >= x[i + 1] && x[i] > 0.0)
        .map(|i| (i, x[i]))
        .collect()
}
