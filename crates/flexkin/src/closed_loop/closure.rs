//! The loop-closure equations of the reference evaluation (module docs of [`super`]): the
//! residual of each arm and its exact derivatives with respect to every slot.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, SVector, Vector3};

use super::shape::LinkTip;
use super::slots::{Derivatives, Jac, NR, NZ, Slots, leg_slot};
use super::state::LoopSensor;
use crate::math::{hat, left_jacobian, rotation, ry, rz, sin_cos, vee_skew};

/// One link's loop closure at a state ([`LoopSensor::leg_pose`]).
pub(super) struct LegPose {
    /// Root-tangent frame `F_i Ry(q_na) Rz(α)`.
    r0: Matrix3<f64>,
    /// Tip in that frame `(X, 0, Z)`, m.
    t: Vector3<f64>,
    /// Tip frame relative to `r0`: `Ry(−θ_tip) Rz(ψ)`.
    bm: Matrix3<f64>,
    /// Platform joint's offset from the TCP, world frame, m.
    rpc: Vector3<f64>,
    /// Platform joint frame `R_p Rz(β_i) Ry(φ)`.
    plat: Matrix3<f64>,
    /// Relative rotation platform joint → link tip (identity when closed).
    m: Matrix3<f64>,
    /// Position gap link tip − platform joint, m.
    pos: Vector3<f64>,
}

impl LegPose {
    /// The six scaled residuals: position gap / `l_T`, `vee(skew(m))` (rad).
    #[inline]
    pub(super) fn residual(&self, l: f64) -> [f64; 6] {
        let o = vee_skew(&self.m);
        [
            self.pos.x / l,
            self.pos.y / l,
            self.pos.z / l,
            o.x,
            o.y,
            o.z,
        ]
    }
}

impl<const K: usize> LoopSensor<K> {
    /// The closure of link `i` for the tip `tip` of its amplitudes (the module's equations):
    /// the intermediate frames the derivatives need, the position gap (m) and the relative
    /// rotation between the link's tip and its platform joint.
    #[inline]
    pub(super) fn leg_pose(
        &self,
        z: &Slots,
        rp: &Matrix3<f64>,
        i: usize,
        tip: &LinkTip,
    ) -> LegPose {
        let g = &self.geometry;
        let q = z[24 + i];
        let b = leg_slot(i, 0);
        let (qna, alpha, psi, phi) = (z[b], z[b + 1], z[b + 2], z[b + 3]);
        let (sq, cq) = sin_cos(q);
        let rzb = &self.rz[i];
        let elbow = rzb
            * Vector3::new(
                g.base_radius() + g.upper_arm() * cq,
                0.0,
                -g.upper_arm() * sq,
            );
        let r0 = rzb * ry(q + qna) * rz(alpha);
        let t = Vector3::new(tip.x, 0.0, tip.z);
        let bm = ry(-tip.slope) * rz(psi);
        let rpc = rp * (rzb * Vector3::new(g.platform_radius(), 0.0, 0.0));
        let plat = rp * rzb * ry(phi);
        let m = plat.transpose() * (r0 * bm);
        let pos = elbow + r0 * t - Vector3::new(z[0], z[1], z[2]) - rpc;
        LegPose {
            r0,
            t,
            bm,
            rpc,
            plat,
            m,
            pos,
        }
    }

    /// Scaled residual of link `i` (position / `l_T`, orientation in rad).
    #[inline]
    pub(super) fn leg_residual(&self, z: &Slots, rp: &Matrix3<f64>, i: usize) -> [f64; 6] {
        let pose = self.leg_pose(z, rp, i, &self.shape.tip(&Self::amplitudes(z, i)));
        pose.residual(self.geometry.lower_arm())
    }

    /// The residual and its exact derivatives [`Derivatives`] at `z` (module docs: the
    /// position and orientation closure of each arm, differentiated by hand — `ρ` through the
    /// left Jacobian of the exponential map, the amplitudes through the tip quadrature). Each
    /// link's rows depend on its own slots, its motor angle and the platform's six.
    pub(super) fn residual_and_derivatives(&self, z: &Slots) -> (SVector<f64, NR>, Derivatives) {
        let g = &self.geometry;
        let l = g.lower_arm();
        let rho = Vector3::new(z[3], z[4], z[5]);
        let rp = rotation(&rho);
        let jl = left_jacobian(&rho);
        let (ey, ez) = (Vector3::y(), Vector3::z());
        let mut r = SVector::<f64, NR>::zeros();
        let mut d = Derivatives::zeros();
        for i in 0..3 {
            let b = leg_slot(i, 0);
            let (tip, dtip) = self.shape.tip_and_derivatives(&Self::amplitudes(z, i));
            let pose = self.leg_pose(z, &rp, i, &tip);
            let (r0, t, bm, rpc, plat, m) = (pose.r0, pose.t, pose.bm, pose.rpc, pose.plat, pose.m);
            let (sq, cq) = sin_cos(z[24 + i]);
            let d_elbow = self.rz[i] * Vector3::new(-g.upper_arm() * sq, 0.0, -g.upper_arm() * cq);
            let (alpha, psi) = (z[b + 1], z[b + 2]);
            let row = 6 * i;
            let mut put = |slot: usize, dpos: Vector3<f64>, dm: Vector3<f64>| {
                let sc = self.scale[slot];
                for k in 0..3 {
                    d[(row + k, slot)] = dpos[k] / l * sc;
                    d[(row + 3 + k, slot)] = dm[k] * sc;
                }
            };
            // Platform position and rotation.
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = -1.0;
                put(k, e, Vector3::zeros());
                let w = jl.column(k).into_owned();
                let wp = plat.transpose() * w;
                put(3 + k, -w.cross(&rpc), vee_skew(&(-hat(&wp) * m)));
            }
            // Elbow angle q_na (and the motor angle, which also moves the elbow): r0 turns
            // about u = Rz(α)ᵀ y.
            let (sa, ca) = sin_cos(alpha);
            let u = Vector3::new(sa, ca, 0.0);
            let dpos_u = r0 * u.cross(&t);
            let dm_u = vee_skew(&(m * hat(&(bm.transpose() * u))));
            put(b, dpos_u, dm_u);
            put(24 + i, dpos_u + d_elbow, dm_u);
            // α: r0 turns about its z.
            put(
                b + 1,
                r0 * ez.cross(&t),
                vee_skew(&(m * hat(&(bm.transpose() * ez)))),
            );
            // ψ: the leg turns about its tip z.
            put(b + 2, Vector3::zeros(), vee_skew(&(m * hat(&ez))));
            // φ: the platform joint turns about the arm's y.
            put(b + 3, Vector3::zeros(), vee_skew(&(-hat(&ey) * m)));
            // Amplitudes: tip position through the quadrature, tip slope about v = Rz(ψ)ᵀ y.
            let (sp, cp) = sin_cos(psi);
            let v = Vector3::new(sp, cp, 0.0);
            let dm_v = vee_skew(&(m * hat(&v)));
            for k in 0..K {
                let dt = Vector3::new(dtip[k][0], 0.0, dtip[k][1]);
                put(b + 4 + k, r0 * dt, dm_v * (-dtip[k][2]));
            }
            let leg_r = pose.residual(l);
            for k in 0..6 {
                r[row + k] = leg_r[k];
            }
        }
        (r, d)
    }

    /// The active (unknown) columns of `d`, compressed: column `c` for slot `self.act[c]`.
    pub(super) fn active_columns(&self, d: &Derivatives) -> Jac {
        let mut j = Jac::zeros();
        for c in 0..self.n_active {
            j.set_column(c, &d.column(self.act[c]));
        }
        j
    }

    /// `Σ_s ∂R/∂z_s · v_s` over the measured and fixed slots (unscaled `v`).
    pub(super) fn along_inputs(&self, d: &Derivatives, v: &Slots) -> SVector<f64, NR> {
        let mut out = SVector::<f64, NR>::zeros();
        for s in 0..NZ {
            if !self.active[s] && v[s] != 0.0 {
                out += d.column(s) * (v[s] / self.scale[s]);
            }
        }
        out
    }

    pub(super) fn residual(&self, z: &Slots) -> SVector<f64, NR> {
        let rp = rotation(&Vector3::new(z[3], z[4], z[5]));
        let mut r = SVector::<f64, NR>::zeros();
        for i in 0..3 {
            let leg = self.leg_residual(z, &rp, i);
            for k in 0..6 {
                r[6 * i + k] = leg[k];
            }
        }
        r
    }

    /// Forward-difference Jacobian of the residual with respect to the active slots (scaled
    /// variables, column `c` for slot `self.act[c]`) — the independent check of
    /// [`Self::residual_and_derivatives`] in the tests.
    #[cfg(test)]
    pub(super) fn jacobian(&self, z: &Slots, r0: &SVector<f64, NR>) -> Jac {
        const H: f64 = 1e-7;
        let mut j = Jac::zeros();
        let mut zp = *z;
        let rp = rotation(&Vector3::new(z[3], z[4], z[5]));
        for c in 0..self.n_active {
            let s = self.act[c];
            zp[s] = z[s] + H * self.scale[s];
            if s < 6 {
                let r = self.residual(&zp);
                for row in 0..NR {
                    j[(row, c)] = (r[row] - r0[row]) / H;
                }
            } else {
                let i = (s - 6) / 6;
                let leg = self.leg_residual(&zp, &rp, i);
                for k in 0..6 {
                    j[(6 * i + k, c)] = (leg[k] - r0[6 * i + k]) / H;
                }
            }
            zp[s] = z[s];
        }
        j
    }
}

#[cfg(test)]
pub(super) mod tests {
    //! The hand-derived derivatives of the loop closure against central differences of the
    //! residual itself, at states that are not solutions (the derivatives hold everywhere):
    //! a tilted platform both beyond and inside the rotation's series branch, two bent modes,
    //! passive angles off their rigid values.
    use super::*;
    use crate::closed_loop::{Arrangement, LinkShape};
    use crate::delta::DeltaGeometry;

    pub(crate) fn state(g: &DeltaGeometry, rho: [f64; 3]) -> Slots {
        let q = [0.3, -0.15, 0.42];
        let p = g.forward(q).unwrap();
        let pa = g.passive_angles(q, [0.0; 3], &p).unwrap();
        let mut z = [0.0; NZ];
        z[0] = p.x + 1e-3;
        z[1] = p.y - 2e-3;
        z[2] = p.z + 5e-4;
        z[3..6].copy_from_slice(&rho);
        for i in 0..3 {
            let b = leg_slot(i, 0);
            z[b] = pa[i].q_na + 0.01 * (i as f64 + 1.0);
            z[b + 1] = pa[i].alpha - 0.02;
            z[b + 2] = -pa[i].alpha + 0.03;
            z[b + 3] = q[i] + pa[i].q_na - 0.015;
            z[b + 4] = 2e-3 * (1.0 - i as f64);
            z[b + 5] = -5e-4 + 3e-4 * i as f64;
            z[24 + i] = q[i];
        }
        z
    }

    #[test]
    fn exact_derivatives_equal_central_differences() {
        let g = DeltaGeometry::paper();
        let shape = LinkShape::<2>::pinned_pinned(g.lower_arm()).unwrap();
        let s = LoopSensor::new(g, shape, Arrangement::PlatformAndElbow).unwrap();
        for rho in [[0.03, -0.02, 0.05], [2e-5, 1e-5, -3e-5]] {
            let z = state(&g, rho);
            let (r, d) = s.residual_and_derivatives(&z);
            assert!((r - s.residual(&z)).amax() < 1e-15);
            let h = 1e-6;
            let mut worst = 0.0f64;
            for slot in 0..NZ {
                let (mut zp, mut zm) = (z, z);
                zp[slot] += h * s.scale[slot];
                zm[slot] -= h * s.scale[slot];
                let fd = (s.residual(&zp) - s.residual(&zm)) / (2.0 * h);
                let col = d.column(slot);
                worst = worst.max((fd - col).amax());
                assert!(col.amax() > 1e-3, "slot {slot} moves no residual");
            }
            println!("ρ = {rho:?}: worst mismatch {worst:e}");
            assert!(worst < 1e-8, "ρ = {rho:?}: worst mismatch {worst:e}");
            // The forward-difference Jacobian of the active columns agrees to its own accuracy.
            let fdj = s.jacobian(&z, &r);
            let exact = s.active_columns(&d);
            assert!((fdj - exact).amax() < 1e-5, "{:e}", (fdj - exact).amax());
        }
    }
}
