//! The online virtual sensor (`no_std`, no allocation): gains stored as numbers, one sample in,
//! nodal deflections, slopes and their rates and accelerations out.

use core::fmt;

use crate::online::Online;

/// Errors of the online estimator (`no_std`).
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum EstimatorError {
    /// A measurement (position, rate or acceleration entry) was NaN or infinite. `index` is the
    /// measurement's position in the sample. The estimator state was left unchanged.
    NonFiniteInput {
        /// Which measurement (0-based) was not finite.
        index: usize,
    },
    /// A gain was NaN or infinite.
    NonFiniteGain,
    /// Finite inputs produced a non-finite output (|value × gain| overflowed `f64`). The
    /// estimator state was left unchanged.
    Overflow,
    /// The DOF count `D` does not describe a link: it must be even and ≥ 4 (two nodes).
    BadDimension {
        /// The rejected DOF count.
        dofs: usize,
    },
}

impl fmt::Display for EstimatorError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFiniteInput { index } => {
                write!(
                    f,
                    "measurement {index} is not finite; estimator state unchanged"
                )
            }
            Self::NonFiniteGain => write!(f, "a gain is not finite"),
            Self::Overflow => write!(f, "estimate overflowed; estimator state unchanged"),
            Self::BadDimension { dofs } => write!(
                f,
                "{dofs} DOFs do not describe a link (need an even number >= 4: deflection and slope per node)"
            ),
        }
    }
}

impl core::error::Error for EstimatorError {}

/// The paper's virtual sensor in its cheapest form (`r = k = 1`, tip-slope input): the tip
/// deflection `δ = g · θ_tip`, with the same gain for rate and acceleration (paper eq. 3–4).
///
/// `g` (m/rad) is `X_1[tip deflection] / X_1[tip slope]`; for the platen of docs/design.md §3,
/// clamped-free, 3 elements, `g ≈ 0.29059 m/rad ≈ 0.7265 L`. Positive `θ_tip` (tangent turning
/// toward +z) gives positive `δ` (along the base frame's +z) for clamped-free modes.
///
/// Each call costs one finiteness check and one multiply per quantity; it holds no state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipSensor {
    gain: f64,
}

/// Tip deflection `δ` (m), its rate (m/s) and acceleration (m/s²) from [`TipSensor::kinematics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipKinematics {
    /// Tip deflection `δ = w_n` in m along the base frame's +z.
    pub deflection: f64,
    /// `dδ/dt` in m/s.
    pub rate: f64,
    /// `d²δ/dt²` in m/s².
    pub acceleration: f64,
}

impl TipSensor {
    /// A tip sensor from its stored gain `g` in m/rad (tip deflection per tip slope). Errors if
    /// `g` is not finite. (A zero gain is accepted: it is the rigid-link limit.)
    pub const fn new(gain: f64) -> Result<Self, EstimatorError> {
        if gain.is_finite() {
            Ok(Self { gain })
        } else {
            Err(EstimatorError::NonFiniteGain)
        }
    }

    /// The gain `g` in m/rad.
    pub const fn gain(&self) -> f64 {
        self.gain
    }

    /// Tip deflection `δ = g θ` in m from the tip slope `θ` in rad (paper eq. 3).
    #[inline(always)]
    pub fn deflection(&self, tip_slope: f64) -> Result<f64, EstimatorError> {
        // One check on the product covers NaN/inf input (the gain is finite) and overflow.
        let d = self.gain * tip_slope;
        if d.is_finite() {
            Ok(d)
        } else if tip_slope.is_finite() {
            Err(EstimatorError::Overflow)
        } else {
            Err(EstimatorError::NonFiniteInput { index: 0 })
        }
    }

    /// `δ, δ̇, δ̈` from the tip slope (rad), its rate (rad/s) and acceleration (rad/s²), all with
    /// the same gain (paper eq. 4). Any non-finite input gives an error (index 0 = slope,
    /// 1 = rate, 2 = acceleration).
    #[inline]
    pub fn kinematics(
        &self,
        tip_slope: f64,
        rate: f64,
        acceleration: f64,
    ) -> Result<TipKinematics, EstimatorError> {
        let k = TipKinematics {
            deflection: self.gain * tip_slope,
            rate: self.gain * rate,
            acceleration: self.gain * acceleration,
        };
        if k.deflection.is_finite() && k.rate.is_finite() && k.acceleration.is_finite() {
            return Ok(k);
        }
        // Cold path: say which input was bad, or that the product overflowed.
        match [tip_slope, rate, acceleration]
            .iter()
            .position(|v| !v.is_finite())
        {
            Some(index) => Err(EstimatorError::NonFiniteInput { index }),
            None => Err(EstimatorError::Overflow),
        }
    }
}

/// One measurement sample for an [`Estimator`] with `K` measured quantities: their values and,
/// optionally, their first and second time derivatives (units of each quantity: m, rad or
/// strain; per s and per s² for the derivatives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const K: usize> {
    /// Measured values `y`.
    pub position: [f64; K],
    /// Measured rates `ẏ`, if available.
    pub rate: Option<[f64; K]>,
    /// Measured accelerations `ÿ`, if available.
    pub acceleration: Option<[f64; K]>,
}

impl<const K: usize> Sample<K> {
    /// A sample with positions only.
    pub const fn position(position: [f64; K]) -> Self {
        Self {
            position,
            rate: None,
            acceleration: None,
        }
    }
}

/// Estimated nodal DOFs of a link (layout in the module docs), with rates and accelerations when
/// the sample carried them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate<const D: usize> {
    /// `q_f = G y`: deflections (m) and slopes (rad) of every node, root first.
    pub position: [f64; D],
    /// `q̇_f = G ẏ` (m/s, rad/s), if the sample had rates.
    pub rate: Option<[f64; D]>,
    /// `q̈_f = G ÿ` (m/s², rad/s²), if the sample had accelerations.
    pub acceleration: Option<[f64; D]>,
}

impl<const D: usize> Estimate<D> {
    const ZERO: Self = Self {
        position: [0.0; D],
        rate: None,
        acceleration: None,
    };

    /// Tip deflection `δ = w_n` in m (entry `D − 2`), what the Delta kinematics needs (eq. 42).
    pub fn tip_deflection(&self) -> f64 {
        self.position[D - 2]
    }

    /// Tip deflection rate in m/s, if estimated.
    pub fn tip_deflection_rate(&self) -> Option<f64> {
        self.rate.map(|r| r[D - 2])
    }

    /// Tip deflection acceleration in m/s², if estimated.
    pub fn tip_deflection_acceleration(&self) -> Option<f64> {
        self.acceleration.map(|a| a[D - 2])
    }
}

/// The online virtual sensor for a link with `D` nodal DOFs and `K` measurements: fixed gains
/// `G` (`D × K`, row-major) and the last estimate. `no_std`, allocation-free; one
/// [`step`](Self::step) costs `D·K` multiply-adds per quantity supplied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimator<const D: usize, const K: usize> {
    gains: [[f64; K]; D],
    last: Estimate<D>,
}

impl<const D: usize, const K: usize> Estimator<D, K> {
    /// An estimator from stored gains `G[dof][measurement]` (e.g. printed by
    /// [`GainMatrix::to_estimator`](crate::estimator::GainMatrix::to_estimator) on a host). Errors if `D` is odd or < 4, `K` is 0, or a gain is
    /// not finite. The initial estimate is all zeros.
    pub fn new(gains: [[f64; K]; D]) -> Result<Self, EstimatorError> {
        if D < 4 || !D.is_multiple_of(2) || K == 0 {
            return Err(EstimatorError::BadDimension { dofs: D });
        }
        if gains.iter().flatten().any(|g| !g.is_finite()) {
            return Err(EstimatorError::NonFiniteGain);
        }
        Ok(Self {
            gains,
            last: Estimate::ZERO,
        })
    }

    /// The gains `G[dof][measurement]`.
    pub fn gains(&self) -> &[[f64; K]; D] {
        &self.gains
    }

    /// The estimate of the last successful [`step`](Self::step) (zeros before the first).
    pub fn last(&self) -> &Estimate<D> {
        &self.last
    }

    #[inline]
    fn apply(&self, y: &[f64; K]) -> [f64; D] {
        let mut q = [0.0; D];
        for (qi, row) in q.iter_mut().zip(self.gains.iter()) {
            let mut acc = 0.0;
            for (g, v) in row.iter().zip(y.iter()) {
                acc += g * v;
            }
            *qi = acc;
        }
        q
    }

    /// Maps a sample to nodal deflections/slopes, and their rates and accelerations when given
    /// (paper eq. 4: `q_f = G y`, `q̇_f = G ẏ`, `q̈_f = G ÿ`). On any non-finite entry returns
    /// [`EstimatorError::NonFiniteInput`], on an overflowing result [`EstimatorError::Overflow`];
    /// either way [`last`](Self::last) is left unchanged.
    pub fn step(&mut self, sample: &Sample<K>) -> Result<&Estimate<D>, EstimatorError> {
        let check = |y: &[f64; K]| match y.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(EstimatorError::NonFiniteInput { index }),
            None => Ok(()),
        };
        check(&sample.position)?;
        if let Some(r) = &sample.rate {
            check(r)?;
        }
        if let Some(a) = &sample.acceleration {
            check(a)?;
        }
        let new = Estimate {
            position: self.apply(&sample.position),
            rate: sample.rate.as_ref().map(|r| self.apply(r)),
            acceleration: sample.acceleration.as_ref().map(|a| self.apply(a)),
        };
        let finite = |q: &[f64; D]| q.iter().all(|v| v.is_finite());
        if !(finite(&new.position)
            && new.rate.as_ref().is_none_or(finite)
            && new.acceleration.as_ref().is_none_or(finite))
        {
            return Err(EstimatorError::Overflow);
        }
        self.last = new;
        Ok(&self.last)
    }
}

impl<const D: usize, const K: usize> Online for Estimator<D, K> {
    type Input = Sample<K>;
    type Output = Estimate<D>;
    type Error = EstimatorError;

    /// [`Estimator::step`], returning the estimate by value.
    #[inline]
    fn step(&mut self, sample: Sample<K>) -> Result<Estimate<D>, EstimatorError> {
        Estimator::step(self, &sample).copied()
    }
}

impl Online for TipSensor {
    /// `[tip slope (rad), its rate (rad/s), its acceleration (rad/s²)]`.
    type Input = [f64; 3];
    type Output = TipKinematics;
    type Error = EstimatorError;

    /// [`TipSensor::kinematics`] of `[slope, rate, acceleration]`.
    #[inline]
    fn step(&mut self, input: [f64; 3]) -> Result<TipKinematics, EstimatorError> {
        self.kinematics(input[0], input[1], input[2])
    }
}
