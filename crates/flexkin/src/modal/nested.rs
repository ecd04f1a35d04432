//! Nested iteration for the first few modes of a fine mesh (the banded path above
//! [`super::REFINED_MIN_ELEMENTS`] elements).
//!
//! A coarse mesh on a subset of the fine nodes spans a subspace of the fine Hermite space
//! (piecewise cubics with continuous slope on the coarse nodes are such cubics on the fine ones).
//! Every coarse element is built to hold fine elements of one section only, and every fine node
//! that carries a point mass, a spring or a constraint is a coarse node, so the coarse link's
//! matrices *are* the Galerkin projection `Pᵀ K P`, `Pᵀ M P` of the fine ones through the Hermite
//! prolongation `P`: its eigenvalues are Rayleigh–Ritz values of the fine problem, upper bounds of
//! the fine eigenvalues (Courant–Fischer), and its modes, prolonged, differ from the fine ones by
//! the coarse mesh's discretisation error only (a few 1e-8 relative at a thousand elements for
//! the first modes of a uniform beam). The coarse problem is solved by the unrefined banded path.
//!
//! The fine mesh then needs only a few steps of subspace iteration: `Y = (K + σM)⁻¹ M X` by
//! conjugate gradients started from `X / (λ + σ)` (already the answer to the start error) with the
//! factor of `K + σM` as preconditioner and `K` in its deformation form, and a Rayleigh–Ritz step
//! on `(K, M)` with `K` from element deformations. Each step multiplies the error of mode `i`'s
//! eigenvalue by about `ρ_i = ((λ_i + σ)/(λ_{p+1} + σ))²` (`p` the block size, `k` wanted modes
//! plus [`GUARD`]); a step is accepted when the change it made, scaled by `ρ/(1 − ρ)`, bounds the
//! remaining error below [`TOL`] relative. A Sturm count on the fine mesh confirms that no
//! eigenvalue below the `k`-th was missed. If any of this fails the caller runs block Lanczos on
//! the fine mesh instead (so the result never depends on the coarse mesh being good).
//!
//! All `p` vectors are stored row-interleaved (`x[i][j]` is entry `i` of vector `j`): every
//! operator application, banded solve and Gram matrix is one pass over the rows for the whole
//! block, which keeps the memory traffic of a 20 000-DOF problem at a few passes per step.

// The kernels index several parallel per-lane arrays with one counter; `!(a <= b)` is the
// NaN-rejecting comparison.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use super::ModalError;
use super::lanczos::solve_single_mesh;
use super::prepare::{Prepared, base_shift, fix_sign, positive, prepare_with};
use super::rayleigh_ritz::ritz_coefficients;
use crate::fem::{Boundary, Element, Link, NodeExtras, hermite_shape};
use std::vec::Vec;

/// One mode: `ω` in rad/s and its shape over every nodal DOF.
type Mode = (f64, Vec<f64>);

/// Modes computed beyond the requested ones (at least): the last wanted mode's Temple bound needs
/// the next Ritz value. The block is then rounded up to an even width, which the two-lane SIMD
/// kernels of the interleaved loops fill exactly (B = 6 ran 1.3× faster than B = 7, measured).
const GUARD: usize = 1;

/// Largest block handled here (the interleaved kernels are instantiated up to this width).
const MAX_BLOCK: usize = 8;

/// Elements of the coarse mesh (about): fine enough that the prolonged modes start within a few
/// 1e-8 of the fine ones, small enough to cost a fraction of the fine steps.
const COARSE_ELEMENTS: usize = 250;

/// Estimated relative eigenvalue error at which a step is accepted.
const TOL: f64 = 1e-12;

/// Steps of subspace iteration tried before handing over to Lanczos.
const MAX_STEPS: usize = 4;

/// The first `k` modes of `link` by nested iteration, as `(ω, full shape)` pairs; `Ok(None)`
/// when the method does not apply (too many modes, no coarser mesh) or did not verify, and the
/// caller's fine-mesh Lanczos takes over. Errors of the fine model itself (a singular mass
/// matrix, …) are returned as [`super::solve_banded`] would.
pub(super) fn solve(link: &Link, k: usize) -> Result<Option<Vec<Mode>>, ModalError> {
    let b = (k + GUARD).next_multiple_of(2);
    if k == 0 || b > MAX_BLOCK {
        return Ok(None);
    }
    let Some((coarse, nodes)) = coarse_link(link) else {
        return Ok(None);
    };
    let Ok(cm) = solve_single_mesh(&coarse, b) else {
        return Ok(None);
    };
    if cm.n_modes() < b {
        return Ok(None);
    }
    // The coarse eigenvalues bound the fine ones from above (Galerkin); count the fine
    // eigenvalues just above the k-th while factoring: at most k may lie there.
    let sturm = cm.omega[k - 1].powi(2) * (1.0 + 1e-6) + 1e-6 * base_shift(link);
    let (p, below) = prepare_with(link, Some(sturm))?;
    if p.free.len() < b || below.is_none_or(|c| c > k) {
        return Ok(None);
    }
    let start = (&nodes[..], &cm.shapes[..], sturm);
    Ok(match b {
        2 => run::<2>(&p, k, start),
        4 => run::<4>(&p, k, start),
        6 => run::<6>(&p, k, start),
        8 => run::<8>(&p, k, start),
        _ => None,
    })
}

/// A coarse link on a subset of `link`'s nodes (returned ascending) whose matrices are the
/// Galerkin projection of `link`'s (module docs), or `None` if no such mesh is at least twice
/// coarser.
pub(super) fn coarse_link(link: &Link) -> Option<(Link, Vec<usize>)> {
    let els = link.elements();
    let n_el = els.len();
    let stride = n_el.div_ceil(COARSE_ELEMENTS);
    if stride < 2 {
        return None;
    }
    let extras = link.node_extras();
    let mut constrained_node = std::vec![false; n_el + 1];
    for d in link.constrained_dofs() {
        constrained_node[d / 2] = true;
    }
    let nodes: Vec<usize> = (0..=n_el)
        .filter(|&j| {
            j % stride == 0
                || j == n_el
                || constrained_node[j]
                || extras[j] != NodeExtras::default()
                || els[j - 1].section != els[j].section
        })
        .collect();
    if 2 * (nodes.len() - 1) > n_el {
        return None;
    }
    let x = link.node_x();
    let coarse_els: Vec<Element> = nodes
        .windows(2)
        .map(|w| Element {
            length: x[w[1]] - x[w[0]],
            section: els[w[0]].section,
        })
        .collect();
    let boundary = match link.boundary() {
        Boundary::Dofs(d) => Boundary::Dofs(
            d.iter()
                .map(|&g| {
                    2 * nodes
                        .binary_search(&(g / 2))
                        .expect("constrained node kept")
                        + g % 2
                })
                .collect(),
        ),
        named => named.clone(),
    };
    let mut coarse = Link::from_elements(coarse_els, boundary).ok()?;
    for (c, &j) in nodes.iter().enumerate() {
        let e = extras[j];
        if e != NodeExtras::default() {
            coarse.add_point_mass(c, e.mass, e.inertia).ok()?;
            coarse.add_spring(c, e.k_trans, e.k_rot).ok()?;
        }
    }
    Some((coarse, nodes))
}

/// Interleaved block of `B` vectors over the free DOFs: `x[i][j]` is entry `i` of vector `j`.
type Block<const B: usize> = Vec<[f64; B]>;

/// The coarse shapes (full coarse DOFs) prolonged into a block over `p`'s free DOFs: the Hermite
/// cubic of each coarse element evaluated at the fine nodes inside it (deflection and slope).
fn prolong<const B: usize>(p: &Prepared<'_>, nodes: &[usize], shapes: &[Vec<f64>]) -> Block<B> {
    let link = p.link;
    let x = link.node_x();
    let mut pos = std::vec![usize::MAX; link.n_dofs()];
    for (i, &g) in p.free.iter().enumerate() {
        pos[g] = i;
    }
    let mut out: Block<B> = std::vec![[0.0; B]; p.free.len()];
    for (c, w) in nodes.windows(2).enumerate() {
        let (x0, h) = (x[w[0]], x[w[1]] - x[w[0]]);
        let last = c + 2 == nodes.len();
        // Each fine node once (the coarse element's right node belongs to the next one).
        for j in w[0]..w[1] + usize::from(last) {
            let (phi, dphi) = if j == w[0] {
                ([1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0])
            } else if j == w[1] {
                ([0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0])
            } else {
                let (phi, dphi, _) = hermite_shape(x[j] - x0, h);
                (phi, dphi)
            };
            for (dof, f) in [(2 * j, &phi), (2 * j + 1, &dphi)] {
                let Some(row) = out.get_mut(pos[dof]) else {
                    continue;
                };
                for (r, q) in shapes.iter().enumerate().take(B) {
                    let qe = &q[2 * c..2 * c + 4];
                    row[r] = f[0] * qe[0] + f[1] * qe[1] + f[2] * qe[2] + f[3] * qe[3];
                }
            }
        }
    }
    out
}

/// The fine-mesh operators for a block of `B` interleaved vectors.
struct Ops<'a, 'p, const B: usize> {
    p: &'a Prepared<'p>,
    /// Per element `[EI/l, 1/l]`.
    els: Vec<[f64; 2]>,
    /// Free-DOF index of each nodal DOF (`usize::MAX` if constrained).
    pos: Vec<usize>,
    /// Elements `fast.0..fast.1` have all four DOFs free, at free indices `2e − fast.2 ..`.
    fast: (usize, usize, usize),
    /// Nodal DOFs with a spring to ground and its stiffness.
    springs: Vec<(usize, f64)>,
}

/// Element deformations and end moments of one element for a block: `[d0, d1, m0, m1]`, the
/// end slopes relative to the chord and `EI/l [4 d0 + 2 d1, 2 d0 + 4 d1]` (the terms of
/// [`Link::energy_form`]).
#[inline(always)]
fn element<const B: usize>(xe: &[[f64; B]; 4], c: f64, inv_l: f64) -> [[f64; B]; 4] {
    let mut out = [[0.0; B]; 4];
    for j in 0..B {
        let psi = (xe[2][j] - xe[0][j]) * inv_l;
        let (d0, d1) = (xe[1][j] - psi, xe[3][j] - psi);
        out[0][j] = d0;
        out[1][j] = d1;
        out[2][j] = c * (4.0 * d0 + 2.0 * d1);
        out[3][j] = c * (2.0 * d0 + 4.0 * d1);
    }
    out
}

impl<'a, 'p, const B: usize> Ops<'a, 'p, B> {
    fn new(p: &'a Prepared<'p>) -> Self {
        let link = p.link;
        let els: Vec<[f64; 2]> = link
            .elements()
            .iter()
            .map(|e| [e.section.ei() / e.length, 1.0 / e.length])
            .collect();
        let mut pos = std::vec![usize::MAX; link.n_dofs()];
        for (i, &g) in p.free.iter().enumerate() {
            pos[g] = i;
        }
        // The longest run of elements whose DOFs map to consecutive free indices at one shift.
        let consecutive = |e: usize| {
            let b = pos[2 * e];
            b != usize::MAX && (1..4).all(|q| pos[2 * e + q] == b + q)
        };
        let mut fast = (0, 0, 0);
        let mut e = 0;
        while e < els.len() {
            if !consecutive(e) {
                e += 1;
                continue;
            }
            // Free indices never exceed nodal DOF indices: the shift is `2e − free index ≥ 0`.
            let shift = 2 * e - pos[2 * e];
            let lo = e;
            while e < els.len() && consecutive(e) && 2 * e - pos[2 * e] == shift {
                e += 1;
            }
            if e - lo > fast.1 - fast.0 {
                fast = (lo, e, shift);
            }
        }
        let mut springs = Vec::new();
        for (j, x) in link.node_extras().iter().enumerate() {
            if x.k_trans != 0.0 {
                springs.push((2 * j, x.k_trans));
            }
            if x.k_rot != 0.0 {
                springs.push((2 * j + 1, x.k_rot));
            }
        }
        Self {
            p,
            els,
            pos,
            fast,
            springs,
        }
    }

    fn get(&self, x: &[[f64; B]], g: usize) -> [f64; B] {
        x.get(self.pos[g]).copied().unwrap_or([0.0; B])
    }

    fn set(&self, y: &mut [[f64; B]], g: usize, v: [f64; B]) {
        if let Some(r) = y.get_mut(self.pos[g]) {
            *r = v;
        }
    }

    fn add(&self, y: &mut [[f64; B]], g: usize, v: &[f64; B]) {
        if let Some(r) = y.get_mut(self.pos[g]) {
            for j in 0..B {
                r[j] += v[j];
            }
        }
    }

    /// The four DOF values of element `e` and, for an element of the fast run, its first free
    /// index.
    #[inline(always)]
    fn load(&self, x: &[[f64; B]], e: usize) -> ([[f64; B]; 4], Option<usize>) {
        let (lo, hi, shift) = self.fast;
        if e >= lo && e < hi {
            let b = 2 * e - shift;
            let s = &x[b..b + 4];
            ([s[0], s[1], s[2], s[3]], Some(b))
        } else {
            let g = 2 * e;
            (
                [
                    self.get(x, g),
                    self.get(x, g + 1),
                    self.get(x, g + 2),
                    self.get(x, g + 3),
                ],
                None,
            )
        }
    }

    /// `y = M x` (the assembled consistent mass, reduced).
    fn mass(&self, x: &[[f64; B]], y: &mut [[f64; B]]) {
        self.p.mm.mul_block(x, y);
    }

    /// `y = K x`, `K` in its deformation form (as [`Link::apply_stiffness`]); returns each
    /// vector's strain energy form `xᵀ K x` from element deformations (as
    /// [`Link::energy_form`]).
    fn stiffness(&self, x: &[[f64; B]], y: &mut [[f64; B]]) -> [f64; B] {
        let mut energy = [0.0; B];
        // Node e receives (−v, m1) from element e − 1 and (v, m0) from element e: each node's
        // two entries are complete, and written once, when element e is done (no zeroing pass).
        let mut carry = ([0.0; B], [0.0; B]);
        for (e, &[c, inv_l]) in self.els.iter().enumerate() {
            let (xe, base) = self.load(x, e);
            let [d0, d1, m0, m1] = element(&xe, c, inv_l);
            let (mut fw, mut ft) = carry;
            let mut next = ([0.0; B], [0.0; B]);
            for j in 0..B {
                let v = (m0[j] + m1[j]) * inv_l;
                fw[j] += v;
                ft[j] += m0[j];
                next.0[j] = -v;
                next.1[j] = m1[j];
                energy[j] += d0[j] * m0[j] + d1[j] * m1[j];
            }
            match base {
                Some(b) => {
                    y[b] = fw;
                    y[b + 1] = ft;
                }
                None => {
                    self.set(y, 2 * e, fw);
                    self.set(y, 2 * e + 1, ft);
                }
            }
            carry = next;
        }
        let last = self.els.len();
        self.set(y, 2 * last, carry.0);
        self.set(y, 2 * last + 1, carry.1);
        for &(g, kg) in &self.springs {
            let xg = self.get(x, g);
            let mut f = [0.0; B];
            for j in 0..B {
                f[j] = kg * xg[j];
                energy[j] += f[j] * xg[j];
            }
            self.add(y, g, &f);
        }
        energy
    }

    /// `x ← (K + σM)⁻¹ x` by the banded factor alone (the preconditioner).
    fn precondition(&self, x: &mut [[f64; B]]) {
        self.p.fast.solve_interleaved(x);
    }

    /// Projected stiffness `Xᵀ K X` from element deformations and projected mass `Xᵀ M X`
    /// (lower triangles, `[i][j]` with `j ≤ i`); `mx` is scratch.
    fn gram(&self, x: &[[f64; B]], mx: &mut [[f64; B]]) -> ([[f64; B]; B], [[f64; B]; B]) {
        let mut kr = [[0.0; B]; B];
        for (e, &[c, inv_l]) in self.els.iter().enumerate() {
            let (xe, _) = self.load(x, e);
            let [d0, d1, m0, m1] = element(&xe, c, inv_l);
            for i in 0..B {
                for j in 0..=i {
                    kr[i][j] += d0[i] * m0[j] + d1[i] * m1[j];
                }
            }
        }
        for &(g, kg) in &self.springs {
            let xg = self.get(x, g);
            for i in 0..B {
                for j in 0..=i {
                    kr[i][j] += kg * xg[i] * xg[j];
                }
            }
        }
        self.mass(x, mx);
        let mut mr = [[0.0; B]; B];
        for (xr, mr_row) in x.iter().zip(mx.iter()) {
            for i in 0..B {
                for j in 0..=i {
                    mr[i][j] += xr[i] * mr_row[j];
                }
            }
        }
        (kr, mr)
    }
}

/// Per-vector dot products of two blocks.
fn dots<const B: usize>(a: &[[f64; B]], b: &[[f64; B]]) -> [f64; B] {
    let mut s = [0.0; B];
    for (x, y) in a.iter().zip(b) {
        for j in 0..B {
            s[j] += x[j] * y[j];
        }
    }
    s
}

/// Rayleigh–Ritz on `(K, M)` over the block `x`: the Ritz vectors replace `x` (ascending Ritz
/// values; M-orthonormal up to round-off). The Ritz values themselves are not returned: the
/// small dense eigensolver resolves them only to `ε λ_max` absolute, so the caller takes each
/// vector's own Rayleigh quotient instead. `None` if the projected mass is not positive definite.
fn rayleigh_ritz<const B: usize>(
    ops: &Ops<'_, '_, B>,
    x: &mut [[f64; B]],
    mx: &mut [[f64; B]],
) -> Option<()> {
    let (kr, mr) = ops.gram(x, mx);
    // Column-major lower triangles for the shared kernel: entry (i, j), i ≥ j, is kr[i][j].
    let mut krc = std::vec![0.0; B * B];
    let mut mrc = std::vec![0.0; B * B];
    for i in 0..B {
        for j in 0..=i {
            krc[j * B + i] = kr[i][j];
            mrc[j * B + i] = mr[i][j];
        }
    }
    let z = ritz_coefficients(&krc, &mrc, B).ok()?;
    let mut coef = [[0.0; B]; B]; // coef[j][r]: weight of old vector j in Ritz vector r
    for (r, col) in z.chunks_exact(B).enumerate() {
        for j in 0..B {
            coef[j][r] = col[j];
        }
    }
    for row in x.iter_mut() {
        let old = *row;
        let mut new = [0.0; B];
        for j in 0..B {
            for r in 0..B {
                new[r] += old[j] * coef[j][r];
            }
        }
        *row = new;
    }
    Some(())
}

/// Subspace iteration from the prolonged coarse modes (`nodes`, shapes, eigenvalues).
fn run<const B: usize>(
    p: &Prepared<'_>,
    k: usize,
    (nodes, shapes, sturm): (&[usize], &[Vec<f64>], f64),
) -> Option<Vec<Mode>> {
    let ops = Ops::<B>::new(p);
    let n = p.free.len();
    let sigma = p.sigma;
    let mut x: Block<B> = prolong(p, nodes, shapes);
    // Scratch: residual, preconditioned residual, operator products.
    let mut r: Block<B> = std::vec![[0.0; B]; n];
    let mut z: Block<B> = std::vec![[0.0; B]; n];
    let mut q: Block<B> = std::vec![[0.0; B]; n];
    for step in 0..=MAX_STEPS {
        // Each vector's Rayleigh quotient λ (energy form over M-norm), its residual
        // r = K x − λ M x and η = rᵀ (K + σM)⁻¹ r / xᵀ M x through the factor alone.
        ops.mass(&x, &mut q);
        let energy = ops.stiffness(&x, &mut r);
        let norm2 = dots(&x, &q);
        let mut lam = [0.0; B];
        for j in 0..B {
            if !positive(norm2[j]) || !energy[j].is_finite() {
                return None;
            }
            lam[j] = energy[j] / norm2[j];
        }
        for (ri, qi) in r.iter_mut().zip(&q) {
            for j in 0..B {
                ri[j] -= lam[j] * qi[j];
            }
        }
        z.copy_from_slice(&r);
        ops.precondition(&mut z);
        let rz = dots(&r, &z);
        // Temple's inequality: the Rayleigh quotient exceeds the eigenvalue by at most
        // η (λ' + σ) / (λ' − λ), λ' the next Ritz value outside λ's cluster.
        let converged = (0..k).all(|i| {
            let Some(next) = (i + 1..B)
                .map(|j| lam[j])
                .find(|&v| v - lam[i] > 1e-6 * (v + sigma))
            else {
                return false;
            };
            let bound = (rz[i] / norm2[i]).abs() * (next + sigma) / (next - lam[i]);
            bound <= TOL * (lam[i].max(0.0) + sigma)
        });
        if converged {
            let mut scale = [0.0; B];
            for j in 0..B {
                scale[j] = 1.0 / norm2[j].sqrt();
            }
            for row in x.iter_mut() {
                for j in 0..B {
                    row[j] *= scale[j];
                }
            }
            return finish(p, &x, &lam, k, sturm);
        }
        if step == MAX_STEPS {
            break;
        }
        // One step of inverse iteration, Y = (K + σM)⁻¹ M X, by one preconditioned CG step
        // from Y₀ = X / (λ + σ): its residual M X − (K + σM) Y₀ = −r / (λ + σ) is of the size
        // of X's error, so the factor's round-off (module docs of `modal`) enters only that small
        // correction. Y = (X − α z) / (λ + σ) with α = rᵀz / zᵀ(K + σM)z; the scale is left to
        // the Rayleigh–Ritz step. (A second CG step changed ω by < 1e-15 at n = 10 000.)
        ops.mass(&z, &mut q);
        ops.stiffness(&z, &mut r);
        for (ri, qi) in r.iter_mut().zip(&q) {
            for j in 0..B {
                ri[j] += sigma * qi[j];
            }
        }
        let zaz = dots(&z, &r);
        let mut alpha = [0.0; B];
        for j in 0..B {
            if positive(zaz[j]) && positive(rz[j]) {
                alpha[j] = rz[j] / zaz[j];
            }
        }
        for (xi, zi) in x.iter_mut().zip(&z) {
            for j in 0..B {
                xi[j] -= alpha[j] * zi[j];
            }
        }
        rayleigh_ritz(&ops, &mut x, &mut q)?;
    }
    None
}

/// Output: `(ω, full shape)` of the first `k` Ritz pairs, or `None` if the `k`-th lies above
/// the Sturm shift `sturm` (the count of eigenvalues below it then does not cover the `k` found).
fn finish<const B: usize>(
    p: &Prepared<'_>,
    x: &[[f64; B]],
    lam: &[f64; B],
    k: usize,
    sturm: f64,
) -> Option<Vec<Mode>> {
    if !(lam[k - 1] <= sturm) {
        return None;
    }
    Some(
        (0..k)
            .map(|r| {
                let mut full = std::vec![0.0; p.link.n_dofs()];
                for (row, &g) in x.iter().zip(&p.free) {
                    full[g] = row[r];
                }
                fix_sign(&mut full);
                let l = lam[r];
                let omega = if l <= 1e-8 * p.sigma { 0.0 } else { l.sqrt() };
                (omega, full)
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::modal::prepare::prepare;
    use crate::modal::solve_banded;
    use crate::modal::tests::featured_link;

    /// The coarse link is the Galerkin projection of the fine one (module docs): every coarse
    /// mode, prolonged by the Hermite cubics, has on the *fine* model the coarse eigenvalue as its
    /// Rayleigh quotient (fine strain energy from element deformations over the fine assembled
    /// mass) and the coarse modes stay M-orthonormal — which holds only if each coarse element's
    /// matrices equal the fine ones projected, i.e. if no section change, point mass, spring or
    /// constraint was lost between coarse nodes. The coarse eigenvalues then bound the fine ones
    /// from above (Courant–Fischer).
    #[test]
    fn coarse_link_is_the_galerkin_projection() {
        let l = featured_link();
        let (coarse, nodes) = coarse_link(&l).unwrap();
        for j in [0, 777, 803, 1234, 1500, 1707, 1900, 2400] {
            assert!(nodes.binary_search(&j).is_ok(), "node {j} kept");
        }
        assert!(coarse.n_elements() * 2 <= l.n_elements());
        let cm = solve_banded(&coarse, 6).unwrap();
        let p = prepare(&l).unwrap();
        let block = prolong::<6>(&p, &nodes, &cm.shapes);
        let full: Vec<Vec<f64>> = (0..6)
            .map(|r| {
                let mut f = std::vec![0.0; l.n_dofs()];
                for (row, &g) in block.iter().zip(&p.free) {
                    f[g] = row[r];
                }
                f
            })
            .collect();
        let mass = l.mass();
        let mut mx = std::vec![0.0; l.n_dofs()];
        for i in 0..6 {
            mass.mul_vec(&full[i], &mut mx);
            for j in 0..6 {
                let mij: f64 = full[j].iter().zip(&mx).map(|(a, b)| a * b).sum();
                let d = if i == j { 1.0 } else { 0.0 };
                assert!((mij - d).abs() < 1e-9, "M[{i}][{j}] = {mij}");
            }
            let rq = l.energy_form(&full[i], &full[i]).unwrap();
            let w2 = cm.omega[i] * cm.omega[i];
            assert!((rq / w2 - 1.0).abs() < 1e-9, "mode {i}: {rq} vs {w2}");
        }
        let fine = solve_banded(&l, 6).unwrap();
        for i in 0..6 {
            assert!(cm.omega[i] >= fine.omega[i] * (1.0 - 1e-12), "mode {i}");
        }
    }
}
