//! Newton options, self-check thresholds and their constants.

/// Residual floor of the loop closure, scaled max-norm (position gap / `l_T`, orientation in
/// rad): a cycle of a square arrangement whose residual is at or below it has solved the
/// equations to round-off and is accepted whatever its last step (near a singular pose the
/// steps cannot fall below `κ ε` and the tolerance test alone would refuse a solved cycle).
/// `2⁹ ε ≈ 1.1e-13`; the residual of a solution evaluated in f64 is 1–3e-16 (measured at
/// converged poses), so the floor leaves a 400× margin and still bounds the solution error by
/// `κ · 1.1e-13`. In physical units: `1.1e-13 l_T` m of position gap (4.5e-14 m for the
/// paper's 0.4 m link) and 1.1e-13 rad. Not used for the least-squares arrangement, whose
/// residual at the solution is the model's misfit.
pub const RESIDUAL_FLOOR: f64 = 512.0 * f64::EPSILON;

/// Samples a prediction may coast over failed cycles before the sensor re-acquires without
/// one ([`SampleStatus::Unchecked`](crate::closed_loop::SampleStatus::Unchecked)).
pub const COAST_SAMPLES: usize = 4;

/// Largest [`LoopOptions::max_iterations`] accepted: 1000 (the warm-started Newton iteration
/// converges in 1–3 per phase, a cold start in under 10; more only burns time on an inconsistent reading).
pub const MAX_LOOP_ITERATIONS: usize = 1000;

/// Newton options and the thresholds of the self-checks of [`LoopSensor`](crate::closed_loop::LoopSensor).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub struct LoopOptions {
    /// Iteration cap of each phase per cycle: the warm-started phase (the previous cycle's
    /// factor, refreshed when it contracts by less than 4× per step), then, only if that hits
    /// the cap, a full-Newton phase (fresh Jacobian every step) with the same cap.
    pub max_iterations: usize,
    /// Converged when every length step (TCP, mode amplitudes) is at or below this, m ...
    pub position_tolerance: f64,
    /// ... and every angle step (passive angles, platform rotation) at or below this, rad
    /// (or the residual is at [`RESIDUAL_FLOOR`]).
    pub angle_tolerance: f64,
    /// A cycle whose loop-Jacobian condition estimate ([`LoopQuality::condition`](crate::closed_loop::LoopQuality::condition)) exceeds this
    /// is flagged [`SampleStatus::IllConditioned`](crate::closed_loop::SampleStatus::IllConditioned) (dimensionless, scaled variables).
    pub condition_limit: f64,
    /// Innovation above which the readings are refused as inconsistent
    /// ([`LoopError::Inconsistent`](crate::closed_loop::LoopError::Inconsistent)), scaled max-norm; `f64::INFINITY` turns the check off.
    pub innovation_tolerance: f64,
    /// Distance of the solution from the prediction above which it is refused as a branch jump
    /// ([`LoopError::BranchJump`](crate::closed_loop::LoopError::BranchJump)), scaled max-norm; `f64::INFINITY` turns the check off.
    pub jump_tolerance: f64,
    /// Largest tip deflection accepted, as a fraction of the link length: a solution bending a
    /// link further is refused ([`LoopError::OutOfRange`](crate::closed_loop::LoopError::OutOfRange)). The pinned-pinned modes are a
    /// small-deflection model (at 0.1 L the foreshortening it neglects in the shape is already
    /// a few % of the deflection), and the loop equations have other solutions far from the
    /// robot's — the platform-IMU arrangements reach them where they cannot see the bending
    /// (on the paper run, two-mode D once settled on one with 0.12 m tip deflections, status
    /// ok, condition 96). Default 0.1 (40 mm on the paper's 0.4 m link, whose peak is 10.4 mm);
    /// `f64::INFINITY` turns the check off.
    pub deflection_limit: f64,
    /// How each cycle solves the loop closure (both reach the same solution to within the
    /// tolerances above).
    pub solver: LoopSolver,
}

/// The linear algebra of a cycle of [`super::LoopSensor`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum LoopSolver {
    /// Eliminates each arm's own unknowns from its six equations (LU with partial pivoting of
    /// the 6 × 4 block of the square arrangements, Householder QR of the 6 × 3 block of the
    /// least-squares one) and solves the platform's 6 × 6 (or 9 × 6) Schur complement: the loop
    /// Jacobian is block-arrow shaped, the arms coupling only through the platform pose. Full
    /// Newton from the predicted state (Gauss–Newton to the minimum for the least-squares
    /// arrangement), the Jacobian and the accelerations' second-order term evaluated in closed
    /// form.
    #[default]
    Structured,
    /// The first implementation, kept as the reference: LU of the whole 18 × 18 Jacobian
    /// (Cholesky of `JᵀJ` for least squares), reused across cycles while it contracts.
    Dense,
}

/// The default [`LoopOptions::condition_limit`] of the platform-IMU arrangements D and E: they
/// see link i's bending only through the platform's tilt `θ_i sin α_i`, and the condition
/// estimate is how much the IMU's and the one-mode model's errors are amplified on the way to
/// the deflections. On the paper run (exact readings, rapier reference) E's samples vouched for
/// at the general limit 1e3 (88 %) still had 184 % rate error, at 1e2 (36 % vouched)
/// 1.8 / 2.2 / 9.7 % deflection / rate / acceleration; two-mode D's 0.4 / 0.4 / 0.8 % (23 %
/// vouched). The encoder arrangements' conditions stay below 110 (A reaches 2.9e3 only where
/// its loop nearly loses its solution), one-mode D's below 40.
pub const IMU_CONDITION_LIMIT: f64 = 1e2;

impl LoopOptions {
    /// The defaults for `arrangement`: [`LoopOptions::default`], with the condition limit
    /// [`IMU_CONDITION_LIMIT`] for the platform-IMU arrangements (D, E).
    pub fn for_arrangement(arrangement: super::Arrangement) -> Self {
        let mut o = Self::default();
        if arrangement.measures_platform_rotation() {
            o.condition_limit = IMU_CONDITION_LIMIT;
        }
        o
    }
}

impl Default for LoopOptions {
    fn default() -> Self {
        Self {
            max_iterations: 12,
            position_tolerance: 1e-11,
            angle_tolerance: 1e-10,
            condition_limit: 1e3,
            innovation_tolerance: 5e-3,
            jump_tolerance: 5e-3,
            deflection_limit: 0.1,
            solver: LoopSolver::Structured,
        }
    }
}
