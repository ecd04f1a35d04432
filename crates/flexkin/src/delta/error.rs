//! Errors of the Delta kinematics.

use core::fmt;

/// Errors of the Delta kinematics. Never a NaN instead.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum DeltaError {
    /// A geometry parameter is non-finite, non-positive or otherwise unusable.
    InvalidGeometry {
        /// Which parameter.
        parameter: &'static str,
        /// Its value (for β, the offending angle).
        value: f64,
    },
    /// A solver option is out of range (e.g. more than [`MAX_NEWTON_ITERATIONS`](crate::delta::MAX_NEWTON_ITERATIONS) iterations).
    InvalidOption {
        /// Which option, with its range.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
    /// An input (angle, deflection, position, rate) is NaN or infinite.
    NonFinite {
        /// Which argument.
        argument: &'static str,
    },
    /// Inverse kinematics: the platform joint of `arm` is out of reach of its upper arm plus
    /// lower link.
    Unreachable {
        /// Arm index 0..3.
        arm: usize,
    },
    /// Forward kinematics: the three spheres have no common point (motor angles/deflections no
    /// assembly exists for).
    NoIntersection,
    /// The configuration is singular within the tolerance: `measure` (dimensionless, see
    /// [`Singularity`](crate::delta::Singularity)) is below `tolerance`.
    Singular {
        /// The dimensionless singularity measure found.
        measure: f64,
        /// The tolerance it was compared with.
        tolerance: f64,
    },
    /// A tip deflection of the link length or more (`|δ_arm| ≥ l_T`): no inextensible link
    /// bends that far (eq. 42 itself would take any `δ` and return a meaningless pose).
    DeflectionTooLarge {
        /// Arm index 0..3.
        arm: usize,
        /// The deflection given, m.
        deflection: f64,
        /// The link length `l_T` it must stay below, m.
        limit: f64,
    },
    /// An arm index outside 0..3.
    NoSuchArm {
        /// The index given.
        arm: usize,
    },
    /// The Newton solve of eq. 41 did not converge.
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Max-norm of the last loop-closure residual, m.
        residual: f64,
    },
}

impl fmt::Display for DeltaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeltaError::InvalidGeometry { parameter, value } => {
                write!(f, "invalid Delta geometry: {parameter} = {value}")
            }
            DeltaError::InvalidOption { parameter, value } => {
                write!(f, "invalid option {parameter}: got {value}")
            }
            DeltaError::NonFinite { argument } => write!(f, "non-finite input: {argument}"),
            DeltaError::Unreachable { arm } => {
                write!(
                    f,
                    "pose unreachable: platform joint of arm {arm} out of reach"
                )
            }
            DeltaError::NoIntersection => {
                write!(
                    f,
                    "no assembly: the three lower-link spheres do not intersect"
                )
            }
            DeltaError::Singular { measure, tolerance } => write!(
                f,
                "singular configuration: measure {measure:e} below tolerance {tolerance:e}"
            ),
            DeltaError::DeflectionTooLarge {
                arm,
                deflection,
                limit,
            } => write!(
                f,
                "tip deflection on arm {arm} is {deflection} m, not below the link length \
                 {limit} m: no inextensible link bends that far"
            ),
            DeltaError::NoSuchArm { arm } => write!(f, "no arm {arm}: arms are 0, 1, 2"),
            DeltaError::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "loop-closure Newton solve did not converge in {iterations} iterations (residual {residual:e} m)"
            ),
        }
    }
}

impl core::error::Error for DeltaError {}
