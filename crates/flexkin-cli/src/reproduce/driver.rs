//! `flexkin reproduce`: plans the union of the requested studies' runs, simulates each once on
//! the worker pool, hands every study its records by key and assembles `summary.json` and
//! `report.txt`. Every output file is written atomically and `summary.json` last (an old one is
//! removed first), so an interrupted run leaves no summary.

use std::collections::HashMap;
use std::fmt::Write;
use std::time::Instant;

use flexkin_sim::Record;

use crate::plan::{Options, Run, headline_config};
use crate::reproduce::pool::parallel_map;
use crate::studies::{Context, RunError, Study, describe_reference, select, write_atomic};
use crate::summary::{EXCITATION, Summary};
use flexkin_eval::evaluation::StudyError;

/// What a run produced.
pub struct Outcome {
    /// The `summary.json` content.
    pub summary: Summary,
    /// The printed report.
    pub report: String,
    /// Named partial failures (empty when everything ran).
    pub failures: Vec<String>,
}

/// The requested studies and the union of their runs (one per key), longest first.
pub fn plan(opts: &Options) -> Result<(Vec<&'static dyn Study>, Vec<Run>), StudyError> {
    let studies = select(opts.only.as_deref())?;
    let mut runs: Vec<Run> = Vec::new();
    for run in studies.iter().flat_map(|s| s.runs(opts)) {
        if !runs.iter().any(|r| r.key == run.key) {
            runs.push(run);
        }
    }
    runs.sort_by(|a, b| b.duration().total_cmp(&a.duration()));
    Ok((studies, runs))
}

/// Simulated seconds of every run of `opts` (for a progress bar; 0 for a bad selection).
pub fn simulated_seconds(opts: &Options) -> f64 {
    plan(opts).map_or(0.0, |(_, runs)| runs.iter().map(Run::duration).sum())
}

/// Runs the requested studies, writes every output under `opts.out` and returns the summary and
/// report. The headline failing is an error; a failing study is recorded in `failures` and the
/// rest still runs.
pub fn run(opts: &Options, tick: &(dyn Fn(f64) + Sync)) -> Result<Outcome, StudyError> {
    let started = Instant::now();
    let (studies, runs) = plan(opts)?;
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| StudyError(format!("creating {}: {e}", opts.out.display())))?;
    let summary_path = opts.out.join("summary.json");
    if summary_path.exists() {
        std::fs::remove_file(&summary_path)
            .map_err(|e| StudyError(format!("removing old {}: {e}", summary_path.display())))?;
    }
    let sim_started = Instant::now();
    let results = parallel_map(&runs, opts.threads, |r| simulate(r, tick));
    let records: HashMap<String, Result<Record, RunError>> = runs
        .iter()
        .zip(results)
        .map(|(r, rec)| {
            let rec = rec.unwrap_or_else(|| {
                Err(RunError {
                    message: "panicked".into(),
                    singular: false,
                })
            });
            (r.key.clone(), rec)
        })
        .collect();
    let sim_wall = sim_started.elapsed().as_secs_f64();

    let ctx = Context::new(opts, &records);
    let sections = parallel_map(&studies, opts.threads, |s| s.evaluate(&ctx));
    let mut summary = Summary::new(opts);
    let mut report = header(opts);
    for (study, section) in studies.iter().zip(sections) {
        let Some(section) = section else {
            summary.failures.push(format!("{}: panicked", study.name()));
            continue;
        };
        if let Some(e) = section.fatal {
            return Err(e);
        }
        summary.studies.push(study.name());
        report.push_str(&section.report);
        section.parts.into_iter().for_each(|p| summary.set(p));
        summary.failures.extend(section.failures);
    }
    if !summary.failures.is_empty() {
        let _ = writeln!(report, "\nPARTIAL FAILURES:");
        for f in &summary.failures {
            let _ = writeln!(report, "  - {f}");
        }
    }
    summary.wall_time_s.simulations = sim_wall;
    summary.wall_time_s.total = started.elapsed().as_secs_f64();
    write_atomic(&opts.out.join("report.txt"), &report)?;
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|e| StudyError(format!("serialising summary: {e}")))?;
    write_atomic(&summary_path, &(text + "\n"))?;
    let failures = summary.failures.clone();
    Ok(Outcome {
        summary,
        report,
        failures,
    })
}

/// One simulation, reporting its simulated time to `tick` as it advances.
fn simulate(run: &Run, tick: &(dyn Fn(f64) + Sync)) -> Result<Record, RunError> {
    let mut last = 0.0;
    flexkin_sim::simulate_with_progress(&run.config, &mut |p| {
        tick(p.t - last);
        last = p.t;
        true
    })
    .map_err(|e| RunError {
        singular: matches!(e, flexkin_sim::SimError::Singular { .. }),
        message: e.to_string(),
    })
}

/// The report's first lines: what is reproduced, against which reference, under which motion.
fn header(opts: &Options) -> String {
    format!(
        "flexkin reproduce — Bengoa et al., Sensors 2017, §4 (paper's validation) against the flexkin reference\n{}\nexcitation: {}\n",
        describe_reference(&headline_config(opts, true)),
        EXCITATION.replace("eq. 40 read as", "eq. 40 read as prescribed motor angles")
    )
}
