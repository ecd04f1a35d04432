//! The exception hierarchy of the package, rooted at `flexkin.FlexkinError`, and the mapping of
//! the core crates' typed errors onto it.
//!
//! Classes whose cause is a bad argument also derive from `ValueError` (and `DtypeError` from
//! `TypeError` as well), so callers can catch either the flexkin class or the builtin one. The
//! classes are built at module initialisation with `type(name, bases, namespace)` because
//! pyo3's `create_exception!` allows a single base only.

use pyo3::exceptions::{PyException, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

use flexkin::delta::DeltaError;

/// Which class of the hierarchy an error belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// An invalid physical parameter or configuration value.
    InvalidParameter,
    /// An array of the wrong shape.
    Shape,
    /// An array of the wrong dtype, or an object that is no array of numbers.
    Dtype,
    /// A NaN or infinite input.
    NonFinite,
    /// A pose or assembly that does not exist.
    Unreachable,
    /// A singular configuration.
    Singular,
    /// An iterative solve that did not converge.
    Convergence,
    /// A failure while simulating.
    Simulation,
}

/// `(kind, name, doc)`, in an order where every base precedes its subclasses.
const CLASSES: [(Kind, &str, &str); 8] = [
    (
        Kind::InvalidParameter,
        "InvalidParameterError",
        "A physical parameter or configuration value is invalid (non-finite, out of range, unknown).",
    ),
    (
        Kind::Shape,
        "ShapeError",
        "An array argument has the wrong shape; the message names the argument and the shape expected.",
    ),
    (
        Kind::Dtype,
        "DtypeError",
        "An array argument is not float64 (numpy arrays of other dtypes are refused, not cast).",
    ),
    (
        Kind::NonFinite,
        "NonFiniteError",
        "An input contains NaN or infinity; the message names the argument and the first bad index.",
    ),
    (
        Kind::Unreachable,
        "UnreachableError",
        "A requested pose is outside the workspace, or motor angles admit no assembly.",
    ),
    (
        Kind::Singular,
        "SingularError",
        "A configuration is singular within the tolerance (dimensionless measure below it).",
    ),
    (
        Kind::Convergence,
        "ConvergenceError",
        "An iterative solve (Newton, eigen solver) did not converge.",
    ),
    (
        Kind::Simulation,
        "SimulationError",
        "The reference simulation failed while running (not a configuration error).",
    ),
];

/// The exception classes, created once per interpreter.
pub struct Classes {
    /// `flexkin.FlexkinError`, the root.
    pub root: Py<PyType>,
    /// Subclasses, indexed like [`CLASSES`].
    pub sub: Vec<(Kind, &'static str, Py<PyType>)>,
}

static CLASSES_CELL: PyOnceLock<Classes> = PyOnceLock::new();

fn make_class<'py>(
    py: Python<'py>,
    name: &str,
    doc: &str,
    bases: Vec<Bound<'py, PyAny>>,
) -> PyResult<Py<PyType>> {
    let ns = PyDict::new(py);
    ns.set_item("__module__", "flexkin")?;
    ns.set_item("__doc__", doc)?;
    let bases = PyTuple::new(py, bases)?;
    let ty = py
        .get_type::<PyType>()
        .call1((name, bases, ns))?
        .cast_into::<PyType>()?;
    Ok(ty.unbind())
}

fn build(py: Python<'_>) -> PyResult<Classes> {
    let root = make_class(
        py,
        "FlexkinError",
        "Root of every error raised by flexkin. Errors caused by a bad argument also derive from \
         ValueError.",
        vec![py.get_type::<PyException>().into_any()],
    )?;
    let mut sub = Vec::with_capacity(CLASSES.len());
    for (kind, name, doc) in CLASSES {
        let mut bases = vec![root.bind(py).clone().into_any()];
        match kind {
            Kind::Convergence | Kind::Simulation => {
                bases.push(py.get_type::<PyRuntimeError>().into_any())
            }
            Kind::Dtype => {
                bases.push(py.get_type::<PyValueError>().into_any());
                bases.push(py.get_type::<PyTypeError>().into_any());
            }
            _ => bases.push(py.get_type::<PyValueError>().into_any()),
        }
        sub.push((kind, name, make_class(py, name, doc, bases)?));
    }
    Ok(Classes { root, sub })
}

/// The classes, building them on first use.
pub fn classes(py: Python<'_>) -> PyResult<&Classes> {
    CLASSES_CELL.get_or_try_init(py, || build(py))
}

/// Adds `FlexkinError` and every subclass to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    let c = classes(py)?;
    m.add("FlexkinError", c.root.bind(py))?;
    for (_, name, ty) in &c.sub {
        m.add(*name, ty.bind(py))?;
    }
    Ok(())
}

/// A Python exception of the given kind with `msg`.
pub fn err(kind: Kind, msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    Python::attach(|py| match classes(py) {
        Ok(c) => {
            let ty = c
                .sub
                .iter()
                .find(|(k, _, _)| *k == kind)
                .map(|(_, _, t)| t.bind(py).clone())
                .unwrap_or_else(|| c.root.bind(py).clone());
            PyErr::from_type(ty, msg)
        }
        // Only reachable if the interpreter cannot create classes at all.
        Err(e) => e,
    })
}

/// The class of a core Delta error.
pub fn delta_kind(e: &DeltaError) -> Kind {
    match e {
        DeltaError::InvalidGeometry { .. }
        | DeltaError::InvalidOption { .. }
        | DeltaError::NoSuchArm { .. } => Kind::InvalidParameter,
        DeltaError::NonFinite { .. } => Kind::NonFinite,
        DeltaError::Unreachable { .. }
        | DeltaError::NoIntersection
        | DeltaError::DeflectionTooLarge { .. } => Kind::Unreachable,
        DeltaError::Singular { .. } => Kind::Singular,
        DeltaError::NotConverged { .. } => Kind::Convergence,
        _ => Kind::InvalidParameter,
    }
}

/// A core Delta error as a Python exception, `context` (e.g. `"Delta.inverse: p[3]"`) first.
pub fn delta_err(context: &str, e: &DeltaError) -> PyErr {
    err(delta_kind(e), format!("{context}: {e}"))
}
