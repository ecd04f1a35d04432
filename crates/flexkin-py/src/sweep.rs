//! One point of `flexkin.sweep`: simulate a Delta config and evaluate one sensor on its record,
//! all in Rust with the GIL released. The evaluation is `flexkin-eval`'s (`flexkin_eval::evaluation` for
//! the paper's sensor, as `reproduce`'s sweep study uses it; `flexkin_eval::closed_loop` for the
//! closed-loop variants, exact or through encoders, as the closed-loop study uses them), so a
//! Python sweep and the main job compute the same metrics (docs/design.md §5).

use flexkin_eval::closed_loop::{self as cl, VARIANTS};
use flexkin_eval::evaluation::{
    LinkErrors, LinkModelChoice, TURNED_OVER_RAD, evaluate_delta, peak_platform_rotation, worst,
};
use flexkin_eval::metrics::AxisError;
use flexkin_sim::{Config, DeltaConfig, Record, SimError};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::errors::{Kind, err};
use crate::sim::{parse, record_arrays, sim_kind};

/// Samples of lag of the encoders' Savitzky–Golay differentiator: 3 = the centred 7-sample fit,
/// compared with the truth at its time stamp (the closed-loop study's "centred" rows); in real
/// time 0 = the undelayed endpoint fit, compared with the truth now (the sensor guide's rows).
const ENCODER_LAG: usize = 3;

type Failure = (Kind, String);

/// A point's metrics as `(name, value)` pairs, in the order of the frame's columns.
type Metrics = Vec<(&'static str, f64)>;

fn metrics(links: &[LinkErrors], tcp: [AxisError; 3], rec: &Record) -> Metrics {
    let tilt = peak_platform_rotation(rec);
    let mut m = vec![
        (
            "tip_deflection_rel",
            worst(links, |l| l.tip_deflection.relative_error),
        ),
        (
            "tip_deflection_rate_rel",
            worst(links, |l| l.tip_deflection_rate.relative_error),
        ),
        (
            "tip_deflection_acc_rel",
            worst(links, |l| l.tip_deflection_acc.relative_error),
        ),
        (
            "tip_deflection_max_abs_error",
            worst(links, |l| l.tip_deflection.max_abs_error),
        ),
        (
            "tip_deflection_max_abs_truth",
            worst(links, |l| l.tip_deflection.max_abs_truth),
        ),
        (
            "tip_deflection_rate_max_abs_error",
            worst(links, |l| l.tip_deflection_rate.max_abs_error),
        ),
        (
            "tip_deflection_acc_max_abs_error",
            worst(links, |l| l.tip_deflection_acc.max_abs_error),
        ),
    ];
    for a in 0..3 {
        m.push((
            ["tcp_x_rel", "tcp_y_rel", "tcp_z_rel"][a],
            tcp[a].relative_error,
        ));
    }
    m.push((
        "tcp_rel",
        tcp.iter()
            .map(|e| e.relative_error)
            .fold(f64::NAN, f64::max),
    ));
    for a in 0..3 {
        m.push((
            [
                "tcp_x_max_abs_error",
                "tcp_y_max_abs_error",
                "tcp_z_max_abs_error",
            ][a],
            tcp[a].max_abs_error,
        ));
    }
    m.push(("max_platform_rotation_rad", tilt.unwrap_or(f64::NAN)));
    m.push((
        "reference_valid",
        if tilt.is_none_or(|t| t <= TURNED_OVER_RAD) {
            1.0
        } else {
            0.0
        },
    ));
    m
}

fn evaluate(
    cfg: &DeltaConfig,
    rec: &Record,
    sensor: &str,
    counts_per_rev: Option<u64>,
    real_time: bool,
) -> Result<Metrics, Failure> {
    let bad = |m: String| (Kind::InvalidParameter, m);
    if sensor == "paper" {
        if counts_per_rev.is_some() {
            return Err(bad(
                "argument 'evaluate': the paper's sensor takes the recorded tip slope; \
                 counts_per_rev is for the closed-loop variants (A1, A'1, B1, B2, C1)"
                    .into(),
            ));
        }
        let ev = evaluate_delta(rec, cfg, &LinkModelChoice::paper())
            .map_err(|e| (Kind::Simulation, format!("evaluate paper: {e}")))?;
        return Ok(metrics(&ev.links, [ev.tcp.x, ev.tcp.y, ev.tcp.z], rec));
    }
    let variant = VARIANTS.iter().find(|v| v.label == sensor).ok_or_else(|| {
        bad(format!(
            "argument 'evaluate': unknown sensor {sensor:?} (sensors: 'paper', 'A1', \"A'1\", 'B1', 'B2', 'C1')"
        ))
    })?;
    let fail = |e: flexkin_eval::evaluation::StudyError| {
        (Kind::Simulation, format!("evaluate {sensor}: {e}"))
    };
    let (inp, truth) = match counts_per_rev {
        None => cl::exact_inputs(rec).map_err(fail)?,
        Some(c) => {
            let (lag, aligned) = if real_time {
                (0, false)
            } else {
                (ENCODER_LAG, true)
            };
            let (i, t, _) =
                cl::encoder_inputs(rec, c, cfg.sample_rate, lag, aligned).map_err(fail)?;
            (i, t)
        }
    };
    let ev = cl::evaluate(cfg, *variant, &inp, &truth).map_err(fail)?;
    let mut m = metrics(&ev.links, ev.tcp, rec);
    m.push(("held_samples", ev.quality.held_total() as f64));
    Ok(m)
}

fn run(
    kind: &str,
    text: &str,
    sensor: &str,
    counts_per_rev: Option<u64>,
    real_time: bool,
) -> Result<(Record, Metrics), Failure> {
    let cfg = match parse(kind, text) {
        Ok(c) => c,
        Err(e) => return Err((sim_kind(&e), format!("simulate: {e}"))),
    };
    let Config::Delta(delta) = &cfg else {
        return Err((
            Kind::InvalidParameter,
            "argument 'config': a sweep evaluates the Delta's sensors; the config's scenario must be 'delta'"
                .into(),
        ));
    };
    let rec = flexkin_sim::simulate(&cfg)
        .map_err(|e: SimError| (sim_kind(&e), format!("simulate: {e}")))?;
    let m = evaluate(delta, &rec, sensor, counts_per_rev, real_time)?;
    Ok((rec, m))
}

/// Simulates a Delta config (JSON or TOML text) and evaluates `sensor` (`"paper"`, or a
/// closed-loop variant `"A1"`, `"A'1"`, `"B1"`, `"B2"`, `"C1"`, exact or with every joint read by an
/// encoder of `counts_per_rev`: the centred 7-sample fit compared at its time stamp, or with
/// `real_time` the undelayed endpoint fit compared now) on its record, GIL released throughout.
/// Returns the metrics as
/// `(name, value)` pairs and, if `record`, the record as `sim_run` returns it.
#[pyfunction]
#[pyo3(signature = (kind, text, sensor, counts_per_rev = None, record = false, real_time = false))]
#[allow(clippy::type_complexity)]
pub fn sweep_point<'py>(
    py: Python<'py>,
    kind: &str,
    text: &str,
    sensor: &str,
    counts_per_rev: Option<u64>,
    record: bool,
    real_time: bool,
) -> PyResult<(
    Vec<(&'static str, f64)>,
    Option<(Bound<'py, PyList>, Bound<'py, PyArrayDyn<f64>>, String)>,
)> {
    let (rec, m) = py
        .detach(|| run(kind, text, sensor, counts_per_rev, real_time))
        .map_err(|(k, msg)| err(k, msg))?;
    let arrays = if record {
        Some(record_arrays(py, &rec)?)
    } else {
        None
    };
    Ok((m, arrays))
}
