//! The closed-loop virtual sensor: the Delta's loop-closure equations (eq. 41) with each flexible
//! link described by pinned-pinned modes, solved online for everything a real robot does not
//! measure — passive joint angles, mode amplitudes and the platform's full pose, tilt included —
//! from the joint angles it does measure (docs/design.md §4 "What an encoder can actually read", §6).
//!
//! # Why not the paper's constant gain alone
//!
//! In the closed loop the link root is pinned (the elbow turns about the bending axis) and the
//! platform holds the tip (docs/design.md §6), so the link's deformation is a pinned-pinned shape seen
//! from wherever the sensor sits; and an encoder reads a *joint* angle, which also moves with the
//! link's rigid rotation and with the platform's tilt. This module therefore keeps the paper's
//! idea — a few constant mode shapes, amplitudes fixed by the encoder readings — but instead of a
//! scalar gain it closes the kinematic loop exactly, with the structure of the robot:
//!
//! ```text
//! arm i:  elbow_i(q_a) + F_i Ry(q_na) Rz(α) [X(a), 0, Z(a)]ᵀ = p + R_p Rz(β_i) [r, 0, 0]ᵀ      (position)
//!         F_i Ry(q_na) Rz(α) Ry(−θ_tip(a)) Rz(ψ)          = R_p Rz(β_i) Ry(φ)                (orientation)
//! ```
//!
//! with `F_i = Rz(β_i) Ry(q_a,i)` (eq. 33–34), `R_p = exp([ρ]×)` the platform rotation, `ψ` the
//! platform joint's angle about the link's tip `z`, `φ` the platform joint's angle about the arm's
//! `y` (the reading of a platform encoder; rigid value `q_a + q_na`), and `X, Z, θ_tip` the tip
//! position and tangent angle of the deformed link in its root-tangent frame, from the mode
//! amplitudes `a` ([`LinkShape`]). Eighteen equations; the unknowns depend on the
//! [`Arrangement`]:
//!
//! | arrangement | measured per link | unknown per link | modes `K` | system |
//! |---|---|---|---|---|
//! | (A) [`Arrangement::PlatformJoint`] | `φ` | `q_na, α, ψ, a₁` | 1 | 18 × 18 |
//! | (A′) [`Arrangement::Elbow`] | `q_na` | `α, ψ, φ, a₁` | 1 | 18 × 18 |
//! | (B) [`Arrangement::PlatformAndElbow`] | `φ`, `q_na` | `α, ψ, a₁(, a₂)` | 1 or 2 | 18 × 15 (least squares) or 18 × 18 |
//! | (C) [`Arrangement::RootTangentSlope`] | `θ_tip` (the paper's idealised input) | `q_na, α, ψ, φ` | 1 | 18 × 18 |
//! | (D) [`Arrangement::PlatformJointAndImu`] | `φ` and the platform rotation `ρ` (IMU) | `q_na, α, ψ, a₁(, a₂)` | 1 or 2 | 18 × 15 (least squares) or 18 × 18 |
//! | (E) [`Arrangement::Imu`] | the platform rotation `ρ` (IMU) only | `q_na, α, ψ, φ, a₁` | 1 | 18 × 18 |
//!
//! plus the platform position `p` and rotation vector `ρ` (6; D and E: `p` only, 3). The motor angles `q_a` are known.
//! Newton's method (Gauss–Newton for the least-squares case) solves it, warm-started from the
//! previous cycle (the first cycle starts from the rigid pose); the least-squares case ends with
//! Gauss–Newton steps at the current Jacobian until one is within the step tolerances (at the
//! minimum of `‖R‖²` the step vanishes; the chord iteration before it only reaches the point
//! where its own matrix is orthogonal to the residual). Rates and accelerations follow
//! from the implicit-function theorem, `J ż = −∂R/∂u · u̇` and
//! `J z̈ = −(∂R/∂u · ü + D²R[(ż, u̇)])`, with the measured joint rates and accelerations `u̇, ü`
//! (from an encoder differentiator, [`crate::encoder`]).
//!
//! Everything is `no_std` and allocation-free (fixed-size nalgebra types). The derivatives of
//! the loop closure with respect to every slot (unknowns and inputs) are exact, derived by hand
//! (the platform rotation through the left Jacobian of the exponential map, the amplitudes
//! through the tip quadrature) and checked against central differences to 2e-10. The
//! second-order term `D²R[(ż, u̇)]` of the accelerations is in closed form too in the default
//! solver (`curvature.rs`, from the chains' angular velocities; checked against extrapolated
//! second differences to 1e-9 relative); the dense reference keeps a central second difference.
//!
//! # Files
//!
//! | file | what |
//! |---|---|
//! | `readings.rs`, `options.rs` | [`Arrangement`] (with its text names), [`JointReadings`], [`Channel`]; [`LoopOptions`] / [`LoopSolver`] |
//! | `error.rs`, `estimate.rs` | [`LoopError`]; [`LoopEstimate`] / [`LoopQuality`] / [`SampleStatus`] |
//! | `shape.rs` | [`LinkShape`], [`LinkTip`]: mode shapes and the tip quadrature |
//! | `slots.rs` | the layout of the problem: the 27 slots (unknowns and inputs), the 18 residuals |
//! | `factor.rs` | the dense factor of the linearised loop closure and its solves |
//! | `state.rs` | [`LoopSensor`]'s fields (model and memory of the last cycles) and the small operations every solver uses |
//! | `closure.rs` | the loop-closure residuals and their exact 18 × 27 derivatives |
//! | `assemble.rs` | a solved cycle's estimate, or the inconsistency error naming the channel |
//! | `reference.rs` | the reference solver: the dense LU cycle ([`LoopSolver::Dense`]) |
//! | `linearize.rs`, `curvature.rs`, `structured.rs`, `structured_lu.rs`, `cycle.rs` | the default solver: closed-form arm blocks (and the frames the cycle keeps once per cycle or once per solution), the second-order term in closed form, the per-arm QR (least squares) or LU (square) with the platform's Schur complement, the Newton cycle |
//! | `sensor.rs` | the public face: construction, options, the cycle's contract ([`LoopSensor::estimate`]) |
//! | `observer.rs` | [`LoopObserver`]: the sensor at position level with a [`crate::encoder::ModeObserver`] per link and mode for the rates; [`amplitude_variances`] |
//!
//! The rows are in import order: a file imports only files of its own row or the rows above
//! (the layering test in `tests/suite/layering.rs` checks there is no circle). `LoopSensor`'s
//! methods live beside what they compute (`impl LoopSensor` in `closure.rs`, `cycle.rs`, …);
//! each calls only methods of its own row or the rows above.
//!
//! # Frames, units and signs
//!
//! World frame as in [`crate::delta`]. Tip deflection `δ_i = Z` (m) along the link's root-tangent
//! frame `+z` (`T_0^{i4}` from the *actual* passive angles, docs/design.md §4), tip slope `θ_i` (rad)
//! the tip tangent's angle from the root tangent toward `+z`, exactly the simulator's
//! `l{i}_tip_deflection` and `l{i}_tip_slope`. TCP `p` (m) is the platform centre; `ρ` (rad) the
//! platform's rotation vector in the world frame (zero for a rigid robot).

mod assemble;
mod closure;
mod curvature;
mod cycle;
mod error;
mod estimate;
mod factor;
mod linearize;
mod observer;
mod options;
mod readings;
mod reference;
mod sensor;
mod shape;
mod slots;
mod state;
mod structured;
mod structured_lu;

pub use error::LoopError;
pub use estimate::{LoopEstimate, LoopQuality, SampleStatus};
pub use observer::{LoopObserver, amplitude_variances};
pub use options::{
    COAST_SAMPLES, IMU_CONDITION_LIMIT, LoopOptions, LoopSolver, MAX_LOOP_ITERATIONS,
    RESIDUAL_FLOOR,
};
pub use readings::{Arrangement, Channel, JointReadings, Reading, UnknownArrangement};
pub use shape::{LinkShape, LinkTip, QUADRATURE_POINTS};
pub use state::LoopSensor;
