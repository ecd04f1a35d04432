//! The error metrics of the paper's §4, as fixed by docs/design.md §5.
//!
//! * link quantities (tip deflection, its rate, its acceleration):
//!   `max |ŵ − w| / max |w|` over the run;
//! * TCP axes: `max |p̂ − p| / (max p − min p)`, per axis.
//!
//! Both keep the absolute numbers beside the ratio, as docs/design.md §5 asks.

use serde::Serialize;

/// Error of an estimated series against its truth: `relative_error = max_abs_error /
/// max_abs_truth` (the docs/design.md §5 metric for link quantities). Units are those of the series.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SeriesError {
    /// `max |estimate − truth|` over the samples.
    pub max_abs_error: f64,
    /// `max |truth|` over the samples.
    pub max_abs_truth: f64,
    /// `max_abs_error / max_abs_truth` (dimensionless; multiply by 100 for %).
    pub relative_error: f64,
}

/// Error of an estimated TCP coordinate against its truth: `relative_error = max_abs_error /
/// range`, `range = max truth − min truth` (docs/design.md §5). Units: m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AxisError {
    /// `max |p̂ − p|` over the samples, m.
    pub max_abs_error: f64,
    /// `max p − min p` of the truth, m.
    pub range: f64,
    /// `max_abs_error / range`.
    pub relative_error: f64,
}

/// Why a metric could not be computed.
#[derive(Clone, Debug, PartialEq)]
pub enum MetricError {
    /// Estimate and truth have different lengths.
    LengthMismatch {
        /// Samples in the estimate.
        estimate: usize,
        /// Samples in the truth.
        truth: usize,
    },
    /// No samples.
    Empty,
    /// A sample is NaN or infinite (index given).
    NonFinite {
        /// Index of the first offending sample.
        index: usize,
    },
}

impl core::fmt::Display for MetricError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            MetricError::LengthMismatch { estimate, truth } => write!(
                f,
                "estimate has {estimate} samples but the truth has {truth}"
            ),
            MetricError::Empty => write!(f, "no samples to compare"),
            MetricError::NonFinite { index } => write!(f, "sample {index} is not finite"),
        }
    }
}

impl std::error::Error for MetricError {}

fn check(estimate: &[f64], truth: &[f64]) -> Result<(), MetricError> {
    if estimate.len() != truth.len() {
        return Err(MetricError::LengthMismatch {
            estimate: estimate.len(),
            truth: truth.len(),
        });
    }
    if truth.is_empty() {
        return Err(MetricError::Empty);
    }
    if let Some(index) = estimate
        .iter()
        .zip(truth)
        .position(|(a, b)| !a.is_finite() || !b.is_finite())
    {
        return Err(MetricError::NonFinite { index });
    }
    Ok(())
}

fn max_abs_diff(estimate: &[f64], truth: &[f64]) -> f64 {
    estimate
        .iter()
        .zip(truth)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// The docs/design.md §5 link metric of `estimate` against `truth` (same sampling).
pub fn series_error(estimate: &[f64], truth: &[f64]) -> Result<SeriesError, MetricError> {
    check(estimate, truth)?;
    let max_abs_error = max_abs_diff(estimate, truth);
    let max_abs_truth = truth.iter().map(|v| v.abs()).fold(0.0, f64::max);
    Ok(SeriesError {
        max_abs_error,
        max_abs_truth,
        relative_error: max_abs_error / max_abs_truth,
    })
}

/// The docs/design.md §5 TCP metric of one axis.
pub fn axis_error(estimate: &[f64], truth: &[f64]) -> Result<AxisError, MetricError> {
    check(estimate, truth)?;
    let max_abs_error = max_abs_diff(estimate, truth);
    let (lo, hi) = truth
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    let range = hi - lo;
    Ok(AxisError {
        max_abs_error,
        range,
        relative_error: max_abs_error / range,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed: truth (0, 2, −4), estimate (0.5, 2, −3): errors 0.5, 0, 1 → max 1;
    /// max |truth| 4 → 25 %; range 6 → 1/6.
    #[test]
    fn metrics_match_hand_values() {
        let t = [0.0, 2.0, -4.0];
        let e = [0.5, 2.0, -3.0];
        let s = series_error(&e, &t).unwrap();
        assert_eq!(
            (s.max_abs_error, s.max_abs_truth, s.relative_error),
            (1.0, 4.0, 0.25)
        );
        let a = axis_error(&e, &t).unwrap();
        assert_eq!((a.max_abs_error, a.range), (1.0, 6.0));
        assert!((a.relative_error - 1.0 / 6.0).abs() < 1e-16);
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert_eq!(
            series_error(&[1.0], &[1.0, 2.0]),
            Err(MetricError::LengthMismatch {
                estimate: 1,
                truth: 2
            })
        );
        assert_eq!(series_error(&[], &[]), Err(MetricError::Empty));
        assert_eq!(
            axis_error(&[1.0, f64::NAN], &[1.0, 2.0]),
            Err(MetricError::NonFinite { index: 1 })
        );
    }
}
