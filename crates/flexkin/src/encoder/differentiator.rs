//! The differentiator contract shared by every way of turning encoder counts into angle, rate and
//! acceleration ([`SavitzkyGolay`](super::SavitzkyGolay),
//! [`SavitzkyGolayRuntime`](super::SavitzkyGolayRuntime), [`ModalKalman`](super::ModalKalman)),
//! and the value types they produce.
//!
//! A new differentiator is one file in `encoder/` implementing [`Online`] with counts in and
//! `Option<Derivatives>` out, and [`Differentiator`]; the encoder channel, the resolution
//! requirement and the Python bindings then take it without change.

use super::EncoderError;
use crate::math;
use crate::online::Online;

/// Output of a differentiator: angle, rate and acceleration at the time stamp
/// `t_newest − delay`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derivatives {
    /// Smoothed angle in rad.
    pub angle: f64,
    /// Angular rate in rad/s.
    pub rate: f64,
    /// Angular acceleration in rad/s².
    pub acceleration: f64,
    /// Age of the estimate relative to the newest sample, in s ([`Differentiator::delay`]).
    pub delay: f64,
}

/// How quantisation noise is propagated: RMS (white-noise model, `σ = q/√12`) or worst case
/// (`|e| ≤ q/2`, always valid).
///
/// Named as text (`FromStr`/`Display`): `"rms"` and `"worst-case"` (also accepted: `"max"`,
/// `"worst_case"`, any case).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoiseCriterion {
    /// Root-mean-square error; assumes the quantisation error is white (angle moves several
    /// counts per sample).
    Rms,
    /// Deterministic worst case.
    WorstCase,
}

impl NoiseCriterion {
    /// The canonical names, in variant order.
    pub const NAMES: [&'static str; 2] = ["rms", "worst-case"];

    /// The canonical name (`"rms"`, `"worst-case"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Rms => Self::NAMES[0],
            Self::WorstCase => Self::NAMES[1],
        }
    }
}

impl core::fmt::Display for NoiseCriterion {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for NoiseCriterion {
    type Err = crate::UnknownName;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let is = |name: &str| crate::name::matches(s, name);
        if is("rms") {
            Ok(Self::Rms)
        } else if is("worst-case") || is("max") {
            Ok(Self::WorstCase)
        } else {
            Err(crate::UnknownName {
                what: "noise criterion",
                expected: &Self::NAMES,
            })
        }
    }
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

/// An online differentiator of encoder counts (`no_std`, no allocation).
///
/// [`Online::step`] takes the newest count (integer, quantum [`Self::quantum`] rad) and returns
/// `Ok(None)` while the differentiator is filling ([`Self::warm_up`] samples after construction
/// or [`Self::reset`]), then `Ok(Some(d))` with angle, rate and acceleration at the time stamp
/// [`Self::lag`] samples before the newest. Counts are always usable: the error type is there
/// for the shared convention ([`crate::online`]); the differentiators of this crate never return
/// it. Object safe: `&mut dyn Differentiator` works.
pub trait Differentiator:
    Online<Input = i64, Output = Option<Derivatives>, Error = EncoderError>
{
    /// Quantum of the counts in rad per count.
    fn quantum(&self) -> f64;

    /// Sample rate in Hz.
    fn sample_rate(&self) -> f64;

    /// Samples between the newest input and the output's time stamp.
    fn lag(&self) -> usize;

    /// Age of the output's time stamp in s, `lag / sample_rate`.
    fn delay(&self) -> f64 {
        self.lag() as f64 / self.sample_rate()
    }

    /// Inputs that give no output after construction or [`Self::reset`]: the first output comes
    /// with input number `warm_up()` (0-based).
    fn warm_up(&self) -> usize;

    /// Forgets every sample.
    fn reset(&mut self);

    /// Output noise per unit input noise (rad) for angle, rate, acceleration under `criterion`,
    /// for [`required_resolution`](super::required_resolution).
    fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains;

    /// Bias of derivative `d` (0, 1, 2) for a unit-amplitude sinusoid of circular frequency
    /// `omega` (rad/s): `|H_d(ω) − (iω)ᵈ|` in rad/sᵈ per rad. `None` for bad arguments or an
    /// error that overflows `f64`.
    fn response_error(&self, d: usize, omega: f64) -> Option<f64>;
}

/// `|re + i·im|` without overflowing the squares; `None` if the modulus itself is not finite.
pub(crate) fn modulus(re: f64, im: f64) -> Option<f64> {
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
