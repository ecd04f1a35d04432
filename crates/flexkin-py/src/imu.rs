//! `flexkin.imu_readings`: the platform IMU's gyro samples turned into the closed-loop sensor's
//! platform-rotation readings by the core's `flexkin::imu::ImuChannel` (attitude integrated
//! from a known start, bias removed, the rotation vector's rates).

use flexkin::imu::{GyroAttitude, ImuChannel, ImuError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{F64Arg, array, check_finite_rows};
use crate::errors::{Kind, err};

fn imu_err(e: &ImuError) -> PyErr {
    let kind = match e {
        ImuError::NonFinite { .. } => Kind::NonFinite,
        _ => Kind::InvalidParameter,
    };
    err(kind, format!("imu_readings: {e}"))
}

/// A `(3,)` float argument, or the default.
fn three(o: Option<&Bound<'_, PyAny>>, name: &'static str) -> PyResult<[f64; 3]> {
    let Some(o) = o else { return Ok([0.0; 3]) };
    let a = F64Arg::new(o, name)?;
    if a.shape() != [3] {
        return Err(a.shape_err("(3,)"));
    }
    a.check_finite()?;
    let d = a.data();
    Ok([d[0], d[1], d[2]])
}

/// The IMU's readings for `LoopSensor` arrangements D and E from gyro samples; see the stub.
#[pyfunction]
#[pyo3(signature = (omega, sample_rate, *, initial = None, bias = None))]
pub fn imu_readings<'py>(
    py: Python<'py>,
    omega: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::arrays::float)] sample_rate: f64,
    initial: Option<&Bound<'py, PyAny>>,
    bias: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let w = F64Arg::new(omega, "omega")?;
    let n = match w.shape() {
        [n, 3] => *n,
        _ => return Err(w.shape_err("(n, 3)")),
    };
    let data = w.data();
    check_finite_rows(&data, "omega", 3, "sample", "axis")?;
    let (start, b) = (three(initial, "initial")?, three(bias, "bias")?);
    let mut att = GyroAttitude::new(start, sample_rate).map_err(|e| imu_err(&e))?;
    att.calibrate_at_rest(&[b]).map_err(|e| imu_err(&e))?;
    let mut ch = ImuChannel::new(att);
    // The loop runs without the GIL (as estimate_batch's).
    let out = py
        .detach(|| {
            let mut out: [Vec<f64>; 3] = Default::default();
            for v in &mut out {
                v.reserve(3 * n);
            }
            for k in 0..n {
                let s = ch
                    .read([data[3 * k], data[3 * k + 1], data[3 * k + 2]])
                    .map_err(|e| (k, e))?;
                for (v, x) in out
                    .iter_mut()
                    .zip([s.rotation, s.rotation_rate, s.rotation_acc])
                {
                    v.extend_from_slice(&x);
                }
            }
            Ok(out)
        })
        .map_err(|(k, e): (usize, _)| {
            err(
                Kind::InvalidParameter,
                format!("imu_readings: sample {k}: {e}"),
            )
        })?;
    let d = PyDict::new(py);
    for (key, v) in ["rotation", "rotation_rate", "rotation_acc"]
        .into_iter()
        .zip(out)
    {
        d.set_item(key, array(py, &[n, 3], v)?)?;
    }
    Ok(d)
}
