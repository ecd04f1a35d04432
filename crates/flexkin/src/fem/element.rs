//! One beam element: its cross-section, its stiffness and mass matrices and the Hermite shape
//! functions (docs/design.md §2 corrects the paper's φ2, φ4).

use super::FemError;
use super::error::positive;

/// Cross-section properties of a beam element for bending in the link's x–z plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section {
    pub(super) ei: f64,
    pub(super) rho_a: f64,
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
