//! Accuracy of the closed-loop sensor under model mismatch: every arrangement
//! ([`flexkin_eval::closed_loop::VARIANTS`]) keeps the nominal model of the paper preset while the
//! reference robot differs — link bending stiffness `EI` ±10 %, lower-arm length ±0.5 mm,
//! platform mass (and inertia) ±20 %, or every encoder's zero offset by ±1 mrad (applied to the
//! nominal record's readings, no extra run). Same inputs (the simulator's exact joint angles,
//! rates and accelerations) and metrics as the closed-loop table, over the first
//! [`DURATION`] s of the paper's excitation (or the headline's duration if shorter); each run also reports what the sensor's self-checks
//! flagged (no run is stopped: failed cycles are held and counted).

use std::fmt::Write;

use flexkin_sim::{Config, DeltaConfig};

use crate::plan::{Options, Run, headline_config};
use crate::studies::study::{Context, Study, StudyOutput, pct_cell};
use crate::summary::{MismatchCase as Case, MismatchPart, MismatchRow as Row, Part};
use flexkin_eval::closed_loop::{
    LoopInputs, LoopTruth, VARIANTS, VariantErrors, evaluate, exact_inputs,
};
use flexkin_eval::evaluation::{LinkErrors, StudyError};

/// Simulated duration of each mismatch run, s (the first 3 s of the paper's 5 s excitation,
/// which keeps `reproduce` within minutes on 2 cores).
pub const DURATION: f64 = 3.0;

/// The robots of the study (reference configs differing from `nominal`, run for `duration` s)
/// with their cases, the nominal robot first (label `nominal`).
pub fn robots(nominal: &DeltaConfig, duration: f64) -> Vec<(Case, DeltaConfig)> {
    let mut out = Vec::new();
    let case = |label: &str, description: String| Case {
        label: label.into(),
        description,
        encoder_offset_rad: 0.0,
    };
    let mut base = nominal.clone();
    base.duration = duration;
    out.push((case("nominal", "the sensor's model".into()), base.clone()));
    for s in [1.1, 0.9] {
        let mut c = base.clone();
        c.link.youngs_modulus *= s;
        out.push((
            case(
                &format!("EI {:+.0} %", 100.0 * (s - 1.0)),
                format!("link E = {:.1} GPa", c.link.youngs_modulus / 1e9),
            ),
            c,
        ));
    }
    for d in [5e-4, -5e-4] {
        let mut c = base.clone();
        c.link.length += d;
        out.push((
            case(
                &format!("l_T {:+.1} mm", 1e3 * d),
                format!("lower arm {:.4} m", c.link.length),
            ),
            c,
        ));
    }
    for s in [1.2, 0.8] {
        let mut c = base.clone();
        c.geometry.platform_mass *= s;
        for v in &mut c.geometry.platform_inertia {
            *v *= s;
        }
        out.push((
            case(
                &format!("m_p {:+.0} %", 100.0 * (s - 1.0)),
                format!("platform mass and inertia ×{s}"),
            ),
            c,
        ));
    }
    out
}

/// The encoder-offset cases, fed from the nominal robot's record.
fn offset_cases() -> Vec<Case> {
    [1e-3, -1e-3]
        .into_iter()
        .map(|o: f64| Case {
            label: format!("zeros {:+.0} mrad", 1e3 * o),
            description:
                "every encoder (motor, platform joint, elbow, tip slope) reads this much high"
                    .into(),
            encoder_offset_rad: o,
        })
        .collect()
}

fn with_offset(inp: &LoopInputs, o: f64) -> LoopInputs {
    let mut out = inp.clone();
    for r in &mut out.value {
        for i in 0..3 {
            r.motor[i] += o;
            r.platform[i] += o;
            r.elbow[i] += o;
            r.tip_slope[i] += o;
        }
    }
    out
}

fn evaluate_all(
    nominal: &DeltaConfig,
    inp: &LoopInputs,
    truth: &LoopTruth,
) -> Result<Vec<VariantErrors>, StudyError> {
    VARIANTS
        .iter()
        .map(|v| evaluate(nominal, *v, inp, truth))
        .collect()
}

/// The model-mismatch study.
pub struct MismatchStudy;

/// The duration of every mismatch run with `opts`: [`DURATION`], or the headline's if shorter.
fn duration(opts: &Options) -> f64 {
    opts.duration.min(DURATION)
}

/// The run key of a mismatch case.
fn key(case: &Case) -> String {
    format!("mismatch/{}", case.label)
}

impl Study for MismatchStudy {
    fn name(&self) -> &'static str {
        "mismatch"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        robots(&headline_config(opts, true), duration(opts))
            .into_iter()
            .map(|(case, c)| Run {
                key: key(&case),
                config: Config::Delta(c),
            })
            .collect()
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        let mut report = String::new();
        match study(ctx, &mut report) {
            Ok(part) => StudyOutput {
                parts: vec![Part::Mismatch(part)],
                report,
                ..StudyOutput::default()
            },
            Err(e) => StudyOutput::failed("model-mismatch study", e),
        }
    }
}

/// The study: each robot's run (a failed one is reported and skipped), the offsets fed from the
/// nominal record. Appends the table to `out`.
fn study(ctx: &Context<'_>, out: &mut String) -> Result<MismatchPart, StudyError> {
    let nominal = &headline_config(ctx.opts, true);
    let duration = duration(ctx.opts);
    let cases = robots(nominal, duration);
    let mut rows = Vec::new();
    let mut failures = Vec::new();
    for (case, _) in &cases {
        match ctx.record(&key(case)) {
            Ok(rec) => {
                let (inp, tr) = exact_inputs(rec)?;
                if case.label == "nominal" {
                    for oc in offset_cases() {
                        let off = with_offset(&inp, oc.encoder_offset_rad);
                        rows.push(Row {
                            case: oc,
                            variants: evaluate_all(nominal, &off, &tr)?,
                        });
                    }
                }
                rows.push(Row {
                    case: case.clone(),
                    variants: evaluate_all(nominal, &inp, &tr)?,
                });
            }
            Err(e) => failures.push(format!("{}: {e}", case.label)),
        }
    }
    // Nominal first, then the robot cases, then the offsets.
    rows.sort_by_key(|r| {
        if r.case.label == "nominal" {
            0
        } else if r.case.encoder_offset_rad != 0.0 {
            2
        } else {
            1
        }
    });
    let _ = writeln!(
        out,
        "\nClosed-loop sensor under model mismatch: the sensor keeps the nominal model, the reference robot differs; \
         exact joint readings, first {duration} s of the paper excitation, gravity on. Per variant: worst link deflection / velocity / \
         acceleration % of max |truth|, worst TCP axis % of range, samples held / flagged ill-conditioned:"
    );
    let _ = write!(out, "  {:<16}", "case");
    for v in VARIANTS {
        let _ = write!(out, " {:>36}", v.label);
    }
    let _ = writeln!(out);
    for r in &rows {
        let _ = write!(out, "  {:<16}", r.case.label);
        for v in &r.variants {
            let worst =
                |f: &dyn Fn(&LinkErrors) -> f64| v.links.iter().map(f).fold(0.0f64, f64::max);
            let cell = format!(
                "{}/{}/{} {:.4} h{} i{}",
                pct_cell(worst(&|l| l.tip_deflection.relative_error), 2),
                pct_cell(worst(&|l| l.tip_deflection_rate.relative_error), 1),
                pct_cell(worst(&|l| l.tip_deflection_acc.relative_error), 1),
                100.0
                    * v.tcp
                        .iter()
                        .map(|a| a.relative_error)
                        .fold(0.0f64, f64::max),
                v.quality.held_total(),
                v.quality.ill_conditioned
            );
            let _ = write!(out, " {cell:>36}");
        }
        let _ = writeln!(out);
    }
    for f in &failures {
        let _ = writeln!(out, "  not run: {f}");
    }
    Ok(MismatchPart {
        duration_s: duration,
        inputs: "exact joint angles, rates and accelerations".into(),
        rows,
        failures,
    })
}
