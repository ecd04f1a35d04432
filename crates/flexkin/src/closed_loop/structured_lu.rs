//! The structured factorisation of the square arrangements' loop Jacobian by Gaussian
//! elimination: the block-arrow shape of [`super::structured`] (each arm's six equations couple
//! to the others only through the platform pose), with each arm's four own unknowns eliminated
//! by an LU with partial pivoting of its 6 × 4 block instead of a Householder QR, and the
//! platform's 6 × 6 Schur complement factorised the same way:
//! `P_i [L_i | P_i] = M_i [[U_i, T_i], [0, S_i]]` per arm (`M_i` unit lower triangular), then
//! `P_s S = M_s U_s` for the stacked `S_i`. A third of the QR's flops (≈ 800 against ≈ 2 000):
//! for a square system both give the one Newton step; the least-squares arrangement (B1, whose
//! Gauss–Newton step needs the orthogonal elimination) keeps the QR.
//!
//! The condition estimate's `(JᵀJ)⁻¹ v = J⁻¹ J⁻ᵀ v` runs through the factors both ways
//! ([`StructuredLu::inverse_normal`]).
#![allow(clippy::needless_range_loop)]

use nalgebra::SVector;

use super::linearize::ArmJacobian;
use super::slots::NR;
use crate::math::{abs, sqrt};

/// Columns of an arm's rows: its four own unknowns, then the platform's six.
const W: usize = 10;

/// The factorisation (module docs).
#[derive(Clone, Copy, Debug)]
pub(super) struct StructuredLu {
    /// Per arm, row-major `[own 4 | platform 6]` after elimination: `U_i` and `T_i` in rows
    /// 0..4, the multipliers of `M_i` below `U_i`'s diagonal (rows 4, 5 of the platform columns
    /// are `S_i`, copied into `s`).
    arms: [[[f64; W]; 6]; 3],
    /// Row interchanges per arm: step `k` swapped rows `k` and `piv[k]`.
    piv: [[usize; 4]; 3],
    /// `M_s` (below the diagonal) and `U_s` of the Schur complement, row-major.
    s: [[f64; 6]; 6],
    spiv: [usize; 6],
    /// Reciprocals of the diagonals of `U_i` and `U_s`.
    uinv: [[f64; 4]; 3],
    sinv: [f64; 6],
    /// `‖J‖_F`.
    pub(super) frobenius: f64,
}

/// LU with partial pivoting of the first `n` columns of `a` in place (rows swapped whole,
/// LAPACK's convention: `P a = M U`), the pivots' reciprocals in `inv_diag` (the solves then
/// multiply: a division's latency is 4–5 multiplications' on the triangular solves' serial
/// chain); `false` on a zero or non-finite pivot.
#[inline(always)]
fn eliminate<const C: usize, const R: usize>(
    a: &mut [[f64; C]; R],
    piv: &mut [usize],
    inv_diag: &mut [f64],
    n: usize,
) -> bool {
    for k in 0..n {
        let mut p = k;
        let mut best = abs(a[k][k]);
        for r in k + 1..R {
            if abs(a[r][k]) > best {
                best = abs(a[r][k]);
                p = r;
            }
        }
        if !(best > 0.0 && best.is_finite()) {
            return false;
        }
        a.swap(k, p);
        piv[k] = p;
        let inv = 1.0 / a[k][k];
        inv_diag[k] = inv;
        let pivot_row = a[k];
        for r in k + 1..R {
            let m = a[r][k] * inv;
            a[r][k] = m;
            for c in k + 1..C {
                a[r][c] -= m * pivot_row[c];
            }
        }
    }
    true
}

impl StructuredLu {
    /// An empty factor (to be filled by [`Self::factorise`]).
    pub(super) const EMPTY: Self = Self {
        arms: [[[0.0; W]; 6]; 3],
        piv: [[0; 4]; 3],
        s: [[0.0; 6]; 6],
        spiv: [0; 6],
        uinv: [[0.0; 4]; 3],
        sinv: [0.0; 6],
        frobenius: 0.0,
    };

    /// Factorises the Jacobian whose arm blocks are `jac`, the arms' four own unknowns the
    /// slots `own` (indices into [`ArmJacobian::own`]). `false`: a zero pivot (singular).
    pub(super) fn factorise(&mut self, jac: &[ArmJacobian; 3], own: &[usize; 4]) -> bool {
        let mut frob = 0.0;
        for i in 0..3 {
            let a = &mut self.arms[i];
            for r in 0..6 {
                for c in 0..4 {
                    a[r][c] = jac[i].own[own[c]][r];
                }
                for c in 0..6 {
                    a[r][4 + c] = jac[i].platform[c][r];
                }
                for c in 0..W {
                    frob += a[r][c] * a[r][c];
                }
            }
            if !eliminate(a, &mut self.piv[i], &mut self.uinv[i], 4) {
                return false;
            }
            for j in 0..2 {
                self.s[2 * i + j].copy_from_slice(&a[4 + j][4..W]);
            }
        }
        self.frobenius = sqrt(frob);
        eliminate(&mut self.s, &mut self.spiv, &mut self.sinv, 6)
    }

    /// `x = J⁻¹ r` in the active ordering `[p, ρ, arm 1, arm 2, arm 3]`.
    fn solve_plain(&self, r: &SVector<f64, NR>) -> SVector<f64, NR> {
        let mut y1 = [[0.0; 4]; 3];
        let mut ys = [0.0; 6];
        for i in 0..3 {
            let a = &self.arms[i];
            let mut y = [0.0; 6];
            for row in 0..6 {
                y[row] = r[6 * i + row];
            }
            for k in 0..4 {
                y.swap(k, self.piv[i][k]);
            }
            for k in 0..4 {
                for row in k + 1..6 {
                    y[row] -= a[row][k] * y[k];
                }
            }
            y1[i].copy_from_slice(&y[..4]);
            ys[2 * i] = y[4];
            ys[2 * i + 1] = y[5];
        }
        for k in 0..6 {
            ys.swap(k, self.spiv[k]);
        }
        for k in 0..6 {
            for row in k + 1..6 {
                ys[row] -= self.s[row][k] * ys[k];
            }
        }
        let mut dp = [0.0; 6];
        for row in (0..6).rev() {
            let mut acc = ys[row];
            for c in row + 1..6 {
                acc -= self.s[row][c] * dp[c];
            }
            dp[row] = acc * self.sinv[row];
        }
        let mut x = SVector::<f64, NR>::zeros();
        for c in 0..6 {
            x[c] = dp[c];
        }
        for i in 0..3 {
            let a = &self.arms[i];
            let mut dx = [0.0; 4];
            for row in (0..4).rev() {
                let mut acc = y1[i][row];
                for c in 0..6 {
                    acc -= a[row][4 + c] * dp[c];
                }
                for c in row + 1..4 {
                    acc -= a[row][c] * dx[c];
                }
                dx[row] = acc * self.uinv[i][row];
            }
            for c in 0..4 {
                x[6 + 4 * i + c] = dx[c];
            }
        }
        x
    }

    /// `x = −J⁻¹ r` (the Newton step), active ordering.
    pub(super) fn solve(&self, r: &SVector<f64, NR>) -> SVector<f64, NR> {
        -self.solve_plain(r)
    }

    /// `(JᵀJ)⁻¹ v = J⁻¹ J⁻ᵀ v` (active ordering).
    pub(super) fn inverse_normal(&self, v: &SVector<f64, NR>) -> SVector<f64, NR> {
        // Jᵀ w = v, arm rows `[A_i B_i] = P_iᵀ M_i [[U_i, T_i], [0, S_i]]`: with
        // `ŵ_i = M_iᵀ P_i w_i`, `U_iᵀ ŵ_i[..4] = v_i` and `Sᵀ ŵ[4..] = v_p − Σ T_iᵀ ŵ_i[..4]`.
        let mut wh = [[0.0; 6]; 3];
        let mut rhs = [0.0; 6];
        for c in 0..6 {
            rhs[c] = v[c];
        }
        for i in 0..3 {
            let a = &self.arms[i];
            for row in 0..4 {
                let mut acc = v[6 + 4 * i + row];
                for c in 0..row {
                    acc -= a[c][row] * wh[i][c];
                }
                wh[i][row] = acc * self.uinv[i][row];
            }
            for c in 0..6 {
                for row in 0..4 {
                    rhs[c] -= a[row][4 + c] * wh[i][row];
                }
            }
        }
        // Sᵀ = U_sᵀ M_sᵀ P_s: forward with U_sᵀ, backward with M_sᵀ, then P_sᵀ.
        let s = &self.s;
        let mut g = [0.0; 6];
        for row in 0..6 {
            let mut acc = rhs[row];
            for c in 0..row {
                acc -= s[c][row] * g[c];
            }
            g[row] = acc * self.sinv[row];
        }
        for k in (0..6).rev() {
            for r in k + 1..6 {
                g[k] -= s[r][k] * g[r];
            }
        }
        for k in (0..6).rev() {
            g.swap(k, self.spiv[k]);
        }
        let mut w = SVector::<f64, NR>::zeros();
        for i in 0..3 {
            let a = &self.arms[i];
            let mut t = wh[i];
            t[4] = g[2 * i];
            t[5] = g[2 * i + 1];
            for k in (0..4).rev() {
                for r in k + 1..6 {
                    t[k] -= a[r][k] * t[r];
                }
            }
            for k in (0..4).rev() {
                t.swap(k, self.piv[i][k]);
            }
            for row in 0..6 {
                w[6 * i + row] = t[row];
            }
        }
        self.solve_plain(&w)
    }
}

#[cfg(test)]
mod tests {
    //! The LU factor against the QR one ([`super::super::structured`], orthogonal, an
    //! independent elimination) and against the dense Jacobian itself, on the closed-form
    //! blocks at states that are not solutions.
    use super::*;
    use crate::closed_loop::linearize::tests::b2_blocks;
    use crate::closed_loop::structured::Structured;

    #[test]
    fn lu_and_qr_factors_give_the_same_steps_and_normal_inverse() {
        let (s, states) = b2_blocks();
        assert_eq!(s.n_own, 4);
        for (_, r, jac) in states {
            let mut qr = Structured::EMPTY;
            assert!(qr.factorise(&jac, &s.own, 4));
            let mut lu = StructuredLu::EMPTY;
            assert!(lu.factorise(&jac, &s.own));
            assert!((lu.frobenius - qr.frobenius).abs() < 1e-14 * qr.frobenius);
            // J x = −r row by row from the blocks (the dense product, independent of both).
            let x = lu.solve(&r);
            for i in 0..3 {
                for row in 0..6 {
                    let mut acc = r[6 * i + row];
                    for c in 0..6 {
                        acc += jac[i].platform[c][row] * x[c];
                    }
                    for c in 0..4 {
                        acc += jac[i].own[s.own[c]][row] * x[6 + 4 * i + c];
                    }
                    assert!(acc.abs() < 1e-13, "arm {i} row {row}: {acc:e}");
                }
            }
            assert!((x - qr.solve(&r)).amax() < 1e-12 * x.amax());
            let mut v = SVector::<f64, NR>::zeros();
            for k in 0..NR {
                v[k] = (k as f64 * 0.37).sin();
            }
            let a = lu.inverse_normal(&v);
            let b = qr.inverse_normal(&v);
            assert!(
                (a - b).amax() < 1e-10 * b.amax(),
                "{:e}",
                (a - b).amax() / b.amax()
            );
        }
    }
}
