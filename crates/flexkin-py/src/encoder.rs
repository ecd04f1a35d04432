//! `flexkin.Encoder`, `flexkin.Differentiator` and `flexkin.ModalObserver`: the encoder model,
//! the Savitzky–Golay differentiator and the modal Kalman observer of `flexkin::encoder`, over
//! whole series.

use flexkin::encoder::{
    AccuracySpec, Differentiator as CoreDifferentiator, Encoder as CoreEncoder, EncoderChannel,
    EncoderError, ModalKalman, NoiseCriterion, NoiseGains, OscillatorMode, SavitzkyGolayRuntime,
    required_resolution as core_resolution,
};
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{F64Arg, array};
use crate::errors::{Kind, err};

/// An encoder or observer error as the package's typed exception, prefixed with `context`.
pub(crate) fn enc_err(context: &str, e: &EncoderError) -> PyErr {
    let kind = match e {
        EncoderError::NonFiniteAngle => Kind::NonFinite,
        EncoderError::DesignNotConverged { .. } => Kind::Convergence,
        _ => Kind::InvalidParameter,
    };
    err(kind, format!("{context}: {e}"))
}

/// An incremental encoder (see the stub).
#[pyclass(module = "flexkin", name = "Encoder", frozen)]
pub struct PyEncoder {
    enc: CoreEncoder,
    noise_counts: f64,
    seed: u64,
}

/// Series of shape (samples,) or (samples, links): the leading count and the number of columns.
fn series_shape(shape: &[usize], what: &str, name: &str) -> PyResult<(usize, usize)> {
    match shape {
        [n] => Ok((*n, 1)),
        [n, l] => Ok((*n, *l)),
        _ => Err(err(
            Kind::Shape,
            format!(
                "argument '{name}' of {what} must have shape (samples,) or (samples, links), got {shape:?}"
            ),
        )),
    }
}

#[pymethods]
impl PyEncoder {
    #[new]
    #[pyo3(signature = (counts_per_rev, sample_rate, noise_counts = 0.0, seed = 0))]
    fn new(
        #[pyo3(from_py_with = crate::arrays::uint64)] counts_per_rev: u64,
        #[pyo3(from_py_with = crate::arrays::float)] sample_rate: f64,
        #[pyo3(from_py_with = crate::arrays::float)] noise_counts: f64,
        #[pyo3(from_py_with = crate::arrays::uint64)] seed: u64,
    ) -> PyResult<Self> {
        let enc = CoreEncoder::new(counts_per_rev, sample_rate)
            .and_then(|e| e.with_noise(noise_counts, seed))
            .map_err(|e| enc_err("Encoder", &e))?;
        Ok(Self {
            enc,
            noise_counts,
            seed,
        })
    }

    #[getter]
    fn counts_per_rev(&self) -> u64 {
        self.enc.counts_per_rev()
    }
    #[getter]
    fn quantum(&self) -> f64 {
        self.enc.quantum()
    }
    #[getter]
    fn sample_rate(&self) -> f64 {
        self.enc.sample_rate()
    }
    #[getter]
    fn noise_counts(&self) -> f64 {
        self.noise_counts
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    fn __repr__(&self) -> String {
        format!(
            "Encoder(counts_per_rev={}, sample_rate={}, noise_counts={}, seed={})",
            self.enc.counts_per_rev(),
            self.enc.sample_rate(),
            self.noise_counts,
            self.seed
        )
    }

    /// Counts for a series of true angles (rad); see the stub.
    fn read<'py>(
        &self,
        py: Python<'py>,
        angle: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<i64>>> {
        let a = F64Arg::new(angle, "angle")?;
        let shape = a.shape().to_vec();
        let (n, links) = series_shape(&shape, "Encoder.read", "angle")?;
        a.check_finite()?;
        let data = a.data();
        let base = self.enc;
        let seed = self.seed;
        let noise = self.noise_counts;
        let counts = py
            .detach(|| -> Result<Vec<i64>, (usize, EncoderError)> {
                let mut out = vec![0i64; n * links];
                for l in 0..links {
                    // Each link column gets its own noise stream (seed + link index).
                    let mut enc = base
                        .with_noise(noise, seed.wrapping_add(l as u64))
                        .map_err(|e| (0, e))?;
                    for s in 0..n {
                        out[s * links + l] = enc
                            .read(data[s * links + l])
                            .map_err(|e| (s * links + l, e))?;
                    }
                }
                Ok(out)
            })
            .map_err(|(i, e)| {
                enc_err(
                    &format!("Encoder.read: argument 'angle' at flat index {i}"),
                    &e,
                )
            })?;
        let arr = ArrayD::from_shape_vec(IxDyn(&shape), counts)
            .map_err(|e| err(Kind::Shape, format!("internal shape error: {e}")))?;
        Ok(arr.into_pyarray(py))
    }

    /// The quantised angle (rad) for a series of true angles: `angle(read(angle))`.
    fn quantise<'py>(
        &self,
        py: Python<'py>,
        angle: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let counts = self.read(py, angle)?;
        let shape = counts.shape().to_vec();
        let c = counts.readonly();
        let q: Vec<f64> = c.as_array().iter().map(|&k| self.enc.angle(k)).collect();
        array(py, &shape, q)
    }

    /// The angle (rad) that integer counts stand for.
    fn angle<'py>(
        &self,
        py: Python<'py>,
        counts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c = int_counts(counts)?;
        let shape = c.shape().to_vec();
        let q: Vec<f64> = c.as_array().iter().map(|&k| self.enc.angle(k)).collect();
        array(py, &shape, q)
    }
}

/// An int64 counts array (other integer dtypes and floats are refused).
fn int_counts<'py>(obj: &Bound<'py, PyAny>) -> PyResult<numpy::PyReadonlyArrayDyn<'py, i64>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<i64>>() {
        return a.try_readonly().map_err(|e| {
            err(
                Kind::InvalidParameter,
                format!("argument 'counts' is being written elsewhere: {e}"),
            )
        });
    }
    let got = match obj.cast::<PyUntypedArray>() {
        Ok(a) => format!("dtype {}", a.dtype().str()?),
        Err(_) => obj
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default(),
    };
    Err(err(
        Kind::Dtype,
        format!("argument 'counts' must be an int64 numpy array (from Encoder.read), got {got}"),
    ))
}

/// A Savitzky–Golay differentiator (see the stub).
#[pyclass(module = "flexkin", name = "Differentiator", frozen)]
pub struct PyDifferentiator {
    sg: SavitzkyGolayRuntime,
}

fn build_sg(
    window: usize,
    quantum: f64,
    sample_rate: f64,
    order: usize,
    lag: Option<usize>,
) -> PyResult<PyDifferentiator> {
    let lag = lag.unwrap_or(window.saturating_sub(1) / 2);
    let sg =
        SavitzkyGolayRuntime::new(window, quantum, sample_rate, order, lag).map_err(
            |e| match e {
                EncoderError::WindowTooLong { capacity, .. } => err(
                    Kind::InvalidParameter,
                    format!("parameter 'window' must be at most {capacity} samples, got {window}"),
                ),
                e => enc_err("Differentiator", &e),
            },
        )?;
    Ok(PyDifferentiator { sg })
}

#[pymethods]
impl PyDifferentiator {
    #[new]
    #[pyo3(signature = (quantum, sample_rate, window = 9, order = 4, lag = None))]
    fn new(
        #[pyo3(from_py_with = crate::arrays::float)] quantum: f64,
        #[pyo3(from_py_with = crate::arrays::float)] sample_rate: f64,
        #[pyo3(from_py_with = crate::arrays::uint)] window: usize,
        #[pyo3(from_py_with = crate::arrays::uint)] order: usize,
        #[pyo3(from_py_with = crate::arrays::opt_uint)] lag: Option<usize>,
    ) -> PyResult<Self> {
        build_sg(window, quantum, sample_rate, order, lag)
    }

    /// Matched to an encoder's quantum and sample rate.
    #[staticmethod]
    #[pyo3(signature = (encoder, window = 9, order = 4, lag = None))]
    fn for_encoder(
        encoder: &PyEncoder,
        #[pyo3(from_py_with = crate::arrays::uint)] window: usize,
        #[pyo3(from_py_with = crate::arrays::uint)] order: usize,
        #[pyo3(from_py_with = crate::arrays::opt_uint)] lag: Option<usize>,
    ) -> PyResult<Self> {
        build_sg(
            window,
            encoder.enc.quantum(),
            encoder.enc.sample_rate(),
            order,
            lag,
        )
    }

    #[getter]
    fn window(&self) -> usize {
        self.sg.window()
    }
    #[getter]
    fn order(&self) -> usize {
        self.sg.order()
    }
    #[getter]
    fn lag(&self) -> usize {
        self.sg.lag()
    }
    #[getter]
    fn delay(&self) -> f64 {
        self.sg.delay()
    }
    #[getter]
    fn sample_rate(&self) -> f64 {
        self.sg.sample_rate()
    }
    #[getter]
    fn quantum(&self) -> f64 {
        self.sg.quantum()
    }

    fn __repr__(&self) -> String {
        format!(
            "Differentiator(quantum={}, sample_rate={}, window={}, order={}, lag={})",
            self.sg.quantum(),
            self.sg.sample_rate(),
            self.sg.window(),
            self.sg.order(),
            self.sg.lag()
        )
    }

    /// Coefficients for derivative `d` (0, 1, 2), oldest sample first, rad/s^d per rad.
    fn coefficients<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::arrays::uint)] d: usize,
    ) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let c: Vec<f64> = self
            .sg
            .coefficients(d)
            .ok_or_else(|| {
                err(
                    Kind::InvalidParameter,
                    format!("argument 'd' must be 0, 1 or 2, got {d}"),
                )
            })?
            .collect();
        array(py, &[c.len()], c)
    }

    /// Bias of derivative `d` for a unit sinusoid of circular frequency `omega` (rad/s).
    fn response_error(
        &self,
        #[pyo3(from_py_with = crate::arrays::uint)] d: usize,
        #[pyo3(from_py_with = crate::arrays::float)] omega: f64,
    ) -> PyResult<f64> {
        self.sg
            .response_error(d, omega)
            .ok_or_else(|| bad_response_args(d, omega))
    }

    /// Frequency (Hz) up to which the relative error of derivative `d` stays below `tolerance`.
    fn bandwidth(
        &self,
        #[pyo3(from_py_with = crate::arrays::uint)] d: usize,
        #[pyo3(from_py_with = crate::arrays::float)] tolerance: f64,
    ) -> PyResult<f64> {
        self.sg.bandwidth(d, tolerance).ok_or_else(|| {
            err(
                Kind::InvalidParameter,
                format!("arguments 'd' (0..=2) and 'tolerance' (finite, > 0) invalid: d = {d}, tolerance = {tolerance}"),
            )
        })
    }

    /// Angle, rate and acceleration from a series of counts; see the stub.
    /// Output noise per unit input noise (angle, rate, acceleration); see the stub.
    #[pyo3(signature = (criterion = "rms".to_string()))]
    fn noise_gains<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::arrays::string)] criterion: String,
    ) -> PyResult<Bound<'py, PyDict>> {
        gains_dict(py, self.sg.noise_gains(parse_criterion(&criterion)?))
    }

    fn differentiate<'py>(
        &self,
        py: Python<'py>,
        counts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        run_series(py, "Differentiator.differentiate", counts, self.sg)
    }
}

/// The error of a `response_error` call with an output index or frequency out of range.
fn bad_response_args(d: usize, omega: f64) -> PyErr {
    err(
        Kind::InvalidParameter,
        format!(
            "arguments 'd' (0..=2) and 'omega' (finite, >= 0, small enough that the error is finite) invalid: d = {d}, omega = {omega}"
        ),
    )
}

/// Runs a fresh [`EncoderChannel`] over `filter` per link on int64 counts shaped (samples,) or
/// (samples, links) and packs its samples as the `Derivatives` dict of the stub: `angle`,
/// `rate`, `acc` (samples − warm-up, ...), `index` (each output's time stamp, the channel's
/// `stamp`), `delay`.
fn run_series<'py, D>(
    py: Python<'py>,
    what: &str,
    counts: &Bound<'py, PyAny>,
    filter: D,
) -> PyResult<Bound<'py, PyDict>>
where
    D: CoreDifferentiator + Copy + Send + Sync,
{
    let base = EncoderChannel::new(filter).map_err(|e| enc_err(what, &e))?;
    let c = int_counts(counts)?;
    let shape = c.shape().to_vec();
    let (n, links) = series_shape(&shape, what, "counts")?;
    let data: Vec<i64> = c.as_array().iter().copied().collect();
    let first = base.warm_up();
    let m = n.saturating_sub(first);
    let (angle, rate, acc, index) = py
        .detach(|| -> Result<_, EncoderError> {
            let mut angle = vec![0.0; m * links];
            let mut rate = vec![0.0; m * links];
            let mut acc = vec![0.0; m * links];
            let mut index = vec![0i64; m];
            for l in 0..links {
                let mut ch = base;
                for s in 0..n {
                    if let Some(x) = ch.push(data[s * links + l])? {
                        let o = (x.index - first) * links + l;
                        angle[o] = x.derivatives.angle;
                        rate[o] = x.derivatives.rate;
                        acc[o] = x.derivatives.acceleration;
                        index[x.index - first] = x.stamp as i64;
                    }
                }
            }
            Ok((angle, rate, acc, index))
        })
        .map_err(|e| enc_err(what, &e))?;
    let mut out_shape = shape.clone();
    out_shape[0] = m;
    let out = PyDict::new(py);
    out.set_item("angle", array(py, &out_shape, angle)?)?;
    out.set_item("rate", array(py, &out_shape, rate)?)?;
    out.set_item("acc", array(py, &out_shape, acc)?)?;
    out.set_item(
        "index",
        ArrayD::from_shape_vec(IxDyn(&[m]), index)
            .map_err(|e| err(Kind::Shape, format!("internal shape error: {e}")))?
            .into_pyarray(py),
    )?;
    out.set_item("delay", base.delay())?;
    Ok(out)
}

/// A modal Kalman observer of one to three modes (the state size is a type parameter in the core).
#[derive(Clone, Copy)]
enum KfAny {
    M1(ModalKalman<2>),
    M2(ModalKalman<4>),
    M3(ModalKalman<6>),
}

macro_rules! kf_each {
    ($self:expr, $k:ident => $e:expr) => {
        match $self {
            KfAny::M1($k) => $e,
            KfAny::M2($k) => $e,
            KfAny::M3($k) => $e,
        }
    };
}

impl KfAny {
    fn new(
        modes: &[OscillatorMode],
        quantum: f64,
        rate: f64,
        noise: f64,
    ) -> Result<Option<Self>, EncoderError> {
        Ok(match modes.len() {
            1 => Some(KfAny::M1(ModalKalman::new(modes, quantum, rate, noise)?)),
            2 => Some(KfAny::M2(ModalKalman::new(modes, quantum, rate, noise)?)),
            3 => Some(KfAny::M3(ModalKalman::new(modes, quantum, rate, noise)?)),
            _ => None,
        })
    }
}

/// A float or one float per mode.
fn per_mode(obj: &Bound<'_, PyAny>, name: &str, n: usize) -> PyResult<Vec<f64>> {
    if let Ok(v) = obj.extract::<f64>() {
        return Ok(vec![v; n]);
    }
    let v: Vec<f64> = obj.extract().map_err(|_| {
        err(
            Kind::Dtype,
            format!("argument '{name}' must be a float or a sequence of {n} floats"),
        )
    })?;
    if v.len() != n {
        return Err(err(
            Kind::Shape,
            format!(
                "argument '{name}' must have one value per mode ({n}), got {}",
                v.len()
            ),
        ));
    }
    Ok(v)
}

/// The modal Kalman observer (see the stub).
#[pyclass(module = "flexkin", name = "ModalObserver", frozen)]
pub struct ModalObserver {
    kf: KfAny,
    frequencies_hz: Vec<f64>,
    sample_rate: f64,
    quantum: f64,
}

fn build_observer(
    frequencies_hz: Vec<f64>,
    quantum: f64,
    sample_rate: f64,
    damping: &Bound<'_, PyAny>,
    accel_noise: &Bound<'_, PyAny>,
    noise_counts: f64,
) -> PyResult<ModalObserver> {
    let n = frequencies_hz.len();
    if !(1..=3).contains(&n) {
        return Err(err(
            Kind::InvalidParameter,
            format!("argument 'frequencies_hz' must hold 1 to 3 mode frequencies, got {n}"),
        ));
    }
    let zeta = per_mode(damping, "damping", n)?;
    let sa = per_mode(accel_noise, "accel_noise", n)?;
    let modes: Vec<OscillatorMode> = (0..n)
        .map(|k| OscillatorMode {
            omega: std::f64::consts::TAU * frequencies_hz[k],
            zeta: zeta[k],
            accel_noise: sa[k],
        })
        .collect();
    let kf = KfAny::new(&modes, quantum, sample_rate, noise_counts)
        .map_err(|e| enc_err("ModalObserver", &e))?
        .ok_or_else(|| {
            err(
                Kind::InvalidParameter,
                "ModalObserver: 1 to 3 modes".to_string(),
            )
        })?;
    Ok(ModalObserver {
        kf,
        frequencies_hz,
        sample_rate,
        quantum,
    })
}

#[pymethods]
impl ModalObserver {
    #[new]
    #[pyo3(signature = (frequencies_hz, quantum, sample_rate, *, accel_noise, damping = None, noise_counts = 0.0))]
    fn new(
        py: Python<'_>,
        #[pyo3(from_py_with = crate::arrays::float_vec)] frequencies_hz: Vec<f64>,
        #[pyo3(from_py_with = crate::arrays::float)] quantum: f64,
        #[pyo3(from_py_with = crate::arrays::float)] sample_rate: f64,
        accel_noise: &Bound<'_, PyAny>,
        damping: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::arrays::float)] noise_counts: f64,
    ) -> PyResult<Self> {
        let zero = 0.0f64.into_pyobject(py)?.into_any();
        build_observer(
            frequencies_hz,
            quantum,
            sample_rate,
            damping.unwrap_or(&zero),
            accel_noise,
            noise_counts,
        )
    }

    /// Matched to an encoder's quantum, sample rate and noise.
    #[staticmethod]
    #[pyo3(signature = (encoder, frequencies_hz, *, accel_noise, damping = None))]
    fn for_encoder(
        py: Python<'_>,
        encoder: &PyEncoder,
        #[pyo3(from_py_with = crate::arrays::float_vec)] frequencies_hz: Vec<f64>,
        accel_noise: &Bound<'_, PyAny>,
        damping: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let zero = 0.0f64.into_pyobject(py)?.into_any();
        build_observer(
            frequencies_hz,
            encoder.enc.quantum(),
            encoder.enc.sample_rate(),
            damping.unwrap_or(&zero),
            accel_noise,
            encoder.noise_counts,
        )
    }

    #[getter]
    fn frequencies_hz(&self) -> Vec<f64> {
        self.frequencies_hz.clone()
    }
    #[getter]
    fn n_modes(&self) -> usize {
        self.frequencies_hz.len()
    }
    #[getter]
    fn sample_rate(&self) -> f64 {
        self.sample_rate
    }
    #[getter]
    fn quantum(&self) -> f64 {
        self.quantum
    }
    #[getter]
    fn delay(&self) -> f64 {
        0.0
    }

    fn __repr__(&self) -> String {
        format!(
            "ModalObserver(frequencies_hz={:?}, quantum={}, sample_rate={})",
            self.frequencies_hz, self.quantum, self.sample_rate
        )
    }

    /// Steady-state gain per rad of innovation, state order [η0, η̇0, η1, η̇1, …].
    fn gain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
        let g: Vec<f64> = kf_each!(&self.kf, k => k.gain().to_vec());
        array(py, &[g.len()], g)
    }

    /// Samples until the state impulse response decays to `tolerance` of its peak.
    fn settling_samples(
        &self,
        #[pyo3(from_py_with = crate::arrays::float)] tolerance: f64,
    ) -> PyResult<usize> {
        kf_each!(&self.kf, k => k.settling_samples(tolerance)).ok_or_else(|| {
            err(
                Kind::InvalidParameter,
                format!("argument 'tolerance' must be in (0, 1) with decay within 1e6 samples, got {tolerance}"),
            )
        })
    }

    /// Bias of output `d` for a unit sinusoid of circular frequency `omega` (rad/s).
    fn response_error(
        &self,
        #[pyo3(from_py_with = crate::arrays::uint)] d: usize,
        #[pyo3(from_py_with = crate::arrays::float)] omega: f64,
    ) -> PyResult<f64> {
        kf_each!(&self.kf, k => k.response_error(d, omega))
            .ok_or_else(|| bad_response_args(d, omega))
    }

    /// Output noise per unit input noise of the total angle, rate, acceleration; see the stub.
    #[pyo3(signature = (criterion = "rms".to_string()))]
    fn noise_gains<'py>(
        &self,
        py: Python<'py>,
        #[pyo3(from_py_with = crate::arrays::string)] criterion: String,
    ) -> PyResult<Bound<'py, PyDict>> {
        let c = parse_criterion(&criterion)?;
        gains_dict(py, kf_each!(&self.kf, k => k.noise_gains(c)))
    }

    /// Angle, rate and acceleration at every sample from a series of counts; see the stub.
    fn differentiate<'py>(
        &self,
        py: Python<'py>,
        counts: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let what = "ModalObserver.differentiate";
        kf_each!(self.kf, k => run_series(py, what, counts, k))
    }
}

fn parse_criterion(criterion: &str) -> PyResult<NoiseCriterion> {
    criterion.parse().map_err(|e: flexkin::UnknownName| {
        err(
            Kind::InvalidParameter,
            format!("argument 'criterion': {e}, got {criterion:?}"),
        )
    })
}

fn gains_dict(py: Python<'_>, g: NoiseGains) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("position", g.position)?;
    d.set_item("rate", g.rate)?;
    d.set_item("acceleration", g.acceleration)?;
    Ok(d)
}

/// Encoder resolution for a tip-deflection / rate / acceleration accuracy (see the stub).
#[pyfunction]
#[pyo3(signature = (gain, differentiator, *, deflection = None, rate = None, acceleration = None, criterion = "rms".to_string()))]
pub fn required_resolution<'py>(
    py: Python<'py>,
    #[pyo3(from_py_with = crate::arrays::float)] gain: f64,
    differentiator: &Bound<'py, PyAny>,
    #[pyo3(from_py_with = crate::arrays::opt_float)] deflection: Option<f64>,
    #[pyo3(from_py_with = crate::arrays::opt_float)] rate: Option<f64>,
    #[pyo3(from_py_with = crate::arrays::opt_float)] acceleration: Option<f64>,
    #[pyo3(from_py_with = crate::arrays::string)] criterion: String,
) -> PyResult<Bound<'py, PyDict>> {
    let c = parse_criterion(&criterion)?;
    let noise = if let Ok(d) = differentiator.cast::<PyDifferentiator>() {
        d.get().sg.noise_gains(c)
    } else if let Ok(o) = differentiator.cast::<ModalObserver>() {
        kf_each!(&o.get().kf, k => k.noise_gains(c))
    } else {
        let got = differentiator
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        return Err(err(
            Kind::InvalidParameter,
            format!(
                "argument 'differentiator' must be a Differentiator or a ModalObserver, got {got}"
            ),
        ));
    };
    for (name, v) in [
        ("deflection", deflection),
        ("rate", rate),
        ("acceleration", acceleration),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v > 0.0)
        {
            return Err(err(
                Kind::InvalidParameter,
                format!("argument '{name}' must be a positive finite accuracy, got {v}"),
            ));
        }
    }
    if !(gain.is_finite() && gain != 0.0) {
        return Err(err(
            Kind::InvalidParameter,
            format!(
                "argument 'gain' must be a finite non-zero tip-deflection gain (m/rad), got {gain}"
            ),
        ));
    }
    let spec = AccuracySpec {
        deflection,
        rate,
        acceleration,
    };
    let r = core_resolution(&spec, gain, &noise, c).map_err(|e| match e {
        EncoderError::EmptySpec => err(
            Kind::InvalidParameter,
            "required_resolution: give at least one of 'deflection', 'rate', 'acceleration'"
                .to_string(),
        ),
        e => enc_err("required_resolution", &e),
    })?;
    let d = PyDict::new(py);
    d.set_item("min_counts_per_rev", r.min_counts_per_rev)?;
    d.set_item("bits", r.bits)?;
    d.set_item("counts_per_rev", r.counts_per_rev)?;
    d.set_item("max_quantum", r.max_quantum)?;
    d.set_item("limited_by", r.limited_by.name())?;
    Ok(d)
}
