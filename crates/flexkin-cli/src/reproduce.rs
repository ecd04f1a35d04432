//! `flexkin reproduce`: the paper's validation (§4) run end to end against the reference
//! simulator, and the study the paper does not make (docs/design.md §6).
//!
//! The headline follows the paper: the Delta under the eq. 40 excitation (docs/design.md §2 reading:
//! `q_a,k = 0.5 sin(2π f_k t)`, f = 3, 2.25, 3.6 Hz, 0–5 s), each link's root-tangent tip slope
//! fed to the virtual sensor of a 3-element clamped-free model (mode 1, paper eq. 39), the TCP from
//! the flexible DKP (eq. 42). Around it: gravity off, the boundary-condition / tip-mass study, the
//! hub-driven link (paper Fig. 2 setting), quantised encoders with the online differentiator, and
//! an amplitude × frequency sweep.
//!
//! Every output file is written atomically and `summary.json` last, so an interrupted run leaves
//! no summary.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use flexkin::encoder::{Encoder, SavitzkyGolay};
use flexkin_sim::{Config, DeltaConfig, HubConfig, LinkSpec, MotorProfile, Record};
use serde::Serialize;
use serde_json::{Value, json};

use crate::metrics::{AxisError, SeriesError};
use crate::plot::{Series, line_plot};
use crate::study::{
    LinkErrors, LinkModelChoice, LinkSeries, StudyError, apply_gain, design, fitted_gain,
    kinematics_for, link_errors, link_series, motor_angles, tcp_errors, tcp_from_deflections,
};

/// What `reproduce` runs. [`Options::default`] is the full study (under 10 minutes on 2 cores).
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
    /// Simulations run at once.
    pub threads: usize,
    /// Python interpreter for the figures (`python -m flexkin.analysis`), if installed.
    pub python: Option<String>,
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
        }
    }
}

/// The paper's reported errors (§4, docs/design.md §5): relative and absolute.
pub fn paper_values() -> Value {
    json!({
        "tip_deflection": {"relative_error": 0.02, "max_abs_error": 1e-4},
        "tip_deflection_rate": {"relative_error": 0.06, "max_abs_error": 3e-3},
        "tip_deflection_acc": {"relative_error": 0.13, "max_abs_error": 0.2},
        "tcp": {
            "x": {"relative_error": 3e-4, "max_abs_error": 1e-4},
            "y": {"relative_error": 2e-4, "max_abs_error": 5e-5},
            "z": {"relative_error": 7e-5, "max_abs_error": 1.5e-5}
        }
    })
}

/// The evaluation of one Delta record with one link model.
#[derive(Clone, Debug, Serialize)]
pub struct DeltaEvaluation {
    /// The model the sensor was built from.
    pub model: LinkModelChoice,
    /// Its tip gain, m/rad, and first flexible frequency, Hz.
    pub gain: f64,
    /// First flexible frequency of the model, Hz.
    pub f1_hz: f64,
    /// Per link (1, 2, 3).
    pub links: Vec<LinkErrors>,
    /// TCP per axis from the estimated deflections (eq. 42).
    pub tcp: TcpErrors,
    #[serde(skip)]
    estimates: Vec<[Vec<f64>; 3]>,
    #[serde(skip)]
    tcp_estimate: [Vec<f64>; 3],
}

/// Per-axis TCP errors.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TcpErrors {
    /// x axis, m.
    pub x: AxisError,
    /// y axis, m.
    pub y: AxisError,
    /// z axis, m.
    pub z: AxisError,
}

impl From<[AxisError; 3]> for TcpErrors {
    fn from(a: [AxisError; 3]) -> Self {
        TcpErrors {
            x: a[0],
            y: a[1],
            z: a[2],
        }
    }
}

impl TcpErrors {
    fn max_relative(&self) -> f64 {
        self.x
            .relative_error
            .max(self.y.relative_error)
            .max(self.z.relative_error)
    }
}

fn delta_series(rec: &Record) -> Result<Vec<LinkSeries>, StudyError> {
    (1..=3)
        .map(|i| link_series(rec, &format!("l{i}_")))
        .collect()
}

/// Evaluates the virtual sensor built from `model` on a Delta record.
pub fn evaluate_delta(
    rec: &Record,
    cfg: &DeltaConfig,
    model: &LinkModelChoice,
) -> Result<DeltaEvaluation, StudyError> {
    let designed = design(&cfg.link, model)?;
    let series = delta_series(rec)?;
    let estimates: Vec<[Vec<f64>; 3]> = series
        .iter()
        .map(|s| apply_gain(designed.gain, &s.slope))
        .collect();
    let links = series
        .iter()
        .zip(&estimates)
        .map(|(s, e)| link_errors(e, &s.deflection))
        .collect::<Result<Vec<_>, _>>()?;
    let kin = kinematics_for(&cfg.geometry, &cfg.link)?;
    let motors = motor_angles(rec)?;
    let defl = [
        estimates[0][0].clone(),
        estimates[1][0].clone(),
        estimates[2][0].clone(),
    ];
    let tcp_estimate = tcp_from_deflections(&kin, &motors, &defl)?;
    let tcp = tcp_errors(&tcp_estimate, rec)?.into();
    Ok(DeltaEvaluation {
        model: model.clone(),
        gain: designed.gain,
        f1_hz: designed.f1_hz,
        links,
        tcp,
        estimates,
        tcp_estimate,
    })
}

/// TCP errors of the kinematics alone: rigid (δ = 0) and with the simulator's *true* tip
/// deflections — the floor any deflection estimate can reach with eq. 42 (platform tilt is not
/// in eq. 42, docs/design.md §6).
fn kinematic_floor(rec: &Record, cfg: &DeltaConfig) -> Result<Value, StudyError> {
    let kin = kinematics_for(&cfg.geometry, &cfg.link)?;
    let motors = motor_angles(rec)?;
    let n = motors[0].len();
    let zero = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let series = delta_series(rec)?;
    let truth = [
        series[0].deflection[0].clone(),
        series[1].deflection[0].clone(),
        series[2].deflection[0].clone(),
    ];
    let rigid: TcpErrors = tcp_errors(&tcp_from_deflections(&kin, &motors, &zero)?, rec)?.into();
    let exact: TcpErrors = tcp_errors(&tcp_from_deflections(&kin, &motors, &truth)?, rec)?.into();
    let rot = rec
        .get("platform_rot_angle")
        .map(|r| r.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    Ok(json!({
        "tcp_rigid_kinematics": rigid,
        "tcp_with_true_deflections": exact,
        "max_platform_rotation_rad": rot,
    }))
}

/// Errors with a quantised encoder (`counts` per revolution, sampled at the record's rate) on
/// the tip slope and the Savitzky–Golay differentiator (7 samples, order 4, lag 3) for rate and
/// acceleration. `real_time` compares each estimate with the truth at the same instant (what a
/// controller gets, the filter's delay included); `aligned` with the truth at the estimate's own
/// time stamp (the differentiator's accuracy alone).
fn encoder_errors(
    series: &LinkSeries,
    gain: f64,
    counts: u64,
    sample_rate: f64,
) -> Result<(LinkErrors, LinkErrors, f64, Vec<f64>), StudyError> {
    let e = |x: flexkin::encoder::EncoderError| StudyError(format!("encoder {counts}: {x}"));
    let mut enc = Encoder::new(counts, sample_rate).map_err(e)?;
    let mut sg = SavitzkyGolay::<7>::for_encoder(&enc, 4, 3).map_err(e)?;
    let lag = sg.lag();
    let n = series.slope[0].len();
    let mut est = [Vec::new(), Vec::new(), Vec::new()];
    let mut first = None;
    let mut quantised = Vec::with_capacity(n);
    for (k, &theta) in series.slope[0].iter().enumerate() {
        let c = enc.read(theta).map_err(e)?;
        quantised.push(gain * enc.angle(c));
        if let Some(d) = sg.push(c) {
            first.get_or_insert(k);
            est[0].push(gain * enc.angle(c));
            est[1].push(gain * d.rate);
            est[2].push(gain * d.acceleration);
        }
    }
    let first =
        first.ok_or_else(|| StudyError("record shorter than the differentiator window".into()))?;
    let truth_rt: [Vec<f64>; 3] = series.deflection.clone().map(|v| v[first..].to_vec());
    let real_time = link_errors(&est, &truth_rt)?;
    // Aligned: rate/acc refer to sample k − lag; the position is undelayed.
    let m = est[1].len();
    let aligned_truth = [
        truth_rt[0].clone(),
        series.deflection[1][first - lag..first - lag + m].to_vec(),
        series.deflection[2][first - lag..first - lag + m].to_vec(),
    ];
    let aligned = link_errors(&est, &aligned_truth)?;
    Ok((real_time, aligned, sg.delay(), quantised))
}

/// A Delta config of the paper preset with `duration`, gravity and motors changed.
fn delta_config(duration: f64, gravity: bool, motors: Option<[MotorProfile; 3]>) -> DeltaConfig {
    let Config::Delta(mut c) = Config::paper() else {
        unreachable!("the paper preset is a Delta")
    };
    c.duration = duration;
    c.gravity = gravity;
    if let Some(m) = motors {
        c.motors = m;
    }
    c
}

fn sweep_motors(amplitude: f64, f: f64) -> [MotorProfile; 3] {
    [1.0, 0.75, 1.2].map(|r| MotorProfile::Sine {
        offset: 0.0,
        amplitude,
        frequency_hz: f * r,
        phase: 0.0,
    })
}

/// The hub-driven link (paper Fig. 2 setting): clamped root on a 0.15 m hub, θ = 0.5 sin(2π·3 t).
fn hub_config(duration: f64, gravity: bool) -> HubConfig {
    HubConfig {
        duration,
        gravity,
        ..HubConfig::default()
    }
}

/// Runs `jobs` on `threads` workers, calling `tick(dt_simulated)` as they advance.
fn run_all(
    jobs: &[Config],
    threads: usize,
    tick: &(dyn Fn(f64) + Sync),
) -> Vec<Result<Record, String>> {
    let next = Mutex::new(0usize);
    let results: Mutex<Vec<Option<Result<Record, String>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let k = {
                        let mut n = next.lock().unwrap_or_else(|p| p.into_inner());
                        let k = *n;
                        *n += 1;
                        k
                    };
                    let Some(cfg) = jobs.get(k) else { break };
                    let mut last = 0.0;
                    let r = flexkin_sim::simulate_with_progress(cfg, &mut |p| {
                        tick(p.t - last);
                        last = p.t;
                        true
                    })
                    .map_err(|e| e.to_string());
                    results.lock().unwrap_or_else(|p| p.into_inner())[k] = Some(r);
                }
            });
        }
    });
    results
        .into_inner()
        .unwrap_or_else(|p| p.into_inner())
        .into_iter()
        .map(|r| r.unwrap_or_else(|| Err("not run".into())))
        .collect()
}

/// Total simulated seconds of a full run with `opts` (for a progress bar).
pub fn simulated_seconds(opts: &Options) -> f64 {
    2.0 * opts.duration
        + 2.0 * opts.hub_duration
        + opts.sweep_duration * (opts.sweep_amplitudes.len() * opts.sweep_frequencies.len()) as f64
        + crate::mismatch::simulated_seconds(opts.duration.min(crate::mismatch::DURATION))
}

/// What a run produced.
pub struct Outcome {
    /// The `summary.json` content.
    pub summary: Value,
    /// The printed report.
    pub report: String,
    /// Named partial failures (empty when everything ran).
    pub failures: Vec<String>,
}

fn write_atomic(path: &Path, text: &str) -> Result<(), StudyError> {
    flexkin_sim::output::write_atomic(path, text.as_bytes())
        .map_err(|e| StudyError(format!("writing {}: {e}", path.display())))
}

fn pct(x: f64) -> String {
    format!("{:.3} %", 100.0 * x)
}

fn link_rows(out: &mut String, label: &str, links: &[LinkErrors]) {
    use std::fmt::Write;
    for (i, l) in links.iter().enumerate() {
        let rows: [(&str, &SeriesError, &str, &str); 3] = [
            ("tip deflection", &l.tip_deflection, "m", "< 2 % (< 1e-4 m)"),
            (
                "  velocity",
                &l.tip_deflection_rate,
                "m/s",
                "< 6 % (3e-3 m/s)",
            ),
            (
                "  acceleration",
                &l.tip_deflection_acc,
                "m/s²",
                "< 13 % (0.2 m/s²)",
            ),
        ];
        for (name, e, unit, paper) in rows {
            let _ = writeln!(
                out,
                "  {label:<10} link {}  {name:<16} {:>11.3e} {unit:<5} of {:>9.3e}  {:>10}   paper {paper}",
                i + 1,
                e.max_abs_error,
                e.max_abs_truth,
                pct(e.relative_error)
            );
        }
    }
}

fn tcp_rows(out: &mut String, label: &str, t: &TcpErrors) {
    use std::fmt::Write;
    let paper = ["0.03 % (1e-4 m)", "0.02 % (5e-5 m)", "0.007 % (1.5e-5 m)"];
    for (k, (axis, e)) in [("x", t.x), ("y", t.y), ("z", t.z)].iter().enumerate() {
        let _ = writeln!(
            out,
            "  {label:<10} TCP {axis}         {:>11.3e} m     of range {:>7.4} m  {:>10}   paper {}",
            e.max_abs_error,
            e.range,
            pct(e.relative_error),
            paper[k]
        );
    }
}

fn describe_reference(cfg: &DeltaConfig) -> String {
    let h = cfg.dt / cfg.substeps as f64;
    let omega1 = cfg.link.clamped_free_omega(0);
    format!(
        "reference: flexkin-sim flexible Delta (rapier multibodies), N = {} segments per link, dt = {:e} s × {} substeps, \
         damping ζ1 = {} (+ numerical ≈ {:.4} at f1), gravity {}, {} s, sample rate {} Hz",
        cfg.segments,
        cfg.dt,
        cfg.substeps,
        cfg.damping_ratio,
        omega1 * h / 2.0,
        if cfg.gravity { "on" } else { "off" },
        cfg.duration,
        cfg.sample_rate
    )
}

fn estimates_csv(t: &[f64], ev: &DeltaEvaluation) -> String {
    use std::fmt::Write;
    let mut s = String::from("t");
    for i in 1..=3 {
        for q in [
            "tip_deflection",
            "tip_deflection_rate",
            "tip_deflection_acc",
        ] {
            let _ = write!(s, ",l{i}_{q}_est");
        }
    }
    s.push_str(",tcp_x_est,tcp_y_est,tcp_z_est\n");
    for (k, tk) in t.iter().enumerate() {
        let _ = write!(s, "{tk:?}");
        for e in &ev.estimates {
            for q in e {
                let _ = write!(s, ",{:?}", q[k]);
            }
        }
        for axis in &ev.tcp_estimate {
            let _ = write!(s, ",{:?}", axis[k]);
        }
        s.push('\n');
    }
    s
}

fn save_run(dir: &Path, stem: &str, rec: &Record) -> Result<(), StudyError> {
    flexkin_sim::output::write_record(rec, dir, stem)
        .map(|_| ())
        .map_err(|e| StudyError(format!("writing {stem}: {e}")))
}

/// One quasi-static check's result (summary part, within the bound) and its report text.
type QuasiStaticRun = (Result<(Value, bool), StudyError>, String);

/// Runs the whole study, writes every output under `opts.out` and returns the summary and report.
/// The headline failing is an error; a failing side study is recorded in `failures` and the rest
/// still runs.
pub fn run(opts: &Options, tick: &(dyn Fn(f64) + Sync)) -> Result<Outcome, StudyError> {
    use std::fmt::Write;
    let started = std::time::Instant::now();
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| StudyError(format!("creating {}: {e}", opts.out.display())))?;
    // A summary from an earlier run must not survive a run that is interrupted.
    let summary_path = opts.out.join("summary.json");
    if summary_path.exists() {
        std::fs::remove_file(&summary_path)
            .map_err(|e| StudyError(format!("removing old {}: {e}", summary_path.display())))?;
    }
    let mut failures = Vec::new();
    let paper_cfg = delta_config(opts.duration, true, None);
    let nograv_cfg = delta_config(opts.duration, false, None);
    let hub_cfgs = [
        hub_config(opts.hub_duration, true),
        hub_config(opts.hub_duration, false),
    ];
    let mut jobs = vec![
        Config::Delta(paper_cfg.clone()),
        Config::Delta(nograv_cfg.clone()),
        Config::Hub(hub_cfgs[0].clone()),
        Config::Hub(hub_cfgs[1].clone()),
    ];
    let mut sweep_points = Vec::new();
    for &a in &opts.sweep_amplitudes {
        for &f in &opts.sweep_frequencies {
            sweep_points.push((a, f));
            jobs.push(Config::Delta(delta_config(
                opts.sweep_duration,
                true,
                Some(sweep_motors(a, f)),
            )));
        }
    }
    // Issue 17: the model-mismatch robots, run last (crate::mismatch).
    let mismatch_duration = opts.duration.min(crate::mismatch::DURATION);
    jobs.extend(crate::mismatch::jobs(&paper_cfg, mismatch_duration));
    let sim_started = std::time::Instant::now();
    let mut records = run_all(&jobs, opts.threads, tick).into_iter();
    let sim_wall = sim_started.elapsed().as_secs_f64();
    let paper_rec = records
        .next()
        .unwrap_or_else(|| Err("not run".into()))
        .map_err(|e| StudyError(format!("headline simulation failed: {e}")))?;
    let nograv_rec = records.next().unwrap_or_else(|| Err("not run".into()));
    let hub_recs = [
        records.next().unwrap_or_else(|| Err("not run".into())),
        records.next().unwrap_or_else(|| Err("not run".into())),
    ];
    let mut sweep_recs: Vec<_> = records.collect();
    let mismatch_recs = sweep_recs.split_off(sweep_points.len());

    // Headline.
    let paper_model = LinkModelChoice::paper();
    let headline = evaluate_delta(&paper_rec, &paper_cfg, &paper_model)?;
    let floor = kinematic_floor(&paper_rec, &paper_cfg)?;
    let t = paper_rec
        .get("t")
        .ok_or_else(|| StudyError("record has no t".into()))?
        .to_vec();
    let paper_dir = opts.out.join("paper");
    save_run(&paper_dir, "simulation", &paper_rec)?;
    write_atomic(
        &paper_dir.join("estimates.csv"),
        &estimates_csv(&t, &headline),
    )?;

    let mut report = String::new();
    let _ = writeln!(
        report,
        "flexkin reproduce — Bengoa et al., Sensors 2017, §4 (paper's validation) against the flexkin reference"
    );
    let _ = writeln!(report, "{}", describe_reference(&paper_cfg));
    let _ = writeln!(
        report,
        "excitation: eq. 40 read as prescribed motor angles q_a,k = 0.5 sin(2π f_k t), f = 3, 2.25, 3.6 Hz (docs/design.md §2)"
    );
    let _ = writeln!(
        report,
        "estimator: 3-element clamped-free model, mode 1, tip-slope input = the simulator's root-tangent tip slope \
         (the paper's idealised sensor), g = {:.5} m/rad, model f1 = {:.3} Hz",
        headline.gain, headline.f1_hz
    );
    let _ = writeln!(
        report,
        "\nHeadline (gravity on): max |error| of max |truth| → % ; TCP: % of range"
    );
    link_rows(&mut report, "paper", &headline.links);
    tcp_rows(&mut report, "paper", &headline.tcp);
    let _ = writeln!(
        report,
        "  kinematics alone: rigid FK TCP error x/y/z = {}; eq. 42 with the TRUE deflections = {}; max platform rotation {} rad",
        fmt_tcp(&floor["tcp_rigid_kinematics"]),
        fmt_tcp(&floor["tcp_with_true_deflections"]),
        floor["max_platform_rotation_rad"]
    );

    // Gravity off.
    let mut nograv_saved = None;
    let nograv = match nograv_rec {
        Ok(rec) => match evaluate_delta(&rec, &nograv_cfg, &paper_model) {
            Ok(ev) => {
                let _ = writeln!(report, "\nGravity off, same excitation:");
                link_rows(&mut report, "no gravity", &ev.links);
                tcp_rows(&mut report, "no gravity", &ev.tcp);
                save_run(&opts.out.join("gravity_off"), "simulation", &rec)?;
                let fl = kinematic_floor(&rec, &nograv_cfg)?;
                nograv_saved = Some(rec);
                json!({"evaluation": ev, "kinematics": fl})
            }
            Err(e) => {
                failures.push(format!("gravity-off evaluation: {e}"));
                Value::Null
            }
        },
        Err(e) => {
            failures.push(format!("gravity-off simulation: {e}"));
            Value::Null
        }
    };

    // The reference's dynamics against its quasi-static bound, both runs at once.
    let _ = writeln!(
        report,
        "\nReference check (d'Alembert quasi-static bound): low-passed dynamic / quasi-static must lie in [{:.2}, {:.2}]",
        crate::quasi_static::BOUND.0,
        crate::quasi_static::BOUND.1
    );
    let (qs_on, qs_off) = std::thread::scope(|s| {
        let on = s.spawn(|| {
            let mut r = String::new();
            let v = crate::quasi_static::study("gravity on", &paper_rec, &paper_cfg, &mut r);
            (v, r)
        });
        let off = nograv_saved.as_ref().map(|rec| {
            s.spawn(|| {
                let mut r = String::new();
                let v = crate::quasi_static::study("gravity off", rec, &nograv_cfg, &mut r);
                (v, r)
            })
        });
        (on.join().ok(), off.and_then(|h| h.join().ok()))
    });
    let mut qs_part = |name: &str, res: Option<QuasiStaticRun>| match res {
        Some((Ok((v, ok)), text)) => {
            report.push_str(&text);
            if !ok {
                failures.push(format!(
                    "quasi-static check ({name}): a ratio lies outside the bound (report.txt)"
                ));
            }
            v
        }
        Some((Err(e), _)) => {
            failures.push(e.to_string());
            Value::Null
        }
        None => Value::Null,
    };
    let quasi_static_check = json!({
        "settings": crate::quasi_static::settings(),
        "gravity_on": qs_part("gravity on", qs_on),
        "gravity_off": qs_part("gravity off", qs_off),
    });

    // The closed-loop sensor: arrangements A/B/C from real joint readings.
    let _ = writeln!(
        report,
        "\nClosed-loop sensor (flexkin::closed_loop): loop closure eq. 41 with pinned-pinned link modes, \
         platform pose (tilt included) solved from the joint readings; gravity on, same run. Variants: {}",
        crate::closed_loop::VARIANTS
            .iter()
            .map(|v| format!("{} = {} mode(s), {}", v.label, v.modes, v.measured))
            .collect::<Vec<_>>()
            .join("; ")
    );
    let closed_loop_on = match crate::closed_loop::study(
        &paper_rec,
        &paper_cfg,
        &opts.closed_loop_counts,
        &mut report,
    ) {
        Ok(v) => v,
        Err(e) => {
            failures.push(format!("closed-loop sensor (gravity on): {e}"));
            Value::Null
        }
    };
    let closed_loop_off = match &nograv_saved {
        Some(rec) => {
            let _ = writeln!(report, "\nClosed-loop sensor, gravity off:");
            match crate::closed_loop::study(rec, &nograv_cfg, &opts.closed_loop_counts, &mut report)
            {
                Ok(v) => v,
                Err(e) => {
                    failures.push(format!("closed-loop sensor (gravity off): {e}"));
                    Value::Null
                }
            }
        }
        None => Value::Null,
    };

    let mismatch =
        crate::mismatch::study(&paper_cfg, mismatch_duration, &mismatch_recs, &mut report)
            .unwrap_or_else(|e| {
                failures.push(format!("model-mismatch study: {e}"));
                Value::Null
            });

    // Boundary conditions and tip mass.
    let tip_mass = paper_cfg.geometry.platform_mass / 3.0;
    let mut bc_rows = Vec::new();
    let _ = writeln!(
        report,
        "\nBoundary conditions and tip mass (same run; modes seen from the root tangent; tip mass = m_p/3 = {tip_mass:.4} kg):"
    );
    let _ = writeln!(
        report,
        "  {:<30} {:>9} {:>9}   {:>9} {:>9} {:>9}   {:>9}",
        "model", "g [m/rad]", "f1 [Hz]", "defl %", "vel %", "acc %", "TCP %"
    );
    for bc in [
        "clamped-free",
        "clamped-pinned",
        "pinned-pinned",
        "pinned-free",
        "free-free",
        "clamped-clamped",
    ] {
        for m in [0.0, tip_mass] {
            let choice = LinkModelChoice::new(bc, m);
            match evaluate_delta(&paper_rec, &paper_cfg, &choice) {
                Ok(ev) => {
                    let worst =
                        |f: fn(&LinkErrors) -> f64| ev.links.iter().map(f).fold(0.0, f64::max);
                    let _ = writeln!(
                        report,
                        "  {:<30} {:>9.5} {:>9.3}   {:>9.3} {:>9.3} {:>9.3}   {:>9.4}",
                        choice.label,
                        ev.gain + 0.0,
                        ev.f1_hz,
                        100.0 * worst(|l| l.tip_deflection.relative_error),
                        100.0 * worst(|l| l.tip_deflection_rate.relative_error),
                        100.0 * worst(|l| l.tip_deflection_acc.relative_error),
                        100.0 * ev.tcp.max_relative()
                    );
                    bc_rows.push(ev);
                }
                Err(e) => {
                    let _ = writeln!(report, "  {:<30} not usable: {e}", choice.label);
                    bc_rows.push_none(&choice, &e);
                }
            }
        }
    }
    let series = delta_series(&paper_rec)?;
    let fitted: Vec<f64> = series.iter().map(fitted_gain).collect();
    let fitted_errors: Vec<LinkErrors> = series
        .iter()
        .zip(&fitted)
        .map(|(s, &g)| link_errors(&apply_gain(g, &s.slope), &s.deflection))
        .collect::<Result<_, _>>()?;
    let _ = writeln!(
        report,
        "  {:<30} {:>9} {:>9}   {:>9.3} {:>9.3} {:>9.3}   (least-squares gain per link fitted to the truth: {})",
        "best constant gain (fitted)",
        "-",
        "-",
        100.0
            * fitted_errors
                .iter()
                .map(|l| l.tip_deflection.relative_error)
                .fold(0.0, f64::max),
        100.0
            * fitted_errors
                .iter()
                .map(|l| l.tip_deflection_rate.relative_error)
                .fold(0.0, f64::max),
        100.0
            * fitted_errors
                .iter()
                .map(|l| l.tip_deflection_acc.relative_error)
                .fold(0.0, f64::max),
        fitted
            .iter()
            .map(|g| format!("{g:.5}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let best = bc_rows
        .iter()
        .filter(|r| r.gain.is_finite())
        .min_by(|a, b| {
            let k = |r: &DeltaEvaluation| {
                r.links
                    .iter()
                    .map(|l| l.tip_deflection.relative_error)
                    .fold(0.0, f64::max)
            };
            let (ka, kb) = (k(a), k(b));
            if (ka - kb).abs() <= 1e-9 * ka.abs().max(kb.abs()) {
                std::cmp::Ordering::Equal
            } else {
                ka.total_cmp(&kb)
            }
        })
        .map(|r| r.model.label.clone());
    let _ = writeln!(
        report,
        "  best model by tip-deflection error: {}; the headline keeps the paper's clamped-free choice",
        best.as_deref().unwrap_or("none")
    );

    // Hub-driven link, with and without gravity (gravity switched on at t = 0 on a straight link
    // rings every mode; without it only the hub motion excites the link).
    let mut hub = Vec::new();
    for (hub_cfg, rec) in hub_cfgs.iter().zip(hub_recs) {
        let grav = if hub_cfg.gravity { "on" } else { "off" };
        let r = rec.map_err(StudyError).and_then(|rec| {
            let designed = design(&hub_cfg.link, &paper_model)?;
            let s = link_series(&rec, "")?;
            let ev = link_errors(&apply_gain(designed.gain, &s.slope), &s.deflection)?;
            save_run(&opts.out.join(format!("hub_gravity_{grav}")), "simulation", &rec)?;
            let _ = writeln!(
                report,
                "\nHub-driven link (paper Fig. 2 setting): clamped on a {} m hub, θ_hub = {} sin(2π·{} t), gravity {grav}, {} s, N = {}:",
                hub_cfg.hub_radius, hub_cfg.amplitude, hub_cfg.frequency_hz, hub_cfg.duration, hub_cfg.segments
            );
            link_rows(&mut report, "hub", std::slice::from_ref(&ev));
            Ok(json!({"config": hub_cfg, "gain": designed.gain, "link": ev}))
        });
        match r {
            Ok(v) => hub.push(v),
            Err(e) => failures.push(format!("hub (gravity {grav}): {e}")),
        }
    }

    // Real encoders.
    let _ = writeln!(
        report,
        "\nReal encoders on the same run: tip slope quantised, rate and acceleration from the Savitzky–Golay differentiator \
         (7 samples, order 4, 3-sample lag) at {} Hz; 'real time' = vs the truth now, 'aligned' = vs the truth at the filter's time stamp:",
        paper_cfg.sample_rate
    );
    let _ = writeln!(
        report,
        "  {:<31} {:>9} {:>9} {:>9}   {:>9}",
        "counts/rev, compared with", "defl %", "vel %", "acc %", "TCP %"
    );
    let kin = kinematics_for(&paper_cfg.geometry, &paper_cfg.link)?;
    let motors = motor_angles(&paper_rec)?;
    let mut encoder_rows = Vec::new();
    for &counts in &opts.encoder_counts {
        let mut rt = Vec::new();
        let mut al = Vec::new();
        let mut quantised = Vec::new();
        let mut delay = 0.0;
        let mut failed = None;
        for s in &series {
            match encoder_errors(s, headline.gain, counts, paper_cfg.sample_rate) {
                Ok((a, b, d, q)) => {
                    rt.push(a);
                    al.push(b);
                    quantised.push(q);
                    delay = d;
                }
                Err(e) => failed = Some(e),
            }
        }
        if let Some(e) = failed {
            failures.push(format!("encoder {counts}: {e}"));
            continue;
        }
        let q3 = [
            quantised[0].clone(),
            quantised[1].clone(),
            quantised[2].clone(),
        ];
        let tcp: TcpErrors =
            tcp_errors(&tcp_from_deflections(&kin, &motors, &q3)?, &paper_rec)?.into();
        // The encoder's own share: the same pipeline against the ideal-input estimate g·(θ, θ̇, θ̈).
        let mut vs_ideal = Vec::new();
        for (s, est) in series.iter().zip(&headline.estimates) {
            let as_truth = LinkSeries {
                slope: s.slope.clone(),
                deflection: est.clone(),
            };
            vs_ideal
                .push(encoder_errors(&as_truth, headline.gain, counts, paper_cfg.sample_rate)?.1);
        }
        let worst = |v: &[LinkErrors], f: fn(&LinkErrors) -> f64| {
            100.0 * v.iter().map(f).fold(0.0, f64::max)
        };
        for (label, v) in [
            ("vs truth, real time", &rt),
            ("vs truth, aligned", &al),
            ("vs ideal input, aligned", &vs_ideal),
        ] {
            let _ = writeln!(
                report,
                "  2^{:<3.0} {:<26} {:>9.3} {:>9.3} {:>9.3}   {:>9.4}",
                (counts as f64).log2(),
                label,
                worst(v, |l| l.tip_deflection.relative_error),
                worst(v, |l| l.tip_deflection_rate.relative_error),
                worst(v, |l| l.tip_deflection_acc.relative_error),
                100.0 * tcp.max_relative()
            );
        }
        encoder_rows.push(json!({
            "counts_per_rev": counts,
            "differentiator": {"kind": "savitzky-golay", "window": 7, "order": 4, "lag": 3, "delay_s": delay},
            "real_time": rt,
            "aligned": al,
            "encoder_share_aligned": vs_ideal,
            "tcp": tcp,
        }));
    }

    // Sweep.
    let mut sweep_rows = Vec::new();
    let f1 = headline.f1_hz;
    let _ = writeln!(
        report,
        "\nSweep: every motor A sin(2π f_k t), f_k = f·(1, 0.75, 1.2), {} s each; worst link, % (f1 = {f1:.3} Hz, the model's):",
        opts.sweep_duration
    );
    let _ = writeln!(
        report,
        "  {:>6} {:>6} {:>7}   {:>9} {:>9} {:>9}   {:>9}",
        "A rad", "f Hz", "f/f1", "defl %", "vel %", "acc %", "TCP %"
    );
    for ((a, f), rec) in sweep_points.iter().zip(sweep_recs) {
        let cfg = delta_config(opts.sweep_duration, true, Some(sweep_motors(*a, *f)));
        let r = rec
            .map_err(StudyError)
            .and_then(|rec| evaluate_delta(&rec, &cfg, &paper_model));
        match r {
            Ok(ev) => {
                let worst = |f: fn(&LinkErrors) -> f64| ev.links.iter().map(f).fold(0.0, f64::max);
                let row = json!({
                    "amplitude": a, "frequency_hz": f, "f_over_f1": f / f1,
                    "tip_deflection": worst(|l| l.tip_deflection.relative_error),
                    "tip_deflection_rate": worst(|l| l.tip_deflection_rate.relative_error),
                    "tip_deflection_acc": worst(|l| l.tip_deflection_acc.relative_error),
                    "tcp": ev.tcp.max_relative(),
                    "links": ev.links, "tcp_axes": ev.tcp,
                });
                let _ = writeln!(
                    report,
                    "  {:>6.2} {:>6.2} {:>7.3}   {:>9.3} {:>9.3} {:>9.3}   {:>9.4}",
                    a,
                    f,
                    f / f1,
                    100.0 * row["tip_deflection"].as_f64().unwrap_or(f64::NAN),
                    100.0 * row["tip_deflection_rate"].as_f64().unwrap_or(f64::NAN),
                    100.0 * row["tip_deflection_acc"].as_f64().unwrap_or(f64::NAN),
                    100.0 * ev.tcp.max_relative()
                );
                sweep_rows.push(row);
            }
            Err(e) => failures.push(format!("sweep A = {a} rad, f = {f} Hz: {e}")),
        }
    }
    write_sweep(&opts.out, &sweep_rows, &opts.sweep_amplitudes)?;

    let summary = json!({
        "schema": "flexkin.reproduce/1",
        "paper": paper_values(),
        "settings": {
            "options": opts,
            "reference": paper_rec.metadata,
            "excitation": "eq. 40 read as q_a,k = 0.5 sin(2π f_k t), f = 3, 2.25, 3.6 Hz (docs/design.md §2)",
            "estimator": {"model": paper_model, "gain_m_per_rad": headline.gain, "f1_hz": headline.f1_hz,
                           "input": "root-tangent tip slope recorded by the simulator (l{i}_tip_slope and its rate/acc)"},
        },
        "headline": headline,
        "kinematics": floor,
        "gravity_off": nograv,
        "quasi_static_check": quasi_static_check,
        "closed_loop": {"gravity_on": closed_loop_on, "gravity_off": closed_loop_off},
        "mismatch": mismatch,
        "bc_study": {"rows": bc_rows, "best_model": best, "fitted_gain": fitted, "fitted_gain_errors": fitted_errors},
        "hub": hub,
        "encoders": encoder_rows,
        "sweep": sweep_rows,
        "failures": failures,
        "wall_time_s": {"simulations": sim_wall, "total": started.elapsed().as_secs_f64()},
    });
    if !failures.is_empty() {
        let _ = writeln!(report, "\nPARTIAL FAILURES:");
        for f in &failures {
            let _ = writeln!(report, "  - {f}");
        }
    }
    write_atomic(&opts.out.join("report.txt"), &report)?;
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|e| StudyError(format!("serialising summary: {e}")))?;
    write_atomic(&summary_path, &(text + "\n"))?;
    Ok(Outcome {
        summary,
        report,
        failures,
    })
}

fn fmt_tcp(v: &Value) -> String {
    ["x", "y", "z"]
        .iter()
        .map(|a| {
            format!(
                "{:.3e} m ({:.3} %)",
                v[a]["max_abs_error"].as_f64().unwrap_or(f64::NAN),
                100.0 * v[a]["relative_error"].as_f64().unwrap_or(f64::NAN)
            )
        })
        .collect::<Vec<_>>()
        .join(" / ")
}

trait PushNone {
    fn push_none(&mut self, choice: &LinkModelChoice, e: &StudyError);
}

impl PushNone for Vec<DeltaEvaluation> {
    /// A model that could not be built stays in the table with NaN entries and its reason in
    /// the label, so no row disappears silently.
    fn push_none(&mut self, choice: &LinkModelChoice, e: &StudyError) {
        let ax = AxisError {
            max_abs_error: f64::NAN,
            range: f64::NAN,
            relative_error: f64::NAN,
        };
        let mut model = choice.clone();
        model.label = format!("{} (not usable: {e})", choice.label);
        self.push(DeltaEvaluation {
            model,
            gain: f64::NAN,
            f1_hz: f64::NAN,
            links: vec![],
            tcp: [ax; 3].into(),
            estimates: vec![],
            tcp_estimate: [vec![], vec![], vec![]],
        });
    }
}

fn write_sweep(out: &Path, rows: &[Value], amplitudes: &[f64]) -> Result<(), StudyError> {
    use std::fmt::Write;
    let mut csv = String::from(
        "amplitude_rad,frequency_hz,f_over_f1,tip_deflection_rel,tip_deflection_rate_rel,tip_deflection_acc_rel,tcp_rel\n",
    );
    for r in rows {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            r["amplitude"],
            r["frequency_hz"],
            r["f_over_f1"],
            r["tip_deflection"],
            r["tip_deflection_rate"],
            r["tip_deflection_acc"],
            r["tcp"]
        );
    }
    write_atomic(&out.join("sweep.csv"), &csv)?;
    for (key, name, title) in [
        (
            "tip_deflection",
            "sweep_deflection.svg",
            "tip deflection error",
        ),
        (
            "tip_deflection_rate",
            "sweep_velocity.svg",
            "tip deflection velocity error",
        ),
        (
            "tip_deflection_acc",
            "sweep_acceleration.svg",
            "tip deflection acceleration error",
        ),
    ] {
        let series: Vec<Series> = amplitudes
            .iter()
            .map(|&a| Series {
                label: format!("A = {a} rad"),
                points: rows
                    .iter()
                    .filter(|r| r["amplitude"].as_f64() == Some(a))
                    .filter_map(|r| Some((r["f_over_f1"].as_f64()?, 100.0 * r[key].as_f64()?)))
                    .collect(),
            })
            .collect();
        let svg = line_plot(
            &format!("Virtual sensor: worst-link {title} vs excitation frequency"),
            "f / f1 (motor-1 frequency over the model's first natural frequency)",
            "max |error| / max |truth|  [%]",
            &series,
        );
        write_atomic(&out.join(name), &svg)?;
    }
    Ok(())
}

/// The link spec of the paper preset (for callers that need the model without a run).
pub fn paper_link() -> LinkSpec {
    delta_config(1.0, true, None).link
}
