//! The `flexkin` command line.
use clap::{Parser, Subcommand};

mod simulate_cmd;

/// flexkin: kinematic virtual sensor for flexible links (Bengoa et al., Sensors 2017).
#[derive(Debug, Parser)]
#[command(name = "flexkin", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the reference simulator (config file or --paper) and write CSV + JSON.
    Simulate(simulate_cmd::SimulateArgs),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Simulate(a) => simulate_cmd::run(a),
    };
    match result {
        Ok(msg) => {
            println!("{msg}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
