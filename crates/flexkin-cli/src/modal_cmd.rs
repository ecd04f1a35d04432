//! `flexkin modal`: natural frequencies, mode shapes and the virtual-sensor gain of one link.
//!
//! Defaults are the paper's platen link (docs/design.md §3: AW5083 aluminium, 0.400 × 0.015 ×
//! 0.003 m, E = 71 GPa, ρ = 2740 kg/m³, 3 elements, clamped-free). The gain is the mode-1 ratio
//! `X_1[j] / X_1[sensor]` for every nodal DOF j (paper eq. 39): multiplied by the measured
//! sensor value (default the tip slope θ_n, rad) it gives each nodal deflection (m) and slope
//! (rad) under the one-mode assumption.

use clap::Args;
use flexkin::estimator::{GainError, Measurement, design_gains, tip_slope_gains};
use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::{ModalModel, solve_banded, solve_dense};
use std::error::Error;

/// Options of `flexkin modal`.
#[derive(Args, Debug)]
pub struct ModalArgs {
    /// The paper's platen link (the default; the options below override its parameters).
    #[arg(long, default_value_t = true)]
    pub paper: bool,
    /// Number of Hermite elements.
    #[arg(long, short = 'n', default_value_t = 3)]
    pub elements: usize,
    /// Boundary conditions: clamped-free, pinned-pinned, clamped-pinned, clamped-clamped,
    /// free-free or pinned-free (root first).
    #[arg(long, default_value = "clamped-free")]
    pub bc: String,
    /// Point mass at the tip node, kg.
    #[arg(long, default_value_t = 0.0)]
    pub tip_mass: f64,
    /// Rotary inertia at the tip node about the bending axis, kg m².
    #[arg(long, default_value_t = 0.0)]
    pub tip_inertia: f64,
    /// Link length, m.
    #[arg(long, default_value_t = 0.400)]
    pub length: f64,
    /// Section width (the stiff direction), m.
    #[arg(long, default_value_t = 0.015)]
    pub width: f64,
    /// Section thickness (bending about the thin axis), m.
    #[arg(long, default_value_t = 0.003)]
    pub thickness: f64,
    /// Young's modulus, Pa.
    #[arg(long, default_value_t = 71e9)]
    pub youngs: f64,
    /// Density, kg/m³.
    #[arg(long, default_value_t = 2740.0)]
    pub density: f64,
    /// Number of modes to print (all if larger than the number of free DOFs).
    #[arg(long, short = 'k', default_value_t = 3)]
    pub modes: usize,
    /// Sensor DOF for the gain (nodal DOF index; default the tip slope 2n + 1).
    #[arg(long)]
    pub sensor_dof: Option<usize>,
}

/// Builds the link, solves it and prints the report to stdout.
pub fn run(args: &ModalArgs) -> Result<(), Box<dyn Error>> {
    let bc: Boundary = args.bc.parse()?;
    let sec = Section::rectangular(args.youngs, args.density, args.width, args.thickness)?;
    let mut link = Link::uniform(args.length, sec, args.elements, bc.clone())?;
    let tip = args.elements;
    link.add_point_mass(tip, args.tip_mass, args.tip_inertia)?;
    let n_free = link.free_dofs().len();
    let k = args.modes.clamp(1, n_free);
    // One mode more than printed (where the link has it): the gain design must see whether
    // mode 1 shares its frequency with mode 2 (a free-free link's rigid modes).
    let solved = (k + 1).min(n_free);
    // Dense for small meshes (every mode exact), banded O(n k²) beyond.
    let model = if args.elements <= 200 {
        solve_dense(&link, Some(solved))?
    } else {
        solve_banded(&link, solved)?
    };
    print!("{}", report(args, &link, &model, &bc, k)?);
    Ok(())
}

/// The report of the first `shown` modes of `m` and the gain designed on all of `m`.
fn report(
    args: &ModalArgs,
    link: &Link,
    m: &ModalModel,
    bc: &Boundary,
    shown: usize,
) -> Result<String, Box<dyn Error>> {
    use std::fmt::Write;
    let mut s = String::new();
    let sec = link.elements()[0].section;
    writeln!(
        s,
        "flexkin modal: flexible link, Euler-Bernoulli Hermite FEM"
    )?;
    writeln!(
        s,
        "  L = {} m, b x h = {} x {} m, E = {:e} Pa, rho = {} kg/m^3 -> EI = {:.6} N m^2, rhoA = {:.6} kg/m",
        args.length,
        args.width,
        args.thickness,
        args.youngs,
        args.density,
        sec.ei(),
        sec.rho_a()
    )?;
    writeln!(
        s,
        "  {} elements, {bc}, tip mass {} kg, tip rotary inertia {} kg m^2, link mass {:.6} kg",
        link.n_elements(),
        args.tip_mass,
        args.tip_inertia,
        sec.rho_a() * args.length
    )?;
    writeln!(s, "\nNatural frequencies")?;
    writeln!(s, "  mode     f [Hz]        omega [rad/s]")?;
    for (i, (f, w)) in m
        .frequencies_hz()
        .iter()
        .zip(&m.omega)
        .take(shown)
        .enumerate()
    {
        writeln!(s, "  {:>4}  {:>12.6}  {:>14.6}", i + 1, f, w)?;
    }
    writeln!(
        s,
        "\nMode shapes (mass-normalised, X^T M X = I): w in m/sqrt(kg), theta in rad/sqrt(kg)"
    )?;
    write!(s, "  node    x [m]  ")?;
    for i in 0..shown.min(m.n_modes()) {
        write!(s, "   mode {:<2} w      mode {:<2} theta ", i + 1, i + 1)?;
    }
    writeln!(s)?;
    for (j, x) in m.node_x.iter().enumerate() {
        write!(s, "  {:>4}  {:>8.5}  ", j, x)?;
        for i in 0..shown.min(m.n_modes()) {
            write!(s, " {:>14.6e} {:>14.6e}", m.deflection(i, j), m.slope(i, j))?;
        }
        writeln!(s)?;
    }
    let sensor = args.sensor_dof.unwrap_or(2 * link.n_elements() + 1);
    if sensor >= link.n_dofs() {
        return Err(format!("sensor DOF {sensor} out of range (0..{})", link.n_dofs()).into());
    }
    let what = if sensor % 2 == 1 {
        "slope"
    } else {
        "deflection"
    };
    writeln!(
        s,
        "\nVirtual-sensor gain (paper eq. 39): mode-1 ratio X_1[j] / X_1[sensor], sensor = DOF {sensor} ({what} of node {})",
        sensor / 2
    )?;
    // The core's gain design, with its refusals (a sensor at a node of mode 1, a mode 1 without
    // a unique shape); the report numbers modes from 1, the core from 0.
    let node = sensor / 2;
    let measurement = if sensor % 2 == 1 {
        Measurement::Slope { node }
    } else {
        Measurement::Deflection { node }
    };
    let gains = match design_gains(m, &[0], &[measurement]) {
        Ok(g) => g,
        Err(GainError::ModeNotObserved {
            visibility,
            threshold,
            ..
        }) => {
            writeln!(
                s,
                "  no gain: the sensor DOF is constrained or at a node of mode 1 (it reads \
                 {visibility:.1e} of the mode's peak, below {threshold:.0e})"
            )?;
            return Ok(s);
        }
        Err(GainError::DegenerateMode { other, omega, .. }) => {
            writeln!(
                s,
                "  no gain: mode 1 shares its frequency ({omega:.3e} rad/s) with mode {}, so its \
                 shape is any mix of the two",
                other + 1
            )?;
            return Ok(s);
        }
        Err(e) => {
            writeln!(s, "  no gain: {e}")?;
            return Ok(s);
        }
    };
    let unit = if sensor % 2 == 1 { "rad" } else { "m" };
    writeln!(
        s,
        "  node    x [m]    w_j / sensor [m/{unit}]   theta_j / sensor [rad/{unit}]"
    )?;
    for (j, x) in m.node_x.iter().enumerate() {
        // (Every node's two DOFs are rows of the designed gains.)
        if let (Some(w), Some(th)) = (gains.gain(2 * j, 0), gains.gain(2 * j + 1, 0)) {
            writeln!(s, "  {:>4}  {:>8.5}  {:>22.8}  {:>24.8}", j, x, w, th)?;
        }
    }
    let t = link.n_elements();
    if let Ok(tip) = tip_slope_gains(m, 0)
        && let Some(r) = tip.gain(2 * t, 0)
    {
        writeln!(
            s,
            "  tip deflection / tip slope = {:.5} m = {:.4} L",
            r,
            r / args.length
        )?;
    }
    Ok(s)
}
