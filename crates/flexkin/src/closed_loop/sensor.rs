//! The closed-loop virtual sensor's public face: construction, options, and the cycle's
//! contract ([`LoopSensor::estimate`], [`LoopSensor::estimate_or_hold`]); the state is in
//! `state.rs`, the solvers it dispatches to in `cycle.rs` and `reference.rs`.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use core::f64::consts::PI;

use nalgebra::SVector;

use super::error::LoopError;
use super::estimate::{LoopEstimate, SampleStatus};
use super::options::{COAST_SAMPLES, LoopOptions, LoopSolver, MAX_LOOP_ITERATIONS};
use super::readings::{Arrangement, JointReadings};
use super::shape::LinkShape;
use super::slots::{NR, NZ, Slots, leg_slot};
use super::state::LoopSensor;
use crate::delta::DeltaGeometry;
use crate::math::abs;

impl<const K: usize> LoopSensor<K> {
    /// A sensor for `geometry` (its lower-arm length must equal the shape's link length) and
    /// `arrangement`, with the options [`LoopOptions::for_arrangement`]. Errors:
    /// [`LoopError::Underdetermined`] when the arrangement cannot fix `K` modes (A, A′: `K` = 1;
    /// B: `K` ≤ 2; C: `K` = 1; D: `K` ≤ 2; E: `K` = 1), [`LoopError::InvalidParameter`] for a
    /// length mismatch or `K` > 2.
    pub fn new(
        geometry: DeltaGeometry,
        shape: LinkShape<K>,
        arrangement: Arrangement,
    ) -> Result<Self, LoopError> {
        if K == 0 || K > 2 {
            return Err(LoopError::InvalidParameter {
                parameter: "modes (1 or 2)",
                value: K as f64,
            });
        }
        let l = geometry.lower_arm();
        if !(abs(shape.length - l) <= 1e-12 * l) {
            return Err(LoopError::InvalidParameter {
                parameter: "shape length (must equal the lower arm)",
                value: shape.length,
            });
        }
        let unknowns = arrangement.unknowns(K);
        if arrangement == Arrangement::RootTangentSlope && K != 1 {
            return Err(LoopError::Underdetermined {
                modes: K,
                unknowns,
                reason: "one tip-slope reading per link fixes one mode; the second pinned-pinned \
                         mode does not turn the tip relative to the root tangent (unknowns given)",
            });
        }
        if unknowns > NR {
            return Err(LoopError::Underdetermined {
                modes: K,
                unknowns,
                reason: "more unknowns than the 18 loop-closure equations (unknowns given)",
            });
        }
        let mut active = [false; NZ];
        let mut scale = [1.0; NZ];
        for s in 0..6 {
            // D and E read the platform's rotation (slots 3..6) from the IMU.
            active[s] = s < 3 || !arrangement.measures_platform_rotation();
        }
        for s in 0..3 {
            scale[s] = l;
        }
        for i in 0..3 {
            for k in 0..4 {
                active[leg_slot(i, k)] = true;
            }
            for k in 0..K {
                active[leg_slot(i, 4 + k)] = arrangement != Arrangement::RootTangentSlope;
                scale[leg_slot(i, 4 + k)] = l / PI;
            }
            match arrangement {
                Arrangement::PlatformJoint | Arrangement::PlatformJointAndImu => {
                    active[leg_slot(i, 3)] = false
                }
                Arrangement::Elbow => active[leg_slot(i, 0)] = false,
                Arrangement::PlatformAndElbow => {
                    active[leg_slot(i, 3)] = false;
                    active[leg_slot(i, 0)] = false;
                }
                Arrangement::RootTangentSlope | Arrangement::Imu => {}
            }
        }
        let mut act = [0usize; NR];
        let mut n_active = 0;
        for s in 0..NZ {
            if active[s] {
                act[n_active] = s;
                n_active += 1;
            }
        }
        debug_assert_eq!(n_active, unknowns);
        // The structured solver's arm blocks (3 or 4 own unknowns, the whole platform pose
        // unknown); D and E, with the platform's rotation measured, use the dense solver.
        let mut own = [0usize; 4];
        let mut n_own = 0;
        if !arrangement.measures_platform_rotation() {
            for k in 0..6 {
                if active[leg_slot(0, k)] {
                    own[n_own] = k;
                    n_own += 1;
                }
            }
            debug_assert_eq!(6 + 3 * n_own, n_active);
        }
        let rz = [
            geometry.arm_frame(0)?,
            geometry.arm_frame(1)?,
            geometry.arm_frame(2)?,
        ];
        Ok(Self {
            geometry,
            shape,
            arrangement,
            options: LoopOptions::for_arrangement(arrangement),
            active,
            scale,
            act,
            n_active,
            own,
            n_own,
            rz,
            z: [0.0; NZ],
            warm: false,
            factor: None,
            hist: [[0.0; NZ]; 3],
            hist_r: [SVector::zeros(); 3],
            last_r: SVector::zeros(),
            hist_len: 0,
            gap: 0,
            cond_v: SVector::zeros(),
            last_good: None,
        })
    }

    /// Replaces the Newton options (start from [`LoopOptions::for_arrangement`] to keep the
    /// arrangement's defaults: D and E flag at a lower condition). Errors: a tolerance or the condition limit not a positive
    /// finite number, an innovation or jump tolerance or the deflection limit not positive
    /// (infinity allowed: check off), or `max_iterations` outside `1..=`[`MAX_LOOP_ITERATIONS`].
    pub fn with_options(mut self, options: LoopOptions) -> Result<Self, LoopError> {
        for (parameter, value) in [
            ("position_tolerance", options.position_tolerance),
            ("angle_tolerance", options.angle_tolerance),
            ("condition_limit", options.condition_limit),
        ] {
            if !(value > 0.0 && value.is_finite()) {
                return Err(LoopError::InvalidParameter { parameter, value });
            }
        }
        for (parameter, value) in [
            ("innovation_tolerance", options.innovation_tolerance),
            ("jump_tolerance", options.jump_tolerance),
            ("deflection_limit", options.deflection_limit),
        ] {
            if !(value > 0.0) {
                return Err(LoopError::InvalidParameter { parameter, value });
            }
        }
        if options.max_iterations == 0 || options.max_iterations > MAX_LOOP_ITERATIONS {
            return Err(LoopError::InvalidParameter {
                parameter: "max_iterations (1..=1000)",
                value: options.max_iterations as f64,
            });
        }
        self.options = options;
        Ok(self)
    }

    /// Whether cycles run the dense solver: when the options ask for it, and always for the
    /// arrangements that measure the platform's rotation (D, E), which the structured solver's
    /// arm blocks (the whole platform pose unknown) do not cover.
    pub fn dense(&self) -> bool {
        self.options.solver == LoopSolver::Dense || self.arrangement.measures_platform_rotation()
    }

    /// The sensing arrangement.
    pub fn arrangement(&self) -> Arrangement {
        self.arrangement
    }

    /// The link model.
    pub fn shape(&self) -> &LinkShape<K> {
        &self.shape
    }

    /// Forgets the warm start, the prediction history and the last good estimate: the next
    /// cycle starts from the rigid pose of its motor angles.
    pub fn reset(&mut self) {
        self.warm = false;
        self.factor = None;
        self.hist_len = 0;
        self.gap = 0;
        self.cond_v = SVector::zeros();
        self.last_good = None;
    }

    /// The options in use.
    pub fn options(&self) -> &LoopOptions {
        &self.options
    }

    /// Number of unknowns of the loop-closure system (18 unless least squares).
    pub fn unknowns(&self) -> usize {
        self.arrangement.unknowns(K)
    }

    /// Writes the arrangement's inputs (value, rate or acceleration readings) into slots.
    pub(super) fn inputs(
        &self,
        u: &JointReadings,
        out: &mut Slots,
        what: &'static str,
    ) -> Result<(), LoopError> {
        Self::check(&u.motor, what)?;
        out[24..27].copy_from_slice(&u.motor);
        match self.arrangement {
            Arrangement::PlatformJoint | Arrangement::PlatformJointAndImu => {
                Self::check(&u.platform, what)?;
                for i in 0..3 {
                    out[leg_slot(i, 3)] = u.platform[i];
                }
            }
            Arrangement::Elbow => {
                Self::check(&u.elbow, what)?;
                for i in 0..3 {
                    out[leg_slot(i, 0)] = u.elbow[i];
                }
            }
            Arrangement::PlatformAndElbow => {
                Self::check(&u.platform, what)?;
                Self::check(&u.elbow, what)?;
                for i in 0..3 {
                    out[leg_slot(i, 3)] = u.platform[i];
                    out[leg_slot(i, 0)] = u.elbow[i];
                }
            }
            Arrangement::RootTangentSlope => {
                Self::check(&u.tip_slope, what)?;
                let per = self.shape.tip_psi[0];
                for i in 0..3 {
                    out[leg_slot(i, 4)] = u.tip_slope[i] / per;
                }
            }
            Arrangement::Imu => {}
        }
        if self.arrangement.measures_platform_rotation() {
            Self::check(&u.platform_rotation, what)?;
            out[3..6].copy_from_slice(&u.platform_rotation);
        }
        Ok(())
    }

    /// Rigid start: the rigid pose of the motor angles, zero amplitudes, `φ = q_a + q_na`,
    /// `ψ = −α`.
    pub(super) fn rigid_start(&mut self, q: [f64; 3]) -> Result<(), LoopError> {
        let g = &self.geometry;
        let p = g.forward(q)?;
        let pa = g.passive_angles(q, [0.0; 3], &p)?;
        let mut z = [0.0; NZ];
        z[0] = p.x;
        z[1] = p.y;
        z[2] = p.z;
        for i in 0..3 {
            z[leg_slot(i, 0)] = pa[i].q_na;
            z[leg_slot(i, 1)] = pa[i].alpha;
            z[leg_slot(i, 2)] = -pa[i].alpha;
            z[leg_slot(i, 3)] = q[i] + pa[i].q_na;
        }
        self.z = z;
        self.warm = true;
        Ok(())
    }

    /// One control cycle: readings (rad), their rates (rad/s) and accelerations (rad/s²) →
    /// [`LoopEstimate`]. The state moves to the new solution only on success.
    ///
    /// The cycle checks itself: Newton starts from the state the last three good cycles predict
    /// (quadratic extrapolation; the previous solution before there are three), the innovation
    /// (residual there with the new readings, minus the residual the history predicts — zero
    /// for the square arrangements) must stay within [`LoopOptions::innovation_tolerance`], the
    /// warm-started iteration falls back to full Newton before giving up, a residual at
    /// [`RESIDUAL_FLOOR`](crate::closed_loop::RESIDUAL_FLOOR) is accepted, and the solution must stay within
    /// [`LoopOptions::jump_tolerance`] of the prediction. [`LoopEstimate::quality`] records how.
    ///
    /// Errors: [`LoopError::NonFinite`] for a used input that is NaN/inf,
    /// [`LoopError::Inconsistent`], [`LoopError::NotConverged`], [`LoopError::BranchJump`],
    /// [`LoopError::OutOfRange`], [`LoopError::Singular`], [`LoopError::Kinematics`] (rigid
    /// start out of the workspace).
    pub fn estimate(
        &mut self,
        reading: &JointReadings,
        rate: &JointReadings,
        acc: &JointReadings,
    ) -> Result<LoopEstimate<K>, LoopError> {
        let mut zin = [0.0; NZ];
        self.inputs(reading, &mut zin, "reading")?;
        let mut ud = [0.0; NZ];
        self.inputs(rate, &mut ud, "rate")?;
        let mut udd = [0.0; NZ];
        self.inputs(acc, &mut udd, "acceleration")?;
        // The dense solver keeps its factor across cycles; the structured one refactors each
        // cycle (saving the 5 kB dense factor would cost it a copy per cycle).
        let dense = self.dense();
        let (saved, saved_warm) = (self.z, self.warm);
        let saved_factor = if dense { self.factor } else { None };
        // Cold start on the first cycle and when re-acquiring after more than COAST_SAMPLES
        // failed ones: the stale warm start could lead Newton onto another solution branch; the
        // rigid pose (zero amplitudes) leads it to the one of small deflections.
        if !self.warm || self.gap > COAST_SAMPLES {
            if let Err(e) = self.rigid_start(reading.motor) {
                self.gap = self.gap.saturating_add(1);
                return Err(e);
            }
            self.factor = None;
            self.hist_len = 0;
        }
        let result = if dense {
            self.solve_dense(&zin, &ud, &udd)
        } else {
            self.solve_structured(&zin, &ud, &udd)
        };
        match &result {
            Ok(e) => {
                if self.gap > 0 {
                    self.hist_len = 0;
                }
                self.hist[2] = self.hist[1];
                self.hist[1] = self.hist[0];
                self.hist[0] = self.z;
                self.hist_r[2] = self.hist_r[1];
                self.hist_r[1] = self.hist_r[0];
                self.hist_r[0] = self.last_r;
                self.hist_len = (self.hist_len + 1).min(3);
                self.gap = 0;
                self.last_good = Some(*e);
            }
            Err(_) => {
                self.z = saved;
                if dense {
                    self.factor = saved_factor;
                }
                self.warm = saved_warm;
                self.gap = self.gap.saturating_add(1);
            }
        }
        result
    }

    /// [`Self::estimate`] for a controller that must not stop: on failure the last good
    /// estimate with [`SampleStatus::Held`] (the error inside), else the new one with its
    /// status ([`Self::status`]). A later good sample recovers by itself (no [`Self::reset`]).
    /// Errors: only when a cycle fails before any good one (nothing to hold).
    pub fn estimate_or_hold(
        &mut self,
        reading: &JointReadings,
        rate: &JointReadings,
        acc: &JointReadings,
    ) -> Result<(LoopEstimate<K>, SampleStatus), LoopError> {
        match self.estimate(reading, rate, acc) {
            Ok(e) => Ok((e, self.status(&e))),
            Err(err) => match self.last_good {
                Some(g) => Ok((g, SampleStatus::Held(err))),
                None => Err(err),
            },
        }
    }

    /// The status of a successful cycle's estimate: [`SampleStatus::IllConditioned`] above
    /// [`LoopOptions::condition_limit`], else [`SampleStatus::Unchecked`] without a prediction,
    /// else [`SampleStatus::Ok`].
    pub fn status(&self, e: &LoopEstimate<K>) -> SampleStatus {
        if !(e.quality.condition <= self.options.condition_limit) {
            SampleStatus::IllConditioned
        } else if e.quality.innovation.is_none() {
            SampleStatus::Unchecked
        } else {
            SampleStatus::Ok
        }
    }

    /// The last good estimate (what [`Self::estimate_or_hold`] holds), if any since the last
    /// [`Self::reset`].
    pub fn last_good(&self) -> Option<&LoopEstimate<K>> {
        self.last_good.as_ref()
    }
}

#[cfg(test)]
mod tests {
    //! The condition estimate against an independent SVD.
    use super::*;
    use crate::math::sqrt;

    #[test]
    fn condition_estimate_brackets_the_svd() {
        // Independent truth: nalgebra's SVD of the same Jacobian. With `‖J‖_F ∈ [σ_max,
        // √n σ_max]` and inverse iteration converging to `σ_min`, the estimate lies in
        // `[κ₂, √n κ₂]` once the vector has converged (a few cycles at one pose).
        let g = DeltaGeometry::paper();
        for arr in [Arrangement::PlatformJoint, Arrangement::RootTangentSlope] {
            let shape = LinkShape::<1>::pinned_pinned(g.lower_arm()).unwrap();
            let mut s = LoopSensor::new(g, shape, arr).unwrap();
            for q in [[0.3, -0.15, 0.42], [0.0, 0.0, 0.0], [-0.45, 0.5, 0.1]] {
                let p = g.forward(q).unwrap();
                let pa = g.passive_angles(q, [0.0; 3], &p).unwrap();
                let r = JointReadings {
                    motor: q,
                    platform: [0, 1, 2].map(|i| q[i] + pa[i].q_na),
                    elbow: [0, 1, 2].map(|i| pa[i].q_na),
                    tip_slope: [0.0; 3],
                    platform_rotation: [0.0; 3],
                };
                s.reset();
                let zero = JointReadings::default();
                let mut e = s.estimate(&r, &zero, &zero).unwrap();
                for _ in 0..30 {
                    e = s.estimate(&r, &zero, &zero).unwrap();
                }
                let j = s.active_columns(&s.residual_and_derivatives(&s.z).1);
                let sv = j.svd(false, false).singular_values;
                let kappa = sv.max() / sv.min();
                let est = e.quality.condition;
                println!(
                    "{arr:?} {q:?}: estimate {est:.4e}, SVD {kappa:.4e}, residual {:.2e}",
                    e.residual
                );
                assert!(est >= kappa * (1.0 - 1e-6), "{est} < {kappa}");
                assert!(
                    est <= kappa * sqrt(NR as f64) * (1.0 + 1e-6),
                    "{est} > √18 {kappa}"
                );
            }
        }
    }
}
