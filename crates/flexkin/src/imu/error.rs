//! The IMU's errors.

use core::fmt;

/// A refused IMU input or parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ImuError {
    /// A parameter outside its range (named, with the value given).
    InvalidParameter {
        /// The parameter and its range.
        parameter: &'static str,
        /// The value given.
        value: f64,
    },
    /// A NaN or infinite input (named).
    NonFinite {
        /// The argument.
        argument: &'static str,
    },
}

impl fmt::Display for ImuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidParameter { parameter, value } => {
                write!(f, "invalid IMU parameter {parameter}: {value}")
            }
            Self::NonFinite { argument } => write!(f, "non-finite IMU input {argument}"),
        }
    }
}

impl core::error::Error for ImuError {}

/// `Ok` when every value is finite, else [`ImuError::NonFinite`] naming `argument`.
pub(super) fn finite(values: &[f64; 3], argument: &'static str) -> Result<(), ImuError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ImuError::NonFinite { argument })
    }
}
