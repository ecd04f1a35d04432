//! Python bindings: the private native module `flexkin._native`, re-exported by
//! `python/flexkin/__init__.py`.
use pyo3::prelude::*;

/// The native module. Its public names are re-exported (with `__all__`) by the `flexkin` package.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
