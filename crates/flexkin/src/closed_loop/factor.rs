//! The dense factor of the linearised loop closure (the reference solver's and the warm start's
//! Newton matrix): LU of the square Jacobian, or Cholesky of the normal equations for the
//! least-squares arrangement, and the solves with it.

use nalgebra::{Cholesky, Const, LU, SVector};

use super::error::LoopError;
use super::slots::{Jac, NR};

// Both variants live on the stack of a no_std controller; boxing is not an option there.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub(super) enum Factor {
    Square(LU<f64, Const<NR>, Const<NR>>),
    LeastSquares(Cholesky<f64, Const<NR>>, Jac),
}

impl Factor {
    /// `x = −J⁺ rhs` in active (scaled) coordinates.
    pub(super) fn apply(&self, rhs: &SVector<f64, NR>) -> Result<SVector<f64, NR>, LoopError> {
        let x = match self {
            Factor::Square(lu) => lu.solve(&(-rhs)).ok_or(LoopError::Singular)?,
            Factor::LeastSquares(chol, j) => chol.solve(&(-(j.transpose() * rhs))),
        };
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(LoopError::Singular)
        }
    }

    /// `(JᵀJ)⁻¹ x` with the factor of `J`.
    pub(super) fn inverse_normal(&self, x: &SVector<f64, NR>) -> Option<SVector<f64, NR>> {
        match self {
            Factor::Square(lu) => {
                // P J = L U, so Jᵀ y = x is Uᵀ Lᵀ (P y) = x.
                let mut b = *x;
                if !lu.u().tr_solve_upper_triangular_mut(&mut b) {
                    return None;
                }
                if !lu.l().tr_solve_lower_triangular_mut(&mut b) {
                    return None;
                }
                lu.p().inv_permute_rows(&mut b);
                lu.solve(&b)
            }
            Factor::LeastSquares(chol, _) => Some(chol.solve(x)),
        }
    }
}
