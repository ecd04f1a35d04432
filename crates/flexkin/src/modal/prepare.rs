//! The reduced problem shared by both solvers: free DOFs, the shift σ and the factor of
//! `K + σM` (module docs of [`crate::modal`]), with the vector kernels every solver uses.

use super::band::{self, BandLdlt, BandMul, PairSolve};
use super::{ModalError, ModalModel};
use crate::fem::{Link, SymBand};
use std::vec::Vec;

/// Rigid-body test on the inverted spectrum: `μ σ = σ / (ω² + σ) ≥ 1 − 1e-8` means
/// `ω² ≤ 1e-8 σ`, far below any flexible mode for the shift chosen in [`prepare`].
pub(super) const RIGID_MU_SIGMA: f64 = 1.0 - 1e-8;

/// The reduced problem, the shift and the factor of `K + σM`.
pub(super) struct Prepared<'a> {
    pub(super) link: &'a Link,
    pub(super) k: SymBand,
    pub(super) m: SymBand,
    /// `m` by diagonals, for the many `M x` products of the banded solver.
    pub(super) mm: BandMul,
    pub(super) free: Vec<usize>,
    /// `Some(free[0])` when the free DOFs are consecutive (`free[i] = free[0] + i`).
    pub(super) free_offset: Option<usize>,
    pub(super) sigma: f64,
    /// The factor of `K + σM` (`fast.f`) with what its fast solves need: paired rows for the
    /// single (unrefined) Lanczos solves, interleaved right-hand sides for the refined step.
    pub(super) fast: PairSolve,
    pub(super) refine: usize,
}

pub(super) fn prepare(link: &Link) -> Result<Prepared<'_>, ModalError> {
    prepare_with(link, None).map(|(p, _)| p)
}

/// The shift σ of [`prepare`] before any raise: `min EI / (m_total L³)`.
pub(super) fn base_shift(link: &Link) -> f64 {
    let ei_min = link
        .elements()
        .iter()
        .map(|e| e.section.ei())
        .fold(f64::INFINITY, f64::min);
    let len = link.length();
    ei_min / (link.total_mass() * len * len * len)
}

/// [`prepare`], and with `sturm = Some(s)` the number of eigenvalues `ω² < s` (the inertia of
/// `K − sM`), eliminated in the same loop as the first factor.
pub(super) fn prepare_with(
    link: &Link,
    sturm: Option<f64>,
) -> Result<(Prepared<'_>, Option<usize>), ModalError> {
    let (k, m, free) = link.reduced();
    if free.is_empty() {
        return Err(ModalError::NoFreeDofs);
    }
    // M must be positive definite: a zero diagonal or a collapsing pivot is a massless DOF.
    if let Some(i) = m.rows.iter().position(|r| !positive(r[3])) {
        return Err(ModalError::SingularMass { dof: free[i] });
    }
    let mut sigma = base_shift(link);
    if !(1e-200..=1e200).contains(&sigma) {
        return Err(ModalError::Unscalable { shift: sigma });
    }
    // The factor of M (only to check it is positive definite, kept as a streaming elimination)
    // and the Sturm count run in the loop of the first factor of K + σM: independent
    // elimination chains that overlap.
    let (first, (ratio, i), below) = band::factor_with_checks(&k, &m, sigma, sturm);
    let mut first = Some(first);
    if !positive(ratio - 1e-12) {
        return Err(ModalError::SingularMass { dof: free[i] });
    }
    // Near a free end the pivots of K + σM are σ·(segment mass) computed as differences of
    // EI/l³-sized numbers; on very fine meshes round-off can make them negative. Raise σ until
    // the factor is positive definite (refinement in `solve` repairs the factor's accuracy).
    let mut tries = 0;
    let a = loop {
        let (a, neg) = first
            .take()
            .unwrap_or_else(|| BandLdlt::factor(&k, Some((sigma, &m))));
        let bad = a
            .rows
            .iter()
            .position(|r| !positive(r[3]) || !r[3].is_finite());
        match bad {
            None if neg == 0 => break a,
            _ if tries < 6 => {
                sigma *= 10.0;
                tries += 1;
            }
            _ => {
                return Err(ModalError::NotPositiveDefinite {
                    dof: free[bad.unwrap_or(0)],
                });
            }
        }
    };
    Ok((
        Prepared {
            link,
            k,
            mm: BandMul::new(&m),
            m,
            free_offset: free
                .iter()
                .enumerate()
                .all(|(i, &g)| g == free[0] + i)
                .then_some(free[0]),
            free,
            sigma,
            fast: PairSolve::new(a),
            // The plain factor keeps ω₁ to ~1e-13 up to a few thousand elements (its error grows
            // like ε² n⁷ through rough components of the solves, faster near free ends); where
            // `solve_many` is used, two preconditioned CG iterations follow the factor's solve
            // (measured at n = 10 000: ω₁ to ~1e-15, free-free rigid modes rigid to ~2e-7; one
            // iteration leaves 1e-12 and 1.4e-6).
            refine: 2,
        },
        below,
    ))
}

/// `x > 0`, false for NaN.
pub(super) fn positive(x: f64) -> bool {
    x > 0.0
}

pub(super) fn check_count(requested: usize, available: usize) -> Result<usize, ModalError> {
    if requested == 0 || requested > available {
        Err(ModalError::BadModeCount {
            requested,
            available,
        })
    } else {
        Ok(requested)
    }
}

/// `x += α p`, returning `(max |α p|, max |x|)` (NaN ignored, as by `f64::max`), with four
/// independent running maxima: a single one is a dependent chain through every element.
pub(super) fn add_scaled_and_max(x: &mut [f64], alpha: f64, p: &[f64]) -> (f64, f64) {
    let n = x.len().min(p.len());
    let (x, p) = (&mut x[..n], &p[..n]);
    let mut dm = [0.0f64; 4];
    let mut xm = [0.0f64; 4];
    let mx = |m: f64, a: f64| if a > m { a } else { m };
    let mut xc = x.chunks_exact_mut(4);
    let mut pc = p.chunks_exact(4);
    for (xs, ps) in (&mut xc).zip(&mut pc) {
        for l in 0..4 {
            let d = alpha * ps[l];
            xs[l] += d;
            dm[l] = mx(dm[l], d.abs());
            xm[l] = mx(xm[l], xs[l].abs());
        }
    }
    for (xi, pi) in xc.into_remainder().iter_mut().zip(pc.remainder()) {
        let d = alpha * pi;
        *xi += d;
        dm[0] = mx(dm[0], d.abs());
        xm[0] = mx(xm[0], xi.abs());
    }
    (
        mx(mx(dm[0], dm[1]), mx(dm[2], dm[3])),
        mx(mx(xm[0], xm[1]), mx(xm[2], xm[3])),
    )
}

/// `aᵀ b` with eight independent partial sums: a single running sum is one dependent add per
/// element (latency-bound, no SIMD), the dominant cost of the Gram–Schmidt passes.
pub(super) fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; 8];
    let (ac, bc) = (a.chunks_exact(8), b.chunks_exact(8));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for l in 0..8 {
            acc[l] += x[l] * y[l];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ar.iter().zip(br) {
        tail += x * y;
    }
    ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7])) + tail
}

impl Prepared<'_> {
    /// `out = (K + σM) x` with `K` in its deformation form; `full` (zero off the free DOFs) and
    /// `kf` are scratch of length `n_dofs`.
    pub(super) fn apply_shifted(
        &self,
        x: &[f64],
        out: &mut [f64],
        full: &mut [f64],
        kf: &mut [f64],
    ) {
        let n = x.len();
        let sigma = self.sigma;
        self.mm.mul_vec(x, out);
        if let Some(off) = self.free_offset {
            full[off..off + n].copy_from_slice(x);
            self.link.apply_stiffness_unchecked(full, kf);
            for (o, &ki) in out.iter_mut().zip(&kf[off..off + n]) {
                *o = ki + sigma * *o;
            }
        } else {
            for (&g, &xi) in self.free.iter().zip(x) {
                full[g] = xi;
            }
            self.link.apply_stiffness_unchecked(full, kf);
            for (o, &g) in out.iter_mut().zip(&self.free) {
                *o = kf[g] + sigma * *o;
            }
        }
    }

    /// `x ← (K + σM)⁻¹ x` for every vector of `xs` by conjugate gradients on the
    /// deformation-form operator `K + σM` ([`Self::apply_shifted`]), preconditioned by the banded
    /// factor `P` of the assembled matrices: `x₀ = P⁻¹ b`, then `self.refine` CG iterations, each
    /// one operator application and (but the last) one banded solve; the banded solves of all
    /// vectors are done together ([`PairSolve::solve_many`]). A vector leaves once its update is
    /// at round-off. The factor's error (cancellation in the assembled `K` on fine meshes) is
    /// what the iterations remove; CG does it with fewer solves than stationary refinement
    /// `x ← x + P⁻¹ (b − A x)` (two iterations leave ω₁ at n = 10 000 at ~1e-15 where three
    /// refinement steps left 2e-11, measured).
    pub(super) fn solve_many(&self, xs: &mut [Vec<f64>]) {
        let n = self.free.len();
        let nd = self.link.n_dofs();
        let count = xs.len();
        let mut scratch = Vec::new();
        let mut full = std::vec![0.0; nd];
        let mut kf = std::vec![0.0; nd];
        let solve_all = |vs: &mut [Vec<f64>], active: &[usize], scratch: &mut Vec<f64>| {
            let mut views: Vec<&mut [f64]> = vs
                .iter_mut()
                .enumerate()
                .filter(|(v, _)| active.contains(v))
                .map(|(_, r)| r.as_mut_slice())
                .collect();
            self.fast.solve_many(&mut views, scratch);
        };
        let mut active: Vec<usize> = (0..count).collect();
        // r = b, x₀ = P⁻¹ b, r ← b − A x₀, z = P⁻¹ r, p = z.
        let mut r: Vec<Vec<f64>> = xs.to_vec();
        solve_all(xs, &active, &mut scratch);
        // `z` holds A p during an iteration and the preconditioned residual after it.
        let mut z = std::vec![std::vec![0.0; n]; count];
        for v in 0..count {
            self.apply_shifted(&xs[v], &mut z[v], &mut full, &mut kf);
            for (ri, ai) in r[v].iter_mut().zip(&z[v]) {
                *ri -= ai;
            }
            z[v].copy_from_slice(&r[v]);
        }
        solve_all(&mut z, &active, &mut scratch);
        let mut rho: Vec<f64> = (0..count).map(|v| dot(&r[v], &z[v])).collect();
        // p = z₀; `z` takes over the (overwritten before use) buffers allocated for `p`.
        let mut p = std::vec![std::vec![0.0; n]; count];
        core::mem::swap(&mut p, &mut z);
        for it in 0..self.refine {
            let last = it + 1 == self.refine;
            for &v in &active {
                self.apply_shifted(&p[v], &mut z[v], &mut full, &mut kf);
            }
            active.retain(|&v| {
                let pq = dot(&p[v], &z[v]);
                if !(positive(pq) && positive(rho[v])) {
                    // Residual already zero (or the operator lost definiteness to round-off).
                    return false;
                }
                let alpha = rho[v] / pq;
                let (dmax, xmax) = add_scaled_and_max(&mut xs[v], alpha, &p[v]);
                if !last {
                    for (ri, ai) in r[v].iter_mut().zip(&z[v]) {
                        *ri -= alpha * ai;
                    }
                }
                dmax > 1e-15 * xmax
            });
            if last || active.is_empty() {
                break;
            }
            for &v in &active {
                z[v].copy_from_slice(&r[v]);
            }
            solve_all(&mut z, &active, &mut scratch);
            for &v in &active {
                let rho_new = dot(&r[v], &z[v]);
                let beta = rho_new / rho[v];
                rho[v] = rho_new;
                for (pi, zi) in p[v].iter_mut().zip(&z[v]) {
                    *pi = zi + beta * *pi;
                }
            }
        }
    }

    pub(super) fn expand(&self, x: &[f64]) -> Vec<f64> {
        let mut full = std::vec![0.0; self.link.n_dofs()];
        for (&g, &v) in self.free.iter().zip(x) {
            full[g] = v;
        }
        full
    }

    /// M-normalises a reduced vector, expands it to all DOFs, fixes its sign and returns
    /// `(ω, shape)`; `rigid` forces ω = 0.
    pub(super) fn finish(&self, x: &mut [f64], rigid: bool, mx: &mut [f64]) -> (f64, Vec<f64>) {
        self.mm.mul_vec(x, mx);
        let s = 1.0 / dot(x, mx).sqrt();
        x.iter_mut().for_each(|v| *v *= s);
        let mut full = self.expand(x);
        let lam = self.link.energy_form_unchecked(&full, &full);
        let omega = if rigid || lam <= 1e-8 * self.sigma {
            0.0
        } else {
            lam.sqrt()
        };
        fix_sign(&mut full);
        (omega, full)
    }
}

/// Largest-magnitude deflection entry positive (the [`ModalModel`] convention).
pub(super) fn fix_sign(full: &mut [f64]) {
    let mut best = 0.0f64;
    for w in full.iter().step_by(2) {
        if w.abs() > best.abs() {
            best = *w;
        }
    }
    if best < 0.0 {
        full.iter_mut().for_each(|v| *v = -*v);
    }
}

pub(super) fn assemble_model(link: &Link, mut modes: Vec<(f64, Vec<f64>)>) -> ModalModel {
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (omega, shapes) = modes.into_iter().unzip();
    ModalModel {
        omega,
        shapes,
        node_x: link.node_x().to_vec(),
    }
}
