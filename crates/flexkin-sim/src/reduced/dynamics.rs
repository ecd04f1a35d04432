//! Lagrange's equations of the reduced Delta in its modal coordinates `η` (m per link, in m of
//! linearised tip deflection), with every other coordinate eliminated by the loop closure.
//!
//! Each rigid body `b` (upper arms, joint crosses, link segments, platform — the rapier
//! reference's bodies and mass properties) has a pose `(c_b(η, t), R_b(η, t))` from the closure.
//! With `J_b` its Jacobian in `η` and `a_b⁰`, `α_b⁰` its accelerations at `η̈ = 0` (the motors'
//! prescribed acceleration and every velocity-product term), Kane's form of Lagrange's equations
//! is
//!
//! `Σ_b [J_vᵀ m (a⁰ + J_v η̈ − g) + J_ωᵀ (I (α⁰ + J_ω η̈) + ω × I ω)] + K η + C η̇ = 0`,
//!
//! with `K = k ΦᵀΦ`, `C = c ΦᵀΦ` the chain's springs and dampers in modal coordinates. `J` comes
//! from central differences in `η` (step 1e-6 m), `a⁰`, `α⁰`, `ω` from second central differences
//! along the line `(η + η̇ s, t + s)`, `s = ±τ` (τ = 1e-5 s: error `(ω τ)²/12`, ≈ 1e-6 at the 400 Hz
//! of the stiffest retained mode), which is exactly `d²c/ds²` at `η̈ = 0`. The generalized mass
//! matrix is factored by Cholesky and the system integrated by classical Runge–Kutta (RK4).
//!
//! Left out against the rapier reference: the link's modes above the retained ones; rapier's
//! numerical damping (`ζ ≈ ω h/2`); its loop-closure compliance (closed exactly here).

use rapier3d_f64::na::{DMatrix, DVector};

use super::closure::{Closure, Factor, LinkTip, LoopState, chain_tip, log};
use super::modes::{ChainModes, chain_modes};
use crate::chain::{ChainLayout, node_quantities, spring_energy};
use crate::config::DeltaConfig;
use crate::delta::{delta_columns, wrap};
use crate::energy::GRAVITY;
use crate::error::SimError;
use crate::geometry::{DeltaKinematics, arm_angle};
use crate::glam::{DQuat, DVec3};
use crate::record::{Column, quantise, row_writer};
use crate::runner::{Progress, Stepper, run_stepper};

/// Mass properties of one body: mass, principal inertia in its frame, centre of mass in it.
#[derive(Clone, Copy, Debug)]
struct Body {
    mass: f64,
    inertia: DVec3,
    com: DVec3,
}

/// Every body's world centre of mass and rotation, plus the closure state and chain angles.
#[derive(Clone, Debug)]
struct Poses {
    com: Vec<DVec3>,
    rot: Vec<DQuat>,
    state: LoopState,
}

/// The reduced model of one Delta config.
pub(crate) struct ReducedDelta {
    cfg: DeltaConfig,
    layout: ChainLayout,
    modes: ChainModes,
    closure: Closure,
    seg_len: Vec<f64>,
    bodies: Vec<Body>,
    /// Spring and damper matrices in the modal coordinates of one link (m × m).
    k_link: DMatrix<f64>,
    c_link: DMatrix<f64>,
    /// Warm start of the closure.
    guess: LoopState,
}

/// World inertia `R diag(I) Rᵀ` applied to `w`.
fn inertia_times(r: DQuat, i: DVec3, w: DVec3) -> DVec3 {
    r * (i * (r.inverse() * w))
}

impl ReducedDelta {
    /// Builds the model (modes, masses, the rigid pose of `q_a(0)` as the closure's first guess).
    pub fn new(cfg: &DeltaConfig) -> Result<Self, SimError> {
        let layout = ChainLayout::new(&cfg.link, cfg.segments, cfg.damping_ratio);
        let modes = chain_modes(&layout, cfg.reduced_modes)?;
        let kin = DeltaKinematics::new(&cfg.geometry, cfg.link.length);
        let closure = Closure::new(kin);
        let q0 = [0, 1, 2].map(|i| cfg.motors[i].angle(0.0));
        let guess = closure.rigid(q0)?;
        let seg_len: Vec<f64> = (0..=layout.n).map(|j| layout.seg_len(j)).collect();
        let g = &cfg.geometry;
        let mut bodies = vec![Body {
            mass: g.platform_mass,
            inertia: DVec3::from_array(g.platform_inertia),
            com: DVec3::ZERO,
        }];
        let cross = Body {
            mass: g.joint_cross_mass,
            inertia: DVec3::splat(g.joint_cross_inertia),
            com: DVec3::ZERO,
        };
        for _ in 0..3 {
            bodies.push(Body {
                mass: g.upper_arm_mass,
                inertia: DVec3::from_array(g.upper_arm_inertia),
                com: DVec3::new(0.5 * g.upper_arm_length, 0.0, 0.0),
            });
            bodies.push(cross);
            for j in 0..=layout.n {
                let mp = layout.seg_mass_props(j);
                bodies.push(Body {
                    mass: mp.mass(),
                    inertia: mp.principal_inertia(),
                    com: mp.local_com,
                });
            }
            bodies.push(cross);
        }
        let ptp = modes.phi.transpose() * &modes.phi;
        Ok(ReducedDelta {
            cfg: cfg.clone(),
            k_link: &ptp * layout.k,
            c_link: &ptp * layout.c,
            layout,
            modes,
            closure,
            seg_len,
            bodies,
            guess,
        })
    }

    fn m(&self) -> usize {
        self.modes.phi.ncols()
    }

    /// Spring angles `q = Φ η_i` of link `i`.
    fn spring_angles(&self, eta: &[f64], i: usize) -> Vec<f64> {
        let m = self.m();
        let e = DVector::from_column_slice(&eta[i * m..(i + 1) * m]);
        (&self.modes.phi * e).iter().copied().collect()
    }

    /// Segment angles `Θ_j`, j = 0..=N, of link `i`.
    fn segment_angles(&self, eta: &[f64], i: usize) -> Vec<f64> {
        let q = self.spring_angles(eta, i);
        let mut th = Vec::with_capacity(q.len() + 1);
        th.push(0.0);
        let mut acc = 0.0;
        for v in q {
            acc += v;
            th.push(acc);
        }
        th
    }

    /// Motor angles at `t`.
    fn motors(&self, t: f64) -> [f64; 3] {
        [0, 1, 2].map(|i| self.cfg.motors[i].angle(t))
    }

    /// Segment angles and the closure's link tips of the shapes `η`.
    fn shapes(&self, eta: &[f64]) -> (Vec<Vec<f64>>, [LinkTip; 3]) {
        let thetas: Vec<Vec<f64>> = (0..3).map(|i| self.segment_angles(eta, i)).collect();
        let tips: [LinkTip; 3] = [0, 1, 2].map(|i| chain_tip(&thetas[i], &self.seg_len));
        (thetas, tips)
    }

    /// Every body's pose at `(η, t)` for the closure state `s` (not solved here).
    fn poses_from(&self, eta: &[f64], t: f64, s: &LoopState) -> Poses {
        let qa = self.motors(t);
        let (thetas, tips) = self.shapes(eta);
        let nb = self.bodies.len();
        let mut com = Vec::with_capacity(nb);
        let mut rot = Vec::with_capacity(nb);
        com.push(s.p);
        rot.push(s.r_p);
        let mut b = 1;
        for i in 0..3 {
            let rb = DQuat::from_rotation_z(arm_angle(i));
            let ua = rb * DQuat::from_rotation_y(qa[i]);
            let base = crate::geometry::rot_z(
                arm_angle(i),
                DVec3::new(self.cfg.geometry.base_radius, 0.0, 0.0),
            );
            com.push(base + ua * self.bodies[b].com);
            rot.push(ua);
            b += 1;
            let e = self.closure.elbow(i, qa[i]);
            com.push(e);
            rot.push(ua * DQuat::from_rotation_y(s.q_na[i]));
            b += 1;
            let rr = Closure::root_frame(i, qa[i], s.q_na[i], s.alpha[i]);
            let mut start = e;
            for (j, &th) in thetas[i].iter().enumerate() {
                let r = rr * DQuat::from_rotation_y(th);
                com.push(start + r * self.bodies[b].com);
                rot.push(r);
                start += r * DVec3::new(self.seg_len[j], 0.0, 0.0);
                b += 1;
            }
            com.push(start);
            rot.push(rr * DQuat::from_rotation_y(tips[i].theta) * DQuat::from_rotation_z(s.psi[i]));
            b += 1;
        }
        Poses {
            com,
            rot,
            state: *s,
        }
    }

    /// The closure solved at `(η, t)` from `guess` (Newton, or chord iterations with `jac`).
    fn solve(
        &self,
        eta: &[f64],
        t: f64,
        guess: &LoopState,
        jac: Option<&Factor>,
    ) -> Result<LoopState, SimError> {
        let (_, tips) = self.shapes(eta);
        self.closure.solve_with(&self.motors(t), &tips, guess, jac)
    }

    /// The poses at the centre and on the line `(η ± η̇ τ, t ± τ)`, and the centre's factor.
    fn path(
        &self,
        eta: &[f64],
        etad: &[f64],
        t: f64,
        tau: f64,
    ) -> Result<([Poses; 3], Factor), SimError> {
        let sc = self.solve(eta, t, &self.guess, None)?;
        let (_, tips) = self.shapes(eta);
        let fac = self.closure.jacobian(&self.motors(t), &tips, &sc)?;
        let shift = |sgn: f64| -> Vec<f64> {
            eta.iter()
                .zip(etad)
                .map(|(e, d)| e + sgn * tau * d)
                .collect()
        };
        let (ep, em) = (shift(1.0), shift(-1.0));
        let sp = self.solve(&ep, t + tau, &sc, Some(&fac))?;
        let sm = self.solve(&em, t - tau, &sc, Some(&fac))?;
        Ok((
            [
                self.poses_from(&em, t - tau, &sm),
                self.poses_from(eta, t, &sc),
                self.poses_from(&ep, t + tau, &sp),
            ],
            fac,
        ))
    }

    /// `η̈` at `(t, η, η̇)` (module docs).
    fn acceleration(&self, t: f64, eta: &[f64], etad: &[f64]) -> Result<Vec<f64>, SimError> {
        let n = eta.len();
        let (h, tau) = (1e-6, 1e-5);
        let ([pm, pc, pp], fac) = self.path(eta, etad, t, tau)?;
        let nb = self.bodies.len();
        let mut jv = vec![DMatrix::<f64>::zeros(3, n); nb];
        let mut jw = vec![DMatrix::<f64>::zeros(3, n); nb];
        let qa = self.motors(t);
        for k in 0..n {
            // du/dη_k = −J⁻¹ ∂r/∂η_k (implicit-function theorem), then the poses at
            // (η ± h e_k, u ± h du/dη_k): central, so the linearised closure costs O(h²).
            let mut e = eta.to_vec();
            e[k] += h;
            let (_, tp) = self.shapes(&e);
            let rp = self.closure.residual_at(&qa, &tp, &pc.state);
            let ep = e.clone();
            e[k] -= 2.0 * h;
            let (_, tm) = self.shapes(&e);
            let rm = self.closure.residual_at(&qa, &tm, &pc.state);
            let mut dr = [0.0; 18];
            for r in 0..18 {
                dr[r] = (rp[r] - rm[r]) / (2.0 * h);
            }
            let du = fac.solve(&dr);
            let up: Vec<f64> = du.iter().map(|d| d * h).collect();
            let um: Vec<f64> = du.iter().map(|d| -d * h).collect();
            let plus = self.poses_from(&ep, t, &Closure::step(&pc.state, &up));
            let minus = self.poses_from(&e, t, &Closure::step(&pc.state, &um));
            for b in 0..nb {
                let dv = (plus.com[b] - minus.com[b]) / (2.0 * h);
                let dw = log(plus.rot[b] * minus.rot[b].inverse()) / (2.0 * h);
                for r in 0..3 {
                    jv[b][(r, k)] = dv[r];
                    jw[b][(r, k)] = dw[r];
                }
            }
        }
        let g = if self.cfg.gravity {
            DVec3::new(0.0, 0.0, -GRAVITY)
        } else {
            DVec3::ZERO
        };
        let mut mass = DMatrix::<f64>::zeros(n, n);
        let mut f = DVector::<f64>::zeros(n);
        for (b, body) in self.bodies.iter().enumerate() {
            let a0 = (pp.com[b] - 2.0 * pc.com[b] + pm.com[b]) / (tau * tau);
            let w = log(pp.rot[b] * pm.rot[b].inverse()) / (2.0 * tau);
            let al0 = (log(pp.rot[b] * pc.rot[b].inverse()) - log(pc.rot[b] * pm.rot[b].inverse()))
                / (tau * tau);
            let r = pc.rot[b];
            let lin = body.mass * (a0 - g);
            let ang =
                inertia_times(r, body.inertia, al0) + w.cross(inertia_times(r, body.inertia, w));
            let linv = DVector::from_column_slice(&lin.to_array());
            let angv = DVector::from_column_slice(&ang.to_array());
            f -= jv[b].transpose() * linv + jw[b].transpose() * angv;
            // World inertia matrix of the body.
            let mut iw = DMatrix::<f64>::zeros(3, 3);
            for c in 0..3 {
                let mut ec = DVec3::ZERO;
                ec[c] = 1.0;
                let col = inertia_times(r, body.inertia, ec);
                for rr in 0..3 {
                    iw[(rr, c)] = col[rr];
                }
            }
            mass += jv[b].transpose() * &jv[b] * body.mass + jw[b].transpose() * iw * &jw[b];
        }
        let m = self.m();
        for i in 0..3 {
            let e = DVector::from_column_slice(&eta[i * m..(i + 1) * m]);
            let ed = DVector::from_column_slice(&etad[i * m..(i + 1) * m]);
            let fi = &self.k_link * e + &self.c_link * ed;
            for k in 0..m {
                f[i * m + k] -= fi[k];
            }
        }
        let chol = mass.cholesky().ok_or_else(|| SimError::Diverged {
            t,
            what: "reduced Delta: generalized mass matrix not positive definite".into(),
        })?;
        Ok(chol.solve(&f).iter().copied().collect())
    }

    /// One recorded row (state columns; `Kind::Acc` slots left for [`fill_acc`]).
    fn measure(&self, t: f64, eta: &[f64], etad: &[f64], row: &mut [f64]) -> Result<(), SimError> {
        let tau = 1e-5;
        let ([pm, pc, pp], _) = self.path(eta, etad, t, tau)?;
        let rate = |a: f64, b: f64| (b - a) / (2.0 * tau);
        let (sm, sc, sp) = (&pm.state, &pc.state, &pp.state);
        let n = self.cfg.nodes;
        let mut put = row_writer(row);
        put(t, false);
        for k in 0..3 {
            put(sc.p[k], false);
            put(rate(sm.p[k], sp.p[k]), true);
        }
        let rv = log(sc.r_p);
        put(rv.x, false);
        put(rv.y, false);
        put(rv.z, false);
        put(rv.length(), false);
        let m = self.m();
        let mut spring = 0.0;
        for arm in 0..3 {
            let q = self.spring_angles(eta, arm);
            let qd: Vec<f64> = {
                let e = DVector::from_column_slice(&etad[arm * m..(arm + 1) * m]);
                (&self.modes.phi * e).iter().copied().collect()
            };
            spring += spring_energy(&self.layout, &q);
            let nq = node_quantities(&self.layout, &q, &qd, n);
            nq.record_row(n, &mut put);
            let qa = |tt: f64| self.cfg.motors[arm].angle(tt);
            put(qa(t), false);
            put(self.cfg.motors[arm].rate(t), true);
            for (c, mm, pp) in [
                (sc.q_na[arm], sm.q_na[arm], sp.q_na[arm]),
                (sc.alpha[arm], sm.alpha[arm], sp.alpha[arm]),
                (sc.psi[arm], sm.psi[arm], sp.psi[arm]),
            ] {
                put(c, false);
                put(rate(mm, pp), true);
            }
            let phi = wrap(sc.phi[arm]);
            put(phi, false);
            put(rate(sm.phi[arm], sp.phi[arm]), true);
            put(phi, false);
            put(quantise(phi, self.cfg.encoder_counts_per_rev), false);
            // The closure is solved to 1e-13: no loop error to speak of.
            put(0.0, false);
            put(0.0, false);
        }
        put(0.0, false);
        let mut ke = 0.0;
        let mut ge = 0.0;
        for (b, body) in self.bodies.iter().enumerate() {
            let v = (pp.com[b] - pm.com[b]) / (2.0 * tau);
            let w = log(pp.rot[b] * pm.rot[b].inverse()) / (2.0 * tau);
            ke += 0.5 * body.mass * v.length_squared()
                + 0.5 * w.dot(inertia_times(pc.rot[b], body.inertia, w));
            if self.cfg.gravity {
                ge += body.mass * GRAVITY * pc.com[b].z;
            }
        }
        put(ke, false);
        put(spring, false);
        put(ge, false);
        put(ke + spring + ge, false);
        Ok(())
    }
}

/// The model with its state, stepped by the shared runner.
struct State {
    model: ReducedDelta,
    eta: Vec<f64>,
    etad: Vec<f64>,
}

impl Stepper for State {
    fn sample(&mut self, t: f64, row: &mut [f64]) -> Result<(), SimError> {
        self.model.measure(t, &self.eta, &self.etad, row)
    }

    /// One classical RK4 step on `(η, η̇)`.
    fn advance(&mut self, t: f64, dt: f64) -> Result<(), SimError> {
        let m = &self.model;
        let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(x, y)| x + s * y).collect()
        };
        let (eta, etad) = (&self.eta, &self.etad);
        let k1v = etad.clone();
        let k1a = m.acceleration(t, eta, etad)?;
        let e2 = add(eta, &k1v, 0.5 * dt);
        let k2v = add(etad, &k1a, 0.5 * dt);
        let k2a = m.acceleration(t + 0.5 * dt, &e2, &k2v)?;
        let e3 = add(eta, &k2v, 0.5 * dt);
        let k3v = add(etad, &k2a, 0.5 * dt);
        let k3a = m.acceleration(t + 0.5 * dt, &e3, &k3v)?;
        let e4 = add(eta, &k3v, dt);
        let k4v = add(etad, &k3a, dt);
        let k4a = m.acceleration(t + dt, &e4, &k4v)?;
        for j in 0..self.eta.len() {
            self.eta[j] += dt / 6.0 * (k1v[j] + 2.0 * k2v[j] + 2.0 * k3v[j] + k4v[j]);
            self.etad[j] += dt / 6.0 * (k1a[j] + 2.0 * k2a[j] + 2.0 * k3a[j] + k4a[j]);
        }
        // Warm start of the next step's closures.
        self.model.guess = self
            .model
            .solve(&self.eta, t + dt, &self.model.guess, None)?;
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
    let model = ReducedDelta::new(cfg)?;
    let freqs = model
        .modes
        .omega
        .iter()
        .map(|w| w / std::f64::consts::TAU)
        .collect();
    let n = 3 * model.m();
    let mut state = State {
        model,
        eta: vec![0.0; n],
        etad: vec![0.0; n],
    };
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
