//! The small dense symmetric eigensolver every Rayleigh–Ritz and Ritz step uses (faer's).

use super::ModalError;
use faer::{MatRef, Side};
use std::vec::Vec;

/// Symmetric eigen-decomposition of a small dense matrix (column-major `n × n`, lower triangle
/// read): eigenvalues ascending and eigenvectors column-major.
pub(super) fn sym_eig(a: &[f64], n: usize) -> Result<(Vec<f64>, Vec<f64>), ModalError> {
    let evd = MatRef::from_column_major_slice(a, n, n)
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ModalError::EigenSolver)?;
    let s = evd.S().column_vector();
    let u = evd.U();
    let vals = (0..n).map(|i| *s.get(i)).collect();
    let mut vecs = std::vec![0.0; n * n];
    for j in 0..n {
        for i in 0..n {
            vecs[j * n + i] = *u.get(i, j);
        }
    }
    Ok((vals, vecs))
}
