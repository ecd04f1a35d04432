//! `flexkin.VirtualSensor`: the gain design and estimate of `flexkin::estimator`, vectorised over
//! samples and links.

use flexkin::estimator::{
    BatchOutput, EstimatorError, GainError, GainMatrix, Measurement, design_gains,
};
use numpy::ndarray::IxDyn;
use numpy::{PyArrayDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::arrays::{F64Arg, array, shape_str};
use crate::errors::{Kind, err};
use crate::link::{LinkModel, reference_line};

/// The virtual sensor of one link model (see the stub).
#[pyclass(module = "flexkin", name = "VirtualSensor", frozen)]
pub struct VirtualSensor {
    gm: GainMatrix,
    model: Py<LinkModel>,
    sensors: Vec<String>,
    reference: String,
    frequencies_hz: Vec<f64>,
    n_nodes: usize,
}

fn gain_err(e: &GainError) -> PyErr {
    let kind = match e {
        GainError::IllConditioned { .. } | GainError::ModeNotObserved { .. } => Kind::Singular,
        _ => Kind::InvalidParameter,
    };
    err(kind, format!("VirtualSensor: {e}"))
}

fn estimator_err(context: &str, e: &EstimatorError) -> PyErr {
    let kind = match e {
        EstimatorError::NonFiniteInput { .. } | EstimatorError::Overflow => Kind::NonFinite,
        EstimatorError::BadDimension { .. } => Kind::Shape,
        _ => Kind::InvalidParameter,
    };
    err(kind, format!("{context}: {e}"))
}

/// One sensor from its Python description (see the stub), with its canonical name.
fn parse_sensor(
    obj: &Bound<'_, PyAny>,
    n_nodes: usize,
    half_thickness: Option<f64>,
    index: usize,
) -> PyResult<(Measurement, String)> {
    let tip = n_nodes - 1;
    let bad = |why: String| {
        err(
            Kind::InvalidParameter,
            format!("argument 'sensors'[{index}]: {why}"),
        )
    };
    let node = |v: &Bound<'_, PyAny>| -> PyResult<usize> {
        let j: usize = v
            .extract()
            .map_err(|_| bad("node index must be a non-negative int".into()))?;
        if j > tip {
            return Err(bad(format!("node {j} out of range 0..={tip}")));
        }
        Ok(j)
    };
    let position = |v: &Bound<'_, PyAny>| -> PyResult<f64> {
        let x: f64 = v
            .extract()
            .map_err(|_| bad("position must be a float in m".into()))?;
        if !x.is_finite() {
            return Err(bad(format!("position {x} is not finite")));
        }
        Ok(x)
    };
    if let Ok(name) = obj.extract::<String>() {
        return match name.as_str() {
            "tip_slope" => Ok((Measurement::Slope { node: tip }, name)),
            "tip_deflection" => Ok((Measurement::Deflection { node: tip }, name)),
            _ => Err(bad(format!(
                "unknown sensor {name:?} (names: 'tip_slope', 'tip_deflection'; or tuples \
                 ('slope', node), ('deflection', node), ('deflection_at', x), ('strain', x[, \
                 half_thickness]))"
            ))),
        };
    }
    let tuple = obj
        .cast::<PyTuple>()
        .map_err(|_| bad("a sensor is a name or a tuple (kind, value[, half_thickness])".into()))?;
    let kind: String = tuple
        .get_item(0)
        .and_then(|k| k.extract())
        .map_err(|_| bad("the first element of a sensor tuple must be its kind (str)".into()))?;
    let arg = |i: usize| {
        tuple
            .get_item(i)
            .map_err(|_| bad(format!("sensor {kind:?} needs {} value(s)", i)))
    };
    let expect_len = |n: &[usize]| {
        if n.contains(&tuple.len()) {
            Ok(())
        } else {
            Err(bad(format!(
                "sensor tuple {kind:?} has {} elements",
                tuple.len()
            )))
        }
    };
    match kind.as_str() {
        "slope" => {
            expect_len(&[2])?;
            let j = node(&arg(1)?)?;
            Ok((Measurement::Slope { node: j }, format!("slope@node{j}")))
        }
        "deflection" => {
            expect_len(&[2])?;
            let j = node(&arg(1)?)?;
            Ok((
                Measurement::Deflection { node: j },
                format!("deflection@node{j}"),
            ))
        }
        "deflection_at" => {
            expect_len(&[2])?;
            let x = position(&arg(1)?)?;
            Ok((Measurement::DeflectionAt { x }, format!("deflection@{x}m")))
        }
        "strain" => {
            expect_len(&[2, 3])?;
            let x = position(&arg(1)?)?;
            let c = if tuple.len() == 3 {
                position(&arg(2)?)?
            } else {
                half_thickness.ok_or_else(|| {
                    bad("a model built from EI has no thickness: give ('strain', x, half_thickness)".into())
                })?
            };
            Ok((
                Measurement::Strain {
                    x,
                    half_thickness: c,
                },
                format!("strain@{x}m"),
            ))
        }
        other => Err(bad(format!(
            "unknown sensor kind {other:?} (expected 'slope', 'deflection', 'deflection_at' or 'strain')"
        ))),
    }
}

/// Output arrays of a batch estimate for one quantity (position, rate or acceleration), allocated
/// by numpy (see [`zeros`]) and filled in place.
struct Outputs<'py> {
    tip: Bound<'py, PyArrayDyn<f64>>,
    deflection: Option<Bound<'py, PyArrayDyn<f64>>>,
    slope: Option<Bound<'py, PyArrayDyn<f64>>>,
}

/// A zero-filled C-ordered float64 array. Allocated through numpy rather than as a `Vec` handed
/// over afterwards: numpy's allocator asks the kernel for transparent huge pages on large arrays
/// (`madvise`), which makes the first-touch page faults — most of the cost of writing hundreds of
/// MB of fresh output — cheaper; `calloc`'s zeroing of fresh pages costs nothing extra.
fn zeros<'py>(py: Python<'py>, shape: &[usize]) -> Bound<'py, PyArrayDyn<f64>> {
    PyArrayDyn::<f64>::zeros(py, IxDyn(shape), false)
}

impl VirtualSensor {
    fn k(&self) -> usize {
        self.gm.n_measurements()
    }

    /// Runs the gain matrix over the samples of `y` (`k` finite values each, shape `lead`; the
    /// caller has checked finiteness), writing into fresh numpy arrays of shape `lead` (tip) and
    /// `lead + (nodes,)` with the GIL released.
    fn run<'py>(
        &self,
        py: Python<'py>,
        y: &[f64],
        lead: &[usize],
        nodal: bool,
    ) -> Result<Outputs<'py>, (usize, EstimatorError)> {
        let nodes = self.n_nodes;
        let gm = &self.gm;
        let mut node_shape = lead.to_vec();
        node_shape.push(nodes);
        let out = Outputs {
            tip: zeros(py, lead),
            deflection: nodal.then(|| zeros(py, &node_shape)),
            slope: nodal.then(|| zeros(py, &node_shape)),
        };
        const CONTIGUOUS: &str = "a fresh numpy array is C-contiguous";
        // SAFETY (all three): the arrays were created just above and nothing else references
        // them (they are not yet visible to Python), so these are the only views of their data.
        let tip = unsafe { out.tip.as_slice_mut() }.expect(CONTIGUOUS);
        let deflection: &mut [f64] = match &out.deflection {
            Some(a) => unsafe { a.as_slice_mut() }.expect(CONTIGUOUS),
            None => &mut [],
        };
        let slope: &mut [f64] = match &out.slope {
            Some(a) => unsafe { a.as_slice_mut() }.expect(CONTIGUOUS),
            None => &mut [],
        };
        py.detach(|| {
            gm.estimate_batch(
                y,
                BatchOutput {
                    tip,
                    deflection: nodal.then_some(deflection),
                    slope: nodal.then_some(slope),
                },
            )
        })
        .map_err(|e| (e.sample, e.error))?;
        Ok(out)
    }
}

/// Unravels a flat sample index over `lead` into a tuple string, e.g. `(12, 2)`.
fn unravel(mut i: usize, lead: &[usize]) -> String {
    let mut idx = vec![0; lead.len()];
    for (d, &n) in lead.iter().enumerate().rev() {
        if n > 0 {
            idx[d] = i % n;
            i /= n;
        }
    }
    format!(
        "[{}]",
        idx.iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
}

#[pymethods]
impl VirtualSensor {
    /// Designs the gains; see the stub.
    #[new]
    #[pyo3(signature = (model, modes = None, sensors = None, reference = "root-tangent".to_string()))]
    fn new(
        py: Python<'_>,
        model: &Bound<'_, LinkModel>,
        modes: Option<&Bound<'_, PyAny>>,
        sensors: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::arrays::string)] reference: String,
    ) -> PyResult<Self> {
        let line = reference_line(&reference)?;
        let lm = model.get();
        let n_nodes = lm.link.n_nodes();
        let modes: Vec<usize> = match modes {
            None => vec![0],
            Some(m) => {
                if let Ok(r) = m.extract::<usize>() {
                    if r == 0 {
                        return Err(err(
                            Kind::InvalidParameter,
                            "argument 'modes' must be >= 1 (the number of retained modes) or a \
                             sequence of mode indices",
                        ));
                    }
                    // Checked before `0..r` is collected (2^31 took 20 s, 2^62 would abort).
                    let free = lm.link.free_dofs().len();
                    if r > free {
                        return Err(err(
                            Kind::InvalidParameter,
                            format!(
                                "argument 'modes' = {r} exceeds the modes the link has ({free} \
                                 free DOFs)"
                            ),
                        ));
                    }
                    (0..r).collect()
                } else {
                    m.extract::<Vec<usize>>().map_err(|_| {
                        err(
                            Kind::InvalidParameter,
                            "argument 'modes' must be an int (retain modes 0..modes) or a sequence \
                             of non-negative mode indices",
                        )
                    })?
                }
            }
        };
        let mut meas = Vec::new();
        let mut names = Vec::new();
        match sensors {
            None => {
                meas.push(Measurement::Slope { node: n_nodes - 1 });
                names.push("tip_slope".to_string());
            }
            Some(s) => {
                if s.extract::<String>().is_ok() {
                    let (m, n) = parse_sensor(s, n_nodes, lm.half_thickness, 0)?;
                    meas.push(m);
                    names.push(n);
                } else {
                    let items = s.try_iter().map_err(|_| {
                        err(
                            Kind::InvalidParameter,
                            "argument 'sensors' must be a sequence of sensor names or tuples",
                        )
                    })?;
                    for (i, item) in items.enumerate() {
                        let (m, n) = parse_sensor(&item?, n_nodes, lm.half_thickness, i)?;
                        meas.push(m);
                        names.push(n);
                    }
                }
            }
        }
        // One mode beyond the highest retained (where the link has it), so that the design can
        // see a retained mode whose frequency the next one shares (GainError::DegenerateMode).
        let needed = modes.iter().copied().max().unwrap_or(0) + 2;
        let mm = lm
            .modes(py, needed.min(lm.link.free_dofs().len()).max(1), "modes")?
            .relative_to(line);
        let gm = design_gains(&mm, &modes, &meas).map_err(|e| gain_err(&e))?;
        let f = mm.frequencies_hz();
        let frequencies_hz = modes.iter().map(|&m| f[m]).collect();
        Ok(Self {
            gm,
            model: model.clone().unbind(),
            sensors: names,
            reference: reference.to_string(),
            frequencies_hz,
            n_nodes,
        })
    }

    #[getter]
    fn model(&self, py: Python<'_>) -> Py<LinkModel> {
        self.model.clone_ref(py)
    }

    /// Gain matrix G (n_dofs, k).
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let (d, k) = (self.gm.n_dof(), self.k());
        let mut g = Vec::with_capacity(d * k);
        for dof in 0..d {
            g.extend_from_slice(self.gm.row(dof).unwrap_or(&[]));
        }
        array(py, &[d, k], g)
    }

    /// Gains from the measurements to the tip deflection (k,).
    #[getter]
    fn tip_gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[self.k()], self.gm.tip_deflection_gains().to_vec())
    }

    #[getter]
    fn modes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.gm.modes())
    }

    #[getter]
    fn sensors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, &self.sensors)
    }

    #[getter]
    fn reference(&self) -> &str {
        &self.reference
    }

    #[getter]
    fn condition(&self) -> f64 {
        self.gm.condition()
    }

    #[getter]
    fn frequencies_hz<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(
            py,
            &[self.frequencies_hz.len()],
            self.frequencies_hz.clone(),
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "VirtualSensor(modes={:?}, sensors={:?}, reference={:?}, tip_gains={:?})",
            self.gm.modes(),
            self.sensors,
            self.reference,
            self.gm.tip_deflection_gains()
        )
    }

    /// One sample; see the stub.
    #[pyo3(signature = (y, y_rate = None, y_acc = None))]
    fn estimate<'py>(
        &self,
        py: Python<'py>,
        y: &Bound<'py, PyAny>,
        y_rate: Option<&Bound<'py, PyAny>>,
        y_acc: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let k = self.k();
        let out = PyDict::new(py);
        for (key, obj, name) in [
            ("", Some(y), "y"),
            ("_rate", y_rate, "y_rate"),
            ("_acc", y_acc, "y_acc"),
        ] {
            let Some(obj) = obj else { continue };
            let a = F64Arg::new(obj, name)?;
            let ok = match a.shape() {
                [] => k == 1,
                [n] => *n == k,
                _ => false,
            };
            if !ok {
                return Err(a.shape_err(&if k == 1 {
                    "() or (1,)".to_string()
                } else {
                    format!("({k},)")
                }));
            }
            a.check_finite()?;
            let data = a.data();
            // Finite inputs can still overflow a gain product: the core refuses it, as the
            // batch does, and the message names the argument.
            let q = self.gm.estimate(&data).map_err(|e| {
                estimator_err(&format!("VirtualSensor.estimate: argument '{name}'"), &e)
            })?;
            let n = self.n_nodes;
            out.set_item(format!("tip_deflection{key}"), q[2 * n - 2])?;
            let w: Vec<f64> = q.iter().step_by(2).copied().collect();
            let th: Vec<f64> = q.iter().skip(1).step_by(2).copied().collect();
            out.set_item(format!("deflection{key}"), array(py, &[n], w)?)?;
            out.set_item(format!("slope{key}"), array(py, &[n], th)?)?;
        }
        Ok(out)
    }

    /// Vectorised estimate; see the stub.
    #[pyo3(signature = (slope, slope_rate = None, slope_acc = None, nodal = true))]
    fn estimate_batch<'py>(
        &self,
        py: Python<'py>,
        slope: &Bound<'py, PyAny>,
        slope_rate: Option<&Bound<'py, PyAny>>,
        slope_acc: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::arrays::boolean)] nodal: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let k = self.k();
        let first = F64Arg::new(slope, "slope")?;
        let shape = first.shape().to_vec();
        let lead: Vec<usize> = if k == 1 {
            if !(1..=2).contains(&shape.len()) {
                return Err(first.shape_err("(N,) or (N, links)"));
            }
            shape.clone()
        } else {
            if !(2..=3).contains(&shape.len()) || shape[shape.len() - 1] != k {
                return Err(first.shape_err(&format!("(N, {k}) or (N, links, {k})")));
            }
            shape[..shape.len() - 1].to_vec()
        };
        let out = PyDict::new(py);
        let rest = [
            ("_rate", slope_rate, "slope_rate"),
            ("_acc", slope_acc, "slope_acc"),
        ];
        let mut args = vec![("", first)];
        for (key, obj, name) in rest {
            if let Some(obj) = obj {
                let a = F64Arg::new(obj, name)?;
                if a.shape() != shape.as_slice() {
                    return Err(
                        a.shape_err(&format!("{} (the shape of 'slope')", shape_str(&shape)))
                    );
                }
                args.push((key, a));
            }
        }
        for (_, a) in &args {
            a.check_finite()?;
        }
        for (key, a) in &args {
            let data = a.data();
            let o = self.run(py, &data, &lead, nodal).map_err(|(s, e)| {
                estimator_err(
                    &format!(
                        "VirtualSensor.estimate_batch: argument '{}' at {}",
                        a.name,
                        unravel(s, &lead)
                    ),
                    &e,
                )
            })?;
            out.set_item(format!("tip_deflection{key}"), o.tip)?;
            if let (Some(w), Some(t)) = (o.deflection, o.slope) {
                out.set_item(format!("deflection{key}"), w)?;
                out.set_item(format!("slope{key}"), t)?;
            }
        }
        Ok(out)
    }
}
