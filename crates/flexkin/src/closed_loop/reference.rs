//! The reference solver: the dense 18 × 18 Newton cycle (LU of the whole loop Jacobian, Cholesky of
//! `JᵀJ` for the least-squares arrangement, the second-order rate term by central differences),
//! kept as the baseline the structured solver is checked and benchmarked against.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::SVector;

use super::error::LoopError;
use super::estimate::LoopEstimate;
use super::factor::Factor;
use super::options::RESIDUAL_FLOOR;
use super::slots::{Jac, NR, NZ, Slots};
use super::state::LoopSensor;
use crate::math::{abs, sqrt};

impl<const K: usize> LoopSensor<K> {
    /// Factorises the linearised loop closure: LU of `J` for the square arrangements, Cholesky
    /// of `JᵀJ` (unused columns padded with the identity) for the least-squares one.
    pub(super) fn factor(&self, j: &Jac) -> Result<Factor, LoopError> {
        if self.n_active == NR {
            let lu = j.lu();
            if !lu.is_invertible() {
                return Err(LoopError::Singular);
            }
            Ok(Factor::Square(lu))
        } else {
            let mut n: Jac = j.transpose() * j;
            for c in self.n_active..NR {
                n[(c, c)] = 1.0;
            }
            let chol = n.cholesky().ok_or(LoopError::Singular)?;
            Ok(Factor::LeastSquares(chol, *j))
        }
    }

    /// Condition estimate `‖J‖_F / σ_min` ([`LoopQuality::condition`]) and the next
    /// inverse-iteration vector; infinity when the solves fail.
    pub(super) fn condition(&self, f: &Factor, j: &Jac) -> (f64, SVector<f64, NR>) {
        let mut v = self.cond_v;
        let steps = if v.norm_squared() > 0.0 {
            1
        } else {
            let e = 1.0 / sqrt(self.n_active as f64);
            for c in 0..self.n_active {
                v[c] = e;
            }
            6
        };
        let mut lam = 0.0;
        for _ in 0..steps {
            let Some(y) = f.inverse_normal(&v) else {
                return (f64::INFINITY, SVector::zeros());
            };
            lam = y.norm();
            if !(lam > 0.0 && lam.is_finite()) {
                return (f64::INFINITY, SVector::zeros());
            }
            v = y / lam;
        }
        let k = j.norm() * sqrt(lam);
        if k.is_finite() {
            (k, v)
        } else {
            (f64::INFINITY, SVector::zeros())
        }
    }

    pub(super) fn fresh_factor(&self, z: &Slots) -> Result<Factor, LoopError> {
        self.factor(&self.active_columns(&self.residual_and_derivatives(z).1))
    }

    /// One cycle with the dense reference solver ([`super::LoopSolver::Dense`]).
    pub(super) fn solve_dense(
        &mut self,
        zin: &Slots,
        ud: &Slots,
        udd: &Slots,
    ) -> Result<LoopEstimate<K>, LoopError> {
        let pred = self.prediction();
        let mut z = match &pred {
            Some((p, _)) => *p,
            None => self.z,
        };
        for s in 0..NZ {
            if !self.active[s] {
                z[s] = zin[s];
            }
        }
        // Newton with the factor of the previous cycle's solution (1 ms away at 1 kHz: linear
        // convergence with a small ratio), refreshed when a step contracts by less than 4×; if
        // that hits the cap, full Newton (fresh Jacobian every step) with the same cap. One
        // Jacobian per cycle in the usual case — the one at the solution, needed for the rates.
        let mut factor = match self.factor {
            Some(f) => f,
            None => self.fresh_factor(&z)?,
        };
        let square = self.n_active == NR;
        let cap = self.options.max_iterations;
        let (mut iterations, mut refreshes) = (0usize, 0usize);
        let (mut converged, mut at_floor) = (false, false);
        let mut innovation = None;
        let mut last = f64::INFINITY;
        'phases: for phase in 0..2 {
            if phase == 1 {
                factor = self.fresh_factor(&z)?;
                refreshes += 1;
            }
            let mut prev = f64::INFINITY;
            for _ in 0..cap {
                let r = self.residual(&z);
                if iterations == 0
                    && let Some((_, rp)) = &pred
                {
                    let inn = r - rp;
                    let v = inn.amax();
                    innovation = Some(v);
                    if !(v <= self.options.innovation_tolerance) {
                        return Err(self.inconsistent(&z, &inn));
                    }
                }
                if square && r.amax() <= RESIDUAL_FLOOR {
                    converged = true;
                    at_floor = true;
                    break 'phases;
                }
                let dx = factor.apply(&r)?;
                last = self.step(&mut z, &dx);
                iterations += 1;
                if self.small_step(&dx) {
                    converged = true;
                    break 'phases;
                }
                if phase == 1 || last > 0.25 * prev {
                    factor = self.fresh_factor(&z)?;
                    refreshes += 1;
                }
                prev = last;
            }
        }
        if !converged {
            return Err(LoopError::NotConverged {
                iterations,
                step: last,
            });
        }
        let (mut r, mut dr) = self.residual_and_derivatives(&z);
        let mut factor = self.factor(&self.active_columns(&dr))?;
        if self.n_active < NR {
            // Gauss–Newton to the minimum of ‖R‖²: the chord iteration ends where the previous
            // cycle's Jacobian is orthogonal to the residual, not this one, and Gauss–Newton
            // converges only linearly (as fast as the misfit is small), so steps with the
            // Jacobian at the current point continue until one is within the step tolerances.
            let mut extra = 0;
            loop {
                let dx = factor.apply(&r)?;
                last = self.step(&mut z, &dx);
                if self.small_step(&dx) {
                    break;
                }
                extra += 1;
                iterations += 1;
                if extra >= cap {
                    return Err(LoopError::NotConverged {
                        iterations,
                        step: last,
                    });
                }
                (r, dr) = self.residual_and_derivatives(&z);
                factor = self.factor(&self.active_columns(&dr))?;
                refreshes += 1;
            }
            r = self.residual(&z);
        }
        let residual = r.amax();
        let prediction_distance = self.jump_check(&z, pred.as_ref())?;
        let (condition, cond_v) = self.condition(&factor, &self.active_columns(&dr));
        let quality = self.quality(
            &r,
            iterations,
            refreshes,
            at_floor,
            condition,
            innovation,
            prediction_distance,
        );
        // Rates: J ż = −R_u u̇, with R_u the exact derivatives' input columns.
        let dir_u = |v: &Slots| {
            let mut d = [0.0; NZ];
            for s in 0..NZ {
                if !self.active[s] {
                    d[s] = v[s];
                }
            }
            d
        };
        let along = |d: &Slots, h: f64, sign: f64| {
            let mut out = z;
            for s in 0..NZ {
                out[s] += sign * h * d[s];
            }
            out
        };
        let step_for = |d: &Slots, target: f64| {
            let mut m = 0.0_f64;
            for s in 0..NZ {
                m = m.max(abs(d[s]) / self.scale[s]);
            }
            if m > 0.0 { target / m } else { 0.0 }
        };
        let du = dir_u(ud);
        let mut zdot = du;
        let x = factor
            .apply(&self.along_inputs(&dr, &du))
            .map_err(Self::rates_overflow)?;
        for c in 0..self.n_active {
            let s = self.act[c];
            zdot[s] = x[c] * self.scale[s];
        }
        // Accelerations: J z̈ = −(R_u ü + D²R[(ż, u̇)]).
        let h2 = step_for(&zdot, 1e-4);
        let second = if h2 > 0.0 {
            (self.residual(&along(&zdot, h2, 1.0)) + self.residual(&along(&zdot, h2, -1.0))
                - r * 2.0)
                / (h2 * h2)
        } else {
            SVector::zeros()
        };
        let duu = dir_u(udd);
        let mut zddot = duu;
        let x = factor
            .apply(&(self.along_inputs(&dr, &duu) + second))
            .map_err(Self::rates_overflow)?;
        for c in 0..self.n_active {
            let s = self.act[c];
            zddot[s] = x[c] * self.scale[s];
        }
        let est = self.assemble(&z, &zdot, &zddot, iterations, residual, quality, None)?;
        // Only a cycle that succeeded moves the state.
        self.z = z;
        self.factor = Some(factor);
        self.cond_v = cond_v;
        self.last_r = r;
        Ok(est)
    }
}
