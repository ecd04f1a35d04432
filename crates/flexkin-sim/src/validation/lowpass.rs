//! Zero-phase low-pass filter: a 4th-order Butterworth (two bilinear-transform biquads with
//! prewarped cutoff) run forward and backward, so the phase cancels and the magnitude response
//! is `1 / (1 + (f / f_c)^8)`. The ends are padded by odd reflection and the filter starts in its
//! steady state, so a slowly varying signal passes without start-up transients.

/// One Direct-Form-II-transposed biquad `(b0, b1, b2, a1, a2)` with `a0 = 1`.
#[derive(Clone, Copy)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
}

impl Biquad {
    /// Low-pass section with quality factor `q` and prewarped `k = tan(π f_c dt)`.
    fn lowpass(k: f64, q: f64) -> Self {
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Biquad {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
        }
    }

    /// Filters `x` in place, starting in the steady state of the constant input `x[0]`.
    fn run(&self, x: &mut [f64]) {
        let Some(&u) = x.first() else { return };
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let mut z2 = (b2 - a2) * u;
        let mut z1 = (b1 - a1) * u + z2;
        for v in x.iter_mut() {
            let xin = *v;
            let y = b0 * xin + z1;
            z1 = b1 * xin - a1 * y + z2;
            z2 = b2 * xin - a2 * y;
            *v = y;
        }
    }
}

/// `x` (uniformly sampled at interval `dt` s) low-passed at `cutoff_hz` with zero phase (module
/// docs). Gain 1 at DC, `1/2` at the cutoff, `2e-3` at 2.2 × the cutoff. A series shorter than
/// two samples, or a cutoff at or above Nyquist, is returned unchanged.
pub fn lowpass_zero_phase(x: &[f64], dt: f64, cutoff_hz: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 || !(cutoff_hz > 0.0 && cutoff_hz * dt < 0.5) {
        return x.to_vec();
    }
    let k = (std::f64::consts::PI * cutoff_hz * dt).tan();
    // Butterworth poles of order 4: Q = 1 / (2 cos(π/8)), 1 / (2 cos(3π/8)).
    let sections = [
        Biquad::lowpass(k, 1.0 / (2.0 * (std::f64::consts::PI / 8.0).cos())),
        Biquad::lowpass(k, 1.0 / (2.0 * (3.0 * std::f64::consts::PI / 8.0).cos())),
    ];
    // Ten periods of the cutoff (the slowest pole, Q = 1.31, decays by e^-24 over them), at most
    // the series length.
    let pad = ((10.0 / (cutoff_hz * dt)).ceil() as usize).min(n - 1);
    let mut y = Vec::with_capacity(n + 2 * pad);
    y.extend((1..=pad).rev().map(|i| 2.0 * x[0] - x[i]));
    y.extend_from_slice(x);
    y.extend((1..=pad).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));
    for _ in 0..2 {
        for s in &sections {
            s.run(&mut y);
        }
        y.reverse();
    }
    y[pad..pad + n].to_vec()
}
