//! `flexkin simulate`: run the reference simulator from a TOML/JSON config file, the paper
//! preset, or a robot file (`--robot`: its geometry, link, masses and sample rate, with the run
//! settings of `--config` or the paper preset's) and write `DIR/<stem>.csv` (columns with a header) and `DIR/<stem>.json` (every
//! setting, derived quantities, each column's unit and description), both atomically.

use std::path::PathBuf;
use std::time::Duration;

use clap::Args;
use flexkin_robot::Robot;
use flexkin_sim::{Config, Progress};
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `flexkin simulate`.
#[derive(Debug, Args)]
#[command(group(clap::ArgGroup::new("source").required(true).multiple(true).args(["config", "paper", "robot"])))]
pub struct SimulateArgs {
    /// Config file (TOML, or JSON when the name ends in .json); unknown keys are rejected.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// The paper preset: the Delta under eq. 40 (0.5 sin(2π f t), f = 3, 2.25, 3.6 Hz), 0–5 s.
    /// With --robot: that excitation and the preset's numerics on the robot file's robot.
    #[arg(long, conflicts_with = "config")]
    pub paper: bool,
    /// Robot file (robot.toml): the Delta's geometry, link, masses and sample rate come from it;
    /// --config (a delta run config without geometry, link or sample_rate) or the paper preset
    /// gives the motors, duration and numerics.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// File name stem of the outputs.
    #[arg(long, default_value = "simulation")]
    pub stem: String,
    /// Override the simulated duration in s.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the command; returns a message for the user on success.
pub fn run(args: &SimulateArgs) -> Result<String, Box<dyn std::error::Error>> {
    // Before the run: a stem that would escape `--out` (or is empty) fails now, not after it.
    flexkin_sim::output::check_stem(&args.stem)?;
    let inputs: Vec<(&'static str, &std::path::Path)> = [
        ("--config", args.config.as_deref()),
        ("--robot", args.robot.as_deref()),
    ]
    .into_iter()
    .filter_map(|(a, p)| p.map(|p| (a, p)))
    .collect();
    flexkin_sim::output::check_outputs_spare_inputs(&args.out, &args.stem, &inputs)?;
    let robot = args.robot.as_deref().map(Robot::from_path).transpose()?;
    let mut config = match (&robot, &args.config) {
        (Some(robot), Some(path)) => robot.run_from_path(path)?,
        (Some(robot), None) => robot.paper_run()?,
        (None, Some(path)) => Config::from_path(path)?,
        (None, None) => Config::paper(),
    };
    if let Some(d) = args.duration {
        match &mut config {
            Config::Cantilever(c) => c.duration = d,
            Config::Hub(c) => c.duration = d,
            Config::Delta(c) => c.duration = d,
        }
    }
    config.validate()?;
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(1000);
        b.set_style(
            ProgressStyle::with_template("{spinner} simulate [{bar:40}] {msg} eta {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        b.enable_steady_tick(Duration::from_millis(200));
        b
    };
    let mut cb = |p: Progress| {
        bar.set_position((1000.0 * p.t / p.duration) as u64);
        bar.set_message(format!("t = {:.3} / {:.3} s", p.t, p.duration));
        true
    };
    let record = flexkin_sim::simulate_with_progress(&config, &mut cb);
    bar.finish_and_clear();
    let mut record = record?;
    if let (Some(robot), Some(path)) = (&robot, &args.robot) {
        // Which robot file the run's geometry, link, masses and sample rate came from.
        record.metadata["robot"] = serde_json::json!({
            "file": path.display().to_string(),
            "name": robot.name,
        });
    }
    let (csv, json) = flexkin_sim::output::write_record(&record, &args.out, &args.stem)?;
    let derived = &record.metadata["derived"];
    let mut msg = format!(
        "{} run: {} samples × {} columns, wall {:.1} s ({:.2} s per simulated s)\n  wrote {}\n  wrote {}",
        config.scenario(),
        record.len(),
        record.columns.len(),
        record.metadata["wall_time_s"].as_f64().unwrap_or(f64::NAN),
        record.metadata["wall_time_per_simulated_s"]
            .as_f64()
            .unwrap_or(f64::NAN),
        csv.display(),
        json.display()
    );
    if let Some(e) = derived["max_loop_error_m"].as_f64() {
        msg.push_str(&format!(
            "\n  max loop-closure error {e:.3e} m, max platform rotation {:.3e} rad",
            derived["max_platform_rotation_rad"]
                .as_f64()
                .unwrap_or(f64::NAN)
        ));
    }
    Ok(msg)
}
