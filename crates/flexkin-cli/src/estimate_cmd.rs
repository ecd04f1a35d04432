//! `flexkin estimate`: a robot's encoder log (CSV) through the robot file's differentiators and
//! closed-loop sensor, sample by sample as a controller runs them, into `DIR/<stem>.csv` (one
//! row per estimate) and `DIR/<stem>.json` (settings, the run's statuses, each column's unit and
//! description) in `simulate`'s layout. The reading, the checks and the estimation are
//! `flexkin_robot`'s ([`flexkin_robot::LogReader`], [`flexkin_robot::LogEstimator`]); this file
//! parses arguments and writes the files: the CSV streamed into a temporary file renamed when
//! complete, the JSON (with the CSV's length and CRC-32) after it, so an interrupted run leaves
//! no pair that looks complete; the old pair of the stem is removed first, so a failed run leaves
//! no old result either, and an output that would be one of the input files is refused. Ctrl-C
//! or SIGTERM stops the run at the next sample, which removes the temporary CSV. Memory is constant in the log length.

use std::io::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use clap::Args;
use flexkin_robot::{LogEstimator, LogOptions, LogReader, LogUnits, Robot, estimate_columns};
use flexkin_sim::output::{AtomicFile, check_outputs_spare_inputs, check_stem, write_atomic};
use indicatif::{ProgressBar, ProgressStyle};

/// Arguments of `flexkin estimate`.
#[derive(Debug, Args)]
pub struct EstimateArgs {
    /// Robot file (robot.toml): geometry, link, sensor, differentiator and channels.
    #[arg(long, value_name = "FILE")]
    pub robot: PathBuf,
    /// The log: CSV with a time column `t` (s) and one column per channel of the robot file,
    /// named by the channel's `name` (any order; other columns ignored).
    #[arg(long, value_name = "FILE")]
    pub log: PathBuf,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// File name stem of the outputs.
    #[arg(long, default_value = "estimates")]
    pub stem: String,
    /// What the channel cells hold: `counts` (integer encoder counts) or `rad` (the model's
    /// joint angles, quantised to each channel's encoder).
    #[arg(long, default_value = "counts", value_name = "UNITS")]
    pub units: LogUnits,
    /// Largest joint speed a count jump between two samples may imply, rad/s.
    #[arg(long, default_value_t = flexkin_robot::MAX_JOINT_SPEED, value_name = "RAD_PER_S")]
    pub max_joint_speed: f64,
    /// Largest deviation of a time step from the robot's sample period, fraction of it.
    #[arg(long, default_value_t = flexkin_robot::TIME_TOLERANCE, value_name = "FRACTION")]
    pub time_tolerance: f64,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// Set by the first Ctrl-C / SIGTERM: the run stops at the next sample, and the temporary CSV
/// goes with the [`AtomicFile`]'s drop.
static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Runs the command; returns a message for the user on success.
pub fn run(args: &EstimateArgs) -> Result<String, Box<dyn std::error::Error>> {
    // A second signal exits at once (the temporary file may then stay; it never has the
    // output's name). Already set (a second run in one process): the first handler serves.
    let _ = ctrlc::set_handler(|| {
        if INTERRUPTED.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    check_stem(&args.stem)?;
    check_outputs_spare_inputs(
        &args.out,
        &args.stem,
        &[("--log", &args.log), ("--robot", &args.robot)],
    )?;
    let robot = Robot::from_path(&args.robot)?;
    let options = LogOptions {
        units: args.units,
        max_joint_speed: args.max_joint_speed,
        time_tolerance: args.time_tolerance,
    };
    let mut reader = LogReader::open(&robot, &args.log, options)?;
    let log_name = reader.file().to_string();
    let mut estimator = LogEstimator::new(&robot, &log_name)?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let csv_path = args.out.join(format!("{}.csv", args.stem));
    let json_path = args.out.join(format!("{}.json", args.stem));
    // The old pair goes first: its metadata would pair with nothing once the new CSV is renamed
    // in (the CRC check would refuse the pair anyway), and its CSV, left alone by a run that
    // fails or is interrupted, would read as this log's result.
    for old in [&json_path, &csv_path] {
        match std::fs::remove_file(old) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(format!("{}: {e}", old.display()).into());
            }
            _ => {}
        }
    }
    let columns = estimate_columns();
    let mut csv = AtomicFile::create(&csv_path)?;
    let header: Vec<&str> = columns.iter().map(|c| c.0.as_str()).collect();
    writeln!(csv, "{}", header.join(",")).map_err(|e| format!("{}: {e}", csv_path.display()))?;

    let total = std::fs::metadata(&args.log).map(|m| m.len()).unwrap_or(0);
    let bar = if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(total.max(1));
        b.set_style(
            ProgressStyle::with_template(
                "{spinner} estimate [{bar:40}] {bytes}/{total_bytes} eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b.enable_steady_tick(Duration::from_millis(200));
        b
    };
    let started = Instant::now();
    let mut line = String::with_capacity(512);
    let mut num = ryu::Buffer::new();
    let csv_name = csv_path.display().to_string();
    let stats = estimator.run(&mut reader, &csv_name, |est, bytes| {
        if INTERRUPTED.load(Ordering::Relaxed) {
            return Err(std::io::Error::new(
                std::io::ErrorKind::Interrupted,
                "interrupted by a signal: the run stopped, and nothing was written",
            ));
        }
        line.clear();
        for (i, v) in est.values().iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            // ryu's shortest round-trip text parses back to the same f64 as `{v:?}` (NaN and
            // infinities are never written: the estimator refuses them).
            line.push_str(num.format(*v));
        }
        line.push('\n');
        if est.line % 4096 == 0 {
            bar.set_position(bytes);
        }
        csv.write_all(line.as_bytes())
    });
    bar.finish_and_clear();
    let stats = stats?.clone();
    let wall = started.elapsed().as_secs_f64();
    let (csv_bytes, csv_crc32) = csv.commit()?;

    let names: Vec<&str> = robot.channels.iter().map(|c| c.name.as_str()).collect();
    let bounds: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .zip(reader.jump_bounds())
        .map(|(n, b)| (n.to_string(), (*b).into()))
        .collect();
    let held: Vec<serde_json::Value> = stats
        .held
        .iter()
        .map(|(l, t, m)| serde_json::json!({"line": l, "t": t, "error": m}))
        .collect();
    let cols: Vec<serde_json::Value> = columns
        .iter()
        .map(|(n, u, d)| serde_json::json!({"name": n, "unit": u, "description": d}))
        .collect();
    let sc = stats.status_counts;
    let meta = serde_json::json!({
        "schema": "flexkin.estimate/1",
        "robot": {"file": args.robot.display().to_string(), "name": robot.name},
        "log": {
            "file": log_name,
            "units": args.units.name(),
            "rows": stats.rows,
            "channels": names,
        },
        "sensor": {
            "arrangement": robot.arrangement.to_string(),
            "modes": robot.modes,
            "sample_rate": robot.sample_rate,
        },
        "differentiator": {
            "lag_samples": estimator.lag(),
            "delay_s": estimator.delay(),
            "warm_up_samples": estimator.warm_up(),
        },
        "checks": {
            "max_joint_speed_rad_s": args.max_joint_speed,
            "count_jump_bounds": bounds,
            "time_tolerance": args.time_tolerance,
        },
        "estimates": stats.estimates,
        "t_range_s": stats.t_range,
        "status_counts": {"ok": sc[0], "unchecked": sc[1], "ill_conditioned": sc[2], "held": sc[3]},
        "held_first": held,
        "csv_bytes": csv_bytes,
        "csv_crc32": csv_crc32,
        "columns": cols,
    });
    let text = serde_json::to_string_pretty(&meta)? + "\n";
    write_atomic(&json_path, text.as_bytes())?;
    // Throughput is the user's information, not the file's (it would break identical outputs).
    eprintln!(
        "estimate: {} samples in {:.3} s ({:.0} samples/s)",
        stats.rows,
        wall,
        stats.rows as f64 / wall.max(1e-9)
    );
    Ok(format!(
        "{} estimates from {} log samples (ok {}, unchecked {}, ill-conditioned {}, held {})\n  wrote {}\n  wrote {}",
        stats.estimates,
        stats.rows,
        sc[0],
        sc[1],
        sc[2],
        sc[3],
        csv_path.display(),
        json_path.display()
    ))
}
