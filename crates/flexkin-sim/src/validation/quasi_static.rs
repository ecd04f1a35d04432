//! The d'Alembert quasi-static check of the Delta's dynamics (`crates/flexkin-sim/README.md`,
//! "Validation").
//!
//! At an instant `t*` the motors are locked at `q_a(t*)` and every body `b` (upper arms, joint
//! crosses, link segments, platform) is loaded statically with its d'Alembert load of the
//! *rigid* motion, `F_b = m_b (g − a_b)` and `τ_b = −(I_b α_b + ω_b × I_b ω_b)`, where `a_b`,
//! `ω_b`, `α_b` come from the rigid kinematics of the prescribed motion (second central
//! differences of the rigid pose of `q_a(t* ± h)`, `h` = 1 ms: error `~ (2π f h)² / 12` ≈ 2e-4
//! relative at the 7 Hz content of the paper preset). The same simulator then runs to rest under
//! heavy stiffness-proportional damping; the links' bending at rest is the quasi-static response.
//!
//! The loop's lowest mode is ≈ 43 Hz at home, far above the 2–11 Hz content of the inertial load,
//! so the dynamic response low-passed at 20 Hz (zero phase, removing the free vibration) must lie
//! at or slightly above the quasi-static one: at most by the dynamic amplification
//! `1 / (1 − (f / f_loop)²)` of the highest load content, ≈ 1.28 for 20 Hz against 43 Hz. A
//! reference whose dynamic bending falls below the quasi-static bound loses inertial load.

use rapier3d_f64::prelude::*;

use crate::config::{Config, DeltaConfig, MotorProfile};
use crate::delta;
use crate::drive::world_inertia_times;
use crate::error::SimError;
use crate::glam::{DQuat, DVec3};
use crate::record::Record;
use crate::runner;

/// Settings of the quasi-static solution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuasiStaticOptions {
    /// Time run to rest, s. Stiffness-proportional damping overdamps the stiff modes, whose slow
    /// root decays as `exp(−t/β)` (`β = 2 ζ₁/ω₁` = 21 ms at `damping_ratio` 1 for the paper's
    /// link): 0.5 s leaves a drift ≈ 1e-10 m where 0.25 s at ζ₁ = 0.3 left 1.4e-5 m.
    pub settle: f64,
    /// Damping used to settle, as the ratio of the link's clamped-free mode 1 (overdamps the
    /// loop's modes; does not change the static solution).
    pub damping_ratio: f64,
    /// Time step of the central differences of the rigid motion, s.
    pub difference_step: f64,
    /// Cutoff of the zero-phase low-pass applied to the dynamic run, Hz.
    pub cutoff_hz: f64,
    /// Only links whose quasi-static tip deflection is at least this large (m) get a ratio.
    pub min_deflection: f64,
}

impl Default for QuasiStaticOptions {
    fn default() -> Self {
        QuasiStaticOptions {
            settle: 0.5,
            damping_ratio: 1.0,
            difference_step: 1.0e-3,
            cutoff_hz: 20.0,
            min_deflection: 2.0e-3,
        }
    }
}

/// The Delta at rest under the d'Alembert loads of the rigid motion at one instant.
#[derive(Clone, Debug, PartialEq)]
pub struct QuasiStatic {
    /// The instant `t*`, s.
    pub t: f64,
    /// Tip deflection of each link in its root tangent frame (`l{i}_tip_deflection`), m.
    pub tip_deflection: [f64; 3],
    /// Platform centre, world frame, m.
    pub tcp: [f64; 3],
    /// Platform rotation angle, rad.
    pub platform_rotation: f64,
    /// Largest change of a tip deflection over the last 10 % of the settling run, m: how far
    /// from rest the solution still is.
    pub drift: f64,
}

/// One link at one instant of [`dalembert_check`].
#[derive(Clone, Debug, PartialEq)]
pub struct QuasiStaticRow {
    /// The instant, s.
    pub t: f64,
    /// Link 1..=3.
    pub link: usize,
    /// Quasi-static tip deflection, m.
    pub quasi_static: f64,
    /// The dynamic run's tip deflection low-passed (zero phase) at the cutoff, at `t`, m.
    pub dynamic_lowpassed: f64,
    /// `dynamic_lowpassed / quasi_static`, where `|quasi_static| ≥ min_deflection`.
    pub ratio: Option<f64>,
}

/// [`dalembert_check`]'s result.
#[derive(Clone, Debug, PartialEq)]
pub struct QuasiStaticCheck {
    /// The solutions, one per instant.
    pub solutions: Vec<QuasiStatic>,
    /// One row per instant and link.
    pub rows: Vec<QuasiStaticRow>,
}

impl QuasiStaticCheck {
    /// The smallest and largest ratio over the rows that have one (`None` if none has).
    pub fn ratio_range(&self) -> Option<(f64, f64)> {
        let r: Vec<f64> = self.rows.iter().filter_map(|r| r.ratio).collect();
        if r.is_empty() {
            return None;
        }
        Some(
            r.iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
                    (lo.min(x), hi.max(x))
                }),
        )
    }
}

/// `cfg` with the motors locked at their angles at `t`, at rest.
fn locked(cfg: &DeltaConfig, t: f64) -> DeltaConfig {
    let mut c = cfg.clone();
    for m in c.motors.iter_mut() {
        *m = MotorProfile::Constant { angle: m.angle(t) };
    }
    c.consistent_initial_velocity = false;
    c
}

/// Centre of mass and orientation of every body of the rigid pose at `t` (the bodies in the
/// order `delta::build` creates them, which is the same for every build of one config).
fn rigid_pose(cfg: &DeltaConfig, t: f64) -> Result<Vec<(RigidBodyHandle, DVec3, DQuat)>, SimError> {
    let mut world = PhysicsWorld::new();
    let sim = delta::build(&locked(cfg, t), &mut world)?;
    Ok(sim
        .body_handles()
        .map(|h| {
            let rb = &world.bodies[h];
            (h, rb.center_of_mass(), *rb.rotation())
        })
        .collect())
}

/// Rotation vector of `a · b⁻¹` (world frame), shortest way round.
fn rotation_between(a: DQuat, b: DQuat) -> DVec3 {
    crate::geometry::rotation_vector(a * b.inverse())
}

/// The quasi-static solution of `cfg` at `t` (module docs). Errors: an invalid config, a pose
/// that cannot be assembled, a settling run that diverges.
pub fn quasi_static(
    cfg: &DeltaConfig,
    t: f64,
    opts: &QuasiStaticOptions,
) -> Result<QuasiStatic, SimError> {
    let h = opts.difference_step;
    if !(h > 0.0 && h.is_finite()) {
        return Err(SimError::invalid(
            "difference_step",
            "must be finite and > 0",
        ));
    }
    if !(opts.settle > 0.0 && opts.settle.is_finite()) {
        return Err(SimError::invalid("settle", "must be finite and > 0"));
    }
    let mut settle_cfg = locked(cfg, t);
    settle_cfg.damping_ratio = opts.damping_ratio;
    settle_cfg.duration = opts.settle;
    Config::Delta(settle_cfg.clone()).validate()?;
    let before = rigid_pose(cfg, t - h)?;
    let now = rigid_pose(cfg, t)?;
    let after = rigid_pose(cfg, t + h)?;

    let mut world = PhysicsWorld::new();
    world.integration_parameters = runner::integration_parameters(
        settle_cfg.dt,
        settle_cfg.substeps,
        settle_cfg.pgs_iterations,
    );
    let mut sim = delta::build(&settle_cfg, &mut world)?;
    let mut loads = Vec::with_capacity(now.len());
    for ((&(hb, x0, r0), &(_, xm, rm)), &(_, xp, rp)) in now.iter().zip(&before).zip(&after) {
        let rb = &world.bodies[hb];
        let acc = (xp - 2.0 * x0 + xm) / (h * h);
        let omega = rotation_between(rp, rm) / (2.0 * h);
        let alpha = (rotation_between(rp, r0) - rotation_between(r0, rm)) / (h * h);
        // Gravity, when on, comes from the world; the loads add −m a and the inertia torque.
        let force = -rb.mass() * acc;
        let torque =
            -(world_inertia_times(rb, alpha) + omega.cross(world_inertia_times(rb, omega)));
        loads.push((hb, force, torque));
    }
    sim.static_loads = loads;
    let every = (1.0 / (settle_cfg.dt * settle_cfg.sample_rate)).round() as u64;
    let (columns, _) = runner::run(
        &mut world,
        &mut sim,
        opts.settle,
        settle_cfg.dt,
        every,
        &mut |_| true,
    )?;
    let record = Record {
        columns,
        metadata: serde_json::Value::Null,
    };
    let col = |name: &str| -> Result<&[f64], SimError> {
        record
            .get(name)
            .filter(|c| !c.is_empty())
            .ok_or_else(|| SimError::Diverged {
                t,
                what: format!("quasi-static run recorded no {name}"),
            })
    };
    let tail = |c: &[f64]| -> (f64, f64) {
        let last = c[c.len() - 1];
        let early = c[(c.len() * 9) / 10];
        (last, (last - early).abs())
    };
    let mut tip = [0.0; 3];
    let mut drift: f64 = 0.0;
    for (i, d) in tip.iter_mut().enumerate() {
        let (v, dv) = tail(col(&format!("l{}_tip_deflection", i + 1))?);
        *d = v;
        drift = drift.max(dv);
    }
    let last = |name: &str| -> Result<f64, SimError> { Ok(tail(col(name)?).0) };
    Ok(QuasiStatic {
        t,
        tip_deflection: tip,
        tcp: [last("tcp_x")?, last("tcp_y")?, last("tcp_z")?],
        platform_rotation: last("platform_rot_angle")?,
        drift,
    })
}

/// Compares the dynamic run `record` of `cfg` with the quasi-static solutions at `instants`:
/// each link's recorded `l{i}_tip_deflection`, low-passed at `opts.cutoff_hz` with zero phase,
/// at the sample nearest each instant, against the quasi-static tip deflection. Errors: a record
/// without the Delta's columns, an instant outside it, or a failed quasi-static solution.
pub fn dalembert_check(
    cfg: &DeltaConfig,
    record: &Record,
    instants: &[f64],
    opts: &QuasiStaticOptions,
) -> Result<QuasiStaticCheck, SimError> {
    let t = record
        .get("t")
        .filter(|t| t.len() >= 2)
        .ok_or_else(|| SimError::invalid("record", "has no time column of two or more samples"))?;
    let dt = t[1] - t[0];
    let mut filtered = Vec::with_capacity(3);
    for i in 1..=3 {
        let name = format!("l{i}_tip_deflection");
        let w = record
            .get(&name)
            .ok_or_else(|| SimError::invalid("record", format!("has no column {name}")))?;
        filtered.push(super::lowpass_zero_phase(w, dt, opts.cutoff_hz));
    }
    let mut solutions = Vec::with_capacity(instants.len());
    let mut rows = Vec::with_capacity(3 * instants.len());
    for &ts in instants {
        if !(ts >= t[0] && ts <= t[t.len() - 1]) {
            return Err(SimError::invalid(
                "instants",
                format!(
                    "{ts} s is outside the record ({} … {} s)",
                    t[0],
                    t[t.len() - 1]
                ),
            ));
        }
        let k = (((ts - t[0]) / dt).round() as usize).min(t.len() - 1);
        let qs = quasi_static(cfg, t[k], opts)?;
        for (i, f) in filtered.iter().enumerate() {
            let q = qs.tip_deflection[i];
            rows.push(QuasiStaticRow {
                t: t[k],
                link: i + 1,
                quasi_static: q,
                dynamic_lowpassed: f[k],
                ratio: (q.abs() >= opts.min_deflection).then(|| f[k] / q),
            });
        }
        solutions.push(qs);
    }
    Ok(QuasiStaticCheck { solutions, rows })
}
