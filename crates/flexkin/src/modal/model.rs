//! The result of a modal solve ([`ModalModel`]) and the line its shapes are measured from
//! ([`ReferenceLine`]).

use std::vec::Vec;

/// The modes of one link: natural frequencies and mass-normalised mode shapes expanded to every
/// nodal DOF of the link (constrained DOFs hold exactly 0).
///
/// DOF layout (crate docs): for node `j` (0 = root), entry `2j` is the deflection `w_j` in m
/// along the link frame's +z, entry `2j + 1` the slope `θ_j` in rad. Shapes are normalised so that
/// `Xᵀ M X = I` (units: m·kg^-½ for deflection rows, rad·kg^-½ for slope rows); the sign of each
/// mode is fixed so that its largest-magnitude deflection entry is positive.
#[derive(Clone, Debug, PartialEq)]
pub struct ModalModel {
    /// Circular natural frequencies ω_k in rad/s, ascending. Rigid-body modes are reported as
    /// exactly `0.0`, never NaN.
    pub omega: Vec<f64>,
    /// `shapes[k]` is mode `k` over all `2 (n + 1)` nodal DOFs.
    pub shapes: Vec<Vec<f64>>,
    /// Node positions `x_j` along the undeformed link from the root, in m (`n + 1` entries).
    pub node_x: Vec<f64>,
}

impl ModalModel {
    /// Number of modes held.
    pub fn n_modes(&self) -> usize {
        self.omega.len()
    }

    /// Number of nodes (`n_elements + 1`).
    pub fn n_nodes(&self) -> usize {
        self.node_x.len()
    }

    /// Natural frequencies in Hz (`ω / 2π`, paper eq. 32), ascending.
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.omega
            .iter()
            .map(|w| w / (2.0 * core::f64::consts::PI))
            .collect()
    }

    /// Mode `k` over all nodal DOFs (see the layout above).
    pub fn shape(&self, k: usize) -> &[f64] {
        &self.shapes[k]
    }

    /// Deflection entry of mode `k` at node `j`.
    pub fn deflection(&self, k: usize, j: usize) -> f64 {
        self.shapes[k][2 * j]
    }

    /// Slope entry of mode `k` at node `j`.
    pub fn slope(&self, k: usize, j: usize) -> f64 {
        self.shapes[k][2 * j + 1]
    }

    /// The same modes described relative to another reference line (docs/design.md §4, §6).
    ///
    /// A mode shape is computed in the link's *undeformed* frame; what a sensor sees, and what the
    /// Delta's kinematics need, is the deformation relative to a line attached to the deformed
    /// link: the **root tangent** (the paper's base frame: `w(0) = θ(0) = 0` by construction) or
    /// the **chord** root→tip (`w(0) = w(L) = 0`). Subtracting that line's rigid motion from every
    /// mode gives, per node `j` at `x_j` (`L` = link length):
    ///
    /// * root tangent: `w̃_j = w_j − w_0 − θ_0 x_j`, `θ̃_j = θ_j − θ_0`;
    /// * chord: `w̃_j = w_j − w_0 − (w_n − w_0) x_j / L`, `θ̃_j = θ_j − (w_n − w_0) / L`.
    ///
    /// For a clamped-free model the root-tangent description is the identity; a pinned-pinned
    /// first mode `sin(πx/L)` seen from its root tangent has tip deflection / tip slope `L/2`
    /// (not the clamped-free `0.7265 L`). Frequencies are unchanged; the shapes are no longer
    /// mass-normalised (rigid-body modes become exactly zero) — they are kinematic patterns for
    /// gain design, not a modal basis.
    pub fn relative_to(&self, line: ReferenceLine) -> ModalModel {
        let n = self.node_x.len();
        let (x0, xl) = (self.node_x[0], self.node_x[n - 1]);
        let length = xl - x0;
        let shapes = self
            .shapes
            .iter()
            .map(|s| {
                let (w0, t0, wn) = (s[0], s[1], s[2 * (n - 1)]);
                let (offset, rot) = match line {
                    ReferenceLine::Undeformed => (0.0, 0.0),
                    ReferenceLine::RootTangent => (w0, t0),
                    ReferenceLine::Chord => (w0, (wn - w0) / length),
                };
                let mut out = s.clone();
                for (j, &x) in self.node_x.iter().enumerate() {
                    out[2 * j] = s[2 * j] - offset - rot * (x - x0);
                    out[2 * j + 1] = s[2 * j + 1] - rot;
                }
                out
            })
            .collect();
        ModalModel {
            omega: self.omega.clone(),
            shapes,
            node_x: self.node_x.clone(),
        }
    }
}

/// The line a link's deformation is measured from (docs/design.md §4).
///
/// Named as text (`FromStr`/`Display`): `"undeformed"`, `"root-tangent"`, `"chord"` (case and
/// `_` for `-` ignored).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceLine {
    /// The undeformed link axis of the FEM model (the modal solution as computed).
    Undeformed,
    /// The tangent of the deformed link at its root (the paper's base frame).
    RootTangent,
    /// The straight line from the deformed link's root to its tip.
    Chord,
}

impl ReferenceLine {
    /// The canonical names, in variant order.
    pub const NAMES: [&'static str; 3] = ["undeformed", "root-tangent", "chord"];

    /// The canonical name (`"undeformed"`, `"root-tangent"`, `"chord"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::Undeformed => Self::NAMES[0],
            Self::RootTangent => Self::NAMES[1],
            Self::Chord => Self::NAMES[2],
        }
    }
}

impl core::fmt::Display for ReferenceLine {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.name())
    }
}

impl core::str::FromStr for ReferenceLine {
    type Err = crate::UnknownName;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        [Self::Undeformed, Self::RootTangent, Self::Chord]
            .into_iter()
            .find(|l| crate::name::matches(s, l.name()))
            .ok_or(crate::UnknownName {
                what: "reference line",
                expected: &Self::NAMES,
            })
    }
}
