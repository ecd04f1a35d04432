//! Errors of the encoder tools.

use core::fmt;

/// Errors of the encoder tools.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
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
    /// A runtime-window differentiator's window is longer than its capacity.
    WindowTooLong {
        /// Window length requested.
        window: usize,
        /// Longest window the differentiator holds.
        capacity: usize,
    },
    /// The lag must be < the window length.
    InvalidLag {
        /// Lag requested, in samples.
        lag: usize,
        /// Window length `N`.
        window: usize,
    },
    /// A parameter outside its range where that is not "finite and > 0"; the text names the
    /// parameter and states the range.
    InvalidRange(&'static str),
    /// No accuracy was requested.
    EmptySpec,
    /// The requirement needs more than 62 bits per revolution.
    Unreachable,
    /// The parameters are finite but their combination overflows `f64` (e.g. a differentiator
    /// whose coefficients or delay would be infinite, or a tolerance so loose its quantum is);
    /// the text says which.
    OutOfRange(&'static str),
    /// The observer design's Riccati iteration did not converge for these parameters (named:
    /// those of the observer that failed).
    DesignNotConverged {
        /// The design's parameters, for the message.
        parameters: &'static str,
    },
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
            Self::WindowTooLong { window, capacity } => write!(
                f,
                "Savitzky-Golay window {window} is longer than the {capacity} samples the differentiator holds"
            ),
            Self::InvalidLag { lag, window } => {
                write!(f, "lag {lag} samples must be < window {window}")
            }
            Self::InvalidRange(what) => write!(f, "{what}"),
            Self::EmptySpec => write!(f, "no accuracy requirement given"),
            Self::Unreachable => write!(f, "requirement needs more than 62 bits per revolution"),
            Self::OutOfRange(what) => write!(f, "out of range: {what}"),
            Self::DesignNotConverged { parameters } => write!(
                f,
                "observer design: the Riccati iteration did not converge for these {parameters} \
                 (the ratio of the process noise to the measurement noise is out of range)"
            ),
        }
    }
}

impl core::error::Error for EncoderError {}
