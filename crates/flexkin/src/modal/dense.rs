//! The dense path ([`solve_dense`]): every mode of the reduced, spectrum-inverted problem by
//! faer's symmetric eigensolver, or a few by Lanczos on the dense matrix.

use super::band::BandLdlt;
use super::krylov::{Basis, KrylovOut, Lcg, ritz};
use super::prepare::{RIGID_MU_SIGMA, assemble_model, check_count, dot, positive, prepare};
use super::{ModalError, ModalModel};
use crate::fem::Link;
use faer::{MatRef, Side};
use std::vec::Vec;

/// All modes (or the first `n_modes`) of `link` by the dense reduction described in the module
/// docs. Frequencies ascending in rad/s, shapes mass-normalised over all nodal DOFs (constrained
/// DOFs 0), rigid-body modes with ω = 0 exactly. `O(n³)`; prefer [`solve_banded`](crate::modal::solve_banded) for a few
/// modes of a fine mesh.
///
/// Accuracy: mode `r` is resolved to about `ε ω_r²/ω_1²` relative (the inverted spectrum is exact
/// at its top), so the lowest modes are exact at any mesh size, while the highest modes of a
/// very fine mesh — discretisation artefacts anyway — carry round-off.
pub fn solve_dense(link: &Link, n_modes: Option<usize>) -> Result<ModalModel, ModalError> {
    // Two dense n × n work matrices and the eigenvectors (plus faer's workspace, ~one more).
    crate::fem::check_dense("dense modal solve", link.free_dofs().len(), 4)?;
    let p = prepare(link)?;
    let n = p.free.len();
    let k = check_count(n_modes.unwrap_or(n), n)?;
    // Y = D^{-1/2} L^{-1} M, column by column (each column of M has at most 7 nonzeros).
    let mut y = std::vec![0.0; n * n];
    for (c, col) in y.chunks_exact_mut(n).enumerate() {
        let lo = c.saturating_sub(3);
        for (i, v) in col.iter_mut().enumerate().take((c + 4).min(n)).skip(lo) {
            *v = p.m.get(i, c);
        }
        p.fast.f.forward_half(col, lo);
    }
    // C = D^{-1/2} L^{-1} Yᵀ (symmetric).
    let mut cm = std::vec![0.0; n * n];
    for (c, col) in cm.chunks_exact_mut(n).enumerate() {
        for (j, v) in col.iter_mut().enumerate() {
            *v = y[j * n + c];
        }
        p.fast.f.forward_half(col, 0);
    }
    drop(y);
    // Few modes of a large matrix: Lanczos on C (its top is the low end of the spectrum, well
    // separated: convergence in a few dozen O(n²) products instead of an O(n³) decomposition).
    // A repeated eigenvalue among the first k (e.g. the rigid modes of a free-free link) is
    // invisible to a single Lanczos vector; the Sturm count detects it and the full
    // decomposition below takes over.
    if n >= DENSE_KRYLOV_MIN
        && k * 4 <= n
        && let Some(out) = dense_krylov(&cm, n, k)?
    {
        let lam_k = 1.0 / out.theta[k - 1] - p.sigma;
        let s = lam_k.max(0.0) * (1.0 + 1e-6) + 1e-6 * p.sigma;
        let (_, below) = BandLdlt::factor(&p.k, Some((-s, &p.m)));
        if below <= k {
            let mut mx = std::vec![0.0; n];
            let modes = out
                .vectors
                .into_iter()
                .zip(&out.theta)
                .map(|(mut x, &mu)| {
                    p.fast.f.backward_half(&mut x);
                    p.finish(&mut x, mu * p.sigma >= RIGID_MU_SIGMA, &mut mx)
                })
                .collect();
            return Ok(assemble_model(link, modes));
        }
    }
    let evd = MatRef::from_column_major_slice(&cm, n, n)
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ModalError::EigenSolver)?;
    drop(cm);
    let s = evd.S().column_vector();
    let u = evd.U();
    let mut mx = std::vec![0.0; n];
    let mut modes = Vec::with_capacity(k);
    for r in 0..k {
        let idx = n - 1 - r;
        let mu = *s.get(idx);
        let mut x: Vec<f64> = (0..n).map(|i| *u.get(i, idx)).collect();
        p.fast.f.backward_half(&mut x);
        modes.push(p.finish(&mut x, mu * p.sigma >= RIGID_MU_SIGMA, &mut mx));
    }
    Ok(assemble_model(link, modes))
}

/// Smallest reduced dimension at which [`solve_dense`] looks for a few modes by Lanczos.
pub(super) const DENSE_KRYLOV_MIN: usize = 40;

/// `y = C x` for a symmetric column-major `n × n` matrix.
pub(super) fn sym_matvec(c: &[f64], x: &[f64], y: &mut [f64]) {
    y.iter_mut().for_each(|v| *v = 0.0);
    for (col, &xj) in c.chunks_exact(x.len()).zip(x) {
        for (yi, ci) in y.iter_mut().zip(col) {
            *yi += ci * xj;
        }
    }
}

/// Lanczos with full (DGKS) reorthogonalisation on the dense symmetric `C` of [`solve_dense`]:
/// the top `k` Ritz pairs once converged (same test as the banded path), `None` on a breakdown or
/// no convergence (the caller then decomposes `C` fully).
pub(super) fn dense_krylov(c: &[f64], n: usize, k: usize) -> Result<Option<KrylovOut>, ModalError> {
    let max_basis = n.min(40 * k + 200);
    let mut basis = Basis {
        n,
        v: Vec::with_capacity(n * (3 * k + 24).min(n)),
        w: Vec::new(),
    };
    let mut rng = Lcg(0x9E37_79B9_7F4A_7C15);
    let mut r = std::vec![0.0; n];
    let mut u: Vec<f64> = (0..n).map(|_| rng.next()).collect();
    // Start: a random vector passed once through C (damps the mesh-scale modes).
    sym_matvec(c, &u, &mut r);
    let nr = dot(&r, &r).sqrt();
    basis.v.extend(r.iter().map(|x| x / nr));
    let mut h: Vec<Vec<f64>> = Vec::new();
    let mut col = 0;
    loop {
        let ncols = basis.cols();
        u.copy_from_slice(basis.col(col));
        sym_matvec(c, &u, &mut r);
        let mut hc = std::vec![0.0; ncols + 1];
        let mut beta2 = dot(&r, &r);
        for pass in 0..2 {
            for (j, hj) in hc.iter_mut().enumerate().take(ncols) {
                let cj = dot(&basis.v[j * n..(j + 1) * n], &r);
                *hj += cj;
                for (x, v) in r.iter_mut().zip(&basis.v[j * n..(j + 1) * n]) {
                    *x -= cj * v;
                }
            }
            let after = dot(&r, &r);
            // DGKS: a second pass only if the first cancelled more than half of ‖r‖².
            if pass == 1 || after >= 0.5 * beta2 {
                beta2 = after;
                break;
            }
            beta2 = after;
        }
        if ncols < n && ncols < max_basis {
            let scale = hc.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            let beta = beta2.sqrt();
            if !positive(beta - 1e-13 * scale) {
                return Ok(None);
            }
            basis.v.extend(r.iter().map(|x| x / beta));
            hc[ncols] = beta;
        } else {
            hc.pop();
        }
        h.push(hc);
        col += 1;
        let m = col;
        let complete = m == basis.cols();
        if (complete || m >= k + 2)
            && let Some(out) = ritz(&basis, &h, m, k, 1, complete, false)?
        {
            return Ok(Some(out));
        }
        if complete || m >= max_basis {
            return Ok(None);
        }
    }
}
