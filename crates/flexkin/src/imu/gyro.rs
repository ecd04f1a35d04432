//! A 3-axis rate gyroscope: the true body rate plus a constant bias and white noise.
// Index loops over the three axes read clearer than iterator chains.
#![allow(clippy::needless_range_loop)]

use super::error::{ImuError, finite};
use crate::encoder::SplitMix64;
use crate::math::sqrt;

/// A 3-axis MEMS rate gyroscope sampled at `sample_rate`: each sample reads
/// `ω_b + b + σ n` (rad/s, platform frame) with a constant bias `b` and independent standard
/// normal `n` per axis and sample, `σ = N √f_s` for the rate noise density `N` (rad/s/√Hz; the
/// angle random walk: the integrated noise grows as `N √t`). A mid-range part (the issue's
/// example): `N` = 0.01 °/s/√Hz, `|b|` = 0.05 °/s per axis.
#[derive(Clone, Copy, Debug)]
pub struct Gyro {
    noise_density: f64,
    bias: [f64; 3],
    sample_rate: f64,
    rng: SplitMix64,
}

impl Gyro {
    /// A gyroscope with rate noise density `noise_density` (rad/s/√Hz, ≥ 0), bias `bias`
    /// (rad/s per axis, finite), sample rate `sample_rate` (Hz, > 0) and noise seed `seed`.
    pub fn new(
        noise_density: f64,
        bias: [f64; 3],
        sample_rate: f64,
        seed: u64,
    ) -> Result<Self, ImuError> {
        if !(noise_density >= 0.0 && noise_density.is_finite()) {
            return Err(ImuError::InvalidParameter {
                parameter: "noise_density (rad/s/√Hz, >= 0)",
                value: noise_density,
            });
        }
        finite(&bias, "bias")?;
        if !(sample_rate > 0.0 && sample_rate.is_finite()) {
            return Err(ImuError::InvalidParameter {
                parameter: "sample_rate (Hz, > 0)",
                value: sample_rate,
            });
        }
        Ok(Self {
            noise_density,
            bias,
            sample_rate,
            rng: SplitMix64::new(seed),
        })
    }

    /// The per-sample noise standard deviation `N √f_s` (rad/s).
    pub fn sample_sigma(&self) -> f64 {
        self.noise_density * sqrt(self.sample_rate)
    }

    /// The sample rate (Hz).
    pub fn sample_rate(&self) -> f64 {
        self.sample_rate
    }

    /// One sample of the true body rate `omega_body` (rad/s, platform frame): bias and noise
    /// added. Errors: a non-finite rate.
    pub fn read(&mut self, omega_body: [f64; 3]) -> Result<[f64; 3], ImuError> {
        finite(&omega_body, "omega_body")?;
        let s = self.sample_sigma();
        let mut out = [0.0; 3];
        for i in 0..3 {
            out[i] = omega_body[i] + self.bias[i] + s * self.rng.next_gaussian();
        }
        Ok(out)
    }
}
