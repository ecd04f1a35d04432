//! The banded path on one mesh: shift-invert block Lanczos in the `M` inner product with
//! full reorthogonalisation, a Sturm check, and the Rayleigh–Ritz step.

use super::band::BandLdlt;
use super::dense::solve_dense;
use super::krylov::{Basis, KrylovOut, Lcg, ritz};
use super::prepare::{Prepared, RIGID_MU_SIGMA, assemble_model, check_count, prepare};
use super::rayleigh_ritz::rayleigh_ritz;
use super::{ModalError, ModalModel};
use crate::fem::Link;
use std::vec::Vec;

/// Above this many elements the banded path needs refined solves (module docs), and tries the
/// nested iteration of [`super::nested`] before fine-mesh Lanczos.
pub(super) const REFINED_MIN_ELEMENTS: usize = 2000;

/// Passes of each random start vector through the operator: each damps the mesh-scale modes by
/// their inverted eigenvalue, for the price of one solve. Measured Lanczos steps for 5 modes
/// (clamped-free / free-free): one pass 12 / 12 at n = 1000 and 13 / 12 at n = 10 000; two
/// passes 11 / 11 and 12 / 11; three passes 11 / 11 and 11 / 11.
pub(super) const START_PASSES: usize = 3;

/// Block Lanczos for the top `k` Ritz pairs of `A⁻¹ M` with start block size `b`; the returned
/// vectors are the Ritz vectors `x`, or their products `M x` with `m_products` (formed from the
/// kept `W = M V` at the same cost, for the refined step that starts from `M x`).
pub(super) fn krylov(
    p: &Prepared<'_>,
    k: usize,
    b: usize,
    m_products: bool,
) -> Result<KrylovOut, ModalError> {
    let n = p.free.len();
    let max_basis = n.min(40 * k + 200);
    let mut basis = Basis {
        n,
        v: Vec::with_capacity(n * (3 * k + 24).min(n)),
        w: Vec::with_capacity(n * (3 * k + 24).min(n)),
    };
    let mut rng = Lcg(0x9E37_79B9_7F4A_7C15);
    let mut r = std::vec![0.0; n];
    let mut u = std::vec![0.0; n];
    let mut scratch = std::vec![0.0; max_basis + b + 1];
    // Start block: random vectors passed through the operator (damps the mesh-scale modes).
    for _ in 0..b {
        r.iter_mut().for_each(|x| *x = rng.next());
        for _ in 0..START_PASSES {
            p.mm.mul_vec(&r, &mut u);
            r.copy_from_slice(&u);
            p.fast.solve_in_place(&mut r);
        }
        let beta = basis.orthogonalise(&mut r, &mut scratch, &p.mm, &mut u);
        basis.push(&r, &u, beta);
    }
    // h[c] = coefficients of A⁻¹ M v_c on v_0.. (length = basis size after column c, + 1).
    let mut h: Vec<Vec<f64>> = Vec::new();
    let mut c = 0;
    loop {
        let ncols = basis.cols();
        // r = A⁻¹ M v_c
        r.copy_from_slice(&basis.w[c * n..(c + 1) * n]);
        p.fast.solve_in_place(&mut r);
        let mut hc = std::vec![0.0; ncols + 1];
        let beta =
            basis.orthogonalise_lanczos(&mut r, &mut hc, &p.mm, &mut u, c.saturating_sub(b)..ncols);
        if ncols < n && ncols < max_basis + b {
            let scale = hc.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if beta > 1e-13 * scale {
                basis.push(&r, &u, beta);
                hc[ncols] = beta;
            } else {
                // Invariant subspace found: continue with a fresh random direction (H entry 0).
                r.iter_mut().for_each(|x| *x = rng.next());
                scratch.iter_mut().for_each(|x| *x = 0.0);
                let beta = basis.orthogonalise(&mut r, &mut scratch, &p.mm, &mut u);
                basis.push(&r, &u, beta);
                hc[ncols] = 0.0;
            }
        } else {
            hc.pop();
        }
        h.push(hc);
        c += 1;
        let m = c;
        let complete = m == basis.cols();
        if (complete || m >= k + 2)
            && let Some(out) = ritz(&basis, &h, m, k, b, complete, m_products)?
        {
            return Ok(out);
        }
        if complete || m >= max_basis {
            return Err(ModalError::NotConverged { basis: m });
        }
    }
}

/// The first `n_modes` modes of `link` on its own mesh (no nested start): block Lanczos, or
/// [`super::solve_dense`] for problems with fewer than `4 n_modes + 40` free DOFs. The banded
/// path below [`REFINED_MIN_ELEMENTS`] elements, and the coarse solve of [`super::nested`].
pub(super) fn solve_single_mesh(link: &Link, n_modes: usize) -> Result<ModalModel, ModalError> {
    let p = prepare(link)?;
    let n = p.free.len();
    let k = check_count(n_modes, n)?;
    if n < 4 * k + 40 {
        return solve_dense(link, Some(k));
    }
    Ok(assemble_model(link, lanczos(&p, k)?))
}

/// The first `k` modes by block Lanczos on the mesh of `p` itself (module docs), as
/// `(ω, full shape)` pairs: the banded path below [`REFINED_MIN_ELEMENTS`] elements, and above it
/// wherever the nested iteration does not apply or verify.
pub(super) fn lanczos(p: &Prepared<'_>, k: usize) -> Result<Vec<(f64, Vec<f64>)>, ModalError> {
    let n = p.free.len();
    // Clean-up on fine meshes (below): a refined subspace-iteration step starts from M x.
    let refined = p.link.n_elements() > REFINED_MIN_ELEMENTS;
    let mut b = 1;
    let out = loop {
        let out = krylov(p, k, b, refined)?;
        // Sturm check: count the eigenvalues below just above the k-th found one.
        let lam_k = 1.0 / out.theta[k - 1] - p.sigma;
        let s = lam_k.max(0.0) * (1.0 + 1e-6) + 1e-6 * p.sigma;
        let (_, below) = BandLdlt::factor(&p.k, Some((-s, &p.m)));
        if below <= k || b >= 3 {
            break out;
        }
        b += 1;
    };
    // Clean-up on fine meshes: one subspace-iteration step with refined solves (the Lanczos
    // solves above use the plain factor, whose round-off leaves rough components on fine
    // meshes), then Rayleigh–Ritz; otherwise Rayleigh–Ritz alone. (No Rayleigh–Ritz before the
    // refined step: it would only rotate within the span that step maps.)
    let mut mx = std::vec![0.0; n];
    let mut vecs = if refined {
        // The Lanczos step returned M x for its Ritz vectors x: one refined solve each.
        let mut vecs = out.vectors;
        p.solve_many(&mut vecs);
        rayleigh_ritz(p, &vecs)?
    } else {
        rayleigh_ritz(p, &out.vectors)?
    };
    let n_rigid = out
        .theta
        .iter()
        .filter(|&&t| t * p.sigma >= RIGID_MU_SIGMA)
        .count();
    Ok(vecs
        .iter_mut()
        .enumerate()
        .map(|(r, x)| p.finish(x, r < n_rigid, &mut mx))
        .collect())
}
