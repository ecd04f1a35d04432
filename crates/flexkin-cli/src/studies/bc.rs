//! Boundary conditions and tip mass of the sensor's link model on the headline run: six
//! boundary-condition sets without and with the platform's share of mass at the tip, and the
//! least-squares gain fitted to the truth (the best any constant-gain, one-input sensor can do).

use std::fmt::Write;

use crate::plan::{Options, PAPER, Run, headline_run};
use crate::studies::study::{Context, Study, StudyOutput};
use crate::summary::{BcPart, Part};
use flexkin_eval::evaluation::{
    DeltaEvaluation, LinkErrors, LinkModelChoice, StudyError, apply_gain, delta_series,
    evaluate_delta, fitted_gain, link_errors, worst,
};

/// The boundary-condition sets of the table, by the core crate's names.
pub const BOUNDARIES: [&str; 6] = [
    "clamped-free",
    "clamped-pinned",
    "pinned-pinned",
    "pinned-free",
    "free-free",
    "clamped-clamped",
];

/// The boundary-condition / tip-mass study.
pub struct BoundaryStudy;

impl Study for BoundaryStudy {
    fn name(&self) -> &'static str {
        "bc"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        vec![headline_run(opts, true)]
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        evaluate(ctx).unwrap_or_else(|e| StudyOutput::failed("boundary-condition study", e))
    }
}

fn deflection(l: &LinkErrors) -> f64 {
    l.tip_deflection.relative_error
}

fn rate(l: &LinkErrors) -> f64 {
    l.tip_deflection_rate.relative_error
}

fn acc(l: &LinkErrors) -> f64 {
    l.tip_deflection_acc.relative_error
}

fn evaluate(ctx: &Context<'_>) -> Result<StudyOutput, StudyError> {
    let rec = ctx.record(PAPER)?;
    let cfg = ctx.headline_config(true);
    let tip_mass = cfg.geometry.platform_mass / 3.0;
    let mut rows = Vec::new();
    let mut report = String::new();
    let _ = writeln!(
        report,
        "\nBoundary conditions and tip mass (same run; modes seen from the root tangent; tip mass = m_p/3 = {tip_mass:.4} kg):"
    );
    let _ = writeln!(
        report,
        "  {:<30} {:>9} {:>9}   {:>9} {:>9} {:>9}   {:>9}",
        "model", "g [m/rad]", "f1 [Hz]", "defl %", "vel %", "acc %", "TCP %"
    );
    for bc in BOUNDARIES {
        for m in [0.0, tip_mass] {
            let choice = LinkModelChoice::new(bc, m);
            match evaluate_delta(rec, &cfg, &choice) {
                Ok(ev) => {
                    let _ = writeln!(
                        report,
                        "  {:<30} {:>9.5} {:>9.3}   {:>9.3} {:>9.3} {:>9.3}   {:>9.4}",
                        choice.label,
                        ev.gain + 0.0,
                        ev.f1_hz,
                        100.0 * worst(&ev.links, deflection),
                        100.0 * worst(&ev.links, rate),
                        100.0 * worst(&ev.links, acc),
                        100.0 * ev.tcp.max_relative()
                    );
                    rows.push(ev);
                }
                Err(e) => {
                    let _ = writeln!(report, "  {:<30} not usable: {e}", choice.label);
                    rows.push(DeltaEvaluation::unusable(&choice, &e));
                }
            }
        }
    }
    let series = delta_series(rec)?;
    let fitted: Vec<f64> = series.iter().map(fitted_gain).collect();
    let fitted_errors: Vec<LinkErrors> = series
        .iter()
        .zip(&fitted)
        .map(|(s, &g)| link_errors(&apply_gain(g, &s.slope), &s.deflection))
        .collect::<Result<_, _>>()?;
    let _ = writeln!(
        report,
        "  {:<30} {:>9} {:>9}   {:>9.3} {:>9.3} {:>9.3}   (least-squares gain per link fitted to the truth: {})",
        "best constant gain (fitted)",
        "-",
        "-",
        100.0 * worst(&fitted_errors, deflection),
        100.0 * worst(&fitted_errors, rate),
        100.0 * worst(&fitted_errors, acc),
        fitted
            .iter()
            .map(|g| format!("{g:.5}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let best = rows
        .iter()
        .filter(|r| r.gain.is_finite())
        .min_by(|a, b| {
            let (ka, kb) = (worst(&a.links, deflection), worst(&b.links, deflection));
            if (ka - kb).abs() <= 1e-9 * ka.abs().max(kb.abs()) {
                std::cmp::Ordering::Equal
            } else {
                ka.total_cmp(&kb)
            }
        })
        .map(|r| r.model.label.clone());
    let _ = writeln!(
        report,
        "  best model by tip-deflection error: {}; the headline keeps the paper's clamped-free choice",
        best.as_deref().unwrap_or("none")
    );
    Ok(StudyOutput {
        parts: vec![Part::Bc(BcPart {
            rows,
            best_model: best,
            fitted_gain: fitted,
            fitted_gain_errors: fitted_errors,
        })],
        report,
        ..StudyOutput::default()
    })
}
