//! The virtual sensor over many samples at once (`std`): [`GainMatrix::estimate_batch`], the
//! kernel behind vectorised front ends (the Python `VirtualSensor.estimate_batch`).

use super::{EstimatorError, GainMatrix};
use core::fmt;

/// Output buffers of [`GainMatrix::estimate_batch`] for `count` samples of a link with `nodes`
/// nodes, row-major: `tip[s]`, `deflection[s·nodes + j]`, `slope[s·nodes + j]`.
#[derive(Debug)]
pub struct BatchOutput<'a> {
    /// Tip deflection `δ = w_n` of each sample in m (per m or rad of input for rates and
    /// accelerations: the same gains apply, paper eq. 4). `count` entries.
    pub tip: &'a mut [f64],
    /// Nodal deflections `w_j` (m), `count · nodes` entries, or `None` to skip them.
    pub deflection: Option<&'a mut [f64]>,
    /// Nodal slopes `θ_j` (rad), `count · nodes` entries; given exactly when `deflection` is.
    pub slope: Option<&'a mut [f64]>,
}

/// Why [`GainMatrix::estimate_batch`] stopped: the sample (0-based) and the error
/// ([`EstimatorError::NonFiniteInput`] with the measurement's index within the sample,
/// [`EstimatorError::Overflow`], or [`EstimatorError::BadDimension`] with the offending buffer
/// length at sample 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BatchError {
    /// Sample at which the batch stopped.
    pub sample: usize,
    /// What went wrong there.
    pub error: EstimatorError,
}

impl fmt::Display for BatchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "sample {}: {}", self.sample, self.error)
    }
}

impl std::error::Error for BatchError {}

impl GainMatrix {
    /// `q_f = G y` for `count = y.len() / k` samples of `k` measurements each (row-major), into
    /// `out` (see [`BatchOutput`]). Every output equals [`Self::estimate_into`]'s for that
    /// sample bit for bit (each entry is the same sum in measurement order; with one
    /// measurement it is the product `g · y`, which equals the one-term sum exactly). Stops at
    /// the first sample with a non-finite input or an overflowing output; outputs of that and
    /// later samples hold no meaning then.
    pub fn estimate_batch(&self, y: &[f64], out: BatchOutput<'_>) -> Result<(), BatchError> {
        let k = self.n_measurements();
        let nodes = self.n_dof() / 2;
        let bad = |len: usize| BatchError {
            sample: 0,
            error: EstimatorError::BadDimension { dofs: len },
        };
        if !y.len().is_multiple_of(k) {
            return Err(bad(y.len()));
        }
        let count = y.len() / k;
        let BatchOutput {
            tip,
            deflection,
            slope,
        } = out;
        if tip.len() != count {
            return Err(bad(tip.len()));
        }
        let nodal = match (deflection, slope) {
            (None, None) => None,
            (Some(w), Some(t)) => {
                for len in [w.len(), t.len()] {
                    if len != count * nodes {
                        return Err(bad(len));
                    }
                }
                Some((w, t))
            }
            (Some(w), None) | (None, Some(w)) => return Err(bad(w.len())),
        };
        if k == 1 {
            one_measurement(self, y, tip, nodal)
        } else {
            many_measurements(self, y, tip, nodal)
        }
    }
}

/// One measurement: every output is `g · y`. Written as plain slices so the loops vectorise;
/// overflow and non-finite inputs are excluded up front instead of by reading every output back
/// (rounding is monotonic: if `max|g| · max|y|` is finite, so is every product).
fn one_measurement(
    gm: &GainMatrix,
    y: &[f64],
    tip: &mut [f64],
    nodal: Option<(&mut [f64], &mut [f64])>,
) -> Result<(), BatchError> {
    let nodes = gm.n_dof() / 2;
    let col = |d: usize| gm.row(d).map_or(0.0, |r| r[0]);
    let g_tip = col(2 * nodes - 2);
    let gw: Vec<f64> = (0..nodes).map(|j| col(2 * j)).collect();
    let gs: Vec<f64> = (0..nodes).map(|j| col(2 * j + 1)).collect();
    // `0 · v` is ±0 for finite `v` and NaN otherwise: one vectorisable pass finds both the
    // largest input and whether any is not finite.
    let (y_max, probe) = y
        .iter()
        .fold((0.0f64, 0.0f64), |(m, p), v| (m.max(v.abs()), p + v * 0.0));
    if probe != 0.0 {
        let sample = y.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(BatchError {
            sample,
            error: EstimatorError::NonFiniteInput { index: 0 },
        });
    }
    let used: &[f64] = if nodal.is_some() {
        &gw
    } else {
        &gw[nodes - 1..]
    };
    let slopes: &[f64] = if nodal.is_some() { &gs } else { &[] };
    let g_max = used
        .iter()
        .chain(slopes)
        .fold(0.0f64, |m, g| m.max(g.abs()));
    if !(g_max * y_max).is_finite()
        && let Some(sample) = y
            .iter()
            .position(|&v| used.iter().chain(slopes).any(|g| !(g * v).is_finite()))
    {
        return Err(BatchError {
            sample,
            error: EstimatorError::Overflow,
        });
    }
    for (t, &v) in tip.iter_mut().zip(y) {
        *t = g_tip * v;
    }
    if let Some((w, t)) = nodal {
        fill_one(w, t, &gw, &gs, y);
    }
    Ok(())
}

/// `deflection[s, j] = gw[j] · y[s]`, `slope[s, j] = gs[j] · y[s]` (row-major, `nodes` values
/// per sample); the common small node counts are fixed at compile time so that each sample
/// becomes a few full-width vector stores.
fn fill_one(deflection: &mut [f64], slope: &mut [f64], gw: &[f64], gs: &[f64], y: &[f64]) {
    fn fixed<const N: usize>(dw: &mut [f64], ds: &mut [f64], gw: &[f64], gs: &[f64], y: &[f64]) {
        let (Ok(gw), Ok(gs)) = (<[f64; N]>::try_from(gw), <[f64; N]>::try_from(gs)) else {
            return general(dw, ds, gw, gs, y);
        };
        for ((dw, ds), &v) in dw.chunks_exact_mut(N).zip(ds.chunks_exact_mut(N)).zip(y) {
            for j in 0..N {
                dw[j] = gw[j] * v;
                ds[j] = gs[j] * v;
            }
        }
    }
    fn general(dw: &mut [f64], ds: &mut [f64], gw: &[f64], gs: &[f64], y: &[f64]) {
        let nodes = gw.len();
        for ((dw, ds), &v) in dw
            .chunks_exact_mut(nodes)
            .zip(ds.chunks_exact_mut(nodes))
            .zip(y)
        {
            for j in 0..nodes {
                dw[j] = gw[j] * v;
                ds[j] = gs[j] * v;
            }
        }
    }
    match gw.len() {
        2 => fixed::<2>(deflection, slope, gw, gs, y),
        3 => fixed::<3>(deflection, slope, gw, gs, y),
        4 => fixed::<4>(deflection, slope, gw, gs, y),
        5 => fixed::<5>(deflection, slope, gw, gs, y),
        6 => fixed::<6>(deflection, slope, gw, gs, y),
        8 => fixed::<8>(deflection, slope, gw, gs, y),
        _ => general(deflection, slope, gw, gs, y),
    }
}

/// Several measurements: per sample the dot products of [`GainMatrix::estimate_into`].
fn many_measurements(
    gm: &GainMatrix,
    y: &[f64],
    tip: &mut [f64],
    mut nodal: Option<(&mut [f64], &mut [f64])>,
) -> Result<(), BatchError> {
    let k = gm.n_measurements();
    let nodes = gm.n_dof() / 2;
    for (s, ys) in y.chunks_exact(k).enumerate() {
        let fail = |error| BatchError { sample: s, error };
        if let Some(index) = ys.iter().position(|v| !v.is_finite()) {
            return Err(fail(EstimatorError::NonFiniteInput { index }));
        }
        let t = gm
            .estimate_dof(2 * nodes - 2, ys)
            .ok_or(fail(EstimatorError::BadDimension { dofs: k }))?;
        if !t.is_finite() {
            return Err(fail(EstimatorError::Overflow));
        }
        tip[s] = t;
        if let Some((w, th)) = nodal.as_mut() {
            let (w, th) = (&mut w[s * nodes..][..nodes], &mut th[s * nodes..][..nodes]);
            for j in 0..nodes {
                let (a, b) = (
                    gm.estimate_dof(2 * j, ys).unwrap_or(f64::NAN),
                    gm.estimate_dof(2 * j + 1, ys).unwrap_or(f64::NAN),
                );
                if !(a.is_finite() && b.is_finite()) {
                    return Err(fail(EstimatorError::Overflow));
                }
                w[j] = a;
                th[j] = b;
            }
        }
    }
    Ok(())
}
