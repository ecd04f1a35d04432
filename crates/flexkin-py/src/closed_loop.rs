//! `flexkin.LoopSensor`: the closed-loop virtual sensor of `flexkin::closed_loop` (loop closure
//! with pinned-pinned link modes, solved from the joint angles a real robot measures), for one
//! control cycle or a whole run.
//!
//! The core sensor is generic over the number of modes `K`; the class dispatches to `K` = 1 or
//! 2 at construction. A run is a loop of the very same per-cycle call (warm start carried from
//! sample to sample) with the GIL released, so it equals per-cycle calls bit for bit.

use std::borrow::Cow;

use flexkin::closed_loop::{
    Arrangement, JointReadings, LinkShape, LoopError, LoopEstimate, LoopOptions,
    LoopSensor as CoreSensor, SampleStatus,
};
use flexkin::delta::DeltaGeometry;
use numpy::IntoPyArray;
use numpy::ndarray::Array1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays::{
    F64Arg, batch_array, check_finite_rows, check_finite_slice, check_param, row3,
};
use crate::delta::Delta;
use crate::errors::{Kind, delta_kind, err};
use crate::link::LinkModel;

/// The class of a core closed-loop error.
fn loop_kind(e: &LoopError) -> Kind {
    match e {
        LoopError::InvalidParameter { .. } | LoopError::Underdetermined { .. } => {
            Kind::InvalidParameter
        }
        LoopError::NonFinite { .. } => Kind::NonFinite,
        LoopError::NotConverged { .. }
        | LoopError::Inconsistent { .. }
        | LoopError::BranchJump { .. }
        | LoopError::OutOfRange { .. } => Kind::Convergence,
        LoopError::Singular => Kind::Singular,
        LoopError::Kinematics(d) => delta_kind(d),
        _ => Kind::Convergence,
    }
}

/// A core closed-loop error as a Python exception, `context` first.
fn loop_err(context: &str, e: &LoopError) -> PyErr {
    err(loop_kind(e), format!("{context}: {e}"))
}

/// The readings of [`JointReadings`], in the order of the arrays below and of `estimate`'s
/// positional arguments.
const READINGS: [&str; 5] = [
    "motor",
    "platform",
    "elbow",
    "tip_slope",
    "platform_rotation",
];
/// Argument names of the rates and accelerations, for messages.
const RATE_NAMES: [&str; 5] = [
    "rates['motor']",
    "rates['platform']",
    "rates['elbow']",
    "rates['tip_slope']",
    "rates['platform_rotation']",
];
const ACC_NAMES: [&str; 5] = [
    "accelerations['motor']",
    "accelerations['platform']",
    "accelerations['elbow']",
    "accelerations['tip_slope']",
    "accelerations['platform_rotation']",
];

/// What each reading is, for the message when one the arrangement needs is missing.
const READING_DOCS: [&str; 5] = [
    "motor angles q_a, rad",
    "platform-joint angles phi about each arm's y, rad",
    "elbow angles q_na, rad",
    "root-tangent-relative tip slopes theta, rad",
    "the platform IMU's rotation vector rho (x, y, z), rad, world frame",
];

fn parse_arrangement(name: &str) -> PyResult<Arrangement> {
    name.parse().map_err(|e| {
        err(
            Kind::InvalidParameter,
            format!("parameter 'arrangement': {e}, got {name:?}"),
        )
    })
}

/// Indices into [`READINGS`] of the readings the arrangement uses.
fn needed(a: Arrangement) -> &'static [usize] {
    match a {
        Arrangement::PlatformJoint => &[0, 1],
        Arrangement::Elbow => &[0, 2],
        Arrangement::PlatformAndElbow => &[0, 1, 2],
        Arrangement::RootTangentSlope => &[0, 3],
        Arrangement::PlatformJointAndImu => &[0, 1, 4],
        Arrangement::Imu => &[0, 4],
    }
}

/// The core sensor for the number of modes chosen.
#[derive(Clone, Copy)]
enum Inner {
    One(CoreSensor<1>),
    Two(CoreSensor<2>),
}

/// The closed-loop virtual sensor (see the stub for the full documentation).
///
/// The warm-started core sensor sits behind a mutex, so that one sensor used from several threads
/// serialises their calls (each waits for the lock with the GIL released) instead of failing
/// with pyo3's "Already borrowed".
#[pyclass(module = "flexkin", name = "LoopSensor", frozen)]
pub struct PyLoopSensor {
    inner: std::sync::Mutex<Inner>,
    /// Of `inner`, fixed at construction (read without the lock).
    k: usize,
    arrangement: Arrangement,
    unknowns: usize,
    geometry: DeltaGeometry,
    options: LoopOptions,
}

/// Array arguments per level (0 readings, 1 rates, 2 accelerations) and reading (as
/// [`READINGS`]); `None` when not given (zeros).
type Args<'py> = [[Option<F64Arg<'py>>; 5]; 3];

/// Their C-order data, `3` values per sample.
type Data<'a> = [[Option<Cow<'a, [f64]>>; 5]; 3];

/// One sample's readings of one level; absent readings are zeros.
fn joint(data: &[Option<Cow<'_, [f64]>>; 5], i: usize) -> JointReadings {
    let get = |f: usize| data[f].as_ref().map_or([0.0; 3], |d| row3(d, i));
    JointReadings {
        motor: get(0),
        platform: get(1),
        elbow: get(2),
        tip_slope: get(3),
        platform_rotation: get(4),
    }
}

/// Fills `out` from a `rates` / `accelerations` dict.
fn mapping<'py>(
    obj: Option<&Bound<'py, PyAny>>,
    arg: &str,
    names: &'static [&'static str; 5],
    out: &mut [Option<F64Arg<'py>>; 5],
) -> PyResult<()> {
    let Some(obj) = obj else { return Ok(()) };
    let d = obj.cast::<PyDict>().map_err(|_| {
        err(
            Kind::InvalidParameter,
            format!(
                "argument '{arg}' must be a dict mapping reading names ('motor', 'platform', \
                 'elbow', 'tip_slope', 'platform_rotation') to arrays, got {}",
                obj.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_else(|_| "?".into())
            ),
        )
    })?;
    for (k, v) in d.iter() {
        let key: String = k.extract().map_err(|_| {
            err(
                Kind::InvalidParameter,
                format!("argument '{arg}' must have string keys"),
            )
        })?;
        let f = READINGS.iter().position(|r| *r == key).ok_or_else(|| {
            err(
                Kind::InvalidParameter,
                format!(
                    "argument '{arg}' has an unknown key {key:?} (expected 'motor', 'platform', \
                     'elbow', 'tip_slope' or 'platform_rotation')"
                ),
            )
        })?;
        if !v.is_none() {
            out[f] = Some(F64Arg::new(&v, names[f])?);
        }
    }
    Ok(())
}

/// Output buffers, C order, one estimate after another.
struct Outputs {
    k: usize,
    deflection: Vec<f64>,
    deflection_rate: Vec<f64>,
    deflection_acc: Vec<f64>,
    tip_slope: Vec<f64>,
    amplitudes: Vec<f64>,
    amplitude_rates: Vec<f64>,
    amplitude_accs: Vec<f64>,
    tcp: Vec<f64>,
    tcp_rate: Vec<f64>,
    tcp_acc: Vec<f64>,
    platform_rotation: Vec<f64>,
    joints: Vec<f64>,
    iterations: Vec<i64>,
    residual: Vec<f64>,
    status: Vec<i8>,
    condition: Vec<f64>,
    innovation: Vec<f64>,
    refreshes: Vec<i64>,
    /// `(sample, message)` of every held sample.
    held: Vec<(usize, String)>,
}

impl Outputs {
    fn new(n: usize, k: usize) -> Self {
        let v3 = || Vec::with_capacity(3 * n);
        Self {
            k,
            deflection: v3(),
            deflection_rate: v3(),
            deflection_acc: v3(),
            tip_slope: v3(),
            amplitudes: Vec::with_capacity(3 * k * n),
            amplitude_rates: Vec::with_capacity(3 * k * n),
            amplitude_accs: Vec::with_capacity(3 * k * n),
            tcp: v3(),
            tcp_rate: v3(),
            tcp_acc: v3(),
            platform_rotation: v3(),
            joints: Vec::with_capacity(12 * n),
            iterations: Vec::with_capacity(n),
            residual: Vec::with_capacity(n),
            status: Vec::with_capacity(n),
            condition: Vec::with_capacity(n),
            innovation: Vec::with_capacity(n),
            refreshes: Vec::with_capacity(n),
            held: Vec::new(),
        }
    }

    fn push<const K: usize>(&mut self, e: &LoopEstimate<K>, status: &SampleStatus) {
        self.status.push(status.code() as i8);
        self.condition.push(e.quality.condition);
        self.innovation.push(e.quality.innovation.unwrap_or(0.0));
        self.refreshes
            .push(i64::try_from(e.quality.refreshes).unwrap_or(i64::MAX));
        self.deflection.extend_from_slice(&e.deflection);
        self.deflection_rate.extend_from_slice(&e.deflection_rate);
        self.deflection_acc.extend_from_slice(&e.deflection_acc);
        self.tip_slope.extend_from_slice(&e.tip_slope);
        for i in 0..3 {
            self.amplitudes.extend_from_slice(&e.amplitudes[i]);
            self.amplitude_rates
                .extend_from_slice(&e.amplitude_rates[i]);
            self.amplitude_accs.extend_from_slice(&e.amplitude_accs[i]);
        }
        self.tcp.extend_from_slice(e.tcp.as_slice());
        self.tcp_rate.extend_from_slice(e.tcp_rate.as_slice());
        self.tcp_acc.extend_from_slice(e.tcp_acc.as_slice());
        self.platform_rotation
            .extend_from_slice(e.platform_rotation.as_slice());
        for j in &e.joints {
            self.joints.extend_from_slice(j);
        }
        self.iterations
            .push(i64::try_from(e.iterations).unwrap_or(i64::MAX));
        self.residual.push(e.residual);
    }

    /// The result dict; `n` is `None` for one cycle (no leading dimension, `iterations` an int
    /// and `residual` a float).
    fn into_dict(self, py: Python<'_>, n: Option<usize>) -> PyResult<Bound<'_, PyDict>> {
        let d = PyDict::new(py);
        let k = self.k;
        for (key, inner, data) in [
            ("deflection", vec![3], self.deflection),
            ("deflection_rate", vec![3], self.deflection_rate),
            ("deflection_acc", vec![3], self.deflection_acc),
            ("tip_slope", vec![3], self.tip_slope),
            ("amplitudes", vec![3, k], self.amplitudes),
            ("amplitude_rates", vec![3, k], self.amplitude_rates),
            ("amplitude_accs", vec![3, k], self.amplitude_accs),
            ("tcp", vec![3], self.tcp),
            ("tcp_rate", vec![3], self.tcp_rate),
            ("tcp_acc", vec![3], self.tcp_acc),
            ("platform_rotation", vec![3], self.platform_rotation),
            ("joints", vec![3, 4], self.joints),
        ] {
            d.set_item(key, batch_array(py, n, &inner, data)?)?;
        }
        match n {
            None => {
                d.set_item("iterations", self.iterations[0])?;
                d.set_item("residual", self.residual[0])?;
                d.set_item("status", self.status[0])?;
                d.set_item("condition", self.condition[0])?;
                d.set_item("innovation", self.innovation[0])?;
                d.set_item("refreshes", self.refreshes[0])?;
            }
            Some(_) => {
                d.set_item(
                    "iterations",
                    Array1::from_vec(self.iterations).into_pyarray(py),
                )?;
                d.set_item("residual", batch_array(py, n, &[], self.residual)?)?;
                d.set_item("status", Array1::from_vec(self.status).into_pyarray(py))?;
                d.set_item("condition", batch_array(py, n, &[], self.condition)?)?;
                d.set_item("innovation", batch_array(py, n, &[], self.innovation)?)?;
                d.set_item(
                    "refreshes",
                    Array1::from_vec(self.refreshes).into_pyarray(py),
                )?;
                d.set_item("held", self.held)?;
            }
        }
        Ok(d)
    }
}

/// Runs `count` cycles of `s` in order, appending to `out`. Without `hold` it stops at the
/// first failure (its sample index and error), the sensor keeping the state of the last
/// successful cycle; with `hold` a failed cycle appends the last good estimate with status
/// "held" and its message, and only a failure before any good cycle stops the run.
fn run<const K: usize>(
    s: &mut CoreSensor<K>,
    data: &Data<'_>,
    count: usize,
    hold: bool,
    out: &mut Outputs,
) -> Result<(), (usize, LoopError)> {
    for i in 0..count {
        let (x, v, a) = (joint(&data[0], i), joint(&data[1], i), joint(&data[2], i));
        if hold {
            let (e, st) = s.estimate_or_hold(&x, &v, &a).map_err(|e| (i, e))?;
            if let SampleStatus::Held(err) = &st {
                out.held.push((i, err.to_string()));
            }
            out.push(&e, &st);
        } else {
            let e = s.estimate(&x, &v, &a).map_err(|e| (i, e))?;
            out.push(&e, &s.status(&e));
        }
    }
    Ok(())
}

fn parse_on_failure(v: &str) -> PyResult<bool> {
    match v {
        "raise" => Ok(false),
        "hold" => Ok(true),
        _ => Err(err(
            Kind::InvalidParameter,
            format!("parameter 'on_failure' must be 'raise' or 'hold', got {v:?}"),
        )),
    }
}

impl PyLoopSensor {
    /// The core sensor, waiting with the GIL released while another thread uses it (a thread
    /// blocked on the mutex while holding the GIL would deadlock with one that needs the GIL back
    /// to finish its call).
    fn lock(&self, py: Python<'_>) -> std::sync::MutexGuard<'_, Inner> {
        loop {
            match self.inner.try_lock() {
                Ok(g) => return g,
                Err(std::sync::TryLockError::Poisoned(p)) => return p.into_inner(),
                Err(std::sync::TryLockError::WouldBlock) => {
                    py.detach(|| std::thread::sleep(std::time::Duration::from_micros(50)))
                }
            }
        }
    }

    fn arrangement_enum(&self) -> Arrangement {
        self.arrangement
    }

    fn k(&self) -> usize {
        self.k
    }

    /// Validates every argument: dtype, presence of the readings the arrangement needs, shape
    /// (`(3,)` for one cycle, `(n, 3)` with one common `n` for a run) and finiteness. Returns the
    /// arguments and `n` (`None` for one cycle).
    #[allow(clippy::too_many_arguments)]
    fn gather<'py>(
        &self,
        method: &str,
        series: bool,
        hold: bool,
        motor: &Bound<'py, PyAny>,
        platform: Option<&Bound<'py, PyAny>>,
        elbow: Option<&Bound<'py, PyAny>>,
        tip_slope: Option<&Bound<'py, PyAny>>,
        platform_rotation: Option<&Bound<'py, PyAny>>,
        rates: Option<&Bound<'py, PyAny>>,
        accelerations: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<(Args<'py>, Option<usize>)> {
        let mut args: Args<'py> = Default::default();
        let motor = F64Arg::new(motor, READINGS[0])?;
        let n = match (series, motor.shape()) {
            (false, _) => None,
            (true, [n, 3]) => Some(*n),
            (true, _) => return Err(motor.shape_err("(n, 3)")),
        };
        args[0][0] = Some(motor);
        for (f, obj) in [
            (1, platform),
            (2, elbow),
            (3, tip_slope),
            (4, platform_rotation),
        ] {
            if let Some(o) = obj {
                args[0][f] = Some(F64Arg::new(o, READINGS[f])?);
            }
        }
        mapping(rates, "rates", &RATE_NAMES, &mut args[1])?;
        mapping(accelerations, "accelerations", &ACC_NAMES, &mut args[2])?;
        let arrangement = self.arrangement_enum();
        for &f in needed(arrangement) {
            if args[0][f].is_none() {
                return Err(err(
                    Kind::InvalidParameter,
                    format!(
                        "LoopSensor.{method}: arrangement '{}' needs the reading '{}' ({}), \
                         which was not given",
                        arrangement.name(),
                        READINGS[f],
                        READING_DOCS[f]
                    ),
                ));
            }
        }
        for a in args.iter().flatten().flatten() {
            match n {
                None => {
                    if a.shape() != [3] {
                        let hint = if a.shape().len() == 2 {
                            " (one cycle; use estimate_run for a series)"
                        } else {
                            ""
                        };
                        return Err(a.shape_err(&format!("(3,){hint}")));
                    }
                    check_finite_slice(&a.data(), a.name)?;
                }
                Some(n) => {
                    if a.shape() != [n, 3] {
                        return Err(a.shape_err(&format!("(n, 3) = ({n}, 3), n from 'motor'")));
                    }
                    // With on_failure="hold" a non-finite reading (a dropped sample) is the core's
                    // typed error for that sample, held and marked, not a refusal of the run.
                    if !hold {
                        check_finite_rows(&a.data(), a.name, 3, "sample", "link")?;
                    }
                }
            }
        }
        Ok((args, n))
    }
}

#[pymethods]
impl PyLoopSensor {
    /// A sensor for an arrangement and number of modes; see the stub.
    #[new]
    #[pyo3(signature = (arrangement, modes = 1, delta = None, *, link = None, max_iterations = None, position_tolerance = None, angle_tolerance = None, condition_limit = None, innovation_tolerance = None, jump_tolerance = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        #[pyo3(from_py_with = crate::arrays::string)] arrangement: String,
        #[pyo3(from_py_with = crate::arrays::int64)] modes: i64,
        delta: Option<PyRef<'_, Delta>>,
        link: Option<PyRef<'_, LinkModel>>,
        #[pyo3(from_py_with = crate::arrays::opt_int64)] max_iterations: Option<i64>,
        #[pyo3(from_py_with = crate::arrays::opt_float)] position_tolerance: Option<f64>,
        #[pyo3(from_py_with = crate::arrays::opt_float)] angle_tolerance: Option<f64>,
        #[pyo3(from_py_with = crate::arrays::opt_float)] condition_limit: Option<f64>,
        #[pyo3(from_py_with = crate::arrays::opt_float)] innovation_tolerance: Option<f64>,
        #[pyo3(from_py_with = crate::arrays::opt_float)] jump_tolerance: Option<f64>,
    ) -> PyResult<Self> {
        let arr = parse_arrangement(&arrangement)?;
        let geometry = delta.map_or_else(DeltaGeometry::paper, |d| d.geometry());
        // The arrangement's defaults (D and E flag at a lower condition).
        let mut options = LoopOptions::for_arrangement(arr);
        if let Some(m) = max_iterations {
            options.max_iterations =
                usize::try_from(m).ok().filter(|&m| m >= 1).ok_or_else(|| {
                    err(
                        Kind::InvalidParameter,
                        format!("parameter 'max_iterations' must be >= 1, got {m}"),
                    )
                })?;
        }
        if let Some(t) = position_tolerance {
            options.position_tolerance = check_param("position_tolerance", t, true)?;
        }
        if let Some(t) = angle_tolerance {
            options.angle_tolerance = check_param("angle_tolerance", t, true)?;
        }
        if let Some(t) = condition_limit {
            options.condition_limit = check_param("condition_limit", t, true)?;
        }
        // Infinity turns these checks off; the core refuses anything not > 0.
        if let Some(t) = innovation_tolerance {
            options.innovation_tolerance = t;
        }
        if let Some(t) = jump_tolerance {
            options.jump_tolerance = t;
        }
        let context = format!(
            "LoopSensor: arrangement '{}' with modes={modes}",
            arr.name()
        );
        let e = |e: LoopError| loop_err(&context, &e);
        let l = geometry.lower_arm();
        if !(modes == 1 || modes == 2) {
            return Err(err(
                Kind::InvalidParameter,
                format!("parameter 'modes' must be 1 or 2, got {modes}"),
            ));
        }
        // The FEM model's modes when a link is given: up to two rigid modes (ω = 0, skipped by
        // `from_modal`) come first for free or pinned-free links, so ask for two more.
        let modal = match &link {
            Some(lm) => {
                let free = lm.link.free_dofs().len();
                Some(lm.modes(py, (modes as usize + 2).min(free), "LoopSensor(link=...)")?)
            }
            None => None,
        };
        fn shape<const K: usize>(
            l: f64,
            link: Option<&LinkModel>,
            modal: Option<&flexkin::modal::ModalModel>,
        ) -> Result<LinkShape<K>, LoopError> {
            match (link, modal) {
                (Some(lm), Some(m)) => LinkShape::<K>::from_modal(&lm.link, m),
                _ => LinkShape::<K>::pinned_pinned(l),
            }
        }
        let lm = link.as_deref();
        let inner = if modes == 1 {
            Inner::One(
                CoreSensor::new(geometry, shape::<1>(l, lm, modal.as_ref()).map_err(e)?, arr)
                    .and_then(|s| s.with_options(options))
                    .map_err(e)?,
            )
        } else {
            Inner::Two(
                CoreSensor::new(geometry, shape::<2>(l, lm, modal.as_ref()).map_err(e)?, arr)
                    .and_then(|s| s.with_options(options))
                    .map_err(e)?,
            )
        };
        let (k, arrangement, unknowns) = match &inner {
            Inner::One(s) => (1, s.arrangement(), s.unknowns()),
            Inner::Two(s) => (2, s.arrangement(), s.unknowns()),
        };
        Ok(Self {
            inner: std::sync::Mutex::new(inner),
            k,
            arrangement,
            unknowns,
            geometry,
            options,
        })
    }

    /// Canonical arrangement name.
    #[getter]
    fn arrangement(&self) -> &'static str {
        self.arrangement_enum().name()
    }

    /// Modes per link.
    #[getter]
    fn modes(&self) -> usize {
        self.k()
    }

    /// Unknowns of the loop-closure system (18 equations).
    #[getter]
    fn unknowns(&self) -> usize {
        self.unknowns
    }

    /// The robot geometry, as a `Delta`.
    #[getter]
    fn delta(&self) -> Delta {
        Delta::from_geometry(self.geometry)
    }

    #[getter]
    fn max_iterations(&self) -> usize {
        self.options.max_iterations
    }

    #[getter]
    fn position_tolerance(&self) -> f64 {
        self.options.position_tolerance
    }

    #[getter]
    fn angle_tolerance(&self) -> f64 {
        self.options.angle_tolerance
    }

    #[getter]
    fn condition_limit(&self) -> f64 {
        self.options.condition_limit
    }

    #[getter]
    fn innovation_tolerance(&self) -> f64 {
        self.options.innovation_tolerance
    }

    #[getter]
    fn jump_tolerance(&self) -> f64 {
        self.options.jump_tolerance
    }

    fn __repr__(&self) -> String {
        format!(
            "LoopSensor(arrangement={:?}, modes={}, unknowns={}, lower_arm={})",
            self.arrangement(),
            self.k(),
            self.unknowns(),
            self.geometry.lower_arm()
        )
    }

    /// Forgets the warm start.
    fn reset(&self, py: Python<'_>) {
        match &mut *self.lock(py) {
            Inner::One(s) => s.reset(),
            Inner::Two(s) => s.reset(),
        }
    }

    /// One control cycle; see the stub.
    #[pyo3(signature = (motor, platform = None, elbow = None, tip_slope = None, *, platform_rotation = None, rates = None, accelerations = None))]
    #[allow(clippy::too_many_arguments)]
    fn estimate<'py>(
        &self,
        py: Python<'py>,
        motor: &Bound<'py, PyAny>,
        platform: Option<&Bound<'py, PyAny>>,
        elbow: Option<&Bound<'py, PyAny>>,
        tip_slope: Option<&Bound<'py, PyAny>>,
        platform_rotation: Option<&Bound<'py, PyAny>>,
        rates: Option<&Bound<'py, PyAny>>,
        accelerations: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (args, _) = self.gather(
            "estimate",
            false,
            false,
            motor,
            platform,
            elbow,
            tip_slope,
            platform_rotation,
            rates,
            accelerations,
        )?;
        let data: Data<'_> =
            std::array::from_fn(|l| std::array::from_fn(|f| args[l][f].as_ref().map(|a| a.data())));
        let mut out = Outputs::new(1, self.k());
        match &mut *self.lock(py) {
            Inner::One(s) => run(s, &data, 1, false, &mut out),
            Inner::Two(s) => run(s, &data, 1, false, &mut out),
        }
        .map_err(|(_, e)| loop_err("LoopSensor.estimate", &e))?;
        out.into_dict(py, None)
    }

    /// A whole run, state carried from sample to sample; see the stub.
    #[pyo3(signature = (motor, platform = None, elbow = None, tip_slope = None, *, platform_rotation = None, rates = None, accelerations = None, on_failure = "raise"))]
    #[allow(clippy::too_many_arguments)]
    fn estimate_run<'py>(
        &self,
        py: Python<'py>,
        motor: &Bound<'py, PyAny>,
        platform: Option<&Bound<'py, PyAny>>,
        elbow: Option<&Bound<'py, PyAny>>,
        tip_slope: Option<&Bound<'py, PyAny>>,
        platform_rotation: Option<&Bound<'py, PyAny>>,
        rates: Option<&Bound<'py, PyAny>>,
        accelerations: Option<&Bound<'py, PyAny>>,
        on_failure: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
        let hold = parse_on_failure(on_failure)?;
        let (args, n) = self.gather(
            "estimate_run",
            true,
            hold,
            motor,
            platform,
            elbow,
            tip_slope,
            platform_rotation,
            rates,
            accelerations,
        )?;
        let count = n.unwrap_or(0);
        let data: Data<'_> =
            std::array::from_fn(|l| std::array::from_fn(|f| args[l][f].as_ref().map(|a| a.data())));
        let k = self.k();
        let mut guard = self.lock(py);
        let inner = &mut *guard;
        let out = py
            .detach(|| {
                let mut out = Outputs::new(count, k);
                match inner {
                    Inner::One(s) => run(s, &data, count, hold, &mut out),
                    Inner::Two(s) => run(s, &data, count, hold, &mut out),
                }
                .map(|()| out)
            })
            .map_err(|(i, e)| loop_err(&format!("LoopSensor.estimate_run: sample {i}"), &e))?;
        out.into_dict(py, n)
    }
}
