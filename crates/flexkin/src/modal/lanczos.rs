//! The banded path ([`solve_banded`]): shift-invert block Lanczos in the `M` inner product with
//! full reorthogonalisation, a Sturm check, and the Rayleigh–Ritz step.

use super::band::{BandLdlt, BandMul};
use super::dense::{solve_dense, sym_eig};
use super::prepare::{
    Prepared, RIGID_MU_SIGMA, assemble_model, check_count, dot, positive, prepare,
};
use super::rayleigh_ritz::rayleigh_ritz;
use super::{ModalError, ModalModel, nested};
use crate::fem::Link;
use std::vec::Vec;

/// Above this many elements the banded path needs refined solves (module docs), and tries the
/// nested iteration of [`nested`] before fine-mesh Lanczos.
pub(super) const REFINED_MIN_ELEMENTS: usize = 2000;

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

/// The first `n_modes` modes of `link` in `O(n k²)` (module docs: shift-invert block Lanczos,
/// Sturm check, Rayleigh–Ritz). Same conventions and output as [`solve_dense`]; small problems
/// (fewer than `4 n_modes + 40` free DOFs) are handed to [`solve_dense`].
pub fn solve_banded(link: &Link, n_modes: usize) -> Result<ModalModel, ModalError> {
    if link.n_elements() > REFINED_MIN_ELEMENTS
        && let Some(modes) = nested::solve(link, n_modes)?
    {
        return Ok(assemble_model(link, modes));
    }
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
