//! The loop sensor's state: its model (geometry, link shape, which slots are unknown) and its
//! memory of the last cycles (warm start, prediction history, factor, last good estimate), with
//! the small operations on it every solver uses. The cycle's contract is in `sensor.rs`; the
//! residuals in `closure.rs`; the solvers in `reference.rs` and `cycle.rs`.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::{Matrix3, SVector};

use super::error::LoopError;
use super::estimate::LoopEstimate;
use super::factor::Factor;
use super::options::{COAST_SAMPLES, LoopOptions};
use super::readings::Arrangement;
use super::shape::LinkShape;
use super::slots::{NR, NZ, Slots, leg_slot};
use crate::delta::DeltaGeometry;
use crate::math::abs;

/// The closed-loop virtual sensor (module docs): state (the warm start) plus the model.
#[derive(Clone, Copy, Debug)]
pub struct LoopSensor<const K: usize> {
    pub(super) geometry: DeltaGeometry,
    pub(super) shape: LinkShape<K>,
    pub(super) arrangement: Arrangement,
    pub(super) options: LoopOptions,
    /// Unknown slots (true) vs measured / fixed (false).
    pub(super) active: [bool; NZ],
    /// Slot scales: 1 for angles, `l_T` for lengths.
    pub(super) scale: Slots,
    /// Active slots in order, `n_active` of them.
    pub(super) act: [usize; NR],
    pub(super) n_active: usize,
    /// Each arm's own unknowns (indices `k` of its slots `q_na, α, ψ, φ, a₁, a₂`), `n_own` of
    /// them (3 or 4): the structured solver's per-arm blocks.
    pub(super) own: [usize; 4],
    pub(super) n_own: usize,
    pub(super) rz: [Matrix3<f64>; 3],
    pub(super) z: Slots,
    pub(super) warm: bool,
    /// Factor of the linearised loop closure at the last solution (the next cycle's Newton
    /// matrix).
    pub(super) factor: Option<Factor>,
    /// Last three accepted solutions, newest first, `hist_len` of them consecutive.
    pub(super) hist: [Slots; 3],
    /// Their residuals (zero to round-off unless least squares).
    pub(super) hist_r: [SVector<f64, NR>; 3],
    /// Residual of the current solution.
    pub(super) last_r: SVector<f64, NR>,
    pub(super) hist_len: usize,
    /// Failed cycles since the last accepted one.
    pub(super) gap: usize,
    /// Inverse-iteration vector of the condition estimate (unit 2-norm, or zero: cold).
    pub(super) cond_v: SVector<f64, NR>,
    /// Last good estimate, held by [`LoopSensor::estimate_or_hold`].
    pub(super) last_good: Option<LoopEstimate<K>>,
}

impl<const K: usize> LoopSensor<K> {
    pub(super) fn amplitudes(z: &Slots, i: usize) -> [f64; K] {
        let mut a = [0.0; K];
        for k in 0..K {
            a[k] = z[leg_slot(i, 4 + k)];
        }
        a
    }

    /// Adds the active-coordinate step `dx` (scaled) to `z`; returns its max-norm.
    pub(super) fn step(&self, z: &mut Slots, dx: &SVector<f64, NR>) -> f64 {
        let mut m = 0.0f64;
        for c in 0..self.n_active {
            let s = self.act[c];
            z[s] += dx[c] * self.scale[s];
            m = m.max(abs(dx[c]));
        }
        m
    }

    /// The rates' and accelerations' solves run on the factor the solution was found (or
    /// certified) with, so a non-finite result there is an overflow of the reading rates or
    /// accelerations (finite but absurd, e.g. 1e155 rad/s), not a singular pose: said so.
    pub(super) fn rates_overflow(e: LoopError) -> LoopError {
        match e {
            LoopError::Singular => LoopError::NonFinite {
                argument: "the rates or accelerations from the reading rates (overflow: a reading rate or acceleration far too large)",
            },
            other => other,
        }
    }

    pub(super) fn check(values: &[f64; 3], argument: &'static str) -> Result<(), LoopError> {
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(LoopError::NonFinite { argument })
        }
    }

    /// The state and residual the last good cycles predict for this one: quadratic
    /// extrapolation over uniformly spaced samples, coasting over `gap` failed ones (at most
    /// [`COAST_SAMPLES`]); `None` with fewer than three consecutive good cycles.
    pub(super) fn prediction(&self) -> Option<(Slots, SVector<f64, NR>)> {
        if self.hist_len < 3 || self.gap > COAST_SAMPLES {
            return None;
        }
        let s = (self.gap + 1) as f64;
        let c = 0.5 * s * (s + 1.0);
        let (z1, z2, z3) = (&self.hist[0], &self.hist[1], &self.hist[2]);
        let mut p = [0.0; NZ];
        for k in 0..NZ {
            p[k] = z1[k] + s * (z1[k] - z2[k]) + c * (z1[k] - 2.0 * z2[k] + z3[k]);
        }
        let (r1, r2, r3) = (&self.hist_r[0], &self.hist_r[1], &self.hist_r[2]);
        let r = r1 + (r1 - r2) * s + (r1 - r2 * 2.0 + r3) * c;
        Some((p, r))
    }

    /// Whether every component of the active step `dx` (scaled) is within the physical
    /// tolerances (lengths in m, angles in rad).
    pub(super) fn small_step(&self, dx: &SVector<f64, NR>) -> bool {
        (0..self.n_active).all(|c| {
            let s = self.act[c];
            let is_length = s < 3 || (6..24).contains(&s) && (s - 6) % 6 >= 4;
            let tol = if is_length {
                self.options.position_tolerance
            } else {
                self.options.angle_tolerance
            };
            abs(dx[c] * self.scale[s]) <= tol
        })
    }
}
