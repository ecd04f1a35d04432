//! The Krylov machinery both Lanczos paths share (the dense one of [`super::solve_dense`] and
//! the banded one): the start-vector generator, the basis with its Gram–Schmidt passes, and the
//! Ritz extraction with its convergence test.

use super::ModalError;
use super::band::BandMul;
use super::prepare::{dot, positive};
use super::sym_eig::sym_eig;
use std::vec::Vec;

/// Small deterministic pseudo-random generator for Lanczos start vectors (reproducible runs).
pub(super) struct Lcg(pub(super) u64);

impl Lcg {
    pub(super) fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }
}

/// Krylov basis in the M inner product, column-major, with `W = M V` kept alongside.
pub(super) struct Basis {
    pub(super) n: usize,
    pub(super) v: Vec<f64>,
    pub(super) w: Vec<f64>,
}

impl Basis {
    pub(super) fn cols(&self) -> usize {
        self.v.len() / self.n
    }
    pub(super) fn col(&self, j: usize) -> &[f64] {
        &self.v[j * self.n..(j + 1) * self.n]
    }

    /// One Gram–Schmidt pass of `r` against every column (M inner product), a second only if
    /// the first cancelled more than half of `r`'s M-norm squared (Daniel–Gragg–Kaufman–Stewart
    /// criterion: one pass is then already orthogonal to working precision). The coefficients are
    /// added to `h`; on return `u = M r` and the result is `‖r‖_M`.
    pub(super) fn orthogonalise(
        &self,
        r: &mut [f64],
        h: &mut [f64],
        mm: &BandMul,
        u: &mut [f64],
    ) -> f64 {
        let m = self.cols();
        let mut removed = 0.0;
        for pass in 0..2 {
            for (j, hj) in h.iter_mut().enumerate().take(m) {
                let c = dot(&self.w[j * self.n..(j + 1) * self.n], r);
                *hj += c;
                removed += c * c;
                for (x, v) in r.iter_mut().zip(self.col(j)) {
                    *x -= c * v;
                }
            }
            mm.mul_vec(r, u);
            let beta2 = dot(r, u).max(0.0);
            // ‖r_before‖² = ‖r_after‖² + Σ c² (Pythagoras in the M inner product).
            if pass == 1 || beta2 >= 0.5 * (beta2 + removed) {
                return beta2.sqrt();
            }
            removed = 0.0;
        }
        unreachable!("the second pass returns")
    }

    /// [`Self::orthogonalise`] for a Lanczos vector `r = A⁻¹ M v_c`, whose M-projection onto the
    /// basis lies almost entirely on the recurrence's own recent columns `local` (`v_c` and its
    /// block predecessors: the three-term recurrence). Removing those first (a cheap pass over a
    /// few columns) leaves only round-off-sized components on the rest, so the full pass that
    /// follows cancels little and the DGKS test accepts it: one full pass per step instead of
    /// two.
    pub(super) fn orthogonalise_lanczos(
        &self,
        r: &mut [f64],
        h: &mut [f64],
        mm: &BandMul,
        u: &mut [f64],
        local: core::ops::Range<usize>,
    ) -> f64 {
        for j in local.rev() {
            let c = dot(&self.w[j * self.n..(j + 1) * self.n], r);
            h[j] += c;
            for (x, v) in r.iter_mut().zip(self.col(j)) {
                *x -= c * v;
            }
        }
        self.orthogonalise(r, h, mm, u)
    }

    /// Appends `r / beta` with `M r = u` already computed (`beta = ‖r‖_M > 0`).
    pub(super) fn push(&mut self, r: &[f64], u: &[f64], beta: f64) {
        let s = 1.0 / beta;
        self.v.extend(r.iter().map(|x| x * s));
        self.w.extend(u.iter().map(|x| x * s));
    }
}

/// Result of one block-Lanczos run: Ritz values θ (descending) and reduced Ritz vectors.
pub(super) struct KrylovOut {
    pub(super) theta: Vec<f64>,
    pub(super) vectors: Vec<Vec<f64>>,
}

/// Ritz pairs of the leading `m × m` projected matrix; `None` if the top `k` have not converged.
pub(super) fn ritz(
    basis: &Basis,
    h: &[Vec<f64>],
    m: usize,
    k: usize,
    b: usize,
    complete: bool,
    m_products: bool,
) -> Result<Option<KrylovOut>, ModalError> {
    let hij = |i: usize, j: usize| h[j].get(i).copied().unwrap_or(0.0);
    let mut t = std::vec![0.0; m * m];
    for j in 0..m {
        for i in 0..m {
            t[j * m + i] = 0.5 * (hij(i, j) + hij(j, i));
        }
    }
    let (vals, vecs) = sym_eig(&t, m)?;
    if vals.len() < k {
        return Ok(None);
    }
    let theta_max = vals[m - 1];
    for r in 0..k {
        let idx = m - 1 - r;
        let th = vals[idx];
        let s = &vecs[idx * m..(idx + 1) * m];
        let mut res2 = 0.0;
        if !complete {
            for i in m..m + b {
                let x: f64 = (0..m).map(|j| hij(i, j) * s[j]).sum();
                res2 += x * x;
            }
        }
        let tol = 1e-10 * th + 1e-13 * theta_max;
        if !positive(th) || res2.sqrt() > tol {
            return Ok(None);
        }
    }
    let n = basis.n;
    let theta = (0..k).map(|r| vals[m - 1 - r]).collect();
    let mut vectors = std::vec![std::vec![0.0; n]; k];
    // x_r = Σ_j s_rj v_j, blocked by rows so that the basis is read once for all k vectors
    // (each entry still sums over j in ascending order).
    const BLOCK: usize = 512;
    for lo in (0..n).step_by(BLOCK) {
        let hi = (lo + BLOCK).min(n);
        for j in 0..m {
            let vj = if m_products {
                &basis.w[j * n + lo..j * n + hi]
            } else {
                &basis.col(j)[lo..hi]
            };
            for (r, x) in vectors.iter_mut().enumerate() {
                let sj = vecs[(m - 1 - r) * m + j];
                for (xi, vi) in x[lo..hi].iter_mut().zip(vj) {
                    *xi += sj * vi;
                }
            }
        }
    }
    Ok(Some(KrylovOut { theta, vectors }))
}
