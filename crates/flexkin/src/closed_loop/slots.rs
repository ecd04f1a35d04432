//! The layout of the loop-closure problem: the 27 slots (unknowns and inputs) every solver and
//! the state index, the 18 residuals, and the matrices over them.

use nalgebra::SMatrix;

/// Unknown/input slots: `[p(3), ρ(3), per link (q_na, α, ψ, φ, a₁, a₂), q_a(3)]`.
pub(super) const NZ: usize = 27;
/// Loop-closure residuals (six per arm).
pub(super) const NR: usize = 18;
/// Values (or rates) of every slot.
pub(super) type Slots = [f64; NZ];

/// Slot of quantity `k` (`q_na, α, ψ, φ, a₁, a₂`) of link `i`.
pub(super) const fn leg_slot(i: usize, k: usize) -> usize {
    6 + 6 * i + k
}

/// Derivatives of the 18 scaled residuals with respect to all 27 scaled slots (measured and
/// fixed ones included: their columns carry the input rates into the rate equations).
pub(super) type Derivatives = SMatrix<f64, NR, NZ>;

/// Compressed Jacobian: 18 residuals × at most 18 unknowns.
pub(super) type Jac = SMatrix<f64, NR, NR>;
