//! The time-stepping loop shared by every scenario: steps rapier, samples the state at the
//! recording rate and forms accelerations from the velocity change over one step.

use std::time::Instant;

use rapier3d_f64::prelude::*;

use crate::error::SimError;
use crate::record::{Column, ColumnSpec, Kind};

/// Progress report passed to the callback.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    /// Simulated time reached, s.
    pub t: f64,
    /// Total simulated time, s.
    pub duration: f64,
}

/// What the runner needs from a scenario.
pub(crate) trait Scenario {
    /// The recorded columns (first must be `t`).
    fn columns(&self) -> Vec<ColumnSpec>;
    /// Called before each step from time `t` to `t + dt`: prescribed motions, loads.
    fn before_step(&mut self, world: &mut PhysicsWorld, t: f64, dt: f64);
    /// Writes every `Kind::State` column of the current state at time `t` into `row`
    /// (`Kind::Acc` entries are filled by the runner).
    fn measure(&mut self, world: &PhysicsWorld, t: f64, row: &mut [f64]);
}

/// A time-stepped model the runner can record: the rapier world with its scenario, or the
/// reduced-order Delta.
pub(crate) trait Stepper {
    /// Writes every `Kind::State` column of the current state at time `t` into `row`.
    fn sample(&mut self, t: f64, row: &mut [f64]) -> Result<(), SimError>;
    /// Advances the state from `t` to `t + dt`.
    fn advance(&mut self, t: f64, dt: f64) -> Result<(), SimError>;
}

/// A rapier world driven by its scenario.
struct RapierStepper<'a> {
    world: &'a mut PhysicsWorld,
    scenario: &'a mut dyn Scenario,
}

impl Stepper for RapierStepper<'_> {
    fn sample(&mut self, t: f64, row: &mut [f64]) -> Result<(), SimError> {
        self.scenario.measure(self.world, t, row);
        Ok(())
    }

    fn advance(&mut self, t: f64, dt: f64) -> Result<(), SimError> {
        self.scenario.before_step(self.world, t, dt);
        self.world.step();
        Ok(())
    }
}

/// Runs `scenario` for `duration` s with step `dt`, recording every `every` steps.
pub(crate) fn run(
    world: &mut PhysicsWorld,
    scenario: &mut dyn Scenario,
    duration: f64,
    dt: f64,
    every: u64,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<(Vec<Column>, f64), SimError> {
    let specs = scenario.columns();
    let mut stepper = RapierStepper { world, scenario };
    run_stepper(&mut stepper, specs, duration, dt, every, progress)
}

/// Runs `model` for `duration` s with step `dt`, recording the columns `specs` every `every`
/// steps (accelerations: the change of the rate over the last step).
pub(crate) fn run_stepper(
    model: &mut dyn Stepper,
    specs: Vec<ColumnSpec>,
    duration: f64,
    dt: f64,
    every: u64,
    progress: &mut dyn FnMut(Progress) -> bool,
) -> Result<(Vec<Column>, f64), SimError> {
    let ncol = specs.len();
    let steps = (duration / dt).round() as u64;
    let mut data: Vec<Vec<f64>> = vec![Vec::with_capacity((steps / every + 1) as usize); ncol];
    let mut prev = vec![0.0; ncol];
    let mut row = vec![0.0; ncol];
    let mut first_row: Option<Vec<f64>> = None;
    let start = Instant::now();
    let report_every = (steps / 200).max(1);
    // Also at least every 0.1 s of wall time, so that a caller checking for Ctrl-C in the
    // callback (the Python binding does) stops a long run within about that.
    let mut last_report = Instant::now();
    for k in 0..=steps {
        let t = k as f64 * dt;
        let sample = k % every == 0;
        let needed = sample || (k + 1) % every == 0 || k == 1;
        if needed {
            model.sample(t, &mut row)?;
            if let Some(bad) = row
                .iter()
                .zip(&specs)
                .find(|(v, s)| matches!(s.kind, Kind::State) && !v.is_finite())
            {
                return Err(SimError::Diverged {
                    t,
                    what: bad.1.name.clone(),
                });
            }
            if k == 1
                && let Some(mut r0) = first_row.take()
            {
                fill_acc(&specs, &mut r0, &prev, &row, dt);
                for (c, v) in data.iter_mut().zip(&r0) {
                    c.push(*v);
                }
            }
            if sample {
                if k == 0 {
                    first_row = Some(row.clone());
                } else {
                    let mut r = row.clone();
                    fill_acc(&specs, &mut r, &prev, &row, dt);
                    for (c, v) in data.iter_mut().zip(&r) {
                        c.push(*v);
                    }
                }
            }
            prev.copy_from_slice(&row);
        }
        if k == steps {
            break;
        }
        model.advance(t, dt)?;
        if k % report_every == 0 || last_report.elapsed().as_secs_f64() >= 0.1 {
            last_report = Instant::now();
            if !progress(Progress {
                t: t + dt,
                duration,
            }) {
                return Err(SimError::Cancelled);
            }
        }
    }
    if let Some(mut r0) = first_row.take() {
        // a run of a single step or less: no step to difference over
        for s in specs.iter().enumerate() {
            if matches!(s.1.kind, Kind::Acc(_)) {
                r0[s.0] = 0.0;
            }
        }
        for (c, v) in data.iter_mut().zip(&r0) {
            c.push(*v);
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let cols = specs
        .into_iter()
        .zip(data)
        .map(|(s, d)| Column {
            name: s.name,
            unit: s.unit,
            description: s.description,
            data: d,
        })
        .collect();
    Ok((cols, wall))
}

/// Fills every `Kind::Acc` entry of `out` with the change of its rate from `before` to `after`
/// over `dt`.
pub(crate) fn fill_acc(
    specs: &[ColumnSpec],
    out: &mut [f64],
    before: &[f64],
    after: &[f64],
    dt: f64,
) {
    for (i, s) in specs.iter().enumerate() {
        if let Kind::Acc(of) = s.kind {
            out[i] = (after[of] - before[of]) / dt;
        }
    }
}

/// Integration parameters for step `dt` with `substeps` solver iterations and
/// `pgs_iterations` constraint (impulse joint) iterations per substep.
pub(crate) fn integration_parameters(
    dt: f64,
    substeps: usize,
    pgs_iterations: usize,
) -> IntegrationParameters {
    IntegrationParameters {
        dt,
        num_solver_iterations: substeps,
        num_internal_pgs_iterations: pgs_iterations,
        ..IntegrationParameters::default()
    }
}
