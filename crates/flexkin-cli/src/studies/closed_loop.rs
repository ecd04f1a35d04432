//! The closed-loop sensor (`flexkin::closed_loop`) on the headline runs, gravity on and off:
//! every variant ([`VARIANTS`]) from exact joint readings, the attribution of A1's error to the
//! second mode, and each encoder resolution of the options through the Savitzky–Golay
//! differentiator (aligned and real time).

use std::fmt::Write;

use flexkin_sim::{DeltaConfig, Record};

use crate::plan::{GRAVITY_OFF, Options, PAPER, Run, headline_run};
use crate::studies::study::{Context, Study, StudyOutput};
use crate::summary::{ClosedLoopEncoderRow, ClosedLoopPart, ClosedLoopRun, Part};
use flexkin_eval::closed_loop::{
    A1_WITHOUT_MODE_2, SG_ORDER, VARIANTS, encoder_inputs, evaluate, exact_inputs, quality_rows,
    report_rows, second_mode_removed,
};
use flexkin_eval::evaluation::StudyError;

/// The closed-loop study.
pub struct ClosedLoopStudy;

impl Study for ClosedLoopStudy {
    fn name(&self) -> &'static str {
        "closed-loop"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        vec![headline_run(opts, true), headline_run(opts, false)]
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        let mut report = String::new();
        let _ = writeln!(
            report,
            "\nClosed-loop sensor (flexkin::closed_loop): loop closure eq. 41 with pinned-pinned link modes, \
             platform pose (tilt included) solved from the joint readings; gravity on, same run. Variants: {}",
            VARIANTS
                .iter()
                .map(|v| format!("{} = {} mode(s), {}", v.label, v.modes, v.measured))
                .collect::<Vec<_>>()
                .join("; ")
        );
        let mut failures = Vec::new();
        let counts = &ctx.opts.closed_loop_counts;
        let gravity_on = ctx
            .record(PAPER)
            .and_then(|rec| study(rec, &ctx.headline_config(true), counts, &mut report))
            .map_err(|e| failures.push(format!("closed-loop sensor (gravity on): {e}")))
            .ok();
        let gravity_off = ctx
            .record(GRAVITY_OFF)
            .and_then(|rec| {
                let _ = writeln!(report, "\nClosed-loop sensor, gravity off:");
                study(rec, &ctx.headline_config(false), counts, &mut report)
            })
            .map_err(|e| failures.push(format!("closed-loop sensor (gravity off): {e}")))
            .ok();
        StudyOutput {
            parts: vec![Part::ClosedLoop(ClosedLoopPart {
                gravity_on,
                gravity_off,
            })],
            report,
            failures,
            fatal: None,
        }
    }
}

/// The whole study on one record: exact inputs, then each encoder resolution in `counts`
/// (aligned and real time). Appends the report.
pub fn study(
    rec: &Record,
    cfg: &DeltaConfig,
    counts: &[u64],
    out: &mut String,
) -> Result<ClosedLoopRun, StudyError> {
    let (inp, tr) = exact_inputs(rec)?;
    let exact = VARIANTS
        .iter()
        .map(|v| evaluate(cfg, *v, &inp, &tr))
        .collect::<Result<Vec<_>, _>>()?;
    let _ = writeln!(out, "  exact joint angles, rates and accelerations:");
    report_rows(out, &exact);
    quality_rows(out, &exact);
    // Attribution: how much of A1's error the second mode causes.
    let removed = evaluate(
        cfg,
        A1_WITHOUT_MODE_2,
        &second_mode_removed(cfg, &inp)?,
        &tr,
    )?;
    let _ = writeln!(
        out,
        "  attribution (not a sensor) {}: {}; what is left of A1's error is what one mode cannot represent:",
        A1_WITHOUT_MODE_2.label, A1_WITHOUT_MODE_2.measured
    );
    report_rows(out, std::slice::from_ref(&removed));
    let mut encoders = Vec::new();
    for &c in counts {
        // Centred fit compared at its own time stamp; then what a controller gets now, from the
        // centred fit (3 ms old) and from the undelayed endpoint fit (noisier).
        for (lag, aligned) in [(3, true), (3, false), (0, false)] {
            let (inp, tr, delay) = encoder_inputs(rec, c, cfg.sample_rate, lag, aligned)?;
            let rows = VARIANTS
                .iter()
                .map(|v| evaluate(cfg, *v, &inp, &tr))
                .collect::<Result<Vec<_>, _>>()?;
            let _ = writeln!(
                out,
                "  encoders 2^{:.0} counts/rev on every joint, {} Hz, Savitzky–Golay 7/{SG_ORDER}/lag {lag} (delay {:.1} ms), {}:",
                (c as f64).log2(),
                cfg.sample_rate,
                1e3 * delay,
                if aligned {
                    "aligned (vs the truth at the filter's time stamp)"
                } else {
                    "real time (vs the truth now)"
                }
            );
            report_rows(out, &rows);
            quality_rows(out, &rows);
            encoders.push(ClosedLoopEncoderRow {
                counts_per_rev: c,
                lag_samples: lag,
                aligned,
                delay_s: delay,
                variants: rows,
            });
        }
    }
    Ok(ClosedLoopRun {
        exact,
        a1_without_mode_2: removed,
        encoders,
    })
}
