//! Modal analysis of a link: the generalised symmetric-definite eigenproblem `K X = ω² M X`
//! (paper eq. 24–31, 39).
//!
//! The solver itself is added by the FEM/modal work; this file fixes the data type every other
//! module consumes, [`ModalModel`].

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
}
