//! The reference's dynamic self-check in the main job: the d'Alembert quasi-static bound
//! (`flexkin_sim::validation`, `crates/flexkin-sim/README.md` "Validation of the dynamics") on the
//! headline run and the gravity-off run.

use std::fmt::Write;

use flexkin_sim::validation::{QuasiStaticOptions, dalembert_check};
use flexkin_sim::{DeltaConfig, Record};

use crate::plan::{GRAVITY_OFF, Options, PAPER, Run, headline_run};
use crate::studies::study::{Context, Study, StudyOutput};
use crate::summary::{
    Part, QuasiStaticInstant, QuasiStaticPart, QuasiStaticRun, QuasiStaticSettings,
};
use flexkin_eval::evaluation::StudyError;

/// Instants of the check on the paper preset, s: near the bending peaks and between them.
pub const INSTANTS: [f64; 5] = [0.34, 0.75, 0.90, 1.18, 1.87];

/// Low-passed dynamic / quasi-static must lie in this range where the quasi-static tip deflection
/// is ≥ 2 mm: at or above 1 (the response cannot fall below its quasi-static part), at most the
/// dynamic amplification of 20 Hz against the loop's ≈ 43 Hz lowest mode, 1/(1 − (20/43)²) ≈ 1.28.
pub const BOUND: (f64, f64) = (1.0, 1.3);

/// The instants of [`INSTANTS`] inside `[0.1 s, t_end − 0.05 s]`, or the record's midpoint when
/// none is (a short run).
fn instants(t_end: f64) -> Vec<f64> {
    let inside: Vec<f64> = INSTANTS
        .iter()
        .copied()
        .filter(|&t| t >= 0.1 && t <= t_end - 0.05)
        .collect();
    if inside.is_empty() {
        vec![0.5 * t_end]
    } else {
        inside
    }
}

/// The check on the headline run and the gravity-off run, each within [`BOUND`] or a failure.
pub struct QuasiStaticStudy;

impl Study for QuasiStaticStudy {
    fn name(&self) -> &'static str {
        "quasi-static"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        vec![headline_run(opts, true), headline_run(opts, false)]
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        let mut report = String::new();
        let _ = writeln!(
            report,
            "\nReference check (d'Alembert quasi-static bound): low-passed dynamic / quasi-static must lie in [{:.2}, {:.2}]",
            BOUND.0, BOUND.1
        );
        // Both runs at once: each check is a handful of settling simulations.
        let one = |key: &str, gravity: bool, label: &str| {
            let mut r = String::new();
            let v = ctx
                .record(key)
                .and_then(|rec| study(label, rec, &ctx.headline_config(gravity), &mut r));
            (v, r)
        };
        let (on, off) = std::thread::scope(|s| {
            let off = s.spawn(|| one(GRAVITY_OFF, false, "gravity off"));
            let on = one(PAPER, true, "gravity on");
            (on, off.join())
        });
        let mut failures = Vec::new();
        let mut part = |name: &str, res: Option<(Result<QuasiStaticRun, StudyError>, String)>| {
            match res {
                Some((Ok(v), text)) => {
                    report.push_str(&text);
                    if !v.within_bound {
                        failures.push(format!(
                            "quasi-static check ({name}): a ratio lies outside the bound (report.txt)"
                        ));
                    }
                    Some(v)
                }
                Some((Err(e), _)) => {
                    failures.push(e.to_string());
                    None
                }
                None => {
                    failures.push(format!("quasi-static check ({name}): the check panicked"));
                    None
                }
            }
        };
        let gravity_on = part("gravity on", Some(on));
        let gravity_off = part("gravity off", off.ok());
        StudyOutput {
            parts: vec![Part::QuasiStatic(QuasiStaticPart {
                settings: settings(),
                gravity_on,
                gravity_off,
            })],
            report,
            failures,
            fatal: None,
        }
    }
}

/// Runs the check on `rec` (a dynamic run of `cfg`), appends its table to `report` and returns
/// its summary part (with whether every rated ratio lies within [`BOUND`]).
pub fn study(
    label: &str,
    rec: &Record,
    cfg: &DeltaConfig,
    report: &mut String,
) -> Result<QuasiStaticRun, StudyError> {
    let t = rec
        .get("t")
        .ok_or_else(|| StudyError("record has no t".into()))?;
    let t_end = t.last().copied().unwrap_or(0.0);
    let opts = QuasiStaticOptions::default();
    let check = dalembert_check(cfg, rec, &instants(t_end), &opts)
        .map_err(|e| StudyError(format!("quasi-static check ({label}): {e}")))?;
    let within = |r: f64| r >= BOUND.0 && r <= BOUND.1;
    let ok = check.rows.iter().filter_map(|r| r.ratio).all(within);
    let _ = writeln!(
        report,
        "  {label}: t (s) | quasi-static tip deflection l1/l2/l3 (mm) | dynamic low-passed at {} Hz (mm) | ratio (where |qs| ≥ {} mm)",
        opts.cutoff_hz,
        opts.min_deflection * 1e3
    );
    let mut rows = Vec::new();
    for (k, qs) in check.solutions.iter().enumerate() {
        let links = &check.rows[3 * k..3 * k + 3];
        let f = |x: f64| format!("{:+.3}", x * 1e3);
        let ratio = |r: Option<f64>| r.map_or("–".to_string(), |r| format!("{r:.3}"));
        let _ = writeln!(
            report,
            "    {:.2} | {} / {} / {} | {} / {} / {} | {} / {} / {}",
            qs.t,
            f(links[0].quasi_static),
            f(links[1].quasi_static),
            f(links[2].quasi_static),
            f(links[0].dynamic_lowpassed),
            f(links[1].dynamic_lowpassed),
            f(links[2].dynamic_lowpassed),
            ratio(links[0].ratio),
            ratio(links[1].ratio),
            ratio(links[2].ratio),
        );
        rows.push(QuasiStaticInstant {
            t: qs.t,
            quasi_static_tip_deflection: links.iter().map(|r| r.quasi_static).collect(),
            dynamic_lowpassed_tip_deflection: links.iter().map(|r| r.dynamic_lowpassed).collect(),
            ratio: links.iter().map(|r| r.ratio).collect(),
            quasi_static_tcp: qs.tcp,
            quasi_static_platform_rotation: qs.platform_rotation,
            drift: qs.drift,
        });
    }
    let range = check.ratio_range();
    let _ = writeln!(
        report,
        "    ratio range {} — {}",
        range.map_or("none rated".to_string(), |(lo, hi)| format!(
            "{lo:.3} … {hi:.3}"
        )),
        if ok { "within" } else { "OUTSIDE" }
    );
    Ok(QuasiStaticRun {
        rows,
        ratio_range: range.map(|(lo, hi)| [lo, hi]),
        within_bound: ok,
    })
}

/// The settings the summary records beside the rows.
pub fn settings() -> QuasiStaticSettings {
    let o = QuasiStaticOptions::default();
    QuasiStaticSettings {
        instants_s: INSTANTS.to_vec(),
        bound: [BOUND.0, BOUND.1],
        cutoff_hz: o.cutoff_hz,
        min_deflection_m: o.min_deflection,
        settle_s: o.settle,
        settle_damping_ratio: o.damping_ratio,
        difference_step_s: o.difference_step,
        method: "motors locked at q_a(t*), every body loaded with m (g − a_rigid) and −(I α + ω × I ω) of the rigid motion, run to rest in the same simulator; the dynamic tip deflection low-passed at the cutoff (4th-order Butterworth, zero phase)".into(),
    }
}
