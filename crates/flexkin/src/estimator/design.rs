//! Offline gain design (`std`): `G = X_r (S X_r)⁺` from a modal model and a sensor set, with
//! the checks that refuse sensor sets which cannot see a retained mode or are ill-conditioned.

use core::fmt;
use std::vec::Vec;

use super::{Estimator, EstimatorError, Measurement, TipSensor};
use crate::modal::ModalModel;

/// Errors of the offline gain design.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum GainError {
    /// The modal model is inconsistent (lengths, ordering or non-finite entries); the text says
    /// what.
    InvalidModel(&'static str),
    /// No modes were retained.
    NoModes,
    /// A retained mode index is not in the model.
    ModeOutOfRange {
        /// The rejected index.
        mode: usize,
        /// Modes available.
        n_modes: usize,
    },
    /// A mode was retained twice.
    DuplicateMode {
        /// The repeated index.
        mode: usize,
    },
    /// Fewer measurements than retained modes.
    TooFewMeasurements {
        /// Measurements given.
        measurements: usize,
        /// Modes retained.
        modes: usize,
    },
    /// A measurement is not on the link or has an invalid parameter; `index` is its position in
    /// the list.
    InvalidMeasurement {
        /// Which measurement.
        index: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// No sensor of the set sees retained mode `mode`: every sensor sits at (or too near) a node
    /// of that mode, where it reads less than `threshold` times the mode's peak value of the
    /// same kind ([`MIN_MODE_VISIBILITY`]). The modal coordinate would be noise divided by
    /// almost zero.
    ModeNotObserved {
        /// The unobserved mode (index into the model).
        mode: usize,
        /// Largest relative reading of that mode over the sensor set.
        visibility: f64,
        /// The threshold it fell below.
        threshold: f64,
    },
    /// The equilibrated matrix `S X_r` has a condition number above [`MAX_CONDITION`]: the
    /// sensors cannot tell the retained modes apart.
    IllConditioned {
        /// 2-norm condition number of the row- and column-equilibrated `S X_r`.
        condition: f64,
        /// The threshold it exceeded.
        threshold: f64,
    },
    /// Retained mode `mode` shares its frequency with mode `other`, which is not retained
    /// (`|ω_mode² − ω_other²| ≤` [`DEGENERACY_TOLERANCE`] `· max ω²`; e.g. the two rigid-body
    /// modes of a free-free link, both ω = 0). Its shape is then any combination of the two
    /// (whichever the eigensolver returned), so no gain from it alone is defined: retain both or
    /// neither. Only the model's modes are compared: compute at least one mode beyond the
    /// highest retained.
    DegenerateMode {
        /// The retained mode (index into the model).
        mode: usize,
        /// The mode with the same frequency that is not retained.
        other: usize,
        /// Their common natural frequency, rad/s.
        omega: f64,
    },
    /// The requested fixed sizes do not match the designed gains.
    DimensionMismatch {
        /// `(dofs, measurements)` of the gains.
        designed: (usize, usize),
        /// `(D, K)` requested.
        requested: (usize, usize),
    },
}

impl fmt::Display for GainError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidModel(why) => write!(f, "invalid modal model: {why}"),
            Self::NoModes => write!(f, "no modes retained"),
            Self::ModeOutOfRange { mode, n_modes } => {
                write!(f, "mode {mode} requested but the model has {n_modes} modes")
            }
            Self::DuplicateMode { mode } => write!(f, "mode {mode} retained twice"),
            Self::TooFewMeasurements {
                measurements,
                modes,
            } => write!(
                f,
                "{measurements} measurements cannot determine {modes} modal coordinates (need k >= r)"
            ),
            Self::InvalidMeasurement { index, reason } => {
                write!(f, "measurement {index}: {reason}")
            }
            Self::ModeNotObserved {
                mode,
                visibility,
                threshold,
            } => write!(
                f,
                "sensor set does not observe mode {mode}: every sensor sits at a node of that mode \
                 (relative reading {visibility:.3e} < {threshold:.1e}); move a sensor or drop the mode"
            ),
            Self::IllConditioned {
                condition,
                threshold,
            } => write!(
                f,
                "sensor set is ill-conditioned for the retained modes (condition number {condition:.3e} > {threshold:.1e})"
            ),
            Self::DegenerateMode { mode, other, omega } => write!(
                f,
                "mode {mode} shares its natural frequency ({omega:.6e} rad/s) with mode {other}, \
                 which is not retained: its shape is any mix of the two, so no gain from it alone \
                 is defined; retain both or neither"
            ),
            Self::DimensionMismatch {
                designed,
                requested,
            } => write!(
                f,
                "gains are {}x{} but {}x{} was requested",
                designed.0, designed.1, requested.0, requested.1
            ),
        }
    }
}

impl std::error::Error for GainError {}

/// Minimum relative visibility of each retained mode: at least one sensor must read the mode at
/// ≥ 1e-3 of that mode's peak value of the same kind over the link (peak |w| over the nodes for
/// deflection sensors, peak |θ| for slope sensors, peak `c|w''|` over the element ends for strain
/// gauges). Below it the modal coordinate amplifies sensor noise > 1000× relative to a
/// well-placed sensor, i.e. the sensor sits at a node of the mode.
pub const MIN_MODE_VISIBILITY: f64 = 1e-3;

/// Relative gap below which two modes count as sharing a frequency ([`GainError::DegenerateMode`]):
/// `|ω_i² − ω_j²| ≤ 1e-9 · max ω²`. The eigensolvers resolve eigenvalues to round-off of the
/// largest (~1e-15 relative); an eigenvector's sensitivity grows as the inverse gap, so at a
/// gap of 1e-9 its shape is already only defined to ~1e-6 of the neighbouring mode.
pub const DEGENERACY_TOLERANCE: f64 = 1e-9;

/// Largest accepted 2-norm condition number of `S X_r` after scaling its rows and then its
/// columns to unit 2-norm (so units and mode normalisation do not matter). 1e6 keeps the gain
/// design's round-off near 1e-10 and flags sensor sets that cannot separate the modes.
pub const MAX_CONDITION: f64 = 1e6;

/// Hermite shape functions `[φ, φ', φ'']` of an element of length `l` at local coordinate `s`
/// (the FEM module's, paper eq. 8 with docs/design.md §2's corrected φ2, φ4).
fn hermite(s: f64, l: f64) -> [[f64; 4]; 3] {
    let (phi, dphi, ddphi) = crate::fem::hermite_shape(s, l);
    [phi, dphi, ddphi]
}

/// Row `s` (over all `2·node_x.len()` DOFs) with `reading = s · q`, for derivative order
/// `order` ∈ {0, 1, 2} of `w` at `x`.
fn interpolation_row(node_x: &[f64], x: f64, order: usize) -> Option<Vec<f64>> {
    let n_el = node_x.len().checked_sub(1)?;
    if n_el == 0 || !x.is_finite() || x < node_x[0] || x > node_x[n_el] {
        return None;
    }
    // Element containing x; at an interior node take the element to the right.
    let e = (0..n_el).find(|&e| x < node_x[e + 1]).unwrap_or(n_el - 1);
    let l = node_x[e + 1] - node_x[e];
    let phi = hermite(x - node_x[e], l)[order];
    let mut row = vec![0.0; 2 * node_x.len()];
    row[2 * e..2 * e + 4].copy_from_slice(&phi);
    Some(row)
}

impl Measurement {
    /// The selection row `s` over all nodal DOFs of a mesh with nodes `node_x` (m), so that the
    /// reading is `s · q`. `None` if the measurement is not on the link or has a bad parameter.
    pub fn selection_row(&self, node_x: &[f64]) -> Option<Vec<f64>> {
        let dofs = 2 * node_x.len();
        match *self {
            Self::Deflection { node } | Self::Slope { node } => {
                if node >= node_x.len() {
                    return None;
                }
                let mut row = vec![0.0; dofs];
                row[2 * node + usize::from(matches!(self, Self::Slope { .. }))] = 1.0;
                Some(row)
            }
            Self::DeflectionAt { x } => interpolation_row(node_x, x, 0),
            Self::Strain { x, half_thickness } => {
                if !(half_thickness.is_finite() && half_thickness > 0.0) {
                    return None;
                }
                let mut row = interpolation_row(node_x, x, 2)?;
                row.iter_mut().for_each(|v| *v *= -half_thickness);
                Some(row)
            }
        }
    }

    /// The reading this sensor gives for nodal DOFs `q` on the mesh `node_x`.
    pub fn read(&self, node_x: &[f64], q: &[f64]) -> Option<f64> {
        let row = self.selection_row(node_x)?;
        (q.len() == row.len()).then(|| row.iter().zip(q).map(|(a, b)| a * b).sum())
    }

    /// Peak magnitude of this measurement's kind over the link for nodal DOFs `q` (reference for
    /// [`MIN_MODE_VISIBILITY`]).
    fn peak_of_kind(&self, node_x: &[f64], q: &[f64]) -> f64 {
        let nodes = node_x.len();
        match *self {
            Self::Deflection { .. } | Self::DeflectionAt { .. } => {
                (0..nodes).map(|j| q[2 * j].abs()).fold(0.0, f64::max)
            }
            Self::Slope { .. } => (0..nodes).map(|j| q[2 * j + 1].abs()).fold(0.0, f64::max),
            Self::Strain { half_thickness, .. } => {
                let mut peak: f64 = 0.0;
                for e in 0..nodes - 1 {
                    let l = node_x[e + 1] - node_x[e];
                    for s in [0.0, l] {
                        let phi = hermite(s, l)[2];
                        let w2: f64 = (0..4).map(|i| phi[i] * q[2 * e + i]).sum();
                        peak = peak.max(half_thickness * w2.abs());
                    }
                }
                peak
            }
        }
    }
}

/// Designed gains `G = X_r (S X_r)⁺` (`n_dof × k`, row-major) with the choices that produced
/// them. Built by [`design_gains`].
#[derive(Clone, Debug, PartialEq)]
pub struct GainMatrix {
    n_dof: usize,
    modes: Vec<usize>,
    measurements: Vec<Measurement>,
    gains: Vec<f64>,
    condition: f64,
}

impl GainMatrix {
    /// Number of nodal DOFs (rows).
    pub fn n_dof(&self) -> usize {
        self.n_dof
    }

    /// Number of measurements `k` (columns).
    pub fn n_measurements(&self) -> usize {
        self.measurements.len()
    }

    /// Retained mode indices.
    pub fn modes(&self) -> &[usize] {
        &self.modes
    }

    /// The measurements, in column order.
    pub fn measurements(&self) -> &[Measurement] {
        &self.measurements
    }

    /// Condition number of the equilibrated `S X_r` (see [`MAX_CONDITION`]).
    pub fn condition(&self) -> f64 {
        self.condition
    }

    /// Gain from measurement `m` to nodal DOF `dof` (units: DOF unit per measurement unit);
    /// `None` if either index is out of range.
    pub fn gain(&self, dof: usize, m: usize) -> Option<f64> {
        (m < self.n_measurements())
            .then(|| self.row(dof).map(|r| r[m]))
            .flatten()
    }

    /// Row `dof` of `G` (gains from every measurement to that DOF); `None` if out of range.
    pub fn row(&self, dof: usize) -> Option<&[f64]> {
        (dof < self.n_dof).then(|| self.row_in_range(dof))
    }

    fn row_in_range(&self, dof: usize) -> &[f64] {
        let k = self.n_measurements();
        &self.gains[dof * k..(dof + 1) * k]
    }

    /// Gains to the tip deflection `δ = w_n` (row `n_dof − 2`).
    pub fn tip_deflection_gains(&self) -> &[f64] {
        self.row_in_range(self.n_dof - 2)
    }

    /// `q_f = G y` for measurements `y` (allocating convenience for offline use). Errors on a
    /// wrong length ([`EstimatorError::BadDimension`] with the length given), a non-finite entry,
    /// or finite entries whose product overflows ([`EstimatorError::Overflow`], as
    /// [`Estimator::step`] reports it).
    pub fn estimate(&self, y: &[f64]) -> Result<Vec<f64>, EstimatorError> {
        let mut q = std::vec![0.0; self.n_dof];
        self.estimate_into(y, &mut q)?;
        Ok(q)
    }

    /// `q_f = G y` written into `q` (`n_dof` entries, DOF layout of the module docs): the kernel
    /// of [`Self::estimate`] without allocation, for batches. Each entry is
    /// `Σ_m G[dof][m] · y[m]` summed in measurement order, so a batch equals the per-sample
    /// path bit for bit. Errors as [`Self::estimate`], and with
    /// [`EstimatorError::BadDimension`] (the length given) if `q.len() != n_dof`; on any error
    /// `q` holds no meaning.
    pub fn estimate_into(&self, y: &[f64], q: &mut [f64]) -> Result<(), EstimatorError> {
        let k = self.n_measurements();
        if y.len() != k {
            return Err(EstimatorError::BadDimension { dofs: y.len() });
        }
        if q.len() != self.n_dof {
            return Err(EstimatorError::BadDimension { dofs: q.len() });
        }
        if let Some(index) = y.iter().position(|v| !v.is_finite()) {
            return Err(EstimatorError::NonFiniteInput { index });
        }
        for (d, out) in q.iter_mut().enumerate() {
            *out = dot(self.row_in_range(d), y);
        }
        if q.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(EstimatorError::Overflow)
        }
    }

    /// `Σ_m G[dof][m] · y[m]` for one DOF: the entry [`Self::estimate_into`] writes (`y` of
    /// length `k`, finite). `None` if `dof` is out of range or `y` has the wrong length; the
    /// caller checks the result for overflow. For batches that need only some DOFs (e.g. the
    /// tip deflection).
    pub fn estimate_dof(&self, dof: usize, y: &[f64]) -> Option<f64> {
        (y.len() == self.n_measurements()).then(|| self.row(dof).map(|r| dot(r, y)))?
    }

    /// The gains as a fixed-size array `G[dof][measurement]` for [`Estimator::new`].
    pub fn to_array<const D: usize, const K: usize>(&self) -> Result<[[f64; K]; D], GainError> {
        if D != self.n_dof || K != self.n_measurements() {
            return Err(GainError::DimensionMismatch {
                designed: (self.n_dof, self.n_measurements()),
                requested: (D, K),
            });
        }
        let mut g = [[0.0; K]; D];
        for (d, row) in g.iter_mut().enumerate() {
            row.copy_from_slice(self.row_in_range(d));
        }
        Ok(g)
    }

    /// An online [`Estimator`] with these gains.
    pub fn to_estimator<const D: usize, const K: usize>(
        &self,
    ) -> Result<Estimator<D, K>, GainError> {
        let g = self.to_array::<D, K>()?;
        Estimator::new(g).map_err(|_| GainError::InvalidModel("gains not finite"))
    }

    /// The paper's one-gain [`TipSensor`] (requires exactly one measurement).
    pub fn to_tip_sensor(&self) -> Result<TipSensor, GainError> {
        if self.n_measurements() != 1 {
            return Err(GainError::DimensionMismatch {
                designed: (self.n_dof, self.n_measurements()),
                requested: (self.n_dof, 1),
            });
        }
        TipSensor::new(self.tip_deflection_gains()[0])
            .map_err(|_| GainError::InvalidModel("gains not finite"))
    }
}

fn validate_model(model: &ModalModel) -> Result<(), GainError> {
    let nodes = model.n_nodes();
    if nodes < 2 {
        return Err(GainError::InvalidModel("fewer than two nodes"));
    }
    if model.shapes.len() != model.omega.len() {
        return Err(GainError::InvalidModel("shapes and omega differ in length"));
    }
    if model.node_x.iter().any(|x| !x.is_finite()) || model.node_x.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(GainError::InvalidModel(
            "node positions not finite and strictly increasing",
        ));
    }
    if model.shapes.iter().any(|s| s.len() != 2 * nodes) {
        return Err(GainError::InvalidModel(
            "a mode shape does not have 2 entries per node",
        ));
    }
    if model.shapes.iter().flatten().any(|v| !v.is_finite()) {
        return Err(GainError::InvalidModel("a mode shape entry is not finite"));
    }
    Ok(())
}

/// Designs the constant gains `G = X_r (S X_r)⁺` mapping measurements to all nodal DOFs (paper
/// eq. 3–4 generalised to `r` modes and `k ≥ r` sensors; `r = k = 1` with
/// `Measurement::Slope { node: n }` is the paper's case, giving `G = X_1 / X_1[tip slope]`).
///
/// `modes` are indices into `model` (0 = first mode). For `k > r` the pseudo-inverse is the
/// unweighted least-squares one in the measurements' own units (scale the readings beforehand if
/// sensors of different kinds should count equally).
///
/// Refuses (typed [`GainError`]): an inconsistent model, no/duplicate/out-of-range modes,
/// `k < r`, a retained mode whose frequency an unretained mode shares ([`GainError::DegenerateMode`]),
/// measurements off the link or with a non-positive half-thickness, a retained mode that
/// no sensor sees ([`MIN_MODE_VISIBILITY`]) and an ill-conditioned set ([`MAX_CONDITION`]).
pub fn design_gains(
    model: &ModalModel,
    modes: &[usize],
    measurements: &[Measurement],
) -> Result<GainMatrix, GainError> {
    use nalgebra::DMatrix;

    validate_model(model)?;
    if modes.is_empty() {
        return Err(GainError::NoModes);
    }
    for (i, &m) in modes.iter().enumerate() {
        if m >= model.n_modes() {
            return Err(GainError::ModeOutOfRange {
                mode: m,
                n_modes: model.n_modes(),
            });
        }
        if modes[..i].contains(&m) {
            return Err(GainError::DuplicateMode { mode: m });
        }
    }
    // A retained mode whose eigenvalue another (unretained) mode shares has no unique shape.
    let lam_max = model.omega.iter().fold(0.0f64, |a, &w| a.max(w * w));
    for &m in modes {
        let lam = model.omega[m] * model.omega[m];
        for (j, &w) in model.omega.iter().enumerate() {
            if j != m
                && !modes.contains(&j)
                && (w * w - lam).abs() <= DEGENERACY_TOLERANCE * lam_max
            {
                return Err(GainError::DegenerateMode {
                    mode: m,
                    other: j,
                    omega: model.omega[m],
                });
            }
        }
    }
    let (r, k) = (modes.len(), measurements.len());
    if k < r {
        return Err(GainError::TooFewMeasurements {
            measurements: k,
            modes: r,
        });
    }
    let n_dof = 2 * model.n_nodes();
    let rows: Vec<Vec<f64>> = measurements
        .iter()
        .enumerate()
        .map(|(index, m)| {
            m.selection_row(&model.node_x)
                .ok_or(GainError::InvalidMeasurement {
                    index,
                    reason: match m {
                        Measurement::Deflection { .. } | Measurement::Slope { .. } => {
                            "node index beyond the tip"
                        }
                        _ => {
                            "position not finite or outside the link, or half-thickness not finite and > 0"
                        }
                    },
                })
        })
        .collect::<Result<_, _>>()?;

    // A = S X_r (k × r).
    let a = DMatrix::from_fn(k, r, |i, c| {
        rows[i]
            .iter()
            .zip(&model.shapes[modes[c]])
            .map(|(s, x)| s * x)
            .sum::<f64>()
    });

    // Each retained mode must be seen by at least one sensor.
    for (c, &mode) in modes.iter().enumerate() {
        let shape = &model.shapes[mode];
        let visibility = (0..k)
            .map(|i| {
                let peak = measurements[i].peak_of_kind(&model.node_x, shape);
                if peak > 0.0 {
                    a[(i, c)].abs() / peak
                } else {
                    0.0
                }
            })
            .fold(0.0, f64::max);
        if visibility < MIN_MODE_VISIBILITY {
            return Err(GainError::ModeNotObserved {
                mode,
                visibility,
                threshold: MIN_MODE_VISIBILITY,
            });
        }
    }

    // Condition number of the equilibrated matrix (rows, then columns, to unit 2-norm).
    let mut b = a.clone();
    for mut row in b.row_iter_mut() {
        let n = row.norm();
        if n > 0.0 {
            row /= n;
        }
    }
    for mut col in b.column_iter_mut() {
        let n = col.norm();
        if n > 0.0 {
            col /= n;
        }
    }
    let sv = b.singular_values();
    let (smax, smin) = (sv.max(), sv.min());
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    if condition.is_nan() || condition > MAX_CONDITION {
        return Err(GainError::IllConditioned {
            condition,
            threshold: MAX_CONDITION,
        });
    }

    // A⁺ = D_c (A D_c)⁺ with D_c the column scaling (exact for full column rank).
    let col_norms: Vec<f64> = a.column_iter().map(|c| c.norm()).collect();
    let mut ad = a.clone();
    for (mut col, n) in ad.column_iter_mut().zip(&col_norms) {
        col /= *n;
    }
    let pinv = ad
        .svd(true, true)
        .pseudo_inverse(0.0)
        .map_err(|_| GainError::IllConditioned {
            condition,
            threshold: MAX_CONDITION,
        })?;
    let mut pinv = pinv; // r × k
    for (mut row, n) in pinv.row_iter_mut().zip(&col_norms) {
        row /= *n;
    }
    let xr = DMatrix::from_fn(n_dof, r, |d, c| model.shapes[modes[c]][d]);
    let g = xr * pinv; // n_dof × k
    let gains: Vec<f64> = (0..n_dof)
        .flat_map(|d| (0..k).map(move |m| (d, m)))
        .map(|(d, m)| g[(d, m)])
        .collect();
    if gains.iter().any(|v| !v.is_finite()) {
        return Err(GainError::InvalidModel("gains not finite"));
    }
    Ok(GainMatrix {
        n_dof,
        modes: modes.to_vec(),
        measurements: measurements.to_vec(),
        gains,
        condition,
    })
}

/// The paper's virtual sensor (eq. 39 with `ε_1 = θ_tip`): mode `mode` only, tip-slope input.
/// Same as `design_gains(model, &[mode], &[Measurement::Slope { node: n }])`.
pub fn tip_slope_gains(model: &ModalModel, mode: usize) -> Result<GainMatrix, GainError> {
    let tip = model.n_nodes().saturating_sub(1);
    design_gains(model, &[mode], &[Measurement::Slope { node: tip }])
}

/// `Σ g_m y_m` in index order (the one gain product of [`GainMatrix`]).
#[inline]
fn dot(row: &[f64], y: &[f64]) -> f64 {
    row.iter().zip(y).map(|(g, v)| g * v).sum()
}
