//! `flexkin.Delta`: the Delta robot kinematics of `flexkin::delta`, vectorised over poses.
//!
//! Every method takes arrays shaped `(3,)` (one pose) or `(N, 3)` (N poses; `(3,)` arguments
//! broadcast against them) and returns arrays with the same leading dimension. The loop over poses
//! runs in Rust with the GIL released. The first failing pose raises, naming the method, the
//! argument and the row.

use std::f64::consts::PI;

use flexkin::delta::{DeltaError, DeltaGeometry, DeltaPose, IkBranch, NewtonOptions};
use nalgebra::Vector3;
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::arrays::{Rows, batch_array, check_param, common_batch, row3};
use crate::errors::{Kind, delta_err, err};

/// Delta robot geometry and kinematics (see the stub for the full documentation).
#[pyclass(module = "flexkin", name = "Delta", frozen)]
#[derive(Clone)]
pub struct Delta {
    g: DeltaGeometry,
}

/// A float64 array result.
type Arr<'py> = Bound<'py, PyArrayDyn<f64>>;

/// Failure of one row: its index and the core error.
type RowErr = (usize, DeltaError);

/// Runs `f` on every row index `0..n` (1 when unbatched) with the GIL released, writing `width`
/// values per row.
fn per_row<F>(py: Python<'_>, n: Option<usize>, width: usize, f: F) -> Result<Vec<f64>, RowErr>
where
    F: Fn(usize, &mut [f64]) -> Result<(), DeltaError> + Send + Sync,
{
    let count = n.unwrap_or(1);
    py.detach(|| {
        let mut out = vec![0.0; count * width];
        for (i, chunk) in out.chunks_exact_mut(width).enumerate() {
            f(i, chunk).map_err(|e| (i, e))?;
        }
        Ok(out)
    })
}

fn row_context(method: &str, n: Option<usize>, i: usize) -> String {
    match n {
        Some(_) => format!("Delta.{method}: row {i}"),
        None => format!("Delta.{method}"),
    }
}

fn optional_rows<'py>(
    obj: Option<&Bound<'py, PyAny>>,
    name: &'static str,
) -> PyResult<Option<Rows<'py>>> {
    obj.map(|o| Rows::new(o, name, 3)).transpose()
}

fn branch_from(name: &str) -> PyResult<IkBranch> {
    name.parse().map_err(|e: flexkin::UnknownName| {
        err(
            Kind::InvalidParameter,
            format!("parameter 'branch': {e}, got {name:?}"),
        )
    })
}

/// Contiguous data of an optional (3,)/(N,3) argument; zeros (one row) when absent.
fn data_or_zero(r: &Option<Rows<'_>>) -> Vec<f64> {
    match r {
        Some(r) => r.data().into_owned(),
        None => vec![0.0; 3],
    }
}

impl Delta {
    /// The validated core geometry (for the other bindings built on it).
    pub(crate) fn geometry(&self) -> DeltaGeometry {
        self.g
    }

    /// A `Delta` for an already validated core geometry.
    pub(crate) fn from_geometry(g: DeltaGeometry) -> Self {
        Self { g }
    }

    fn pose_at(&self, q: &[f64], d: &[f64], i: usize) -> Result<DeltaPose, DeltaError> {
        self.g.forward_flex(row3(q, i), row3(d, i))
    }

    fn raise(&self, method: &str, n: Option<usize>, (i, e): RowErr) -> PyErr {
        delta_err(&row_context(method, n, i), &e)
    }
}

#[pymethods]
impl Delta {
    /// Validated geometry (m, rad); see the stub.
    #[new]
    #[pyo3(signature = (base_radius, upper_arm, lower_arm, platform_radius, beta = None, singular_tolerance = flexkin::delta::DEFAULT_SINGULAR_TOLERANCE))]
    fn new(
        #[pyo3(from_py_with = crate::arrays::float)] base_radius: f64,
        #[pyo3(from_py_with = crate::arrays::float)] upper_arm: f64,
        #[pyo3(from_py_with = crate::arrays::float)] lower_arm: f64,
        #[pyo3(from_py_with = crate::arrays::float)] platform_radius: f64,
        #[pyo3(from_py_with = crate::arrays::opt_float3)] beta: Option<[f64; 3]>,
        #[pyo3(from_py_with = crate::arrays::float)] singular_tolerance: f64,
    ) -> PyResult<Self> {
        let beta = beta.unwrap_or([0.0, 2.0 * PI / 3.0, 4.0 * PI / 3.0]);
        let g = DeltaGeometry::new(base_radius, upper_arm, lower_arm, platform_radius, beta)
            .and_then(|g| g.with_singular_tolerance(singular_tolerance))
            .map_err(|e| delta_err("Delta", &e))?;
        Ok(Self { g })
    }

    /// The paper's robot (Table 1).
    #[staticmethod]
    #[pyo3(signature = (singular_tolerance = flexkin::delta::DEFAULT_SINGULAR_TOLERANCE))]
    fn paper(
        #[pyo3(from_py_with = crate::arrays::float)] singular_tolerance: f64,
    ) -> PyResult<Self> {
        let g = DeltaGeometry::paper()
            .with_singular_tolerance(singular_tolerance)
            .map_err(|e| delta_err("Delta.paper", &e))?;
        Ok(Self { g })
    }

    #[getter]
    fn base_radius(&self) -> f64 {
        self.g.base_radius()
    }
    #[getter]
    fn upper_arm(&self) -> f64 {
        self.g.upper_arm()
    }
    #[getter]
    fn lower_arm(&self) -> f64 {
        self.g.lower_arm()
    }
    #[getter]
    fn platform_radius(&self) -> f64 {
        self.g.platform_radius()
    }
    #[getter]
    fn beta<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        PyTuple::new(py, self.g.beta())
    }
    #[getter]
    fn singular_tolerance(&self) -> f64 {
        self.g.singular_tolerance()
    }

    fn __repr__(&self) -> String {
        format!(
            "Delta(base_radius={}, upper_arm={}, lower_arm={}, platform_radius={}, beta={:?}, singular_tolerance={})",
            self.g.base_radius(),
            self.g.upper_arm(),
            self.g.lower_arm(),
            self.g.platform_radius(),
            self.g.beta(),
            self.g.singular_tolerance()
        )
    }

    /// Rigid forward kinematics: TCP (m) from motor angles (rad).
    fn forward<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = Rows::new(q, "q", 3)?;
        let n = q.n;
        let qd = q.data();
        let out = per_row(py, n, 3, |i, o| {
            let p = self.g.forward(row3(&qd, i))?;
            o.copy_from_slice(p.as_slice());
            Ok(())
        })
        .map_err(|e| self.raise("forward", n, e))?;
        batch_array(py, n, &[3], out)
    }

    /// Flexible forward kinematics (eq. 42), closed form.
    fn forward_flexible<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        delta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = Rows::new(q, "q", 3)?;
        let d = Rows::new(delta, "delta", 3)?;
        let n = common_batch(&[&q, &d])?;
        let (qd, dd) = (q.data(), d.data());
        let out = per_row(py, n, 3, |i, o| {
            let pose = self.pose_at(&qd, &dd, i)?;
            o.copy_from_slice(pose.p.as_slice());
            Ok(())
        })
        .map_err(|e| self.raise("forward_flexible", n, e))?;
        batch_array(py, n, &[3], out)
    }

    /// Flexible forward kinematics by Newton's method on the nine loop-closure equations (eq. 41).
    #[pyo3(signature = (q, delta, max_iterations = 50, step_tolerance = 1e-10))]
    fn forward_flexible_newton<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        delta: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::arrays::uint)] max_iterations: usize,
        #[pyo3(from_py_with = crate::arrays::float)] step_tolerance: f64,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        check_param("step_tolerance", step_tolerance, true)?;
        if max_iterations == 0 {
            return Err(err(
                Kind::InvalidParameter,
                "parameter 'max_iterations' must be >= 1, got 0",
            ));
        }
        let q = Rows::new(q, "q", 3)?;
        let d = Rows::new(delta, "delta", 3)?;
        let n = common_batch(&[&q, &d])?;
        let (qd, dd) = (q.data(), d.data());
        let opts = NewtonOptions {
            max_iterations,
            step_tolerance,
        };
        let out = per_row(py, n, 3, |i, o| {
            let s = self
                .g
                .forward_flex_newton(row3(&qd, i), row3(&dd, i), &opts)?;
            o.copy_from_slice(s.p.as_slice());
            Ok(())
        })
        .map_err(|e| self.raise("forward_flexible_newton", n, e))?;
        batch_array(py, n, &[3], out)
    }

    /// Inverse kinematics: motor angles (rad) placing the TCP at `p` (m).
    #[pyo3(signature = (p, delta = None, branch = "elbow-out".to_string()))]
    fn inverse<'py>(
        &self,
        py: Python<'py>,
        p: &Bound<'py, PyAny>,
        delta: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::arrays::string)] branch: String,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let branch = branch_from(&branch)?;
        let p = Rows::new(p, "p", 3)?;
        let d = optional_rows(delta, "delta")?;
        let n = match &d {
            Some(d) => common_batch(&[&p, d])?,
            None => p.n,
        };
        let pd = p.data();
        let dd = data_or_zero(&d);
        let out = per_row(py, n, 3, |i, o| {
            let pv = Vector3::from(row3(&pd, i));
            let q = self.g.inverse_flex(&pv, row3(&dd, i), branch)?;
            o.copy_from_slice(&q);
            Ok(())
        })
        .map_err(|e| self.raise("inverse", n, e))?;
        batch_array(py, n, &[3], out)
    }

    /// Passive joint angles `[q_na, alpha]` (rad) per arm, shape (..., 3, 2).
    #[pyo3(signature = (q, delta = None, p = None))]
    fn passive_angles<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        delta: Option<&Bound<'py, PyAny>>,
        p: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = Rows::new(q, "q", 3)?;
        let d = optional_rows(delta, "delta")?;
        let p = optional_rows(p, "p")?;
        let mut all = vec![&q];
        if let Some(d) = &d {
            all.push(d);
        }
        if let Some(p) = &p {
            all.push(p);
        }
        let n = common_batch(&all)?;
        let qd = q.data();
        let dd = data_or_zero(&d);
        let pd = p.as_ref().map(|p| p.data().into_owned());
        let out = per_row(py, n, 6, |i, o| {
            let (qi, di) = (row3(&qd, i), row3(&dd, i));
            let pv = match &pd {
                Some(pd) => Vector3::from(row3(pd, i)),
                None => self.g.forward_flex(qi, di)?.p,
            };
            let pa = self.g.passive_angles(qi, di, &pv)?;
            for (k, a) in pa.iter().enumerate() {
                o[2 * k] = a.q_na;
                o[2 * k + 1] = a.alpha;
            }
            Ok(())
        })
        .map_err(|e| self.raise("passive_angles", n, e))?;
        batch_array(py, n, &[3, 2], out)
    }

    /// Velocity Jacobian `J_q = ∂p/∂q_a` (m/rad), shape (..., 3, 3), at the pose of (q, delta).
    #[pyo3(signature = (q, delta = None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        delta: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.jacobian_impl(py, q, delta, false, "jacobian")
    }

    /// Deflection Jacobian `J_δ = ∂p/∂δ` (m/m), shape (..., 3, 3), at the pose of (q, delta).
    fn jacobian_delta<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        delta: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.jacobian_impl(py, q, Some(delta), true, "jacobian_delta")
    }

    /// TCP velocity (m/s) from motor rates (rad/s) and deflection rates (m/s).
    #[pyo3(signature = (q, qdot, delta = None, delta_dot = None))]
    fn tcp_velocity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        delta: Option<&Bound<'py, PyAny>>,
        delta_dot: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = Rows::new(q, "q", 3)?;
        let qdot = Rows::new(qdot, "qdot", 3)?;
        let d = optional_rows(delta, "delta")?;
        let dd = optional_rows(delta_dot, "delta_dot")?;
        let mut all = vec![&q, &qdot];
        all.extend(d.iter());
        all.extend(dd.iter());
        let n = common_batch(&all)?;
        let (qv, qdv) = (q.data(), qdot.data());
        let (dv, ddv) = (data_or_zero(&d), data_or_zero(&dd));
        let out = per_row(py, n, 3, |i, o| {
            let pose = self.pose_at(&qv, &dv, i)?;
            let v = pose.tcp_velocity(&self.g, row3(&qdv, i), row3(&ddv, i))?;
            o.copy_from_slice(v.as_slice());
            Ok(())
        })
        .map_err(|e| self.raise("tcp_velocity", n, e))?;
        batch_array(py, n, &[3], out)
    }

    /// TCP velocity (m/s) and acceleration (m/s²), as a tuple of two arrays.
    #[pyo3(signature = (q, qdot, qddot, delta = None, delta_dot = None, delta_ddot = None))]
    #[allow(clippy::too_many_arguments)]
    fn tcp_acceleration<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        qddot: &Bound<'py, PyAny>,
        delta: Option<&Bound<'py, PyAny>>,
        delta_dot: Option<&Bound<'py, PyAny>>,
        delta_ddot: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Arr<'py>, Arr<'py>)> {
        let q = Rows::new(q, "q", 3)?;
        let qdot = Rows::new(qdot, "qdot", 3)?;
        let qddot = Rows::new(qddot, "qddot", 3)?;
        let d = optional_rows(delta, "delta")?;
        let dd = optional_rows(delta_dot, "delta_dot")?;
        let ddd = optional_rows(delta_ddot, "delta_ddot")?;
        let mut all = vec![&q, &qdot, &qddot];
        all.extend(d.iter());
        all.extend(dd.iter());
        all.extend(ddd.iter());
        let n = common_batch(&all)?;
        let (qv, qdv, qddv) = (q.data(), qdot.data(), qddot.data());
        let (dv, ddv, dddv) = (data_or_zero(&d), data_or_zero(&dd), data_or_zero(&ddd));
        let out = per_row(py, n, 6, |i, o| {
            let pose = self.pose_at(&qv, &dv, i)?;
            let (v, a) = pose.tcp_acceleration(
                &self.g,
                row3(&qdv, i),
                row3(&qddv, i),
                row3(&ddv, i),
                row3(&dddv, i),
            )?;
            o[..3].copy_from_slice(v.as_slice());
            o[3..].copy_from_slice(a.as_slice());
            Ok(())
        })
        .map_err(|e| self.raise("tcp_acceleration", n, e))?;
        let (mut v, mut a) = (
            Vec::with_capacity(out.len() / 2),
            Vec::with_capacity(out.len() / 2),
        );
        for c in out.chunks_exact(6) {
            v.extend_from_slice(&c[..3]);
            a.extend_from_slice(&c[3..]);
        }
        Ok((batch_array(py, n, &[3], v)?, batch_array(py, n, &[3], a)?))
    }

    /// Singularity measures `[direct, inverse_0, inverse_1, inverse_2]` (dimensionless), shape (..., 4).
    #[pyo3(signature = (q, delta = None))]
    fn singularity<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        delta: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = Rows::new(q, "q", 3)?;
        let d = optional_rows(delta, "delta")?;
        let mut all = vec![&q];
        all.extend(d.iter());
        let n = common_batch(&all)?;
        let qv = q.data();
        let dv = data_or_zero(&d);
        // The measures are wanted near singular poses too, which `forward` refuses: the pose with
        // the smallest tolerance, refused only where it is undetermined (measure 0 to round-off).
        let probe = self
            .g
            .with_singular_tolerance(f64::MIN_POSITIVE)
            .unwrap_or(self.g);
        let out = per_row(py, n, 4, |i, o| {
            let s = probe
                .forward_flex(row3(&qv, i), row3(&dv, i))?
                .singularity(&self.g);
            o[0] = s.direct;
            o[1..].copy_from_slice(&s.inverse);
            Ok(())
        })
        .map_err(|e| self.raise("singularity", n, e))?;
        batch_array(py, n, &[4], out)
    }
}

impl Delta {
    fn jacobian_impl<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        delta: Option<&Bound<'py, PyAny>>,
        wrt_delta: bool,
        method: &str,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let q = Rows::new(q, "q", 3)?;
        let d = optional_rows(delta, "delta")?;
        let mut all = vec![&q];
        all.extend(d.iter());
        let n = common_batch(&all)?;
        let qv = q.data();
        let dv = data_or_zero(&d);
        let out = per_row(py, n, 9, |i, o| {
            let j = self.pose_at(&qv, &dv, i)?.jacobians(&self.g)?;
            let m = if wrt_delta { j.jdelta } else { j.jq };
            // Row-major (C order) for numpy: o[3 r + c] = m[(r, c)].
            for r in 0..3 {
                for c in 0..3 {
                    o[3 * r + c] = m[(r, c)];
                }
            }
            Ok(())
        })
        .map_err(|e| self.raise(method, n, e))?;
        batch_array(py, n, &[3, 3], out)
    }
}
