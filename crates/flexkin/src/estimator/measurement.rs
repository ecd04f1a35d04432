//! What a sensor of a link measures: one row of the selection operator `S` (the enum is
//! `no_std`; its selection rows are built by the `std` design, [`super::design_gains`]).

/// A measurable quantity of a link, i.e. one row `s` of the selection operator `S` (reading
/// `y = s · q_f`). Positions `x` are along the undeformed link from the root, in m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measurement {
    /// Nodal deflection `w_j` (m) at node `node`.
    Deflection {
        /// Node index (0 = root).
        node: usize,
    },
    /// Nodal slope `θ_j` (rad) at node `node`; `node = n` is the paper's tip-slope encoder.
    Slope {
        /// Node index (0 = root).
        node: usize,
    },
    /// Deflection `w(x)` (m) at any point, Hermite-interpolated from the element's nodal DOFs
    /// (paper eq. 7–8, docs/design.md §2 corrected φ2, φ4), e.g. a laser or capacitive probe.
    DeflectionAt {
        /// Position along the link in m, within `[x_0, x_n]`.
        x: f64,
    },
    /// Surface strain of a gauge on the +z face, `ε = −c · w''(x)` (dimensionless), `c` the
    /// half-thickness (gauge's distance from the neutral axis) in m. A gauge on the −z face reads
    /// the negative. `w''` is the Hermite-element curvature (linear within an element); at an
    /// interior node the element to the right is used.
    Strain {
        /// Position along the link in m, within `[x_0, x_n]`.
        x: f64,
        /// Distance of the gauge from the neutral axis in m (> 0), `h/2` for a rectangular
        /// section of thickness `h`.
        half_thickness: f64,
    },
}
