//! The loop closure evaluated for the structured solver: each arm's six scaled residuals and,
//! on request, its Jacobian blocks in closed form — the arm's own slots, its motor angle and the
//! platform pose — without forming the 18 × 27 matrix of the reference evaluation
//! ([`super::closure`]), whose formulas these are.
//!
//! The orientation columns use `vee(skew(m [x]×)) = G x` and `vee(skew(−[w]× m)) = −Gᵀ w` with
//! `G = ½ (tr(m) I − mᵀ)` (from `[x]× A + Aᵀ [x]× = [(tr(A) I − A) x]×`), one 3 × 3 product per
//! column instead of a skew-matrix product.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, SVector, Vector3};

use super::slots::{NR, Slots, leg_slot};
use super::state::LoopSensor;
use crate::math::{left_jacobian, rotation, sin_cos_fast};

/// One arm's Jacobian blocks, scaled like the reference's (position rows divided by `l_T`,
/// columns multiplied by the slot scale); each column is the arm's six residual rows.
#[derive(Clone, Copy, Debug)]
pub(super) struct ArmJacobian {
    /// Columns for the arm's slots `q_na, α, ψ, φ, a₁, a₂` (zero for `a₂` with one mode).
    pub(super) own: [[f64; 6]; 6],
    /// Column for the arm's motor angle.
    pub(super) motor: [f64; 6],
    /// Columns for the platform position `p` (3) and rotation vector `ρ` (3).
    pub(super) platform: [[f64; 6]; 6],
}

/// `(sin, cos)` of an elementary rotation's matrix entries.
#[inline(always)]
fn ry_sc(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

#[inline(always)]
fn rz_sc(s: f64, c: f64) -> Matrix3<f64> {
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

impl<const K: usize> LoopSensor<K> {
    /// The 18 scaled residuals at `z` and, when `jac` is given, each arm's Jacobian blocks.
    pub(super) fn linearize(
        &self,
        z: &Slots,
        mut jac: Option<&mut [ArmJacobian; 3]>,
    ) -> SVector<f64, NR> {
        let g = &self.geometry;
        let l = g.lower_arm();
        let inv_l = 1.0 / l;
        let rho = Vector3::new(z[3], z[4], z[5]);
        let rp = rotation(&rho);
        let jl = if jac.is_some() {
            left_jacobian(&rho)
        } else {
            Matrix3::zeros()
        };
        let p = Vector3::new(z[0], z[1], z[2]);
        let mut r = SVector::<f64, NR>::zeros();
        for i in 0..3 {
            let b = leg_slot(i, 0);
            let q = z[24 + i];
            let (qna, alpha, psi, phi) = (z[b], z[b + 1], z[b + 2], z[b + 3]);
            let mut a = [0.0; K];
            for k in 0..K {
                a[k] = z[b + 4 + k];
            }
            let mut dtip = [[0.0; 3]; K];
            let tip = self
                .shape
                .tip_fast(&a, if jac.is_some() { Some(&mut dtip) } else { None });
            let (sq, cq) = sin_cos_fast(q);
            let (st, ct) = sin_cos_fast(q + qna);
            let (sa, ca) = sin_cos_fast(alpha);
            let (sp, cp) = sin_cos_fast(psi);
            let (sf, cf) = sin_cos_fast(phi);
            let (ss, cs) = sin_cos_fast(-tip.slope);
            let rzb = &self.rz[i];
            let elbow = rzb
                * Vector3::new(
                    g.base_radius() + g.upper_arm() * cq,
                    0.0,
                    -g.upper_arm() * sq,
                );
            let r0 = rzb * (ry_sc(st, ct) * rz_sc(sa, ca));
            let t = Vector3::new(tip.x, 0.0, tip.z);
            let bm = ry_sc(ss, cs) * rz_sc(sp, cp);
            let rpc = rp * (rzb.column(0) * g.platform_radius());
            let plat = rp * (rzb * ry_sc(sf, cf));
            let m = plat.transpose() * (r0 * bm);
            let pos = elbow + r0 * t - p - rpc;
            let row = 6 * i;
            r[row] = pos.x * inv_l;
            r[row + 1] = pos.y * inv_l;
            r[row + 2] = pos.z * inv_l;
            r[row + 3] = 0.5 * (m[(2, 1)] - m[(1, 2)]);
            r[row + 4] = 0.5 * (m[(0, 2)] - m[(2, 0)]);
            r[row + 5] = 0.5 * (m[(1, 0)] - m[(0, 1)]);
            let Some(jac) = jac.as_deref_mut() else {
                continue;
            };
            let arm = &mut jac[i];
            let tr = m[(0, 0)] + m[(1, 1)] + m[(2, 2)];
            let gm = (Matrix3::identity() * tr - m.transpose()) * 0.5;
            let col = |dpos: Vector3<f64>, dm: Vector3<f64>, sc: f64| {
                [
                    dpos.x * inv_l * sc,
                    dpos.y * inv_l * sc,
                    dpos.z * inv_l * sc,
                    dm.x * sc,
                    dm.y * sc,
                    dm.z * sc,
                ]
            };
            let zero = Vector3::zeros();
            // Platform position (scale l_T: the column is −e_k) and rotation (through J_l).
            for k in 0..3 {
                let mut c = [0.0; 6];
                c[k] = -1.0;
                arm.platform[k] = c;
            }
            let orient = -(gm.transpose() * (plat.transpose() * jl));
            let shift = rpc.cross_matrix() * jl;
            for k in 0..3 {
                arm.platform[3 + k] = col(
                    shift.column(k).into_owned(),
                    orient.column(k).into_owned(),
                    1.0,
                );
            }
            // q_na and the motor angle: r0 turns about u = Rz(α)ᵀ y.
            let bmt = bm.transpose();
            let u = Vector3::new(sa, ca, 0.0);
            let dpos_u = r0 * u.cross(&t);
            let dm_u = gm * (bmt * u);
            arm.own[0] = col(dpos_u, dm_u, 1.0);
            let d_elbow = rzb * Vector3::new(-g.upper_arm() * sq, 0.0, -g.upper_arm() * cq);
            arm.motor = col(dpos_u + d_elbow, dm_u, 1.0);
            // α: r0 turns about its z.
            let ez = Vector3::z();
            arm.own[1] = col(r0 * ez.cross(&t), gm * bmt.column(2), 1.0);
            // ψ: the leg turns about its tip z.
            arm.own[2] = col(zero, gm.column(2).into_owned(), 1.0);
            // φ: the platform joint turns about the arm's y.
            arm.own[3] = col(zero, -gm.row(1).transpose(), 1.0);
            // Amplitudes: tip position through the quadrature, tip slope about Rz(ψ)ᵀ y.
            let dm_v = gm * Vector3::new(sp, cp, 0.0);
            let sc = self.scale[b + 4];
            for k in 0..K {
                let dt = Vector3::new(dtip[k][0], 0.0, dtip[k][1]);
                arm.own[4 + k] = col(r0 * dt, dm_v * (-dtip[k][2]), sc);
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    //! The closed-form blocks against the reference's hand-derived derivatives (themselves
    //! checked against central differences in `closure`), at states that are not solutions.
    use super::*;
    use crate::closed_loop::closure::tests::state;
    use crate::closed_loop::slots::NZ;
    use crate::closed_loop::{Arrangement, LinkShape};
    use crate::delta::DeltaGeometry;

    #[test]
    fn closed_form_blocks_equal_the_reference_derivatives() {
        let g = DeltaGeometry::paper();
        let shape = LinkShape::<2>::pinned_pinned(g.lower_arm()).unwrap();
        let s = LoopSensor::new(g, shape, Arrangement::PlatformAndElbow).unwrap();
        for rho in [[0.03, -0.02, 0.05], [2e-5, 1e-5, -3e-5]] {
            let z = state(&g, rho);
            let (r_ref, d) = s.residual_and_derivatives(&z);
            let mut jac = [ArmJacobian {
                own: [[0.0; 6]; 6],
                motor: [0.0; 6],
                platform: [[0.0; 6]; 6],
            }; 3];
            let r = s.linearize(&z, Some(&mut jac));
            assert!((r - r_ref).amax() < 1e-15, "{:e}", (r - r_ref).amax());
            assert!((s.linearize(&z, None) - r).amax() == 0.0);
            let mut worst = 0.0f64;
            for i in 0..3 {
                for row in 0..6 {
                    let rr = 6 * i + row;
                    for c in 0..6 {
                        worst = worst.max((jac[i].platform[c][row] - d[(rr, c)]).abs());
                        worst = worst.max((jac[i].own[c][row] - d[(rr, leg_slot(i, c))]).abs());
                    }
                    worst = worst.max((jac[i].motor[row] - d[(rr, 24 + i)]).abs());
                    // Other arms' slots do not enter this arm's rows.
                    for j in (0..3).filter(|&j| j != i) {
                        for c in 0..6 {
                            assert_eq!(d[(rr, leg_slot(j, c))], 0.0);
                        }
                        assert_eq!(d[(rr, 24 + j)], 0.0);
                    }
                }
            }
            assert_eq!(NZ, 27);
            assert!(worst < 1e-13, "ρ = {rho:?}: worst mismatch {worst:e}");
        }
    }
}
