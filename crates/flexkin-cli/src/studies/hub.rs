//! The hub-driven link (paper Fig. 2 setting), gravity on and off: gravity switched on at t = 0
//! on a straight link rings every mode; without it only the hub motion excites the link. Writes
//! `hub_gravity_{on,off}/simulation.{csv,json}`.

use std::fmt::Write;

use flexkin_sim::Config;

use crate::plan::{Options, Run, hub_config};
use crate::studies::files::save_run;
use crate::studies::report::link_rows;
use crate::studies::study::{Context, Study, StudyOutput};
use crate::summary::{HubRow, Part};
use flexkin_eval::evaluation::{
    LinkModelChoice, StudyError, apply_gain, design, link_errors, link_series,
};

/// The hub study.
pub struct HubStudy;

fn key(gravity: bool) -> String {
    format!("hub_gravity_{}", if gravity { "on" } else { "off" })
}

impl Study for HubStudy {
    fn name(&self) -> &'static str {
        "hub"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        [true, false]
            .map(|g| Run {
                key: key(g),
                config: Config::Hub(hub_config(opts.hub_duration, g)),
            })
            .to_vec()
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        let mut s = StudyOutput::default();
        let mut rows = Vec::new();
        for gravity in [true, false] {
            let grav = if gravity { "on" } else { "off" };
            match one(ctx, gravity, &mut s.report) {
                Ok(row) => rows.push(row),
                Err(e) => s.failures.push(format!("hub (gravity {grav}): {e}")),
            }
        }
        s.parts.push(Part::Hub(rows));
        s
    }
}

fn one(ctx: &Context<'_>, gravity: bool, report: &mut String) -> Result<HubRow, StudyError> {
    let cfg = hub_config(ctx.opts.hub_duration, gravity);
    let rec = ctx.record(&key(gravity))?;
    let designed = design(&cfg.link, &LinkModelChoice::paper())?;
    let s = link_series(rec, "")?;
    let ev = link_errors(&apply_gain(designed.gain, &s.slope), &s.deflection)?;
    save_run(&ctx.opts.out.join(key(gravity)), "simulation", rec)?;
    let _ = writeln!(
        report,
        "\nHub-driven link (paper Fig. 2 setting): clamped on a {} m hub, θ_hub = {} sin(2π·{} t), gravity {}, {} s, N = {}:",
        cfg.hub_radius,
        cfg.amplitude,
        cfg.frequency_hz,
        if gravity { "on" } else { "off" },
        cfg.duration,
        cfg.segments
    );
    link_rows(report, "hub", std::slice::from_ref(&ev));
    Ok(HubRow {
        config: cfg,
        gain: designed.gain,
        link: ev,
    })
}
