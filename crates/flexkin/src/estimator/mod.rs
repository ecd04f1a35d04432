//! The kinematic virtual sensor (paper §2, eq. 3–4, 39).
//!
//! The flexible DOFs of a link are approximated by a few retained modes, `q_f ≈ X_r ε_r`
//! (paper eq. 3 with `r` modes instead of one). `k ≥ r` measured quantities `y = S q_f` fix the
//! modal coordinates in the least-squares sense, `ε_r = (S X_r)⁺ y`, so every nodal DOF follows
//! from one constant gain matrix
//!
//! ```text
//! q_f = G y,   G = X_r (S X_r)⁺      (n_dof × k)
//! ```
//!
//! and, because `G` is constant, the same matrix maps measured rates and accelerations to nodal
//! rates and accelerations (paper eq. 4). The paper's case is `r = k = 1` with the tip slope:
//! `G = X_1 / X_1[tip slope]`.
//!
//! The crate is split the way a controller uses it:
//! - **offline** (`std` feature, `design.rs`): [`design_gains`] builds `G` from a
//!   [`ModalModel`](crate::modal::ModalModel) and refuses sensor sets that cannot see a retained
//!   mode or are ill-conditioned ([`GainError`]);
//! - **online** (`no_std`, no allocation, `online.rs`): [`Estimator`] holds `G` in fixed-size arrays (const
//!   generics) and maps a [`Sample`] to an [`Estimate`]; [`TipSensor`] is the paper's one-gain
//!   case, a single multiply per quantity, for the Delta kinematics. Both can be built from
//!   stored numbers on a target that has no FEM code.
//!
//! DOF layout (crate docs): for node `j` (0 = root) entry `2j` is the deflection `w_j` in m along
//! the link frame's +z, entry `2j + 1` the slope `θ_j = dw/dx` in rad, both relative to the
//! link's base frame (docs/design.md §4). The tip deflection `δ = w_n` is entry `D − 2`, the tip slope
//! `θ_n` entry `D − 1`.
//!
//! **Input, in terms of what a robot measures (docs/design.md §4).** The gains map whatever quantities
//! they were designed for, in the frame of the modal model. With clamped-free modes that frame is
//! the link's root tangent, so a `Measurement::Slope { node: n }` input is the tip slope relative
//! to the root tangent: with encoders at both link ends, the platform-joint reading minus the
//! elbow-joint reading (each after removing its rigid-kinematics prediction). A single platform
//! encoder minus its rigid prediction gives the tip slope relative to the chord instead, which
//! needs gains from a model in that description (`ModalModel::relative_to(ReferenceLine::Chord)`;
//! relative to the chord the tip deflection is 0 by definition) or from another
//! boundary-condition set (docs/design.md §6); this module does not guess which one the caller has.

#[cfg(feature = "std")]
mod batch;
#[cfg(feature = "std")]
mod design;
mod measurement;
mod online;

#[cfg(feature = "std")]
pub use batch::{BatchError, BatchOutput};
#[cfg(feature = "std")]
pub use design::{
    DEGENERACY_TOLERANCE, GainError, GainMatrix, MAX_CONDITION, MIN_MODE_VISIBILITY, design_gains,
    tip_slope_gains,
};
pub use measurement::Measurement;
pub use online::{Estimate, Estimator, EstimatorError, Sample, TipKinematics, TipSensor};
