//! A link: a chain of elements with point masses, springs and boundary conditions, its assembled
//! matrices and the energy forms the modal solvers use.

use std::vec::Vec;

use super::band::{HALF_BANDWIDTH, SymBand};
use super::boundary::Boundary;
use super::element::{Section, element_mass, element_stiffness, hermite_shape};
use super::error::FemError;
use super::error::{check_element_count, non_negative, positive};

/// One beam element of a link.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Element {
    /// Element length in m (> 0).
    pub length: f64,
    /// Section properties.
    pub section: Section,
}

/// Lumped attachments at one node: point mass, rotary inertia, and springs to ground.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NodeExtras {
    /// Point mass in kg (adds to the deflection DOF of the mass matrix).
    pub mass: f64,
    /// Rotary inertia about the bending axis in kg m² (adds to the slope DOF).
    pub inertia: f64,
    /// Translational spring to ground in N/m (adds to the deflection DOF of the stiffness).
    pub k_trans: f64,
    /// Rotational spring to ground in N m/rad (adds to the slope DOF).
    pub k_rot: f64,
}

/// A flexible link: Hermite elements, lumped masses and springs at nodes, boundary conditions.
#[derive(Clone, Debug, PartialEq)]
pub struct Link {
    elements: Vec<Element>,
    node_x: Vec<f64>,
    extras: Vec<NodeExtras>,
    boundary: Boundary,
}

impl Link {
    /// A uniform link of total `length` (m) split into `n_elements` equal elements of `section`,
    /// with boundary conditions `boundary`.
    pub fn uniform(
        length: f64,
        section: Section,
        n_elements: usize,
        boundary: Boundary,
    ) -> Result<Self, FemError> {
        positive("link length", length)?;
        if n_elements == 0 {
            return Err(FemError::NoElements);
        }
        check_element_count(n_elements)?;
        let l = length / n_elements as f64;
        Self::from_elements(
            (0..n_elements)
                .map(|_| Element { length: l, section })
                .collect(),
            boundary,
        )
    }

    /// A link made of `elements` in order from the root (each with its own length and section).
    pub fn from_elements(elements: Vec<Element>, boundary: Boundary) -> Result<Self, FemError> {
        if elements.is_empty() {
            return Err(FemError::NoElements);
        }
        check_element_count(elements.len())?;
        let mut node_x = Vec::with_capacity(elements.len() + 1);
        node_x.push(0.0);
        let mut x = 0.0;
        for e in &elements {
            positive("element length", e.length)?;
            positive("EI", e.section.ei)?;
            non_negative("rho*A", e.section.rho_a)?;
            x += e.length;
            node_x.push(x);
        }
        let n_nodes = node_x.len();
        boundary.constrained_dofs(n_nodes)?;
        Ok(Self {
            elements,
            node_x,
            extras: std::vec![NodeExtras::default(); n_nodes],
            boundary,
        })
    }

    /// Adds a point mass `mass` (kg, ≥ 0) and rotary inertia `inertia` (kg m², ≥ 0) at `node`.
    pub fn add_point_mass(
        &mut self,
        node: usize,
        mass: f64,
        inertia: f64,
    ) -> Result<&mut Self, FemError> {
        let n_nodes = self.n_nodes();
        let e = self
            .extras
            .get_mut(node)
            .ok_or(FemError::NodeOutOfRange { node, n_nodes })?;
        let (m, j) = (
            non_negative("point mass", mass)?,
            non_negative("rotary inertia", inertia)?,
        );
        e.mass += m;
        e.inertia += j;
        Ok(self)
    }

    /// Adds springs to ground at `node`: translational `k_trans` (N/m, ≥ 0) on the deflection and
    /// rotational `k_rot` (N m/rad, ≥ 0) on the slope.
    pub fn add_spring(
        &mut self,
        node: usize,
        k_trans: f64,
        k_rot: f64,
    ) -> Result<&mut Self, FemError> {
        let n_nodes = self.n_nodes();
        let e = self
            .extras
            .get_mut(node)
            .ok_or(FemError::NodeOutOfRange { node, n_nodes })?;
        let (kt, kr) = (
            non_negative("translational spring", k_trans)?,
            non_negative("rotational spring", k_rot)?,
        );
        e.k_trans += kt;
        e.k_rot += kr;
        Ok(self)
    }

    /// Replaces the boundary conditions.
    pub fn set_boundary(&mut self, boundary: Boundary) -> Result<&mut Self, FemError> {
        boundary.constrained_dofs(self.n_nodes())?;
        self.boundary = boundary;
        Ok(self)
    }

    /// The elements, root first.
    pub fn elements(&self) -> &[Element] {
        &self.elements
    }

    /// Lumped attachments per node.
    pub fn node_extras(&self) -> &[NodeExtras] {
        &self.extras
    }

    /// Boundary conditions.
    pub fn boundary(&self) -> &Boundary {
        &self.boundary
    }

    /// Number of elements `n`.
    pub fn n_elements(&self) -> usize {
        self.elements.len()
    }

    /// Number of nodes `n + 1`.
    pub fn n_nodes(&self) -> usize {
        self.node_x.len()
    }

    /// Number of nodal DOFs `2 (n + 1)`.
    pub fn n_dofs(&self) -> usize {
        2 * self.node_x.len()
    }

    /// Node positions from the root in m.
    pub fn node_x(&self) -> &[f64] {
        &self.node_x
    }

    /// Total length in m.
    pub fn length(&self) -> f64 {
        *self.node_x.last().expect("at least one element")
    }

    /// Total mass in kg (distributed plus point masses).
    pub fn total_mass(&self) -> f64 {
        self.elements
            .iter()
            .map(|e| e.section.rho_a * e.length)
            .sum::<f64>()
            + self.extras.iter().map(|e| e.mass).sum::<f64>()
    }

    /// Constrained DOFs, ascending.
    pub fn constrained_dofs(&self) -> Vec<usize> {
        self.boundary
            .constrained_dofs(self.n_nodes())
            .expect("validated when set")
    }

    /// Free (unconstrained) DOFs, ascending: the reduced problem's DOF `a` is nodal DOF
    /// `free_dofs()[a]`.
    pub fn free_dofs(&self) -> Vec<usize> {
        let c = self.constrained_dofs();
        (0..self.n_dofs())
            .filter(|d| c.binary_search(d).is_err())
            .collect()
    }

    /// Global stiffness matrix over all nodal DOFs (elements plus springs to ground), N/m, N/rad,
    /// N m/rad entries, assembled from [`element_stiffness`] (never hand-typed, docs/design.md §2).
    pub fn stiffness(&self) -> SymBand {
        let mut k = SymBand::zeros(self.n_dofs());
        for (e, el) in self.elements.iter().enumerate() {
            let ke = element_stiffness(el.section.ei, el.length);
            add_element(&mut k, 2 * e, &ke);
        }
        for (j, x) in self.extras.iter().enumerate() {
            k.add(2 * j, 2 * j, x.k_trans);
            k.add(2 * j + 1, 2 * j + 1, x.k_rot);
        }
        k
    }

    /// Global consistent mass matrix over all nodal DOFs (elements plus point masses and rotary
    /// inertias), assembled from [`element_mass`].
    pub fn mass(&self) -> SymBand {
        let mut m = SymBand::zeros(self.n_dofs());
        for (e, el) in self.elements.iter().enumerate() {
            let me = element_mass(el.section.rho_a, el.length);
            add_element(&mut m, 2 * e, &me);
        }
        for (j, x) in self.extras.iter().enumerate() {
            m.add(2 * j, 2 * j, x.mass);
            m.add(2 * j + 1, 2 * j + 1, x.inertia);
        }
        m
    }

    /// Stiffness and mass reduced to the free DOFs (rows/columns of constrained DOFs removed), in
    /// the order of [`free_dofs`](Self::free_dofs). Still half-bandwidth 3.
    pub fn reduced(&self) -> (SymBand, SymBand, Vec<usize>) {
        let free = self.free_dofs();
        (
            reduce(self.stiffness(), &free),
            reduce(self.mass(), &free),
            free,
        )
    }

    /// Strain energy bilinear form `aᵀ K b` over full nodal vectors `a`, `b` (length
    /// `2 (n + 1)`), evaluated from element deformations rather than from the assembled matrix:
    /// per element the end rotations relative to the chord, `θ0 − ψ`, `θ1 − ψ` with
    /// `ψ = (w1 − w0)/l`, enter `(EI/l)[[4,2],[2,4]]`. This equals `aᵀ K b` exactly in real
    /// arithmetic but does not lose the low modes' energy to cancellation on fine meshes (the
    /// assembled `K` has condition number ~ n⁴). Springs to ground are included. Units: J for
    /// displacement vectors. Errors if a length is not `2 (n + 1)`.
    pub fn energy_form(&self, a: &[f64], b: &[f64]) -> Result<f64, FemError> {
        self.check_len(a.len())?;
        self.check_len(b.len())?;
        Ok(self.energy_form_unchecked(a, b))
    }

    fn check_len(&self, got: usize) -> Result<(), FemError> {
        if got == self.n_dofs() {
            Ok(())
        } else {
            Err(FemError::WrongLength {
                got,
                expected: self.n_dofs(),
            })
        }
    }

    /// [`energy_form`](Self::energy_form) without the length checks (callers guarantee them).
    pub(crate) fn energy_form_unchecked(&self, a: &[f64], b: &[f64]) -> f64 {
        let mut s = 0.0;
        for (e, el) in self.elements.iter().enumerate() {
            let i = 2 * e;
            let l = el.length;
            let pa = (a[i + 2] - a[i]) / l;
            let pb = (b[i + 2] - b[i]) / l;
            let (a0, a1) = (a[i + 1] - pa, a[i + 3] - pa);
            let (b0, b1) = (b[i + 1] - pb, b[i + 3] - pb);
            s += el.section.ei / l * (4.0 * a0 * b0 + 2.0 * (a0 * b1 + a1 * b0) + 4.0 * a1 * b1);
        }
        for (j, x) in self.extras.iter().enumerate() {
            s += x.k_trans * a[2 * j] * b[2 * j] + x.k_rot * a[2 * j + 1] * b[2 * j + 1];
        }
        s
    }

    /// `y = K x` over full nodal vectors (length `2 (n + 1)`), evaluated element by element from
    /// the deformations of [`energy_form`](Self::energy_form) (end moments
    /// `m0 = EI/l (4 d0 + 2 d1)`, `m1 = EI/l (2 d0 + 4 d1)`, shear `(m0 + m1)/l`) plus springs.
    /// Equal to the assembled [`stiffness`](Self::stiffness) times `x` in real arithmetic, but
    /// accurate for smooth `x` on fine meshes (used for residuals in the modal solvers). Errors if
    /// a length is not `2 (n + 1)`.
    pub fn apply_stiffness(&self, x: &[f64], y: &mut [f64]) -> Result<(), FemError> {
        self.check_len(x.len())?;
        self.check_len(y.len())?;
        self.apply_stiffness_unchecked(x, y);
        Ok(())
    }

    /// [`apply_stiffness`](Self::apply_stiffness) without the length checks.
    pub(crate) fn apply_stiffness_unchecked(&self, x: &[f64], y: &mut [f64]) {
        y.iter_mut().for_each(|v| *v = 0.0);
        for (e, el) in self.elements.iter().enumerate() {
            let i = 2 * e;
            let l = el.length;
            let psi = (x[i + 2] - x[i]) / l;
            let (d0, d1) = (x[i + 1] - psi, x[i + 3] - psi);
            let c = el.section.ei / l;
            let m0 = c * (4.0 * d0 + 2.0 * d1);
            let m1 = c * (2.0 * d0 + 4.0 * d1);
            let v = (m0 + m1) / l;
            y[i] += v;
            y[i + 1] += m0;
            y[i + 2] -= v;
            y[i + 3] += m1;
        }
        for (j, ex) in self.extras.iter().enumerate() {
            y[2 * j] += ex.k_trans * x[2 * j];
            y[2 * j + 1] += ex.k_rot * x[2 * j + 1];
        }
    }

    /// Index of the element containing `x` (m from the root) and the local coordinate in it.
    pub fn locate(&self, x: f64) -> Result<(usize, f64), FemError> {
        let len = self.length();
        if !x.is_finite() || x < 0.0 || x > len * (1.0 + 1e-12) {
            return Err(FemError::OutsideLink { x, length: len });
        }
        // Last node with node_x <= x, capped to the last element.
        let e = match self
            .node_x
            .binary_search_by(|p| p.partial_cmp(&x).expect("finite"))
        {
            Ok(j) => j,
            Err(j) => j - 1,
        }
        .min(self.elements.len() - 1);
        Ok((e, (x - self.node_x[e]).min(self.elements[e].length)))
    }

    /// Interpolates a field given by its nodal values `dofs` (length `2 (n + 1)`, the DOF layout
    /// above) at position `x` (m from the root, in `[0, L]`) with the Hermite shape functions of
    /// the element containing `x`: returns `(w, w', w'')` — deflection (m, +z of the link frame),
    /// slope (rad) and curvature (1/m). At an interior node the element to its right is used
    /// (`w` and `w'` are continuous there; `w''` may jump between elements).
    pub fn interpolate(&self, dofs: &[f64], x: f64) -> Result<(f64, f64, f64), FemError> {
        if dofs.len() != self.n_dofs() {
            return Err(FemError::WrongLength {
                got: dofs.len(),
                expected: self.n_dofs(),
            });
        }
        let (e, s) = self.locate(x)?;
        let (phi, dphi, ddphi) = hermite_shape(s, self.elements[e].length);
        let q = &dofs[2 * e..2 * e + 4];
        let dot = |f: &[f64; 4]| f.iter().zip(q).map(|(a, b)| a * b).sum::<f64>();
        Ok((dot(&phi), dot(&dphi), dot(&ddphi)))
    }
}

fn add_element(a: &mut SymBand, first: usize, ke: &[[f64; 4]; 4]) {
    for (r, row) in ke.iter().enumerate() {
        for (c, &v) in row.iter().enumerate().take(r + 1) {
            let (i, j) = (first + r, first + c);
            a.rows[i][HALF_BANDWIDTH - (i - j)] += v;
        }
    }
}

/// `a` restricted to the rows and columns `free` (ascending), compacted in place: reduced row
/// `ai` is read from row `free[ai] ≥ ai`, which no earlier reduced row has overwritten.
fn reduce(mut a: SymBand, free: &[usize]) -> SymBand {
    for (ai, &gi) in free.iter().enumerate() {
        let src = a.rows[gi];
        // Away from constrained DOFs the band row is kept whole.
        if ai >= HALF_BANDWIDTH && gi - free[ai - HALF_BANDWIDTH] == HALF_BANDWIDTH {
            a.rows[ai] = src;
            continue;
        }
        let mut row = [0.0; HALF_BANDWIDTH + 1];
        for d in 0..=ai.min(HALF_BANDWIDTH) {
            let dg = gi - free[ai - d];
            if dg <= HALF_BANDWIDTH {
                row[HALF_BANDWIDTH - d] = src[HALF_BANDWIDTH - dg];
            }
        }
        a.rows[ai] = row;
    }
    a.rows.truncate(free.len());
    a
}
