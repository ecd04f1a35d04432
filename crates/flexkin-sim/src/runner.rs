//! The time-stepping loop shared by every scenario: steps rapier, samples the state at the
//! recording rate and centres each sample's rates and accelerations on its time.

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

/// Where a [`Stepper`]'s recorded rates come from. Either way the runner centres the recorded
/// rates and accelerations on the sample's time with fourth-order differences over two steps
/// each side (truncation `(ω dt)⁴/30`; lower-order stencils at the run's first two samples), sampling the model at those steps and stepping it
/// twice past the end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RateStamp {
    /// The state's velocities are the time derivatives of its positions at its time (the
    /// reduced model's RK4 state): the rate is the state's, the acceleration the rate's
    /// difference.
    AtSample,
    /// Rate and acceleration from the positions' own differences (rapier). Rapier's velocities
    /// are not the derivatives of its positions: a kinematic joint's velocity is the mean over
    /// the step (half a step behind), a free one's that of the last substep, and the
    /// loop-closure solve moves positions with velocities it then discards, so on the paper run
    /// the tip-deflection velocity differs from the derivative of the tip deflection by 10 % of
    /// the maximum rate (`tests/sim/recorded_rates.rs`; crates/flexkin-sim/README.md,
    /// "Recorded rates"). The positions are the trajectory; the rates recorded are its
    /// derivatives. (The second difference amplifies the positions' step-to-step jitter by
    /// `64/12dt²`; on the paper run the recorded acceleration agrees with the recorded rate's
    /// own difference to 1.3–4.6 % of its maximum, `tests/sim/recorded_rates.rs`.)
    FromPositions,
}

/// Steps each side of a sample the derivative stencils use.
const HALF_WIDTH: u64 = 2;

/// A time-stepped model the runner can record: the rapier world with its scenario, or the
/// reduced-order Delta.
pub(crate) trait Stepper {
    /// Writes every `Kind::State` column of the current state at time `t` into `row`.
    fn sample(&mut self, t: f64, row: &mut [f64]) -> Result<(), SimError>;
    /// Advances the state from `t` to `t + dt`.
    fn advance(&mut self, t: f64, dt: f64) -> Result<(), SimError>;
    /// When the sampled velocities are valid.
    fn rate_stamp(&self) -> RateStamp;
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

    fn rate_stamp(&self) -> RateStamp {
        RateStamp::FromPositions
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
/// steps, each sample's rates and accelerations centred on its time ([`RateStamp`]).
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
    let stamp = model.rate_stamp();
    let w = HALF_WIDTH;
    let mut data: Vec<Vec<f64>> = vec![Vec::with_capacity((steps / every + 1) as usize); ncol];
    let mut row = vec![0.0; ncol];
    // The rows of the last 2w + 1 steps (`None`: not sampled, no sample near it).
    let mut window: std::collections::VecDeque<Option<Vec<f64>>> =
        std::collections::VecDeque::with_capacity(2 * w as usize + 1);
    let is_sample = |s: u64| s <= steps && s.is_multiple_of(every);
    let start = Instant::now();
    let report_every = (steps / 200).max(1);
    // Also at least every 0.1 s of wall time, so that a caller checking for Ctrl-C in the
    // callback (the Python binding does) stops a long run within about that.
    let mut last_report = Instant::now();
    for k in 0..=steps + w {
        let t = k as f64 * dt;
        let near = (k.saturating_sub(w)..=k + w).any(is_sample);
        let sampled = if near {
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
            Some(row.clone())
        } else {
            None
        };
        if window.len() == 2 * w as usize + 1 {
            window.pop_front();
        }
        window.push_back(sampled);
        // The sample w steps back now has its neighbours.
        if k >= w && is_sample(k - w) {
            let s = k - w;
            // window[j] holds step k − (len − 1) + j; the sample sits at index len − 1 − w.
            let len = window.len();
            let at = |d: i64| -> Option<&[f64]> {
                let j = (len - 1 - w as usize) as i64 + d;
                if j < 0 || s as i64 + d < 0 {
                    None
                } else {
                    window.get(j as usize).and_then(|r| r.as_deref())
                }
            };
            let mut r = at(0).expect("a sample is sampled").to_vec();
            centre_rates(&specs, stamp, &mut r, &at, dt);
            for (c, v) in data.iter_mut().zip(&r) {
                c.push(*v);
            }
        }
        if k == steps + w {
            break;
        }
        model.advance(t, dt)?;
        if k % report_every == 0 || last_report.elapsed().as_secs_f64() >= 0.1 {
            last_report = Instant::now();
            if !progress(Progress {
                t: (t + dt).min(duration),
                duration,
            }) {
                return Err(SimError::Cancelled);
            }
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

/// Writes the rates and accelerations of the recorded row `out` of a sample from its
/// neighbours `at(d)`, the rows `d` steps away (`None` before the run's start) ([`RateStamp`]).
/// Every acceleration column follows its rate column, which follows its position column
/// ([`crate::record::Columns::push_with_derivatives`]).
pub(crate) fn centre_rates<'a>(
    specs: &[ColumnSpec],
    stamp: RateStamp,
    out: &mut [f64],
    at: &dyn Fn(i64) -> Option<&'a [f64]>,
    dt: f64,
) {
    let rows: [Option<&[f64]>; 5] = [at(-2), at(-1), at(0), at(1), at(2)];
    // d/dt of column c at the sample: fourth-order central, else second-order central, else
    // second-order one-sided forward.
    let d1 = |c: usize| -> f64 {
        match rows {
            [Some(m2), Some(m1), _, Some(p1), Some(p2)] => {
                (-p2[c] + 8.0 * p1[c] - 8.0 * m1[c] + m2[c]) / (12.0 * dt)
            }
            [_, Some(m1), _, Some(p1), _] => (p1[c] - m1[c]) / (2.0 * dt),
            [_, _, Some(z), Some(p1), Some(p2)] => (-3.0 * z[c] + 4.0 * p1[c] - p2[c]) / (2.0 * dt),
            _ => 0.0,
        }
    };
    let d2 = |c: usize| -> f64 {
        match rows {
            [Some(m2), Some(m1), Some(z), Some(p1), Some(p2)] => {
                (-p2[c] + 16.0 * p1[c] - 30.0 * z[c] + 16.0 * m1[c] - m2[c]) / (12.0 * dt * dt)
            }
            [_, Some(m1), Some(z), Some(p1), _] => (p1[c] - 2.0 * z[c] + m1[c]) / (dt * dt),
            [_, _, Some(z), Some(p1), Some(p2)] => (z[c] - 2.0 * p1[c] + p2[c]) / (dt * dt),
            _ => 0.0,
        }
    };
    for (i, s) in specs.iter().enumerate() {
        if let Kind::Acc(of) = s.kind {
            match stamp {
                RateStamp::AtSample => out[i] = d1(of),
                RateStamp::FromPositions => {
                    out[of] = d1(of - 1);
                    out[i] = d2(of - 1);
                }
            }
        }
    }
    // The IMU columns, from the centred rates and accelerations.
    let rv = |out: &[f64], rot: &[usize; 3], d: usize| {
        crate::glam::DVec3::new(out[rot[0] + d], out[rot[1] + d], out[rot[2] + d])
    };
    for (i, s) in specs.iter().enumerate() {
        match s.kind {
            Kind::BodyRate { rot, axis } => {
                out[i] = crate::geometry::body_rate(rv(out, &rot, 0), rv(out, &rot, 1))[axis];
            }
            Kind::SpecificForce {
                rot,
                acc,
                gravity,
                axis,
            } => {
                let a = crate::glam::DVec3::new(out[acc[0]], out[acc[1]], out[acc[2]]);
                let r = crate::glam::DQuat::from_scaled_axis(rv(out, &rot, 0));
                let f = r.inverse() * (a + crate::glam::DVec3::new(0.0, 0.0, gravity));
                out[i] = f[axis];
            }
            Kind::State | Kind::Acc(_) => {}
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
