//! Encoder quantisation model, an online differentiator from counts, and encoder-resolution
//! requirements — the "real sensing" questions the paper leaves open (paper §4, docs/design.md §6).
//!
//! Everything here is `no_std` and allocation-free.
//!
//! - [`Encoder`]: an ideal incremental encoder (counts per revolution, sample rate) with optional
//!   deterministic, seeded Gaussian noise ([`SplitMix64`]) added before quantisation.
//! - [`SavitzkyGolay`]: a fixed-window least-squares polynomial (Savitzky–Golay) differentiator
//!   on the last `N` counts, giving angle, rate and acceleration at a chosen lag; `3N`
//!   multiply-adds per sample. Its delay, noise gains and accuracy bandwidth are computed from its
//!   coefficients ([`SavitzkyGolay::delay`], [`SavitzkyGolay::noise_gains`],
//!   [`SavitzkyGolay::response_error`], [`SavitzkyGolay::bandwidth`]).
//! - [`ModalKalman`]: a steady-state Kalman observer of the angle as a sum of the link's modes
//!   (frequencies from the modal model): no delay, `≈ 7·S` multiply-adds per sample, and per-mode
//!   outputs that separate modes from one sensor.
//! - [`required_resolution`]: the paper's open question — for a required tip-deflection,
//!   -velocity or -acceleration accuracy, with the virtual sensor's gain and the differentiator's
//!   noise gains (which encode its bandwidth and the sample rate), the encoder resolution needed.
//!
//! # Derivation of the resolution requirement
//! Rounding to a quantum `q = 2π / counts_per_rev` leaves an error `e` with `|e| ≤ q/2`; when the
//! angle moves many counts per sample it is close to white with standard deviation `q/√12`. A
//! linear differentiator `ŷ⁽ᵈ⁾ = Σ cᵢ yᵢ` (coefficients including `1/hᵈ`) turns it into an output
//! error bounded by `(q/2)·‖c‖₁` (always) with RMS `(q/√12)·‖c‖₂` (white-noise model). The
//! virtual sensor multiplies by its gain `g` (m/rad). Requiring `g·(q/2)·‖c‖₁ ≤ tol`
//! (worst case) or `g·(q/√12)·‖c‖₂ ≤ tol` (RMS) gives the largest admissible `q`, hence the
//! counts per revolution and bits. The differentiator's own bias (finite bandwidth, see
//! [`SavitzkyGolay::response_error`]) is separate and does not shrink with resolution.
//!
//! # Differentiator accuracy
//! Measured by the test `tests/encoder_accuracy.rs` on the tip slope
//! `θ(t) = 1e-2 sin(2π·15.4 t) + 1e-3 sin(2π·96.6 t + 0.7)` rad (the platen's f1, f2; docs/design.md
//! §2), 1 s, quantised by rounding, noiseless encoder. Errors are against the analytic derivatives
//! at the estimate's time stamp (newest sample minus [`SavitzkyGolay::delay`]), so they measure
//! accuracy, not delay. "(bound)" is the derived worst case `bias + (q/2)‖c‖₁` (bias from the
//! filter's frequency response at the two tones); the tests assert every measured maximum is
//! below it and that the quantisation-only RMS is within ±25% of the white-noise prediction
//! `(q/√12)‖c‖₂`. Percentages are of the peak rate 1.575 rad/s and peak acceleration 462 rad/s²
//! (sums of the tones' amplitudes). Multiply by the tip gain 0.29059 m/rad for the tip
//! deflection rate (m/s) and acceleration (m/s²).
//!
//! | counts/rev | f_s | SG (N, order, lag) | delay | rate max err, rad/s (bound) | % of 1.575 | acc max err, rad/s² (bound) | % of 462 | quantisation-only acc rms: meas / pred |
//! |---|---|---|---|---|---|---|---|---|
//! | 2^16 | 1 kHz | 9, 4, 4 | 4.0 ms | 6.73e-2 (8.89e-2) | 4.27% | 4.96e1 (7.46e1) | 10.74% | 1.23e1 / 1.23e1 |
//! | 2^16 | 1 kHz | 7, 4, 3 | 3.0 ms | 5.49e-2 (7.13e-2) | 3.49% | 7.48e1 (1.02e2) | 16.19% | 2.58e1 / 2.56e1 |
//! | 2^16 | 10 kHz | 41, 4, 20 | 2.0 ms | 3.77e-2 (9.39e-2) | 2.40% | 9.72e1 (2.43e2) | 21.05% | 2.21e1 / 2.43e1 |
//! | 2^16 | 10 kHz | 21, 4, 10 | 1.0 ms | 9.75e-2 (1.78e-1) | 6.19% | 6.01e2 (9.44e2) | 130.03% | 1.24e2 / 1.32e2 |
//! | 2^20 | 1 kHz | 9, 4, 4 | 4.0 ms | 4.56e-2 (4.75e-2) | 2.90% | 1.81e1 (1.99e1) | 3.92% | 7.51e-1 / 7.67e-1 |
//! | 2^20 | 1 kHz | 7, 4, 3 | 3.0 ms | 1.73e-2 (1.88e-2) | 1.10% | 9.06e0 (1.11e1) | 1.96% | 1.62e0 / 1.60e0 |
//! | 2^20 | 10 kHz | 41, 4, 20 | 2.0 ms | 4.41e-3 (8.43e-3) | 0.28% | 5.75e0 (1.62e1) | 1.25% | 1.52e0 / 1.52e0 |
//! | 2^20 | 10 kHz | 21, 4, 10 | 1.0 ms | 5.70e-3 (1.13e-2) | 0.36% | 3.26e1 (5.91e1) | 7.06% | 8.20e0 / 8.23e0 |
//! | 2^23 | 1 kHz | 9, 4, 4 | 4.0 ms | 4.49e-2 (4.51e-2) | 2.85% | 1.64e1 (1.67e1) | 3.56% | 9.64e-2 / 9.58e-2 |
//! | 2^23 | 1 kHz | 7, 4, 3 | 3.0 ms | 1.56e-2 (1.58e-2) | 0.99% | 5.54e0 (5.79e0) | 1.20% | 1.97e-1 / 2.00e-1 |
//! | 2^23 | 10 kHz | 41, 4, 20 | 2.0 ms | 2.91e-3 (3.44e-3) | 0.18% | 1.62e0 (2.94e0) | 0.35% | 1.87e-1 / 1.90e-1 |
//! | 2^23 | 10 kHz | 21, 4, 10 | 1.0 ms | 8.91e-4 (1.58e-3) | 0.06% | 3.96e0 (7.45e0) | 0.86% | 1.02e0 / 1.03e0 |
//!
//! Reading it: at coarse resolution quantisation dominates and a longer window helps; at fine
//! resolution the bias at 96.6 Hz dominates and a shorter window (wider bandwidth) helps — the
//! best window depends on the resolution, which is what [`required_resolution`] and
//! [`SavitzkyGolay::response_error`] let a designer trade. The causal filter (`lag = 0`) has no
//! delay but, for `N = 7`, order 4 at 1 kHz, 4.7× the acceleration noise and a bias of 193 vs
//! 5 rad/s² on this signal: online use needs either the delay or a model-based observer.
//!
//! **The model-based observer** [`ModalKalman`] (two oscillators, `σ_a = 0.1` rad·s^-3/2 each,
//! same signal, errors at the newest sample — no delay; measured by `tests/encoder_kalman.rs`
//! after its settling time, with the same kind of derived bound, here from the observer's
//! impulse response). "FEM 3-el" uses the 3-element model's f1, f2 (+0.1%, +0.35% off the
//! signal's): the resulting bias, not resolution, limits acceleration at 2^20 and finer.
//!
//! | counts/rev | f_s | model frequencies | settling (1e-9) | rate max err, rad/s (bound) | % of 1.575 | acc max err, rad/s² (bound) | % of 462 | quantisation-only acc rms: meas / pred |
//! |---|---|---|---|---|---|---|---|---|
//! | 2^16 | 1 kHz | FEM 3-el 15.42, 96.94 Hz | 210 ms | 4.21e-2 (6.50e-2) | 2.68% | 1.90e1 (3.20e1) | 4.11% | 3.23e0 / 2.93e0 |
//! | 2^16 | 1 kHz | exact 15.4, 96.6 Hz | 215 ms | 2.40e-2 (4.64e-2) | 1.52% | 1.06e1 (2.26e1) | 2.29% | 3.22e0 / 2.91e0 |
//! | 2^16 | 10 kHz | FEM 3-el 15.42, 96.94 Hz | 79 ms | 2.44e-2 (7.54e-2) | 1.55% | 8.69e0 (3.00e1) | 1.88% | 1.17e0 / 1.25e0 |
//! | 2^16 | 10 kHz | exact 15.4, 96.6 Hz | 80 ms | 1.70e-2 (6.52e-2) | 1.08% | 4.18e0 (2.36e1) | 0.90% | 1.16e0 / 1.24e0 |
//! | 2^20 | 1 kHz | FEM 3-el 15.42, 96.94 Hz | 98 ms | 8.02e-3 (9.70e-3) | 0.51% | 5.69e0 (7.44e0) | 1.23% | 6.44e-1 / 6.53e-1 |
//! | 2^20 | 1 kHz | exact 15.4, 96.6 Hz | 99 ms | 5.88e-3 (7.11e-3) | 0.37% | 1.72e0 (2.60e0) | 0.37% | 6.42e-1 / 6.50e-1 |
//! | 2^20 | 10 kHz | FEM 3-el 15.42, 96.94 Hz | 89 ms | 7.63e-3 (1.21e-2) | 0.48% | 6.00e0 (8.82e0) | 1.30% | 5.16e-1 / 5.15e-1 |
//! | 2^20 | 10 kHz | exact 15.4, 96.6 Hz | 90 ms | 6.22e-3 (1.02e-2) | 0.40% | 1.70e0 (4.13e0) | 0.37% | 5.14e-1 / 5.13e-1 |
//! | 2^23 | 1 kHz | FEM 3-el 15.42, 96.94 Hz | 92 ms | 2.51e-3 (2.76e-3) | 0.16% | 4.79e0 (5.00e0) | 1.04% | 1.67e-1 / 1.64e-1 |
//! | 2^23 | 1 kHz | exact 15.4, 96.6 Hz | 92 ms | 1.34e-3 (1.46e-3) | 0.09% | 4.47e-1 (5.59e-1) | 0.10% | 1.67e-1 / 1.63e-1 |
//! | 2^23 | 10 kHz | FEM 3-el 15.42, 96.94 Hz | 70 ms | 2.95e-3 (3.63e-3) | 0.19% | 4.95e0 (5.53e0) | 1.07% | 3.28e-1 / 3.31e-1 |
//! | 2^23 | 10 kHz | exact 15.4, 96.6 Hz | 70 ms | 2.69e-3 (3.07e-3) | 0.17% | 9.98e-1 (1.28e0) | 0.22% | 3.27e-1 / 3.30e-1 |
//!
//! From one tip-slope encoder the observer also separates the modes by frequency
//! ([`ModalKalman::mode`]): with each mode's share multiplied by its own tip gain, the tip
//! acceleration error on a platen moving in modes 1 + 2 (1e-2 / 1e-3 rad of tip slope, 2^20,
//! 10 kHz) drops from 132% (the paper's one-gain sensor) to 0.24% (`mode_separation_fixes_mode_two_error`).

use core::fmt;

use crate::math;

/// Errors of the encoder tools.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EncoderError {
    /// Counts per revolution must be ≥ 1.
    InvalidCountsPerRev,
    /// A parameter that must be finite and > 0 was not (sample rate, quantum, tolerance, gain);
    /// the text names it.
    InvalidParameter(&'static str),
    /// Noise standard deviation must be finite and ≥ 0.
    InvalidNoise,
    /// The angle was NaN or infinite; the encoder state (noise generator) was left unchanged.
    NonFiniteAngle,
    /// The angle is too large to count in an `i64` exactly (|angle / q| ≥ 2^52).
    AngleOutOfRange,
    /// Polynomial order must be 2..=4 (acceleration needs ≥ 2) and the window must hold at least
    /// `order + 1` samples.
    InvalidWindow {
        /// Window length `N`.
        window: usize,
        /// Polynomial order requested.
        order: usize,
    },
    /// The lag must be < the window length.
    InvalidLag {
        /// Lag requested, in samples.
        lag: usize,
        /// Window length `N`.
        window: usize,
    },
    /// No accuracy was requested.
    EmptySpec,
    /// The requirement needs more than 62 bits per revolution.
    Unreachable,
    /// The parameters are finite but their combination overflows `f64` (e.g. a differentiator
    /// whose coefficients or delay would be infinite, or a tolerance so loose its quantum is);
    /// the text says which.
    OutOfRange(&'static str),
    /// The observer design's Riccati iteration did not converge for these parameters.
    DesignNotConverged,
}

impl fmt::Display for EncoderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidCountsPerRev => write!(f, "counts per revolution must be >= 1"),
            Self::InvalidParameter(name) => write!(f, "{name} must be finite and > 0"),
            Self::InvalidNoise => write!(f, "noise standard deviation must be finite and >= 0"),
            Self::NonFiniteAngle => write!(f, "angle is not finite"),
            Self::AngleOutOfRange => write!(f, "angle too large to count exactly"),
            Self::InvalidWindow { window, order } => write!(
                f,
                "Savitzky-Golay order {order} with window {window}: need 2 <= order <= 4 and window >= order + 1"
            ),
            Self::InvalidLag { lag, window } => {
                write!(f, "lag {lag} samples must be < window {window}")
            }
            Self::EmptySpec => write!(f, "no accuracy requirement given"),
            Self::Unreachable => write!(f, "requirement needs more than 62 bits per revolution"),
            Self::OutOfRange(what) => write!(f, "out of range: {what}"),
            Self::DesignNotConverged => write!(
                f,
                "observer design: the Riccati iteration did not converge for these accel_noise, \
                 noise_counts, quantum and sample_rate (process to measurement noise ratio out \
                 of range)"
            ),
        }
    }
}

impl core::error::Error for EncoderError {}

/// SplitMix64 pseudo-random generator (Steele, Lea & Flood 2014): deterministic from its seed,
/// `no_std`, 64-bit state. Good enough for simulated sensor noise, not for cryptography.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator with the given seed.
    pub const fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// Next 64 uniformly distributed bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Standard normal deviate (Box–Muller; one of the pair is discarded to keep the state
    /// simple).
    pub fn next_gaussian(&mut self) -> f64 {
        let u1 = 1.0 - self.next_f64(); // (0, 1]: ln is finite
        let u2 = self.next_f64();
        math::sqrt(-2.0 * math::ln(u1)) * math::cos(2.0 * core::f64::consts::PI * u2)
    }
}

/// Largest noise standard deviation [`Encoder::with_noise`] accepts: 2^40 counts. The Gaussian
/// draw is bounded by ~8.6 σ, so a reading (|angle / q| < 2^52) plus noise stays below 2^53 and is
/// counted exactly, never saturated at the ends of `i64`.
pub const MAX_NOISE_COUNTS: f64 = (1u64 << 40) as f64;

/// An incremental encoder read at a fixed sample rate: angle → integer counts.
///
/// `counts = round(angle / q + n)`, `q = 2π / counts_per_rev` rad, `n` optional Gaussian noise in
/// counts (standard deviation `noise_counts`, seeded). Rounding (not truncation) makes the error
/// zero-mean, `|e| ≤ q/2` without noise; a real encoder's floor behaviour differs by the constant
/// `q/2`, which no derivative sees. Counts are multi-turn (no wrap). The angle's sign follows the
/// caller's convention.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Encoder {
    counts_per_rev: u64,
    sample_rate: f64,
    noise_counts: f64,
    rng: SplitMix64,
}

impl Encoder {
    /// A noiseless encoder with `counts_per_rev ≥ 1` and sample rate in Hz (finite, > 0).
    pub fn new(counts_per_rev: u64, sample_rate: f64) -> Result<Self, EncoderError> {
        if counts_per_rev == 0 {
            return Err(EncoderError::InvalidCountsPerRev);
        }
        if !(sample_rate.is_finite() && sample_rate > 0.0) {
            return Err(EncoderError::InvalidParameter("sample rate"));
        }
        Ok(Self {
            counts_per_rev,
            sample_rate,
            noise_counts: 0.0,
            rng: SplitMix64::new(0),
        })
    }

    /// Adds Gaussian noise of standard deviation `noise_counts` (in counts, 0 ..=
    /// [`MAX_NOISE_COUNTS`]) before
    /// quantisation, drawn from a [`SplitMix64`] seeded with `seed`.
    pub fn with_noise(mut self, noise_counts: f64, seed: u64) -> Result<Self, EncoderError> {
        if !(noise_counts.is_finite() && (0.0..=MAX_NOISE_COUNTS).contains(&noise_counts)) {
            return Err(EncoderError::InvalidNoise);
        }
        self.noise_counts = noise_counts;
        self.rng = SplitMix64::new(seed);
        Ok(self)
    }

    /// Counts per revolution.
    pub fn counts_per_rev(&self) -> u64 {
        self.counts_per_rev
    }

    /// Quantum `q = 2π / counts_per_rev` in rad per count.
    pub fn quantum(&self) -> f64 {
        2.0 * core::f64::consts::PI / self.counts_per_rev as f64
    }

    /// Sample rate in Hz.
    pub fn sample_rate(&self) -> f64 {
        self.sample_rate
    }

    /// Sample period in s.
    pub fn sample_period(&self) -> f64 {
        1.0 / self.sample_rate
    }

    /// Reads the encoder at the true angle `angle` (rad): quantised counts.
    pub fn read(&mut self, angle: f64) -> Result<i64, EncoderError> {
        if !angle.is_finite() {
            return Err(EncoderError::NonFiniteAngle);
        }
        let x = angle / self.quantum();
        if math::abs(x) >= (1u64 << 52) as f64 {
            return Err(EncoderError::AngleOutOfRange);
        }
        let n = if self.noise_counts > 0.0 {
            self.noise_counts * self.rng.next_gaussian()
        } else {
            0.0
        };
        Ok(math::round(x + n) as i64)
    }

    /// The angle (rad) that `counts` stand for.
    pub fn angle(&self, counts: i64) -> f64 {
        counts as f64 * self.quantum()
    }
}

/// `|re + i·im|` without overflowing the squares; `None` if the modulus itself is not finite.
fn modulus(re: f64, im: f64) -> Option<f64> {
    let big = math::abs(re).max(math::abs(im));
    let e = if big > 0.0 {
        let (a, b) = (re / big, im / big);
        big * math::sqrt(a * a + b * b)
    } else if big == 0.0 {
        0.0
    } else {
        f64::NAN
    };
    e.is_finite().then_some(e)
}

/// Output of the differentiator: angle, rate and acceleration at the time stamp
/// `t_newest − delay`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivatives {
    /// Smoothed angle in rad.
    pub angle: f64,
    /// Angular rate in rad/s.
    pub rate: f64,
    /// Angular acceleration in rad/s².
    pub acceleration: f64,
    /// Age of the estimate relative to the newest sample, in s ([`SavitzkyGolay::delay`]).
    pub delay: f64,
}

/// How quantisation noise is propagated: RMS (white-noise model, `σ = q/√12`) or worst case
/// (`|e| ≤ q/2`, always valid).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseCriterion {
    /// Root-mean-square error; assumes the quantisation error is white (angle moves several
    /// counts per sample).
    Rms,
    /// Deterministic worst case.
    WorstCase,
}

/// Output noise per unit input noise of a linear estimator, for angle, rate and acceleration
/// (units 1, 1/s, 1/s²): the 2-norm (RMS criterion) or 1-norm (worst case) of its coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseGains {
    /// Gain for the angle used for the deflection (1 for the raw reading).
    pub position: f64,
    /// Gain for the rate, in 1/s.
    pub rate: f64,
    /// Gain for the acceleration, in 1/s².
    pub acceleration: f64,
}

/// Largest polynomial order supported by [`SavitzkyGolay`].
pub const MAX_ORDER: usize = 4;

/// Fixed-window Savitzky–Golay differentiator on the last `N` encoder counts (`no_std`, `3N`
/// multiply-adds per sample).
///
/// A polynomial of order `p` (2..=4) is least-squares fitted to the last `N` samples and its
/// value, first and second derivatives are evaluated `lag` samples before the newest
/// (`lag = (N−1)/2` is the centred, linear-phase filter with the lowest noise; `lag = 0` is causal
/// with no delay but a larger noise gain and bias). The outputs are exact for any polynomial
/// signal of order ≤ `p`.
///
/// - **Delay**: `lag / f_s` s (the time stamp of the output, [`Self::delay`]).
/// - **Bandwidth**: the filter passes a sinusoid of frequency `f` with the error
///   [`Self::response_error`]; [`Self::bandwidth`] returns the frequency up to which the error
///   stays below a relative tolerance. For `N = 9, p = 4` at 1 kHz the 1% acceleration bandwidth
///   is ≈ 0.06 f_s; for the centred filter it grows roughly as `f_s / N`.
/// - **Noise**: [`Self::noise_gains`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SavitzkyGolay<const N: usize> {
    /// `coef[d][i]`: weight of sample `i` (0 = oldest) for derivative `d`, including `1/hᵈ` and
    /// the quantum (input in counts, output in rad, rad/s, rad/s²).
    coef: [[f64; N]; 3],
    buf: [i64; N],
    head: usize,
    filled: usize,
    lag: usize,
    order: usize,
    sample_rate: f64,
    quantum: f64,
}

impl<const N: usize> SavitzkyGolay<N> {
    /// A differentiator for counts of quantum `quantum` rad/count sampled at `sample_rate` Hz,
    /// polynomial order `order` (2..=4), output `lag` samples before the newest (`lag < N`).
    // Index loops: small dense linear algebra reads clearer with explicit indices.
    #[allow(clippy::needless_range_loop)]
    pub fn new(
        quantum: f64,
        sample_rate: f64,
        order: usize,
        lag: usize,
    ) -> Result<Self, EncoderError> {
        if !(quantum.is_finite() && quantum > 0.0) {
            return Err(EncoderError::InvalidParameter("quantum"));
        }
        if !(sample_rate.is_finite() && sample_rate > 0.0) {
            return Err(EncoderError::InvalidParameter("sample rate"));
        }
        if !(2..=MAX_ORDER).contains(&order) || N < order + 1 {
            return Err(EncoderError::InvalidWindow { window: N, order });
        }
        if lag >= N {
            return Err(EncoderError::InvalidLag { lag, window: N });
        }
        let h = 1.0 / sample_rate;
        let p1 = order + 1;
        // Sample offsets from the evaluation instant, in units of `m` samples (conditioning).
        let m = if N > 2 { (N - 1) as f64 / 2.0 } else { 1.0 };
        let s = |i: usize| (i as f64 - (N - 1) as f64 + lag as f64) / m;
        // Normal equations (VᵀV) Z = Vᵀ, V[i][j] = s_iʲ; Z row d gives the d-th coefficient.
        let mut a = [[0.0f64; MAX_ORDER + 1]; MAX_ORDER + 1];
        let mut z = [[0.0f64; N]; MAX_ORDER + 1];
        for i in 0..N {
            let si = s(i);
            let mut pw = [1.0f64; 2 * MAX_ORDER + 1];
            for k in 1..2 * p1 - 1 {
                pw[k] = pw[k - 1] * si;
            }
            for r in 0..p1 {
                for c in 0..p1 {
                    a[r][c] += pw[r + c];
                }
                z[r][i] = pw[r];
            }
        }
        // Gauss–Jordan with partial pivoting (VᵀV is SPD for N ≥ p+1 distinct points).
        for col in 0..p1 {
            let piv = (col..p1)
                .max_by(|&x, &y| math::abs(a[x][col]).total_cmp(&math::abs(a[y][col])))
                .unwrap_or(col);
            a.swap(col, piv);
            z.swap(col, piv);
            let d = a[col][col];
            if math::abs(d).partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
                return Err(EncoderError::InvalidWindow { window: N, order });
            }
            for c in 0..p1 {
                a[col][c] /= d;
            }
            for i in 0..N {
                z[col][i] /= d;
            }
            for r in 0..p1 {
                if r != col {
                    let f = a[r][col];
                    for c in 0..p1 {
                        a[r][c] -= f * a[col][c];
                    }
                    for i in 0..N {
                        z[r][i] -= f * z[col][i];
                    }
                }
            }
        }
        let mut coef = [[0.0; N]; 3];
        // d-th derivative at s = 0 is d!·a_d, per (m·h)ᵈ seconds.
        let scale = [quantum, quantum / (m * h), 2.0 * quantum / (m * h * m * h)];
        // Every product the differentiator forms must stay finite: `coef · Δcounts` for count
        // differences up to 2^64 summed over the window, `coef / quantum`
        // ([`Self::coefficients`]), the delay `lag / sample_rate`, and `h` itself.
        let span = N as f64 * (u64::MAX as f64);
        for d in 0..3 {
            for i in 0..N {
                coef[d][i] = z[d][i] * scale[d];
                let c = coef[d][i];
                if !((c * span).is_finite() && (c / quantum).is_finite()) {
                    return Err(EncoderError::OutOfRange(
                        "differentiator coefficients overflow for this quantum and sample rate",
                    ));
                }
            }
        }
        if !(h.is_finite()
            && (lag as f64 / sample_rate).is_finite()
            && (quantum * span).is_finite())
        {
            return Err(EncoderError::OutOfRange(
                "sample period or delay overflows for this sample rate",
            ));
        }
        Ok(Self {
            coef,
            buf: [0; N],
            head: 0,
            filled: 0,
            lag,
            order,
            sample_rate,
            quantum,
        })
    }

    /// A differentiator matched to `encoder`'s quantum and sample rate.
    pub fn for_encoder(encoder: &Encoder, order: usize, lag: usize) -> Result<Self, EncoderError> {
        Self::new(encoder.quantum(), encoder.sample_rate(), order, lag)
    }

    /// Polynomial order.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Lag of the output in samples.
    pub fn lag(&self) -> usize {
        self.lag
    }

    /// Delay of the output (age of its time stamp relative to the newest sample) in s.
    pub fn delay(&self) -> f64 {
        self.lag as f64 / self.sample_rate
    }

    /// Forgets all samples.
    pub fn reset(&mut self) {
        self.filled = 0;
        self.head = 0;
    }

    /// Pushes the newest count; returns the derivatives once `N` samples have arrived.
    pub fn push(&mut self, counts: i64) -> Option<Derivatives> {
        self.buf[self.head] = counts;
        self.head = (self.head + 1) % N;
        if self.filled < N {
            self.filled += 1;
        }
        if self.filled < N {
            return None;
        }
        // Work relative to the newest count: exact in f64 and keeps the sums small.
        let newest = counts;
        let mut out = [0.0f64; 3];
        for i in 0..N {
            let c = self.buf[(self.head + i) % N].wrapping_sub(newest) as f64;
            out[0] += self.coef[0][i] * c;
            out[1] += self.coef[1][i] * c;
            out[2] += self.coef[2][i] * c;
        }
        Some(Derivatives {
            angle: out[0] + newest as f64 * self.quantum,
            rate: out[1],
            acceleration: out[2],
            delay: self.delay(),
        })
    }

    /// Coefficients (in rad/sᵈ per rad of input, oldest sample first) for derivative `d` ≤ 2.
    pub fn coefficients(&self, d: usize) -> Option<[f64; N]> {
        let mut c = *self.coef.get(d)?;
        c.iter_mut().for_each(|v| *v /= self.quantum);
        Some(c)
    }

    /// Output noise per unit input noise (rad) for angle, rate, acceleration: `‖c‖₂` (RMS) or
    /// `‖c‖₁` (worst case). `position` is 1: the deflection uses the raw reading, undelayed.
    pub fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        let norm = |d: usize| {
            let mut acc = 0.0;
            for i in 0..N {
                let c = self.coef[d][i] / self.quantum;
                acc += match criterion {
                    NoiseCriterion::Rms => c * c,
                    NoiseCriterion::WorstCase => math::abs(c),
                };
            }
            match criterion {
                NoiseCriterion::Rms => math::sqrt(acc),
                NoiseCriterion::WorstCase => acc,
            }
        };
        NoiseGains {
            position: 1.0,
            rate: norm(1),
            acceleration: norm(2),
        }
    }

    /// Bias of derivative `d` (0, 1, 2) for a unit-amplitude sinusoid of circular frequency
    /// `omega` (rad/s): `|Σ cᵢ e^{iω uᵢ h} − (iω)ᵈ|` with `uᵢ h` the sample times relative to the
    /// output time stamp. A sinusoid of amplitude `A` is differentiated with an error of at most
    /// `A` times this (rad/sᵈ), independent of resolution. `None` for `d > 2`, bad `omega`, or an
    /// `omega` so large that the error overflows `f64` (`ω² > 1.8e308` for `d = 2`).
    pub fn response_error(&self, d: usize, omega: f64) -> Option<f64> {
        if d > 2 || !omega.is_finite() || omega < 0.0 {
            return None;
        }
        let h = 1.0 / self.sample_rate;
        let (mut re, mut im) = (0.0, 0.0);
        for i in 0..N {
            let u = (i as f64 - (N - 1) as f64 + self.lag as f64) * h;
            let (s, c) = math::sin_cos(omega * u);
            let k = self.coef[d][i] / self.quantum;
            re += k * c;
            im += k * s;
        }
        // (iω)^d: d = 0 → 1, 1 → iω, 2 → −ω².
        match d {
            0 => re -= 1.0,
            1 => im -= omega,
            _ => re += omega * omega,
        }
        modulus(re, im)
    }

    /// Lowest frequency in Hz (below Nyquist) at which the relative error of derivative `d`,
    /// `response_error(d, ω) / ωᵈ`, reaches `tolerance` (e.g. 0.01); Nyquist if never.
    /// `None` for bad arguments.
    pub fn bandwidth(&self, d: usize, tolerance: f64) -> Option<f64> {
        if d > 2 || !(tolerance.is_finite() && tolerance > 0.0) {
            return None;
        }
        let nyq = 0.5 * self.sample_rate;
        let rel = |f: f64| {
            let w = 2.0 * core::f64::consts::PI * f;
            let e = self.response_error(d, w).unwrap_or(f64::INFINITY);
            e / match d {
                0 => 1.0,
                1 => w,
                _ => w * w,
            }
        };
        let steps = 2000;
        let mut lo = 0.0;
        for s in 1..=steps {
            let f = nyq * s as f64 / steps as f64;
            if rel(f) >= tolerance {
                let mut hi = f;
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    if rel(mid) >= tolerance {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return Some(hi);
            }
            lo = f;
        }
        Some(nyq)
    }
}

/// Required accuracy of the estimated tip deflection (m), its rate (m/s) and acceleration
/// (m/s²); `None` = no requirement. Interpreted per [`NoiseCriterion`] (RMS or worst case).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct AccuracySpec {
    /// Tip deflection accuracy in m.
    pub deflection: Option<f64>,
    /// Tip deflection rate accuracy in m/s.
    pub rate: Option<f64>,
    /// Tip deflection acceleration accuracy in m/s².
    pub acceleration: Option<f64>,
}

/// Which requirement decided the resolution.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// The deflection accuracy.
    Deflection,
    /// The rate accuracy.
    Rate,
    /// The acceleration accuracy.
    Acceleration,
}

/// Encoder resolution meeting an [`AccuracySpec`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Resolution {
    /// Smallest counts per revolution (real-valued) meeting the spec: `2π / q_max`.
    pub min_counts_per_rev: f64,
    /// Bits per revolution: `⌈log2(min_counts_per_rev)⌉`.
    pub bits: u32,
    /// `2^bits` counts per revolution.
    pub counts_per_rev: u64,
    /// Largest admissible quantum `q_max` in rad.
    pub max_quantum: f64,
    /// The requirement that set it.
    pub limited_by: Quantity,
}

/// Encoder resolution needed so that quantisation alone keeps the virtual sensor's tip
/// deflection, rate and acceleration within `spec` (module docs give the derivation):
/// `q_max = min over requested quantities of tol / (|gain| · noise_gain · κ)`, `κ = 1/√12`
/// (RMS) or `1/2` (worst case), with `gain` the virtual sensor's tip-deflection gain in m/rad
/// (e.g. [`TipSensor::gain`](crate::estimator::TipSensor::gain)) and `noise` the
/// differentiator's noise gains for the same criterion (they carry its bandwidth and sample
/// rate; e.g. [`SavitzkyGolay::noise_gains`]). The differentiator's bias is not included.
pub fn required_resolution(
    spec: &AccuracySpec,
    gain: f64,
    noise: &NoiseGains,
    criterion: NoiseCriterion,
) -> Result<Resolution, EncoderError> {
    let pos = |v: f64| v.is_finite() && v > 0.0;
    if !pos(math::abs(gain)) {
        return Err(EncoderError::InvalidParameter("gain"));
    }
    if !(pos(noise.position) && pos(noise.rate) && pos(noise.acceleration)) {
        return Err(EncoderError::InvalidParameter("noise gain"));
    }
    let kappa = match criterion {
        NoiseCriterion::Rms => 1.0 / math::sqrt(12.0),
        NoiseCriterion::WorstCase => 0.5,
    };
    let mut best: Option<(f64, Quantity)> = None;
    for (tol, ng, which) in [
        (spec.deflection, noise.position, Quantity::Deflection),
        (spec.rate, noise.rate, Quantity::Rate),
        (
            spec.acceleration,
            noise.acceleration,
            Quantity::Acceleration,
        ),
    ] {
        let Some(tol) = tol else { continue };
        if !pos(tol) {
            return Err(EncoderError::InvalidParameter("tolerance"));
        }
        let q = tol / (math::abs(gain) * ng * kappa);
        if best.is_none_or(|(b, _)| q < b) {
            best = Some((q, which));
        }
    }
    let (q, limited_by) = best.ok_or(EncoderError::EmptySpec)?;
    if !q.is_finite() {
        return Err(EncoderError::OutOfRange(
            "tolerance / (|gain| · noise gain · κ): the largest admissible quantum overflows",
        ));
    }
    let min_cpr = 2.0 * core::f64::consts::PI / q;
    if min_cpr.is_nan() || min_cpr >= (1u64 << 62) as f64 {
        return Err(EncoderError::Unreachable);
    }
    let bits = if min_cpr <= 1.0 {
        0
    } else {
        let b = math::ceil(math::log2(min_cpr)) as u32;
        // Guard log2 round-off at exact powers of two.
        if ((1u64 << b) as f64) < min_cpr {
            b + 1
        } else {
            b
        }
    };
    Ok(Resolution {
        min_counts_per_rev: min_cpr,
        bits,
        counts_per_rev: 1u64 << bits,
        max_quantum: q,
        limited_by,
    })
}

/// One oscillator of a [`ModalKalman`] observer: a mode of the link as seen by the encoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OscillatorMode {
    /// Circular natural frequency ω in rad/s (≥ 0; 0 gives a constant-velocity "rigid" part),
    /// e.g. `ModalModel::omega[k]`.
    pub omega: f64,
    /// Damping ratio ζ in `[0, 1)`.
    pub zeta: f64,
    /// Intensity `σ_a` of the white modal acceleration noise driving this mode, in rad·s^-3/2
    /// (process-noise covariance `σ_a² [[h³/3, h²/2], [h²/2, h]]` per sample). Larger values
    /// widen the observer's bandwidth around ω and raise its noise gain.
    pub accel_noise: f64,
}

/// What a [`ModalKalman`] frequency response refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KalmanOutput {
    /// Derivative `d` (0, 1, 2) of the measured angle (sum of all modes).
    Total(usize),
    /// Derivative `d` (0, 1, 2) of mode `k`'s contribution alone.
    Mode(usize, usize),
}

/// Steady-state Kalman observer of the measured angle as a sum of `S/2` damped oscillators (the
/// link's modes, frequencies from the modal model), updated from encoder counts (`no_std`, no
/// allocation; per sample `≈ 7·S` multiply-adds).
///
/// State per mode `k`: its contribution `η_k` (rad) to the measured angle and `η̇_k`; measurement
/// `y = Σ η_k + v`, `v` quantisation (`q²/12`) plus optional encoder noise. Discretisation of each
/// oscillator is exact; the process noise uses the white-acceleration form (accurate for
/// `ω h ≪ 1`). The steady-state gain is found at construction by iterating the Riccati
/// recursion.
///
/// Outputs at the newest sample (**no delay**): angle `Σ η_k`, rate `Σ η̇_k`, and acceleration
/// from the model, `Σ (−ω_k² η_k − 2ζ_k ω_k η̇_k)` — so motion outside the modelled modes (forced,
/// quasi-static) is not differentiated but attributed to the nearest mode. Per-mode outputs
/// ([`Self::mode`]) separate the modes by frequency from a single sensor, which the paper's
/// one-gain sensor cannot do. Bandwidth and noise: [`Self::frequency_response`],
/// [`Self::response_error`], [`Self::noise_gains`] (from the observer's impulse response).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalKalman<const S: usize> {
    /// `phi[i] = [a, b]`: state `i`'s row of its mode's 2×2 transition block.
    phi: [[f64; 2]; S],
    /// `acc[2k] = −ω_k²`, `acc[2k+1] = −2ζ_k ω_k`.
    acc: [f64; S],
    gain: [f64; S],
    x: [f64; S],
    started: bool,
    quantum: f64,
    sample_rate: f64,
}

impl<const S: usize> ModalKalman<S> {
    /// An observer for `modes` (exactly `S/2` of them), counts of `quantum` rad at `sample_rate`
    /// Hz, extra Gaussian encoder noise `noise_counts` (counts, ≥ 0) beside quantisation.
    /// Errors on invalid parameters, `ω h ≥ π` (mode above Nyquist) or a Riccati iteration that
    /// does not converge.
    pub fn new(
        modes: &[OscillatorMode],
        quantum: f64,
        sample_rate: f64,
        noise_counts: f64,
    ) -> Result<Self, EncoderError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(quantum) {
            return Err(EncoderError::InvalidParameter("quantum"));
        }
        if !pos(sample_rate) {
            return Err(EncoderError::InvalidParameter("sample rate"));
        }
        if !(noise_counts.is_finite() && noise_counts >= 0.0) {
            return Err(EncoderError::InvalidNoise);
        }
        if S == 0 || !S.is_multiple_of(2) || modes.len() != S / 2 {
            return Err(EncoderError::InvalidParameter(
                "mode count (S must be 2 × number of modes)",
            ));
        }
        let h = 1.0 / sample_rate;
        let mut phi = [[0.0; 2]; S];
        let mut acc = [0.0; S];
        let mut qn = [[0.0; 2]; S];
        for (k, m) in modes.iter().enumerate() {
            if !(m.omega.is_finite() && m.omega >= 0.0 && m.omega * h < core::f64::consts::PI) {
                return Err(EncoderError::InvalidParameter(
                    "mode frequency (finite, >= 0, below Nyquist)",
                ));
            }
            if !(m.zeta.is_finite() && (0.0..1.0).contains(&m.zeta)) {
                return Err(EncoderError::InvalidParameter(
                    "damping ratio (0 <= zeta < 1)",
                ));
            }
            if !pos(m.accel_noise) {
                return Err(EncoderError::InvalidParameter("mode acceleration noise"));
            }
            let (w, z) = (m.omega, m.zeta);
            let block = if w == 0.0 {
                [[1.0, h], [0.0, 1.0]]
            } else {
                let wd = w * math::sqrt(1.0 - z * z);
                let (s, c) = math::sin_cos(wd * h);
                let e = math::exp(-z * w * h);
                let zr = z * w / wd;
                [
                    [e * (c + zr * s), e * s / wd],
                    [-e * w * w * s / wd, e * (c - zr * s)],
                ]
            };
            phi[2 * k] = block[0];
            phi[2 * k + 1] = block[1];
            acc[2 * k] = -w * w;
            acc[2 * k + 1] = -2.0 * z * w;
            let sa2 = m.accel_noise * m.accel_noise;
            qn[2 * k] = [sa2 * h * h * h / 3.0, sa2 * h * h / 2.0];
            qn[2 * k + 1] = [sa2 * h * h / 2.0, sa2 * h];
        }
        let r = quantum * quantum * (1.0 / 12.0 + noise_counts * noise_counts);
        let gain = Self::riccati(&phi, &qn, r).ok_or(EncoderError::DesignNotConverged)?;
        Ok(Self {
            phi,
            acc,
            gain,
            x: [0.0; S],
            started: false,
            quantum,
            sample_rate,
        })
    }

    /// Steady-state Kalman gain (a posteriori form) by iterating the Riccati recursion.
    #[allow(clippy::needless_range_loop)]
    fn riccati(phi: &[[f64; 2]; S], qn: &[[f64; 2]; S], r: f64) -> Option<[f64; S]> {
        let blk = |i: usize| i & !1;
        let mut p = [[0.0f64; S]; S];
        let mut k_old = [0.0f64; S];
        for iter in 0..1_000_000 {
            // Pp = Φ P Φᵀ + Q (Φ block-diagonal).
            let mut t = [[0.0f64; S]; S]; // Φ P
            for i in 0..S {
                let b = blk(i);
                for j in 0..S {
                    t[i][j] = phi[i][0] * p[b][j] + phi[i][1] * p[b + 1][j];
                }
            }
            let mut pp = [[0.0f64; S]; S];
            for i in 0..S {
                for j in 0..S {
                    let b = blk(j);
                    pp[i][j] = t[i][b] * phi[j][0] + t[i][b + 1] * phi[j][1];
                }
                let b = blk(i);
                pp[i][b] += qn[i][0];
                pp[i][b + 1] += qn[i][1];
            }
            // H = [1, 0, 1, 0, …].
            let mut ph = [0.0f64; S];
            let mut hph = 0.0;
            for i in 0..S {
                ph[i] = (0..S).step_by(2).map(|j| pp[i][j]).sum();
                if i % 2 == 0 {
                    hph += ph[i];
                }
            }
            let sden = hph + r;
            if !(sden.is_finite() && sden > 0.0) {
                return None;
            }
            let mut k = [0.0f64; S];
            for i in 0..S {
                k[i] = ph[i] / sden;
            }
            for i in 0..S {
                for j in 0..S {
                    p[i][j] = pp[i][j] - k[i] * ph[j];
                }
            }
            let (mut dk, mut nk) = (0.0f64, 0.0f64);
            for i in 0..S {
                dk = dk.max(math::abs(k[i] - k_old[i]));
                nk = nk.max(math::abs(k[i]));
            }
            if !nk.is_finite() {
                return None;
            }
            if iter > 10 && dk <= 1e-13 * nk {
                return Some(k);
            }
            k_old = k;
        }
        None
    }

    /// The steady-state gain (per rad of innovation), state order `[η_0, η̇_0, η_1, η̇_1, …]`.
    pub fn gain(&self) -> &[f64; S] {
        &self.gain
    }

    /// Forgets the state (the next count re-initialises it).
    pub fn reset(&mut self) {
        self.started = false;
        self.x = [0.0; S];
    }

    #[inline]
    fn predict(&self, x: &[f64; S]) -> [f64; S] {
        let mut xp = [0.0; S];
        for (i, (v, p)) in xp.iter_mut().zip(self.phi.iter()).enumerate() {
            let b = i & !1;
            *v = p[0] * x[b] + p[1] * x[b + 1];
        }
        xp
    }

    #[inline]
    fn correct(&self, xp: &mut [f64; S], innovation: f64) {
        for (x, k) in xp.iter_mut().zip(self.gain.iter()) {
            *x += k * innovation;
        }
    }

    fn outputs(&self, x: &[f64; S]) -> Derivatives {
        let (mut a, mut r, mut c) = (0.0, 0.0, 0.0);
        for k in (0..S).step_by(2) {
            a += x[k];
            r += x[k + 1];
            c += self.acc[k] * x[k] + self.acc[k + 1] * x[k + 1];
        }
        Derivatives {
            angle: a,
            rate: r,
            acceleration: c,
            delay: 0.0,
        }
    }

    /// Pushes the newest count and returns angle, rate and acceleration at that sample (see
    /// [`Self::update`]).
    pub fn push(&mut self, counts: i64) -> Derivatives {
        let y = counts as f64 * self.quantum;
        self.step(y)
    }

    /// Updates from an angle reading in rad (any angle sensor; [`Self::push`] for counts).
    /// The first reading initialises the lowest mode's `η` to it (a start-up transient of
    /// [`Self::settling_samples`] follows). A non-finite reading is rejected and the state kept.
    pub fn update(&mut self, angle: f64) -> Result<Derivatives, EncoderError> {
        if !angle.is_finite() {
            return Err(EncoderError::NonFiniteAngle);
        }
        Ok(self.step(angle))
    }

    fn step(&mut self, y: f64) -> Derivatives {
        if !self.started {
            self.x = [0.0; S];
            self.x[0] = y;
            self.started = true;
            return self.outputs(&self.x);
        }
        let mut xp = self.predict(&self.x);
        let yp: f64 = (0..S).step_by(2).map(|i| xp[i]).sum();
        self.correct(&mut xp, y - yp);
        self.x = xp;
        self.outputs(&self.x)
    }

    /// Samples until the observer's state impulse response has decayed to `tolerance` of its
    /// peak (≤ 10⁶): the start-up and disturbance settling time in samples. `None` for a bad
    /// tolerance or no decay within 10⁶ samples.
    pub fn settling_samples(&self, tolerance: f64) -> Option<usize> {
        if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
            return None;
        }
        let mut x = self.gain;
        let mut peak = 0.0f64;
        for j in 0..1_000_000 {
            let size = x.iter().fold(0.0f64, |m, v| m.max(math::abs(*v)));
            peak = peak.max(size);
            if j > 0 && size <= tolerance * peak {
                return Some(j);
            }
            let mut xp = self.predict(&x);
            let yp: f64 = (0..S).step_by(2).map(|i| xp[i]).sum();
            self.correct(&mut xp, -yp);
            x = xp;
        }
        None
    }

    /// Mode `k`'s contribution `[η_k, η̇_k, η̈_k]` (rad, rad/s, rad/s², model acceleration) after
    /// the last [`push`](Self::push); `None` if `k ≥ S/2`.
    pub fn mode(&self, k: usize) -> Option<[f64; 3]> {
        (2 * k + 1 < S).then(|| {
            let (e, ed) = (self.x[2 * k], self.x[2 * k + 1]);
            [e, ed, self.acc[2 * k] * e + self.acc[2 * k + 1] * ed]
        })
    }

    fn output_row(&self, out: KalmanOutput) -> Option<[f64; S]> {
        let mut c = [0.0; S];
        let (range, d) = match out {
            KalmanOutput::Total(d) => ((0, S / 2), d),
            KalmanOutput::Mode(k, d) if k < S / 2 => ((k, k + 1), d),
            KalmanOutput::Mode(..) => return None,
        };
        for k in range.0..range.1 {
            match d {
                0 => c[2 * k] = 1.0,
                1 => c[2 * k + 1] = 1.0,
                2 => {
                    c[2 * k] = self.acc[2 * k];
                    c[2 * k + 1] = self.acc[2 * k + 1];
                }
                _ => return None,
            }
        }
        Some(c)
    }

    /// Walks the observer's impulse response for output row `c` until it has decayed to 1e-16 of
    /// its largest value (or 10⁶ samples), calling `f(j, h_j)`.
    fn impulse(&self, c: &[f64; S], mut f: impl FnMut(usize, f64)) {
        let dot = |x: &[f64; S]| -> f64 { x.iter().zip(c.iter()).map(|(a, b)| a * b).sum() };
        let mut x = self.gain; // response to a unit reading at j = 0 from zero state
        let mut peak = 0.0f64;
        for j in 0..1_000_000 {
            let hj = dot(&x);
            f(j, hj);
            let size = x.iter().fold(0.0f64, |m, v| m.max(math::abs(*v)));
            peak = peak.max(size);
            if j > 10 && size <= 1e-16 * peak {
                break;
            }
            let mut xp = self.predict(&x);
            let yp: f64 = (0..S).step_by(2).map(|i| xp[i]).sum();
            self.correct(&mut xp, -yp);
            x = xp;
        }
    }

    /// Complex frequency response `(re, im)` of `out` to a unit reading `e^{iωt}` (rad), relative
    /// to `e^{iωt}` at the output sample; `None` for bad arguments. The ideal for
    /// `Total(d)` is `(iω)ᵈ`.
    pub fn frequency_response(&self, out: KalmanOutput, omega: f64) -> Option<(f64, f64)> {
        if !omega.is_finite() || omega < 0.0 {
            return None;
        }
        let c = self.output_row(out)?;
        let h = 1.0 / self.sample_rate;
        let (mut re, mut im) = (0.0, 0.0);
        self.impulse(&c, |j, hj| {
            let (s, co) = math::sin_cos(omega * j as f64 * h);
            re += hj * co;
            im -= hj * s;
        });
        Some((re, im))
    }

    /// Bias of total derivative `d` for a unit sinusoid of circular frequency `omega`:
    /// `|H_d(ω) − (iω)ᵈ|` (rad/sᵈ per rad), as [`SavitzkyGolay::response_error`] (`None` also
    /// when it overflows).
    pub fn response_error(&self, d: usize, omega: f64) -> Option<f64> {
        let (mut re, mut im) = self.frequency_response(KalmanOutput::Total(d), omega)?;
        match d {
            0 => re -= 1.0,
            1 => im -= omega,
            _ => re += omega * omega,
        }
        modulus(re, im)
    }

    /// Output noise of `out` per unit input noise: 2-norm (RMS) or 1-norm (worst case) of the
    /// observer's impulse response. `None` for an invalid output.
    pub fn noise_gain(&self, out: KalmanOutput, criterion: NoiseCriterion) -> Option<f64> {
        let c = self.output_row(out)?;
        let mut acc = 0.0;
        self.impulse(&c, |_, hj| {
            acc += match criterion {
                NoiseCriterion::Rms => hj * hj,
                NoiseCriterion::WorstCase => math::abs(hj),
            }
        });
        Some(match criterion {
            NoiseCriterion::Rms => math::sqrt(acc),
            NoiseCriterion::WorstCase => acc,
        })
    }

    /// [`Self::noise_gain`] of the total angle, rate and acceleration, for
    /// [`required_resolution`]. `position` is the filtered angle's gain.
    pub fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        let g = |d| {
            self.noise_gain(KalmanOutput::Total(d), criterion)
                .unwrap_or(f64::INFINITY)
        };
        NoiseGains {
            position: g(0),
            rate: g(1),
            acceleration: g(2),
        }
    }
}
