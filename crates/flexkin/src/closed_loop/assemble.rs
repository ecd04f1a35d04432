//! A solved cycle's outcome: the estimate assembled from the state and its rates, or the
//! inconsistency error naming the measured channel the innovation points at.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

use nalgebra::{SVector, Vector3};

use super::error::LoopError;
use super::estimate::{LoopEstimate, LoopQuality};
use super::readings::{Channel, Reading};
use super::shape::QUADRATURE_POINTS;
use super::slots::{NR, NZ, Slots, leg_slot};
use super::state::LoopSensor;
use crate::math::abs;

impl<const K: usize> LoopSensor<K> {
    /// The distance (max-norm, scaled) of the solution `z` from the prediction, if there was one;
    /// [`LoopError::BranchJump`] beyond [`LoopOptions::jump_tolerance`](super::LoopOptions::jump_tolerance).
    pub(super) fn jump_check(
        &self,
        z: &Slots,
        pred: Option<&(Slots, SVector<f64, NR>)>,
    ) -> Result<Option<f64>, LoopError> {
        let distance = pred.map(|(p, _)| {
            let mut m = 0.0f64;
            for c in 0..self.n_active {
                let s = self.act[c];
                m = m.max(abs(z[s] - p[s]) / self.scale[s]);
            }
            m
        });
        if let Some(d) = distance
            && !(d <= self.options.jump_tolerance)
        {
            return Err(LoopError::BranchJump { distance: d });
        }
        Ok(distance)
    }

    /// The self-check record of a solved cycle with final residual `r` (scaled): its position
    /// rows in m, its orientation rows in rad.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn quality(
        &self,
        r: &SVector<f64, NR>,
        iterations: usize,
        refreshes: usize,
        at_residual_floor: bool,
        condition: f64,
        innovation: Option<f64>,
        prediction_distance: Option<f64>,
    ) -> LoopQuality {
        let (mut res_pos, mut res_ang) = (0.0f64, 0.0f64);
        for i in 0..3 {
            for k in 0..3 {
                res_pos = res_pos.max(abs(r[6 * i + k]));
                res_ang = res_ang.max(abs(r[6 * i + 3 + k]));
            }
        }
        LoopQuality {
            iterations,
            refreshes,
            at_residual_floor,
            residual_position: res_pos * self.geometry.lower_arm(),
            residual_angle: res_ang,
            condition,
            innovation,
            prediction_distance,
        }
    }

    /// The inconsistency error for the innovation `r` at state `z`: the measured channel whose
    /// loop-closure column is most nearly parallel to `r`.
    pub(super) fn inconsistent(&self, z: &Slots, r: &SVector<f64, NR>) -> LoopError {
        let (_, d) = self.residual_and_derivatives(z);
        let rn = r.norm();
        let (mut best, mut fit) = (None, 0.0f64);
        for s in 0..NZ {
            if self.active[s] {
                continue;
            }
            let channel = if s >= 24 {
                Channel {
                    reading: Reading::Motor,
                    link: s - 24,
                }
            } else if s < 6 {
                Channel {
                    reading: Reading::PlatformRotation,
                    link: s - 3,
                }
            } else {
                let (link, k) = ((s - 6) / 6, (s - 6) % 6);
                let reading = match k {
                    0 => Reading::Elbow,
                    3 => Reading::Platform,
                    4 => Reading::TipSlope,
                    _ => continue,
                };
                Channel { reading, link }
            };
            let col = d.column(s);
            let cn = col.norm();
            if cn > 0.0 && rn > 0.0 {
                let cos = abs(col.dot(r)) / (cn * rn);
                if cos > fit {
                    fit = cos;
                    best = Some(channel);
                }
            }
        }
        let named = fit > 0.9;
        LoopError::Inconsistent {
            innovation: r.amax(),
            channel: if named { best } else { None },
            fit: if named { fit } else { 0.0 },
        }
    }

    /// The estimate of a solved cycle from the state `z` and its rates and accelerations
    /// (every slot, unscaled), with the links' tangent angles' `(sin, cos)` at the quadrature
    /// points when the solver kept them (`tangents`). Errors: [`LoopError::NonFinite`] on overflow,
    /// [`LoopError::OutOfRange`] beyond the deflection limit.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn assemble(
        &self,
        z: &Slots,
        zdot: &Slots,
        zddot: &Slots,
        iterations: usize,
        residual: f64,
        quality: LoopQuality,
        tangents: Option<&[[(f64, f64); QUADRATURE_POINTS]; 3]>,
    ) -> Result<LoopEstimate<K>, LoopError> {
        let finite = z.iter().chain(zdot).chain(zddot).all(|v| v.is_finite());
        if !finite {
            return Err(LoopError::NonFinite {
                argument: "loop closure (overflow)",
            });
        }
        let mut est = LoopEstimate {
            deflection: [0.0; 3],
            deflection_rate: [0.0; 3],
            deflection_acc: [0.0; 3],
            tip_slope: [0.0; 3],
            amplitudes: [[0.0; K]; 3],
            amplitude_rates: [[0.0; K]; 3],
            amplitude_accs: [[0.0; K]; 3],
            tcp: Vector3::new(z[0], z[1], z[2]),
            tcp_rate: Vector3::new(zdot[0], zdot[1], zdot[2]),
            tcp_acc: Vector3::new(zddot[0], zddot[1], zddot[2]),
            platform_rotation: Vector3::new(z[3], z[4], z[5]),
            joints: [[0.0; 4]; 3],
            iterations,
            residual,
            quality,
        };
        let mut all_finite = true;
        for i in 0..3 {
            let a = Self::amplitudes(z, i);
            let (ad, add) = (Self::amplitudes(zdot, i), Self::amplitudes(zddot, i));
            // The tangent angles' sines and cosines at `z` if the solver kept them.
            let k = match tangents {
                Some(sc) => self.shape.tip_deflection_kinematics_at(&sc[i], &ad, &add),
                None => self.shape.tip_deflection_kinematics(&a, &ad, &add),
            };
            all_finite &= k.iter().all(|v| v.is_finite());
            est.amplitude_rates[i] = ad;
            est.amplitude_accs[i] = add;
            est.deflection[i] = k[0];
            est.deflection_rate[i] = k[1];
            est.deflection_acc[i] = k[2];
            est.tip_slope[i] = self.shape.tip_slope(&a);
            est.amplitudes[i] = a;
            for m in 0..4 {
                est.joints[i][m] = z[leg_slot(i, m)];
            }
        }
        let limit = self.options.deflection_limit * self.shape.length;
        for (link, &deflection) in est.deflection.iter().enumerate() {
            // NaN falls through to the finiteness check below.
            if abs(deflection) > limit {
                return Err(LoopError::OutOfRange {
                    link,
                    deflection,
                    limit,
                });
            }
        }
        // The tip kinematics multiply rates and accelerations: inputs near the f64 range (e.g.
        // motor accelerations of 1e308 rad/s²) overflow there although the state stayed finite.
        if !(all_finite && est.tip_slope.iter().all(|v| v.is_finite())) {
            return Err(LoopError::NonFinite {
                argument: "tip deflection kinematics (overflow: rates or accelerations too large)",
            });
        }
        Ok(est)
    }
}
