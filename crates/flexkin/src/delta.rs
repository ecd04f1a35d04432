//! Delta robot kinematics, rigid and flexible (paper §3, eq. 33–34, 41–42; docs/design.md §3).
//!
//! `no_std` and allocation-free: every function works on fixed-size nalgebra types and returns a
//! typed [`DeltaError`] instead of a NaN.
//!
//! # Frames and conventions (docs/design.md §3)
//!
//! - World frame: base centre at the origin, `z` up. Arm `i` (0, 1, 2) lies in the vertical plane
//!   at angle `β_i` about `z`; its *arm frame* is `Rz(β_i)` (`x` radially outward, `y` along the
//!   motor axis, `z` up).
//! - Shoulder (motor axis) at `a_i = Rz(β_i) [a, 0, 0]`, `a` = base radius.
//! - Upper arm: `Rz(β_i) Ry(q_a,i) [L, 0, 0]`, with `Ry(q) = [[c,0,s],[0,1,0],[−s,0,c]]`, so the
//!   elbow is at `Rz(β_i) [a + L cos q_a, 0, −L sin q_a]`: a **positive motor angle moves the elbow
//!   down**; `q_a = 0` is the upper arm horizontal.
//! - Lower link frame (the link's *base frame*, docs/design.md §4):
//!   `T_0^{i4} = Rz(β_i) Ry(q_a,i) Ry(q_na,i) Rz(α_i)`; `q_na` is the passive elbow angle about the
//!   same axis as the motor, `α` the passive angle about the link frame's `z`.
//! - Flexible link end (eq. 42): `elbow_i + T_0^{i4} [l_T, 0, δ_i]ᵀ`, where **`δ_i` is the tip
//!   deflection in m along the link base frame's +z axis** (at home that axis points radially
//!   outward and down).
//! - Platform joint `i` at `p + Rz(β_i) [r, 0, 0]`, `r` = platform radius; the platform only
//!   translates and the TCP is its centre `p` (m, world frame).
//!
//! Because `q_na` and `α` are free, the flexible loop closure is the rigid three-sphere problem
//! with effective lower-arm length `√(l_T² + δ_i²)` (docs/design.md §3); [`DeltaGeometry::forward_flex`]
//! uses that closed form and [`DeltaGeometry::forward_flex_newton`] solves the nine loop-closure
//! equations (eq. 41) directly.
//!
//! # Inverse-kinematics branches
//!
//! Each arm has two elbow positions for a given platform joint. [`IkBranch::ElbowOut`] (the
//! default, the Delta's working mode) puts the elbow on the outer side of the line from the
//! shoulder to the platform joint: the passive elbow angle satisfies `0 < q_na < π`, and at home
//! (`q_a = 0`) the elbow points radially outward. [`IkBranch::ElbowIn`] is the folded mirror
//! image, `−π < q_na < 0`.
//!
//! # Singularities
//!
//! Measures are dimensionless (see [`Singularity`]): `direct = |det[û_1 û_2 û_3]|` with `û_i` the
//! unit chord of link `i` (0 when the three chords are coplanar, i.e. the platform lies in the
//! plane of the three sphere centres — the platform gains a degree of freedom) and
//! `inverse_i = |û_i · b̂_i|` with `b̂_i` the unit elbow velocity (0 when upper arm and lower link
//! are aligned, fully stretched or folded — the workspace boundary). A configuration is singular
//! when the measure falls below [`DeltaGeometry::singular_tolerance`] (default
//! [`DEFAULT_SINGULAR_TOLERANCE`]); the velocity amplification near a singularity grows like
//! `1 / measure`, so the tolerance bounds the amplification independently of units and size.
// `!(x > tol)` is deliberate: it is true for NaN too, so a NaN can never pass a test.
// Index loops over the three arms read several parallel arrays at once.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use core::f64::consts::PI;
use core::fmt;

use nalgebra::{Matrix3, Vector3};

use crate::math::{abs, acos, asin, atan2, round, sin_cos, sqrt};

/// Relative tolerance of [`DeltaGeometry::passive_angles`] on the loop closure: the distance from
/// an elbow to its platform joint may differ from the chord length by this fraction of it (1e-3,
/// 0.4 mm on the paper's link) before the pose is refused as unreachable.
pub const LOOP_CLOSURE_TOLERANCE: f64 = 1e-3;

/// Default dimensionless singularity tolerance: a configuration whose singularity measure is
/// below it is reported as [`DeltaError::Singular`]. At 1e-6 the Jacobian amplifies round-off by
/// ~1e6, beyond any physical use.
pub const DEFAULT_SINGULAR_TOLERANCE: f64 = 1e-6;

/// Errors of the Delta kinematics. Never a NaN instead.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DeltaError {
    /// A geometry parameter is non-finite, non-positive or otherwise unusable.
    InvalidGeometry {
        /// Which parameter.
        parameter: &'static str,
        /// Its value (for β, the offending angle).
        value: f64,
    },
    /// A solver option is out of range (e.g. more than [`MAX_NEWTON_ITERATIONS`] iterations).
    InvalidOption {
        /// Which option, with its range.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
    /// An input (angle, deflection, position, rate) is NaN or infinite.
    NonFinite {
        /// Which argument.
        argument: &'static str,
    },
    /// Inverse kinematics: the platform joint of `arm` is out of reach of its upper arm plus
    /// lower link.
    Unreachable {
        /// Arm index 0..3.
        arm: usize,
    },
    /// Forward kinematics: the three spheres have no common point (motor angles/deflections no
    /// assembly exists for).
    NoIntersection,
    /// The configuration is singular within the tolerance: `measure` (dimensionless, see
    /// [`Singularity`]) is below `tolerance`.
    Singular {
        /// The dimensionless singularity measure found.
        measure: f64,
        /// The tolerance it was compared with.
        tolerance: f64,
    },
    /// An arm index outside 0..3.
    NoSuchArm {
        /// The index given.
        arm: usize,
    },
    /// The Newton solve of eq. 41 did not converge.
    NotConverged {
        /// Iterations taken.
        iterations: usize,
        /// Max-norm of the last loop-closure residual, m.
        residual: f64,
    },
}

impl fmt::Display for DeltaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DeltaError::InvalidGeometry { parameter, value } => {
                write!(f, "invalid Delta geometry: {parameter} = {value}")
            }
            DeltaError::InvalidOption { parameter, value } => {
                write!(f, "invalid option {parameter}: got {value}")
            }
            DeltaError::NonFinite { argument } => write!(f, "non-finite input: {argument}"),
            DeltaError::Unreachable { arm } => {
                write!(
                    f,
                    "pose unreachable: platform joint of arm {arm} out of reach"
                )
            }
            DeltaError::NoIntersection => {
                write!(
                    f,
                    "no assembly: the three lower-link spheres do not intersect"
                )
            }
            DeltaError::Singular { measure, tolerance } => write!(
                f,
                "singular configuration: measure {measure:e} below tolerance {tolerance:e}"
            ),
            DeltaError::NoSuchArm { arm } => write!(f, "no arm {arm}: arms are 0, 1, 2"),
            DeltaError::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "loop-closure Newton solve did not converge in {iterations} iterations (residual {residual:e} m)"
            ),
        }
    }
}

impl core::error::Error for DeltaError {}

/// Which of the two elbow positions inverse kinematics returns (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum IkBranch {
    /// Elbow outside the shoulder–platform-joint line, `0 < q_na < π` (the working mode).
    #[default]
    ElbowOut,
    /// Folded elbow, `−π < q_na < 0`.
    ElbowIn,
}

/// Delta robot geometry (paper Table 1, Fig. 4) with precomputed constants. All lengths in m,
/// angles in rad. Construct with [`DeltaGeometry::new`] (validated) or [`DeltaGeometry::paper`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeltaGeometry {
    base_radius: f64,
    upper_arm: f64,
    lower_arm: f64,
    platform_radius: f64,
    beta: [f64; 3],
    cos_beta: [f64; 3],
    sin_beta: [f64; 3],
    /// `a − r`: radial offset of a sphere centre from the elbow projection.
    offset: f64,
    lower_arm_sq: f64,
    singular_tol: f64,
}

fn check_finite(x: &[f64], argument: &'static str) -> Result<(), DeltaError> {
    if x.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(DeltaError::NonFinite { argument })
    }
}

/// `√(num2 / den2)` for a dimensionless measure, 0 where that is not a finite number (degenerate
/// or overflowing inputs), so a measure is never NaN.
#[inline]
fn measure(num2: f64, den2: f64) -> f64 {
    let m = sqrt(num2 / den2);
    if m.is_finite() { m } else { 0.0 }
}

/// Wraps a finite angle into `(−π, π]`.
#[inline]
fn wrap(q: f64) -> f64 {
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
    fn build(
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

    fn check_arm(arm: usize) -> Result<(), DeltaError> {
        if arm < 3 {
            Ok(())
        } else {
            Err(DeltaError::NoSuchArm { arm })
        }
    }

    #[inline]
    fn rz(&self, i: usize) -> Matrix3<f64> {
        let (c, s) = (self.cos_beta[i], self.sin_beta[i]);
        Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
    }

    #[inline]
    fn elbow_at(&self, i: usize, q_a: f64) -> Vector3<f64> {
        let (s, c) = sin_cos(q_a);
        let h = self.base_radius + self.upper_arm * c;
        Vector3::new(
            h * self.cos_beta[i],
            h * self.sin_beta[i],
            -self.upper_arm * s,
        )
    }

    #[inline]
    fn joint_at(&self, i: usize, p: &Vector3<f64>) -> Vector3<f64> {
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
    fn check_centres_plane(&self, n2: f64, e22: f64, e33: f64) -> Result<(), DeltaError> {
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

    /// Rigid forward kinematics: TCP `p` (m, world) for motor angles `q` (rad). The lower of the
    /// two three-sphere intersections is returned. Same as [`Self::forward_flex`] with δ = 0.
    pub fn forward(&self, q: [f64; 3]) -> Result<Vector3<f64>, DeltaError> {
        self.forward_flex(q, [0.0; 3]).map(|pose| pose.p)
    }

    /// Flexible forward kinematics, closed form of eq. 42: motor angles `q` (rad) and tip
    /// deflections `δ` (m, along each link base frame's +z) → the full [`DeltaPose`] (TCP plus
    /// what the velocity and acceleration kinematics reuse).
    ///
    /// Each platform joint lies on the sphere of radius `√(l_T² + δ_i²)` around its elbow; the
    /// TCP is therefore on the sphere of that radius around `c_i = elbow_i − Rz(β_i)[r,0,0]`.
    /// Of the two intersections (mirror images in the plane of the `c_i`) the lower one is
    /// returned.
    ///
    /// Errors: [`DeltaError::NonFinite`]; [`DeltaError::NoIntersection`] when the spheres miss;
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
    /// theirs ([`DeltaError::NonFinite`], [`DeltaError::NoIntersection`],
    /// [`DeltaError::Singular`]).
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

    /// Rigid inverse kinematics, elbow-out branch: motor angles (rad, in `(−π, π]`) placing the
    /// TCP at `p` (m, world).
    pub fn inverse(&self, p: &Vector3<f64>) -> Result<[f64; 3], DeltaError> {
        self.inverse_flex(p, [0.0; 3], IkBranch::ElbowOut)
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

    /// Flexible forward kinematics by Newton's method on the nine loop-closure equations eq. 41,
    /// `Γ_i = elbow_i + T_0^{i4}(q_a,i, q_na,i, α_i) [l_T, 0, δ_i]ᵀ − (p + d_i) = 0`, unknowns
    /// `q_na,i`, `α_i` (rad) and `p` (m). Starts from the rigid closed-form solution and its
    /// passive angles (δ enters only through the Newton iterations).
    pub fn forward_flex_newton(
        &self,
        q: [f64; 3],
        delta: [f64; 3],
        options: &NewtonOptions,
    ) -> Result<NewtonSolution, DeltaError> {
        check_finite(&q, "q")?;
        check_finite(&delta, "delta")?;
        let p0 = self.forward(q)?;
        let pa = self.passive_angles(q, [0.0; 3], &p0)?;
        self.forward_flex_newton_from(q, delta, &p0, &pa, options)
    }

    /// As [`Self::forward_flex_newton`], from an explicit initial guess: TCP `p` (m) and passive
    /// angles per arm.
    pub fn forward_flex_newton_from(
        &self,
        q: [f64; 3],
        delta: [f64; 3],
        p_guess: &Vector3<f64>,
        passive_guess: &[PassiveAngles; 3],
        options: &NewtonOptions,
    ) -> Result<NewtonSolution, DeltaError> {
        check_finite(&q, "q")?;
        check_finite(&delta, "delta")?;
        check_finite(p_guess.as_slice(), "p_guess")?;
        for g in passive_guess {
            check_finite(&[g.q_na, g.alpha], "passive_guess")?;
        }
        if !(options.step_tolerance.is_finite() && options.step_tolerance > 0.0) {
            return Err(DeltaError::NonFinite {
                argument: "options.step_tolerance",
            });
        }
        if options.max_iterations == 0 || options.max_iterations > MAX_NEWTON_ITERATIONS {
            return Err(DeltaError::InvalidOption {
                parameter: "options.max_iterations (must be 1..=1000)",
                value: options.max_iterations as f64,
            });
        }
        // x = [q_na0, α0, q_na1, α1, q_na2, α2, px, py, pz]; lengths scaled by l_T in the
        // convergence test so that it is dimensionless.
        let mut x = [0.0; 9];
        for i in 0..3 {
            x[2 * i] = passive_guess[i].q_na;
            x[2 * i + 1] = passive_guess[i].alpha;
        }
        x[6] = p_guess.x;
        x[7] = p_guess.y;
        x[8] = p_guess.z;
        let lt = self.lower_arm;
        let mut residual = f64::INFINITY;
        for it in 1..=options.max_iterations {
            let mut jac = [[0.0; 9]; 9];
            let mut f = [0.0; 9];
            let p = Vector3::new(x[6], x[7], x[8]);
            residual = 0.0;
            for i in 0..3 {
                let (qna, alpha) = (x[2 * i], x[2 * i + 1]);
                let (sp, cp) = sin_cos(q[i] + qna);
                let (sa, ca) = sin_cos(alpha);
                let w = Vector3::new(lt * ca, lt * sa, delta[i]);
                // Ry(φ) w and its derivatives, in the arm frame.
                let ry_w = Vector3::new(cp * w.x + sp * w.z, w.y, -sp * w.x + cp * w.z);
                let d_phi = Vector3::new(-sp * w.x + cp * w.z, 0.0, -cp * w.x - sp * w.z);
                let dw_alpha = Vector3::new(-lt * sa, lt * ca, 0.0);
                let d_alpha = Vector3::new(cp * dw_alpha.x, dw_alpha.y, -sp * dw_alpha.x);
                let rz = self.rz(i);
                let g = self.elbow_at(i, q[i]) + rz * ry_w - self.joint_at(i, &p);
                let gq = rz * d_phi;
                let ga = rz * d_alpha;
                for r in 0..3 {
                    let row = 3 * i + r;
                    f[row] = g[r];
                    residual = residual.max(abs(g[r]));
                    jac[row][2 * i] = gq[r];
                    jac[row][2 * i + 1] = ga[r];
                    jac[row][6 + r] = -1.0;
                }
            }
            let dx = solve9(jac, f, self.singular_tol)?;
            let mut step: f64 = 0.0;
            for k in 0..9 {
                x[k] -= dx[k];
                let scaled = if k >= 6 { dx[k] / lt } else { dx[k] };
                step = step.max(abs(scaled));
            }
            if !step.is_finite() {
                break;
            }
            if step <= options.step_tolerance {
                let mut passive = [PassiveAngles {
                    q_na: 0.0,
                    alpha: 0.0,
                }; 3];
                for i in 0..3 {
                    passive[i] = PassiveAngles {
                        q_na: wrap(x[2 * i]),
                        alpha: x[2 * i + 1],
                    };
                }
                return Ok(NewtonSolution {
                    p: Vector3::new(x[6], x[7], x[8]),
                    passive,
                    iterations: it,
                    residual,
                });
            }
        }
        Err(DeltaError::NotConverged {
            iterations: options.max_iterations,
            residual,
        })
    }
}

/// Solves `J dx = f` (9×9) by Gaussian elimination with partial pivoting; a pivot below
/// `tol` times the largest matrix entry is reported as singular.
fn solve9(mut a: [[f64; 9]; 9], mut b: [f64; 9], tol: f64) -> Result<[f64; 9], DeltaError> {
    let mut scale: f64 = 0.0;
    for row in &a {
        for v in row {
            scale = scale.max(abs(*v));
        }
    }
    for col in 0..9 {
        let mut piv = col;
        for r in col + 1..9 {
            if abs(a[r][col]) > abs(a[piv][col]) {
                piv = r;
            }
        }
        let pv = abs(a[piv][col]);
        if !(pv > tol * scale) {
            return Err(DeltaError::Singular {
                measure: if scale > 0.0 { pv / scale } else { 0.0 },
                tolerance: tol,
            });
        }
        a.swap(col, piv);
        b.swap(col, piv);
        for r in col + 1..9 {
            let m = a[r][col] / a[col][col];
            if m != 0.0 {
                for k in col..9 {
                    a[r][k] -= m * a[col][k];
                }
                b[r] -= m * b[col];
            }
        }
    }
    let mut x = [0.0; 9];
    for col in (0..9).rev() {
        let mut s = b[col];
        for k in col + 1..9 {
            s -= a[col][k] * x[k];
        }
        x[col] = s / a[col][col];
    }
    Ok(x)
}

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

/// Largest [`NewtonOptions::max_iterations`] accepted: 1000 (Newton converges quadratically, in
/// under 10 iterations from the rigid start; a cap bounds the time a bad option can take).
pub const MAX_NEWTON_ITERATIONS: usize = 1000;

/// Options of the Newton solve of eq. 41.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Iteration cap.
    pub max_iterations: usize,
    /// Converged when the max-norm of the last step (angles in rad, positions divided by `l_T`)
    /// is at or below this. Newton converges quadratically, so the solution after a step of
    /// 1e-10 is exact to round-off.
    pub step_tolerance: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            max_iterations: 50,
            step_tolerance: 1e-10,
        }
    }
}

/// Result of the Newton solve of eq. 41.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonSolution {
    /// TCP, m, world frame.
    pub p: Vector3<f64>,
    /// Passive angles per arm.
    pub passive: [PassiveAngles; 3],
    /// Newton iterations taken.
    pub iterations: usize,
    /// Max-norm of the loop-closure residual before the last step, m.
    pub residual: f64,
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
    cos_q: [f64; 3],
    sin_q: [f64; 3],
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
