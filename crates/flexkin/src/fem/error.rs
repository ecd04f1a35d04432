//! Errors of the link model and the size limits it checks.

use core::fmt;

/// Errors from building or evaluating a link model.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FemError {
    /// A physical parameter is non-finite, or not strictly positive where it must be (or negative
    /// where zero is allowed). `what` names the parameter.
    InvalidParameter {
        /// Which parameter (e.g. `"EI"`, `"element length"`).
        what: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A link needs at least one element.
    NoElements,
    /// A node index beyond the last node.
    NodeOutOfRange {
        /// Requested node.
        node: usize,
        /// Number of nodes of the link (`n + 1`).
        n_nodes: usize,
    },
    /// A DOF index beyond the last DOF.
    DofOutOfRange {
        /// Requested DOF.
        dof: usize,
        /// Number of DOFs of the link (`2 (n + 1)`).
        n_dofs: usize,
    },
    /// A boundary-condition name that is not one of the named sets.
    UnknownBoundary(String),
    /// A vector of nodal values whose length is not `2 (n + 1)`.
    WrongLength {
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// A position outside `[0, L]`.
    OutsideLink {
        /// Requested position in m.
        x: f64,
        /// Link length in m.
        length: f64,
    },
    /// More elements than [`MAX_ELEMENTS`], the finest mesh the modal solvers verify.
    TooManyElements {
        /// Elements requested.
        requested: usize,
        /// [`MAX_ELEMENTS`].
        max: usize,
    },
    /// A dense matrix (or a dense solve) would allocate more than [`MAX_DENSE_BYTES`].
    TooLarge {
        /// What would be allocated (e.g. `"dense mass matrix"`).
        what: &'static str,
        /// Bytes the call would allocate (saturating).
        bytes: u128,
        /// [`MAX_DENSE_BYTES`].
        max_bytes: u128,
    },
}

/// The finest mesh accepted: 50 000 elements. The modal solvers' round-off grows with the
/// condition number of `K + σM` (∝ n⁴) and their checks do not catch all of it: measured on the
/// platen link (the first four modes against a 200-element mesh), the clamped-free f₁ was right
/// to 1e-8 up to 1.2e5 elements and wrong without an error from 1.5e5 (15.92 Hz for 15.418 Hz;
/// 119 Hz at 1e6), and the pinned-free link was right up to 8e4 elements and wrong from 9e4 (its
/// rigid mode at 1.7 Hz). Below the cap every named boundary condition gave its modes right or
/// (free-free from 1.5e4 elements, intermittently) a typed error; the margin to the first wrong
/// result is 1.8⁴ ≈ 10 in conditioning. (A link of this size holds ~5 MB.)
pub const MAX_ELEMENTS: usize = 50_000;

/// The largest dense allocation a call may make: 1 GiB (a dense `n × n` matrix of `f64` up to
/// `n = 11 585`).
pub const MAX_DENSE_BYTES: u128 = 1 << 30;

/// Checks that `copies` dense `n × n` matrices of `f64` fit in [`MAX_DENSE_BYTES`], before they
/// are allocated; `what` names them in the error.
pub fn check_dense(what: &'static str, n: usize, copies: usize) -> Result<(), FemError> {
    let bytes = (n as u128)
        .saturating_mul(n as u128)
        .saturating_mul(8 * copies as u128);
    if bytes > MAX_DENSE_BYTES {
        Err(FemError::TooLarge {
            what,
            bytes,
            max_bytes: MAX_DENSE_BYTES,
        })
    } else {
        Ok(())
    }
}

impl fmt::Display for FemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FemError::InvalidParameter { what, value } => {
                write!(f, "invalid {what}: {value} (must be finite and in range)")
            }
            FemError::NoElements => write!(f, "a link needs at least one element"),
            FemError::NodeOutOfRange { node, n_nodes } => {
                write!(f, "node {node} out of range (link has {n_nodes} nodes)")
            }
            FemError::DofOutOfRange { dof, n_dofs } => {
                write!(f, "DOF {dof} out of range (link has {n_dofs} DOFs)")
            }
            FemError::UnknownBoundary(s) => write!(
                f,
                "unknown boundary condition {s:?} (expected clamped-free, pinned-pinned, \
                 clamped-pinned, clamped-clamped, free-free or pinned-free)"
            ),
            FemError::WrongLength { got, expected } => {
                write!(f, "nodal vector has {got} entries, expected {expected}")
            }
            FemError::OutsideLink { x, length } => {
                write!(f, "position {x} m outside the link [0, {length}] m")
            }
            FemError::TooManyElements { requested, max } => write!(
                f,
                "n_elements = {requested} exceeds the maximum {max}: finer meshes are refused \
                 because the modal solvers' round-off (condition number ~ n^4) would exceed what \
                 their checks verify"
            ),
            FemError::TooLarge {
                what,
                bytes,
                max_bytes,
            } => write!(
                f,
                "{what} would allocate {bytes} bytes ({:.3} GB), more than the limit of \
                 {max_bytes} bytes ({:.3} GB)",
                *bytes as f64 / 1e9,
                *max_bytes as f64 / 1e9
            ),
        }
    }
}

impl core::error::Error for FemError {}

/// `n ≤` [`MAX_ELEMENTS`].
pub(super) fn check_element_count(n: usize) -> Result<(), FemError> {
    if n > MAX_ELEMENTS {
        Err(FemError::TooManyElements {
            requested: n,
            max: MAX_ELEMENTS,
        })
    } else {
        Ok(())
    }
}

pub(super) fn positive(what: &'static str, value: f64) -> Result<f64, FemError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(FemError::InvalidParameter { what, value })
    }
}

pub(super) fn non_negative(what: &'static str, value: f64) -> Result<f64, FemError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(FemError::InvalidParameter { what, value })
    }
}
