//! Euler–Bernoulli finite-element model of a flexible link (paper §2.2, docs/design.md §2).
//!
//! A link is a chain of `n ≥ 1` two-node Hermite beam elements, each with its own length and
//! section, plus optional lumped point masses / rotary inertias and springs to ground at any node,
//! and a set of constrained DOFs (boundary conditions). All quantities are SI.
//!
//! DOF layout (crate docs): node `j = 0..=n`, node 0 at the root, `x_j` measured from the root
//! along the undeformed link. DOF `2j` is the transverse deflection `w_j` (m, along the link frame's
//! +z), DOF `2j + 1` the slope `θ_j = dw/dx` (rad). In this interleaved order both global matrices
//! are symmetric banded with half-bandwidth 3, which the modal solvers exploit: they are stored as
//! [`SymBand`].
//!
//! The element matrices follow docs/design.md §2, which corrects the paper: the Hermite functions of
//! eq. 8 are `φ2 = x − 2x²/l + x³/l²`, `φ4 = −x²/l + x³/l²`; the consistent mass (eq. 16) is scaled
//! by `ρA·l/420` and the stiffness (eq. 21–23, 36) by `E I / l³`, with `l` the *element* length.

mod band;
mod boundary;
mod element;
mod error;
mod link;

pub use band::{HALF_BANDWIDTH, SymBand};
pub use boundary::Boundary;
pub use element::{Section, element_mass, element_stiffness, hermite_shape};
pub use error::{FemError, MAX_DENSE_BYTES, MAX_ELEMENTS, check_dense};
pub use link::{Element, Link, NodeExtras};
