//! Encoder resolution for a required tip-deflection, -rate or -acceleration accuracy (module
//! docs of [`crate::encoder`] give the derivation).

use super::{EncoderError, NoiseCriterion, NoiseGains};
use crate::math;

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

impl Quantity {
    /// The canonical names, in variant order.
    pub const NAMES: [&'static str; 3] = ["deflection", "rate", "acceleration"];

    /// The canonical name (`"deflection"`, `"rate"`, `"acceleration"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Deflection => Self::NAMES[0],
            Self::Rate => Self::NAMES[1],
            Self::Acceleration => Self::NAMES[2],
        }
    }
}

impl core::fmt::Display for Quantity {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for Quantity {
    type Err = crate::UnknownName;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Self::Deflection, Self::Rate, Self::Acceleration]
            .into_iter()
            .find(|q| crate::name::matches(s, q.name()))
            .ok_or(crate::UnknownName {
                what: "quantity",
                expected: &Self::NAMES,
            })
    }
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
/// rate; e.g. [`SavitzkyGolay::noise_gains`](super::SavitzkyGolay::noise_gains)). The differentiator's bias is not included.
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
