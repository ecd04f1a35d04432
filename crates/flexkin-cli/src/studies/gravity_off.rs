//! The headline with gravity off: the same excitation and sensor; without gravity's static sag
//! only the motion bends the links. Writes `gravity_off/simulation.{csv,json}`.

use std::fmt::Write;

use crate::plan::{GRAVITY_OFF, Options, Run, headline_run};
use crate::studies::files::save_run;
use crate::studies::report::{link_rows, tcp_rows};
use crate::studies::study::{Context, Study, StudyOutput};
use crate::summary::{GravityOffPart, Part};
use flexkin_eval::evaluation::{LinkModelChoice, StudyError, evaluate_delta, kinematic_floor};

/// The gravity-off study.
pub struct GravityOffStudy;

impl Study for GravityOffStudy {
    fn name(&self) -> &'static str {
        "gravity-off"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        vec![headline_run(opts, false)]
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        evaluate(ctx).unwrap_or_else(|e| StudyOutput::failed("gravity off", e))
    }
}

fn evaluate(ctx: &Context<'_>) -> Result<StudyOutput, StudyError> {
    let rec = ctx.record(GRAVITY_OFF)?;
    let cfg = ctx.headline_config(false);
    let ev = evaluate_delta(rec, &cfg, &LinkModelChoice::paper())?;
    let mut report = String::new();
    let _ = writeln!(report, "\nGravity off, same excitation:");
    link_rows(&mut report, "no gravity", &ev.links);
    tcp_rows(&mut report, "no gravity", &ev.tcp);
    save_run(&ctx.opts.out.join("gravity_off"), "simulation", rec)?;
    let kinematics = kinematic_floor(rec, &cfg)?;
    Ok(StudyOutput {
        parts: vec![Part::GravityOff(GravityOffPart {
            evaluation: ev,
            kinematics,
        })],
        report,
        ..StudyOutput::default()
    })
}
