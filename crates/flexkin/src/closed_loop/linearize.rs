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

use super::shape::{LinkTip, QUADRATURE_POINTS};
use super::slots::{NR, Slots, leg_slot};
use super::state::LoopSensor;
use crate::math::{left_jacobian, rotation, sin_cos_fast, sin_cos_small};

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

/// One arm's frames at the state of a [`LoopSensor::linearize_frames`] call, kept for the
/// second-order term ([`super::curvature`]) so that it needs no trigonometry of its own.
#[derive(Clone, Copy, Debug)]
pub(super) struct ArmFrames {
    /// Root-tangent frame `F_i Ry(q_na) Rz(α)`.
    pub(super) r0: Matrix3<f64>,
    /// Tip in that frame `(X, 0, Z)`, m.
    pub(super) t: Vector3<f64>,
    /// Tip frame relative to `r0`: `Ry(−θ_tip) Rz(ψ)`.
    pub(super) bm: Matrix3<f64>,
    /// Platform joint's offset from the TCP, world frame, m.
    pub(super) rpc: Vector3<f64>,
    /// Platform joint frame `R_p Rz(β_i) Ry(φ)`.
    pub(super) plat: Matrix3<f64>,
    /// Relative rotation `platᵀ r0 bm`.
    pub(super) m: Matrix3<f64>,
    /// `Rz(α)ᵀ y = (sin α, cos α, 0)` and `Rz(ψ)ᵀ y = (sin ψ, cos ψ, 0)`.
    pub(super) u: Vector3<f64>,
    pub(super) v: Vector3<f64>,
    /// `(sin, cos)` of the motor angle.
    pub(super) q: (f64, f64),
    /// `(sin, cos)` of the tangent angle at the quadrature points.
    pub(super) sc: [(f64, f64); QUADRATURE_POINTS],
}

impl ArmFrames {
    /// Placeholder contents, overwritten by [`LoopSensor::linearize_frames`].
    pub(super) const ZERO: Self = Self {
        r0: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        t: Vector3::new(0.0, 0.0, 0.0),
        bm: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        rpc: Vector3::new(0.0, 0.0, 0.0),
        plat: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        m: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        u: Vector3::new(0.0, 0.0, 0.0),
        v: Vector3::new(0.0, 0.0, 0.0),
        q: (0.0, 0.0),
        sc: [(0.0, 0.0); QUADRATURE_POINTS],
    };
}

/// A link's tip, its amplitude derivatives and the quadrature's `(sin, cos)` of the tangent angle.
type TipEval<const K: usize> = (LinkTip, [[f64; 3]; K], [(f64, f64); QUADRATURE_POINTS]);

/// What stays fixed over one cycle's Newton iterations, from the measured slots: per arm the
/// motor angle's sine and cosine, the elbow and its motor derivative, and the frames of the
/// measured joints (`F_i Ry(q_a + q_na)` when `q_na` is read, `Rz(β_i) Ry(φ)` when `φ` is), and,
/// when the amplitudes are inputs (arrangement C), the tip with its derivatives. Computed once per
/// cycle ([`LoopSensor::cycle_frames`]); the entries of unknown slots are unused.
#[derive(Clone, Copy, Debug)]
pub(super) struct CycleFrames<const K: usize> {
    q: [(f64, f64); 3],
    elbow: [Vector3<f64>; 3],
    d_elbow: [Vector3<f64>; 3],
    root: [Matrix3<f64>; 3],
    joint: [Matrix3<f64>; 3],
    tip: [TipEval<K>; 3],
}

/// `m Ry(θ)` from `(sin θ, cos θ)`: two columns mixed, 12 products instead of 27.
#[inline(always)]
fn mul_ry(m: &Matrix3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
    Matrix3::from_columns(&[c0 * c - c2 * s, c1.into_owned(), c0 * s + c2 * c])
}

/// `m Rz(θ)` from `(sin θ, cos θ)`.
#[inline(always)]
fn mul_rz(m: &Matrix3<f64>, s: f64, c: f64) -> Matrix3<f64> {
    let (c0, c1, c2) = (m.column(0), m.column(1), m.column(2));
    Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, c2.into_owned()])
}

impl<const K: usize> LoopSensor<K> {
    /// The 18 scaled residuals at `z` and, when `jac` is given, each arm's Jacobian blocks (the
    /// cycle uses [`Self::linearize_frames`] with its frames computed once).
    #[cfg(test)]
    pub(super) fn linearize(
        &self,
        z: &Slots,
        jac: Option<&mut [ArmJacobian; 3]>,
    ) -> SVector<f64, NR> {
        self.linearize_frames(z, &self.cycle_frames(z), jac, None)
    }

    /// The cycle's fixed frames ([`CycleFrames`]) at `z`, whose measured slots hold this cycle's
    /// readings.
    pub(super) fn cycle_frames(&self, z: &Slots) -> CycleFrames<K> {
        let g = &self.geometry;
        let mut c = CycleFrames {
            q: [(0.0, 1.0); 3],
            elbow: [Vector3::zeros(); 3],
            d_elbow: [Vector3::zeros(); 3],
            root: [Matrix3::identity(); 3],
            joint: [Matrix3::identity(); 3],
            tip: [(
                LinkTip {
                    x: 0.0,
                    z: 0.0,
                    slope: 0.0,
                },
                [[0.0; 3]; K],
                [(0.0, 1.0); QUADRATURE_POINTS],
            ); 3],
        };
        for i in 0..3 {
            let b = leg_slot(i, 0);
            let rzb = &self.rz[i];
            let q = z[24 + i];
            let (sq, cq) = sin_cos_fast(q);
            c.q[i] = (sq, cq);
            c.elbow[i] = rzb
                * Vector3::new(
                    g.base_radius() + g.upper_arm() * cq,
                    0.0,
                    -g.upper_arm() * sq,
                );
            c.d_elbow[i] = rzb * Vector3::new(-g.upper_arm() * sq, 0.0, -g.upper_arm() * cq);
            if !self.active[b] {
                let (st, ct) = sin_cos_fast(q + z[b]);
                c.root[i] = mul_ry(rzb, st, ct);
            }
            if !self.active[b + 3] {
                let (sf, cf) = sin_cos_fast(z[b + 3]);
                c.joint[i] = mul_ry(rzb, sf, cf);
            }
            if !self.active[b + 4] {
                let t = &mut c.tip[i];
                t.0 = self
                    .shape
                    .tip_fast(&Self::amplitudes(z, i), Some(&mut t.1), Some(&mut t.2));
            }
        }
        c
    }

    /// [`Self::linearize`] with the cycle's fixed frames `cst` (from [`Self::cycle_frames`] at a
    /// state with the same measured slots), also keeping each arm's frames in `frames` when
    /// given.
    #[inline]
    pub(super) fn linearize_frames(
        &self,
        z: &Slots,
        cst: &CycleFrames<K>,
        mut jac: Option<&mut [ArmJacobian; 3]>,
        mut frames: Option<&mut [ArmFrames; 3]>,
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
            let (qna, alpha, psi, phi) = (z[b], z[b + 1], z[b + 2], z[b + 3]);
            let (mut dtip, mut sc) = ([[0.0; 3]; K], [(0.0, 0.0); QUADRATURE_POINTS]);
            let tip = if self.active[b + 4] {
                let mut a = [0.0; K];
                for k in 0..K {
                    a[k] = z[b + 4 + k];
                }
                self.shape.tip_fast(
                    &a,
                    if jac.is_some() { Some(&mut dtip) } else { None },
                    if frames.is_some() {
                        Some(&mut sc)
                    } else {
                        None
                    },
                )
            } else {
                (dtip, sc) = (cst.tip[i].1, cst.tip[i].2);
                cst.tip[i].0
            };
            let (sq, cq) = cst.q[i];
            let (sa, ca) = sin_cos_fast(alpha);
            let (sp, cp) = sin_cos_fast(psi);
            let (ss, cs) = sin_cos_small(-tip.slope);
            let rzb = &self.rz[i];
            let elbow = cst.elbow[i];
            let root = if self.active[b] {
                let (st, ct) = sin_cos_fast(z[24 + i] + qna);
                mul_ry(rzb, st, ct)
            } else {
                cst.root[i]
            };
            let r0 = mul_rz(&root, sa, ca);
            let t = Vector3::new(tip.x, 0.0, tip.z);
            let bm = Matrix3::new(cs * cp, -cs * sp, ss, sp, cp, 0.0, -ss * cp, ss * sp, cs);
            let rpc = rp * (rzb.column(0) * g.platform_radius());
            let joint = if self.active[b + 3] {
                let (sf, cf) = sin_cos_fast(phi);
                mul_ry(rzb, sf, cf)
            } else {
                cst.joint[i]
            };
            let plat = rp * joint;
            let m = plat.transpose() * (r0 * bm);
            let pos = elbow + r0 * t - p - rpc;
            let row = 6 * i;
            r[row] = pos.x * inv_l;
            r[row + 1] = pos.y * inv_l;
            r[row + 2] = pos.z * inv_l;
            r[row + 3] = 0.5 * (m[(2, 1)] - m[(1, 2)]);
            r[row + 4] = 0.5 * (m[(0, 2)] - m[(2, 0)]);
            r[row + 5] = 0.5 * (m[(1, 0)] - m[(0, 1)]);
            if let Some(f) = frames.as_deref_mut() {
                f[i] = ArmFrames {
                    r0,
                    t,
                    bm,
                    rpc,
                    plat,
                    m,
                    u: Vector3::new(sa, ca, 0.0),
                    v: Vector3::new(sp, cp, 0.0),
                    q: (sq, cq),
                    sc,
                };
            }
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
            let d_elbow = cst.d_elbow[i];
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
pub(super) mod tests {
    //! The closed-form blocks against the reference's hand-derived derivatives (themselves
    //! checked against central differences in `closure`), at states that are not solutions.
    use super::*;
    use crate::closed_loop::closure::tests::state;
    use crate::closed_loop::slots::NZ;
    use crate::closed_loop::{Arrangement, LinkShape};
    use crate::delta::DeltaGeometry;

    /// A test state, its residual and its arm blocks.
    pub(crate) type Linearized = (Slots, SVector<f64, NR>, [ArmJacobian; 3]);

    /// The two-mode B sensor on the paper geometry, the test states (platform tilted by each
    /// `ρ`, beyond and inside the rotation's series branch) and their residuals and blocks.
    pub(crate) fn b2_blocks() -> (LoopSensor<2>, [Linearized; 2]) {
        let g = DeltaGeometry::paper();
        let shape = LinkShape::<2>::pinned_pinned(g.lower_arm()).unwrap();
        let s = LoopSensor::new(g, shape, Arrangement::PlatformAndElbow).unwrap();
        let at = |rho: [f64; 3]| {
            let z = state(&g, rho);
            let mut jac = [ArmJacobian {
                own: [[0.0; 6]; 6],
                motor: [0.0; 6],
                platform: [[0.0; 6]; 6],
            }; 3];
            let r = s.linearize(&z, Some(&mut jac));
            (z, r, jac)
        };
        let states = [at([0.03, -0.02, 0.05]), at([2e-5, 1e-5, -3e-5])];
        (s, states)
    }

    #[test]
    fn closed_form_blocks_equal_the_reference_derivatives() {
        let (s, states) = b2_blocks();
        for (z, r, jac) in states {
            let rho = [z[3], z[4], z[5]];
            let (r_ref, d) = s.residual_and_derivatives(&z);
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
