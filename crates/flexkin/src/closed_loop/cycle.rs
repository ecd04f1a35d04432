//! One cycle with the structured solver ([`super::LoopSolver::Structured`]): Newton from the
//! predicted state on the arm-by-arm factorisation (LU for the square arrangements,
//! [`super::structured_lu`]; QR for the least-squares one, [`super::structured`]) of the
//! closed-form Jacobian ([`super::linearize`]), then the rates and accelerations on the factor at
//! the solution, the accelerations' second-order term in closed form ([`super::curvature`]).
//! What the measured slots fix (their sines and cosines, the elbow, the measured joints' frames)
//! is computed once per cycle.
//!
//! The factor is fresh at the start point of every cycle (it costs about as much as two
//! residuals, and from the prediction the first step is a full Newton step), and kept while the
//! steps contract by at least 4× (the chord iteration then converges as fast as Newton would to
//! the step tolerance); if the cap is hit, a second phase refreshes it at every step. The
//! least-squares arrangement then takes Gauss–Newton steps, each with the Jacobian at its start,
//! until one is within the step tolerances. (Starting it from the last solution's factor, as the
//! dense reference does, saved 9 % on the bench trajectory but cost as much on a simulated log,
//! and ends the chord phase 100× further from the minimum when the misfit is large, so more of
//! those steps: BENCHMARKS.md (g7).) The self-checks (innovation, residual floor, branch jump, condition estimate) are the reference
//! solver's ([`super::reference`]).
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::SVector;

use super::error::LoopError;
use super::estimate::LoopEstimate;
use super::linearize::{ArmFrames, ArmJacobian};
use super::options::RESIDUAL_FLOOR;
use super::slots::{NR, NZ, Slots};
use super::state::LoopSensor;
use super::structured::Structured;
use super::structured_lu::StructuredLu;
use crate::math::sqrt;

/// The cycle's factor of the loop Jacobian: LU for the square arrangements (four own unknowns
/// per arm, [`super::structured_lu`]), QR for the least-squares one ([`super::structured`]).
// One per cycle on the stack (no_std, no allocation): the size difference costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
enum CycleFactor {
    Lu(StructuredLu),
    Qr(Structured),
}

impl CycleFactor {
    fn new(n_own: usize) -> Self {
        if n_own == 4 {
            Self::Lu(StructuredLu::EMPTY)
        } else {
            Self::Qr(Structured::EMPTY)
        }
    }

    fn factorise(&mut self, jac: &[ArmJacobian; 3], own: &[usize; 4], n: usize) -> bool {
        match self {
            Self::Lu(f) => f.factorise(jac, own),
            Self::Qr(f) => f.factorise(jac, own, n),
        }
    }

    fn solve(&self, r: &SVector<f64, NR>) -> SVector<f64, NR> {
        match self {
            Self::Lu(f) => f.solve(r),
            Self::Qr(f) => f.solve(r),
        }
    }

    fn inverse_normal(&self, v: &SVector<f64, NR>) -> SVector<f64, NR> {
        match self {
            Self::Lu(f) => f.inverse_normal(v),
            Self::Qr(f) => f.inverse_normal(v),
        }
    }

    fn frobenius(&self) -> f64 {
        match self {
            Self::Lu(f) => f.frobenius,
            Self::Qr(f) => f.frobenius,
        }
    }
}

const ZERO_ARM: ArmJacobian = ArmJacobian {
    own: [[0.0; 6]; 6],
    motor: [0.0; 6],
    platform: [[0.0; 6]; 6],
};

impl<const K: usize> LoopSensor<K> {
    fn refactor(&self, jac: &[ArmJacobian; 3], f: &mut CycleFactor) -> Result<(), LoopError> {
        if f.factorise(jac, &self.own, self.n_own) {
            Ok(())
        } else {
            Err(LoopError::Singular)
        }
    }

    fn structured_step(
        f: &CycleFactor,
        r: &SVector<f64, NR>,
    ) -> Result<SVector<f64, NR>, LoopError> {
        let x = f.solve(r);
        if x.iter().all(|v| v.is_finite()) {
            Ok(x)
        } else {
            Err(LoopError::Singular)
        }
    }

    /// `Σ_s ∂R/∂z_s · v_s` over the measured and fixed slots (unscaled `v`), from the arm blocks.
    fn along_inputs_structured(&self, jac: &[ArmJacobian; 3], v: &Slots) -> SVector<f64, NR> {
        let mut out = SVector::<f64, NR>::zeros();
        for i in 0..3 {
            let arm = &jac[i];
            let b = 6 + 6 * i;
            let mut add = |col: &[f64; 6], w: f64| {
                if w != 0.0 {
                    for row in 0..6 {
                        out[6 * i + row] += col[row] * w;
                    }
                }
            };
            add(&arm.motor, v[24 + i]);
            for k in 0..4 + K {
                if !self.active[b + k] {
                    add(&arm.own[k], v[b + k] / self.scale[b + k]);
                }
            }
        }
        out
    }

    /// Condition estimate `‖J‖_F / σ_min` with the structured factor (as
    /// [`Self::condition`] with the dense one) and the next inverse-iteration vector.
    fn condition_structured(&self, f: &CycleFactor) -> (f64, SVector<f64, NR>) {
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
            let y = f.inverse_normal(&v);
            lam = y.norm();
            if !(lam > 0.0 && lam.is_finite()) {
                return (f64::INFINITY, SVector::zeros());
            }
            v = y / lam;
        }
        let k = f.frobenius() * sqrt(lam);
        if k.is_finite() {
            (k, v)
        } else {
            (f64::INFINITY, SVector::zeros())
        }
    }

    /// One cycle with the structured solver (module docs); same contract as
    /// [`Self::solve_dense`].
    pub(super) fn solve_structured(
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
        let cst = self.cycle_frames(&z);
        let square = self.n_active == NR;
        let cap = self.options.max_iterations;
        let mut jac = [ZERO_ARM; 3];
        let mut r = self.linearize_frames(&z, &cst, Some(&mut jac), None);
        let mut innovation = None;
        if let Some((_, rp)) = &pred {
            let inn = r - rp;
            let v = inn.amax();
            innovation = Some(v);
            if !(v <= self.options.innovation_tolerance) {
                return Err(self.inconsistent(&z, &inn));
            }
        }
        let mut factor = CycleFactor::new(self.n_own);
        self.refactor(&jac, &mut factor)?;
        let mut fresh = true;
        let (mut iterations, mut refreshes) = (0usize, 0usize);
        let (mut converged, mut at_floor) = (false, false);
        let mut last = f64::INFINITY;
        'phases: for phase in 0..2 {
            if phase == 1 && !fresh {
                r = self.linearize_frames(&z, &cst, Some(&mut jac), None);
                self.refactor(&jac, &mut factor)?;
                refreshes += 1;
            }
            let mut prev = f64::INFINITY;
            for _ in 0..cap {
                if square && r.amax() <= RESIDUAL_FLOOR {
                    converged = true;
                    at_floor = true;
                    break 'phases;
                }
                let dx = Self::structured_step(&factor, &r)?;
                last = self.step(&mut z, &dx);
                iterations += 1;
                if self.small_step(&dx) {
                    converged = true;
                    break 'phases;
                }
                if phase == 1 || last > 0.25 * prev {
                    r = self.linearize_frames(&z, &cst, Some(&mut jac), None);
                    self.refactor(&jac, &mut factor)?;
                    refreshes += 1;
                    fresh = true;
                } else {
                    r = self.linearize_frames(&z, &cst, None, None);
                    fresh = false;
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
        // The Jacobian at the solution: the rates' matrix and the condition estimate's; the
        // frames of the last evaluation for the second-order term.
        let mut frames = [ArmFrames::ZERO; 3];
        let mut r = self.linearize_frames(&z, &cst, Some(&mut jac), Some(&mut frames));
        self.refactor(&jac, &mut factor)?;
        if !square {
            // Gauss–Newton to the minimum of ‖R‖²: the chord iteration ends where its own
            // matrix is orthogonal to the residual, not the Jacobian there, and Gauss–Newton
            // converges only linearly (as fast as the misfit is small), so steps with the
            // Jacobian at the current point continue until one is within the step tolerances.
            let mut extra = 0;
            loop {
                let dx = Self::structured_step(&factor, &r)?;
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
                r = self.linearize_frames(&z, &cst, Some(&mut jac), None);
                self.refactor(&jac, &mut factor)?;
                refreshes += 1;
            }
            r = self.linearize_frames(&z, &cst, None, Some(&mut frames));
        }
        let residual = r.amax();
        let prediction_distance = self.jump_check(&z, pred.as_ref())?;
        let (condition, cond_v) = self.condition_structured(&factor);
        let quality = self.quality(
            &r,
            iterations,
            refreshes,
            at_floor,
            condition,
            innovation,
            prediction_distance,
        );
        // Rates: J ż = −R_u u̇; accelerations: J z̈ = −(R_u ü + D²R[(ż, u̇)]).
        let mut zdot = [0.0; NZ];
        let mut zddot = [0.0; NZ];
        for s in 0..NZ {
            if !self.active[s] {
                zdot[s] = ud[s];
                zddot[s] = udd[s];
            }
        }
        let x = Self::structured_step(&factor, &self.along_inputs_structured(&jac, &zdot))
            .map_err(Self::rates_overflow)?;
        for c in 0..self.n_active {
            let s = self.act[c];
            zdot[s] = x[c] * self.scale[s];
        }
        let second = self.curvature(&z, &zdot, &frames);
        let rhs = self.along_inputs_structured(&jac, &zddot) + second;
        let x = Self::structured_step(&factor, &rhs).map_err(Self::rates_overflow)?;
        for c in 0..self.n_active {
            let s = self.act[c];
            zddot[s] = x[c] * self.scale[s];
        }
        let tangents = [frames[0].sc, frames[1].sc, frames[2].sc];
        let est = self.assemble(
            &z,
            &zdot,
            &zddot,
            iterations,
            residual,
            quality,
            Some(&tangents),
        )?;
        self.z = z;
        self.cond_v = cond_v;
        self.last_r = r;
        Ok(est)
    }
}

#[cfg(test)]
mod tests {
    //! The least-squares arrangement's answer against the first-order optimality of least
    //! squares, independently of the solver's path: at a minimum of `‖R(z)‖²` the Gauss–Newton
    //! step `−(JᵀJ)⁻¹ Jᵀ R` vanishes (it is the distance to the minimum to first order). Here
    //! `J` is the reference's hand-derived dense Jacobian (`closure.rs`, itself checked against
    //! central differences) and the step is solved by the normal equations, so neither the
    //! structured factor nor its iteration enters the check.
    use super::*;
    use crate::closed_loop::{Arrangement, JointReadings, LinkShape, LoopSolver};
    use crate::delta::DeltaGeometry;
    use core::f64::consts::PI;
    use nalgebra::SMatrix;

    /// The Gauss–Newton step at the sensor's last solution, slot units (m, rad), max-norm.
    fn gauss_newton_step(s: &LoopSensor<1>) -> f64 {
        let (r, d) = s.residual_and_derivatives(&s.z);
        let n = s.n_active;
        assert_eq!(n, 15);
        let mut j = SMatrix::<f64, NR, 15>::zeros();
        for c in 0..n {
            for row in 0..NR {
                j[(row, c)] = d[(row, s.act[c])];
            }
        }
        let g = j.transpose() * r;
        let dx = (j.transpose() * j)
            .cholesky()
            .expect("JᵀJ positive definite")
            .solve(&g);
        (0..n)
            .map(|c| (dx[c] * s.scale[s.act[c]]).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn least_squares_cycles_end_at_the_minimum_of_the_misfit() {
        // Readings of a moving robot (arrangement C's solution on the paper's excitation with a
        // 43 Hz tip-slope oscillation, as in the solver-agreement test), then the platform
        // encoders offset by a slowly varying 3 mrad (a miscalibration): one mode cannot fit
        // the nine joint readings (B1, both solvers) or the three encoders and the platform
        // IMU's attitude (D1, dense only), so the loop closes only in the least-squares sense.
        let g = DeltaGeometry::paper();
        let shape = LinkShape::<1>::pinned_pinned(g.lower_arm()).unwrap();
        let mut c = LoopSensor::new(g, shape, Arrangement::RootTangentSlope).unwrap();
        let b = LoopSensor::new(g, shape, Arrangement::PlatformAndElbow).unwrap();
        let mut dense_options = b.options;
        dense_options.solver = LoopSolver::Dense;
        let d = LoopSensor::new(g, shape, Arrangement::PlatformJointAndImu).unwrap();
        let mut solvers = [b, b.with_options(dense_options).unwrap(), d];
        let (f, wf) = ([3.0, 2.25, 3.6], 2.0 * PI * 43.0);
        let mut worst = [0.0f64; 3];
        for k in 0..400 {
            let t = k as f64 * 1e-3;
            let (mut x, mut v, mut a) = (
                JointReadings::default(),
                JointReadings::default(),
                JointReadings::default(),
            );
            for i in 0..3 {
                let w = 2.0 * PI * f[i];
                let (sn, cs) = (w * t).sin_cos();
                (x.motor[i], v.motor[i], a.motor[i]) = (0.5 * sn, 0.5 * w * cs, -0.5 * w * w * sn);
                let (sn, cs) = (wf * t + i as f64).sin_cos();
                x.tip_slope[i] = 0.03 * sn;
                v.tip_slope[i] = 0.03 * wf * cs;
                a.tip_slope[i] = -0.03 * wf * wf * sn;
            }
            let e = c.estimate(&x, &v, &a).unwrap();
            for i in 0..3 {
                x.platform[i] = e.joints[i][3] + 3e-3 * (1.0 + (5.0 * t + i as f64).sin());
                x.elbow[i] = e.joints[i][0];
            }
            x.platform_rotation = e.platform_rotation.into();
            for (n, b) in solvers.iter_mut().enumerate() {
                b.estimate(&x, &v, &a).unwrap();
                worst[n] = worst[n].max(gauss_newton_step(b));
            }
        }
        std::println!(
            "largest Gauss–Newton step at the returned states (B1 structured, dense; D1): {worst:?}"
        );
        // Within the step tolerances (1e-11 m, 1e-10 rad; the max-norm mixes both).
        assert!(worst.iter().all(|&w| w <= 1e-10), "{worst:?}");
    }
}
