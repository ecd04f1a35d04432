//! The `flexkin` command line: a small dispatcher; each subcommand lives in its own module.
use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod estimate_cmd;
mod modal_cmd;
mod reproduce_cmd;
mod robot_cmd;
mod simulate_cmd;

/// Kinematic virtual sensor for flexible links of parallel robots (Bengoa et al. 2017).
#[derive(Parser)]
#[command(name = "flexkin", version, about, arg_required_else_help = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Modal analysis of a flexible link (default: the paper's platen link, docs/design.md §3).
    Modal(modal_cmd::ModalArgs),
    /// Run the reference simulator (config file or --paper) and write CSV + JSON.
    Simulate(simulate_cmd::SimulateArgs),
    /// Reproduce the paper's validation end to end against the reference simulator, plus the
    /// boundary-condition, hub, encoder and sweep studies; writes DIR/summary.json and more.
    Reproduce(reproduce_cmd::ReproduceArgs),
    /// A robot file (robot.toml): `check` validates it and prints the derived model.
    Robot(robot_cmd::RobotArgs),
    /// Estimate link deflections, TCP and tilt from a robot's encoder log (CSV) with the robot
    /// file's sensor, sample by sample; writes DIR/estimates.csv + DIR/estimates.json.
    Estimate(estimate_cmd::EstimateArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), String> = match &cli.command {
        Command::Modal(args) => modal_cmd::run(args).map_err(|e| e.to_string()),
        Command::Simulate(args) => simulate_cmd::run(args)
            .map(|msg| println!("{msg}"))
            .map_err(|e| e.to_string()),
        Command::Reproduce(args) => reproduce_cmd::run(args),
        Command::Estimate(args) => estimate_cmd::run(args)
            .map(|msg| println!("{msg}"))
            .map_err(|e| e.to_string()),
        Command::Robot(args) => robot_cmd::run(args)
            .map(|msg| print!("{msg}"))
            .map_err(|e| e.to_string()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("flexkin: {e}");
            ExitCode::FAILURE
        }
    }
}
