//! Euler–Bernoulli finite-element model of a flexible link (paper §2.2, docs/design.md §2).
//!
//! A link is a chain of `n ≥ 1` two-node Hermite beam elements, each with its own length and
//! section, plus optional lumped point masses / rotary inertias and springs to ground at any node,
//! and a set of constrained DOFs (boundary conditions). All quantities are SI.
//!
//! DOF layout (crate docs): node `j = 0..=n`, node 0 at the root, `x_j` measured from the root
//! along the undeformed link. DOF `2j` is the transverse deflection `w_j` (m, along the link frame's
//! +z), DOF `2j + 1` the slope `θ_j = dw/dx` (rad). In this interleaved order both global matrices
//! are symmetric banded with half-bandwidth 3, which the modal solvers exploit: they are stored as
//! [`SymBand`].
//!
//! The element matrices follow docs/design.md §2, which corrects the paper: the Hermite functions of
//! eq. 8 are `φ2 = x − 2x²/l + x³/l²`, `φ4 = −x²/l + x³/l²`; the consistent mass (eq. 16) is scaled
//! by `ρA·l/420` and the stiffness (eq. 21–23, 36) by `E I / l³`, with `l` the *element* length.

use core::fmt;
use core::str::FromStr;
use std::string::String;
use std::vec::Vec;

/// Errors from building or evaluating a link model.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FemError {
    /// A physical parameter is non-finite, or not strictly positive where it must be (or negative
    /// where zero is allowed). `what` names the parameter.
    InvalidParameter {
        /// Which parameter (e.g. `"EI"`, `"element length"`).
        what: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A link needs at least one element.
    NoElements,
    /// A node index beyond the last node.
    NodeOutOfRange {
        /// Requested node.
        node: usize,
        /// Number of nodes of the link (`n + 1`).
        n_nodes: usize,
    },
    /// A DOF index beyond the last DOF.
    DofOutOfRange {
        /// Requested DOF.
        dof: usize,
        /// Number of DOFs of the link (`2 (n + 1)`).
        n_dofs: usize,
    },
    /// A boundary-condition name that is not one of the named sets.
    UnknownBoundary(String),
    /// A vector of nodal values whose length is not `2 (n + 1)`.
    WrongLength {
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// A position outside `[0, L]`.
    OutsideLink {
        /// Requested position in m.
        x: f64,
        /// Link length in m.
        length: f64,
    },
    /// More elements than [`MAX_ELEMENTS`], the finest mesh the modal solvers verify.
    TooManyElements {
        /// Elements requested.
        requested: usize,
        /// [`MAX_ELEMENTS`].
        max: usize,
    },
    /// A dense matrix (or a dense solve) would allocate more than [`MAX_DENSE_BYTES`].
    TooLarge {
        /// What would be allocated (e.g. `"dense mass matrix"`).
        what: &'static str,
        /// Bytes the call would allocate (saturating).
        bytes: u128,
        /// [`MAX_DENSE_BYTES`].
        max_bytes: u128,
    },
}

/// The finest mesh accepted: 50 000 elements. The modal solvers' round-off grows with the
/// condition number of `K + σM` (∝ n⁴) and their checks do not catch all of it: measured on the
/// platen link (the first four modes against a 200-element mesh), the clamped-free f₁ was right
/// to 1e-8 up to 1.2e5 elements and wrong without an error from 1.5e5 (15.92 Hz for 15.418 Hz;
/// 119 Hz at 1e6), and the pinned-free link was right up to 8e4 elements and wrong from 9e4 (its
/// rigid mode at 1.7 Hz). Below the cap every named boundary condition gave its modes right or
/// (free-free from 1.5e4 elements, intermittently) a typed error; the margin to the first wrong
/// result is 1.8⁴ ≈ 10 in conditioning. (A link of this size holds ~5 MB.)
pub const MAX_ELEMENTS: usize = 50_000;

/// The largest dense allocation a call may make: 1 GiB (a dense `n × n` matrix of `f64` up to
/// `n = 11 585`).
pub const MAX_DENSE_BYTES: u128 = 1 << 30;

/// Checks that `copies` dense `n × n` matrices of `f64` fit in [`MAX_DENSE_BYTES`], before they
/// are allocated; `what` names them in the error.
pub fn check_dense(what: &'static str, n: usize, copies: usize) -> Result<(), FemError> {
    let bytes = (n as u128)
        .saturating_mul(n as u128)
        .saturating_mul(8 * copies as u128);
    if bytes > MAX_DENSE_BYTES {
        Err(FemError::TooLarge {
            what,
            bytes,
            max_bytes: MAX_DENSE_BYTES,
        })
    } else {
        Ok(())
    }
}

impl fmt::Display for FemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FemError::InvalidParameter { what, value } => {
                write!(f, "invalid {what}: {value} (must be finite and in range)")
            }
            FemError::NoElements => write!(f, "a link needs at least one element"),
            FemError::NodeOutOfRange { node, n_nodes } => {
                write!(f, "node {node} out of range (link has {n_nodes} nodes)")
            }
            FemError::DofOutOfRange { dof, n_dofs } => {
                write!(f, "DOF {dof} out of range (link has {n_dofs} DOFs)")
            }
            FemError::UnknownBoundary(s) => write!(
                f,
                "unknown boundary condition {s:?} (expected clamped-free, pinned-pinned, \
                 clamped-pinned, clamped-clamped, free-free or pinned-free)"
            ),
            FemError::WrongLength { got, expected } => {
                write!(f, "nodal vector has {got} entries, expected {expected}")
            }
            FemError::OutsideLink { x, length } => {
                write!(f, "position {x} m outside the link [0, {length}] m")
            }
            FemError::TooManyElements { requested, max } => write!(
                f,
                "n_elements = {requested} exceeds the maximum {max}: finer meshes are refused \
                 because the modal solvers' round-off (condition number ~ n^4) would exceed what \
                 their checks verify"
            ),
            FemError::TooLarge {
                what,
                bytes,
                max_bytes,
            } => write!(
                f,
                "{what} would allocate {bytes} bytes ({:.3} GB), more than the limit of \
                 {max_bytes} bytes ({:.3} GB)",
                *bytes as f64 / 1e9,
                *max_bytes as f64 / 1e9
            ),
        }
    }
}

impl core::error::Error for FemError {}

/// `n ≤` [`MAX_ELEMENTS`].
fn check_element_count(n: usize) -> Result<(), FemError> {
    if n > MAX_ELEMENTS {
        Err(FemError::TooManyElements {
            requested: n,
            max: MAX_ELEMENTS,
        })
    } else {
        Ok(())
    }
}

fn positive(what: &'static str, value: f64) -> Result<f64, FemError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(FemError::InvalidParameter { what, value })
    }
}

fn non_negative(what: &'static str, value: f64) -> Result<f64, FemError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(FemError::InvalidParameter { what, value })
    }
}

/// Cross-section properties of a beam element for bending in the link's x–z plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    ei: f64,
    rho_a: f64,
}

impl Section {
    /// Section from bending stiffness `EI` (N m², > 0) and mass per unit length `ρA` (kg/m, > 0).
    pub fn new(ei: f64, rho_a: f64) -> Result<Self, FemError> {
        Ok(Self {
            ei: positive("EI", ei)?,
            rho_a: positive("rho*A", rho_a)?,
        })
    }

    /// A massless section of bending stiffness `EI` (N m², > 0), for weightless-beam models that
    /// carry all their mass as point masses. The modal solvers reject a model whose mass matrix
    /// is then singular.
    pub fn massless(ei: f64) -> Result<Self, FemError> {
        Ok(Self {
            ei: positive("EI", ei)?,
            rho_a: 0.0,
        })
    }

    /// Section from material (Young's modulus `e` in Pa, density `rho` in kg/m³) and a solid
    /// rectangle of `width` b and `thickness` h (m) bending about its thin axis:
    /// `I = b h³ / 12`, `A = b h`. All four must be finite and > 0.
    pub fn rectangular(e: f64, rho: f64, width: f64, thickness: f64) -> Result<Self, FemError> {
        let e = positive("Young's modulus E", e)?;
        let rho = positive("density rho", rho)?;
        let b = positive("section width", width)?;
        let h = positive("section thickness", thickness)?;
        Self::new(e * b * h * h * h / 12.0, rho * b * h)
    }

    /// Bending stiffness `E I` in N m².
    pub fn ei(&self) -> f64 {
        self.ei
    }

    /// Mass per unit length `ρ A` in kg/m.
    pub fn rho_a(&self) -> f64 {
        self.rho_a
    }
}

/// Element stiffness matrix of a Hermite beam element of length `l` (m) and bending stiffness
/// `ei` (N m²), DOF order `(w_0, θ_0, w_1, θ_1)` (paper eq. 21–23; docs/design.md §2: scale `EI/l³`).
pub fn element_stiffness(ei: f64, l: f64) -> [[f64; 4]; 4] {
    let c = ei / (l * l * l);
    let (l2, l1) = (l * l, l);
    [
        [12.0 * c, 6.0 * l1 * c, -12.0 * c, 6.0 * l1 * c],
        [6.0 * l1 * c, 4.0 * l2 * c, -6.0 * l1 * c, 2.0 * l2 * c],
        [-12.0 * c, -6.0 * l1 * c, 12.0 * c, -6.0 * l1 * c],
        [6.0 * l1 * c, 2.0 * l2 * c, -6.0 * l1 * c, 4.0 * l2 * c],
    ]
}

/// Consistent element mass matrix of a Hermite beam element of length `l` (m) and mass per unit
/// length `rho_a` (kg/m), DOF order `(w_0, θ_0, w_1, θ_1)` (paper eq. 16; docs/design.md §2: scale
/// `ρA·l/420`).
pub fn element_mass(rho_a: f64, l: f64) -> [[f64; 4]; 4] {
    let c = rho_a * l / 420.0;
    let l2 = l * l;
    [
        [156.0 * c, 22.0 * l * c, 54.0 * c, -13.0 * l * c],
        [22.0 * l * c, 4.0 * l2 * c, 13.0 * l * c, -3.0 * l2 * c],
        [54.0 * c, 13.0 * l * c, 156.0 * c, -22.0 * l * c],
        [-13.0 * l * c, -3.0 * l2 * c, -22.0 * l * c, 4.0 * l2 * c],
    ]
}

/// Hermite cubic shape functions of an element of length `l` (paper eq. 8 as corrected in
/// docs/design.md §2) at local coordinate `s ∈ [0, l]` from the element's first node: returns
/// `(φ, dφ/dx, d²φ/dx²)`, each for DOFs `(w_0, θ_0, w_1, θ_1)`, so that
/// `w(s) = Σ φ_a(s) q_a` (m), `w' = Σ φ'_a q_a` (rad), `w'' = Σ φ''_a q_a` (1/m).
pub fn hermite_shape(s: f64, l: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let (x, x2, x3) = (s, s * s, s * s * s);
    let (l2, l3) = (l * l, l * l * l);
    let phi = [
        1.0 - 3.0 * x2 / l2 + 2.0 * x3 / l3,
        x - 2.0 * x2 / l + x3 / l2,
        3.0 * x2 / l2 - 2.0 * x3 / l3,
        -x2 / l + x3 / l2,
    ];
    let dphi = [
        -6.0 * x / l2 + 6.0 * x2 / l3,
        1.0 - 4.0 * x / l + 3.0 * x2 / l2,
        6.0 * x / l2 - 6.0 * x2 / l3,
        -2.0 * x / l + 3.0 * x2 / l2,
    ];
    let ddphi = [
        -6.0 / l2 + 12.0 * x / l3,
        -4.0 / l + 6.0 * x / l2,
        6.0 / l2 - 12.0 * x / l3,
        -2.0 / l + 6.0 * x / l2,
    ];
    (phi, dphi, ddphi)
}

/// Symmetric banded matrix of half-bandwidth 3, stored compactly by rows: `rows[i][3]` is the
/// diagonal entry `A[i][i]` and `rows[i][3 - d]` the sub-diagonal entry `A[i][i - d]`, `d = 1..=3`
/// (entries before column 0 are held as 0). Both link matrices have this shape in the
/// interleaved deflection/slope DOF order.
#[derive(Clone, Debug, PartialEq)]
pub struct SymBand {
    /// Band rows as described on the type.
    pub rows: Vec<[f64; 4]>,
}

/// Half-bandwidth of the link matrices in the interleaved DOF order.
pub const HALF_BANDWIDTH: usize = 3;

impl SymBand {
    /// A zero matrix of dimension `n`.
    pub fn zeros(n: usize) -> Self {
        Self {
            rows: std::vec![[0.0; 4]; n],
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.rows.len()
    }

    /// Entry `A[i][j]` (0 outside the band).
    ///
    /// # Panics
    /// If `i` or `j` is `≥ dim` (a programming error on this low-level type, not user input).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        let d = i - j;
        if d > HALF_BANDWIDTH {
            0.0
        } else {
            self.rows[i][HALF_BANDWIDTH - d]
        }
    }

    /// Adds `v` to `A[i][j]` and, by symmetry, `A[j][i]`.
    ///
    /// # Panics
    /// If an index is `≥ dim` or `|i − j| > 3`.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        self.rows[i][HALF_BANDWIDTH - (i - j)] += v;
    }

    /// `y = A x`.
    ///
    /// # Panics
    /// If `x` or `y` is shorter than `dim`.
    pub fn mul_vec(&self, x: &[f64], y: &mut [f64]) {
        let r = &self.rows;
        let n = r.len();
        debug_assert!(x.len() == n && y.len() == n);
        // Row i gathers its lower part from row i and its upper part from rows i+1..=i+3.
        let entry = |i: usize| {
            let mut acc = r[i][3] * x[i];
            for d in 1..=3 {
                if i >= d {
                    acc += r[i][3 - d] * x[i - d];
                }
                if i + d < n {
                    acc += r[i + d][3 - d] * x[i + d];
                }
            }
            acc
        };
        if n < 8 {
            for (i, yi) in y.iter_mut().enumerate() {
                *yi = entry(i);
            }
            return;
        }
        for (i, yi) in y.iter_mut().enumerate().take(3) {
            *yi = entry(i);
        }
        for i in 3..n - 3 {
            let (a, b, c, d) = (&r[i], &r[i + 1], &r[i + 2], &r[i + 3]);
            y[i] = a[0] * x[i - 3]
                + a[1] * x[i - 2]
                + a[2] * x[i - 1]
                + a[3] * x[i]
                + b[2] * x[i + 1]
                + c[1] * x[i + 2]
                + d[0] * x[i + 3];
        }
        for (i, yi) in y.iter_mut().enumerate().skip(n - 3) {
            *yi = entry(i);
        }
    }

    /// Dense copy, row-major `dim × dim`, after [`check_dense`] (`what` names it in the error).
    pub fn try_to_dense(&self, what: &'static str) -> Result<Vec<f64>, FemError> {
        check_dense(what, self.dim(), 1)?;
        Ok(self.to_dense())
    }

    /// Dense copy, row-major `dim × dim` (unchecked size: see [`Self::try_to_dense`]).
    pub fn to_dense(&self) -> Vec<f64> {
        let n = self.dim();
        let mut a = std::vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(3)..=i {
                let v = self.get(i, j);
                a[i * n + j] = v;
                a[j * n + i] = v;
            }
        }
        a
    }
}

/// Named boundary-condition sets, or an arbitrary list of constrained DOFs.
///
/// "clamped" fixes deflection and slope, "pinned" fixes the deflection only, "free" nothing; the
/// first word is the root (node 0), the second the tip (node n).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Boundary {
    /// Root clamped, tip free (the paper's description).
    ClampedFree,
    /// Both ends pinned.
    PinnedPinned,
    /// Root clamped, tip pinned.
    ClampedPinned,
    /// Both ends clamped.
    ClampedClamped,
    /// Both ends free (two rigid-body modes).
    FreeFree,
    /// Root pinned, tip free (one rigid-body mode).
    PinnedFree,
    /// Exactly these DOFs (indices into the nodal DOF layout) are fixed at 0.
    Dofs(Vec<usize>),
}

impl FromStr for Boundary {
    type Err = FemError;
    /// Parses `"clamped-free"`, `"pinned-pinned"`, `"clamped-pinned"`, `"clamped-clamped"`,
    /// `"free-free"`, `"pinned-free"` (case-insensitive; `_` or space also separate the words).
    fn from_str(s: &str) -> Result<Self, FemError> {
        let norm: String = s
            .trim()
            .chars()
            .map(|c| match c {
                '_' | ' ' => '-',
                c => c.to_ascii_lowercase(),
            })
            .collect();
        Ok(match norm.as_str() {
            "clamped-free" => Boundary::ClampedFree,
            "pinned-pinned" => Boundary::PinnedPinned,
            "clamped-pinned" => Boundary::ClampedPinned,
            "clamped-clamped" => Boundary::ClampedClamped,
            "free-free" => Boundary::FreeFree,
            "pinned-free" => Boundary::PinnedFree,
            _ => return Err(FemError::UnknownBoundary(s.into())),
        })
    }
}

impl fmt::Display for Boundary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Boundary::ClampedFree => write!(f, "clamped-free"),
            Boundary::PinnedPinned => write!(f, "pinned-pinned"),
            Boundary::ClampedPinned => write!(f, "clamped-pinned"),
            Boundary::ClampedClamped => write!(f, "clamped-clamped"),
            Boundary::FreeFree => write!(f, "free-free"),
            Boundary::PinnedFree => write!(f, "pinned-free"),
            Boundary::Dofs(d) => write!(f, "dofs{d:?}"),
        }
    }
}

impl Boundary {
    /// Constrained DOFs of a link with `n_nodes` nodes, ascending and unique. Errors if a custom
    /// DOF is out of range or `n_nodes < 2`.
    pub fn constrained_dofs(&self, n_nodes: usize) -> Result<Vec<usize>, FemError> {
        if n_nodes < 2 {
            return Err(FemError::NoElements);
        }
        let t = 2 * (n_nodes - 1);
        let mut d = match self {
            Boundary::ClampedFree => std::vec![0, 1],
            Boundary::PinnedPinned => std::vec![0, t],
            Boundary::ClampedPinned => std::vec![0, 1, t],
            Boundary::ClampedClamped => std::vec![0, 1, t, t + 1],
            Boundary::FreeFree => Vec::new(),
            Boundary::PinnedFree => std::vec![0],
            Boundary::Dofs(d) => d.clone(),
        };
        let n_dofs = 2 * n_nodes;
        if let Some(&dof) = d.iter().find(|&&x| x >= n_dofs) {
            return Err(FemError::DofOutOfRange { dof, n_dofs });
        }
        d.sort_unstable();
        d.dedup();
        Ok(d)
    }
}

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
