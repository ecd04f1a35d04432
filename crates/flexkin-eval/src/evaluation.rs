//! The virtual sensor evaluated on a reference-simulator record: the estimator's link models
//! (boundary conditions, tip mass, reference line), per-link errors, and the TCP from the
//! flexible direct kinematics (paper eq. 42) compared with the simulated TCP.
//!
//! Everything here reads only what the record holds (motor angles, the sensor inputs, the truth)
//! and the core crate's estimator and kinematics; the simulator knows nothing of either.

use flexkin::delta::DeltaGeometry as Kinematics;
use flexkin::estimator::tip_slope_gains;
use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::{ReferenceLine, solve_dense};
use flexkin_sim::{DeltaConfig, LinkSpec, Record};
use serde::Serialize;

use crate::metrics::{AxisError, SeriesError, axis_error, series_error};

/// Largest platform rotation, rad, at which a sweep run still describes the robot in its working
/// pose. At large amplitude and frequency the links bend so far that the legs stop holding the
/// platform's orientation (a constraint singularity of the loop,
/// `crates/flexkin-sim/tests/sim/reduced_singular.rs`); rapier then runs on while the platform
/// turns over (1.9–2.4 rad), the reduced backend stops with `SimError::Singular`. Working runs
/// stay near the paper preset's 0.1 rad (≤ 0.14 rad measured, gravity off); 0.5 rad separates
/// the two with a wide margin either side.
pub const TURNED_OVER_RAD: f64 = 0.5;

/// Peak |rotation| of the reference's platform over the record, rad (the record's
/// `platform_rot_angle`, the angle of the platform's rotation vector from its initial
/// orientation); `None` when the record has no such column. Above [`TURNED_OVER_RAD`] the run no
/// longer describes the robot in its working pose.
pub fn peak_platform_rotation(rec: &Record) -> Option<f64> {
    rec.get("platform_rot_angle")
        .map(|r| r.iter().fold(0.0f64, |m, v| m.max(v.abs())))
}

/// What went wrong in a study step; the message names the step and the cause.
#[derive(Clone, Debug)]
pub struct StudyError(pub String);

impl core::fmt::Display for StudyError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for StudyError {}

fn err(context: &str, e: impl core::fmt::Display) -> StudyError {
    StudyError(format!("{context}: {e}"))
}

/// The link model an estimator is built from: FEM mesh, boundary conditions, lumped tip mass and
/// the line the deformation is described from (docs/design.md §4, §6).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LinkModelChoice {
    /// Short label used in tables, e.g. `clamped-free` or `pinned-pinned + tip mass`.
    pub label: String,
    /// Boundary-condition set, by the core crate's name (`clamped-free`, …).
    pub boundary: String,
    /// Point mass lumped at the tip node, kg (the platform's share: `m_p / 3`).
    pub tip_mass: f64,
    /// Number of Hermite elements.
    pub elements: usize,
    /// `root-tangent` or `chord`: what the modes are described relative to.
    pub reference: String,
}

impl LinkModelChoice {
    /// The paper's choice: 3 elements, clamped-free, no tip mass, root-tangent description.
    pub fn paper() -> Self {
        Self::new("clamped-free", 0.0)
    }

    /// A root-tangent-described model of `boundary` with `tip_mass` kg, 3 elements.
    pub fn new(boundary: &str, tip_mass: f64) -> Self {
        let label = if tip_mass > 0.0 {
            format!("{boundary} + tip mass")
        } else {
            boundary.to_string()
        };
        LinkModelChoice {
            label,
            boundary: boundary.to_string(),
            tip_mass,
            elements: 3,
            reference: "root-tangent".into(),
        }
    }
}

/// The designed tip sensor of one model: gain and the first flexible frequency of the model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DesignedGain {
    /// Tip-deflection gain `g = X̃[tip deflection] / X̃[tip slope]` of the first flexible mode,
    /// m/rad, in the chosen description.
    pub gain: f64,
    /// The first flexible natural frequency of the model, Hz.
    pub f1_hz: f64,
}

/// Designs the paper-form tip sensor (r = k = 1, tip-slope input) for `link` under `choice`.
/// The mode used is the first flexible one (ω > 0): rigid-body modes of free or pinned ends have
/// no deformation relative to the root tangent.
pub fn design(link: &LinkSpec, choice: &LinkModelChoice) -> Result<DesignedGain, StudyError> {
    let ctx = format!("model '{}'", choice.label);
    let section = Section::new(link.ei(), link.rho_a()).map_err(|e| err(&ctx, e))?;
    let bc: Boundary = choice.boundary.parse().map_err(|e| err(&ctx, e))?;
    let mut fem =
        Link::uniform(link.length, section, choice.elements, bc).map_err(|e| err(&ctx, e))?;
    if choice.tip_mass > 0.0 {
        fem.add_point_mass(choice.elements, choice.tip_mass, 0.0)
            .map_err(|e| err(&ctx, e))?;
    }
    let modal = solve_dense(&fem, None).map_err(|e| err(&ctx, e))?;
    let line: ReferenceLine = choice.reference.parse().map_err(|e| err(&ctx, e))?;
    let described = modal.relative_to(line);
    let mode = modal
        .omega
        .iter()
        .position(|&w| w > 0.0)
        .ok_or_else(|| err(&ctx, "no flexible mode"))?;
    let gains = tip_slope_gains(&described, mode).map_err(|e| err(&ctx, e))?;
    let sensor = gains.to_tip_sensor().map_err(|e| err(&ctx, e))?;
    Ok(DesignedGain {
        gain: sensor.gain(),
        f1_hz: modal.omega[mode] / std::f64::consts::TAU,
    })
}

/// One link's sensor input and truth, as recorded (root-tangent base frame, docs/design.md §4).
#[derive(Clone, Debug, PartialEq)]
pub struct LinkSeries {
    /// Tip slope θ (rad), its rate (rad/s) and acceleration (rad/s²): the sensor input.
    pub slope: [Vec<f64>; 3],
    /// Tip deflection w_n (m), its rate (m/s) and acceleration (m/s²): the truth.
    pub deflection: [Vec<f64>; 3],
}

fn column(rec: &Record, name: &str) -> Result<Vec<f64>, StudyError> {
    rec.get(name)
        .map(<[f64]>::to_vec)
        .ok_or_else(|| StudyError(format!("the record has no column '{name}'")))
}

/// Reads a link's series; `prefix` is `l1_`, `l2_`, `l3_` for the Delta and empty for single-link
/// scenarios.
pub fn link_series(rec: &Record, prefix: &str) -> Result<LinkSeries, StudyError> {
    let get = |q: &str| column(rec, &format!("{prefix}{q}"));
    Ok(LinkSeries {
        slope: [
            get("tip_slope")?,
            get("tip_slope_rate")?,
            get("tip_slope_acc")?,
        ],
        deflection: [
            get("tip_deflection")?,
            get("tip_deflection_rate")?,
            get("tip_deflection_acc")?,
        ],
    })
}

/// Errors of one link's tip deflection, rate and acceleration estimates (docs/design.md §5).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LinkErrors {
    /// Tip deflection, m.
    pub tip_deflection: SeriesError,
    /// Tip deflection rate, m/s.
    pub tip_deflection_rate: SeriesError,
    /// Tip deflection acceleration, m/s².
    pub tip_deflection_acc: SeriesError,
}

/// Errors of estimates `estimate` (deflection, rate, acceleration) against `truth`.
pub fn link_errors(
    estimate: &[Vec<f64>; 3],
    truth: &[Vec<f64>; 3],
) -> Result<LinkErrors, StudyError> {
    let e = |k: usize| series_error(&estimate[k], &truth[k]).map_err(|e| err("link metric", e));
    Ok(LinkErrors {
        tip_deflection: e(0)?,
        tip_deflection_rate: e(1)?,
        tip_deflection_acc: e(2)?,
    })
}

/// The constant-gain estimate `g · (θ, θ̇, θ̈)` (paper eq. 3–4).
pub fn apply_gain(gain: f64, slope: &[Vec<f64>; 3]) -> [Vec<f64>; 3] {
    slope.clone().map(|s| s.iter().map(|v| gain * v).collect())
}

/// The least-squares constant gain `g* = Σ wθ / Σ θ²` fitted to the truth: no constant-gain,
/// single-input sensor of any model can beat it in the RMS sense, so it separates the error of
/// the model choice from the error of the one-mode assumption itself.
pub fn fitted_gain(series: &LinkSeries) -> f64 {
    let (num, den) = series.slope[0]
        .iter()
        .zip(&series.deflection[0])
        .fold((0.0, 0.0), |(n, d), (t, w)| (n + t * w, d + t * t));
    num / den
}

/// TCP coordinates (x, y, z series, m, world frame) from the motor angles and per-link tip
/// deflections through the closed-form flexible DKP (paper eq. 42, docs/design.md §3).
pub fn tcp_from_deflections(
    kin: &Kinematics,
    motors: &[Vec<f64>; 3],
    deflections: &[Vec<f64>; 3],
) -> Result<[Vec<f64>; 3], StudyError> {
    let n = motors[0].len();
    let mut out = [
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    ];
    for s in 0..n {
        let q = [motors[0][s], motors[1][s], motors[2][s]];
        let d = [deflections[0][s], deflections[1][s], deflections[2][s]];
        let pose = kin
            .forward_flex(q, d)
            .map_err(|e| err(&format!("flexible DKP at sample {s}"), e))?;
        for (axis, o) in out.iter_mut().enumerate() {
            o.push(pose.p[axis]);
        }
    }
    Ok(out)
}

/// Per-axis TCP errors (x, y, z) of `estimate` against the record's `tcp_x|y|z`.
pub fn tcp_errors(estimate: &[Vec<f64>; 3], rec: &Record) -> Result<[AxisError; 3], StudyError> {
    let mut out = Vec::with_capacity(3);
    for (axis, name) in ["tcp_x", "tcp_y", "tcp_z"].iter().enumerate() {
        let truth = column(rec, name)?;
        out.push(axis_error(&estimate[axis], &truth).map_err(|e| err(name, e))?);
    }
    Ok([out[0], out[1], out[2]])
}

/// The three motor-angle series `l{i}_motor_angle`, rad.
pub fn motor_angles(rec: &Record) -> Result<[Vec<f64>; 3], StudyError> {
    Ok([
        column(rec, "l1_motor_angle")?,
        column(rec, "l2_motor_angle")?,
        column(rec, "l3_motor_angle")?,
    ])
}

/// The core crate's kinematics for the simulator's geometry (lower-arm length from the link).
pub fn kinematics_for(
    geometry: &flexkin_sim::DeltaSpec,
    link: &LinkSpec,
) -> Result<Kinematics, StudyError> {
    let tau = std::f64::consts::TAU;
    Kinematics::new(
        geometry.base_radius,
        geometry.upper_arm_length,
        link.length,
        geometry.platform_radius,
        [0.0, tau / 3.0, 2.0 * tau / 3.0],
    )
    .map_err(|e| err("Delta geometry", e))
}

/// The largest of `f` over the links (the tables' "worst link"), 0 for no link.
pub fn worst(links: &[LinkErrors], f: fn(&LinkErrors) -> f64) -> f64 {
    links.iter().map(f).fold(0.0, f64::max)
}

/// Per-axis TCP errors (world frame, m).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TcpErrors {
    /// x axis, m.
    pub x: AxisError,
    /// y axis, m.
    pub y: AxisError,
    /// z axis, m.
    pub z: AxisError,
}

impl From<[AxisError; 3]> for TcpErrors {
    fn from(a: [AxisError; 3]) -> Self {
        TcpErrors {
            x: a[0],
            y: a[1],
            z: a[2],
        }
    }
}

impl TcpErrors {
    /// The largest relative error of the three axes (% of range / 100).
    pub fn max_relative(&self) -> f64 {
        self.x
            .relative_error
            .max(self.y.relative_error)
            .max(self.z.relative_error)
    }

    /// The axes in order x, y, z.
    pub fn axes(&self) -> [(&'static str, AxisError); 3] {
        [("x", self.x), ("y", self.y), ("z", self.z)]
    }
}

/// The evaluation of one Delta record with one link model.
#[derive(Clone, Debug, Serialize)]
pub struct DeltaEvaluation {
    /// The model the sensor was built from.
    pub model: LinkModelChoice,
    /// Its tip gain, m/rad.
    pub gain: f64,
    /// First flexible frequency of the model, Hz.
    pub f1_hz: f64,
    /// Per link (1, 2, 3).
    pub links: Vec<LinkErrors>,
    /// TCP per axis from the estimated deflections (eq. 42).
    pub tcp: TcpErrors,
    /// Per link: the estimated tip deflection, rate and acceleration series.
    #[serde(skip)]
    pub estimates: Vec<[Vec<f64>; 3]>,
    /// The TCP estimate x, y, z series, m.
    #[serde(skip)]
    pub tcp_estimate: [Vec<f64>; 3],
}

impl DeltaEvaluation {
    /// A model that could not be built: NaN entries and the reason in the label, so that no row
    /// of a table disappears silently.
    pub fn unusable(choice: &LinkModelChoice, e: &StudyError) -> Self {
        let ax = AxisError {
            max_abs_error: f64::NAN,
            range: f64::NAN,
            relative_error: f64::NAN,
        };
        let mut model = choice.clone();
        model.label = format!("{} (not usable: {e})", choice.label);
        DeltaEvaluation {
            model,
            gain: f64::NAN,
            f1_hz: f64::NAN,
            links: vec![],
            tcp: [ax; 3].into(),
            estimates: vec![],
            tcp_estimate: [vec![], vec![], vec![]],
        }
    }
}

/// The three links' series of a Delta record.
pub fn delta_series(rec: &Record) -> Result<Vec<LinkSeries>, StudyError> {
    (1..=3)
        .map(|i| link_series(rec, &format!("l{i}_")))
        .collect()
}

/// The rows of `series` at one quantity `k` (0 deflection, 1 rate, 2 acceleration) per link.
fn per_link(series: &[LinkSeries], k: usize) -> [Vec<f64>; 3] {
    [0, 1, 2].map(|i| series[i].deflection[k].clone())
}

/// Evaluates the virtual sensor built from `model` on a Delta record of `cfg`.
pub fn evaluate_delta(
    rec: &Record,
    cfg: &DeltaConfig,
    model: &LinkModelChoice,
) -> Result<DeltaEvaluation, StudyError> {
    let designed = design(&cfg.link, model)?;
    let series = delta_series(rec)?;
    let estimates: Vec<[Vec<f64>; 3]> = series
        .iter()
        .map(|s| apply_gain(designed.gain, &s.slope))
        .collect();
    let links = series
        .iter()
        .zip(&estimates)
        .map(|(s, e)| link_errors(e, &s.deflection))
        .collect::<Result<Vec<_>, _>>()?;
    let kin = kinematics_for(&cfg.geometry, &cfg.link)?;
    let motors = motor_angles(rec)?;
    let defl = [0, 1, 2].map(|i| estimates[i][0].clone());
    let tcp_estimate = tcp_from_deflections(&kin, &motors, &defl)?;
    let tcp = tcp_errors(&tcp_estimate, rec)?.into();
    Ok(DeltaEvaluation {
        model: model.clone(),
        gain: designed.gain,
        f1_hz: designed.f1_hz,
        links,
        tcp,
        estimates,
        tcp_estimate,
    })
}

/// TCP errors of the kinematics alone (the floor any deflection estimate can reach with eq. 42,
/// which has no platform tilt, docs/design.md §6).
#[derive(Clone, Debug, Serialize)]
pub struct KinematicFloor {
    /// Rigid direct kinematics (δ = 0).
    pub tcp_rigid_kinematics: TcpErrors,
    /// Eq. 42 with the simulator's true tip deflections.
    pub tcp_with_true_deflections: TcpErrors,
    /// Largest platform rotation of the run, rad (`None` if the record has no such column).
    pub max_platform_rotation_rad: Option<f64>,
}

/// The [`KinematicFloor`] of a Delta record of `cfg`.
pub fn kinematic_floor(rec: &Record, cfg: &DeltaConfig) -> Result<KinematicFloor, StudyError> {
    let kin = kinematics_for(&cfg.geometry, &cfg.link)?;
    let motors = motor_angles(rec)?;
    let n = motors[0].len();
    let zero = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let truth = per_link(&delta_series(rec)?, 0);
    Ok(KinematicFloor {
        tcp_rigid_kinematics: tcp_errors(&tcp_from_deflections(&kin, &motors, &zero)?, rec)?.into(),
        tcp_with_true_deflections: tcp_errors(&tcp_from_deflections(&kin, &motors, &truth)?, rec)?
            .into(),
        max_platform_rotation_rad: rec
            .get("platform_rot_angle")
            .map(|r| r.iter().fold(0.0f64, |m, v| m.max(v.abs()))),
    })
}
