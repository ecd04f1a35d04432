//! Modal analysis of a link: the generalised symmetric-definite eigenproblem `K X = ω² M X`
//! (paper eq. 24–31, 39) on the free DOFs of a [`Link`](crate::fem::Link), returned as a [`ModalModel`].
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
//!   Rayleigh–Ritz step on `(K, M)`. Above 2000 elements (`nested.rs`) it starts from the modes of
//!   a mesh about 250 elements coarse on a subset of the nodes — the Galerkin projection of the
//!   fine model, so its prolonged modes are already within its discretisation error — and needs
//!   one step of blocked subspace iteration (one preconditioned CG step per vector) and a
//!   Rayleigh–Ritz step, accepted by Temple's bound on each residual and a Sturm count; if that
//!   does not verify (or more than 7 modes are asked for), one subspace-iteration step with
//!   *refined* solves after fine-mesh Lanczos (below).
//!
//! In both, ω² of each returned mode is the Rayleigh quotient of its shape with the strain energy
//! evaluated from element deformations ([`Link::energy_form`](crate::fem::Link::energy_form)), which keeps the low frequencies
//! exact on fine meshes where `xᵀ K x` through the assembled `K` loses digits to cancellation.
//!
//! Round-off on fine meshes. The assembled `K` has entries ~`EI/l³` while a smooth mode's energy
//! is ~`EI/L³`: the factor of `K + σM` injects rough components of relative size ~ε n³ into each
//! solve, which shift ω₁ by ~ε² n⁷ (3.8e-7 at n = 10 000). The refined solves remove them:
//! conjugate gradients on `K + σM` with `K` in its deformation form ([`Link::apply_stiffness`](crate::fem::Link::apply_stiffness)),
//! preconditioned by the banded factor (ω₁ to ~1e-15 at n = 10 000 after two iterations). Near a
//! *free end* the pivots are σ·(segment mass) computed as differences of
//! `EI/l³`-sized numbers; σ is raised tenfold until the factor is positive definite, and on the
//! single-mesh (Lanczos) path rigid mode shapes keep a measured relative contamination of ~4e-10
//! (n = 100), 1.5e-7 (n = 1000) for free-free (9e-6 at n = 10 000, ~4e-4 pinned-free, before the
//! nested iteration took over there). The nested iteration uses the factor only as a
//! preconditioner of corrections, so its rigid modes stay rigid (2e-13 free-free, 4e-14
//! pinned-free at n = 10 000, measured) and its frequencies carry no factor round-off.

mod band;
mod banded;
mod dense;
mod error;
mod krylov;
mod lanczos;
mod model;
mod nested;
mod prepare;
mod rayleigh_ritz;
mod sym_eig;
#[cfg(test)]
mod tests;

pub use banded::solve_banded;
pub use dense::solve_dense;
pub use error::ModalError;
pub use model::{ModalModel, ReferenceLine};
