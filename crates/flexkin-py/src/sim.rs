//! The reference simulator `flexkin_sim` from Python: config parsing and validation, a run with
//! a progress callback (GIL released between callbacks), and the record as arrays. The Python
//! layer (`flexkin/_sim.py`) turns the result into a `flexkin.Record`.

use flexkin_sim::{Config, Progress, SimError};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::arrays::array;
use crate::errors::{Kind, err};

/// The error class of a simulator error.
pub(crate) fn sim_kind(e: &SimError) -> Kind {
    match e {
        SimError::InvalidConfig { .. } | SimError::Parse(_) => Kind::InvalidParameter,
        SimError::Unreachable(_) => Kind::Unreachable,
        _ => Kind::Simulation,
    }
}

fn sim_err(e: &SimError) -> PyErr {
    err(sim_kind(e), format!("simulate: {e}"))
}

/// Parses and validates a config (needs no GIL: the sweep calls it detached).
pub(crate) fn parse(kind: &str, text: &str) -> Result<Config, SimError> {
    let cfg = match kind {
        "json" => Config::from_json_str(text),
        "toml" => Config::from_toml_str(text),
        other => {
            return Err(SimError::Parse(format!(
                "config format must be 'json' or 'toml', got {other:?}"
            )));
        }
    }?;
    cfg.validate()?;
    Ok(cfg)
}

/// The named preset configs as JSON text: "paper" (the Delta under eq. 40, 0–5 s), "delta"
/// (same), "hub", "cantilever".
#[pyfunction]
pub fn sim_preset_json(name: &str) -> PyResult<String> {
    let cfg = match name {
        "paper" | "delta" => Config::paper(),
        "hub" => Config::Hub(Default::default()),
        "cantilever" => Config::Cantilever(Default::default()),
        other => {
            return Err(err(
                Kind::InvalidParameter,
                format!(
                    "argument 'config': unknown preset {other:?} (presets: 'paper', 'delta', 'hub', 'cantilever')"
                ),
            ));
        }
    };
    serde_json::to_string(&cfg).map_err(|e| err(Kind::InvalidParameter, e.to_string()))
}

/// Parses and validates a config (JSON or TOML text) and returns it as normalised JSON with
/// every default filled in.
#[pyfunction]
pub fn sim_validate(kind: &str, text: &str) -> PyResult<String> {
    let cfg = parse(kind, text).map_err(|e| sim_err(&e))?;
    serde_json::to_string(&cfg).map_err(|e| err(Kind::InvalidParameter, e.to_string()))
}

/// Runs a config (JSON or TOML text). `progress`, if given, is called as `progress(t, duration)`
/// about 200 times and at least every 0.1 s (Ctrl-C is checked there too); a false return value cancels. Returns `(names, data (samples, columns),
/// metadata_json)`.
#[pyfunction]
#[pyo3(signature = (kind, text, progress = None))]
pub fn sim_run<'py>(
    py: Python<'py>,
    kind: &str,
    text: &str,
    progress: Option<Py<PyAny>>,
) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyArrayDyn<f64>>, String)> {
    let cfg = parse(kind, text).map_err(|e| sim_err(&e))?;
    // A Python exception raised by the callback (or a pending KeyboardInterrupt) cancels the run
    // and is re-raised afterwards.
    let mut pending: Option<PyErr> = None;
    let result = py.detach(|| {
        let mut cb = |p: Progress| -> bool {
            Python::attach(|py| {
                if let Err(e) = py.check_signals() {
                    pending = Some(e);
                    return false;
                }
                let Some(f) = &progress else { return true };
                match f.call1(py, (p.t, p.duration)) {
                    Ok(v) => v.bind(py).is_truthy().unwrap_or(true) || v.bind(py).is_none(),
                    Err(e) => {
                        pending = Some(e);
                        false
                    }
                }
            })
        };
        flexkin_sim::simulate_with_progress(&cfg, &mut cb)
    });
    if let Some(e) = pending {
        return Err(e);
    }
    let record = result.map_err(|e| sim_err(&e))?;
    record_arrays(py, &record)
}

/// A record as `(names, data (samples, columns), metadata_json)`.
#[allow(clippy::type_complexity)]
pub(crate) fn record_arrays<'py>(
    py: Python<'py>,
    record: &flexkin_sim::Record,
) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyArrayDyn<f64>>, String)> {
    let names = PyList::new(py, record.columns.iter().map(|c| c.name.as_str()))?;
    let (rows, cols) = (record.len(), record.columns.len());
    let mut data = vec![0.0; rows * cols];
    for (j, c) in record.columns.iter().enumerate() {
        for (i, v) in c.data.iter().enumerate() {
            data[i * cols + j] = *v;
        }
    }
    let meta = flexkin_sim::output::metadata_json(record);
    Ok((names, array(py, &[rows, cols], data)?, meta))
}
