//! Loop closure of the reduced Delta (the rapier reference's joint structure,
//! `crate::delta`): for arm i, with `Rz`, `Ry` right-handed rotations,
//!
//! `Rz(β) Ry(q_a) Ry(q_na) Rz(α) Ry(Θ_N) Rz(ψ) = R_p Rz(β) Ry(φ)` (the tip cross, seen from the
//! link and from the platform) and `e_i + R_r t_i = p + R_p d_i` (`R_r = Rz(β) Ry(q_a + q_na)
//! Rz(α)` the link's root frame, `t_i` the link tip in it from the chain shape), 6 equations per
//! arm; unknowns `q_na, α, ψ, φ` per arm and the platform pose `(p, R_p)`: 18 × 18. Newton's
//! method with a forward-difference Jacobian, warm-started; the rotation residual is the rotation
//! vector of `R_rhsᵀ R_lhs`.

use rapier3d_f64::na::{DMatrix, DVector};

use crate::error::SimError;
use crate::geometry::{DeltaKinematics, arm_angle};
use crate::glam::{DQuat, DVec3};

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

/// Geometry the closure needs.
#[derive(Clone, Debug)]
pub(crate) struct Closure {
    kin: DeltaKinematics,
}

/// Rotation vector of `q` (full precision for tiny rotations, `crate::geometry::rotation_vector`).
pub(crate) fn log(q: DQuat) -> DVec3 {
    crate::geometry::rotation_vector(q)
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

    /// Root frame rotation `Rz(β) Ry(q_a + q_na) Rz(α)` of arm `i`.
    pub fn root_frame(i: usize, qa: f64, qna: f64, alpha: f64) -> DQuat {
        DQuat::from_rotation_z(arm_angle(i))
            * DQuat::from_rotation_y(qa + qna)
            * DQuat::from_rotation_z(alpha)
    }

    /// Elbow point of arm `i` at motor angle `qa`, world, m.
    pub fn elbow(&self, i: usize, qa: f64) -> DVec3 {
        self.kin.elbow(i, qa)
    }

    /// Platform anchor `d_i` in the platform frame, m.
    pub fn anchor(&self, i: usize) -> DVec3 {
        self.kin.platform_offset(i)
    }

    fn residual(&self, qa: &[f64; 3], tips: &[LinkTip; 3], s: &LoopState, out: &mut [f64]) {
        for i in 0..3 {
            let rb = DQuat::from_rotation_z(arm_angle(i));
            let rr = Self::root_frame(i, qa[i], s.q_na[i], s.alpha[i]);
            let lhs = rr * DQuat::from_rotation_y(tips[i].theta) * DQuat::from_rotation_z(s.psi[i]);
            let rhs = s.r_p * rb * DQuat::from_rotation_y(s.phi[i]);
            let rot = log(rhs.inverse() * lhs);
            let pos = self.elbow(i, qa[i]) + rr * tips[i].t - (s.p + s.r_p * self.anchor(i));
            out[6 * i..6 * i + 3].copy_from_slice(&rot.to_array());
            out[6 * i + 3..6 * i + 6].copy_from_slice(&pos.to_array());
        }
    }

    fn perturbed(s: &LoopState, k: usize, h: f64) -> LoopState {
        let mut t = *s;
        match k {
            0..=2 => t.q_na[k] += h,
            3..=5 => t.alpha[k - 3] += h,
            6..=8 => t.psi[k - 6] += h,
            9..=11 => t.phi[k - 9] += h,
            12..=14 => t.p[k - 12] += h,
            _ => {
                let mut d = DVec3::ZERO;
                d[k - 15] = h;
                t.r_p = DQuat::from_scaled_axis(d) * t.r_p;
            }
        }
        t
    }

    /// The closure Jacobian `∂r/∂u` at `s` (forward differences, step 1e-7), LU-factored.
    pub fn jacobian(
        &self,
        qa: &[f64; 3],
        tips: &[LinkTip; 3],
        s: &LoopState,
    ) -> Result<Factor, SimError> {
        let mut r = [0.0; 18];
        let mut rp = [0.0; 18];
        let h = 1e-7;
        self.residual(qa, tips, s, &mut r);
        let mut jac = DMatrix::zeros(18, 18);
        for k in 0..18 {
            self.residual(qa, tips, &Self::perturbed(s, k, h), &mut rp);
            for row in 0..18 {
                jac[(row, k)] = (rp[row] - r[row]) / h;
            }
        }
        let lu = jac.lu();
        if !lu.is_invertible() {
            return Err(SimError::Unreachable(
                "reduced Delta: singular loop-closure Jacobian".into(),
            ));
        }
        Ok(Factor(lu))
    }

    /// `s` moved by the increment `du` (18 entries, the order of the unknowns).
    pub fn step(s: &LoopState, du: &[f64]) -> LoopState {
        let mut t = *s;
        for (k, &d) in du.iter().enumerate() {
            t = Self::perturbed(&t, k, d);
        }
        t
    }

    /// The closure residual for shapes `tips` at `s`.
    pub fn residual_at(&self, qa: &[f64; 3], tips: &[LinkTip; 3], s: &LoopState) -> [f64; 18] {
        let mut r = [0.0; 18];
        self.residual(qa, tips, s, &mut r);
        r
    }

    /// Solves the closure for motor angles `qa` and link shapes `tips`, starting from `guess`,
    /// with the factor `jac` when given (chord iterations: linear convergence from a good
    /// guess) or a fresh one each iteration (Newton). Converged when the step is below 1e-13
    /// (rad or m); errors after 40 iterations.
    pub fn solve_with(
        &self,
        qa: &[f64; 3],
        tips: &[LinkTip; 3],
        guess: &LoopState,
        jac: Option<&Factor>,
    ) -> Result<LoopState, SimError> {
        let mut s = *guess;
        for _ in 0..40 {
            let fresh;
            let f = match jac {
                Some(f) => f,
                None => {
                    fresh = self.jacobian(qa, tips, &s)?;
                    &fresh
                }
            };
            let r = self.residual_at(qa, tips, &s);
            let step = f.solve(&r);
            s = Self::step(&s, &step);
            if step.iter().fold(0.0f64, |m, v| m.max(v.abs())) < 1e-13 {
                return Ok(s);
            }
        }
        Err(SimError::Unreachable(
            "reduced Delta: loop closure did not converge in 40 iterations".into(),
        ))
    }
}

/// An LU-factored closure Jacobian.
pub(crate) struct Factor(rapier3d_f64::na::LU<f64, rapier3d_f64::na::Dyn, rapier3d_f64::na::Dyn>);

impl Factor {
    /// The Newton step `−J⁻¹ r`.
    pub fn solve(&self, r: &[f64; 18]) -> [f64; 18] {
        let rhs = -DVector::from_row_slice(r);
        let x = self.0.solve(&rhs).unwrap_or_else(|| DVector::zeros(18));
        let mut out = [0.0; 18];
        out.copy_from_slice(x.as_slice());
        out
    }
}

/// Tip point (root frame) and tip angle of a chain with segment angles `theta[j]` (j = 0..=N,
/// `theta[0] = 0`) and segment lengths `len[j]`.
pub(crate) fn chain_tip(theta: &[f64], len: &[f64]) -> LinkTip {
    let mut t = DVec3::ZERO;
    for (&th, &l) in theta.iter().zip(len) {
        t += l * DVec3::new(th.cos(), 0.0, -th.sin());
    }
    LinkTip {
        t,
        theta: *theta.last().unwrap_or(&0.0),
    }
}
