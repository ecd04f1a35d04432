//! Kinematic states and what follows from them: passive angles, chords, Jacobians, singularity
//! measures, TCP velocity and acceleration, motor rates.

// `!(x > tol)` is deliberate: it is true for NaN too, so a NaN can never pass a test.
// Index loops over the three arms read several parallel arrays at once.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};

use super::error::DeltaError;
use super::geometry::DeltaGeometry;
use super::geometry::{check_finite, measure};

/// Passive joint angles of one arm (rad): `q_na` about the elbow axis (link frame y), `α` about
/// the link frame z (eq. 34).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassiveAngles {
    /// Passive elbow angle `q_na,i`, rad, in `(−π, π]`; positive on the elbow-out branch.
    pub q_na: f64,
    /// Passive angle `α_i` about the link frame's z, rad.
    pub alpha: f64,
}

/// Elbows, platform joints and unit chords of the three lower links, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkChords {
    /// Elbow positions, m.
    pub elbows: [Vector3<f64>; 3],
    /// Platform joint positions `p + d_i`, m.
    pub joints: [Vector3<f64>; 3],
    /// Unit vectors from elbow to platform joint (the rigid link line / chord).
    pub unit_chords: [Vector3<f64>; 3],
}

/// Jacobians of the TCP velocity: `ṗ = J_q q̇_a + J_δ δ̇` (m/s from rad/s and m/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jacobians {
    /// `∂p/∂q_a`, m/rad; column `i` belongs to motor `i`.
    pub jq: Matrix3<f64>,
    /// `∂p/∂δ`, m/m; column `i` belongs to link `i` (zero at δ_i = 0: the TCP moves at second
    /// order in δ).
    pub jdelta: Matrix3<f64>,
}

/// Dimensionless singularity measures of a configuration (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Singularity {
    /// `|det[û_1 û_2 û_3]|` ∈ [0, 1] of the unit chords: 0 at a direct (parallel) singularity,
    /// where the TCP velocity is not determined by the motor rates.
    pub direct: f64,
    /// `|û_i · b̂_i|` ∈ [0, 1] per arm, `b̂_i` the unit elbow velocity: 0 at an inverse (serial)
    /// singularity, where motor `i` cannot move the TCP along its chord (arm stretched or folded).
    pub inverse: [f64; 3],
}

impl Singularity {
    /// The smallest of the four measures.
    pub fn min(&self) -> f64 {
        self.direct
            .min(self.inverse[0])
            .min(self.inverse[1])
            .min(self.inverse[2])
    }
}

/// A kinematic state: TCP and the quantities the velocity and acceleration kinematics reuse.
/// Produced by [`DeltaGeometry::forward_flex`] or [`DeltaGeometry::pose`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeltaPose {
    /// TCP (platform centre), m, world frame.
    pub p: Vector3<f64>,
    /// Chord vectors `s_i` = platform joint − elbow, m, world frame (`|s_i|² = l_T² + δ_i²`).
    pub chords: [Vector3<f64>; 3],
    pub(super) cos_q: [f64; 3],
    pub(super) sin_q: [f64; 3],
    /// Tip deflections δ, m.
    pub delta: [f64; 3],
}

impl DeltaPose {
    /// Elbow velocity per unit motor rate, `b_i = ∂elbow_i/∂q_a,i`, m/rad, world frame.
    #[inline]
    fn b(&self, g: &DeltaGeometry, i: usize) -> Vector3<f64> {
        let ls = -g.upper_arm * self.sin_q[i];
        Vector3::new(
            ls * g.cos_beta[i],
            ls * g.sin_beta[i],
            -g.upper_arm * self.cos_q[i],
        )
    }

    /// `∂b_i/∂q_a,i`, m/rad², world frame.
    #[inline]
    fn b2(&self, g: &DeltaGeometry, i: usize) -> Vector3<f64> {
        let lc = -g.upper_arm * self.cos_q[i];
        Vector3::new(
            lc * g.cos_beta[i],
            lc * g.sin_beta[i],
            g.upper_arm * self.sin_q[i],
        )
    }

    /// Rows of `A⁻¹·det` (`A` has the chords as rows) and `det A`, after the direct-singularity
    /// test.
    #[inline]
    fn inverse_chords(&self, g: &DeltaGeometry) -> Result<([Vector3<f64>; 3], f64), DeltaError> {
        let s = &self.chords;
        let c0 = s[1].cross(&s[2]);
        let c1 = s[2].cross(&s[0]);
        let c2 = s[0].cross(&s[1]);
        let det = s[0].dot(&c0);
        let norms2 = s[0].norm_squared() * s[1].norm_squared() * s[2].norm_squared();
        let tol = g.singular_tol;
        if !(det * det > tol * tol * norms2) {
            return Err(DeltaError::Singular {
                measure: measure(det * det, norms2),
                tolerance: tol,
            });
        }
        Ok(([c0, c1, c2], det))
    }

    /// Dimensionless singularity measures of this configuration.
    pub fn singularity(&self, g: &DeltaGeometry) -> Singularity {
        let s = &self.chords;
        let norms2 = s[0].norm_squared() * s[1].norm_squared() * s[2].norm_squared();
        let det = s[0].dot(&s[1].cross(&s[2]));
        let mut inverse = [0.0; 3];
        for (i, m) in inverse.iter_mut().enumerate() {
            let b = self.b(g, i);
            let d = s[i].dot(&b);
            *m = measure(d * d, s[i].norm_squared() * b.norm_squared());
        }
        Singularity {
            direct: measure(det * det, norms2),
            inverse,
        }
    }

    /// Velocity Jacobians at this state. Differentiating `|s_i|² = l_T² + δ_i²` gives
    /// `A ṗ = B q̇ + D δ̇` with rows `A_i = s_iᵀ`, `B = diag(s_i·b_i)`, `D = diag(δ_i)`;
    /// `J_q = A⁻¹B`, `J_δ = A⁻¹D`. Errors: [`DeltaError::Singular`] at a direct singularity.
    pub fn jacobians(&self, g: &DeltaGeometry) -> Result<Jacobians, DeltaError> {
        let (cols, det) = self.inverse_chords(g)?;
        let inv = 1.0 / det;
        let mut jq = Matrix3::zeros();
        let mut jd = Matrix3::zeros();
        for i in 0..3 {
            let sb = self.chords[i].dot(&self.b(g, i));
            jq.set_column(i, &(cols[i] * (sb * inv)));
            jd.set_column(i, &(cols[i] * (self.delta[i] * inv)));
        }
        Ok(Jacobians { jq, jdelta: jd })
    }

    /// TCP velocity, m/s, world frame, from motor rates `q̇` (rad/s) and deflection rates `δ̇`
    /// (m/s): `ṗ = J_q q̇ + J_δ δ̇` without forming the matrices. Errors: non-finite rates,
    /// direct singularity.
    #[inline]
    pub fn tcp_velocity(
        &self,
        g: &DeltaGeometry,
        qdot: [f64; 3],
        delta_dot: [f64; 3],
    ) -> Result<Vector3<f64>, DeltaError> {
        if !(qdot[0] + qdot[1] + qdot[2] + delta_dot[0] + delta_dot[1] + delta_dot[2]).is_finite() {
            return Err(DeltaError::NonFinite {
                argument: "qdot/delta_dot",
            });
        }
        let (cols, det) = self.inverse_chords(g)?;
        let mut v = Vector3::zeros();
        for i in 0..3 {
            let rhs = self.chords[i].dot(&self.b(g, i)) * qdot[i] + self.delta[i] * delta_dot[i];
            v += cols[i] * rhs;
        }
        let v = v * (1.0 / det);
        check_finite(v.as_slice(), "qdot/delta_dot (overflow)")?;
        Ok(v)
    }

    /// TCP acceleration, m/s², world frame, from motor rates and accelerations (rad/s, rad/s²)
    /// and deflection rates and accelerations (m/s, m/s²). Differentiating `s_i·ṡ_i = δ_i δ̇_i`
    /// once more: `A p̈ = B q̈ + D δ̈ + r`, `r_i = (s_i·∂b_i/∂q) q̇_i² + δ̇_i² − |ṡ_i|²`,
    /// `ṡ_i = ṗ − b_i q̇_i`. Returns `(ṗ, p̈)`.
    pub fn tcp_acceleration(
        &self,
        g: &DeltaGeometry,
        qdot: [f64; 3],
        qddot: [f64; 3],
        delta_dot: [f64; 3],
        delta_ddot: [f64; 3],
    ) -> Result<(Vector3<f64>, Vector3<f64>), DeltaError> {
        check_finite(&qddot, "qddot")?;
        check_finite(&delta_ddot, "delta_ddot")?;
        let v = self.tcp_velocity(g, qdot, delta_dot)?;
        let (cols, det) = self.inverse_chords(g)?;
        let mut a = Vector3::zeros();
        for i in 0..3 {
            let s = &self.chords[i];
            let b = self.b(g, i);
            let sdot = v - b * qdot[i];
            let rhs = s.dot(&b) * qddot[i]
                + self.delta[i] * delta_ddot[i]
                + s.dot(&self.b2(g, i)) * qdot[i] * qdot[i]
                + delta_dot[i] * delta_dot[i]
                - sdot.norm_squared();
            a += cols[i] * rhs;
        }
        let a = a * (1.0 / det);
        check_finite(a.as_slice(), "rates (overflow)")?;
        Ok((v, a))
    }

    /// Inverse velocity kinematics: motor rates (rad/s) producing TCP velocity `ṗ` (m/s) with
    /// deflection rates `δ̇` (m/s): `q̇_i = (s_i·ṗ − δ_i δ̇_i) / (s_i·b_i)`. Errors: non-finite
    /// input, [`DeltaError::Singular`] at an inverse singularity (`|û_i·b̂_i|` below tolerance).
    pub fn motor_rates(
        &self,
        g: &DeltaGeometry,
        pdot: &Vector3<f64>,
        delta_dot: [f64; 3],
    ) -> Result<[f64; 3], DeltaError> {
        check_finite(pdot.as_slice(), "pdot")?;
        check_finite(&delta_dot, "delta_dot")?;
        let mut out = [0.0; 3];
        for (i, o) in out.iter_mut().enumerate() {
            let s = &self.chords[i];
            let b = self.b(g, i);
            let sb = s.dot(&b);
            let norms2 = s.norm_squared() * b.norm_squared();
            if !(sb * sb > g.singular_tol * g.singular_tol * norms2) {
                return Err(DeltaError::Singular {
                    measure: measure(sb * sb, norms2),
                    tolerance: g.singular_tol,
                });
            }
            *o = (s.dot(pdot) - self.delta[i] * delta_dot[i]) / sb;
        }
        check_finite(&out, "pdot/delta_dot (overflow)")?;
        Ok(out)
    }
}
