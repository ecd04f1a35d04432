//! What `reproduce` is asked to run: its [`Options`], the reference runs a study asks for
//! ([`Run`], named by key so that studies sharing a run share one simulation), and the paper
//! preset's variants those runs are built from.

use flexkin_sim::{Config, DeltaBackend, DeltaConfig, HubConfig, MotorProfile};
use serde::Serialize;
use std::path::PathBuf;

/// What `reproduce` runs. [`Options::default`] is the full study (under 15 minutes on 2 cores).
#[derive(Clone, Debug, Serialize)]
pub struct Options {
    /// Output directory.
    pub out: PathBuf,
    /// Duration of the headline runs (gravity on and off), s. The paper: 5 s.
    pub duration: f64,
    /// Duration of the hub-driven link run, s.
    pub hub_duration: f64,
    /// Duration of each sweep run, s.
    pub sweep_duration: f64,
    /// Sweep amplitudes of every motor, rad.
    pub sweep_amplitudes: Vec<f64>,
    /// Sweep base frequencies (motor 1; motors 2 and 3 keep the paper's ratios 0.75 and 1.2), Hz.
    pub sweep_frequencies: Vec<f64>,
    /// Encoder resolutions of the real-encoder study, counts per revolution.
    pub encoder_counts: Vec<u64>,
    /// Encoder resolutions of the closed-loop sensor study (every joint encoder), counts/rev.
    pub closed_loop_counts: Vec<u64>,
    /// Simulations (and then studies) run at once.
    pub threads: usize,
    /// Python interpreter for the figures (`python -m flexkin.analysis`), if installed.
    pub python: Option<String>,
    /// The studies to run, by name (`crate::studies::NAMES`); `None` runs all of them.
    pub only: Option<Vec<String>>,
    /// The reference simulator's backend for every Delta run (rapier multibodies, the
    /// reference; or the reduced-order model, `crates/flexkin-sim/README.md`).
    pub backend: DeltaBackend,
    /// rapier substeps per step of every Delta run (`None`: the preset's).
    pub substeps: Option<usize>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            out: PathBuf::from("results"),
            duration: 5.0,
            hub_duration: 5.0,
            sweep_duration: 1.5,
            sweep_amplitudes: vec![0.1, 0.3, 0.5],
            sweep_frequencies: vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            encoder_counts: vec![1 << 16, 1 << 20, 1 << 23],
            closed_loop_counts: vec![1 << 20],
            threads: 2,
            python: Some("python3".into()),
            only: None,
            backend: DeltaBackend::Rapier,
            substeps: None,
        }
    }
}

/// One reference run a study needs. Studies asking for the same `key` get the same record, so
/// the key must name the config completely within one `reproduce` run.
#[derive(Clone, Debug)]
pub struct Run {
    /// Unique name, e.g. `paper`, `gravity_off`, `sweep/0.3/2`.
    pub key: String,
    /// What to simulate.
    pub config: Config,
}

impl Run {
    /// Simulated seconds of the run (progress bar, scheduling: longest first).
    pub fn duration(&self) -> f64 {
        match &self.config {
            Config::Delta(c) => c.duration,
            Config::Hub(c) => c.duration,
            Config::Cantilever(c) => c.duration,
        }
    }
}

/// Key of the headline run (paper preset, gravity on).
pub const PAPER: &str = "paper";
/// Key of the gravity-off run of the paper preset.
pub const GRAVITY_OFF: &str = "gravity_off";

/// The paper preset with `duration`, gravity and motors changed, on the options' backend.
pub fn delta_config(
    opts: &Options,
    duration: f64,
    gravity: bool,
    motors: Option<[MotorProfile; 3]>,
) -> DeltaConfig {
    let Config::Delta(mut c) = Config::paper() else {
        unreachable!("the paper preset is a Delta")
    };
    c.duration = duration;
    c.gravity = gravity;
    c.backend = opts.backend;
    if opts.backend == DeltaBackend::Reduced {
        // The largest step dividing the 1 ms sample period that RK4 integrates stably and
        // converged (0.003 % against 1e-4 s; BENCHMARKS.md (h)); the simulator refuses a step
        // outside RK4's stability region.
        c.reduced_dt = 5e-4;
    }
    if let Some(n) = opts.substeps {
        c.substeps = n;
    }
    if let Some(m) = motors {
        c.motors = m;
    }
    c
}

/// The headline config (paper preset, `opts.duration`, gravity on or off).
pub fn headline_config(opts: &Options, gravity: bool) -> DeltaConfig {
    delta_config(opts, opts.duration, gravity, None)
}

/// The headline run (`gravity` on: [`PAPER`], off: [`GRAVITY_OFF`]).
pub fn headline_run(opts: &Options, gravity: bool) -> Run {
    Run {
        key: if gravity { PAPER } else { GRAVITY_OFF }.into(),
        config: Config::Delta(headline_config(opts, gravity)),
    }
}

/// Every motor `A sin(2π f r_k t)` with the paper's frequency ratios r = (1, 0.75, 1.2).
pub fn sweep_motors(amplitude: f64, f: f64) -> [MotorProfile; 3] {
    [1.0, 0.75, 1.2].map(|r| MotorProfile::Sine {
        offset: 0.0,
        amplitude,
        frequency_hz: f * r,
        phase: 0.0,
    })
}

/// The hub-driven link (paper Fig. 2 setting): clamped root on a 0.15 m hub, θ = 0.5 sin(2π·3 t).
pub fn hub_config(duration: f64, gravity: bool) -> HubConfig {
    HubConfig {
        duration,
        gravity,
        ..HubConfig::default()
    }
}
