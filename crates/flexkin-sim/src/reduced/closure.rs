//! Loop closure of the reduced Delta (the rapier reference's joint structure,
//! `crate::delta`): for arm i, with `Rz`, `Ry` right-handed rotations,
//!
//! `Rz(β) Ry(q_a) Ry(q_na) Rz(α) Ry(Θ_N) Rz(ψ) = R_p Rz(β) Ry(φ)` (the tip cross, seen from the
//! link and from the platform) and `e_i + R_r t_i = p + R_p d_i` (`R_r = Rz(β) Ry(q_a + q_na)
//! Rz(α)` the link's root frame, `t_i` the link tip in it from the chain shape), 6 equations per
//! arm; unknowns `u = (q_na, α, ψ, φ)` per arm and the platform pose `(p, R_p)`: 18 × 18.
//!
//! The rotation residual is the world-frame rotation vector of `lhs · rhsᵀ`, so the Jacobian
//! with respect to the unknowns (each joint angle turning about its world axis, the platform
//! turned by a world rotation vector `R_p ← exp(δ) R_p`) is exactly the velocity-constraint
//! matrix `A` of [`Closure::jacobian`]: `A u̇ = B η̇ + b q̇_a` at the solution. Newton's method
//! with that analytic Jacobian, or chord iterations with the previous solution's factor.

use rapier3d_f64::na::{Const, Dyn, LU, OMatrix, SMatrix, SVector};

use crate::error::SimError;
use crate::geometry::{DeltaKinematics, arm_angle};
use crate::glam::{DQuat, DVec3};

/// 18-vector of closure unknowns or residuals.
pub(crate) type Vec18 = SVector<f64, 18>;
/// The 18 × 18 closure Jacobian.
pub(crate) type Mat18 = SMatrix<f64, 18, 18>;

/// Closure convergence: Newton/chord step below this (rad or m).
const TOL: f64 = 1e-13;

/// The shape of one link for the closure: tip position in the root frame and tip-segment angle.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LinkTip {
    /// Tip point in the link's root frame, m.
    pub t: DVec3,
    /// `Θ_N`, the tip segment's rotation about the root frame's y, rad.
    pub theta: f64,
}

/// Passive joint angles and platform pose.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LoopState {
    pub q_na: [f64; 3],
    pub alpha: [f64; 3],
    pub psi: [f64; 3],
    pub phi: [f64; 3],
    pub p: DVec3,
    pub r_p: DQuat,
}

/// World-frame joint axes and lever arms of one arm at a closure state (module docs).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ArmAxes {
    /// Link root frame `R_r`.
    pub rr: DQuat,
    /// Elbow point `e`, m.
    pub e: DVec3,
    /// `e − b`, the upper arm from its base joint to the elbow, m.
    pub eb: DVec3,
    /// Axis of `q_a` and `q_na` (`Rz(β) ŷ`, constant).
    pub y_u: DVec3,
    /// Axis of `α` (`R_r ẑ`).
    pub z_r: DVec3,
    /// Axis of the chain angles (`R_r ŷ`).
    pub y_r: DVec3,
    /// Axis of `ψ` (`R_r Ry(Θ_N) ẑ`).
    pub z_t: DVec3,
    /// Axis of `φ` (`R_p Rz(β) ŷ`).
    pub y_p: DVec3,
    /// Tip from the elbow, `R_r t`, m.
    pub te: DVec3,
    /// Tip from the platform centre, `R_p d`, m.
    pub rho: DVec3,
}

/// Arm quantities fixed during one closure solve (module docs).
#[derive(Clone, Copy, Debug)]
struct Fixed {
    /// `Rz(β)`.
    rb: DQuat,
    /// `Rz(β) Ry(q_a)`.
    ua: DQuat,
    e: DVec3,
    eb: DVec3,
    /// `Ry(Θ_N)`.
    tip_rot: DQuat,
    /// Tip in the root frame, m.
    t: DVec3,
    /// Platform anchor in the platform frame, m.
    d: DVec3,
}

/// Geometry the closure needs.
#[derive(Clone, Debug)]
pub(crate) struct Closure {
    kin: DeltaKinematics,
}

/// Rotation vector of `q` (full precision for tiny rotations, `crate::geometry::rotation_vector`).
pub(crate) fn log(q: DQuat) -> DVec3 {
    crate::geometry::rotation_vector(q)
}

/// Writes `v` into rows `r..r + 3` of column `c`.
fn put(a: &mut Mat18, r: usize, c: usize, v: DVec3) {
    a[(r, c)] = v.x;
    a[(r + 1, c)] = v.y;
    a[(r + 2, c)] = v.z;
}

fn max_abs(v: &Vec18) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

impl Closure {
    pub fn new(kin: DeltaKinematics) -> Self {
        Closure { kin }
    }

    /// The rigid pose of motor angles `q` (straight links).
    pub fn rigid(&self, q: [f64; 3]) -> Result<LoopState, SimError> {
        let pose = self.kin.inverse_passive(q)?;
        Ok(LoopState {
            q_na: pose.q_na,
            alpha: pose.alpha,
            psi: pose.alpha.map(|a| -a),
            phi: [0, 1, 2].map(|i| q[i] + pose.q_na[i]),
            p: pose.p,
            r_p: DQuat::IDENTITY,
        })
    }

    /// Elbow point of arm `i` at motor angle `qa`, world, m.
    pub fn elbow(&self, i: usize, qa: f64) -> DVec3 {
        self.kin.elbow(i, qa)
    }

    /// Base joint point of arm `i`, world, m.
    pub fn base(&self, i: usize) -> DVec3 {
        crate::geometry::rot_z(arm_angle(i), DVec3::new(self.kin.base_radius, 0.0, 0.0))
    }

    /// Platform anchor `d_i` in the platform frame, m.
    pub fn anchor(&self, i: usize) -> DVec3 {
        self.kin.platform_offset(i)
    }

    /// What of arm `i` stays fixed while the closure iterates: the motor angle's upper-arm
    /// frame and elbow, the link's tip shape.
    fn fixed(&self, i: usize, qa: f64, tip: &LinkTip) -> Fixed {
        let rb = DQuat::from_rotation_z(arm_angle(i));
        let e = self.elbow(i, qa);
        Fixed {
            rb,
            ua: rb * DQuat::from_rotation_y(qa),
            e,
            eb: e - self.base(i),
            tip_rot: DQuat::from_rotation_y(tip.theta),
            t: tip.t,
            d: self.anchor(i),
        }
    }

    /// The two sides of arm `i`'s tip cross (link side, platform side) and its axes.
    fn sides(f: &Fixed, i: usize, s: &LoopState) -> (DQuat, DQuat, ArmAxes) {
        let rr = f.ua * DQuat::from_rotation_y(s.q_na[i]) * DQuat::from_rotation_z(s.alpha[i]);
        let rt = rr * f.tip_rot;
        let lhs = rt * DQuat::from_rotation_z(s.psi[i]);
        let rhs = s.r_p * f.rb * DQuat::from_rotation_y(s.phi[i]);
        let y_u = f.rb * DVec3::Y;
        let axes = ArmAxes {
            rr,
            e: f.e,
            eb: f.eb,
            y_u,
            z_r: rr * DVec3::Z,
            y_r: rr * DVec3::Y,
            z_t: rt * DVec3::Z,
            y_p: s.r_p * y_u,
            te: rr * f.t,
            rho: s.r_p * f.d,
        };
        (lhs, rhs, axes)
    }

    fn fixed_all(&self, qa: &[f64; 3], tips: &[LinkTip; 3]) -> [Fixed; 3] {
        [0, 1, 2].map(|i| self.fixed(i, qa[i], &tips[i]))
    }

    /// The closure residual at `s` (rotation rows: world rotation vector of `lhs · rhsᵀ`;
    /// position rows: link tip minus platform anchor, m).
    fn residual_fixed(f: &[Fixed; 3], s: &LoopState) -> Vec18 {
        let mut r = Vec18::zeros();
        for (i, fi) in f.iter().enumerate() {
            let (lhs, rhs, ax) = Self::sides(fi, i, s);
            let rot = log(lhs * rhs.inverse());
            let pos = ax.e + ax.te - (s.p + ax.rho);
            for k in 0..3 {
                r[6 * i + k] = rot[k];
                r[6 * i + 3 + k] = pos[k];
            }
        }
        r
    }

    /// The closure Jacobian `A = ∂r/∂u` at `s` from the joint axes (module docs), exact at a
    /// solution; columns in the order of the unknowns `(q_na, α, ψ, φ, p, R_p)`.
    pub fn jacobian_of(axes: &[ArmAxes; 3]) -> Mat18 {
        let mut a = Mat18::zeros();
        for (i, ax) in axes.iter().enumerate() {
            let (ro, po) = (6 * i, 6 * i + 3);
            put(&mut a, ro, i, ax.y_u);
            put(&mut a, po, i, ax.y_u.cross(ax.te));
            put(&mut a, ro, 3 + i, ax.z_r);
            put(&mut a, po, 3 + i, ax.z_r.cross(ax.te));
            put(&mut a, ro, 6 + i, ax.z_t);
            put(&mut a, ro, 9 + i, -ax.y_p);
            for c in 0..3 {
                a[(po + c, 12 + c)] = -1.0;
                a[(ro + c, 15 + c)] = -1.0;
                let mut ec = DVec3::ZERO;
                ec[c] = 1.0;
                put(&mut a, po, 15 + c, ax.rho.cross(ec));
            }
        }
        a
    }

    /// The closure's conditioning at `s` for motor angles `qa` and shapes `tips`: the smallest
    /// singular value of the Jacobian over its Frobenius norm (0 at a constraint singularity,
    /// where the loop equations no longer determine the passive joints and the platform).
    pub fn conditioning(&self, qa: &[f64; 3], tips: &[LinkTip; 3], s: &LoopState) -> f64 {
        let a = Self::jacobian_fixed(&self.fixed_all(qa, tips), s);
        let smin = a
            .singular_values()
            .iter()
            .fold(f64::INFINITY, |m, &x| m.min(x));
        smin / a.norm()
    }

    fn jacobian_fixed(f: &[Fixed; 3], s: &LoopState) -> Mat18 {
        let axes = [0, 1, 2].map(|i| Self::sides(&f[i], i, s).2);
        Self::jacobian_of(&axes)
    }

    /// `s` moved by the increment `du` (the order of the unknowns; the platform rotation part
    /// is a world rotation vector).
    pub fn step(s: &LoopState, du: &Vec18) -> LoopState {
        let mut t = *s;
        for i in 0..3 {
            t.q_na[i] += du[i];
            t.alpha[i] += du[3 + i];
            t.psi[i] += du[6 + i];
            t.phi[i] += du[9 + i];
            t.p[i] += du[12 + i];
        }
        let d = DVec3::new(du[15], du[16], du[17]);
        t.r_p = (DQuat::from_scaled_axis(d) * t.r_p).normalize();
        t
    }

    /// Solves the closure for motor angles `qa` and link shapes `tips` from `guess`: first
    /// chord iterations with `chord` (the factor of a nearby solution) while they contract,
    /// then Newton with a fresh analytic Jacobian each iteration. Converged when the step is
    /// below 1e-13 (rad or m); errors after 40 Newton iterations. Returns the solution and
    /// its arms' world-frame axes.
    pub fn solve(
        &self,
        qa: &[f64; 3],
        tips: &[LinkTip; 3],
        guess: &LoopState,
        chord: Option<&Factor>,
    ) -> Result<(LoopState, [ArmAxes; 3]), SimError> {
        let fx = self.fixed_all(qa, tips);
        let done = |s: LoopState| Ok((s, [0, 1, 2].map(|i| Self::sides(&fx[i], i, &s).2)));
        if let Some(f) = chord {
            let mut s = *guess;
            let mut prev = f64::INFINITY;
            for _ in 0..8 {
                let du = f.solve(&-Self::residual_fixed(&fx, &s));
                let n = max_abs(&du);
                if n.is_nan() || n >= 0.25 * prev {
                    break;
                }
                s = Self::step(&s, &du);
                // Converged when this step, or the next one it predicts from the measured
                // contraction θ = n / prev (linear convergence: ≤ n θ / (1 − θ) left), is below
                // the tolerance; the prediction spares the confirming iteration.
                let theta = n / prev; // 0 on the first step: no estimate yet
                if n < TOL || (prev.is_finite() && n * theta / (1.0 - theta) < TOL) {
                    return done(s);
                }
                prev = n;
            }
        }
        let mut s = *guess;
        for _ in 0..40 {
            let f = Factor::new(Self::jacobian_fixed(&fx, &s))?;
            let du = f.solve(&-Self::residual_fixed(&fx, &s));
            s = Self::step(&s, &du);
            if max_abs(&du) < TOL {
                return done(s);
            }
        }
        Err(SimError::Unreachable(
            "reduced Delta: loop closure did not converge in 40 iterations".into(),
        ))
    }
}

/// An LU-factored closure Jacobian.
#[derive(Clone, Debug)]
pub(crate) struct Factor(LU<f64, Const<18>, Const<18>>);

impl Factor {
    /// Factors `a`; error if it is singular (a singular pose of the loop).
    pub fn new(a: Mat18) -> Result<Self, SimError> {
        let lu = a.lu();
        if !lu.is_invertible() {
            return Err(SimError::Unreachable(
                "reduced Delta: singular loop-closure Jacobian".into(),
            ));
        }
        Ok(Factor(lu))
    }

    /// `A⁻¹ b`.
    pub fn solve(&self, b: &Vec18) -> Vec18 {
        let mut x = *b;
        self.0.solve_mut(&mut x);
        x
    }

    /// `A⁻¹ B` in place for the columns of `b` (one pass over the factor for all of them).
    pub fn solve_columns(&self, b: &mut OMatrix<f64, Const<18>, Dyn>) {
        self.0.solve_mut(b);
    }

    /// One step of inverse power iteration: `x ← A⁻¹ x / |A⁻¹ x|` for a unit `x`; returns
    /// `|A⁻¹ x|`, a lower bound of `|A⁻¹| = 1 / σ_min(A)` that converges to `1 / |λ_min(A)|`
    /// as the steps are repeated (warm-started, it follows the near-null direction as `A`
    /// changes). Infinite if `A⁻¹ x` is not finite.
    pub fn inverse_power_step(&self, x: &mut Vec18) -> f64 {
        let y = self.solve(x);
        let n = y.norm();
        if !(n.is_finite() && n > 0.0) {
            return f64::INFINITY;
        }
        *x = y / n;
        n
    }
}
