//! Kane's equations of the reduced Delta in its modal coordinates `η` (m per link, in m of
//! linearised tip deflection), with every other coordinate eliminated by the loop closure.
//!
//! Velocities: the closure's velocity constraint `A u̇ = B η̇ + b q̇_a` (`super::closure`) gives the
//! passive rates and the platform twist `u̇ = G η̇ + g`, `G = A⁻¹ B`; differentiated once more,
//! `A ü = B η̈ + h` with `h` the velocity-product terms of both sides of each tip cross, so
//! `ü = G η̈ + ü₀`. All of it analytic (joint axes, lever arms, `ω × (ω × r)`), no differences.
//!
//! Inertia: per arm, in the arm coordinates `ζ = (q_na, α, ψ, η_i)` and in the link's root frame
//! (where the chain is planar: every chain joint turns about the root y), the mass matrix `M_ζ`
//! from the link's composite inertia about the elbow and the chain's planar partial velocities,
//! and the generalized inertia-and-gravity force `F_ζ` at `ζ̈ = 0` (motors' prescribed
//! acceleration and every velocity product); the platform likewise in `(ṗ, ω_p)`. With
//! `ζ̇ = T η̇ + …` (`T` from `G`), Kane's equations are
//!
//! `Σ Tᵀ (M_ζ (T η̈ + ζ̈₀) + F_ζ) + K η + C η̇ = 0`,
//!
//! `K = k ΦᵀΦ`, `C = c ΦᵀΦ` the chain's springs and dampers in modal coordinates; the upper arms
//! are prescribed and do no virtual work. Integrated by classical Runge–Kutta (RK4).
//!
//! Left out against the rapier reference: the link's modes above the retained ones; rapier's
//! numerical damping (`ζ ≈ ω h/2`); its loop-closure compliance (closed exactly here).

// Index loops mirror the equations' indices (segment j, mode k, coordinate a).
#![allow(clippy::needless_range_loop)]

use rapier3d_f64::na::{Const, DMatrix, Dyn, OMatrix};

use super::closure::{ArmAxes, Closure, Factor, LinkTip, LoopState, Vec18, log};
use super::modes::{ChainModes, chain_modes};
use crate::chain::{ChainLayout, node_quantities, spring_energy};
use crate::config::{DeltaConfig, MotorProfile};
use crate::delta::{delta_columns, wrap};
use crate::energy::GRAVITY;
use crate::error::SimError;
use crate::glam::DVec3;
use crate::record::{Column, quantise, row_writer};
use crate::runner::{Progress, RateStamp, Stepper, run_stepper};

/// Angular acceleration of a motor profile at `t`, rad/s².
fn motor_acc(p: &MotorProfile, t: f64) -> f64 {
    match *p {
        MotorProfile::Sine {
            amplitude,
            frequency_hz,
            phase,
            ..
        } => {
            let w = std::f64::consts::TAU * frequency_hz;
            -amplitude * w * w * (w * t + phase).sin()
        }
        MotorProfile::Constant { .. } => 0.0,
    }
}

/// `Ry(θ) v` with `(c, s) = (cos θ, sin θ)`.
fn ry(c: f64, s: f64, v: DVec3) -> DVec3 {
    DVec3::new(c * v.x + s * v.z, v.y, -s * v.x + c * v.z)
}

/// `Ry(θ)ᵀ v`.
fn ry_t(c: f64, s: f64, v: DVec3) -> DVec3 {
    DVec3::new(c * v.x - s * v.z, v.y, s * v.x + c * v.z)
}

/// Shape of one link: segment angles, their rates and the segment vectors in the root frame.
#[derive(Clone, Debug, Default)]
struct Shape {
    /// `Θ_j`, j = 0..=N, rad.
    th: Vec<f64>,
    /// `Θ̇_j`, rad/s.
    thd: Vec<f64>,
    /// `(cos Θ_j, sin Θ_j)`.
    cs: Vec<(f64, f64)>,
    /// Segment vectors `l_j Ry(Θ_j) x̂`, root frame, m.
    r: Vec<DVec3>,
    /// `Σ_j P_jk r_j` per mode k: the tip's motion per unit modal rate (before `ŷ ×`), m.
    wtip: Vec<DVec3>,
    tip: LinkTip,
}

/// The closure and its velocity map at one `(t, η, η̇)`.
struct Kin {
    qa: [f64; 3],
    qad: [f64; 3],
    qadd: [f64; 3],
    state: LoopState,
    axes: [ArmAxes; 3],
    /// `G = A⁻¹ B`, one 18-column per modal coordinate.
    g_eta: Vec<Vec18>,
    /// `u̇ = G η̇ + g`.
    ud: Vec18,
}

/// Where the next closure starts: the last solution, its time, rate and factor; and the unit
/// vector of the inverse power iteration that watches the closure's conditioning.
struct Warm {
    t: f64,
    state: LoopState,
    ud: Vec18,
    factor: Option<Factor>,
    null: Vec18,
    /// The modal state and velocity map `G` of the last solution (empty before the first).
    eta: Vec<f64>,
    etad: Vec<f64>,
    g_eta: Vec<Vec18>,
}

/// The smallest closure conditioning `σ_min(A) / |A|_F` the reduced model integrates through
/// (checked by its upper bound `1 / (|A|_F |A⁻¹ x|)`, [`Factor::inverse_power_step`]). Runs that
/// complete stay well above it: the bound ≥ 0.030 and the exact `σ_min / σ_max` ≥ 0.027 over the
/// paper preset's 5 s and 1.5 s of the sweep's A = 0.3 rad at 4–6 Hz and A = 0.5 rad at 1–2 Hz.
/// At a constraint singularity it falls to 0 within milliseconds (sweep A = 0.5 rad, 6 Hz: the
/// bound 0.053 at 0.1705 s, 0.01 at 0.1768 s; exact `σ_min / σ_max` 0.006 at 0.175 s, 5e-4 at
/// 0.1775 s): the passive rates `G = A⁻¹ B` grow like its inverse and the closure's Newton
/// iteration stalls (no solution beyond the fold) or lands on the fold's other branch.
const MIN_CONDITIONING: f64 = 0.01;

/// The reduced model of one Delta config.
pub(crate) struct ReducedDelta {
    cfg: DeltaConfig,
    layout: ChainLayout,
    modes: ChainModes,
    closure: Closure,
    m: usize,
    /// Per segment j = 0..=N: length, mass, principal inertia (segment frame).
    seg_len: Vec<f64>,
    seg_mass: Vec<f64>,
    seg_inertia: Vec<DVec3>,
    /// `P = L Φ`, (N+1) × m row-major: `Θ_j = Σ_k P_jk η_k` (row 0 zero).
    p_cum: Vec<f64>,
    /// Spring and damper matrices in the modal coordinates of one link (m × m).
    k_link: DMatrix<f64>,
    c_link: DMatrix<f64>,
    shapes: [Shape; 3],
    warm: Warm,
    /// Scratch: the generalized mass matrix (n × n) and force.
    mass: Vec<f64>,
    force: Vec<f64>,
    scratch: Scratch,
}

/// Scratch of [`ReducedDelta::acceleration`]: the arms' `M_ζ` (3 × (m+3)², row-major), `F_ζ`
/// (3 × (m+3)) and `M_ζ T` ((m+3) × 3m).
#[derive(Default)]
struct Scratch {
    mz: Vec<f64>,
    fz: Vec<f64>,
    x: Vec<f64>,
}

impl ReducedDelta {
    /// Builds the model (modes, masses, the rigid pose of `q_a(0)` as the closure's first guess).
    pub fn new(cfg: &DeltaConfig) -> Result<Self, SimError> {
        let layout = ChainLayout::new(&cfg.link, cfg.segments, cfg.damping_ratio);
        let modes = chain_modes(&layout, cfg.reduced_modes)?;
        let m = modes.phi.ncols();
        let kin = crate::geometry::DeltaKinematics::new(&cfg.geometry, cfg.link.length);
        let closure = Closure::new(kin);
        let q0 = [0, 1, 2].map(|i| cfg.motors[i].angle(0.0));
        let guess = closure.rigid(q0)?;
        let nseg = layout.n + 1;
        let mut p_cum = vec![0.0; nseg * m];
        for j in 1..nseg {
            for k in 0..m {
                p_cum[j * m + k] = p_cum[(j - 1) * m + k] + modes.phi[(j - 1, k)];
            }
        }
        let ptp = modes.phi.transpose() * &modes.phi;
        let shape = Shape {
            th: vec![0.0; nseg],
            thd: vec![0.0; nseg],
            cs: vec![(1.0, 0.0); nseg],
            r: vec![DVec3::ZERO; nseg],
            wtip: vec![DVec3::ZERO; m],
            tip: LinkTip::default(),
        };
        let n = 3 * m;
        Ok(ReducedDelta {
            cfg: cfg.clone(),
            k_link: &ptp * layout.k,
            c_link: &ptp * layout.c,
            seg_len: (0..nseg).map(|j| layout.seg_len(j)).collect(),
            seg_mass: (0..nseg).map(|j| layout.seg_mass_props(j).mass()).collect(),
            seg_inertia: (0..nseg)
                .map(|j| layout.seg_mass_props(j).principal_inertia())
                .collect(),
            layout,
            modes,
            closure,
            m,
            p_cum,
            shapes: [shape.clone(), shape.clone(), shape],
            warm: Warm {
                t: 0.0,
                state: guess,
                ud: Vec18::zeros(),
                factor: None,
                null: Vec18::repeat(1.0 / 18f64.sqrt()),
                eta: Vec::new(),
                etad: Vec::new(),
                g_eta: Vec::new(),
            },
            mass: vec![0.0; n * n],
            force: vec![0.0; n],
            scratch: Scratch {
                mz: vec![0.0; 3 * (m + 3) * (m + 3)],
                fz: vec![0.0; 3 * (m + 3)],
                x: vec![0.0; (m + 3) * n],
            },
        })
    }

    fn gravity(&self) -> DVec3 {
        if self.cfg.gravity {
            DVec3::new(0.0, 0.0, -GRAVITY)
        } else {
            DVec3::ZERO
        }
    }

    /// Fills the three shapes from `η`, `η̇`.
    fn set_shapes(&mut self, eta: &[f64], etad: &[f64]) {
        let m = self.m;
        for (i, sh) in self.shapes.iter_mut().enumerate() {
            let (e, ed) = (&eta[i * m..(i + 1) * m], &etad[i * m..(i + 1) * m]);
            for w in sh.wtip.iter_mut() {
                *w = DVec3::ZERO;
            }
            let mut t = DVec3::ZERO;
            for j in 0..self.seg_len.len() {
                let p = &self.p_cum[j * m..(j + 1) * m];
                let (mut th, mut thd) = (0.0, 0.0);
                for k in 0..m {
                    th += p[k] * e[k];
                    thd += p[k] * ed[k];
                }
                let (s, c) = th.sin_cos();
                let r = self.seg_len[j] * DVec3::new(c, 0.0, -s);
                sh.th[j] = th;
                sh.thd[j] = thd;
                sh.cs[j] = (c, s);
                sh.r[j] = r;
                t += r;
                for k in 0..m {
                    sh.wtip[k] += p[k] * r;
                }
            }
            sh.tip = LinkTip {
                t,
                theta: sh.th[self.seg_len.len() - 1],
            };
        }
    }

    fn tips(&self) -> [LinkTip; 3] {
        [0, 1, 2].map(|i| self.shapes[i].tip)
    }

    /// The closure at `(t, η)` (shapes already set) and its velocity map at `η̇`; remembered as
    /// the next closure's warm start.
    fn kin(&mut self, t: f64, eta: &[f64], etad: &[f64]) -> Result<Kin, SimError> {
        let motors = &self.cfg.motors;
        let qa = [0, 1, 2].map(|i| motors[i].angle(t));
        let qad = [0, 1, 2].map(|i| motors[i].rate(t));
        let qadd = [0, 1, 2].map(|i| motor_acc(&motors[i], t));
        let tips = self.tips();
        // Predictor: the last solution moved to first order in both time and shape,
        // `Δu = G Δη + (u̇ − G η̇) Δt` (RK4's stages change η off the last rate's line: the
        // rate alone leaves an O(Δt) error there).
        let dt = t - self.warm.t;
        let mut du = self.warm.ud * dt;
        for (k, g) in self.warm.g_eta.iter().enumerate() {
            du += g * (eta[k] - self.warm.eta[k] - self.warm.etad[k] * dt);
        }
        let guess = Closure::step(&self.warm.state, &du);
        let (state, axes) = match self
            .closure
            .solve(&qa, &tips, &guess, self.warm.factor.as_ref())
        {
            Ok(s) => s,
            Err(e) => {
                let c = self.closure.conditioning(&qa, &tips, &guess);
                return Err(if c < MIN_CONDITIONING {
                    singular(t, c, &guess)
                } else {
                    e
                });
            }
        };
        let a = Closure::jacobian_of(&axes);
        let a_norm = a.norm();
        let factor = Factor::new(a)?;
        // σ_min ≥ 1 / |A⁻¹ x| for the unit x: an upper bound of the conditioning, so the check
        // never stops a run whose conditioning is above the limit; near a singularity the
        // iteration locks onto the null direction in a few calls.
        let estimate = 1.0 / (a_norm * factor.inverse_power_step(&mut self.warm.null));
        if estimate < MIN_CONDITIONING {
            return Err(singular(t, estimate, &state));
        }
        let m = self.m;
        // The right-hand sides B (one column per modal rate) and b (the motors' rates), solved
        // in one pass over the factor.
        let mut rhs = OMatrix::<f64, Const<18>, Dyn>::zeros(3 * m + 1);
        for (i, ax) in axes.iter().enumerate() {
            let sh = &self.shapes[i];
            let nl = sh.th.len() - 1;
            for k in 0..m {
                // η̇_k turns every chain segment about y_r by P_jk: the tip cross by P_Nk, the
                // tip point by y_r × R_r Σ_j P_jk r_j.
                let rot = -self.p_cum[nl * m + k] * ax.y_r;
                let pos = -ax.y_r.cross(ax.rr * sh.wtip[k]);
                for c in 0..3 {
                    rhs[(6 * i + c, i * m + k)] = rot[c];
                    rhs[(6 * i + 3 + c, i * m + k)] = pos[c];
                }
            }
            // The motor turns the whole arm about y_u through the base joint.
            let rot = -qad[i] * ax.y_u;
            let pos = -qad[i] * ax.y_u.cross(ax.eb + ax.te);
            for c in 0..3 {
                rhs[(6 * i + c, 3 * m)] = rot[c];
                rhs[(6 * i + 3 + c, 3 * m)] = pos[c];
            }
        }
        factor.solve_columns(&mut rhs);
        let g_eta: Vec<Vec18> = (0..3 * m)
            .map(|c| rhs.fixed_view::<18, 1>(0, c).into_owned())
            .collect();
        let mut ud: Vec18 = rhs.fixed_view::<18, 1>(0, 3 * m).into_owned();
        for (g, &v) in g_eta.iter().zip(etad) {
            ud += g * v;
        }
        self.warm.t = t;
        self.warm.state = state;
        self.warm.ud = ud;
        self.warm.factor = Some(factor);
        self.warm.eta.clear();
        self.warm.eta.extend_from_slice(eta);
        self.warm.etad.clear();
        self.warm.etad.extend_from_slice(etad);
        self.warm.g_eta.clear();
        self.warm.g_eta.extend_from_slice(&g_eta);
        Ok(Kin {
            qa,
            qad,
            qadd,
            state,
            axes,
            g_eta,
            ud,
        })
    }

    /// Arm `i` in its coordinates `ζ = (q_na, α, ψ, η_i)`: writes the mass matrix `M_ζ`
    /// ((m+3)², row-major) and the inertia-and-gravity force `F_ζ` at `ζ̈ = 0` (module docs), and
    /// returns the tip cross's acceleration-constraint terms `h` (rotation, position rows).
    fn arm_pass(&self, i: usize, kin: &Kin, mz: &mut [f64], fz: &mut [f64]) -> (DVec3, DVec3) {
        let m = self.m;
        let nz = m + 3;
        let sh = &self.shapes[i];
        let ax = &kin.axes[i];
        let g_ = &self.cfg.geometry;
        let (ic, mc) = (g_.joint_cross_inertia, g_.joint_cross_mass);
        let rt = ax.rr.inverse();
        let (qad, qadd) = (kin.qad[i], kin.qadd[i]);
        let ud = &kin.ud;
        let (qnad, alphad, psid, phid) = (ud[i], ud[3 + i], ud[6 + i], ud[9 + i]);
        let wp = DVec3::new(ud[15], ud[16], ud[17]);
        let (y, z) = (DVec3::Y, DVec3::Z);
        // Root frame from here on: the chain is planar in its x–z plane.
        let yu = rt * ax.y_u;
        let wc = (qad + qnad) * yu;
        let wr = wc + alphad * z;
        let wr_dot0 = qadd * yu + alphad * wc.cross(z);
        let yr_dot = wr.cross(y);
        let edd = qadd * ax.y_u.cross(ax.eb) + qad * qad * ax.y_u.cross(ax.y_u.cross(ax.eb));
        let mut a_s = rt * edd;
        let g = rt * self.gravity();
        mz.fill(0.0);
        fz.fill(0.0);
        // Composite inertia about the elbow: xx, yy, zz, xz (xy = yz = 0: planar chain).
        let (mut ixx, mut iyy, mut izz, mut ixz) = (0.0, 0.0, 0.0, 0.0);
        let mut point = |mass: f64, c: DVec3| {
            ixx += mass * (c.y * c.y + c.z * c.z);
            iyy += mass * (c.x * c.x + c.z * c.z);
            izz += mass * (c.x * c.x + c.y * c.y);
            ixz -= mass * c.x * c.z;
        };
        let mut rot_inertia = (0.0, 0.0, 0.0, 0.0);
        let mut mo = DVec3::ZERO;
        let mut s = DVec3::ZERO;
        let mut cum = [DVec3::ZERO; MAX_MODES];
        let mut wk = [DVec3::ZERO; MAX_MODES];
        let mut hk = [0.0; MAX_MODES];
        let nl = sh.th.len() - 1;
        let body = |mass: f64,
                    d_y: f64,
                    c: DVec3,
                    f: DVec3,
                    tau: DVec3,
                    p: &[f64],
                    wk: &[DVec3],
                    mz: &mut [f64],
                    fz: &mut [f64],
                    hk: &mut [f64]| {
            for k in 0..m {
                fz[3 + k] += wk[k].z * f.x - wk[k].x * f.z + p[k] * tau.y;
                hk[k] += mass * c.dot(wk[k]) + d_y * p[k];
                for l in 0..=k {
                    mz[(3 + k) * nz + 3 + l] += mass * wk[k].dot(wk[l]) + d_y * p[k] * p[l];
                }
            }
        };
        for j in 0..=nl {
            let p = &self.p_cum[j * m..(j + 1) * m];
            let (c, sn) = sh.cs[j];
            let r = sh.r[j];
            let half = 0.5 * r;
            let w = wr + sh.thd[j] * y;
            let wd0 = wr_dot0 + sh.thd[j] * yr_dot;
            let a_c = a_s + wd0.cross(half) + w.cross(w.cross(half));
            let mass = self.seg_mass[j];
            let d = self.seg_inertia[j];
            let f = mass * (a_c - g);
            let cc = s + half;
            let iw = |v: DVec3| ry(c, sn, d * ry_t(c, sn, v));
            let tau = iw(wd0) + w.cross(iw(w));
            mo += cc.cross(f) + tau;
            point(mass, cc);
            rot_inertia.0 += c * c * d.x + sn * sn * d.z;
            rot_inertia.1 += d.y;
            rot_inertia.2 += sn * sn * d.x + c * c * d.z;
            rot_inertia.3 += c * sn * (d.z - d.x);
            for k in 0..m {
                wk[k] = cum[k] + p[k] * half;
            }
            body(mass, d.y, cc, f, tau, p, &wk, mz, fz, &mut hk);
            a_s += wd0.cross(r) + w.cross(w.cross(r));
            s += r;
            for k in 0..m {
                cum[k] += p[k] * r;
            }
        }
        // The tip cross (isotropic, at the tip), turned further by ψ about z_t.
        let p = &self.p_cum[nl * m..(nl + 1) * m];
        let (cn, sn) = sh.cs[nl];
        let zt = DVec3::new(sn, 0.0, cn);
        let wn = wr + sh.thd[nl] * y;
        let wdn0 = wr_dot0 + sh.thd[nl] * yr_dot;
        let wd_tc0 = wdn0 + psid * wn.cross(zt);
        let f_tc = mc * (a_s - g);
        let tau_tc = ic * wd_tc0;
        mo += s.cross(f_tc) + tau_tc;
        point(mc, s);
        body(mc, ic, s, f_tc, tau_tc, p, &cum, mz, fz, &mut hk);
        let ixx = ixx + rot_inertia.0 + ic;
        let iyy = iyy + rot_inertia.1 + ic;
        let izz = izz + rot_inertia.2 + ic;
        let ixz = ixz + rot_inertia.3;
        let ie = |v: DVec3| DVec3::new(ixx * v.x + ixz * v.z, iyy * v.y, ixz * v.x + izz * v.z);
        // The elbow cross turns with q_a + q_na only.
        fz[0] = yu.dot(mo) + ic * qadd;
        fz[1] = mo.z;
        fz[2] = zt.dot(tau_tc);
        mz[0] = yu.dot(ie(yu)) + ic;
        mz[1] = yu.dot(ie(z));
        mz[nz + 1] = izz;
        mz[2] = ic * zt.dot(yu);
        mz[nz + 2] = ic * zt.z;
        mz[2 * nz + 2] = ic;
        for k in 0..m {
            mz[3 + k] = yu.y * hk[k];
        }
        // Symmetric fill: rows 0..3 were written above the diagonal, the η block below it.
        for a in 0..nz {
            for b in (a + 1)..nz {
                if a < 3 {
                    mz[b * nz + a] = mz[a * nz + b];
                } else {
                    mz[a * nz + b] = mz[b * nz + a];
                }
            }
        }
        let rot = -(ax.rr * wd_tc0) + phid * wp.cross(ax.y_p);
        let pos = -(ax.rr * a_s) + wp.cross(wp.cross(ax.rho));
        (rot, pos)
    }
}

/// Most modes per link the fixed-size scratch of [`ReducedDelta::arm_pass`] holds.
const MAX_MODES: usize = 16;

/// Solves `a x = b` in place for the symmetric positive definite `a` (n × n, row-major; its
/// lower triangle is overwritten by the Cholesky factor). `false` if `a` is not positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in (j + 1)..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / d;
        }
    }
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= a[i * n + k] * b[k];
        }
        b[i] = v / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in (i + 1)..n {
            v -= a[k * n + i] * b[k];
        }
        b[i] = v / a[i * n + i];
    }
    true
}

impl ReducedDelta {
    /// `η̈` at `(t, η, η̇)` into `out` (module docs).
    fn acceleration(
        &mut self,
        t: f64,
        eta: &[f64],
        etad: &[f64],
        out: &mut [f64],
    ) -> Result<Kin, SimError> {
        self.set_shapes(eta, etad);
        let kin = self.kin(t, eta, etad)?;
        let m = self.m;
        let n = 3 * m;
        let nz = m + 3;
        let mut sc = std::mem::take(&mut self.scratch);
        let mut h = Vec18::zeros();
        for i in 0..3 {
            let (rot, pos) = self.arm_pass(
                i,
                &kin,
                &mut sc.mz[i * nz * nz..(i + 1) * nz * nz],
                &mut sc.fz[i * nz..(i + 1) * nz],
            );
            for c in 0..3 {
                h[6 * i + c] = rot[c];
                h[6 * i + 3 + c] = pos[c];
            }
        }
        // `kin` left the factor of this solution as the next warm start.
        let u0 = self
            .warm
            .factor
            .as_ref()
            .ok_or_else(|| SimError::Unreachable("reduced Delta: no closure factor".into()))?
            .solve(&h);
        let gm = &kin.g_eta;
        let grav = self.gravity();
        let mass = &mut self.mass;
        let force = &mut self.force;
        mass.fill(0.0);
        force.fill(0.0);
        let x = &mut sc.x;
        for i in 0..3 {
            let (mz, fz) = (
                &sc.mz[i * nz * nz..(i + 1) * nz * nz],
                &sc.fz[i * nz..(i + 1) * nz],
            );
            // ζ̇ = T η̇ + …: rows q_na, α, ψ from G; the η_i rows pick arm i's block.
            let rows = [i, 3 + i, 6 + i];
            let t_at = |a: usize, d: usize| -> f64 {
                if a < 3 {
                    gm[d][rows[a]]
                } else if d == i * m + a - 3 {
                    1.0
                } else {
                    0.0
                }
            };
            // r = M_ζ ζ̈₀ + F_ζ, ζ̈₀ = (ü₀ of q_na, α, ψ; 0).
            let mut r = [0.0; MAX_MODES + 3];
            for a in 0..nz {
                let mut v = fz[a];
                for (b, &row) in rows.iter().enumerate() {
                    v += mz[a * nz + b] * u0[row];
                }
                r[a] = v;
            }
            // X = M_ζ T.
            for a in 0..nz {
                for d in 0..n {
                    let mut v = 0.0;
                    for b in 0..3 {
                        v += mz[a * nz + b] * gm[d][rows[b]];
                    }
                    if d >= i * m && d < (i + 1) * m {
                        v += mz[a * nz + 3 + d - i * m];
                    }
                    x[a * n + d] = v;
                }
            }
            for c in 0..n {
                let mut fv = 0.0;
                for a in 0..nz {
                    fv += t_at(a, c) * r[a];
                }
                force[c] -= fv;
                for d in 0..=c {
                    let mut v = 0.0;
                    for a in 0..3 {
                        v += gm[c][rows[a]] * x[a * n + d];
                    }
                    if c >= i * m && c < (i + 1) * m {
                        v += x[(3 + c - i * m) * n + d];
                    }
                    mass[c * n + d] += v;
                }
            }
        }
        // The platform in (ṗ, ω_p): rows 12..18 of u̇.
        let g = &self.cfg.geometry;
        let mp = g.platform_mass;
        let ip = DVec3::from_array(g.platform_inertia);
        let rp = kin.state.r_p;
        let ipw = |v: DVec3| rp * (ip * (rp.inverse() * v));
        let wp = DVec3::new(kin.ud[15], kin.ud[16], kin.ud[17]);
        let a0 = DVec3::new(u0[12], u0[13], u0[14]);
        let al0 = DVec3::new(u0[15], u0[16], u0[17]);
        let rl = mp * (a0 - grav);
        let ra = ipw(al0) + wp.cross(ipw(wp));
        let pv: Vec<(DVec3, DVec3)> = gm
            .iter()
            .map(|c| {
                (
                    DVec3::new(c[12], c[13], c[14]),
                    DVec3::new(c[15], c[16], c[17]),
                )
            })
            .collect();
        for c in 0..n {
            force[c] -= pv[c].0.dot(rl) + pv[c].1.dot(ra);
            let iw = ipw(pv[c].1);
            for d in 0..=c {
                mass[c * n + d] += mp * pv[c].0.dot(pv[d].0) + iw.dot(pv[d].1);
            }
        }
        for i in 0..3 {
            for k in 0..m {
                let mut v = 0.0;
                for l in 0..m {
                    v += self.k_link[(k, l)] * eta[i * m + l]
                        + self.c_link[(k, l)] * etad[i * m + l];
                }
                force[i * m + k] -= v;
            }
        }
        out.copy_from_slice(force);
        self.scratch = sc;
        if !cholesky_solve(&mut self.mass, out, n) {
            return Err(SimError::Diverged {
                t,
                what: "reduced Delta: generalized mass matrix not positive definite".into(),
            });
        }
        Ok(kin)
    }

    /// Kinetic and gravitational energy of every body at `kin` (shapes set), J.
    fn energies(&self, kin: &Kin) -> (f64, f64) {
        let g_ = &self.cfg.geometry;
        let (ic, mc) = (g_.joint_cross_inertia, g_.joint_cross_mass);
        let gz = if self.cfg.gravity { GRAVITY } else { 0.0 };
        let ud = &kin.ud;
        let (mut ke, mut ge) = (0.0, 0.0);
        let ua = DVec3::from_array(g_.upper_arm_inertia);
        for i in 0..3 {
            let ax = &kin.axes[i];
            let sh = &self.shapes[i];
            let qad = kin.qad[i];
            // Upper arm: turns about y_u through its base joint, centre of mass at mid length.
            let half_u = 0.5 * g_.upper_arm_length;
            ke += 0.5 * qad * qad * (g_.upper_arm_mass * half_u * half_u + ua.y);
            ge += g_.upper_arm_mass * gz * (ax.e - 0.5 * ax.eb).z;
            let ve = qad * ax.y_u.cross(ax.eb);
            let wc = (qad + ud[i]) * ax.y_u;
            ke += 0.5 * mc * ve.length_squared() + 0.5 * ic * wc.length_squared();
            ge += mc * gz * ax.e.z;
            let rt = ax.rr.inverse();
            let wr = rt * (wc + ud[3 + i] * ax.z_r);
            let mut vs = rt * ve;
            let mut s = DVec3::ZERO;
            for j in 0..sh.th.len() {
                let (c, sn) = sh.cs[j];
                let r = sh.r[j];
                let w = wr + sh.thd[j] * DVec3::Y;
                let vc = vs + w.cross(0.5 * r);
                let d = self.seg_inertia[j];
                let wl = ry_t(c, sn, w);
                ke += 0.5 * self.seg_mass[j] * vc.length_squared() + 0.5 * wl.dot(d * wl);
                ge += self.seg_mass[j] * gz * (ax.e + ax.rr * (s + 0.5 * r)).z;
                vs += w.cross(r);
                s += r;
            }
            let nl = sh.th.len() - 1;
            let (cn, sn) = sh.cs[nl];
            let w_tc = wr + sh.thd[nl] * DVec3::Y + ud[6 + i] * DVec3::new(sn, 0.0, cn);
            ke += 0.5 * mc * vs.length_squared() + 0.5 * ic * w_tc.length_squared();
            ge += mc * gz * (ax.e + ax.te).z;
        }
        let rp = kin.state.r_p;
        let ip = DVec3::from_array(g_.platform_inertia);
        let v = DVec3::new(ud[12], ud[13], ud[14]);
        let wl = rp.inverse() * DVec3::new(ud[15], ud[16], ud[17]);
        ke += 0.5 * g_.platform_mass * v.length_squared() + 0.5 * wl.dot(ip * wl);
        ge += g_.platform_mass * gz * kin.state.p.z;
        (ke, ge)
    }

    /// Spring angles `q = Φ x_i` of link `i` for modal values `x`.
    fn spring_angles(&self, x: &[f64], i: usize) -> Vec<f64> {
        let m = self.m;
        (0..self.layout.n)
            .map(|j| (0..m).map(|k| self.modes.phi[(j, k)] * x[i * m + k]).sum())
            .collect()
    }

    /// One recorded row (state columns; `Kind::Acc` slots left for the runner) at the state of
    /// `kin` (shapes set for `η`, `η̇`).
    fn measure(
        &self,
        t: f64,
        kin: &Kin,
        eta: &[f64],
        etad: &[f64],
        row: &mut [f64],
    ) -> Result<(), SimError> {
        let (sc, ud) = (&kin.state, &kin.ud);
        let n = self.cfg.nodes;
        let mut put = row_writer(row);
        put(t, false);
        for k in 0..3 {
            put(sc.p[k], false);
            put(ud[12 + k], true);
        }
        let rv = log(sc.r_p);
        let rvd = crate::geometry::rotation_vector_rate(rv, DVec3::new(ud[15], ud[16], ud[17]));
        for k in 0..3 {
            put(rv[k], false);
            put(rvd[k], true);
        }
        put(rv.length(), false);
        let mut spring = 0.0;
        for arm in 0..3 {
            let q = self.spring_angles(eta, arm);
            let qd = self.spring_angles(etad, arm);
            spring += spring_energy(&self.layout, &q);
            let nq = node_quantities(&self.layout, &q, &qd, n);
            nq.record_row(n, &mut put);
            put(kin.qa[arm], false);
            put(kin.qad[arm], true);
            for (c, r) in [
                (sc.q_na[arm], ud[arm]),
                (sc.alpha[arm], ud[3 + arm]),
                (sc.psi[arm], ud[6 + arm]),
            ] {
                put(c, false);
                put(r, true);
            }
            let phi = wrap(sc.phi[arm]);
            put(phi, false);
            put(ud[9 + arm], true);
            put(phi, false);
            put(quantise(phi, self.cfg.encoder_counts_per_rev), false);
            // The closure is solved to 1e-13: no loop error to speak of.
            put(0.0, false);
            put(0.0, false);
        }
        put(0.0, false);
        let (ke, ge) = self.energies(kin);
        put(ke, false);
        put(spring, false);
        put(ge, false);
        put(ke + spring + ge, false);
        Ok(())
    }
}

/// The error of a run that met a constraint singularity of its loop at `t` (conditioning `c`,
/// loop state `s`).
fn singular(t: f64, c: f64, s: &LoopState) -> SimError {
    SimError::Singular {
        t,
        what: format!(
            "the reduced loop closure's conditioning σ_min/|A| fell to {c:.1e} (limit \
             {MIN_CONDITIONING}) with the platform tilted {:.3} rad: the link shapes no longer \
             determine the platform's orientation, which can tilt over (a constraint singularity \
             of this loop; the rapier reference passes through it with the platform turning \
             over), so the reduced model stops here",
            log(s.r_p).length()
        ),
    }
}

/// The model with its state, stepped by the shared runner.
struct State {
    model: ReducedDelta,
    eta: Vec<f64>,
    etad: Vec<f64>,
    /// RK4 scratch: stage states and accelerations.
    e: Vec<f64>,
    ed: Vec<f64>,
    k: [Vec<f64>; 4],
    /// `k[0]` already holds `η̈` at this time and the current state (computed by a sample).
    k1_at: Option<f64>,
}

impl State {
    /// The model at rest (`η = η̇ = 0`) with empty RK4 scratch.
    fn at_rest(model: ReducedDelta) -> Self {
        let n = 3 * model.m;
        State {
            model,
            eta: vec![0.0; n],
            etad: vec![0.0; n],
            e: vec![0.0; n],
            ed: vec![0.0; n],
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            k1_at: None,
        }
    }
}

impl Stepper for State {
    /// Records the state; the closure and `η̈` computed on the way serve the next step's first
    /// stage.
    fn sample(&mut self, t: f64, row: &mut [f64]) -> Result<(), SimError> {
        let kin = self
            .model
            .acceleration(t, &self.eta, &self.etad, &mut self.k[0])?;
        self.k1_at = Some(t);
        self.model.measure(t, &kin, &self.eta, &self.etad, row)
    }

    /// The RK4 state's velocities are those at its time.
    fn rate_stamp(&self) -> RateStamp {
        RateStamp::AtSample
    }

    /// One classical RK4 step on `(η, η̇)`.
    fn advance(&mut self, t: f64, dt: f64) -> Result<(), SimError> {
        let n = self.eta.len();
        let [k1, k2, k3, k4] = &mut self.k;
        if self.k1_at != Some(t) {
            self.model.acceleration(t, &self.eta, &self.etad, k1)?;
        }
        self.k1_at = None;
        for j in 0..n {
            self.e[j] = self.eta[j] + 0.5 * dt * self.etad[j];
            self.ed[j] = self.etad[j] + 0.5 * dt * k1[j];
        }
        self.model
            .acceleration(t + 0.5 * dt, &self.e, &self.ed, k2)?;
        let v2: Vec<f64> = self.ed.clone();
        for j in 0..n {
            self.e[j] = self.eta[j] + 0.5 * dt * v2[j];
            self.ed[j] = self.etad[j] + 0.5 * dt * k2[j];
        }
        self.model
            .acceleration(t + 0.5 * dt, &self.e, &self.ed, k3)?;
        let v3: Vec<f64> = self.ed.clone();
        for j in 0..n {
            self.e[j] = self.eta[j] + dt * v3[j];
            self.ed[j] = self.etad[j] + dt * k3[j];
        }
        self.model.acceleration(t + dt, &self.e, &self.ed, k4)?;
        for j in 0..n {
            let v4 = self.ed[j];
            self.eta[j] += dt / 6.0 * (self.etad[j] + 2.0 * v2[j] + 2.0 * v3[j] + v4);
            self.etad[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        Ok(())
    }
}

/// Runs the reduced backend of `cfg` (already validated) with its RK4 step `cfg.reduced_dt`,
/// recording at `cfg.sample_rate`; the same columns as the rapier backend. Returns the columns,
/// the wall time in s and the Ritz modes' frequencies (clamped link, Hz).
pub(crate) fn simulate(
    cfg: &DeltaConfig,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<(Vec<Column>, f64, Vec<f64>), SimError> {
    if cfg.reduced_modes > MAX_MODES {
        return Err(SimError::invalid(
            "reduced_modes",
            format!(
                "at most {MAX_MODES} modes per link (got {})",
                cfg.reduced_modes
            ),
        ));
    }
    // RK4 diverges outside its stability region; refuse such a step instead of recording garbage.
    let (growth, stiffest) = rk4_growth(cfg)?;
    if growth.is_nan() || growth > 1.0 + RK4_GROWTH_TOLERANCE {
        return Err(SimError::invalid(
            "reduced_dt",
            format!(
                "{} s is outside RK4's stability region for the reduced loop (stiffest eigenvalue \
                 |λ| = {stiffest:.0} 1/s, amplification {growth:.3} per step > 1); use at most \
                 {:.2e} s, fewer reduced_modes or less damping",
                cfg.reduced_dt,
                RK4_LIMIT / stiffest
            ),
        ));
    }
    let model = ReducedDelta::new(cfg)?;
    let freqs = model
        .modes
        .omega
        .iter()
        .map(|w| w / std::f64::consts::TAU)
        .collect();
    let mut state = State::at_rest(model);
    let every = (1.0 / (cfg.reduced_dt * cfg.sample_rate)).round() as u64;
    let (cols, wall) = run_stepper(
        &mut state,
        delta_columns(cfg),
        cfg.duration,
        cfg.reduced_dt,
        every,
        progress,
    )?;
    Ok((cols, wall, freqs))
}

/// RK4's stability limit on the imaginary axis, `ω dt < 2√2` (an undamped mode).
const RK4_LIMIT: f64 = 2.828;

/// Growth per step above 1 tolerated in [`rk4_growth`]: the eigenvalues come from central
/// differences, so a marginal undamped mode may show 1 + round-off.
const RK4_GROWTH_TOLERANCE: f64 = 1e-4;

/// The largest RK4 amplification `|1 + z + z²/2 + z³/6 + z⁴/24|`, `z = λ dt`, over the
/// eigenvalues `λ` of the reduced loop of `user` (its modes, link and damping) linearised about
/// straight links at rest (central differences of the acceleration in `η` and `η̇`; gravity
/// off, motors held), and the largest `|λ|`. Above 1 the integration diverges.
fn rk4_growth(user: &DeltaConfig) -> Result<(f64, f64), SimError> {
    let cfg = DeltaConfig {
        motors: [0.0; 3].map(|angle| MotorProfile::Constant { angle }),
        gravity: false,
        ..user.clone()
    };
    let mut model = ReducedDelta::new(&cfg)?;
    let n = 3 * model.m;
    let h = 1e-7;
    let zero = vec![0.0; n];
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    let (mut ap, mut am) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..n {
        a[(k, n + k)] = 1.0;
        for (col, velocity) in [(k, false), (n + k, true)] {
            let mut e = zero.clone();
            for (sign, out) in [(1.0, &mut ap), (-1.0, &mut am)] {
                e[k] = sign * h;
                let (eta, etad) = if velocity { (&zero, &e) } else { (&e, &zero) };
                model.acceleration(0.0, eta, etad, out)?;
            }
            for r in 0..n {
                a[(n + r, col)] = (ap[r] - am[r]) / (2.0 * h);
            }
        }
    }
    let dt = user.reduced_dt;
    let (mut growth, mut stiffest) = (0.0f64, 0.0f64);
    for l in a.complex_eigenvalues().iter() {
        let z = *l * dt;
        let r = z * (z * (z * (z / 24.0 + 1.0 / 6.0) + 0.5) + 1.0) + 1.0;
        growth = growth.max(r.norm());
        stiffest = stiffest.max(l.norm());
    }
    Ok((growth, stiffest))
}

/// Lowest and highest angular frequency (rad/s) of the reduced loop of `user`'s robot and modes
/// linearised about
/// straight links at rest: `ω² = −λ` for the eigenvalues `λ` of `∂η̈/∂η` (central differences
/// of the model's acceleration; gravity off, motors held), the extreme ones by power
/// iteration on the matrix and on its inverse (the three arms' modes are repeated
/// eigenvalues, which power iteration does not mind).
#[cfg(test)]
fn loop_omega_range_of(user: &DeltaConfig) -> Result<(f64, f64), SimError> {
    let cfg = DeltaConfig {
        motors: [0.0; 3].map(|angle| MotorProfile::Constant { angle }),
        gravity: false,
        damping_ratio: 0.0,
        ..user.clone()
    };
    let mut model = ReducedDelta::new(&cfg)?;
    let modes = model.m;
    let n = 3 * modes;
    let h = 1e-7;
    let zero = vec![0.0; n];
    let mut jac = DMatrix::zeros(n, n);
    let (mut ap, mut am) = (vec![0.0; n], vec![0.0; n]);
    for k in 0..n {
        let mut e = zero.clone();
        e[k] = h;
        model.acceleration(0.0, &e, &zero, &mut ap)?;
        e[k] = -h;
        model.acceleration(0.0, &e, &zero, &mut am)?;
        for r in 0..n {
            jac[(r, k)] = (ap[r] - am[r]) / (2.0 * h);
        }
    }
    let spectral_radius = |a: &DMatrix<f64>| {
        let mut v = DMatrix::from_fn(n, 1, |r, _| 1.0 + 0.1 * r as f64);
        let mut lam = 0.0;
        for _ in 0..2000 {
            let w = a * &v;
            lam = w.norm() / v.norm();
            v = &w / w.norm();
        }
        lam
    };
    let top = spectral_radius(&jac).sqrt();
    let inv = jac.try_inverse().ok_or_else(|| {
        SimError::invalid("link", "the linearised loop has a mode without stiffness")
    })?;
    let bottom = 1.0 / spectral_radius(&inv).sqrt();
    Ok((bottom, top))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn loop_omega_range(modes: usize) -> (f64, f64) {
        let cfg = DeltaConfig {
            reduced_modes: modes,
            ..Default::default()
        };
        loop_omega_range_of(&cfg).unwrap()
    }

    /// The sweep's A = 0.5 rad, 6 Hz run stops at its constraint singularity, and the closure's
    /// near-null direction there (the converged inverse power iterate, unit length over the
    /// unknowns `(q_na, α, ψ, φ, p, R_p)`) turns the platform with its tip joints: the platform
    /// rotation carries a large part of it (measured 0.43, with ψ, φ 0.62 and 0.63, the
    /// platform moving 0.045 m per unit: about a point ≈ 0.1 m away) and the elbow joints less
    /// (0.20) — it is the platform's orientation that the loop no longer fixes.
    #[test]
    fn the_sweep_singularity_frees_the_platforms_orientation() {
        let cfg = DeltaConfig {
            motors: [1.0, 0.75, 1.2].map(|r| MotorProfile::Sine {
                offset: 0.0,
                amplitude: 0.5,
                frequency_hz: 6.0 * r,
                phase: 0.0,
            }),
            reduced_dt: 5e-4,
            duration: 0.3,
            ..Default::default()
        };
        let model = ReducedDelta::new(&cfg).unwrap();
        let mut st = State::at_rest(model);
        let dt = cfg.reduced_dt;
        let mut stopped = None;
        for step in 0..600 {
            let t = step as f64 * dt;
            match st.advance(t, dt) {
                Ok(()) => {}
                Err(SimError::Singular { t, .. }) => {
                    stopped = Some(t);
                    break;
                }
                Err(e) => panic!("at {t} s: {e}"),
            }
        }
        let t = stopped.expect("the run reaches its singularity");
        let v = st.model.warm.null;
        let norm = |r: std::ops::Range<usize>| r.map(|k| v[k] * v[k]).sum::<f64>().sqrt();
        let (rot, trans, elbow) = (norm(15..18), norm(12..15), norm(0..6));
        eprintln!(
            "stopped at {t} s; null direction: platform rotation {rot:.3}, translation {trans:.3} \
             m, elbow joints {elbow:.3}, ψ {:.3}, φ {:.3}",
            norm(6..9),
            norm(9..12)
        );
        assert!((0.17..0.18).contains(&t), "stopped at {t} s");
        assert!(
            rot > 0.3,
            "platform rotation {rot} of the null direction {v:?}"
        );
        assert!(
            elbow < rot,
            "elbow joints {elbow} against platform rotation {rot}"
        );
    }

    #[test]
    fn rk4_at_half_a_millisecond_is_inside_the_stability_limit_of_the_stiffest_loop_mode() {
        // Classical RK4 is stable for an undamped mode while ω dt < 2√2 ≈ 2.83 (2.78 leaves a
        // margin for the light damping); 5e-4 s is the largest step dividing the 1 ms sample
        // period of the paper preset.
        for modes in [2usize, 3, 4] {
            let (low, top) = loop_omega_range(modes);
            eprintln!(
                "{modes} modes: loop frequencies {:.1} … {:.1} Hz; ω_max dt at 5e-4 s = {:.2}, at 1e-3 s = {:.2}",
                low / std::f64::consts::TAU,
                top / std::f64::consts::TAU,
                top * 5e-4,
                top * 1e-3
            );
            assert!(low > 0.0 && low < top, "{modes} modes: {low} … {top} rad/s");
            if modes <= 3 {
                assert!(top * 5e-4 < 2.78, "{modes} modes: ω_max = {top} rad/s");
            }
        }
    }
}
