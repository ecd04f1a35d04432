//! The structured factorisation of the loop Jacobian: the arms couple only through the platform
//! pose, so `J` (rows arm by arm, columns `[p, ρ | arm 1 | arm 2 | arm 3]`) is block-arrow shaped,
//! `J_i = [P_i | L_i]` with `L_i` the arm's `n` (3 or 4) own unknowns. A Householder QR of each
//! `L_i` (6 × n), `Q_iᵀ [L_i | P_i] = [[R_i, T_i], [0, S_i]]`, eliminates the arm's unknowns; the
//! stacked `S_i` (6 × 6, or 9 × 6 for the least-squares arrangement) is the platform's Schur
//! complement, factorised by a second QR, `S = Q_s [R_s; 0]`. Together this is a QR factorisation
//! of the whole `J = Q [Ũ; 0]` with the block upper-triangular
//! `Ũ = [[R_1, 0, 0, T_1], [0, R_2, 0, T_2], [0, 0, R_3, T_3], [0, 0, 0, R_s]]`, so
//! - the Newton (or Gauss–Newton) step is `Ũ x = −(Qᵀ r)` (the least-squares solution when
//!   `J` is tall: orthogonal eliminations keep the norm),
//! - `(JᵀJ)⁻¹ = Ũ⁻¹ Ũ⁻ᵀ` (the condition estimate's inverse iteration) needs no `Q`,
//! - `‖J‖_F = ‖Ũ‖_F`.
//!
//! About 2 000 flops instead of the dense LU's 3 900, in fixed-size arrays. The cycle uses it for
//! the least-squares arrangement (B1); the square ones take the cheaper LU of
//! [`super::structured_lu`], which a square system allows.
#![allow(clippy::needless_range_loop)]

use nalgebra::SVector;

use super::linearize::ArmJacobian;
use super::slots::NR;
use crate::math::sqrt;

/// One arm's QR: Householder vectors (rows `k..6` of `v[k]`) and factors, column-major.
#[derive(Clone, Copy, Debug)]
struct ArmQr {
    v: [[f64; 6]; 4],
    beta: [f64; 4],
    /// `R_i`, `r[col][row]`, upper triangular `n × n`.
    r: [[f64; 4]; 4],
    /// `T_i` (top `n` rows of `Q_iᵀ P_i`), `t[col][row]`.
    t: [[f64; 4]; 6],
}

/// The factorisation (module docs).
#[derive(Clone, Copy, Debug)]
pub(super) struct Structured {
    /// Own unknowns per arm.
    n: usize,
    arms: [ArmQr; 3],
    sv: [[f64; 9]; 6],
    sbeta: [f64; 6],
    /// `R_s`, `rs[col][row]`.
    rs: [[f64; 6]; 6],
    /// `‖J‖_F`.
    pub(super) frobenius: f64,
}

/// Householder reflection zeroing `x[k+1..m]`: returns `(v, β, α)` with `(I − β v vᵀ) x = α e_k`
/// (`v` zero above `k`); `None` for a zero column.
#[inline(always)]
fn reflector<const M: usize>(x: &[f64; M], k: usize, m: usize) -> Option<([f64; M], f64, f64)> {
    let mut nn = 0.0;
    for j in k..m {
        nn += x[j] * x[j];
    }
    if !(nn > 0.0 && nn.is_finite()) {
        return None;
    }
    let norm = sqrt(nn);
    let alpha = if x[k] > 0.0 { -norm } else { norm };
    let mut v = [0.0; M];
    v[k..m].copy_from_slice(&x[k..m]);
    v[k] -= alpha;
    // vᵀv = ‖x‖² − 2 α x_k + α² = 2 (‖x‖² − α x_k).
    let vtv = 2.0 * (nn - alpha * x[k]);
    Some((v, 2.0 / vtv, alpha))
}

/// `y ← (I − β v vᵀ) y`. Over the whole fixed length: `v` is exactly zero outside `k..m`, so
/// the extra terms add `±0` and leave every bit of the result as the ranged loop would, while
/// the fixed bounds let the compiler unroll (the factorisation's inner kernel, 40 % of its
/// instructions with runtime bounds).
#[inline(always)]
fn reflect<const M: usize>(v: &[f64; M], beta: f64, _k: usize, _m: usize, y: &mut [f64; M]) {
    let mut s = 0.0;
    for j in 0..M {
        s += v[j] * y[j];
    }
    s *= beta;
    for j in 0..M {
        y[j] -= s * v[j];
    }
}

impl Structured {
    /// An empty factor (to be filled by [`Self::factorise`]).
    pub(super) const EMPTY: Self = Self {
        n: 4,
        arms: [ArmQr {
            v: [[0.0; 6]; 4],
            beta: [0.0; 4],
            r: [[0.0; 4]; 4],
            t: [[0.0; 4]; 6],
        }; 3],
        sv: [[0.0; 9]; 6],
        sbeta: [0.0; 6],
        rs: [[0.0; 6]; 6],
        frobenius: 0.0,
    };

    /// Factorises the Jacobian whose arm blocks are `jac`, in place (no 2 kB move), with the
    /// arms' own unknowns the slots `own[..n]` (indices into [`ArmJacobian::own`]). `false`: a
    /// zero pivot (singular); `self` is then unusable.
    pub(super) fn factorise(&mut self, jac: &[ArmJacobian; 3], own: &[usize; 4], n: usize) -> bool {
        // Monomorphised for the two block sizes: fixed loop bounds unroll.
        if n == 3 {
            self.factorise_n::<3>(jac, own)
        } else {
            self.factorise_n::<4>(jac, own)
        }
    }

    fn factorise_n<const N: usize>(&mut self, jac: &[ArmJacobian; 3], own: &[usize; 4]) -> bool {
        let n = N;
        let ms = 3 * (6 - n);
        self.n = n;
        let arms = &mut self.arms;
        let mut s = [[0.0; 9]; 6];
        let mut frob = 0.0;
        for i in 0..3 {
            let mut l = [[0.0; 6]; 4];
            for c in 0..n {
                l[c] = jac[i].own[own[c]];
            }
            let mut p = jac[i].platform;
            for c in 0..n {
                for row in 0..6 {
                    frob += l[c][row] * l[c][row];
                }
            }
            for c in 0..6 {
                for row in 0..6 {
                    frob += p[c][row] * p[c][row];
                }
            }
            let arm = &mut arms[i];
            for k in 0..n {
                let Some((v, beta, alpha)) = reflector(&l[k], k, 6) else {
                    return false;
                };
                l[k][k] = alpha;
                for j in k + 1..6 {
                    l[k][j] = 0.0;
                }
                for c in k + 1..n {
                    reflect(&v, beta, k, 6, &mut l[c]);
                }
                for c in 0..6 {
                    reflect(&v, beta, k, 6, &mut p[c]);
                }
                arm.v[k] = v;
                arm.beta[k] = beta;
            }
            for c in 0..n {
                for row in 0..n {
                    arm.r[c][row] = l[c][row];
                }
            }
            for c in 0..6 {
                for row in 0..n {
                    arm.t[c][row] = p[c][row];
                }
                for row in n..6 {
                    s[c][i * (6 - n) + row - n] = p[c][row];
                }
            }
        }
        let (sv, sbeta, rs) = (&mut self.sv, &mut self.sbeta, &mut self.rs);
        for k in 0..6 {
            let Some((v, beta, alpha)) = reflector(&s[k], k, ms) else {
                return false;
            };
            s[k][k] = alpha;
            for c in k + 1..6 {
                reflect(&v, beta, k, ms, &mut s[c]);
            }
            sv[k] = v;
            sbeta[k] = beta;
        }
        for c in 0..6 {
            for row in 0..=c {
                rs[c][row] = s[c][row];
            }
        }
        self.frobenius = sqrt(frob);
        self.pivots_nonzero()
    }

    fn pivots_nonzero(&self) -> bool {
        (0..6).all(|k| self.rs[k][k] != 0.0)
            && self
                .arms
                .iter()
                .all(|a| (0..self.n).all(|k| a.r[k][k] != 0.0))
    }

    /// `x = −J⁺ r` (Newton step, or the Gauss–Newton step for the tall system), in the
    /// reference's active ordering `[p, ρ, arm 1, arm 2, arm 3]`.
    pub(super) fn solve(&self, r: &SVector<f64, NR>) -> SVector<f64, NR> {
        if self.n == 3 {
            self.solve_n::<3>(r)
        } else {
            self.solve_n::<4>(r)
        }
    }

    fn solve_n<const N: usize>(&self, r: &SVector<f64, NR>) -> SVector<f64, NR> {
        let n = N;
        let ms = 3 * (6 - n);
        let mut ys = [0.0; 9];
        let mut y1 = [[0.0; 4]; 3];
        for i in 0..3 {
            let arm = &self.arms[i];
            let mut y = [0.0; 6];
            for row in 0..6 {
                y[row] = r[6 * i + row];
            }
            for k in 0..n {
                reflect(&arm.v[k], arm.beta[k], k, 6, &mut y);
            }
            y1[i][..n].copy_from_slice(&y[..n]);
            for row in n..6 {
                ys[i * (6 - n) + row - n] = y[row];
            }
        }
        for k in 0..6 {
            reflect(&self.sv[k], self.sbeta[k], k, ms, &mut ys);
        }
        let mut dp = [0.0; 6];
        for row in (0..6).rev() {
            let mut acc = -ys[row];
            for c in row + 1..6 {
                acc -= self.rs[c][row] * dp[c];
            }
            dp[row] = acc / self.rs[row][row];
        }
        let mut x = SVector::<f64, NR>::zeros();
        for c in 0..6 {
            x[c] = dp[c];
        }
        for i in 0..3 {
            let arm = &self.arms[i];
            let mut b = [0.0; 4];
            for row in 0..n {
                let mut acc = -y1[i][row];
                for c in 0..6 {
                    acc -= arm.t[c][row] * dp[c];
                }
                b[row] = acc;
            }
            let mut dx = [0.0; 4];
            for row in (0..n).rev() {
                let mut acc = b[row];
                for c in row + 1..n {
                    acc -= arm.r[c][row] * dx[c];
                }
                dx[row] = acc / arm.r[row][row];
            }
            for c in 0..n {
                x[6 + n * i + c] = dx[c];
            }
        }
        x
    }

    /// `(JᵀJ)⁻¹ v = Ũ⁻¹ Ũ⁻ᵀ v` (active ordering).
    pub(super) fn inverse_normal(&self, v: &SVector<f64, NR>) -> SVector<f64, NR> {
        if self.n == 3 {
            self.inverse_normal_n::<3>(v)
        } else {
            self.inverse_normal_n::<4>(v)
        }
    }

    fn inverse_normal_n<const N: usize>(&self, v: &SVector<f64, NR>) -> SVector<f64, NR> {
        let n = N;
        // Ũᵀ w = v: the arms' blocks first (Rᵢᵀ lower triangular), then the platform's.
        let mut w = [[0.0; 4]; 3];
        let mut wp = [0.0; 6];
        for c in 0..6 {
            wp[c] = v[c];
        }
        for i in 0..3 {
            let arm = &self.arms[i];
            for row in 0..n {
                let mut acc = v[6 + n * i + row];
                for c in 0..row {
                    acc -= arm.r[row][c] * w[i][c];
                }
                w[i][row] = acc / arm.r[row][row];
            }
            for c in 0..6 {
                for row in 0..n {
                    wp[c] -= arm.t[c][row] * w[i][row];
                }
            }
        }
        for row in 0..6 {
            let mut acc = wp[row];
            for c in 0..row {
                acc -= self.rs[row][c] * wp[c];
            }
            wp[row] = acc / self.rs[row][row];
        }
        // Ũ y = w: the platform's block first, then each arm's.
        let mut yp = [0.0; 6];
        for row in (0..6).rev() {
            let mut acc = wp[row];
            for c in row + 1..6 {
                acc -= self.rs[c][row] * yp[c];
            }
            yp[row] = acc / self.rs[row][row];
        }
        let mut y = SVector::<f64, NR>::zeros();
        for c in 0..6 {
            y[c] = yp[c];
        }
        for i in 0..3 {
            let arm = &self.arms[i];
            let mut b = [0.0; 4];
            for row in 0..n {
                let mut acc = w[i][row];
                for c in 0..6 {
                    acc -= arm.t[c][row] * yp[c];
                }
                b[row] = acc;
            }
            let mut yi = [0.0; 4];
            for row in (0..n).rev() {
                let mut acc = b[row];
                for c in row + 1..n {
                    acc -= arm.r[c][row] * yi[c];
                }
                yi[row] = acc / arm.r[row][row];
            }
            for c in 0..n {
                y[6 + n * i + c] = yi[c];
            }
        }
        y
    }
}
