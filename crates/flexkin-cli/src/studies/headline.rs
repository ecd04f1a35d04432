//! The paper's validation (§4): the Delta under the eq. 40 excitation, each link's root-tangent
//! tip slope fed to the virtual sensor of a 3-element clamped-free model (mode 1, paper eq. 39),
//! the TCP from the flexible DKP (eq. 42); beside it the TCP error of the kinematics alone.
//! Writes `paper/simulation.{csv,json}` and `paper/estimates.csv`.

use std::fmt::Write;

use crate::plan::{Options, PAPER, Run, headline_run};
use crate::studies::files::{save_run, write_atomic};
use crate::studies::report::{link_rows, tcp_line, tcp_rows};
use crate::studies::study::{Context, Study, StudyOutput};
use crate::summary::{EstimatorSettings, Part};
use flexkin_eval::evaluation::{DeltaEvaluation, StudyError, kinematic_floor};

/// What the paper's sensor reads, in words (`settings.estimator.input`).
const INPUT: &str =
    "root-tangent tip slope recorded by the simulator (l{i}_tip_slope and its rate/acc)";

/// The headline study (its failure fails the run).
pub struct HeadlineStudy;

impl Study for HeadlineStudy {
    fn name(&self) -> &'static str {
        "headline"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        vec![headline_run(opts, true)]
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        match evaluate(ctx) {
            Ok(s) => s,
            Err(e) => StudyOutput {
                fatal: Some(e),
                ..StudyOutput::default()
            },
        }
    }
}

fn evaluate(ctx: &Context<'_>) -> Result<StudyOutput, StudyError> {
    let rec = ctx
        .record(PAPER)
        .map_err(|e| StudyError(format!("headline simulation failed: {e}")))?;
    let cfg = ctx.headline_config(true);
    let headline = ctx.headline()?;
    let floor = kinematic_floor(rec, &cfg)?;
    let t = rec
        .get("t")
        .ok_or_else(|| StudyError("record has no t".into()))?;
    let dir = ctx.opts.out.join("paper");
    save_run(&dir, "simulation", rec)?;
    write_atomic(&dir.join("estimates.csv"), &estimates_csv(t, headline))?;

    let mut report = String::new();
    let _ = writeln!(
        report,
        "estimator: 3-element clamped-free model, mode 1, tip-slope input = the simulator's root-tangent tip slope \
         (the paper's idealised sensor), g = {:.5} m/rad, model f1 = {:.3} Hz",
        headline.gain, headline.f1_hz
    );
    let _ = writeln!(
        report,
        "\nHeadline (gravity on): max |error| of max |truth| → % ; TCP: % of range"
    );
    link_rows(&mut report, "paper", &headline.links);
    tcp_rows(&mut report, "paper", &headline.tcp);
    let _ = writeln!(
        report,
        "  kinematics alone: rigid FK TCP error x/y/z = {}; eq. 42 with the TRUE deflections = {}; max platform rotation {} rad",
        tcp_line(&floor.tcp_rigid_kinematics),
        tcp_line(&floor.tcp_with_true_deflections),
        floor
            .max_platform_rotation_rad
            .map_or("null".to_string(), |r| format!("{r:?}"))
    );
    let estimator = EstimatorSettings {
        model: headline.model.clone(),
        gain_m_per_rad: headline.gain,
        f1_hz: headline.f1_hz,
        input: INPUT.into(),
    };
    Ok(StudyOutput {
        parts: vec![
            Part::Headline(headline.clone()),
            Part::Kinematics(floor),
            Part::Reference(rec.metadata.clone(), estimator),
        ],
        report,
        ..StudyOutput::default()
    })
}

/// The headline's estimates beside the record's time: per link δ, δ̇, δ̈, then the TCP.
fn estimates_csv(t: &[f64], ev: &DeltaEvaluation) -> String {
    let mut s = String::from("t");
    for i in 1..=3 {
        for q in [
            "tip_deflection",
            "tip_deflection_rate",
            "tip_deflection_acc",
        ] {
            let _ = write!(s, ",l{i}_{q}_est");
        }
    }
    s.push_str(",tcp_x_est,tcp_y_est,tcp_z_est\n");
    for (k, tk) in t.iter().enumerate() {
        let _ = write!(s, "{tk:?}");
        for e in &ev.estimates {
            for q in e {
                let _ = write!(s, ",{:?}", q[k]);
            }
        }
        for axis in &ev.tcp_estimate {
            let _ = write!(s, ",{:?}", axis[k]);
        }
        s.push('\n');
    }
    s
}
