//! Flexible kinematics: position, velocity and inverse with tip deflections (paper eq. 41–42),
//! and the pose the velocity and acceleration kinematics reuse.

// `!(x > tol)` is deliberate: it is true for NaN too, so a NaN can never pass a test.
// Index loops over the three arms read several parallel arrays at once.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::Vector3;

use crate::math::{acos, atan2, sin_cos, sqrt};

use super::error::DeltaError;
use super::geometry::{DeltaGeometry, IkBranch};
use super::geometry::{check_finite, measure, wrap};
use super::pose::DeltaPose;

impl DeltaGeometry {
    /// Flexible forward kinematics, closed form of eq. 42: motor angles `q` (rad) and tip
    /// deflections `δ` (m, along each link base frame's +z) → the full [`DeltaPose`] (TCP plus
    /// what the velocity and acceleration kinematics reuse).
    ///
    /// Each platform joint lies on the sphere of radius `√(l_T² + δ_i²)` around its elbow; the
    /// TCP is therefore on the sphere of that radius around `c_i = elbow_i − Rz(β_i)[r,0,0]`.
    /// Of the two intersections (mirror images in the plane of the `c_i`) the lower one is
    /// returned.
    ///
    /// Errors: [`DeltaError::NonFinite`]; [`DeltaError::DeflectionTooLarge`] (`|δ_i| ≥ l_T`);
    /// [`DeltaError::NoIntersection`] when the spheres miss;
    /// [`DeltaError::Singular`] when the `c_i` are collinear or the platform lies in their plane
    /// within the tolerance (the direct singularity: measured as height over the plane divided
    /// by the sphere radius).
    #[inline]
    pub fn forward_flex(&self, q: [f64; 3], delta: [f64; 3]) -> Result<DeltaPose, DeltaError> {
        // One test catches any NaN or infinity among the six inputs.
        if !(q[0] + q[1] + q[2] + delta[0] + delta[1] + delta[2]).is_finite() {
            check_finite(&q, "q")?;
            check_finite(&delta, "delta")?;
            return Err(DeltaError::NonFinite {
                argument: "q/delta",
            });
        }
        self.check_deflections(&delta)?;
        let l = self.upper_arm;
        let mut cq = [0.0; 3];
        let mut sq = [0.0; 3];
        let mut c = [Vector3::zeros(); 3];
        let mut rho2 = [0.0; 3];
        for i in 0..3 {
            let (s, co) = sin_cos(q[i]);
            sq[i] = s;
            cq[i] = co;
            let h = self.offset + l * co;
            c[i] = Vector3::new(h * self.cos_beta[i], h * self.sin_beta[i], -l * s);
            rho2[i] = self.lower_arm_sq + delta[i] * delta[i];
        }
        let e2 = c[1] - c[0];
        let e3 = c[2] - c[0];
        let n = e2.cross(&e3);
        let n2 = n.norm_squared();
        let e22 = e2.norm_squared();
        let e33 = e3.norm_squared();
        self.check_centres_plane(n2, e22, e33)?;
        let tol2 = self.singular_tol * self.singular_tol;
        // v0: point of the centres' plane (relative to c_0) on all three radical planes.
        let h2 = e22 + rho2[0] - rho2[1];
        let h3 = e33 + rho2[0] - rho2[2];
        let inv_n2 = 1.0 / n2;
        let v0 = (e3.cross(&n) * h2 + n.cross(&e2) * h3) * (0.5 * inv_n2);
        // disc = squared height of the TCP above the centres' plane; disc / ρ_0² is the
        // squared sine of the chord's elevation over that plane.
        let disc = rho2[0] - v0.norm_squared();
        if !(disc >= tol2 * rho2[0]) {
            return if !disc.is_finite() {
                Err(DeltaError::NonFinite {
                    argument: "q/delta (overflow)",
                })
            } else if disc < -tol2 * rho2[0] {
                Err(DeltaError::NoIntersection)
            } else {
                Err(DeltaError::Singular {
                    measure: measure(if disc > 0.0 { disc } else { 0.0 }, rho2[0]),
                    tolerance: self.singular_tol,
                })
            };
        }
        // The direct singularity itself, `|det[û_1 û_2 û_3]| > tol` (`det = t |n|²`, `t² |n|² =
        // disc`): the tests above are relative to the centres' triangle, which can be tiny (the
        // centres nearly coincide and the chords are parallel) while both pass.
        let rho_prod = rho2[0] * rho2[1] * rho2[2];
        if !(disc * n2 > tol2 * rho_prod) {
            return Err(DeltaError::Singular {
                measure: measure(disc * n2, rho_prod),
                tolerance: self.singular_tol,
            });
        }
        // Height above the plane along n, signed so that the solution is the lower one.
        let t = sqrt(disc * inv_n2);
        let t = if n.z > 0.0 { -t } else { t };
        let p = c[0] + v0 + n * t;
        if !(p.x + p.y + p.z).is_finite() {
            return Err(DeltaError::NonFinite {
                argument: "q/delta (overflow)",
            });
        }
        Ok(DeltaPose {
            p,
            chords: [p - c[0], p - c[1], p - c[2]],
            cos_q: cq,
            sin_q: sq,
            delta,
        })
    }

    /// Flexible forward kinematics (eq. 42, as [`Self::forward_flex`]) and the TCP velocity
    /// (as [`DeltaPose::tcp_velocity`]) in one pass: motor angles `q` (rad), tip deflections `δ`
    /// (m), motor rates `q̇` (rad/s), deflection rates `δ̇` (m/s) → the [`DeltaPose`] and `ṗ`
    /// (m/s, world frame). Equal to calling the two in sequence up to round-off; the errors are
    /// theirs ([`DeltaError::NonFinite`], [`DeltaError::DeflectionTooLarge`],
    /// [`DeltaError::NoIntersection`], [`DeltaError::Singular`]).
    ///
    /// Why it is faster: with `c_i` the sphere centres, `e_2 = c_1 − c_0`, `e_3 = c_2 − c_0`,
    /// `n = e_2 × e_3` and the TCP `p = c_0 + v_0 + t n`, the chords are `s_i = p − c_i =
    /// s_0 − e_i`, so the cofactors of the chord matrix are `s_0 × e_3`, `e_2 × s_0` and
    /// `n` minus both, its determinant is `s_0·n = t |n|²` (`v_0 ⊥ n`), and `1/det = t / disc`
    /// (`t² |n|² = disc`). Every term of `ṗ = Σ cof_i (s_i·b_i q̇_i + δ_i δ̇_i) / det` is then a
    /// polynomial in `t` whose coefficients are known before the square root that yields `t`:
    /// `ṗ = t (P / disc + R / |n|²) + Q / |n|²`. The velocity costs a few multiply-adds after the
    /// square root instead of a second chain of cross products and a division. The direct
    /// singularity test of [`DeltaPose::tcp_velocity`], `det² > tol² Π|s_i|²`, becomes
    /// `disc |n|² > tol² Π ρ_i²` (`|s_i|² = ρ_i² = l_T² + δ_i²`).
    #[inline]
    pub fn forward_flex_velocity(
        &self,
        q: [f64; 3],
        delta: [f64; 3],
        qdot: [f64; 3],
        delta_dot: [f64; 3],
    ) -> Result<(DeltaPose, Vector3<f64>), DeltaError> {
        if !(q[0] + q[1] + q[2] + delta[0] + delta[1] + delta[2]).is_finite() {
            check_finite(&q, "q")?;
            check_finite(&delta, "delta")?;
            return Err(DeltaError::NonFinite {
                argument: "q/delta",
            });
        }
        self.check_deflections(&delta)?;
        if !(qdot[0] + qdot[1] + qdot[2] + delta_dot[0] + delta_dot[1] + delta_dot[2]).is_finite() {
            return Err(DeltaError::NonFinite {
                argument: "qdot/delta_dot",
            });
        }
        let l = self.upper_arm;
        let mut cq = [0.0; 3];
        let mut sq = [0.0; 3];
        let mut c = [Vector3::zeros(); 3];
        let mut b = [Vector3::zeros(); 3];
        let mut rho2 = [0.0; 3];
        for i in 0..3 {
            let (s, co) = sin_cos(q[i]);
            sq[i] = s;
            cq[i] = co;
            let h = self.offset + l * co;
            c[i] = Vector3::new(h * self.cos_beta[i], h * self.sin_beta[i], -l * s);
            // Elbow velocity per unit motor rate (as `DeltaPose::b`).
            let ls = -l * s;
            b[i] = Vector3::new(ls * self.cos_beta[i], ls * self.sin_beta[i], -l * co);
            rho2[i] = self.lower_arm_sq + delta[i] * delta[i];
        }
        let e2 = c[1] - c[0];
        let e3 = c[2] - c[0];
        let n = e2.cross(&e3);
        let n2 = n.norm_squared();
        let e22 = e2.norm_squared();
        let e33 = e3.norm_squared();
        self.check_centres_plane(n2, e22, e33)?;
        let tol2 = self.singular_tol * self.singular_tol;
        let h2 = e22 + rho2[0] - rho2[1];
        let h3 = e33 + rho2[0] - rho2[2];
        let inv_n2 = 1.0 / n2;
        // u3 = e3 × n, u2 = n × e2: v0 (as in `forward_flex`) and, negated, the t-parts of the
        // cofactors.
        let u3 = e3.cross(&n);
        let u2 = n.cross(&e2);
        let v0 = (u3 * h2 + u2 * h3) * (0.5 * inv_n2);
        let disc = rho2[0] - v0.norm_squared();
        if !(disc >= tol2 * rho2[0]) {
            return if !disc.is_finite() {
                Err(DeltaError::NonFinite {
                    argument: "q/delta (overflow)",
                })
            } else if disc < -tol2 * rho2[0] {
                Err(DeltaError::NoIntersection)
            } else {
                Err(DeltaError::Singular {
                    measure: measure(if disc > 0.0 { disc } else { 0.0 }, rho2[0]),
                    tolerance: self.singular_tol,
                })
            };
        }
        // The velocity's direct-singularity test (det² = disc |n|², |s_i|² = ρ_i²).
        let norms2 = rho2[0] * rho2[1] * rho2[2];
        if !(disc * n2 > tol2 * norms2) {
            return Err(DeltaError::Singular {
                measure: measure(disc * n2, norms2),
                tolerance: self.singular_tol,
            });
        }
        // Cofactors cof_i = C_i + t D_i and right-hand sides rhs_i = A_i + t B_i.
        let c1 = v0.cross(&e3);
        let c2 = e2.cross(&v0);
        let cc = [n - c1 - c2, c1, c2];
        let dd = [u3 + u2, -u3, -u2];
        let mut pp = Vector3::zeros();
        let mut qq = Vector3::zeros();
        let mut rr = Vector3::zeros();
        let e = [Vector3::zeros(), e2, e3];
        for i in 0..3 {
            let a = (v0 - e[i]).dot(&b[i]) * qdot[i] + delta[i] * delta_dot[i];
            let bb = n.dot(&b[i]) * qdot[i];
            pp += cc[i] * a;
            qq += cc[i] * bb + dd[i] * a;
            rr += dd[i] * bb;
        }
        let inv_disc = 1.0 / disc;
        // The square root is the last step of the chain; everything above ran beside it.
        let t = sqrt(disc * inv_n2);
        let t = if n.z > 0.0 { -t } else { t };
        let p = c[0] + v0 + n * t;
        let v = (pp * inv_disc + rr * inv_n2) * t + qq * inv_n2;
        if !(p.x + p.y + p.z).is_finite() {
            return Err(DeltaError::NonFinite {
                argument: "q/delta (overflow)",
            });
        }
        check_finite(v.as_slice(), "qdot/delta_dot (overflow)")?;
        Ok((
            DeltaPose {
                p,
                chords: [p - c[0], p - c[1], p - c[2]],
                cos_q: cq,
                sin_q: sq,
                delta,
            },
            v,
        ))
    }

    /// Inverse kinematics with given tip deflections `δ` (m) and elbow branch: the motor angles
    /// (rad, in `(−π, π]`) for which the flexible links (effective length `√(l_T² + δ_i²)`) reach
    /// the platform joints of TCP `p`. Closed form per arm: in the arm frame, with the platform
    /// joint at `(x, y, z)` relative to the shoulder, `x cos q − z sin q = K`,
    /// `K = (x² + y² + z² + L² − l_T² − δ²) / 2L`.
    ///
    /// Errors: [`DeltaError::NonFinite`]; [`DeltaError::Unreachable`] (first arm out of reach);
    /// [`DeltaError::Singular`] if a platform joint lies on its motor axis (every angle works).
    pub fn inverse_flex(
        &self,
        p: &Vector3<f64>,
        delta: [f64; 3],
        branch: IkBranch,
    ) -> Result<[f64; 3], DeltaError> {
        check_finite(p.as_slice(), "p")?;
        check_finite(&delta, "delta")?;
        self.check_deflections(&delta)?;
        let l = self.upper_arm;
        let mut q = [0.0; 3];
        for (i, qi) in q.iter_mut().enumerate() {
            let (cb, sb) = (self.cos_beta[i], self.sin_beta[i]);
            let x = cb * p.x + sb * p.y - self.offset;
            let y = -sb * p.x + cb * p.y;
            let z = p.z;
            let rho2 = self.lower_arm_sq + delta[i] * delta[i];
            let k = (x * x + y * y + z * z + l * l - rho2) / (2.0 * l);
            let r2 = x * x + z * z;
            // Platform joint on the motor axis line: the elbow angle is undetermined.
            if !(r2 > self.singular_tol * self.singular_tol * rho2) {
                return Err(DeltaError::Singular {
                    measure: measure(r2, rho2),
                    tolerance: self.singular_tol,
                });
            }
            if k * k > r2 {
                return Err(DeltaError::Unreachable { arm: i });
            }
            let ratio = (k / sqrt(r2)).clamp(-1.0, 1.0);
            let gamma = atan2(z, x);
            let a = acos(ratio);
            *qi = match branch {
                IkBranch::ElbowOut => wrap(-gamma - a),
                IkBranch::ElbowIn => wrap(-gamma + a),
            };
        }
        check_finite(&q, "p/delta (overflow)")?;
        Ok(q)
    }

    /// The state for velocity/acceleration kinematics from motor angles `q` (rad), deflections
    /// `δ` (m) and a TCP `p` (m) that closes the loops (e.g. an inverse-kinematics target).
    /// Errors: [`DeltaError::NonFinite`].
    pub fn pose(
        &self,
        q: [f64; 3],
        delta: [f64; 3],
        p: &Vector3<f64>,
    ) -> Result<DeltaPose, DeltaError> {
        check_finite(&q, "q")?;
        check_finite(&delta, "delta")?;
        self.check_deflections(&delta)?;
        check_finite(p.as_slice(), "p")?;
        let mut pose = DeltaPose {
            p: *p,
            chords: [Vector3::zeros(); 3],
            cos_q: [0.0; 3],
            sin_q: [0.0; 3],
            delta,
        };
        for i in 0..3 {
            let (s, c) = sin_cos(q[i]);
            pose.sin_q[i] = s;
            pose.cos_q[i] = c;
            pose.chords[i] = self.joint_at(i, p) - self.elbow_at(i, q[i]);
            check_finite(&[pose.chords[i].norm_squared()], "p (overflow)")?;
        }
        Ok(pose)
    }
}
