//! Python bindings: the private native module `flexkin._native`, re-exported by
//! `python/flexkin/__init__.py`. The user-facing documentation (units, frames, shapes) lives in
//! `python/flexkin/_native.pyi`; this crate only adapts the core crates' public APIs to numpy and
//! maps their typed errors onto the `flexkin.FlexkinError` hierarchy. No physics is implemented
//! here.
use pyo3::prelude::*;

mod arrays;
mod closed_loop;
mod delta;
mod encoder;
mod errors;
mod estimate;
mod imu;
mod link;
mod mode_observer;
mod sensor;
mod sim;
mod sweep;

/// The native module. Its public names are re-exported (with `__all__`) by the `flexkin` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    m.add_class::<delta::Delta>()?;
    m.add_class::<link::LinkModel>()?;
    m.add_class::<sensor::VirtualSensor>()?;
    m.add_class::<closed_loop::PyLoopSensor>()?;
    m.add_class::<encoder::PyEncoder>()?;
    m.add_class::<encoder::PyDifferentiator>()?;
    m.add_class::<encoder::ModalObserver>()?;
    m.add_class::<mode_observer::ModeObserver>()?;
    m.add_function(wrap_pyfunction!(encoder::required_resolution, m)?)?;
    m.add_function(wrap_pyfunction!(imu::imu_readings, m)?)?;
    m.add_function(wrap_pyfunction!(sim::sim_preset_json, m)?)?;
    m.add_function(wrap_pyfunction!(sim::sim_validate, m)?)?;
    m.add_function(wrap_pyfunction!(sim::sim_run, m)?)?;
    m.add_function(wrap_pyfunction!(estimate::estimate_log_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_point, m)?)?;
    Ok(())
}
