//! The Newton solve of the nine loop-closure equations (paper eq. 41), the second method to the
//! closed form of [`DeltaGeometry::forward_flex`].

// `!(x > tol)` is deliberate: it is true for NaN too, so a NaN can never pass a test.
// Index loops over the three arms read several parallel arrays at once.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop)]

use nalgebra::{SMatrix, SVector, Vector3};

use crate::math::{abs, sin_cos};

use super::error::DeltaError;
use super::geometry::DeltaGeometry;
use super::geometry::{check_finite, wrap};
use super::pose::PassiveAngles;

impl DeltaGeometry {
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
        self.check_deflections(&delta)?;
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
        self.check_deflections(&delta)?;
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

/// Solves `J dx = f` (9×9) by nalgebra's LU with partial pivoting (the small dense route the
/// closed-loop sensor's reference solver also takes); a pivot below `tol` times the largest
/// matrix entry is reported as singular.
pub(super) fn solve9(a: [[f64; 9]; 9], b: [f64; 9], tol: f64) -> Result<[f64; 9], DeltaError> {
    let m = SMatrix::<f64, 9, 9>::from_fn(|r, c| a[r][c]);
    let scale = m.amax();
    let lu = m.lu();
    let pv = lu
        .u()
        .diagonal()
        .iter()
        .fold(f64::INFINITY, |p, d| p.min(abs(*d)));
    if !(pv > tol * scale) {
        return Err(DeltaError::Singular {
            measure: if scale > 0.0 { pv / scale } else { 0.0 },
            tolerance: tol,
        });
    }
    let x = lu
        .solve(&SVector::<f64, 9>::from(b))
        .ok_or(DeltaError::Singular {
            measure: 0.0,
            tolerance: tol,
        })?;
    Ok(x.into())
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
