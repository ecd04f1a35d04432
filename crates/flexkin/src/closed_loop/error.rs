//! Errors of the closed-loop sensor.

use core::fmt;

use super::readings::Channel;
use crate::delta::DeltaError;

/// Errors of the closed-loop sensor. Never a NaN instead. A failed cycle leaves the sensor's
/// state (warm start, history, last good estimate) as it was.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum LoopError {
    /// A shape or option parameter is non-finite or out of range.
    InvalidParameter {
        /// Which parameter.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
    /// The arrangement cannot determine this many modes (more unknowns than equations, or the
    /// idealised tip-slope input with more than one mode).
    Underdetermined {
        /// Modes asked for.
        modes: usize,
        /// Unknowns of the loop-closure system (or, for a shape built from an FEM model, the
        /// flexible modes it has).
        unknowns: usize,
        /// Why, in words.
        reason: &'static str,
    },
    /// A reading, rate or acceleration used by the arrangement is NaN or infinite.
    NonFinite {
        /// Which input.
        argument: &'static str,
    },
    /// Newton's method did not converge, the refreshed (full Newton) phase included (reading
    /// inconsistent with the model, or a jump larger than the warm start can follow;
    /// [`LoopSensor::reset`](crate::closed_loop::LoopSensor::reset) restarts from the rigid pose).
    NotConverged {
        /// Iterations taken (both phases).
        iterations: usize,
        /// Scaled max-norm of the last step (angles in rad, lengths divided by `l_T` or `l_T/π`).
        step: f64,
    },
    /// The readings do not fit the state the last three cycles predict: the loop residual at the
    /// predicted state with the new readings (the *innovation*, scaled max-norm: position gap /
    /// `l_T`, orientation in rad) exceeds [`LoopOptions::innovation_tolerance`](crate::closed_loop::LoopOptions::innovation_tolerance) — an encoder
    /// fault (stuck channel, count jump, stale or garbage value) or a motion the model cannot
    /// follow. `channel` is the measured channel whose loop-closure column best explains the
    /// innovation (its direction cosine with the innovation, 1 = fully explained), when one does.
    Inconsistent {
        /// The innovation, scaled max-norm.
        innovation: f64,
        /// The channel that best explains it, if its direction cosine exceeds 0.9.
        channel: Option<Channel>,
        /// That direction cosine (0 when no channel is named).
        fit: f64,
    },
    /// The Newton solution is further from the predicted state than
    /// [`LoopOptions::jump_tolerance`](crate::closed_loop::LoopOptions::jump_tolerance) while the readings fit the prediction: the iteration
    /// jumped to another solution branch of the loop closure. The solution is not passed on.
    BranchJump {
        /// Scaled max-norm distance between the solution and the prediction.
        distance: f64,
    },
    /// The linearised loop closure is singular (a kinematic singularity, or a sensor set that
    /// does not observe a mode here).
    Singular,
    /// The solution bends a link beyond the linear mode model's range
    /// ([`LoopOptions::deflection_limit`](crate::closed_loop::LoopOptions::deflection_limit) ×
    /// the link length): another solution of the loop equations, reached near a pose where the
    /// readings do not observe the bending, not a bent link. The solution is not passed on.
    OutOfRange {
        /// The link (0, 1, 2).
        link: usize,
        /// Its solved tip deflection, m.
        deflection: f64,
        /// The largest accepted, m.
        limit: f64,
    },
    /// The rigid start pose could not be computed.
    Kinematics(DeltaError),
}

impl fmt::Display for LoopError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidParameter { parameter, value } => {
                write!(f, "invalid parameter {parameter} = {value}")
            }
            Self::Underdetermined {
                modes,
                unknowns,
                reason,
            } => write!(
                f,
                "{modes} mode(s) per link cannot be determined: {reason} ({unknowns})"
            ),
            Self::NonFinite { argument } => write!(f, "{argument} is not finite"),
            Self::NotConverged { iterations, step } => write!(
                f,
                "loop closure did not converge in {iterations} iterations (last step {step:e})"
            ),
            Self::Inconsistent {
                innovation,
                channel,
                fit,
            } => {
                write!(
                    f,
                    "readings inconsistent with the predicted state (innovation {innovation:e})"
                )?;
                match channel {
                    Some(c) => write!(f, ", best explained by {c} (direction cosine {fit:.3})"),
                    None => write!(f, ", no single channel explains it"),
                }
            }
            Self::BranchJump { distance } => write!(
                f,
                "the loop closure jumped to another solution branch (distance {distance:e} from \
                 the prediction)"
            ),
            Self::Singular => write!(f, "the linearised loop closure is singular here"),
            Self::OutOfRange {
                link,
                deflection,
                limit,
            } => write!(
                f,
                "the solution bends link {} by {deflection:e} m, beyond the mode model's range \
                 ({limit:e} m): another solution branch of the loop closure",
                link + 1
            ),
            Self::Kinematics(e) => write!(f, "rigid start pose: {e}"),
        }
    }
}

impl core::error::Error for LoopError {}

impl From<DeltaError> for LoopError {
    fn from(e: DeltaError) -> Self {
        Self::Kinematics(e)
    }
}
