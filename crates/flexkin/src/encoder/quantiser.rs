//! The encoder model: angle → integer counts, with optional seeded noise.

use super::{EncoderError, SplitMix64};
use crate::math;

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
