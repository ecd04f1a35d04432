//! Validation of array arguments and construction of array results.
//!
//! Policy (documented in the stubs and the package docstring):
//! - a numpy array must have dtype float64; any other dtype (int, float32, bool, object, …) is
//!   refused with `DtypeError` naming the argument — never cast silently;
//! - anything else (Python float, int, list, tuple, numpy scalar) is converted with
//!   `numpy.asarray(x, dtype=float64)`; if that fails, `DtypeError`;
//! - any memory layout is accepted (non-contiguous arrays are copied);
//! - NaN or infinity raises `NonFiniteError` naming the argument and the first bad flat index;
//! - a wrong shape raises `ShapeError` naming the argument, the shape given and the one expected.

use std::borrow::Cow;

use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArray};
use numpy::{PyUntypedArrayMethods, dtype};
use pyo3::prelude::*;

use crate::errors::{Kind, err};

/// A validated float64 array argument.
pub struct F64Arg<'py> {
    arr: PyReadonlyArrayDyn<'py, f64>,
    /// The data in C order when the array is not C-contiguous: copied once, at construction,
    /// with a fallible allocation (a broadcast view can claim 10¹² elements with no memory).
    owned: Option<Vec<f64>>,
    /// Argument name, for messages.
    pub name: &'static str,
}

impl<'py> F64Arg<'py> {
    /// Converts and checks dtype (not shape, not finiteness).
    pub fn new(obj: &Bound<'py, PyAny>, name: &'static str) -> PyResult<Self> {
        let py = obj.py();
        let arr = if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
            a.clone()
        } else if let Ok(a) = obj.cast::<PyUntypedArray>() {
            let dt = a.dtype();
            return Err(err(
                Kind::Dtype,
                format!(
                    "argument '{name}' must be a float64 array, got dtype {} (convert with \
                     numpy.asarray({name}, dtype=numpy.float64) if that is intended)",
                    dt.str()?
                ),
            ));
        } else {
            let np = py.import("numpy")?;
            let f64_dtype = dtype::<f64>(py);
            let converted = np
                .getattr("asarray")?
                .call1((obj, f64_dtype))
                .map_err(|e| {
                    err(
                        Kind::Dtype,
                        format!(
                            "argument '{name}' must be a float64 array or a sequence of numbers \
                             ({}: {})",
                            obj.get_type()
                                .name()
                                .map(|n| n.to_string())
                                .unwrap_or_else(|_| "?".into()),
                            e.value(py)
                        ),
                    )
                })?;
            converted.cast_into::<PyArrayDyn<f64>>().map_err(|_| {
                err(
                    Kind::Dtype,
                    format!("argument '{name}' could not be converted to a float64 array"),
                )
            })?
        };
        let arr = arr.try_readonly().map_err(|e| {
            err(
                Kind::InvalidParameter,
                format!("argument '{name}' is being written elsewhere: {e}"),
            )
        })?;
        let owned = if arr.is_c_contiguous() {
            None
        } else {
            let n = arr.len();
            let mut v = Vec::new();
            v.try_reserve_exact(n).map_err(|_| {
                err(
                    Kind::InvalidParameter,
                    format!(
                        "argument '{name}' is a non-contiguous view of {n} elements whose copy in \
                         C order ({} bytes) cannot be allocated",
                        n.checked_mul(8)
                            .map_or("more than 2^64".to_string(), |b| b.to_string())
                    ),
                )
            })?;
            v.extend(arr.as_array().iter().copied());
            Some(v)
        };
        Ok(Self { arr, owned, name })
    }

    /// The shape.
    pub fn shape(&self) -> &[usize] {
        self.arr.shape()
    }

    /// The data in C order: the array's own memory when C-contiguous, else the copy made at
    /// construction.
    pub fn data(&self) -> Cow<'_, [f64]> {
        // `as_slice` also succeeds for Fortran-contiguous arrays, whose memory order is not the
        // logical C order the callers index by: those have `owned`.
        match (&self.owned, self.arr.as_slice()) {
            (Some(v), _) => Cow::Borrowed(v),
            (None, Ok(s)) => Cow::Borrowed(s),
            (None, Err(_)) => Cow::Owned(self.arr.as_array().iter().copied().collect()),
        }
    }

    /// Raises `NonFiniteError` if any entry is NaN or infinite.
    pub fn check_finite(&self) -> PyResult<()> {
        check_finite_slice(&self.data(), self.name)
    }

    /// Shape error naming this argument.
    pub fn shape_err(&self, expected: &str) -> PyErr {
        err(
            Kind::Shape,
            format!(
                "argument '{}' must have shape {expected}, got {}",
                self.name,
                shape_str(self.shape())
            ),
        )
    }
}

/// A shape as Python prints it: `(3,)`, `(2, 2)`, `()`.
pub fn shape_str(shape: &[usize]) -> String {
    match shape {
        [k] => format!("({k},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Raises `NonFiniteError` naming `name` and the first bad flat index.
pub fn check_finite_slice(data: &[f64], name: &str) -> PyResult<()> {
    // One pass summing is not safe (overflow of finite values); test each entry.
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(err(
            Kind::NonFinite,
            format!(
                "argument '{name}' contains a non-finite value ({}) at flat index {i}",
                data[i]
            ),
        ));
    }
    Ok(())
}

/// Raises `NonFiniteError` naming `name`, the row and the column of the first bad value of
/// C-order data with `width` values per row (e.g. `row = "sample"`, `column = "link"`).
pub fn check_finite_rows(
    data: &[f64],
    name: &str,
    width: usize,
    row: &str,
    column: &str,
) -> PyResult<()> {
    if let Some(i) = data.iter().position(|v| !v.is_finite()) {
        return Err(err(
            Kind::NonFinite,
            format!(
                "argument '{name}' contains a non-finite value ({}) at {row} {}, {column} {} \
                 (flat index {i})",
                data[i],
                i / width.max(1),
                i % width.max(1)
            ),
        ));
    }
    Ok(())
}

/// A validated argument of shape `(m,)` or `(N, m)` (a batch of N rows).
pub struct Rows<'py> {
    arg: F64Arg<'py>,
    /// `Some(N)` for a batch, `None` for a single row.
    pub n: Option<usize>,
}

impl<'py> Rows<'py> {
    /// Converts and checks dtype, shape `(m,)`/`(N, m)` and finiteness.
    pub fn new(obj: &Bound<'py, PyAny>, name: &'static str, m: usize) -> PyResult<Self> {
        let arg = F64Arg::new(obj, name)?;
        let shape = arg.shape().to_vec();
        let n = match shape.as_slice() {
            [k] if *k == m => None,
            [n, k] if *k == m => Some(*n),
            _ => return Err(arg.shape_err(&format!("({m},) or (N, {m})"))),
        };
        arg.check_finite()?;
        Ok(Self { arg, n })
    }

    /// Argument name.
    pub fn name(&self) -> &'static str {
        self.arg.name
    }

    /// Contiguous data, N·m (or m) values.
    pub fn data(&self) -> Cow<'_, [f64]> {
        self.arg.data()
    }
}

/// The common batch size of several row arguments: all batched ones must agree; single rows
/// broadcast. `None` when none is batched.
pub fn common_batch(args: &[&Rows<'_>]) -> PyResult<Option<usize>> {
    let mut n: Option<(usize, &str)> = None;
    for a in args {
        if let Some(k) = a.n {
            match n {
                None => n = Some((k, a.name())),
                Some((k0, name0)) if k0 != k => {
                    return Err(err(
                        Kind::Shape,
                        format!(
                            "arguments '{name0}' and '{}' have different batch sizes ({k0} and {k})",
                            a.name()
                        ),
                    ));
                }
                _ => {}
            }
        }
    }
    Ok(n.map(|(k, _)| k))
}

/// Row `i` of contiguous row data of length `m`, broadcasting a single row.
#[inline]
pub fn row3(data: &[f64], i: usize) -> [f64; 3] {
    let o = if data.len() == 3 { 0 } else { 3 * i };
    [data[o], data[o + 1], data[o + 2]]
}

/// A float64 numpy array of shape `[n] + inner` (or `inner` when `n` is `None`) from C-order data.
pub fn batch_array<'py>(
    py: Python<'py>,
    n: Option<usize>,
    inner: &[usize],
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let mut shape = Vec::with_capacity(inner.len() + 1);
    if let Some(n) = n {
        shape.push(n);
    }
    shape.extend_from_slice(inner);
    array(py, &shape, data)
}

/// A float64 numpy array of `shape` from C-order data.
pub fn array<'py>(
    py: Python<'py>,
    shape: &[usize],
    data: Vec<f64>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let a = ArrayD::from_shape_vec(IxDyn(shape), data)
        .map_err(|e| err(Kind::Shape, format!("internal shape error: {e}")))?;
    Ok(a.into_pyarray(py))
}

/// A scalar parameter that must be finite (and `> 0` when `positive`).
pub fn check_param(name: &str, value: f64, positive: bool) -> PyResult<f64> {
    if !value.is_finite() || (positive && value <= 0.0) {
        return Err(err(
            Kind::InvalidParameter,
            format!(
                "parameter '{name}' must be finite{}, got {value}",
                if positive { " and > 0" } else { "" }
            ),
        ));
    }
    Ok(value)
}

// Scalar arguments, for `#[pyo3(from_py_with = ...)]`: a wrong type raises `DtypeError` and an
// integer out of range (negative, too large) `InvalidParameterError`, where pyo3's own
// extraction raises the builtin `TypeError` / `OverflowError`. pyo3 then adds the note "while
// processing '<argument>'", which `FlexkinError.add_note` (python/flexkin/__init__.py) folds
// into the message, so the message names the argument.

fn type_name(o: &Bound<'_, PyAny>) -> String {
    o.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

/// An unsigned integer argument of at most `max`.
fn uint_upto(o: &Bound<'_, PyAny>, max: u128) -> PyResult<u128> {
    if let Ok(v) = o.extract::<u128>()
        && v <= max
    {
        return Ok(v);
    }
    if let Ok(v) = o.extract::<i128>() {
        return Err(err(
            Kind::InvalidParameter,
            if v < 0 {
                format!("must be a non-negative integer, got {v}")
            } else {
                format!("must be an integer <= {max}, got {v}")
            },
        ));
    }
    if o.is_instance_of::<pyo3::types::PyInt>() {
        return Err(err(
            Kind::InvalidParameter,
            format!("must be an integer <= {max}, got {o}"),
        ));
    }
    Err(err(
        Kind::Dtype,
        format!("must be an integer, got {} {o}", type_name(o)),
    ))
}

/// A `usize` argument.
pub fn uint(o: &Bound<'_, PyAny>) -> PyResult<usize> {
    uint_upto(o, usize::MAX as u128).map(|v| v as usize)
}

/// A `u64` argument.
pub fn uint64(o: &Bound<'_, PyAny>) -> PyResult<u64> {
    uint_upto(o, u64::MAX as u128).map(|v| v as u64)
}

/// An optional `usize` argument (`None` allowed).
pub fn opt_uint(o: &Bound<'_, PyAny>) -> PyResult<Option<usize>> {
    if o.is_none() {
        Ok(None)
    } else {
        uint(o).map(Some)
    }
}

/// An `i64` argument.
pub fn int64(o: &Bound<'_, PyAny>) -> PyResult<i64> {
    o.extract::<i64>().map_err(|_| {
        if o.is_instance_of::<pyo3::types::PyInt>() {
            err(
                Kind::InvalidParameter,
                format!("must be an integer in the range of int64, got {o}"),
            )
        } else {
            err(
                Kind::Dtype,
                format!("must be an integer, got {} {o}", type_name(o)),
            )
        }
    })
}

/// An optional `i64` argument (`None` allowed).
pub fn opt_int64(o: &Bound<'_, PyAny>) -> PyResult<Option<i64>> {
    if o.is_none() {
        Ok(None)
    } else {
        int64(o).map(Some)
    }
}

/// A float argument (any real number Python converts with `float()`; not a str).
pub fn float(o: &Bound<'_, PyAny>) -> PyResult<f64> {
    if o.is_instance_of::<pyo3::types::PyString>() {
        return Err(err(Kind::Dtype, format!("must be a number, got str {o}")));
    }
    o.extract::<f64>().map_err(|e| {
        if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(o.py()) {
            err(
                Kind::InvalidParameter,
                format!("must be a number in the range of float64, got {o}"),
            )
        } else {
            err(
                Kind::Dtype,
                format!("must be a number, got {} {o}", type_name(o)),
            )
        }
    })
}

/// An optional float argument (`None` allowed).
pub fn opt_float(o: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    if o.is_none() {
        Ok(None)
    } else {
        float(o).map(Some)
    }
}

/// A bool argument.
pub fn boolean(o: &Bound<'_, PyAny>) -> PyResult<bool> {
    o.extract::<bool>().map_err(|_| {
        err(
            Kind::Dtype,
            format!("must be a bool, got {} {o}", type_name(o)),
        )
    })
}

/// A str argument.
pub fn string(o: &Bound<'_, PyAny>) -> PyResult<String> {
    o.extract::<String>().map_err(|_| {
        err(
            Kind::Dtype,
            format!("must be a str, got {} {o}", type_name(o)),
        )
    })
}

/// An optional sequence of three floats (`None` allowed): the Delta's `beta`.
pub fn opt_float3(o: &Bound<'_, PyAny>) -> PyResult<Option<[f64; 3]>> {
    if o.is_none() {
        return Ok(None);
    }
    let arg = F64Arg::new(o, "beta")?;
    if arg.shape() != [3] {
        return Err(err(
            Kind::Shape,
            format!("must have shape (3,), got {}", shape_str(arg.shape())),
        ));
    }
    let d = arg.data();
    Ok(Some([d[0], d[1], d[2]]))
}

/// A sequence of floats.
pub fn float_vec(o: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let arg = F64Arg::new(o, "frequencies_hz")?;
    if arg.shape().len() != 1 {
        return Err(err(
            Kind::Shape,
            format!(
                "must be a sequence of floats (shape (n,)), got shape {}",
                shape_str(arg.shape())
            ),
        ));
    }
    Ok(arg.data().into_owned())
}
