//! `flexkin.LinkModel`: the Euler–Bernoulli FEM link of `flexkin::fem` and its modes from
//! `flexkin::modal`.

use flexkin::fem::{Boundary, FemError, Link, Section};
use flexkin::modal::{self, ModalError, ModalModel, ReferenceLine};
use numpy::PyArrayDyn;
use pyo3::prelude::*;
use pyo3::types::PyList;

use crate::arrays::{array, check_param};
use crate::errors::{Kind, err};

/// A flexible link model (see the stub for the documentation).
#[pyclass(module = "flexkin", name = "LinkModel", frozen)]
pub struct LinkModel {
    pub(crate) link: Link,
    /// Half-thickness of a rectangular section (m), for strain gauges; `None` when built from EI.
    pub(crate) half_thickness: Option<f64>,
}

pub(crate) fn fem_err(context: &str, e: &FemError) -> PyErr {
    let kind = match e {
        FemError::WrongLength { .. } => Kind::Shape,
        _ => Kind::InvalidParameter,
    };
    err(kind, format!("{context}: {e}"))
}

pub(crate) fn modal_err(context: &str, e: &ModalError) -> PyErr {
    let kind = match e {
        ModalError::Fem(f) => return fem_err(context, f),
        ModalError::EigenSolver | ModalError::NotConverged { .. } => Kind::Convergence,
        _ => Kind::InvalidParameter,
    };
    err(kind, format!("{context}: {e}"))
}

/// The reference line a mode shape is described from (docs/design.md §4, §6).
pub(crate) fn reference_line(name: &str) -> PyResult<ReferenceLine> {
    name.parse().map_err(|e: flexkin::UnknownName| {
        err(
            Kind::InvalidParameter,
            format!("parameter 'reference': {e}, got {name:?}"),
        )
    })
}

/// A boundary condition from a name or a sequence of constrained DOF indices.
fn boundary_from(bc: &Bound<'_, PyAny>) -> PyResult<Boundary> {
    if let Ok(name) = bc.extract::<String>() {
        return name
            .parse::<Boundary>()
            .map_err(|e| fem_err("parameter 'bc'", &e));
    }
    if let Ok(dofs) = bc.extract::<Vec<usize>>() {
        return Ok(Boundary::Dofs(dofs));
    }
    Err(err(
        Kind::InvalidParameter,
        "parameter 'bc' must be a name such as 'clamped-free' or a sequence of constrained DOF \
         indices",
    ))
}

impl LinkModel {
    fn build(
        length: f64,
        section: Section,
        n_elements: usize,
        bc: &Bound<'_, PyAny>,
        tip_mass: f64,
        tip_inertia: f64,
        half_thickness: Option<f64>,
    ) -> PyResult<Self> {
        check_param("length", length, true)?;
        check_param("tip_mass", tip_mass, false)?;
        check_param("tip_inertia", tip_inertia, false)?;
        if tip_mass < 0.0 || tip_inertia < 0.0 {
            return Err(err(
                Kind::InvalidParameter,
                format!(
                    "parameters 'tip_mass' and 'tip_inertia' must be >= 0, got {tip_mass}, {tip_inertia}"
                ),
            ));
        }
        if n_elements == 0 {
            return Err(err(
                Kind::InvalidParameter,
                "parameter 'n_elements' must be >= 1, got 0",
            ));
        }
        let boundary = boundary_from(bc)?;
        let mut link = Link::uniform(length, section, n_elements, boundary)
            .map_err(|e| fem_err("LinkModel", &e))?;
        link.add_point_mass(n_elements, tip_mass, tip_inertia)
            .map_err(|e| fem_err("LinkModel", &e))?;
        Ok(Self {
            link,
            half_thickness,
        })
    }

    /// The first `k` modes, validated `k`.
    pub(crate) fn modes(&self, py: Python<'_>, k: usize, what: &str) -> PyResult<ModalModel> {
        let free = self.link.free_dofs().len();
        if k == 0 || k > free {
            return Err(err(
                Kind::InvalidParameter,
                format!("argument 'k' of {what} must be in 1..={free} (free DOFs), got {k}"),
            ));
        }
        let link = &self.link;
        py.detach(|| modal::solve_banded(link, k))
            .map_err(|e| modal_err(&format!("LinkModel.{what}"), &e))
    }

    fn matrix<'py>(
        &self,
        py: Python<'py>,
        full: flexkin::fem::SymBand,
        reduced: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let n = full.dim();
        // The dense copy, and for `reduced` the reduced copy beside it, checked before either is
        // allocated (a 10^5-element link's dense matrix is 320 GB).
        flexkin::fem::check_dense("dense matrix", n, if reduced { 2 } else { 1 })
            .map_err(|e| fem_err("LinkModel", &e))?;
        let dense = full.to_dense();
        if !reduced {
            return array(py, &[n, n], dense);
        }
        let free = self.link.free_dofs();
        let m = free.len();
        let mut out = Vec::with_capacity(m * m);
        for &i in &free {
            for &j in &free {
                out.push(dense[i * n + j]);
            }
        }
        array(py, &[m, m], out)
    }
}

#[pymethods]
impl LinkModel {
    /// A uniform rectangular link; see the stub.
    #[new]
    #[pyo3(signature = (length, youngs_modulus, density, width, thickness, n_elements, bc = None, tip_mass = 0.0, tip_inertia = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        #[pyo3(from_py_with = crate::arrays::float)] length: f64,
        #[pyo3(from_py_with = crate::arrays::float)] youngs_modulus: f64,
        #[pyo3(from_py_with = crate::arrays::float)] density: f64,
        #[pyo3(from_py_with = crate::arrays::float)] width: f64,
        #[pyo3(from_py_with = crate::arrays::float)] thickness: f64,
        #[pyo3(from_py_with = crate::arrays::uint)] n_elements: usize,
        bc: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::arrays::float)] tip_mass: f64,
        #[pyo3(from_py_with = crate::arrays::float)] tip_inertia: f64,
    ) -> PyResult<Self> {
        for (name, v) in [
            ("youngs_modulus", youngs_modulus),
            ("density", density),
            ("width", width),
            ("thickness", thickness),
        ] {
            check_param(name, v, true)?;
        }
        let section = Section::rectangular(youngs_modulus, density, width, thickness)
            .map_err(|e| fem_err("LinkModel", &e))?;
        let default_bc = pyo3::types::PyString::new(py, "clamped-free").into_any();
        let bc = bc.unwrap_or(&default_bc);
        Self::build(
            length,
            section,
            n_elements,
            bc,
            tip_mass,
            tip_inertia,
            Some(thickness / 2.0),
        )
    }

    /// A uniform link from its bending stiffness and mass per length; see the stub.
    #[classmethod]
    #[pyo3(signature = (length, ei, rho_a, n_elements, bc = None, tip_mass = 0.0, tip_inertia = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn from_section(
        _cls: &Bound<'_, pyo3::types::PyType>,
        py: Python<'_>,
        #[pyo3(from_py_with = crate::arrays::float)] length: f64,
        #[pyo3(from_py_with = crate::arrays::float)] ei: f64,
        #[pyo3(from_py_with = crate::arrays::float)] rho_a: f64,
        #[pyo3(from_py_with = crate::arrays::uint)] n_elements: usize,
        bc: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::arrays::float)] tip_mass: f64,
        #[pyo3(from_py_with = crate::arrays::float)] tip_inertia: f64,
    ) -> PyResult<Self> {
        check_param("ei", ei, true)?;
        check_param("rho_a", rho_a, true)?;
        let section = Section::new(ei, rho_a).map_err(|e| fem_err("LinkModel", &e))?;
        let default_bc = pyo3::types::PyString::new(py, "clamped-free").into_any();
        let bc = bc.unwrap_or(&default_bc);
        Self::build(length, section, n_elements, bc, tip_mass, tip_inertia, None)
    }

    #[getter]
    fn length(&self) -> f64 {
        self.link.length()
    }
    #[getter]
    fn ei(&self) -> f64 {
        self.link.elements()[0].section.ei()
    }
    #[getter]
    fn rho_a(&self) -> f64 {
        self.link.elements()[0].section.rho_a()
    }
    #[getter]
    fn n_elements(&self) -> usize {
        self.link.n_elements()
    }
    #[getter]
    fn n_nodes(&self) -> usize {
        self.link.n_nodes()
    }
    #[getter]
    fn n_dofs(&self) -> usize {
        self.link.n_dofs()
    }
    #[getter]
    fn bc(&self) -> String {
        self.link.boundary().to_string()
    }
    #[getter]
    fn tip_mass(&self) -> f64 {
        self.link.node_extras()[self.link.n_elements()].mass
    }
    #[getter]
    fn tip_inertia(&self) -> f64 {
        self.link.node_extras()[self.link.n_elements()].inertia
    }
    #[getter]
    fn total_mass(&self) -> f64 {
        self.link.total_mass()
    }
    #[getter]
    fn node_x<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        array(py, &[self.link.n_nodes()], self.link.node_x().to_vec())
    }
    #[getter]
    fn free_dofs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.link.free_dofs())
    }
    #[getter]
    fn constrained_dofs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        PyList::new(py, self.link.constrained_dofs())
    }

    fn __repr__(&self) -> String {
        format!(
            "LinkModel(length={}, ei={}, rho_a={}, n_elements={}, bc={:?}, tip_mass={}, tip_inertia={})",
            self.length(),
            self.ei(),
            self.rho_a(),
            self.n_elements(),
            self.bc(),
            self.tip_mass(),
            self.tip_inertia()
        )
    }

    /// First `k` natural frequencies in Hz, ascending.
    fn frequencies_hz<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::arrays::uint)] k: usize,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let m = self.modes(py, k, "frequencies_hz")?;
        array(py, &[k], m.frequencies_hz())
    }

    /// First `k` circular natural frequencies in rad/s, ascending.
    fn omega<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::arrays::uint)] k: usize,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let m = self.modes(py, k, "omega")?;
        array(py, &[k], m.omega)
    }

    /// First `k` mode shapes, (k, nodes, 2) of [deflection, slope]; mass-normalised when
    /// `reference` is "undeformed" (the default).
    #[pyo3(signature = (k, reference = "undeformed".to_string()))]
    fn mode_shapes<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::arrays::uint)] k: usize,
        #[pyo3(from_py_with = crate::arrays::string)] reference: String,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let line = reference_line(&reference)?;
        let m = self.modes(py, k, "mode_shapes")?.relative_to(line);
        let nodes = m.n_nodes();
        let data: Vec<f64> = m.shapes.into_iter().flatten().collect();
        array(py, &[k, nodes, 2], data)
    }

    /// Consistent mass matrix over all nodal DOFs (or the free ones), dense.
    #[pyo3(signature = (reduced = false))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::arrays::boolean)] reduced: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.matrix(py, self.link.mass(), reduced)
    }

    /// Stiffness matrix over all nodal DOFs (or the free ones), dense.
    #[pyo3(signature = (reduced = false))]
    fn stiffness_matrix<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::arrays::boolean)] reduced: bool,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        self.matrix(py, self.link.stiffness(), reduced)
    }
}
