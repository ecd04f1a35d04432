//! The Delta geometry: dimensions, frames, and the positions of shoulders, elbows and platform
//! joints (module docs of [`crate::delta`] give the conventions).

// `!(x > tol)` is deliberate: it is true for NaN too, so a NaN can never pass a test.
// Index loops over the three arms read several parallel arrays at once.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use core::f64::consts::PI;
use core::fmt;

use nalgebra::{Matrix3, Vector3};

use crate::math::{round, sin_cos, sqrt};

use super::DeltaError;

/// Relative tolerance of [`DeltaGeometry::passive_angles`] on the loop closure: the distance from
/// an elbow to its platform joint may differ from the chord length by this fraction of it (1e-3,
/// 0.4 mm on the paper's link) before the pose is refused as unreachable.
pub const LOOP_CLOSURE_TOLERANCE: f64 = 1e-3;

/// Default dimensionless singularity tolerance: a configuration whose singularity measure is
/// below it is reported as [`DeltaError::Singular`]. At 1e-6 the Jacobian amplifies round-off by
/// ~1e6, beyond any physical use.
pub const DEFAULT_SINGULAR_TOLERANCE: f64 = 1e-6;

/// Which of the two elbow positions inverse kinematics returns (see the module docs).
///
/// Named as text (`FromStr`/`Display`): `"elbow-out"`, `"elbow-in"` (case and `_` for `-`
/// ignored).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IkBranch {
    /// Elbow outside the shoulder–platform-joint line, `0 < q_na < π` (the working mode).
    #[default]
    ElbowOut,
    /// Folded elbow, `−π < q_na < 0`.
    ElbowIn,
}

impl IkBranch {
    /// The canonical names, in variant order.
    pub const NAMES: [&'static str; 2] = ["elbow-out", "elbow-in"];

    /// The canonical name (`"elbow-out"`, `"elbow-in"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::ElbowOut => Self::NAMES[0],
            Self::ElbowIn => Self::NAMES[1],
        }
    }
}

impl fmt::Display for IkBranch {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for IkBranch {
    type Err = crate::UnknownName;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Self::ElbowOut, Self::ElbowIn]
            .into_iter()
            .find(|b| crate::name::matches(s, b.name()))
            .ok_or(crate::UnknownName {
                what: "inverse-kinematics branch",
                expected: &Self::NAMES,
            })
    }
}

/// Delta robot geometry (paper Table 1, Fig. 4) with precomputed constants. All lengths in m,
/// angles in rad. Construct with [`DeltaGeometry::new`] (validated) or [`DeltaGeometry::paper`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeltaGeometry {
    pub(super) base_radius: f64,
    pub(super) upper_arm: f64,
    pub(super) lower_arm: f64,
    pub(super) platform_radius: f64,
    pub(super) beta: [f64; 3],
    pub(super) cos_beta: [f64; 3],
    pub(super) sin_beta: [f64; 3],
    /// `a − r`: radial offset of a sphere centre from the elbow projection.
    pub(super) offset: f64,
    pub(super) lower_arm_sq: f64,
    pub(super) singular_tol: f64,
}

pub(super) fn check_finite(x: &[f64], argument: &'static str) -> Result<(), DeltaError> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DeltaError::NonFinite { argument })
    }
}

impl DeltaGeometry {
    /// Refuses a tip deflection of the link length or more ([`DeltaError::DeflectionTooLarge`]):
    /// an inextensible link's tip cannot leave its root tangent by its own length, though
    /// eq. 42's chord `√(l_T² + δ²)` would take any `δ`. Finite `delta` assumed (checked first).
    #[inline(always)]
    pub(super) fn check_deflections(&self, delta: &[f64; 3]) -> Result<(), DeltaError> {
        let l2 = self.lower_arm_sq;
        if delta[0] * delta[0] < l2 && delta[1] * delta[1] < l2 && delta[2] * delta[2] < l2 {
            return Ok(());
        }
        let arm = (0..3).find(|&i| !(delta[i] * delta[i] < l2)).unwrap_or(0);
        Err(DeltaError::DeflectionTooLarge {
            arm,
            deflection: delta[arm],
            limit: self.lower_arm(),
        })
    }
}

/// `√(num2 / den2)` for a dimensionless measure, 0 where that is not a finite number (degenerate
/// or overflowing inputs), so a measure is never NaN.
#[inline]
pub(super) fn measure(num2: f64, den2: f64) -> f64 {
    let m = sqrt(num2 / den2);
    if m.is_finite() { m } else { 0.0 }
}

/// Wraps a finite angle into `(−π, π]`.
#[inline]
pub(super) fn wrap(q: f64) -> f64 {
    let mut q = q - 2.0 * PI * round(q / (2.0 * PI));
    if q > PI {
        q -= 2.0 * PI;
    } else if q <= -PI {
        q += 2.0 * PI;
    }
    q
}

impl DeltaGeometry {
    /// A validated geometry: base radius `a` (shoulder axis distance from the base centre),
    /// upper arm length `L`, lower link length `l_T`, platform radius `r` (platform joint
    /// distance from the TCP), all finite and > 0, and the arm angles `β_i` (finite, pairwise
    /// distinct modulo 2π), measured about world `z` from world `x`.
    pub fn new(
        base_radius: f64,
        upper_arm: f64,
        lower_arm: f64,
        platform_radius: f64,
        beta: [f64; 3],
    ) -> Result<Self, DeltaError> {
        for (parameter, value) in [
            ("base_radius", base_radius),
            ("upper_arm", upper_arm),
            ("lower_arm", lower_arm),
            ("platform_radius", platform_radius),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(DeltaError::InvalidGeometry { parameter, value });
            }
        }
        for b in beta {
            if !b.is_finite() {
                return Err(DeltaError::InvalidGeometry {
                    parameter: "beta",
                    value: b,
                });
            }
        }
        let g = Self::build(base_radius, upper_arm, lower_arm, platform_radius, beta);
        // Two arms in the same plane leave the sphere centres collinear for symmetric motor
        // angles; demand a clear angular separation (chord between unit vectors > 1e-3).
        for i in 0..3 {
            let j = (i + 1) % 3;
            let dx = g.cos_beta[i] - g.cos_beta[j];
            let dy = g.sin_beta[i] - g.sin_beta[j];
            if dx * dx + dy * dy < 1e-6 {
                return Err(DeltaError::InvalidGeometry {
                    parameter: "beta",
                    value: beta[j],
                });
            }
        }
        Ok(g)
    }

    /// Fills the precomputed constants; inputs already validated.
    pub(super) fn build(
        base_radius: f64,
        upper_arm: f64,
        lower_arm: f64,
        platform_radius: f64,
        beta: [f64; 3],
    ) -> Self {
        let mut cos_beta = [0.0; 3];
        let mut sin_beta = [0.0; 3];
        for i in 0..3 {
            let (s, c) = sin_cos(beta[i]);
            sin_beta[i] = s;
            cos_beta[i] = c;
        }
        Self {
            base_radius,
            upper_arm,
            lower_arm,
            platform_radius,
            beta,
            cos_beta,
            sin_beta,
            offset: base_radius - platform_radius,
            lower_arm_sq: lower_arm * lower_arm,
            singular_tol: DEFAULT_SINGULAR_TOLERANCE,
        }
    }

    /// The paper's robot, Omron Mini Delta CR-UGD4MINI-NR (Table 1): `a` = 0.100 m,
    /// `L` = 0.150 m, `l_T` = 0.400 m, `r` = 0.040 m, `β` = 0, 2π/3, 4π/3.
    pub fn paper() -> Self {
        // Valid by inspection (checked in the tests through `new`).
        Self::build(
            0.100,
            0.150,
            0.400,
            0.040,
            [0.0, 2.0 * PI / 3.0, 4.0 * PI / 3.0],
        )
    }

    /// The same geometry with a different dimensionless singularity tolerance (finite, in
    /// `(0, 1)`; see the module docs).
    pub fn with_singular_tolerance(mut self, tolerance: f64) -> Result<Self, DeltaError> {
        if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
            return Err(DeltaError::InvalidGeometry {
                parameter: "singular_tolerance",
                value: tolerance,
            });
        }
        self.singular_tol = tolerance;
        Ok(self)
    }

    /// Base radius `a`, m.
    pub fn base_radius(&self) -> f64 {
        self.base_radius
    }

    /// Upper arm length `L`, m.
    pub fn upper_arm(&self) -> f64 {
        self.upper_arm
    }

    /// Lower link length `l_T`, m.
    pub fn lower_arm(&self) -> f64 {
        self.lower_arm
    }

    /// Platform radius `r`, m.
    pub fn platform_radius(&self) -> f64 {
        self.platform_radius
    }

    /// Arm angles `β_i`, rad.
    pub fn beta(&self) -> [f64; 3] {
        self.beta
    }

    /// Dimensionless singularity tolerance in use.
    pub fn singular_tolerance(&self) -> f64 {
        self.singular_tol
    }

    pub(super) fn check_arm(arm: usize) -> Result<(), DeltaError> {
        if arm < 3 {
            Ok(())
        } else {
            Err(DeltaError::NoSuchArm { arm })
        }
    }

    #[inline]
    pub(super) fn rz(&self, i: usize) -> Matrix3<f64> {
        let (c, s) = (self.cos_beta[i], self.sin_beta[i]);
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    #[inline]
    pub(super) fn elbow_at(&self, i: usize, q_a: f64) -> Vector3<f64> {
        let (s, c) = sin_cos(q_a);
        let h = self.base_radius + self.upper_arm * c;
        Vector3::new(
            h * self.cos_beta[i],
            h * self.sin_beta[i],
            -self.upper_arm * s,
        )
    }

    #[inline]
    pub(super) fn joint_at(&self, i: usize, p: &Vector3<f64>) -> Vector3<f64> {
        Vector3::new(
            p.x + self.platform_radius * self.cos_beta[i],
            p.y + self.platform_radius * self.sin_beta[i],
            p.z,
        )
    }

    /// `Rz(β_i)`, the arm frame of arm `i` (0, 1, 2) in world coordinates.
    /// Errors: [`DeltaError::NoSuchArm`].
    pub fn arm_frame(&self, arm: usize) -> Result<Matrix3<f64>, DeltaError> {
        Self::check_arm(arm)?;
        Ok(self.rz(arm))
    }

    /// Shoulder (motor axis) position `a_i` of arm `i`, world frame, m.
    /// Errors: [`DeltaError::NoSuchArm`].
    pub fn shoulder(&self, arm: usize) -> Result<Vector3<f64>, DeltaError> {
        Self::check_arm(arm)?;
        Ok(Vector3::new(
            self.base_radius * self.cos_beta[arm],
            self.base_radius * self.sin_beta[arm],
            0.0,
        ))
    }

    /// Elbow position `Rz(β_i)[a + L cos q_a, 0, −L sin q_a]` of arm `i` for motor angle `q_a`
    /// (rad), world frame, m. Errors: [`DeltaError::NoSuchArm`], [`DeltaError::NonFinite`].
    pub fn elbow(&self, arm: usize, q_a: f64) -> Result<Vector3<f64>, DeltaError> {
        Self::check_arm(arm)?;
        check_finite(&[q_a], "q_a")?;
        Ok(self.elbow_at(arm, q_a))
    }

    /// Platform joint `i` for TCP `p`: `p + Rz(β_i) [r, 0, 0]`, world frame, m.
    /// Errors: [`DeltaError::NoSuchArm`], [`DeltaError::NonFinite`].
    pub fn platform_joint(&self, arm: usize, p: &Vector3<f64>) -> Result<Vector3<f64>, DeltaError> {
        Self::check_arm(arm)?;
        check_finite(p.as_slice(), "p")?;
        Ok(self.joint_at(arm, p))
    }

    /// Lower link base frame `T_0^{i4} = Rz(β_i) Ry(q_a + q_na) Rz(α)` (eq. 33–34), world frame;
    /// angles in rad. Its x axis is the link's root tangent, its z axis the direction of positive
    /// deflection δ. Errors: [`DeltaError::NoSuchArm`], [`DeltaError::NonFinite`].
    pub fn link_frame(
        &self,
        arm: usize,
        q_a: f64,
        q_na: f64,
        alpha: f64,
    ) -> Result<Matrix3<f64>, DeltaError> {
        Self::check_arm(arm)?;
        check_finite(&[q_a, q_na, alpha], "q_a/q_na/alpha")?;
        let (sp, cp) = sin_cos(q_a + q_na);
        let (sa, ca) = sin_cos(alpha);
        let ry = Matrix3::new(cp, 0.0, sp, 0.0, 1.0, 0.0, -sp, 0.0, cp);
        let rz = Matrix3::new(ca, -sa, 0.0, sa, ca, 0.0, 0.0, 0.0, 1.0);
        Ok(self.rz(arm) * ry * rz)
    }

    /// End of the flexible lower link of arm `i` (eq. 42 before subtracting `d_i`):
    /// `elbow + T_0^{i4} [l_T, 0, δ]ᵀ`, world frame, m (angles in rad, δ in m). At a solution of
    /// eq. 41 this equals the platform joint. Errors: [`DeltaError::NoSuchArm`],
    /// [`DeltaError::NonFinite`].
    pub fn link_end(
        &self,
        arm: usize,
        q_a: f64,
        q_na: f64,
        alpha: f64,
        delta: f64,
    ) -> Result<Vector3<f64>, DeltaError> {
        check_finite(&[delta], "delta")?;
        let t = self.link_frame(arm, q_a, q_na, alpha)?;
        Ok(self.elbow_at(arm, q_a) + t * Vector3::new(self.lower_arm, 0.0, delta))
    }

    /// The direct-singularity test of the closed form: the sphere centres `c_i` must span a
    /// plane, `|e2 × e3|² > tol² |e2|² |e3|²` (squared norms given); overflow is reported as such.
    #[inline(always)]
    pub(super) fn check_centres_plane(
        &self,
        n2: f64,
        e22: f64,
        e33: f64,
    ) -> Result<(), DeltaError> {
        let tol2 = self.singular_tol * self.singular_tol;
        if n2 > tol2 * e22 * e33 {
            return Ok(());
        }
        let den = e22 * e33;
        Err(if !den.is_finite() {
            DeltaError::NonFinite {
                argument: "q/delta (overflow)",
            }
        } else {
            DeltaError::Singular {
                measure: measure(n2, den),
                tolerance: self.singular_tol,
            }
        })
    }
}
