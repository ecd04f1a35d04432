//! The amplitude × frequency sweep: every motor `A sin(2π f_k t)`, `f_k = f·(1, 0.75, 1.2)`, the
//! paper's sensor per run; worst link and TCP against `f / f1`. Writes `sweep.csv` and three SVG
//! plots. A point whose reference left its working pose (platform turned over,
//! [`TURNED_OVER_RAD`]) is kept in the summary but flagged, and left out of the plots.

use std::fmt::Write;
use std::path::Path;

use flexkin_sim::Config;

use crate::plan::{Options, Run, delta_config, sweep_motors};
use crate::plot::{Series, line_plot};
use crate::studies::files::write_atomic;
use crate::studies::study::{Context, Study, StudyOutput};
use crate::summary::{Part, SweepRow, SweepSingular};
use flexkin_eval::evaluation::{
    LinkModelChoice, StudyError, TURNED_OVER_RAD, design, evaluate_delta, peak_platform_rotation,
    worst,
};

/// The sweep study.
pub struct SweepStudy;

/// The sweep's points (amplitude rad, motor-1 frequency Hz), amplitude-major.
fn points(opts: &Options) -> Vec<(f64, f64)> {
    let mut p = Vec::new();
    for &a in &opts.sweep_amplitudes {
        for &f in &opts.sweep_frequencies {
            p.push((a, f));
        }
    }
    p
}

fn key(a: f64, f: f64) -> String {
    format!("sweep/{a:?}/{f:?}")
}

fn config(opts: &Options, a: f64, f: f64) -> flexkin_sim::DeltaConfig {
    delta_config(opts, opts.sweep_duration, true, Some(sweep_motors(a, f)))
}

impl Study for SweepStudy {
    fn name(&self) -> &'static str {
        "sweep"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        points(opts)
            .into_iter()
            .map(|(a, f)| Run {
                key: key(a, f),
                config: Config::Delta(config(opts, a, f)),
            })
            .collect()
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        evaluate(ctx).unwrap_or_else(|e| StudyOutput::failed("sweep", e))
    }
}

fn evaluate(ctx: &Context<'_>) -> Result<StudyOutput, StudyError> {
    let opts = ctx.opts;
    let model = LinkModelChoice::paper();
    let f1 = design(&ctx.headline_config(true).link, &model)?.f1_hz;
    let mut s = StudyOutput::default();
    let mut rows = Vec::new();
    let mut singular = Vec::new();
    let _ = writeln!(
        s.report,
        "\nSweep: every motor A sin(2π f_k t), f_k = f·(1, 0.75, 1.2), {} s each; worst link, % (f1 = {f1:.3} Hz, the model's):",
        opts.sweep_duration
    );
    let _ = writeln!(
        s.report,
        "  {:>6} {:>6} {:>7}   {:>9} {:>9} {:>9}   {:>9}",
        "A rad", "f Hz", "f/f1", "defl %", "vel %", "acc %", "TCP %"
    );
    for (a, f) in points(opts) {
        let r = ctx
            .record(&key(a, f))
            .and_then(|rec| evaluate_delta(rec, &config(opts, a, f), &model));
        match r {
            Ok(ev) => {
                let tilt = ctx.record(&key(a, f)).ok().and_then(peak_platform_rotation);
                let row = SweepRow {
                    amplitude: a,
                    frequency_hz: f,
                    f_over_f1: f / f1,
                    tip_deflection: worst(&ev.links, |l| l.tip_deflection.relative_error),
                    tip_deflection_rate: worst(&ev.links, |l| l.tip_deflection_rate.relative_error),
                    tip_deflection_acc: worst(&ev.links, |l| l.tip_deflection_acc.relative_error),
                    tcp: ev.tcp.max_relative(),
                    links: ev.links,
                    tcp_axes: ev.tcp,
                    max_platform_rotation_rad: tilt,
                    reference_valid: tilt.is_none_or(|t| t <= TURNED_OVER_RAD),
                };
                let flag = if row.reference_valid {
                    String::new()
                } else {
                    format!(
                        "   not valid: the reference's platform turned over (peak rotation {:.2} rad > {TURNED_OVER_RAD} rad; loop singularity)",
                        tilt.unwrap_or(f64::NAN)
                    )
                };
                let _ = writeln!(
                    s.report,
                    "  {:>6.2} {:>6.2} {:>7.3}   {:>9.3} {:>9.3} {:>9.3}   {:>9.4}{flag}",
                    a,
                    f,
                    row.f_over_f1,
                    100.0 * row.tip_deflection,
                    100.0 * row.tip_deflection_rate,
                    100.0 * row.tip_deflection_acc,
                    100.0 * row.tcp
                );
                rows.push(row);
            }
            Err(e) => match ctx.singular_stop(&key(a, f)) {
                // The robot left its working pose: a property of this point, not a failure.
                Some(reason) => {
                    let _ = writeln!(
                        s.report,
                        "  {a:>6.2} {f:>6.2}   not valid: the reference stopped at the loop's constraint singularity ({reason})"
                    );
                    singular.push(SweepSingular {
                        amplitude: a,
                        frequency_hz: f,
                        reason: reason.to_string(),
                    });
                }
                None => s
                    .failures
                    .push(format!("sweep A = {a} rad, f = {f} Hz: {e}")),
            },
        }
    }
    write_sweep(&opts.out, &rows, &opts.sweep_amplitudes)?;
    s.parts.push(Part::Sweep(rows, singular));
    Ok(s)
}

/// `sweep.csv` and the three plots of the worst-link errors against `f / f1`.
fn write_sweep(out: &Path, rows: &[SweepRow], amplitudes: &[f64]) -> Result<(), StudyError> {
    let mut csv = String::from(
        "amplitude_rad,frequency_hz,f_over_f1,tip_deflection_rel,tip_deflection_rate_rel,tip_deflection_acc_rel,tcp_rel,reference_valid\n",
    );
    let num = |x: f64| serde_json::Value::from(x).to_string();
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{}",
            num(r.amplitude),
            num(r.frequency_hz),
            num(r.f_over_f1),
            num(r.tip_deflection),
            num(r.tip_deflection_rate),
            num(r.tip_deflection_acc),
            num(r.tcp),
            r.reference_valid
        );
    }
    write_atomic(&out.join("sweep.csv"), &csv)?;
    type Pick = fn(&SweepRow) -> f64;
    let plots: [(Pick, &str, &str); 3] = [
        (
            |r| r.tip_deflection,
            "sweep_deflection.svg",
            "tip deflection error",
        ),
        (
            |r| r.tip_deflection_rate,
            "sweep_velocity.svg",
            "tip deflection velocity error",
        ),
        (
            |r| r.tip_deflection_acc,
            "sweep_acceleration.svg",
            "tip deflection acceleration error",
        ),
    ];
    for (pick, name, title) in plots {
        let series: Vec<Series> = amplitudes
            .iter()
            .map(|&a| Series {
                label: format!("A = {a} rad"),
                points: rows
                    .iter()
                    .filter(|r| r.amplitude == a && r.reference_valid)
                    .filter(|r| r.f_over_f1.is_finite() && pick(r).is_finite())
                    .map(|r| (r.f_over_f1, 100.0 * pick(r)))
                    .collect(),
            })
            .collect();
        let svg = line_plot(
            &format!("Virtual sensor: worst-link {title} vs excitation frequency"),
            "f / f1 (motor-1 frequency over the model's first natural frequency)",
            "max |error| / max |truth|  [%]",
            &series,
        );
        write_atomic(&out.join(name), &svg)?;
    }
    Ok(())
}
