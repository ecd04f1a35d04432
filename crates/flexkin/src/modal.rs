//! Modal analysis of a link: the generalised symmetric-definite eigenproblem `K X = ω² M X`
//! (paper eq. 24–31, 39) on the free DOFs of a [`Link`], returned as a [`ModalModel`].
//!
//! Two solvers, one method of reduction (docs/design.md §2):
//!
//! * Both factor the **shifted stiffness** `A = K + σM = L D Lᵀ` (banded, `O(n)`), never `M`: the
//!   usual `M`-Cholesky reduction works with `L_M⁻¹ K L_M⁻ᵀ`, whose spectrum spans ~n⁴ and whose
//!   lowest eigenvalues drown in round-off on fine meshes (at n = 1000 it returns a negative ω₁²).
//!   Inverting the spectrum, `M x = μ A x` with `μ = 1/(ω² + σ)`, puts the lowest modes at the
//!   top where they are resolved to machine precision. The shift `σ = min EI / (m_total L³)` (of
//!   the order of ω₁², below it) makes `A` positive definite even when `K` is singular
//!   (free-free, pinned-free): rigid-body modes then sit at `μ = 1/σ` and are reported with
//!   `ω = 0` exactly.
//! * [`solve_dense`] forms `C = D^{-½} L⁻¹ M L⁻ᵀ D^{-½}` (with banded triangular solves, `O(n²)`)
//!   and diagonalises it with faer's symmetric eigensolver (`O(n³)`): every mode. When only a
//!   few modes of a larger matrix are asked for (`k ≤ n/4`, `n ≥ 40` free DOFs) it runs Lanczos
//!   on the dense `C` instead (`O(n²)` per step, a few dozen steps), with the Sturm check below;
//!   if that check finds a missed (repeated) eigenvalue, the full decomposition takes over.
//! * [`solve_banded`] finds only the first `k` modes in `O(n k²)`: shift-invert block Lanczos on
//!   `A⁻¹ M` in the `M` inner product with full reorthogonalisation (one Gram–Schmidt pass, a
//!   second only where the first cancelled, the DGKS criterion; each Lanczos vector first loses
//!   its components along the recurrence's own recent columns, so one full pass suffices), a
//!   Sturm (inertia) check that
//!   no mode below the k-th was missed (a single Lanczos vector cannot see a repeated eigenvalue,
//!   e.g. the two rigid modes of a free-free link; the block size grows if one was), and a final
//!   Rayleigh–Ritz step on `(K, M)`. Above 2000 elements ([`nested`]) it starts from the modes of
//!   a mesh about 250 elements coarse on a subset of the nodes — the Galerkin projection of the
//!   fine model, so its prolonged modes are already within its discretisation error — and needs
//!   one step of blocked subspace iteration (one preconditioned CG step per vector) and a
//!   Rayleigh–Ritz step, accepted by Temple's bound on each residual and a Sturm count; if that
//!   does not verify (or more than 7 modes are asked for), one subspace-iteration step with
//!   *refined* solves after fine-mesh Lanczos (below).
//!
//! In both, ω² of each returned mode is the Rayleigh quotient of its shape with the strain energy
//! evaluated from element deformations ([`Link::energy_form`]), which keeps the low frequencies
//! exact on fine meshes where `xᵀ K x` through the assembled `K` loses digits to cancellation.
//!
//! Round-off on fine meshes. The assembled `K` has entries ~`EI/l³` while a smooth mode's energy
//! is ~`EI/L³`: the factor of `K + σM` injects rough components of relative size ~ε n³ into each
//! solve, which shift ω₁ by ~ε² n⁷ (3.8e-7 at n = 10 000). The refined solves remove them:
//! conjugate gradients on `K + σM` with `K` in its deformation form ([`Link::apply_stiffness`]),
//! preconditioned by the banded factor (ω₁ to ~1e-15 at n = 10 000 after two iterations). Near a
//! *free end* the pivots are σ·(segment mass) computed as differences of
//! `EI/l³`-sized numbers; σ is raised tenfold until the factor is positive definite, and on the
//! single-mesh (Lanczos) path rigid mode shapes keep a measured relative contamination of ~4e-10
//! (n = 100), 1.5e-7 (n = 1000) for free-free (9e-6 at n = 10 000, ~4e-4 pinned-free, before the
//! nested iteration took over there). The nested iteration uses the factor only as a
//! preconditioner of corrections, so its rigid modes stay rigid (2e-13 free-free, 4e-14
//! pinned-free at n = 10 000, measured) and its frequencies carry no factor round-off.

mod band;
mod nested;

use crate::fem::{FemError, Link, SymBand};
use band::{BandLdlt, BandMul, PairSolve};
use core::fmt;
use faer::{MatRef, Side};
use std::vec::Vec;

/// The modes of one link: natural frequencies and mass-normalised mode shapes expanded to every
/// nodal DOF of the link (constrained DOFs hold exactly 0).
///
/// DOF layout (crate docs): for node `j` (0 = root), entry `2j` is the deflection `w_j` in m
/// along the link frame's +z, entry `2j + 1` the slope `θ_j` in rad. Shapes are normalised so that
/// `Xᵀ M X = I` (units: m·kg^-½ for deflection rows, rad·kg^-½ for slope rows); the sign of each
/// mode is fixed so that its largest-magnitude deflection entry is positive.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalModel {
    /// Circular natural frequencies ω_k in rad/s, ascending. Rigid-body modes are reported as
    /// exactly `0.0`, never NaN.
    pub omega: Vec<f64>,
    /// `shapes[k]` is mode `k` over all `2 (n + 1)` nodal DOFs.
    pub shapes: Vec<Vec<f64>>,
    /// Node positions `x_j` along the undeformed link from the root, in m (`n + 1` entries).
    pub node_x: Vec<f64>,
}

impl ModalModel {
    /// Number of modes held.
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    /// Number of nodes (`n_elements + 1`).
    pub fn n_nodes(&self) -> usize {
        self.node_x.len()
    }

    /// Natural frequencies in Hz (`ω / 2π`, paper eq. 32), ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega
            .iter()
            .map(|w| w / (2.0 * core::f64::consts::PI))
            .collect()
    }

    /// Mode `k` over all nodal DOFs (see the layout above).
    pub fn shape(&self, k: usize) -> &[f64] {
        &self.shapes[k]
    }

    /// Deflection entry of mode `k` at node `j`.
    pub fn deflection(&self, k: usize, j: usize) -> f64 {
        self.shapes[k][2 * j]
    }

    /// Slope entry of mode `k` at node `j`.
    pub fn slope(&self, k: usize, j: usize) -> f64 {
        self.shapes[k][2 * j + 1]
    }

    /// The same modes described relative to another reference line (docs/design.md §4, §6).
    ///
    /// A mode shape is computed in the link's *undeformed* frame; what a sensor sees, and what the
    /// Delta's kinematics need, is the deformation relative to a line attached to the deformed
    /// link: the **root tangent** (the paper's base frame: `w(0) = θ(0) = 0` by construction) or
    /// the **chord** root→tip (`w(0) = w(L) = 0`). Subtracting that line's rigid motion from every
    /// mode gives, per node `j` at `x_j` (`L` = link length):
    ///
    /// * root tangent: `w̃_j = w_j − w_0 − θ_0 x_j`, `θ̃_j = θ_j − θ_0`;
    /// * chord: `w̃_j = w_j − w_0 − (w_n − w_0) x_j / L`, `θ̃_j = θ_j − (w_n − w_0) / L`.
    ///
    /// For a clamped-free model the root-tangent description is the identity; a pinned-pinned
    /// first mode `sin(πx/L)` seen from its root tangent has tip deflection / tip slope `L/2`
    /// (not the clamped-free `0.7265 L`). Frequencies are unchanged; the shapes are no longer
    /// mass-normalised (rigid-body modes become exactly zero) — they are kinematic patterns for
    /// gain design, not a modal basis.
    pub fn relative_to(&self, line: ReferenceLine) -> ModalModel {
        let n = self.node_x.len();
        let (x0, xl) = (self.node_x[0], self.node_x[n - 1]);
        let length = xl - x0;
        let shapes = self
            .shapes
            .iter()
            .map(|s| {
                let (w0, t0, wn) = (s[0], s[1], s[2 * (n - 1)]);
                let (offset, rot) = match line {
                    ReferenceLine::Undeformed => (0.0, 0.0),
                    ReferenceLine::RootTangent => (w0, t0),
                    ReferenceLine::Chord => (w0, (wn - w0) / length),
                };
                let mut out = s.clone();
                for (j, &x) in self.node_x.iter().enumerate() {
                    out[2 * j] = s[2 * j] - offset - rot * (x - x0);
                    out[2 * j + 1] = s[2 * j + 1] - rot;
                }
                out
            })
            .collect();
        ModalModel {
            omega: self.omega.clone(),
            shapes,
            node_x: self.node_x.clone(),
        }
    }
}

/// The line a link's deformation is measured from (docs/design.md §4).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceLine {
    /// The undeformed link axis of the FEM model (the modal solution as computed).
    Undeformed,
    /// The tangent of the deformed link at its root (the paper's base frame).
    RootTangent,
    /// The straight line from the deformed link's root to its tip.
    Chord,
}

/// Errors of the modal solvers.
#[derive(Clone, Debug, PartialEq)]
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

/// Rigid-body test on the inverted spectrum: `μ σ = σ / (ω² + σ) ≥ 1 − 1e-8` means
/// `ω² ≤ 1e-8 σ`, far below any flexible mode for the shift chosen in [`prepare`].
const RIGID_MU_SIGMA: f64 = 1.0 - 1e-8;

/// The reduced problem, the shift and the factor of `K + σM`.
struct Prepared<'a> {
    link: &'a Link,
    k: SymBand,
    m: SymBand,
    /// `m` by diagonals, for the many `M x` products of the banded solver.
    mm: BandMul,
    free: Vec<usize>,
    /// `Some(free[0])` when the free DOFs are consecutive (`free[i] = free[0] + i`).
    free_offset: Option<usize>,
    sigma: f64,
    /// The factor of `K + σM` (`fast.f`) with what its fast solves need: paired rows for the
    /// single (unrefined) Lanczos solves, interleaved right-hand sides for the refined step.
    fast: PairSolve,
    refine: usize,
}

fn prepare(link: &Link) -> Result<Prepared<'_>, ModalError> {
    prepare_with(link, None).map(|(p, _)| p)
}

/// The shift σ of [`prepare`] before any raise: `min EI / (m_total L³)`.
fn base_shift(link: &Link) -> f64 {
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
fn prepare_with(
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
fn positive(x: f64) -> bool {
    x > 0.0
}

fn check_count(requested: usize, available: usize) -> Result<usize, ModalError> {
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
fn add_scaled_and_max(x: &mut [f64], alpha: f64, p: &[f64]) -> (f64, f64) {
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
fn dot(a: &[f64], b: &[f64]) -> f64 {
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
    fn apply_shifted(&self, x: &[f64], out: &mut [f64], full: &mut [f64], kf: &mut [f64]) {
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
    fn solve_many(&self, xs: &mut [Vec<f64>]) {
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

    fn expand(&self, x: &[f64]) -> Vec<f64> {
        let mut full = std::vec![0.0; self.link.n_dofs()];
        for (&g, &v) in self.free.iter().zip(x) {
            full[g] = v;
        }
        full
    }

    /// M-normalises a reduced vector, expands it to all DOFs, fixes its sign and returns
    /// `(ω, shape)`; `rigid` forces ω = 0.
    fn finish(&self, x: &mut [f64], rigid: bool, mx: &mut [f64]) -> (f64, Vec<f64>) {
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
fn fix_sign(full: &mut [f64]) {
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

fn assemble_model(link: &Link, mut modes: Vec<(f64, Vec<f64>)>) -> ModalModel {
    modes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (omega, shapes) = modes.into_iter().unzip();
    ModalModel {
        omega,
        shapes,
        node_x: link.node_x().to_vec(),
    }
}

/// Symmetric eigen-decomposition of a small dense matrix (column-major `n × n`, lower triangle
/// read): eigenvalues ascending and eigenvectors column-major.
fn sym_eig(a: &[f64], n: usize) -> Result<(Vec<f64>, Vec<f64>), ModalError> {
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

/// All modes (or the first `n_modes`) of `link` by the dense reduction described in the module
/// docs. Frequencies ascending in rad/s, shapes mass-normalised over all nodal DOFs (constrained
/// DOFs 0), rigid-body modes with ω = 0 exactly. `O(n³)`; prefer [`solve_banded`] for a few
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

/// Above this many elements the banded path needs refined solves (module docs), and tries the
/// nested iteration of [`nested`] before fine-mesh Lanczos.
const REFINED_MIN_ELEMENTS: usize = 2000;

/// Smallest reduced dimension at which [`solve_dense`] looks for a few modes by Lanczos.
const DENSE_KRYLOV_MIN: usize = 40;

/// `y = C x` for a symmetric column-major `n × n` matrix.
fn sym_matvec(c: &[f64], x: &[f64], y: &mut [f64]) {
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
fn dense_krylov(c: &[f64], n: usize, k: usize) -> Result<Option<KrylovOut>, ModalError> {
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

/// Small deterministic pseudo-random generator for Lanczos start vectors (reproducible runs).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    }
}

/// Krylov basis in the M inner product, column-major, with `W = M V` kept alongside.
struct Basis {
    n: usize,
    v: Vec<f64>,
    w: Vec<f64>,
}

impl Basis {
    fn cols(&self) -> usize {
        self.v.len() / self.n
    }
    fn col(&self, j: usize) -> &[f64] {
        &self.v[j * self.n..(j + 1) * self.n]
    }

    /// One Gram–Schmidt pass of `r` against every column (M inner product), a second only if
    /// the first cancelled more than half of `r`'s M-norm squared (Daniel–Gragg–Kaufman–Stewart
    /// criterion: one pass is then already orthogonal to working precision). The coefficients are
    /// added to `h`; on return `u = M r` and the result is `‖r‖_M`.
    fn orthogonalise(&self, r: &mut [f64], h: &mut [f64], mm: &BandMul, u: &mut [f64]) -> f64 {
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
    fn orthogonalise_lanczos(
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
    fn push(&mut self, r: &[f64], u: &[f64], beta: f64) {
        let s = 1.0 / beta;
        self.v.extend(r.iter().map(|x| x * s));
        self.w.extend(u.iter().map(|x| x * s));
    }
}

/// Result of one block-Lanczos run: Ritz values θ (descending) and reduced Ritz vectors.
struct KrylovOut {
    theta: Vec<f64>,
    vectors: Vec<Vec<f64>>,
}

/// Passes of each random start vector through the operator: each damps the mesh-scale modes by
/// their inverted eigenvalue, for the price of one solve. Measured Lanczos steps for 5 modes
/// (clamped-free / free-free): one pass 12 / 12 at n = 1000 and 13 / 12 at n = 10 000; two
/// passes 11 / 11 and 12 / 11; three passes 11 / 11 and 11 / 11.
const START_PASSES: usize = 3;

/// Block Lanczos for the top `k` Ritz pairs of `A⁻¹ M` with start block size `b`; the returned
/// vectors are the Ritz vectors `x`, or their products `M x` with `m_products` (formed from the
/// kept `W = M V` at the same cost, for the refined step that starts from `M x`).
fn krylov(p: &Prepared<'_>, k: usize, b: usize, m_products: bool) -> Result<KrylovOut, ModalError> {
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
fn ritz(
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

/// A vector's element deformations `[θ0 − ψ, θ1 − ψ]` (`ψ` the chord slope) and end moments
/// `EI/l [4 d0 + 2 d1, 2 d0 + 4 d1]`, with its full nodal form for the springs to ground: the
/// parts of [`Link::energy_form`], so that `aᵀ K b = Σ_e d_a · m_b + springs`.
struct Strain {
    d: Vec<[f64; 2]>,
    m: Vec<[f64; 2]>,
    full: Vec<f64>,
}

impl Strain {
    fn new(p: &Prepared<'_>, x: &[f64]) -> Self {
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
    fn energy(&self, b: &Strain, link: &Link) -> f64 {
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
fn rayleigh_ritz(p: &Prepared<'_>, vectors: &[Vec<f64>]) -> Result<Vec<Vec<f64>>, ModalError> {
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
    // Cholesky of the small mass matrix (≈ I), then the standard problem.
    let mut l = std::vec![0.0; k * k];
    for j in 0..k {
        let mut d = mr[j * k + j];
        for q in 0..j {
            d -= l[q * k + j] * l[q * k + j];
        }
        if !positive(d) {
            return Err(ModalError::NotConverged { basis: k });
        }
        let d = d.sqrt();
        l[j * k + j] = d;
        for i in j + 1..k {
            let mut s = mr[j * k + i];
            for q in 0..j {
                s -= l[q * k + i] * l[q * k + j];
            }
            l[j * k + i] = s / d;
        }
    }
    // C = L⁻¹ Kr L⁻ᵀ: full symmetric Kr first.
    let mut c = std::vec![0.0; k * k];
    for j in 0..k {
        for i in 0..k {
            c[j * k + i] = if i >= j { kr[j * k + i] } else { kr[i * k + j] };
        }
    }
    let lsolve = |col: &mut [f64]| {
        for i in 0..k {
            let mut s = col[i];
            for q in 0..i {
                s -= l[q * k + i] * col[q];
            }
            col[i] = s / l[i * k + i];
        }
    };
    for j in 0..k {
        lsolve(&mut c[j * k..(j + 1) * k]);
    }
    let mut ct = std::vec![0.0; k * k];
    for j in 0..k {
        for i in 0..k {
            ct[j * k + i] = c[i * k + j];
        }
    }
    for j in 0..k {
        lsolve(&mut ct[j * k..(j + 1) * k]);
    }
    let (_, mut z) = sym_eig(&ct, k)?;
    // z ← L⁻ᵀ z
    for col in z.chunks_exact_mut(k) {
        for i in (0..k).rev() {
            let mut s = col[i];
            for q in i + 1..k {
                s -= l[i * k + q] * col[q];
            }
            col[i] = s / l[i * k + i];
        }
    }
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
fn lanczos(p: &Prepared<'_>, k: usize) -> Result<Vec<(f64, Vec<f64>)>, ModalError> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fem::{Boundary, Section};

    fn link(n: usize, bc: Boundary) -> Link {
        let sec = Section::rectangular(71e9, 2740.0, 0.015, 0.003).unwrap();
        Link::uniform(0.4, sec, n, bc).unwrap()
    }

    fn vectors(n: usize, count: usize) -> Vec<Vec<f64>> {
        let mut rng = Lcg(42);
        (0..count)
            .map(|_| (0..n).map(|_| rng.next()).collect())
            .collect()
    }

    /// The interleaved banded solve equals one `PairSolve::solve_rows` per column bit for bit, for
    /// every group size and for tiny systems (the single solve is what every modal test checks).
    #[test]
    fn interleaved_solves_equal_single_solves() {
        for (n_el, bc) in [(2usize, Boundary::ClampedFree), (300, Boundary::FreeFree)] {
            let l = link(n_el, bc);
            let p = prepare(&l).unwrap();
            let n = p.free.len();
            let mut scratch = Vec::new();
            for count in 1..=9 {
                let rhs = vectors(n, count);
                let mut many = rhs.clone();
                let mut views: Vec<&mut [f64]> =
                    many.iter_mut().map(|x| x.as_mut_slice()).collect();
                p.fast.solve_many(&mut views, &mut scratch);
                for (x, b) in many.iter().zip(&rhs) {
                    let mut single = b.clone();
                    p.fast.solve_rows(&mut single);
                    assert_eq!(x, &single, "n {n}, {count} vectors");
                }
            }
        }
    }

    /// The paired solve of the Lanczos iteration and the row-by-row solve with `D⁻¹` multiplied
    /// agree with the factor's plain solve to round-off
    /// (both are the same factor's triangular solves, reassociated), for odd and even orders.
    #[test]
    fn paired_solve_agrees_with_row_by_row_solve() {
        for (n_el, bc) in [
            (3usize, Boundary::ClampedFree),
            (4, Boundary::PinnedFree),
            (5, Boundary::PinnedFree),
            (300, Boundary::ClampedFree),
            (301, Boundary::PinnedFree),
            (2000, Boundary::FreeFree),
        ] {
            let l = link(n_el, bc);
            let p = prepare(&l).unwrap();
            let n = p.free.len();
            for b in vectors(n, 3) {
                let (mut x1, mut x2, mut x3) = (b.clone(), b.clone(), b.clone());
                p.fast.f.solve_in_place(&mut x1);
                p.fast.solve_in_place(&mut x2);
                p.fast.solve_rows(&mut x3);
                let scale = x1.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                for x in [&x2, &x3] {
                    let err = x1
                        .iter()
                        .zip(x)
                        .fold(0.0f64, |s, (a, c)| s.max((a - c).abs()));
                    assert!(err <= 1e-12 * scale, "n {n}: {err:e} of {scale:e}");
                    assert!(x.iter().all(|v| v.is_finite()));
                }
            }
        }
    }

    /// The factor with its rows from 3 on written out equals the general banded elimination
    /// (the loop every row used to go through) bit for bit, including the inertia count of an
    /// indefinite shift.
    #[test]
    fn unrolled_factor_equals_general_elimination() {
        fn general(a: &SymBand, shift: f64, b: &SymBand) -> (Vec<[f64; 4]>, usize) {
            let n = a.dim();
            let mut rows = a.rows.clone();
            for (r, br) in rows.iter_mut().zip(&b.rows) {
                for (x, y) in r.iter_mut().zip(br) {
                    *x += shift * y;
                }
            }
            let mut negatives = 0;
            for i in 0..n {
                let lo = i.saturating_sub(3);
                for j in lo..i {
                    let mut s = rows[i][3 - (i - j)];
                    for k in lo..j {
                        s -= rows[i][3 - (i - k)] * rows[k][3] * rows[j][3 - (j - k)];
                    }
                    rows[i][3 - (i - j)] = s / rows[j][3];
                }
                let mut d = rows[i][3];
                for k in lo..i {
                    let l = rows[i][3 - (i - k)];
                    d -= l * l * rows[k][3];
                }
                if d < 0.0 {
                    negatives += 1;
                }
                if d == 0.0 {
                    d = f64::MIN_POSITIVE;
                }
                rows[i][3] = d;
            }
            (rows, negatives)
        }
        for (n_el, bc) in [
            (1usize, Boundary::ClampedFree),
            (2, Boundary::PinnedFree),
            (200, Boundary::FreeFree),
        ] {
            let l = link(n_el, bc);
            let (k, m, _) = l.reduced();
            for shift in [0.0, 1e3, -1e7] {
                let (f, neg) = BandLdlt::factor(&k, Some((shift, &m)));
                let (rows, neg_ref) = general(&k, shift, &m);
                assert_eq!(f.rows, rows, "n_el {n_el}, shift {shift}");
                assert_eq!(neg, neg_ref);
                // The fused factor: the stored factor of K + σM and the two streaming
                // eliminations (of M: smallest pivot ratio; of K − sM: negative pivots) equal
                // the general loop's.
                let sturm = -shift;
                let ((fa, na), (ratio, at), below) =
                    band::factor_with_checks(&k, &m, shift, Some(sturm));
                assert_eq!((fa.rows, na), (f.rows.clone(), neg), "fused, shift {shift}");
                let (fm, _) = general(&m, 0.0, &k);
                let (ratio_ref, at_ref) = fm
                    .iter()
                    .zip(&m.rows)
                    .enumerate()
                    .map(|(i, (r, o))| (r[3] / o[3], i))
                    .fold((f64::INFINITY, 0), |b, x| if x.0 < b.0 { x } else { b });
                assert_eq!((ratio, at), (ratio_ref, at_ref), "mass check, n_el {n_el}");
                let (_, below_ref) = general(&k, -sturm, &m);
                assert_eq!(below, Some(below_ref), "Sturm count, shift {sturm}");
                assert_eq!(band::factor_with_checks(&k, &m, shift, None).2, None);
                if shift < 0.0 && n_el == 200 {
                    assert!(neg > 0, "the indefinite case must count negative pivots");
                }
            }
        }
    }

    /// The refined multi-vector solve equals the same solve of each vector alone bit for bit
    /// (including a zero right-hand side, which leaves at once), and it converges to the
    /// solution of the deformation-form system: more CG iterations agree with it to the
    /// accuracy the two iterations reach, and its residual is far below the factor's own.
    #[test]
    fn refined_many_equals_refined_single() {
        let l = link(2500, Boundary::FreeFree);
        let mut p = prepare(&l).unwrap();
        let n = p.free.len();
        let mut xs = vectors(n, 5);
        xs[2].iter_mut().for_each(|v| *v = 0.0);
        let mut many = xs.clone();
        p.solve_many(&mut many);
        for (x, b) in many.iter().zip(&xs) {
            let mut single = std::vec![b.clone()];
            p.solve_many(&mut single);
            assert_eq!(x, &single[0]);
        }
        assert!(many[2].iter().all(|&v| v == 0.0));
        let two = many;
        p.refine = 40;
        let mut conv = xs.clone();
        p.solve_many(&mut conv);
        let maxdiff = |a: &[f64], b: &[f64]| {
            a.iter()
                .zip(b)
                .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()))
        };
        for v in [0usize, 1, 3, 4] {
            let scale = conv[v].iter().fold(0.0f64, |s, x| s.max(x.abs()));
            let mut plain = xs[v].clone();
            p.fast.solve_rows(&mut plain);
            let (d_plain, d_two) = (
                maxdiff(&plain, &conv[v]) / scale,
                maxdiff(&two[v], &conv[v]) / scale,
            );
            // (The residual b − A x is no measure here: evaluating A x cancels ~1e-3 of b.)
            assert!(
                d_plain > 1e-3 && d_two < 1e-7,
                "vector {v}: plain {d_plain:e}, two {d_two:e}"
            );
        }
    }

    /// The blocked M-product of the nested iteration equals the single-vector one column by
    /// column (to round-off: the interior rows sum in another order), edges and tiny orders
    /// included.
    #[test]
    fn blocked_mass_product_equals_single_products() {
        for n_el in [2usize, 3, 50] {
            let l = link(n_el, Boundary::PinnedPinned);
            let (_, m, _) = l.reduced();
            let mm = BandMul::new(&m);
            let n = m.dim();
            let cols = vectors(n, 6);
            let block: Vec<[f64; 6]> = (0..n)
                .map(|i| core::array::from_fn(|j| cols[j][i]))
                .collect();
            let mut out = std::vec![[0.0; 6]; n];
            mm.mul_block(&block, &mut out);
            let mut y = std::vec![0.0; n];
            for (j, c) in cols.iter().enumerate() {
                mm.mul_vec(c, &mut y);
                let scale = y.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                for i in 0..n {
                    assert!((out[i][j] - y[i]).abs() <= 1e-14 * scale, "n {n}, row {i}");
                }
            }
        }
    }

    /// A non-uniform link with everything the coarse mesh must keep as nodes: three sections,
    /// element lengths that vary, point masses, a spring and an interior support (custom DOFs).
    pub(super) fn featured_link() -> Link {
        use crate::fem::Element;
        let els: Vec<Element> = (0..2400)
            .map(|i| Element {
                length: 0.001 + 1e-5 * (i % 7) as f64,
                section: match i {
                    0..=802 => Section::new(1.0, 0.2).unwrap(),
                    803..=1706 => Section::new(2.5, 0.35).unwrap(),
                    _ => Section::new(0.7, 0.1).unwrap(),
                },
            })
            .collect();
        let mut l = Link::from_elements(els, Boundary::Dofs(std::vec![0, 1, 2 * 1900])).unwrap();
        l.add_point_mass(777, 0.05, 1e-5).unwrap();
        l.add_point_mass(1500, 0.02, 0.0).unwrap();
        l.add_spring(1234, 50.0, 0.3).unwrap();
        l
    }

    /// The nested iteration (coarse-mesh start, blocked subspace iteration) and block Lanczos on
    /// the fine mesh are two independent methods for the same modes: they must agree, on uniform
    /// links of several boundary conditions (rigid modes included), on every block width, and on
    /// a non-uniform link with masses, a spring and an interior support.
    #[test]
    fn nested_iteration_agrees_with_fine_lanczos() {
        let cases: [(Link, usize); 5] = [
            (link(2500, Boundary::ClampedFree), 5),
            (link(2200, Boundary::PinnedPinned), 3),
            (link(2100, Boundary::FreeFree), 4),
            (link(3000, Boundary::ClampedPinned), 1),
            (featured_link(), 6),
        ];
        for (l, k) in cases {
            let nested = nested::solve(&l, k)
                .unwrap()
                .unwrap_or_else(|| panic!("nested iteration declined {:?}", l.boundary()));
            let p = prepare(&l).unwrap();
            let fine = lanczos(&p, k).unwrap();
            assert_eq!(nested.len(), k);
            for (r, ((wn, xn), (wl, xl))) in nested.iter().zip(&fine).enumerate() {
                if *wl == 0.0 {
                    assert_eq!(*wn, 0.0, "{:?} mode {r}: rigid", l.boundary());
                    continue;
                }
                assert!(
                    ((wn - wl) / wl).abs() < 1e-10,
                    "{:?} mode {r}: ω {wn} vs {wl}",
                    l.boundary()
                );
                // Up to sign: an antisymmetric mode has two extreme deflections of equal size,
                // so the sign convention is decided by round-off.
                let scale = xl.iter().fold(0.0f64, |s, v| s.max(v.abs()));
                let diff = |sign: f64| {
                    xn.iter()
                        .zip(xl)
                        .fold(0.0f64, |s, (a, b)| s.max((a - sign * b).abs()))
                };
                let diff = diff(1.0).min(diff(-1.0));
                assert!(
                    diff < 1e-6 * scale,
                    "{:?} mode {r}: shape {diff:e}",
                    l.boundary()
                );
            }
        }
    }

    /// The nested iteration declines what it is not built for, and the public path still
    /// answers: more modes than its widest block, and meshes with no coarser mesh.
    #[test]
    fn nested_iteration_declines_and_lanczos_answers() {
        let l = link(2500, Boundary::ClampedFree);
        assert!(nested::solve(&l, 8).unwrap().is_none());
        let m = solve_banded(&l, 8).unwrap();
        let k4 = solve_banded(&l, 4).unwrap();
        for r in 0..4 {
            assert!((m.omega[r] / k4.omega[r] - 1.0).abs() < 1e-10);
        }
        assert!(
            nested::solve(&link(250, Boundary::ClampedFree), 3)
                .unwrap()
                .is_none()
        );
    }
}
