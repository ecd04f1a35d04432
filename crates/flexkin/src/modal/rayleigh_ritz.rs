//! Rayleigh–Ritz on `(K, M)`: the one small dense step both banded paths end with (the Lanczos
//! path over a list of vectors, the nested iteration over an interleaved block), `K` through the
//! element-deformation form.

use super::ModalError;
use super::prepare::{Prepared, dot, positive};
use super::sym_eig::sym_eig;
use crate::fem::Link;
use std::vec::Vec;

/// A vector's element deformations `[θ0 − ψ, θ1 − ψ]` (`ψ` the chord slope) and end moments
/// `EI/l [4 d0 + 2 d1, 2 d0 + 4 d1]`, with its full nodal form for the springs to ground: the
/// parts of [`Link::energy_form`], so that `aᵀ K b = Σ_e d_a · m_b + springs`.
pub(super) struct Strain {
    d: Vec<[f64; 2]>,
    m: Vec<[f64; 2]>,
    full: Vec<f64>,
}

impl Strain {
    pub(super) fn new(p: &Prepared<'_>, x: &[f64]) -> Self {
        let full = p.expand(x);
        let els = p.link.elements();
        let mut d = Vec::with_capacity(els.len());
        let mut m = Vec::with_capacity(els.len());
        for (e, el) in els.iter().enumerate() {
            let i = 2 * e;
            let l = el.length;
            let psi = (full[i + 2] - full[i]) / l;
            let (d0, d1) = (full[i + 1] - psi, full[i + 3] - psi);
            let c = el.section.ei() / l;
            d.push([d0, d1]);
            m.push([c * (4.0 * d0 + 2.0 * d1), c * (2.0 * d0 + 4.0 * d1)]);
        }
        Self { d, m, full }
    }

    /// `aᵀ K b` for `a = self`.
    pub(super) fn energy(&self, b: &Strain, link: &Link) -> f64 {
        let mut s = 0.0;
        for (da, mb) in self.d.iter().zip(&b.m) {
            s += da[0] * mb[0] + da[1] * mb[1];
        }
        for (j, x) in link.node_extras().iter().enumerate() {
            s += x.k_trans * self.full[2 * j] * b.full[2 * j]
                + x.k_rot * self.full[2 * j + 1] * b.full[2 * j + 1];
        }
        s
    }
}

/// Rayleigh–Ritz on `(K, M)` over the span of `vectors` (reduced), `K` through the
/// deformation form: returns the Ritz vectors, ascending, exactly M-orthonormal up to round-off.
pub(super) fn rayleigh_ritz(
    p: &Prepared<'_>,
    vectors: &[Vec<f64>],
) -> Result<Vec<Vec<f64>>, ModalError> {
    let k = vectors.len();
    let n = p.free.len();
    // Each vector's element deformations and end moments once (O(n) per vector), then every
    // entry of the projected stiffness as a dot product: the same deformation form as
    // `Link::energy_form` without re-deriving the deformations for each of the k² pairs.
    let strains: Vec<Strain> = vectors.iter().map(|x| Strain::new(p, x)).collect();
    let mut kr = std::vec![0.0; k * k];
    let mut mr = std::vec![0.0; k * k];
    let mut mx = std::vec![0.0; n];
    for j in 0..k {
        p.mm.mul_vec(&vectors[j], &mut mx);
        for i in j..k {
            kr[j * k + i] = strains[i].energy(&strains[j], p.link);
            mr[j * k + i] = dot(&vectors[i], &mx);
        }
    }
    let z = ritz_coefficients(&kr, &mr, k)?;
    Ok(z.chunks_exact(k)
        .map(|zc| {
            let mut x = std::vec![0.0; n];
            for (j, &zj) in zc.iter().enumerate() {
                for (xi, vi) in x.iter_mut().zip(&vectors[j]) {
                    *xi += zj * vi;
                }
            }
            x
        })
        .collect())
}

/// The small dense half of Rayleigh–Ritz: for the projected stiffness `Kr` and mass `Mr`
/// (`k × k`, column-major, entry `(i, j)` at `[j·k + i]`, only the lower triangle `i ≥ j` read),
/// the coefficients `Z` (column-major, column `r` = weights of the old vectors in Ritz vector
/// `r`) with `Zᵀ Mr Z = I` and `Zᵀ Kr Z` diagonal, ascending. Cholesky `Mr = L Lᵀ`, the
/// symmetrised standard problem `C = L⁻¹ Kr L⁻ᵀ` by [`sym_eig`], then `Z = L⁻ᵀ Y`.
/// [`ModalError::NotConverged`] if `Mr` is not positive definite (the vectors are dependent).
pub(super) fn ritz_coefficients(kr: &[f64], mr: &[f64], k: usize) -> Result<Vec<f64>, ModalError> {
    let lower = |a: &[f64], i: usize, j: usize| if i >= j { a[j * k + i] } else { a[i * k + j] };
    // L row-major lower: l[i·k + j], j ≤ i.
    let mut l = std::vec![0.0; k * k];
    for i in 0..k {
        for j in 0..=i {
            let mut s = lower(mr, i, j);
            for q in 0..j {
                s -= l[i * k + q] * l[j * k + q];
            }
            if i == j {
                if !positive(s) {
                    return Err(ModalError::NotConverged { basis: k });
                }
                l[i * k + i] = s.sqrt();
            } else {
                l[i * k + j] = s / l[j * k + j];
            }
        }
    }
    // T = L⁻¹ Kr (row-major t[i·k + col]).
    let mut t = std::vec![0.0; k * k];
    for col in 0..k {
        for i in 0..k {
            let mut s = lower(kr, i, col);
            for q in 0..i {
                s -= l[i * k + q] * t[q * k + col];
            }
            t[i * k + col] = s / l[i * k + i];
        }
    }
    // C = T L⁻ᵀ, column-major: row `row` of C solves L y = T[row]ᵀ.
    let mut c = std::vec![0.0; k * k];
    let mut y = std::vec![0.0; k];
    for row in 0..k {
        for i in 0..k {
            let mut s = t[row * k + i];
            for q in 0..i {
                s -= l[i * k + q] * y[q];
            }
            y[i] = s / l[i * k + i];
        }
        for (i, &yi) in y.iter().enumerate() {
            c[i * k + row] = yi;
        }
    }
    for i in 0..k {
        for j in 0..i {
            let s = 0.5 * (c[j * k + i] + c[i * k + j]);
            c[j * k + i] = s;
            c[i * k + j] = s;
        }
    }
    let (_, mut z) = sym_eig(&c, k)?;
    // Z = L⁻ᵀ Y, column by column.
    for col in z.chunks_exact_mut(k) {
        for i in (0..k).rev() {
            let mut s = col[i];
            for q in i + 1..k {
                s -= l[q * k + i] * col[q];
            }
            col[i] = s / l[i * k + i];
        }
    }
    Ok(z)
}
