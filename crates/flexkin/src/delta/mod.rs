//! Delta robot kinematics, rigid and flexible (paper §3, eq. 33–34, 41–42; docs/design.md §3).
//!
//! `no_std` and allocation-free: every function works on fixed-size nalgebra types and returns a
//! typed [`DeltaError`] instead of a NaN.
//!
//! # Frames and conventions (docs/design.md §3)
//!
//! - World frame: base centre at the origin, `z` up. Arm `i` (0, 1, 2) lies in the vertical plane
//!   at angle `β_i` about `z`; its *arm frame* is `Rz(β_i)` (`x` radially outward, `y` along the
//!   motor axis, `z` up).
//! - Shoulder (motor axis) at `a_i = Rz(β_i) [a, 0, 0]`, `a` = base radius.
//! - Upper arm: `Rz(β_i) Ry(q_a,i) [L, 0, 0]`, with `Ry(q) = [[c,0,s],[0,1,0],[−s,0,c]]`, so the
//!   elbow is at `Rz(β_i) [a + L cos q_a, 0, −L sin q_a]`: a **positive motor angle moves the elbow
//!   down**; `q_a = 0` is the upper arm horizontal.
//! - Lower link frame (the link's *base frame*, docs/design.md §4):
//!   `T_0^{i4} = Rz(β_i) Ry(q_a,i) Ry(q_na,i) Rz(α_i)`; `q_na` is the passive elbow angle about the
//!   same axis as the motor, `α` the passive angle about the link frame's `z`.
//! - Flexible link end (eq. 42): `elbow_i + T_0^{i4} [l_T, 0, δ_i]ᵀ`, where **`δ_i` is the tip
//!   deflection in m along the link base frame's +z axis** (at home that axis points radially
//!   outward and down).
//! - Platform joint `i` at `p + Rz(β_i) [r, 0, 0]`, `r` = platform radius; the platform only
//!   translates and the TCP is its centre `p` (m, world frame).
//!
//! Because `q_na` and `α` are free, the flexible loop closure is the rigid three-sphere problem
//! with effective lower-arm length `√(l_T² + δ_i²)` (docs/design.md §3); [`DeltaGeometry::forward_flex`]
//! uses that closed form and [`DeltaGeometry::forward_flex_newton`] solves the nine loop-closure
//! equations (eq. 41) directly.
//!
//! # Inverse-kinematics branches
//!
//! Each arm has two elbow positions for a given platform joint. [`IkBranch::ElbowOut`] (the
//! default, the Delta's working mode) puts the elbow on the outer side of the line from the
//! shoulder to the platform joint: the passive elbow angle satisfies `0 < q_na < π`, and at home
//! (`q_a = 0`) the elbow points radially outward. [`IkBranch::ElbowIn`] is the folded mirror
//! image, `−π < q_na < 0`.
//!
//! # Singularities
//!
//! Measures are dimensionless (see [`Singularity`]): `direct = |det[û_1 û_2 û_3]|` with `û_i` the
//! unit chord of link `i` (0 when the three chords are coplanar, i.e. the platform lies in the
//! plane of the three sphere centres — the platform gains a degree of freedom) and
//! `inverse_i = |û_i · b̂_i|` with `b̂_i` the unit elbow velocity (0 when upper arm and lower link
//! are aligned, fully stretched or folded — the workspace boundary). A configuration is singular
//! when the measure falls below [`DeltaGeometry::singular_tolerance`] (default
//! [`DEFAULT_SINGULAR_TOLERANCE`]); the velocity amplification near a singularity grows like
//! `1 / measure`, so the tolerance bounds the amplification independently of units and size.

mod error;
mod flex;
mod geometry;
mod newton;
mod pose;
mod rigid;

pub use error::DeltaError;
pub use geometry::{DEFAULT_SINGULAR_TOLERANCE, DeltaGeometry, IkBranch, LOOP_CLOSURE_TOLERANCE};
pub use newton::{MAX_NEWTON_ITERATIONS, NewtonOptions, NewtonSolution};
pub use pose::{DeltaPose, Jacobians, LinkChords, PassiveAngles, Singularity};
