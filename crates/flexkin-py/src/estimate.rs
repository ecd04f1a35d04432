//! `flexkin estimate` from Python: a robot's encoder log through the robot file's sensor, with
//! the same reader and estimator as the command (`flexkin_robot::LogReader`,
//! `flexkin_robot::LogEstimator`), so the estimates are the CLI's bit for bit. The Python layer
//! (`flexkin/_estimate.py`) turns the result into a `flexkin.Record`.

use std::path::Path;

use flexkin_robot::{
    ESTIMATE_COLUMNS, LogEstimator, LogOptions, LogReader, LogUnits, Robot, estimate_columns,
};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::arrays::array;
use crate::errors::{Kind, err};

/// Estimates from the log at `log` with the robot file at `robot`; returns `(names, data
/// (estimates, columns), metadata_json)`. `units` is `"counts"` or `"rad"`. Bad files raise
/// `InvalidParameterError` with the command's message (file, line, column).
#[pyfunction]
#[pyo3(signature = (robot, log, units = "counts", max_joint_speed = flexkin_robot::MAX_JOINT_SPEED, time_tolerance = flexkin_robot::TIME_TOLERANCE))]
pub fn estimate_log_run<'py>(
    py: Python<'py>,
    robot: &str,
    log: &str,
    units: &str,
    max_joint_speed: f64,
    time_tolerance: f64,
) -> PyResult<(Bound<'py, PyList>, Bound<'py, PyArrayDyn<f64>>, String)> {
    let bad = |m: String| err(Kind::InvalidParameter, format!("estimate_log: {m}"));
    let units: LogUnits = units
        .parse()
        .map_err(|e: String| bad(format!("argument 'units': {e}")))?;
    let options = LogOptions {
        units,
        max_joint_speed,
        time_tolerance,
    };
    let (robot_path, log_path) = (robot.to_string(), log.to_string());
    let result = py.detach(move || -> Result<(Vec<f64>, String), String> {
        let robot = Robot::from_path(Path::new(&robot_path)).map_err(|e| e.to_string())?;
        let mut reader =
            LogReader::open(&robot, Path::new(&log_path), options).map_err(|e| e.to_string())?;
        let file = reader.file().to_string();
        let mut est = LogEstimator::new(&robot, &file).map_err(|e| e.to_string())?;
        let mut data = Vec::new();
        let stats = est
            .run(&mut reader, "<memory>", |row, _| {
                data.extend_from_slice(&row.values());
                Ok(())
            })
            .map_err(|e| e.to_string())?;
        let sc = stats.status_counts;
        let cols: Vec<serde_json::Value> = estimate_columns()
            .iter()
            .map(|(n, u, d)| serde_json::json!({"name": n, "unit": u, "description": d}))
            .collect();
        let meta = serde_json::json!({
            "schema": "flexkin.estimate/1",
            "robot": {"file": robot_path, "name": robot.name},
            "log": {"file": file, "units": units.name(), "rows": stats.rows},
            "estimates": stats.estimates,
            "status_counts": {"ok": sc[0], "unchecked": sc[1], "ill_conditioned": sc[2], "held": sc[3]},
            "columns": cols,
        });
        Ok((data, meta.to_string()))
    });
    let (data, meta) = result.map_err(bad)?;
    let names = PyList::new(py, estimate_columns().iter().map(|c| c.0.clone()))?;
    let rows = data.len() / ESTIMATE_COLUMNS;
    Ok((names, array(py, &[rows, ESTIMATE_COLUMNS], data)?, meta))
}
