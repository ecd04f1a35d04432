//! `flexkin.ModeObserver`: the forced-mode observer of `flexkin::encoder::ModeObserver` (one
//! modal coordinate measured directly, an oscillator driven by a force it estimates), over
//! whole series.

use flexkin::encoder::{EncoderError, ModeObserver as CoreModeObserver};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{F64Arg, array};

/// The forced-mode observer (see the stub).
#[pyclass(module = "flexkin", name = "ModeObserver", frozen)]
pub struct ModeObserver {
    core: CoreModeObserver,
    omega: f64,
    zeta: f64,
    sample_rate: f64,
    measurement_variance: f64,
    forcing_noise: f64,
}

fn obs_err(e: &EncoderError) -> PyErr {
    crate::encoder::enc_err("ModeObserver", e)
}

#[pymethods]
impl ModeObserver {
    #[new]
    #[pyo3(signature = (omega, zeta, sample_rate, measurement_variance, forcing_noise))]
    fn new(
        #[pyo3(from_py_with = crate::arrays::float)] omega: f64,
        #[pyo3(from_py_with = crate::arrays::float)] zeta: f64,
        #[pyo3(from_py_with = crate::arrays::float)] sample_rate: f64,
        #[pyo3(from_py_with = crate::arrays::float)] measurement_variance: f64,
        #[pyo3(from_py_with = crate::arrays::float)] forcing_noise: f64,
    ) -> PyResult<Self> {
        let core = CoreModeObserver::new(
            omega,
            zeta,
            sample_rate,
            measurement_variance,
            forcing_noise,
        )
        .map_err(|e| obs_err(&e))?;
        Ok(Self {
            core,
            omega,
            zeta,
            sample_rate,
            measurement_variance,
            forcing_noise,
        })
    }

    #[getter]
    fn omega(&self) -> f64 {
        self.omega
    }
    #[getter]
    fn zeta(&self) -> f64 {
        self.zeta
    }
    #[getter]
    fn sample_rate(&self) -> f64 {
        self.sample_rate
    }
    #[getter]
    fn measurement_variance(&self) -> f64 {
        self.measurement_variance
    }
    #[getter]
    fn forcing_noise(&self) -> f64 {
        self.forcing_noise
    }
    #[getter]
    fn innovation_variance(&self) -> f64 {
        self.core.innovation_variance()
    }

    fn __repr__(&self) -> String {
        format!(
            "ModeObserver(omega={}, zeta={}, sample_rate={}, measurement_variance={:e}, forcing_noise={:e})",
            self.omega, self.zeta, self.sample_rate, self.measurement_variance, self.forcing_noise
        )
    }

    /// Steady-state gain, state order [a, ȧ, f, ḟ] (SI).
    fn gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArrayDyn<f64>>> {
        array(py, &[4], self.core.gain().to_vec())
    }

    /// Runs a fresh copy of the observer over a series of measurements; see the stub.
    fn run<'py>(&self, py: Python<'py>, y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let arg = F64Arg::new(y, "y")?;
        if arg.shape().len() != 1 {
            return Err(arg.shape_err("(n,)"));
        }
        arg.check_finite()?;
        let data = arg.data();
        let n = data.len();
        let mut obs = self.core;
        // The loop runs without the GIL (as estimate_batch's); an update fails only when it
        // would overflow the state.
        let out = py
            .detach(|| -> Result<[Vec<f64>; 5], (usize, EncoderError)> {
                let mut out: [Vec<f64>; 5] = Default::default();
                for v in &mut out {
                    v.reserve(n);
                }
                for (k, &yk) in data.iter().enumerate() {
                    let e = obs.update(yk).map_err(|e| (k, e))?;
                    for (v, x) in
                        out.iter_mut()
                            .zip([e.value, e.rate, e.acceleration, e.force, e.innovation])
                    {
                        v.push(x);
                    }
                }
                Ok(out)
            })
            .map_err(|(k, e)| {
                crate::encoder::enc_err(
                    &format!("ModeObserver.run: argument 'y' at sample {k}"),
                    &e,
                )
            })?;
        let d = PyDict::new(py);
        for (key, v) in ["value", "rate", "acceleration", "force", "innovation"]
            .into_iter()
            .zip(out)
        {
            d.set_item(key, array(py, &[n], v)?)?;
        }
        Ok(d)
    }
}
