//! `flexkin reproduce --out DIR`: the paper's case study end to end (see the library's
//! `reproduce` module for what runs), with a progress bar over the simulated time.

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use clap::Args;
use flexkin_cli::reproduce::{self, Options};
use flexkin_sim::DeltaBackend;
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `flexkin reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory (created if missing): summary.json, report.txt, time series, figures.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Duration of the headline runs in s (the paper: 5).
    #[arg(long, default_value_t = 5.0)]
    pub duration: f64,
    /// Duration of the hub-driven link run in s.
    #[arg(long, default_value_t = 5.0)]
    pub hub_duration: f64,
    /// Duration of each sweep run in s.
    #[arg(long, default_value_t = 1.5)]
    pub sweep_duration: f64,
    /// Sweep amplitudes in rad (comma-separated).
    #[arg(long, value_delimiter = ',', default_values_t = [0.1, 0.3, 0.5])]
    pub sweep_amplitudes: Vec<f64>,
    /// Sweep base frequencies in Hz (comma-separated).
    #[arg(long, value_delimiter = ',', default_values_t = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0])]
    pub sweep_frequencies: Vec<f64>,
    /// Simulations run at once.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Python interpreter used for the PNG figures when the `flexkin` package is installed.
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// Skip the Python figures.
    #[arg(long)]
    pub no_figures: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Run only these studies (comma-separated; default: all): headline, gravity-off,
    /// quasi-static, closed-loop, sensor-guide, mismatch, bc, hub, encoders, sweep.
    #[arg(long, value_delimiter = ',', value_name = "STUDY,...")]
    pub only: Option<Vec<String>>,
    /// Reference backend of every Delta run: `rapier` (the reference) or `reduced` (the
    /// reduced-order model, crates/flexkin-sim/README.md).
    #[arg(long, default_value = "rapier", value_parser = parse_backend)]
    pub backend: DeltaBackend,
    /// rapier substeps per 0.2 ms step of every Delta run (default: the preset's 8). The
    /// reference's rates converge with the substep: 16 or 32 halve or quarter their time-step
    /// error at 2× or 4× the time (crates/flexkin-sim/README.md, "Measured").
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=256))]
    pub substeps: Option<u64>,
}

fn parse_backend(s: &str) -> Result<DeltaBackend, String> {
    match s {
        "rapier" => Ok(DeltaBackend::Rapier),
        "reduced" => Ok(DeltaBackend::Reduced),
        _ => Err(format!("unknown backend '{s}' (rapier or reduced)")),
    }
}

/// Shortest duration accepted for any run of the study, in s: the metrics relate the largest
/// error to the largest true value over the run, which needs the motion (and the link's first
/// mode, f1 ≈ 15.4 Hz, period 0.065 s) to develop and the 7-sample differentiator to fill; at
/// 1e-9 s every per-link error was null and at 1e-6 s the metric failed on a non-finite sample.
/// 0.2 s is the shortest the test suite runs the whole study with (`reproduce_short`).
pub const MIN_DURATION: f64 = 0.2;

fn positive(name: &str, v: f64) -> Result<(), String> {
    if v.is_finite() && v >= MIN_DURATION {
        Ok(())
    } else {
        Err(format!(
            "--{name} must be a number of seconds >= {MIN_DURATION} (shorter runs are too short \
             for the error metrics), got {v}"
        ))
    }
}

/// Runs the command; the report is printed, partial failures make the exit status non-zero.
pub fn run(args: &ReproduceArgs) -> Result<(), String> {
    positive("duration", args.duration)?;
    positive("hub-duration", args.hub_duration)?;
    positive("sweep-duration", args.sweep_duration)?;
    let opts = Options {
        out: args.out.clone(),
        duration: args.duration,
        hub_duration: args.hub_duration,
        sweep_duration: args.sweep_duration,
        sweep_amplitudes: args.sweep_amplitudes.clone(),
        sweep_frequencies: args.sweep_frequencies.clone(),
        threads: args.threads.max(1),
        python: (!args.no_figures).then(|| args.python.clone()),
        only: args.only.clone(),
        backend: args.backend,
        substeps: args.substeps.map(|n| n as usize),
        ..Options::default()
    };
    reproduce::plan(&opts).map_err(|e| e.to_string())?;
    let total = reproduce::simulated_seconds(&opts);
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new((total * 1000.0) as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} reproduce [{bar:40}] {pos}/{len} simulated ms, {elapsed} elapsed, eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.enable_steady_tick(Duration::from_millis(250));
        b
    };
    let tick = |dt: f64| bar.inc((dt * 1000.0).round().max(0.0) as u64);
    let outcome = reproduce::run(&opts, &tick).map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    println!("{}", outcome.report);
    let mut failures = outcome.failures;
    // The figures are drawn from the headline run's files.
    if let Some(py) = opts
        .python
        .as_ref()
        .filter(|_| outcome.summary.headline.is_some())
    {
        match figures(py, &opts.out) {
            Ok(Some(msg)) => println!("{msg}"),
            Ok(None) => println!(
                "figures: the Python package `flexkin` is not importable with `{py}`; PNG figures skipped \
                 (`pip install .` then rerun, or run `{py} -m flexkin.analysis {} {}`)",
                opts.out.join("paper").display(),
                opts.out.join("figures").display()
            ),
            Err(e) => failures.push(format!("figures: {e}")),
        }
    }
    println!(
        "wrote {} (summary.json, report.txt and the files of the studies run: {})",
        opts.out.display(),
        outcome.summary.studies.join(", ")
    );
    if failures.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} part(s) failed:\n  - {}",
            failures.len(),
            failures.join("\n  - ")
        ))
    }
}

/// Draws the paper's figures with the Python analysis package when it is importable.
fn figures(python: &str, out: &std::path::Path) -> Result<Option<String>, String> {
    let probe = Command::new(python)
        .args(["-c", "import flexkin.analysis"])
        .output();
    match probe {
        Ok(o) if o.status.success() => {}
        _ => return Ok(None),
    }
    let fig_dir = out.join("figures");
    let status = Command::new(python)
        .args(["-m", "flexkin.analysis"])
        .arg(out.join("paper"))
        .arg(&fig_dir)
        .status()
        .map_err(|e| format!("running {python}: {e}"))?;
    if status.success() {
        Ok(Some(format!(
            "figures: wrote PNGs to {}",
            fig_dir.display()
        )))
    } else {
        Err(format!(
            "`{python} -m flexkin.analysis` exited with {status}"
        ))
    }
}
