//! Reference simulator of a flexible Delta robot (rapier3d-f64 multibodies) — the stand-in for
//! the paper's ADAMS model. It knows nothing of the estimator or of FEM mode shapes.
//!
//! | module | what it holds |
//! |---|---|
//! | [`config`] | scenario configs (cantilever, hub, Delta), defaults, paper preset, validation |
//! | [`chain`] | the segmented compliant link (mid-point lumping) and its measured quantities |
//! | [`geometry`] | independent rigid Delta kinematics (initial pose, rigid reference) |
//! | [`record`] | the recorded columns and metadata |
//! | [`output`] | CSV + JSON writing, atomic |
//! | [`validation`] | the d'Alembert quasi-static check of the Delta's dynamics, zero-phase low-pass |
//!
//! Modelling (docs/design.md §7): each link is `N` rigid segments joined by revolute joints about the
//! bending axis carrying rapier's implicit joint springs `k = EI / l`; rapier's default joint
//! damping is zeroed and replaced by stiffness-proportional damping `c = β k` with
//! `β = 2 ζ_1 / ω_1,cf`, so every mode of the chain gets `ζ = β ω / 2` (mode 1 of the clamped-free
//! link: `ζ_1`). The integrator adds numerical damping `ζ ≈ ω h / 2`, `h = dt / substeps`,
//! reported in the metadata as `numerical_zeta1`.
//!
//! Accelerations are the change of the state velocity over the last integrator step divided by
//! `dt` (rapier's step is implicit-Euler-like, so this is the acceleration the integrator used);
//! velocities are exact functions of the joint/body velocities; nothing is differenced from the
//! sampled output.

#![warn(missing_docs)]

pub mod chain;
pub mod config;
mod delta;
mod drive;
mod energy;
mod error;
pub mod geometry;
pub mod output;
pub mod record;
mod reduced;
mod runner;
mod single;
pub mod validation;

pub use config::{
    CantileverConfig, Config, DeltaBackend, DeltaConfig, DeltaSpec, HubConfig, HubDrive, LinkSpec,
    MotorProfile, Numerics,
};
pub use energy::GRAVITY;
pub use error::SimError;
pub use record::{Column, Record};
pub use runner::Progress;

pub(crate) use rapier3d_f64::glamx::glam;

use rapier3d_f64::prelude::PhysicsWorld;

/// Validates `config` and runs it. See [`simulate_with_progress`].
pub fn simulate(config: &Config) -> Result<Record, SimError> {
    simulate_with_progress(config, &mut |_| true)
}

/// Validates `config`, builds the world and runs it, calling `progress` about 200 times (and at
/// least every 0.1 s of wall time)
/// during the run; returning `false` from it cancels the run ([`SimError::Cancelled`]).
/// The same config always gives bit-identical records (single-threaded, deterministic).
pub fn simulate_with_progress(
    config: &Config,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<Record, SimError> {
    config.validate()?;
    let mut world = PhysicsWorld::new();
    let (numerics, duration, sample_rate, link, zeta1, segments) = match config {
        Config::Cantilever(c) => (
            c.numerics(),
            c.duration,
            c.sample_rate,
            &c.link,
            c.damping_ratio,
            c.segments,
        ),
        Config::Hub(c) => (
            c.numerics(),
            c.duration,
            c.sample_rate,
            &c.link,
            c.damping_ratio,
            c.segments,
        ),
        Config::Delta(c) => (
            c.numerics(),
            c.duration,
            c.sample_rate,
            &c.link,
            c.damping_ratio,
            c.segments,
        ),
    };
    let pgs = match config {
        Config::Delta(c) => c.pgs_iterations,
        _ => 1,
    };
    world.integration_parameters =
        runner::integration_parameters(numerics.dt, numerics.substeps, pgs);
    let every = (1.0 / (numerics.dt * sample_rate)).round() as u64;
    let layout = chain::ChainLayout::new(link, segments, zeta1);
    let mut extra = serde_json::Map::new();
    let (columns, wall) = match config {
        Config::Cantilever(c) => {
            let p = single::SingleParams::cantilever(c);
            let mut s = single::build(&p, &mut world);
            runner::run(&mut world, &mut s, duration, numerics.dt, every, progress)?
        }
        Config::Hub(c) => {
            let p = single::SingleParams::hub(c);
            let mut s = single::build(&p, &mut world);
            runner::run(&mut world, &mut s, duration, numerics.dt, every, progress)?
        }
        Config::Delta(c) if c.backend == DeltaBackend::Reduced => {
            let (cols, wall, freqs) = reduced::simulate(c, progress)?;
            extra.insert("backend".into(), "reduced".into());
            extra.insert("reduced_mode_frequencies_hz".into(), freqs.into());
            (cols, wall)
        }
        Config::Delta(c) => {
            let mut s = delta::build(c, &mut world)?;
            let r = runner::run(&mut world, &mut s, duration, numerics.dt, every, progress)?;
            extra.insert("max_loop_error_m".into(), s.max_loop_error().into());
            extra.insert(
                "max_platform_rotation_rad".into(),
                s.max_platform_rotation().into(),
            );
            r
        }
    };
    let omega1 = link.clamped_free_omega(0);
    let h = numerics.dt / numerics.substeps as f64;
    let mut meta = serde_json::json!({
        "generator": concat!("flexkin-sim ", env!("CARGO_PKG_VERSION")),
        "scenario": config.scenario(),
        "config": config,
        "derived": {
            "ei_n_m2": link.ei(),
            "rho_a_kg_per_m": link.rho_a(),
            "segment_pitch_m": layout.pitch,
            "spring_stiffness_n_m_per_rad": layout.k,
            "joint_damping_n_m_s_per_rad": layout.c,
            "stiffness_proportional_beta_s": layout.beta(),
            "clamped_free_f1_hz": omega1 / std::f64::consts::TAU,
            "clamped_free_f2_hz": link.clamped_free_omega(1) / std::f64::consts::TAU,
            "damping_zeta1_set": zeta1,
            "numerical_zeta1": omega1 * h / 2.0,
            "numerical_zeta_per_hz": std::f64::consts::PI * h,
            "total_zeta1": zeta1 + omega1 * h / 2.0,
            "steps": (duration / numerics.dt).round(),
            "record_every_steps": every,
            "gravity_m_s2": if scenario_gravity(config) { GRAVITY } else { 0.0 },
            "rate_method": "rates and accelerations at the sample time by fourth-order central differences over two integrator steps each side: of the positions (rapier, whose velocities lag its positions) or, for the acceleration, of the state's rates (reduced); one-sided second order at the first two samples",
        },
        "wall_time_s": wall,
        "wall_time_per_simulated_s": wall / duration,
    });
    if let Some(d) = meta.get_mut("derived").and_then(|d| d.as_object_mut()) {
        d.extend(extra);
    }
    Ok(Record {
        columns,
        metadata: meta,
    })
}

fn scenario_gravity(c: &Config) -> bool {
    match c {
        Config::Cantilever(c) => c.gravity,
        Config::Hub(c) => c.gravity,
        Config::Delta(c) => c.gravity,
    }
}

/// The record's metadata without the wall-time fields, the only ones that differ between two runs
/// of the same config (for determinism checks).
pub fn metadata_without_timing(record: &Record) -> serde_json::Value {
    let mut m = record.metadata.clone();
    if let Some(o) = m.as_object_mut() {
        o.remove("wall_time_s");
        o.remove("wall_time_per_simulated_s");
    }
    m
}
