//! Rigid kinematics: forward and inverse position, passive angles, link chords (paper eq. 33–34).

// `!(x > tol)` is deliberate: it is true for NaN too, so a NaN can never pass a test.
// Index loops over the three arms read several parallel arrays at once.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::Vector3;

use crate::math::{abs, asin, atan2, sqrt};

use super::error::DeltaError;
use super::geometry::{DeltaGeometry, IkBranch, LOOP_CLOSURE_TOLERANCE};
use super::geometry::{check_finite, wrap};
use super::pose::{LinkChords, PassiveAngles};

impl DeltaGeometry {
    /// Rigid forward kinematics: TCP `p` (m, world) for motor angles `q` (rad). The lower of the
    /// two three-sphere intersections is returned. Same as [`Self::forward_flex`] with δ = 0.
    pub fn forward(&self, q: [f64; 3]) -> Result<Vector3<f64>, DeltaError> {
        self.forward_flex(q, [0.0; 3]).map(|pose| pose.p)
    }

    /// Rigid inverse kinematics, elbow-out branch: motor angles (rad, in `(−π, π]`) placing the
    /// TCP at `p` (m, world).
    pub fn inverse(&self, p: &Vector3<f64>) -> Result<[f64; 3], DeltaError> {
        self.inverse_flex(p, [0.0; 3], IkBranch::ElbowOut)
    }

    /// Passive joint angles of every arm (eq. 33–34) for motor angles `q` (rad), tip deflections
    /// `δ` (m) and TCP `p` (m): the `q_na,i`, `α_i` for which `T_0^{i4}` maps `[l_T, 0, δ_i]` onto
    /// the vector from elbow to platform joint. `α ∈ [−π/2, π/2]`, `q_na ∈ (−π, π]`.
    ///
    /// `p` must close the loops (the output of forward or input of inverse kinematics); the link
    /// direction is taken from it, so a slightly inconsistent `p` gives the angles of the nearest
    /// link direction. Errors: [`DeltaError::NonFinite`]; [`DeltaError::Unreachable`] when the
    /// distance from an elbow to its platform joint differs from the chord length
    /// `√(l_T² + δ_i²)` by more than [`LOOP_CLOSURE_TOLERANCE`] of it (no link of that length
    /// closes the loop).
    pub fn passive_angles(
        &self,
        q: [f64; 3],
        delta: [f64; 3],
        p: &Vector3<f64>,
    ) -> Result<[PassiveAngles; 3], DeltaError> {
        check_finite(&q, "q")?;
        check_finite(&delta, "delta")?;
        self.check_deflections(&delta)?;
        check_finite(p.as_slice(), "p")?;
        let mut out = [PassiveAngles {
            q_na: 0.0,
            alpha: 0.0,
        }; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let u = self.joint_at(i, p) - self.elbow_at(i, q[i]);
            let rho = sqrt(self.lower_arm_sq + delta[i] * delta[i]);
            if !(abs(sqrt(u.norm_squared()) - rho) <= LOOP_CLOSURE_TOLERANCE * rho) {
                check_finite(u.as_slice(), "q/delta/p (overflow)")?;
                return Err(DeltaError::Unreachable { arm: i });
            }
            let (cb, sb) = (self.cos_beta[i], self.sin_beta[i]);
            let ux = cb * u.x + sb * u.y;
            let uy = -sb * u.x + cb * u.y;
            let uz = u.z;
            let sa = (uy / self.lower_arm).clamp(-1.0, 1.0);
            let alpha = asin(sa);
            let x_link = self.lower_arm * sqrt(1.0 - sa * sa);
            // Ry(φ) rotates (x, −z) by +φ: φ = angle(u) − angle([l cos α, δ]).
            let phi = atan2(-uz, ux) - atan2(-delta[i], x_link);
            o.q_na = wrap(wrap(phi) - q[i]);
            o.alpha = alpha;
            check_finite(&[o.q_na, o.alpha], "q/delta/p (overflow)")?;
        }
        Ok(out)
    }

    /// Elbow positions, platform joint positions and unit chord vectors (elbow → platform joint)
    /// for motor angles `q` (rad) and TCP `p` (m), world frame. The simulator and the sensing
    /// arrangements of docs/design.md §4 use them (the chord is the rigid link line).
    pub fn link_chords(&self, q: [f64; 3], p: &Vector3<f64>) -> Result<LinkChords, DeltaError> {
        check_finite(&q, "q")?;
        check_finite(p.as_slice(), "p")?;
        let mut out = LinkChords {
            elbows: [Vector3::zeros(); 3],
            joints: [Vector3::zeros(); 3],
            unit_chords: [Vector3::zeros(); 3],
        };
        for i in 0..3 {
            let e = self.elbow_at(i, q[i]);
            let j = self.joint_at(i, p);
            let s = j - e;
            let n = sqrt(s.norm_squared());
            if !(n > 0.0) {
                return Err(DeltaError::Singular {
                    measure: 0.0,
                    tolerance: self.singular_tol,
                });
            }
            out.elbows[i] = e;
            out.joints[i] = j;
            out.unit_chords[i] = s / n;
        }
        Ok(out)
    }
}
