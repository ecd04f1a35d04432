//! What a study is: the runs it needs and how it turns their records into its summary part and
//! report section. The driver (`crate::reproduce`) runs the union of every requested study's
//! runs once and hands each study a [`Context`] holding the records by key.

use std::collections::HashMap;
use std::sync::OnceLock;

use flexkin_sim::{DeltaConfig, Record};

use crate::plan::{Options, PAPER, Run, headline_config};
use crate::summary::Part;
use flexkin_eval::evaluation::{DeltaEvaluation, LinkModelChoice, StudyError, evaluate_delta};

/// One study of `reproduce`: a unit with a name, the reference runs it needs and its evaluation.
pub trait Study: Sync {
    /// The name `reproduce --only` selects it by (kebab-case).
    fn name(&self) -> &'static str;
    /// The reference runs it needs; runs of the same key are made once for every study.
    fn runs(&self, opts: &Options) -> Vec<Run>;
    /// Evaluates the records: the summary part(s), the report section, named partial failures.
    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput;
}

/// A study's output.
#[derive(Debug, Default)]
pub struct StudyOutput {
    /// What goes into `summary.json`.
    pub parts: Vec<Part>,
    /// Its section of `report.txt`.
    pub report: String,
    /// Named partial failures (the study still contributes what it could).
    pub failures: Vec<String>,
    /// A failure that fails the whole run (the headline only).
    pub fatal: Option<StudyError>,
}

impl StudyOutput {
    /// A section that failed with `e`, named `what`.
    pub fn failed(what: &str, e: impl std::fmt::Display) -> Self {
        StudyOutput {
            failures: vec![format!("{what}: {e}")],
            ..StudyOutput::default()
        }
    }
}

/// Why a planned run has no record.
#[derive(Clone, Debug)]
pub struct RunError {
    /// The simulator's error, as text.
    pub message: String,
    /// The run stopped at a constraint singularity of the loop (`SimError::Singular`): the
    /// robot left its working pose, which is a property of the run, not a failure of the job.
    pub singular: bool,
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// What a study reads: the options and the records of the runs, by key.
pub struct Context<'a> {
    /// The options of the run.
    pub opts: &'a Options,
    records: &'a HashMap<String, Result<Record, RunError>>,
    headline: OnceLock<Result<DeltaEvaluation, StudyError>>,
}

impl<'a> Context<'a> {
    /// A context over `records` (every planned run's result, by key).
    pub fn new(opts: &'a Options, records: &'a HashMap<String, Result<Record, RunError>>) -> Self {
        Context {
            opts,
            records,
            headline: OnceLock::new(),
        }
    }

    /// The record of run `key`, or why there is none.
    pub fn record(&self, key: &str) -> Result<&'a Record, StudyError> {
        match self.records.get(key) {
            Some(Ok(r)) => Ok(r),
            Some(Err(e)) => Err(StudyError(format!("simulation '{key}' failed: {e}"))),
            None => Err(StudyError(format!("simulation '{key}' was not planned"))),
        }
    }

    /// Whether run `key` stopped at a constraint singularity of the loop ([`RunError::singular`]),
    /// and the simulator's words if so.
    pub fn singular_stop(&self, key: &str) -> Option<&'a str> {
        match self.records.get(key) {
            Some(Err(e)) if e.singular => Some(&e.message),
            _ => None,
        }
    }

    /// The headline config (paper preset, gravity on or off).
    pub fn headline_config(&self, gravity: bool) -> DeltaConfig {
        headline_config(self.opts, gravity)
    }

    /// The paper's sensor on the headline run, evaluated once for every study that needs it.
    pub fn headline(&self) -> Result<&DeltaEvaluation, StudyError> {
        self.headline
            .get_or_init(|| {
                let rec = self.record(PAPER)?;
                evaluate_delta(rec, &self.headline_config(true), &LinkModelChoice::paper())
            })
            .as_ref()
            .map_err(Clone::clone)
    }
}

/// A relative error (fraction) as a report's per-cent cell: `decimals` places, or scientific
/// notation from 99 999 % on (an estimate that lost the robot, flagged or held, whose digits
/// are not to be read).
pub fn pct_cell(x: f64, decimals: usize) -> String {
    if 100.0 * x >= 1e5 {
        format!("{:.1e}", 100.0 * x)
    } else {
        format!("{:.*}", decimals, 100.0 * x)
    }
}
