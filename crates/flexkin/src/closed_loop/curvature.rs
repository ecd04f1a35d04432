//! The second-order term of the accelerations in closed form: `D²R[(ż, u̇)]`, the second
//! derivative of the scaled residual along the straight path `z + s ż` in the slots (every slot
//! at its constant rate), at `s = 0`. The implicit-function theorem's
//! `J z̈ = −(∂R/∂u · ü + D²R[(ż, u̇)])` (module docs of [`super`]) needs it every cycle; the
//! dense reference ([`super::reference`]) takes it as a central second difference of two
//! residuals, this is the same quantity from the frames the last residual evaluation kept
//! ([`super::linearize::ArmFrames`]), a tenth of the cost and without the difference's
//! `ε / h²` round-off.
//!
//! Each chain of elementary rotations along constant joint rates has a body angular velocity
//! `Ω` and its rate `Ω̇`, composed as `Ω_{AB} = Bᵀ Ω_A + Ω_B`,
//! `Ω̇_{AB} = Bᵀ Ω̇_A − Ω_B × Bᵀ Ω_A + Ω̇_B`; then `(A)'' = A ([Ω]×² + [Ω̇]×)`. Per arm:
//! - position `elbow(q) + r0 t − p − R_p c`: `elbow'' = −q̇² (elbow − base)` in the arm plane,
//!   `(r0 t)'' = r0 (Ω₀ × (Ω₀ × t) + Ω̇₀ × t + 2 Ω₀ × t' + t'')` with the tip's derivatives along
//!   the amplitude rates ([`super::LinkShape::tip_along`]), `(R_p c)'' = ẇ × rpc + w × (w × rpc)`
//!   with the platform's spatial `w = J_l(ρ) ρ̇` and `ẇ` ([`crate::math::left_jacobian_rate`]);
//! - orientation `vee(skew(m))`, `m = Pᵀ W` (`P` the platform joint's frame, `W = r0 bm` the
//!   link tip's): with `A = [Ω_P]×`, `B = [Ω_W]×`,
//!   `m'' = A N − N B − [Ω̇_P]× m + m [Ω̇_W]×` with `N = A m − m B`, and
//!   `vee(skew(M [x]×)) = G(M) x`, `vee(skew([x]× M)) = G(M)ᵀ x`, `G(M) = ½ (tr(M) I − Mᵀ)`
//!   (as in [`super::linearize`]): no 3 × 3 product.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, SVector, Vector3};

use super::linearize::ArmFrames;
use super::slots::{NR, Slots, leg_slot};
use super::state::LoopSensor;
use crate::math::left_jacobian_rate;

impl<const K: usize> LoopSensor<K> {
    /// `D²R[(ż, u̇)]` (module docs) at the state whose frames are `f`, for the slot rates
    /// `zdot` (unscaled: rad/s, m/s); scaled like the residual (position rows / `l_T`).
    pub(super) fn curvature(
        &self,
        z: &Slots,
        zdot: &Slots,
        f: &[ArmFrames; 3],
    ) -> SVector<f64, NR> {
        let g = &self.geometry;
        let inv_l = 1.0 / g.lower_arm();
        let rho = Vector3::new(z[3], z[4], z[5]);
        let rho_dot = Vector3::new(zdot[3], zdot[4], zdot[5]);
        let (w, w_dot) = left_jacobian_rate(&rho, &rho_dot);
        let (ey, ez) = (Vector3::y(), Vector3::z());
        let mut out = SVector::<f64, NR>::zeros();
        for i in 0..3 {
            let fr = &f[i];
            let b = leg_slot(i, 0);
            let qd = zdot[24 + i];
            let (qna_d, alpha_d, psi_d, phi_d) = (zdot[b], zdot[b + 1], zdot[b + 2], zdot[b + 3]);
            let mut a_dot = [0.0; K];
            for k in 0..K {
                a_dot[k] = zdot[b + 4 + k];
            }
            let (t1, t2, slope_d) = self.shape.tip_along(&fr.sc, &a_dot);
            let td = Vector3::new(t1[0], 0.0, t1[1]);
            let tdd = Vector3::new(t2[0], 0.0, t2[1]);
            // Root-tangent frame r0 = F Ry(q + q_na) Rz(α).
            let th1 = qd + qna_d;
            let om0 = fr.u * th1 + ez * alpha_d;
            let om0_d = fr.u.cross(&ez) * (th1 * alpha_d);
            // Tip frame bm = Ry(−θ_tip) Rz(ψ), then W = r0 bm.
            let om_b = -fr.v * slope_d + ez * psi_d;
            let om_b_d = ez.cross(&fr.v) * (psi_d * slope_d);
            let bt_om0 = fr.bm.transpose() * om0;
            let om_w = bt_om0 + om_b;
            let om_w_d = fr.bm.transpose() * om0_d - om_b.cross(&bt_om0) + om_b_d;
            // Platform joint frame P = R_p Rz(β) Ry(φ).
            let pt_w = fr.plat.transpose() * w;
            let om_p = pt_w + ey * phi_d;
            let om_p_d = fr.plat.transpose() * w_dot - (ey * phi_d).cross(&pt_w);
            // Position.
            let (sq, cq) = fr.q;
            let elbow_dd =
                self.rz[i] * Vector3::new(-g.upper_arm() * cq, 0.0, g.upper_arm() * sq) * (qd * qd);
            let t = fr.t;
            let chain = om0.cross(&om0.cross(&t)) + om0_d.cross(&t) + om0.cross(&td) * 2.0 + tdd;
            let pos =
                elbow_dd + fr.r0 * chain - (w_dot.cross(&fr.rpc) + w.cross(&w.cross(&fr.rpc)));
            // Orientation.
            let m = &fr.m;
            // N = [Ω_P]× m − m [Ω_W]× column by column (m [b]× e_j = m (b × e_j)), then
            // vee(skew([a]× N − N [b]×)) = ½ (tr N · a − N a) − ½ (tr N · b − Nᵀ b).
            let (a, bw) = (om_p, om_w);
            let (m0, m1, m2) = (m.column(0), m.column(1), m.column(2));
            let n = Matrix3::from_columns(&[
                a.cross(&m0.into_owned()) - (m1 * bw.z - m2 * bw.y),
                a.cross(&m1.into_owned()) - (m2 * bw.x - m0 * bw.z),
                a.cross(&m2.into_owned()) - (m0 * bw.y - m1 * bw.x),
            ]);
            let tn = n[(0, 0)] + n[(1, 1)] + n[(2, 2)];
            let quad = (a * tn - n * a - bw * tn + n.transpose() * bw) * 0.5;
            let tr = m[(0, 0)] + m[(1, 1)] + m[(2, 2)];
            let gm: Matrix3<f64> = (Matrix3::identity() * tr - m.transpose()) * 0.5;
            let o = quad + gm * om_w_d - gm.transpose() * om_p_d;
            let row = 6 * i;
            for k in 0..3 {
                out[row + k] = pos[k] * inv_l;
                out[row + 3 + k] = o[k];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    //! The closed form against Richardson-extrapolated central second differences of the
    //! residual itself (an independent evaluation: `closure`'s residual, the library's
    //! trigonometry), at states that are not solutions, with every slot moving — the platform
    //! tilted beyond and inside the rotation series' branches, two bent modes.
    use super::*;
    use crate::closed_loop::closure::tests::state;
    use crate::closed_loop::slots::NZ;
    use crate::closed_loop::{Arrangement, LinkShape};
    use crate::delta::DeltaGeometry;

    fn second_difference<const K: usize>(
        s: &LoopSensor<K>,
        z: &Slots,
        v: &Slots,
        h: f64,
    ) -> SVector<f64, NR> {
        let (mut zp, mut zm) = (*z, *z);
        for k in 0..NZ {
            zp[k] += h * v[k];
            zm[k] -= h * v[k];
        }
        (s.residual(&zp) + s.residual(&zm) - s.residual(z) * 2.0) / (h * h)
    }

    #[test]
    fn closed_form_second_order_equals_extrapolated_differences() {
        let g = DeltaGeometry::paper();
        let shape = LinkShape::<2>::pinned_pinned(g.lower_arm()).unwrap();
        let s = LoopSensor::new(g, shape, Arrangement::PlatformAndElbow).unwrap();
        for (rho, rho_dot) in [
            ([0.03, -0.02, 0.05], [0.7, -1.1, 0.4]),
            ([2e-5, 1e-5, -3e-5], [0.2, 0.5, -0.3]),
            // Inside the series branch of `left_jacobian_rate` (θ² = 6e-4), its terms visible.
            ([0.02, 0.01, -0.01], [1.5, -0.8, 1.2]),
            ([0.4, 0.3, -0.2], [-0.6, 0.2, 0.9]),
        ] {
            let z = state(&g, rho);
            let mut v = [0.0; NZ];
            for k in 0..NZ {
                // Rates of a fast cycle: ~1–10 rad/s, m/s; amplitudes ~0.1–0.5 m/s.
                v[k] = 3.0 * ((k as f64 * 1.7).sin() + 0.3);
            }
            v[3..6].copy_from_slice(&rho_dot);
            for i in 0..3 {
                v[leg_slot(i, 4)] = 0.3 * (i as f64 - 0.8);
                v[leg_slot(i, 5)] = -0.1 * (i as f64 + 0.5);
            }
            let mut f = [ArmFrames::ZERO; 3];
            let r = s.linearize_frames(&z, &s.cycle_frames(&z), None, Some(&mut f));
            assert!((r - s.linearize(&z, None)).amax() == 0.0);
            let exact = s.curvature(&z, &v, &f);
            // Richardson on h and h/2: truncation O(h⁴); h = 1e-3 keeps round-off ≈ ε/h² ≈ 2e-10.
            let h = 2e-3;
            let d1 = second_difference(&s, &z, &v, h);
            let d2 = second_difference(&s, &z, &v, h / 2.0);
            let fd = (d2 * 4.0 - d1) / 3.0;
            let scale = fd.amax();
            let err = (exact - fd).amax();
            println!("ρ = {rho:?}: |D²R| = {scale:e}, mismatch {err:e}");
            assert!(scale > 1.0, "the test path must curve: {scale:e}");
            assert!(
                err < 1e-7 * scale,
                "ρ = {rho:?}: mismatch {err:e} of {scale:e}"
            );
            // Each arm's rows: a wrong sign in any one term shows.
            for row in 0..NR {
                assert!(
                    (exact[row] - fd[row]).abs() < 1e-7 * scale.max(1.0),
                    "row {row}"
                );
            }
        }
    }
}
