//! `flexkin robot check FILE`: reads a robot file (`crates/flexkin-robot`) and prints the model
//! the core derives from it — the link's natural frequencies, the sensors' gains, the
//! differentiators' timing, the workspace's reachability on a grid of motor angles. Exit code 0
//! on a valid file; a bad file gives its one error (key and line:column) and a non-zero exit.

use std::fmt::Write;
use std::path::PathBuf;

use clap::{Args, Subcommand};
use flexkin_robot::{DifferentiatorSpec, LinkSection, Robot, reading_name};

/// Arguments of `flexkin robot`.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// What to do with the robot file.
    #[command(subcommand)]
    pub command: RobotCommand,
}

/// The `flexkin robot` subcommands.
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Validate a robot file and print the derived model.
    Check(CheckArgs),
}

/// Arguments of `flexkin robot check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The robot file (TOML, schema flexkin.robot/1; see examples/robot/paper.toml).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Grid points per motor axis of the reachability check (the grid spans
    /// geometry.motor_range; 7 gives 343 poses).
    #[arg(long, default_value_t = 7, value_parser = clap::value_parser!(u16).range(1..=50))]
    pub grid: u16,
}

/// Runs the command; returns the report on success.
pub fn run(args: &RobotArgs) -> Result<String, Box<dyn std::error::Error>> {
    match &args.command {
        RobotCommand::Check(a) => check(a),
    }
}

fn check(args: &CheckArgs) -> Result<String, Box<dyn std::error::Error>> {
    let robot = Robot::from_path(&args.file)?;
    let c = robot.check(usize::from(args.grid))?;
    let g = &robot.geometry;
    let mut s = String::new();
    writeln!(
        s,
        "{}: valid robot file{}",
        args.file.display(),
        robot
            .name
            .as_deref()
            .map(|n| format!(" ({n})"))
            .unwrap_or_default()
    )?;
    let beta = g.beta();
    writeln!(
        s,
        "\nGeometry: a = {} m, L = {} m, l_T = {} m, r = {} m, beta = [{:.6}, {:.6}, {:.6}] rad",
        g.base_radius(),
        g.upper_arm(),
        g.lower_arm(),
        g.platform_radius(),
        beta[0],
        beta[1],
        beta[2]
    )?;
    let l = &robot.link;
    let section = match l.section {
        LinkSection::Rectangular {
            width,
            thickness,
            youngs_modulus,
            density,
        } => format!(
            "{width} x {thickness} m, E = {youngs_modulus:e} Pa, rho = {density} kg/m^3 per platen"
        ),
        LinkSection::Stiffness { ei, rho_a } => {
            format!("EI = {ei} N m^2, rhoA = {rho_a} kg/m per platen")
        }
        _ => "?".into(),
    };
    writeln!(
        s,
        "Link: {section}, {} platen(s) -> EI = {:.6} N m^2, rhoA = {:.6} kg/m, mass {:.6} kg",
        l.platens,
        l.ei(),
        l.rho_a(),
        l.mass()
    )?;
    writeln!(
        s,
        "\nNatural frequencies of the link ({}, {} Hermite elements)",
        l.boundary, l.elements
    )?;
    writeln!(s, "  mode      f [Hz]")?;
    for (k, f) in c.frequencies_hz.iter().enumerate().take(6) {
        writeln!(s, "  {:>4}  {:>10.4}", k + 1, f)?;
    }
    writeln!(s, "\nSensor gains")?;
    match c.constant_gain {
        Some(gain) => writeln!(
            s,
            "  constant gain (paper eq. 39, mode 1 of the {} model): tip deflection / tip slope = {:.6} m/rad = {:.4} l_T",
            l.boundary,
            gain,
            gain / l.length
        )?,
        None => writeln!(s, "  constant gain: mode 1 does not turn the tip")?,
    }
    writeln!(
        s,
        "  closed-loop sensor: arrangement {} ({}), {} mode(s) per link, {} unknowns of 18 equations",
        robot.arrangement,
        robot.arrangement.letter(),
        robot.modes,
        c.unknowns
    )?;
    for (k, [slope, defl]) in c.mode_gains.iter().enumerate() {
        writeln!(
            s,
            "    mode {}: tip slope {:.6} rad/m, tip deflection {:.6} m/m per unit amplitude{}",
            k + 1,
            slope,
            defl,
            if slope.abs() > 1e-12 {
                format!(" (tip deflection / tip slope {:.6} m/rad)", defl / slope)
            } else {
                " (does not turn the tip)".into()
            }
        )?;
    }
    let diff = match &robot.differentiator {
        DifferentiatorSpec::SavitzkyGolay { window, order, lag } => {
            format!("Savitzky-Golay, window {window}, order {order}, lag {lag}")
        }
        DifferentiatorSpec::ModalKalman {
            accel_noise,
            zeta,
            noise_counts,
        } => format!(
            "modal Kalman, {} oscillator(s), accel_noise {accel_noise:?}, zeta {zeta}, noise {noise_counts} counts",
            accel_noise.len()
        ),
        _ => "?".into(),
    };
    writeln!(
        s,
        "\nChannels at {} Hz, differentiator {diff}",
        robot.sample_rate
    )?;
    writeln!(
        s,
        "  name          reading     link  counts/rev      quantum [rad]  dir  zero [rad]  delay [s]"
    )?;
    for (ch, t) in robot.channels.iter().zip(&c.timing) {
        writeln!(
            s,
            "  {:<12}  {:<10}  {:>4}  {:>10}  {:>17.6e}  {:>3}  {:>10}  {:>9.4}",
            ch.name,
            reading_name(ch.channel.reading),
            ch.channel.link + 1,
            ch.counts_per_rev,
            ch.quantum(),
            ch.direction,
            ch.zero_offset,
            t.delay
        )?;
    }
    let r = &c.reachability;
    writeln!(
        s,
        "\nWorkspace: {}^3 grid of motor angles over [{}, {}] rad: {} of {} reachable ({:.1} %)",
        r.points_per_axis,
        r.range[0],
        r.range[1],
        r.reachable,
        r.total,
        100.0 * r.fraction()
    )?;
    if r.no_assembly + r.singular + r.other > 0 {
        writeln!(
            s,
            "  not reachable: {} no assembly, {} singular, {} other",
            r.no_assembly, r.singular, r.other
        )?;
    }
    if r.reachable > 0 {
        let b = &r.tcp_box;
        writeln!(
            s,
            "  TCP box: x [{:.4}, {:.4}] m, y [{:.4}, {:.4}] m, z [{:.4}, {:.4}] m",
            b[0][0], b[0][1], b[1][0], b[1][1], b[2][0], b[2][1]
        )?;
    }
    Ok(s)
}
