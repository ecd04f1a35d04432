//! What one cycle of the closed-loop sensor returns: the estimate, its quality record, its status.

use nalgebra::Vector3;

use super::error::LoopError;

/// How one cycle converged and how well the state is determined, for a controller to decide.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopQuality {
    /// Newton iterations, both phases, and the least-squares arrangements' Gauss–Newton steps
    /// after the first (they iterate until a step is within the tolerances).
    pub iterations: usize,
    /// Fresh Jacobian factorisations during the iteration (0 in the usual warm-started cycle of a
    /// square arrangement; the least-squares ones add one per Gauss–Newton step after the first).
    pub refreshes: usize,
    /// True when the residual floor, not the step tolerance, ended the iteration.
    pub at_residual_floor: bool,
    /// Largest loop position gap at the solution, m.
    pub residual_position: f64,
    /// Largest loop orientation gap at the solution, rad.
    pub residual_angle: f64,
    /// Estimated 2-norm condition number of the loop Jacobian in scaled variables,
    /// `‖J‖_F / σ_min` with `σ_min` from one step of inverse iteration on `JᵀJ` per cycle, warm
    /// started from the last cycle's vector (six steps on a cold start). Large: the readings
    /// stop observing some combination of the unknowns.
    pub condition: f64,
    /// Innovation (residual at the predicted state with the new readings, scaled max-norm), or
    /// `None` without a prediction (fewer than three consecutive good cycles, or a coast longer
    /// than [`COAST_SAMPLES`](crate::closed_loop::COAST_SAMPLES)).
    pub innovation: Option<f64>,
    /// Scaled max-norm distance of the solution from the prediction, or `None` without one.
    pub prediction_distance: Option<f64>,
}

/// The per-sample status of [`LoopSensor::estimate_or_hold`](crate::closed_loop::LoopSensor::estimate_or_hold).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum SampleStatus {
    /// Solved, checked against the prediction, well conditioned.
    Ok,
    /// Solved and well conditioned, but without a prediction to check it against (the first
    /// cycles of a run, or re-acquisition after more than [`COAST_SAMPLES`](crate::closed_loop::COAST_SAMPLES) failed ones).
    Unchecked,
    /// Solved, but the loop Jacobian's condition estimate exceeds
    /// [`LoopOptions::condition_limit`](crate::closed_loop::LoopOptions::condition_limit): the estimate may be poorly determined.
    IllConditioned,
    /// The cycle failed with this error; the estimate returned is the last good one.
    Held(LoopError),
}

impl SampleStatus {
    /// Integer code for the adapters' status arrays: 0 Ok, 1 Unchecked, 2 IllConditioned,
    /// 3 held (any error).
    pub fn code(&self) -> u8 {
        match self {
            Self::Ok => 0,
            Self::Unchecked => 1,
            Self::IllConditioned => 2,
            Self::Held(_) => 3,
        }
    }
}

/// What one cycle of [`LoopSensor`](crate::closed_loop::LoopSensor) estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoopEstimate<const K: usize> {
    /// Tip deflection δ_i (m), root-tangent frame `+z`.
    pub deflection: [f64; 3],
    /// `δ̇_i`, m/s.
    pub deflection_rate: [f64; 3],
    /// `δ̈_i`, m/s².
    pub deflection_acc: [f64; 3],
    /// Tip slope θ_i relative to the root tangent, rad.
    pub tip_slope: [f64; 3],
    /// Mode amplitudes per link, m.
    pub amplitudes: [[f64; K]; 3],
    /// Their rates, m/s.
    pub amplitude_rates: [[f64; K]; 3],
    /// Their accelerations, m/s².
    pub amplitude_accs: [[f64; K]; 3],
    /// TCP (platform centre), m, world frame.
    pub tcp: Vector3<f64>,
    /// TCP velocity, m/s.
    pub tcp_rate: Vector3<f64>,
    /// TCP acceleration, m/s².
    pub tcp_acc: Vector3<f64>,
    /// Platform rotation vector, rad, world frame (0 for a rigid robot).
    pub platform_rotation: Vector3<f64>,
    /// Passive angles per link `[q_na, α, ψ, φ]`, rad (measured ones copied from the input).
    pub joints: [[f64; 4]; 3],
    /// Newton iterations this cycle.
    pub iterations: usize,
    /// Max-norm of the scaled loop-closure residual at the solution (≈ round-off for the square
    /// systems; the model's misfit for the least-squares arrangement).
    pub residual: f64,
    /// Convergence and conditioning record of this cycle.
    pub quality: LoopQuality,
}
