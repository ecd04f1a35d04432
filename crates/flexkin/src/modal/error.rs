//! Errors of the modal solvers.

use crate::fem::FemError;
use core::fmt;

/// Errors of the modal solvers.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum ModalError {
    /// The link model itself is invalid.
    Fem(FemError),
    /// The reduced mass matrix is singular: nodal DOF `dof` carries no mass (e.g. a massless
    /// section without a rotary inertia at the slope DOF).
    SingularMass {
        /// Nodal DOF at which the mass factorisation broke down.
        dof: usize,
    },
    /// `K + σM` is not positive definite at nodal DOF `dof` (cannot happen for validated links;
    /// reported rather than passing on NaN).
    NotPositiveDefinite {
        /// Nodal DOF at which the factorisation broke down.
        dof: usize,
    },
    /// Every DOF is constrained: there is no mode.
    NoFreeDofs,
    /// More modes were requested than the link has free DOFs, or zero modes.
    BadModeCount {
        /// Modes requested.
        requested: usize,
        /// Free DOFs (the number of modes that exist).
        available: usize,
    },
    /// The link's stiffness-to-mass scale `σ = min EI / (m L³)` (s⁻², the solvers' shift and
    /// the size of ω₁²) is outside `[1e-200, 1e200]`: its eigenvalues would underflow or
    /// overflow `f64` (every physical link is within 1e-12..1e18).
    Unscalable {
        /// The scale found, s⁻².
        shift: f64,
    },
    /// faer's dense symmetric eigensolver did not converge.
    EigenSolver,
    /// The banded solver did not converge within its iteration limit.
    NotConverged {
        /// Krylov basis size reached.
        basis: usize,
    },
}

impl fmt::Display for ModalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModalError::Fem(e) => write!(f, "link model: {e}"),
            ModalError::SingularMass { dof } => {
                write!(f, "singular mass matrix: nodal DOF {dof} carries no mass")
            }
            ModalError::NotPositiveDefinite { dof } => {
                write!(
                    f,
                    "shifted stiffness not positive definite at nodal DOF {dof}"
                )
            }
            ModalError::Unscalable { shift } => write!(
                f,
                "the link's stiffness-to-mass scale EI / (m L^3) = {shift:e} s^-2 is outside \
                 [1e-200, 1e200]: its natural frequencies would underflow or overflow f64 \
                 (check the units of E, rho and the section)"
            ),
            ModalError::NoFreeDofs => write!(f, "every DOF is constrained"),
            ModalError::BadModeCount {
                requested,
                available,
            } => write!(
                f,
                "{requested} modes requested, the link has {available} free DOFs (need 1..={available})"
            ),
            ModalError::EigenSolver => write!(f, "dense symmetric eigensolver did not converge"),
            ModalError::NotConverged { basis } => {
                write!(
                    f,
                    "banded eigensolver did not converge (Krylov basis {basis})"
                )
            }
        }
    }
}

impl core::error::Error for ModalError {}

impl From<FemError> for ModalError {
    fn from(e: FemError) -> Self {
        ModalError::Fem(e)
    }
}
