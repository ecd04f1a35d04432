//! Rigid Delta kinematics computed independently of the core crate (used for the initial pose,
//! for consistent initial velocities and as the rigid reference in tests): elbow positions, the
//! three-sphere intersection and the passive angles of docs/design.md §3.
//!
//! Frames: world z up, base centre at the origin; arm i at `β_i = 2π i / 3`;
//! `T_0^{i4} = Rz(β_i) Ry(q_a,i) Ry(q_na,i) Rz(α_i)` with `Ry(q) = [[c,0,s],[0,1,0],[−s,0,c]]`
//! (positive `q_a` moves the elbow down). The platform only translates; `p` is its centre (TCP).
//! Also the rotation-vector kinematics the recorder uses for the platform ([`body_rate`],
//! [`rotation_vector_rate`]).

use crate::glam::{DQuat, DVec3};

use crate::error::SimError;

/// Rigid Delta geometry: base radius, upper arm, lower arm and platform radius, in m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeltaKinematics {
    /// `|a_i|` in m.
    pub base_radius: f64,
    /// `L_i` in m.
    pub upper_arm_length: f64,
    /// `l_T` in m.
    pub lower_arm_length: f64,
    /// `|d_i|` in m.
    pub platform_radius: f64,
}

/// A rigid pose of the robot: TCP position and the passive angles of every arm, in rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidPose {
    /// Platform centre in world coordinates, m.
    pub p: DVec3,
    /// Passive elbow angle `q_na,i` about the arm's y axis, rad.
    pub q_na: [f64; 3],
    /// Passive elbow angle `α_i` about the i3 frame's z axis, rad.
    pub alpha: [f64; 3],
}

/// Angle `β_i` of arm `i` (0, 2π/3, 4π/3) in rad.
pub fn arm_angle(i: usize) -> f64 {
    std::f64::consts::TAU * i as f64 / 3.0
}

/// Rotation vector (axis · angle, rad) of the unit quaternion `q`, the shorter way round.
/// `2 atan2(|v|, w) v/|v|` keeps full precision for tiny rotations, where glam's
/// `to_scaled_axis` (through `acos(w)`) loses it: at 1e-6 rad it is off by ~1e-3 of itself.
pub fn rotation_vector(q: DQuat) -> DVec3 {
    let q = if q.w < 0.0 { -q } else { q };
    let v = DVec3::new(q.x, q.y, q.z);
    let n = v.length();
    if n < 1e-300 {
        return 2.0 * v;
    }
    v * (2.0 * n.atan2(q.w) / n)
}

/// Body angular velocity `ω_b = J_r(ρ) ρ̇` (rad/s, in the rotated body's own frame) of the
/// rotation `R = exp([ρ]×)` whose rotation vector `ρ` (rad, world frame) changes at `ρ̇`:
/// `Rᵀ Ṙ = [ω_b]×`, with the right Jacobian of the exponential map
/// `J_r = I − (1 − cos θ)/θ² [ρ]× + (θ − sin θ)/θ³ [ρ]×²`, `θ = |ρ|` (series below 1e-4 rad).
pub fn body_rate(rv: DVec3, rv_rate: DVec3) -> DVec3 {
    let t2 = rv.length_squared();
    let (a, b) = if t2 < 1e-8 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let t = t2.sqrt();
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    };
    let c = rv.cross(rv_rate);
    rv_rate - a * c + b * rv.cross(c)
}

/// Rate `ρ̇` (rad/s) of the rotation vector `ρ` (rad, world frame) of a body turning at the
/// world-frame angular velocity `ω` (rad/s): `ρ̇ = J_l(ρ)⁻¹ ω`,
/// `J_l⁻¹ = I − ½ [ρ]× + (1/θ² − (1 + cos θ)/(2θ sin θ)) [ρ]×²` (series below 1e-4 rad); the
/// inverse of [`body_rate`] after `ω_b = Rᵀ ω`. Valid for `θ < π`.
pub fn rotation_vector_rate(rv: DVec3, omega_world: DVec3) -> DVec3 {
    let t2 = rv.length_squared();
    let c2 = if t2 < 1e-8 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (1.0 + t.cos()) / (2.0 * t * t.sin())
    };
    let c = rv.cross(omega_world);
    omega_world - 0.5 * c + c2 * rv.cross(c)
}

/// `Rz(β) v`.
pub fn rot_z(beta: f64, v: DVec3) -> DVec3 {
    let (s, c) = beta.sin_cos();
    DVec3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

impl DeltaKinematics {
    /// Elbow of arm `i` at motor angle `q` (rad), world coordinates in m:
    /// `Rz(β_i) [a + L cos q, 0, −L sin q]`.
    pub fn elbow(&self, i: usize, q: f64) -> DVec3 {
        let (s, c) = q.sin_cos();
        rot_z(
            arm_angle(i),
            DVec3::new(
                self.base_radius + self.upper_arm_length * c,
                0.0,
                -self.upper_arm_length * s,
            ),
        )
    }

    /// d(elbow)/dq of arm `i`, m/rad.
    pub fn elbow_dq(&self, i: usize, q: f64) -> DVec3 {
        let (s, c) = q.sin_cos();
        rot_z(
            arm_angle(i),
            DVec3::new(-self.upper_arm_length * s, 0.0, -self.upper_arm_length * c),
        )
    }

    /// Platform joint offset `d_i = Rz(β_i) [d, 0, 0]` from the TCP, m.
    pub fn platform_offset(&self, i: usize) -> DVec3 {
        rot_z(arm_angle(i), DVec3::new(self.platform_radius, 0.0, 0.0))
    }

    /// Forward kinematics by three-sphere intersection with effective lower-arm lengths
    /// `lengths[i]` (m): the TCP `p` with `|p + d_i − elbow_i| = lengths[i]`, the solution
    /// below the elbows (smaller z). Error if the spheres do not meet.
    pub fn forward_with_lengths(&self, q: [f64; 3], lengths: [f64; 3]) -> Result<DVec3, SimError> {
        let c: Vec<DVec3> = (0..3)
            .map(|i| self.elbow(i, q[i]) - self.platform_offset(i))
            .collect();
        let (r1, r2, r3) = (lengths[0], lengths[1], lengths[2]);
        let d12 = c[1] - c[0];
        let d = d12.length();
        if d < 1e-12 {
            return Err(SimError::Unreachable(
                "sphere centres 1 and 2 coincide".into(),
            ));
        }
        let ex = d12 / d;
        let d13 = c[2] - c[0];
        let i = ex.dot(d13);
        let ey_raw = d13 - i * ex;
        let j = ey_raw.length();
        if j < 1e-12 {
            return Err(SimError::Unreachable("sphere centres are collinear".into()));
        }
        let ey = ey_raw / j;
        let ez = ex.cross(ey);
        let x = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d);
        let y = (r1 * r1 - r3 * r3 + i * i + j * j) / (2.0 * j) - i * x / j;
        let z2 = r1 * r1 - x * x - y * y;
        if z2.is_nan() || z2 < 0.0 {
            return Err(SimError::Unreachable(format!(
                "the lower-arm spheres do not intersect (motor angles {q:?} rad)"
            )));
        }
        let z = z2.sqrt();
        let base = c[0] + x * ex + y * ey;
        let p1 = base + z * ez;
        let p2 = base - z * ez;
        Ok(if p1.z < p2.z { p1 } else { p2 })
    }

    /// Rigid forward kinematics: TCP for motor angles `q` (rad), m.
    pub fn forward(&self, q: [f64; 3]) -> Result<DVec3, SimError> {
        let l = self.lower_arm_length;
        self.forward_with_lengths(q, [l, l, l])
    }

    /// The rigid pose (TCP and passive angles) for motor angles `q` in rad. The lower link
    /// direction `u = Rz(β) Ry(q_a + q_na) Rz(α) x̂` gives `α = asin(u'_y)`,
    /// `q_a + q_na = atan2(−u'_z, u'_x)` with `u' = Rz(−β) u`.
    pub fn inverse_passive(&self, q: [f64; 3]) -> Result<RigidPose, SimError> {
        let p = self.forward(q)?;
        let mut q_na = [0.0; 3];
        let mut alpha = [0.0; 3];
        for i in 0..3 {
            let u = (p + self.platform_offset(i) - self.elbow(i, q[i])) / self.lower_arm_length;
            let ua = rot_z(-arm_angle(i), u);
            alpha[i] = ua.y.clamp(-1.0, 1.0).asin();
            q_na[i] = (-ua.z).atan2(ua.x) - q[i];
        }
        Ok(RigidPose { p, q_na, alpha })
    }

    /// Rigid velocities for motor angles `q` and rates `qd` (rad, rad/s): TCP velocity (m/s)
    /// and passive angle rates `(q̇_na, α̇)` (rad/s), from differentiating the sphere constraints
    /// `(p + d_i − e_i) · (ṗ − ė_i) = 0`.
    pub fn rigid_velocities(
        &self,
        q: [f64; 3],
        qd: [f64; 3],
    ) -> Result<(DVec3, [f64; 3], [f64; 3]), SimError> {
        let pose = self.inverse_passive(q)?;
        let mut rows = [DVec3::ZERO; 3];
        let mut rhs = [0.0; 3];
        let mut ed = [DVec3::ZERO; 3];
        for i in 0..3 {
            let r = pose.p + self.platform_offset(i) - self.elbow(i, q[i]);
            ed[i] = self.elbow_dq(i, q[i]) * qd[i];
            rows[i] = r;
            rhs[i] = r.dot(ed[i]);
        }
        let m = crate::glam::DMat3::from_cols(rows[0], rows[1], rows[2]).transpose();
        if m.determinant().abs() < 1e-14 {
            return Err(SimError::Unreachable(
                "singular pose (Jacobian not invertible)".into(),
            ));
        }
        let pd = m.inverse() * DVec3::from_array(rhs);
        let mut qna_d = [0.0; 3];
        let mut alpha_d = [0.0; 3];
        for i in 0..3 {
            let l = self.lower_arm_length;
            let u = rot_z(-arm_angle(i), rows[i] / l);
            let ud = rot_z(-arm_angle(i), (pd - ed[i]) / l);
            alpha_d[i] = ud.y / (1.0 - u.y * u.y).sqrt();
            let th_d = (-ud.z * u.x + u.z * ud.x) / (u.x * u.x + u.z * u.z);
            qna_d[i] = th_d - qd[i];
        }
        Ok((pd, qna_d, alpha_d))
    }
}
