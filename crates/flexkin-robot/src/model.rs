//! The validated robot: the file turned into the core's types (`DeltaGeometry`, the FEM link and
//! its modal model, `LinkShape`, `LoopSensor`, `Encoder`, the differentiators), every value
//! checked with an error naming its key and position.

// `!(x > 0.0)` is deliberate: it is true for NaN too.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use std::path::Path;

use flexkin::closed_loop::{Arrangement, Channel, LinkShape, LoopSensor, Reading};
use flexkin::delta::{DeltaError, DeltaGeometry};
use flexkin::encoder::{Encoder, MAX_CHANNEL_LAG, MAX_ORDER, MAX_WINDOW};
use flexkin::fem::{Boundary, Link, Section};
use flexkin::modal::{ModalModel, solve_dense};

use crate::error::{ErrorKind, RobotError};
use crate::locate::{Document, KeyPath, line_column};
use crate::schema::{RawChannel, RawDifferentiator, RawLink, RawRobot};

/// The schema name a robot file must declare in its `schema` key.
pub const SCHEMA: &str = "flexkin.robot/1";

/// Most FEM elements `link.elements` may ask for (the dense modal solve of every check).
pub const MAX_ELEMENTS: usize = 200;

/// Most oscillators (rigid part plus link modes) of a `modal-kalman` differentiator.
pub const MAX_OSCILLATORS: usize = 4;

/// Default `link.elements`: 10 Hermite elements put the pinned-pinned frequencies within
/// 7e-6 (mode 1), 1.1e-4 (mode 2) and 5.3e-4 (mode 3) of Euler–Bernoulli, from above.
pub const DEFAULT_ELEMENTS: usize = 10;

/// Default `geometry.motor_range`, rad: the paper's excitation amplitude, ±0.5 rad.
pub const DEFAULT_MOTOR_RANGE: [f64; 2] = [-0.5, 0.5];

/// The lower link's cross-section, as the file gives it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum LinkSection {
    /// A rectangular platen: width `b` and thickness `h` (bending direction) in m, Young's
    /// modulus `E` in Pa, density `ρ` in kg/m³ (what the simulator needs).
    Rectangular {
        /// Width `b`, m.
        width: f64,
        /// Thickness `h`, m.
        thickness: f64,
        /// Young's modulus `E`, Pa.
        youngs_modulus: f64,
        /// Density `ρ`, kg/m³.
        density: f64,
    },
    /// Bending stiffness `EI` (N m²) and mass per length `ρA` (kg/m) of one platen directly.
    Stiffness {
        /// `EI` of one platen, N m².
        ei: f64,
        /// `ρA` of one platen, kg/m.
        rho_a: f64,
    },
}

/// The lower link (the same on all three arms: the core's `DeltaGeometry` has one lower-arm
/// length and `LoopSensor` one `LinkShape`, the simulator one `LinkSpec`).
#[derive(Clone, Debug, PartialEq)]
pub struct LinkModel {
    /// Length `l_T`, m.
    pub length: f64,
    /// The section of one platen.
    pub section: LinkSection,
    /// Identical platens side by side (1 or 2): `EI` and `ρA` both scale with it.
    pub platens: u32,
    /// Boundary conditions of the modal model (and of the sensor's link shape).
    pub boundary: Boundary,
    /// Hermite elements of the FEM model.
    pub elements: usize,
}

impl LinkModel {
    /// Bending stiffness `EI` of the equivalent link (all platens), N m².
    pub fn ei(&self) -> f64 {
        f64::from(self.platens) * self.platen_section().0
    }

    /// Mass per unit length `ρA` of the equivalent link (all platens), kg/m.
    pub fn rho_a(&self) -> f64 {
        f64::from(self.platens) * self.platen_section().1
    }

    /// Mass of the link, kg.
    pub fn mass(&self) -> f64 {
        self.rho_a() * self.length
    }

    fn platen_section(&self) -> (f64, f64) {
        match self.section {
            LinkSection::Rectangular {
                width,
                thickness,
                youngs_modulus,
                density,
            } => (
                youngs_modulus * width * thickness.powi(3) / 12.0,
                density * width * thickness,
            ),
            LinkSection::Stiffness { ei, rho_a } => (ei, rho_a),
        }
    }

    /// The core's FEM model of the link (uniform, `elements` elements, `boundary`).
    pub fn fem_link(&self) -> Result<Link, flexkin::fem::FemError> {
        let sec = Section::new(self.ei(), self.rho_a())?;
        Link::uniform(self.length, sec, self.elements, self.boundary.clone())
    }
}

/// Rigid-body masses and inertias (paper Table 1; the simulator's `DeltaSpec` masses).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Masses {
    /// Upper arm mass, kg (centre of mass at mid-length).
    pub upper_arm: f64,
    /// Upper arm principal inertia about its centre of mass, `[xx, yy, zz]` in the arm frame,
    /// kg m².
    pub upper_arm_inertia: [f64; 3],
    /// Platform mass, kg.
    pub platform: f64,
    /// Platform principal inertia about the TCP, `[xx, yy, zz]` in world axes, kg m².
    pub platform_inertia: [f64; 3],
    /// Mass of each universal-joint cross of the simulator, kg.
    pub joint_cross: f64,
    /// Inertia of each joint cross, kg m².
    pub joint_cross_inertia: f64,
}

/// The differentiator every channel's counts go through (rate and acceleration).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum DifferentiatorSpec {
    /// The online Savitzky–Golay differentiator (`flexkin::encoder::SavitzkyGolayRuntime`).
    SavitzkyGolay {
        /// Window length in samples.
        window: usize,
        /// Polynomial order (2..=4).
        order: usize,
        /// Output lag in samples (`(window − 1)/2`, the centred filter, by default).
        lag: usize,
    },
    /// The steady-state modal Kalman observer (`flexkin::encoder::ModalKalman`): oscillator 0
    /// is the rigid motion (ω = 0), oscillator k ≥ 1 the link's k-th flexible mode of the modal
    /// model.
    ModalKalman {
        /// Acceleration-noise intensity of each oscillator, rad·s^-3/2.
        accel_noise: Vec<f64>,
        /// Damping ratio of the link-mode oscillators.
        zeta: f64,
        /// Encoder noise beside quantisation, counts (standard deviation).
        noise_counts: f64,
    },
}

/// One encoder channel of the robot.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelSpec {
    /// The channel's name (the column of a log, later).
    pub name: String,
    /// What it reads and on which link (0-based in the core; 1-based `link` in the file).
    pub channel: Channel,
    /// Encoder resolution, counts per revolution (≥ 2).
    pub counts_per_rev: u64,
    /// Angle at zero counts, rad.
    pub zero_offset: f64,
    /// +1 when counts grow with the model's angle, −1 when against it.
    pub direction: f64,
}

impl ChannelSpec {
    /// The quantum `2π / counts_per_rev`, rad per count.
    pub fn quantum(&self) -> f64 {
        std::f64::consts::TAU / self.counts_per_rev as f64
    }

    /// The model's angle (rad) for a reading of `counts`:
    /// `zero_offset + direction · counts · 2π / counts_per_rev`.
    pub fn angle(&self, counts: i64) -> f64 {
        self.zero_offset + self.direction * counts as f64 * self.quantum()
    }

    /// The encoder model at `sample_rate` Hz.
    pub fn encoder(&self, sample_rate: f64) -> Result<Encoder, flexkin::encoder::EncoderError> {
        Encoder::new(self.counts_per_rev, sample_rate)
    }
}

/// The closed-loop sensor with its number of modes.
#[derive(Clone, Copy, Debug)]
#[non_exhaustive]
pub enum Sensor {
    /// One mode per link.
    One(LoopSensor<1>),
    /// Two modes per link (arrangement B).
    Two(LoopSensor<2>),
}

impl Sensor {
    /// Unknowns of its loop-closure system.
    pub fn unknowns(&self) -> usize {
        match self {
            Sensor::One(s) => s.unknowns(),
            Sensor::Two(s) => s.unknowns(),
        }
    }

    /// Per mode: tip slope and tip deflection per unit amplitude at the undeformed shape
    /// (rad/m, m/m) of the sensor's link shape.
    pub fn mode_gains(&self) -> Vec<[f64; 2]> {
        fn gains<const K: usize>(s: &LinkShape<K>) -> Vec<[f64; 2]> {
            let slope = s.tip_slope_per_amplitude();
            (0..K)
                .map(|k| {
                    let mut unit = [0.0; K];
                    unit[k] = 1.0;
                    let d = s.tip_deflection_kinematics(&[0.0; K], &unit, &[0.0; K])[1];
                    [slope[k], d]
                })
                .collect()
        }
        match self {
            Sensor::One(s) => gains(s.shape()),
            Sensor::Two(s) => gains(s.shape()),
        }
    }
}

/// A robot file, validated and turned into the core's types.
#[derive(Clone, Debug)]
pub struct Robot {
    /// The file's `name`, if any.
    pub name: Option<String>,
    /// The Delta's kinematics (the core's), lower-arm length from `link.length`.
    pub geometry: DeltaGeometry,
    /// Motor angle range `[min, max]` in rad (the check grid spans it; the robot must assemble
    /// at its middle).
    pub motor_range: [f64; 2],
    /// The lower link.
    pub link: LinkModel,
    /// Its modal model (the core's dense solve of [`LinkModel::fem_link`]).
    pub modal: ModalModel,
    /// Rigid-body masses.
    pub masses: Masses,
    /// The sensing arrangement.
    pub arrangement: Arrangement,
    /// Modes per link of the sensor (1 or 2).
    pub modes: usize,
    /// The closed-loop sensor built from geometry, link shape and arrangement.
    pub sensor: Sensor,
    /// Sample rate of every channel, Hz.
    pub sample_rate: f64,
    /// The differentiator.
    pub differentiator: DifferentiatorSpec,
    /// The channels, in file order.
    pub channels: Vec<ChannelSpec>,
    pub(crate) source: Source,
}

/// The text a robot came from, kept to place errors found later (e.g. by the simulator).
#[derive(Clone, Debug)]
pub(crate) struct Source {
    pub file: String,
    pub text: String,
}

impl Source {
    /// An error at `path` of this file.
    pub(crate) fn error(&self, path: &KeyPath, kind: ErrorKind, message: String) -> RobotError {
        let (line, column) = match Document::parse(&self.text) {
            Ok(doc) => line_column(&self.text, doc.span_of(path).start),
            Err(_) => (1, 1),
        };
        RobotError::File {
            file: self.file.clone(),
            line,
            column,
            key: path.to_string(),
            kind,
            message,
        }
    }

    /// The error for a toml deserialisation failure of this file (syntax, unknown key, missing
    /// key, wrong type), with the key path found from its span.
    pub(crate) fn toml_error(&self, doc: Option<&Document<'_>>, e: &toml::de::Error) -> RobotError {
        let msg = e.message().trim().to_string();
        let start = e.span().map_or(0, |s| s.start);
        let (line, column) = line_column(&self.text, start);
        let Some(doc) = doc else {
            // A syntax error: the key it sits in, from what toml can recover of the file — only
            // when that key is on the error's line (recovery may attach the rest elsewhere).
            let rec = Document::recover(&self.text);
            let path = rec.path_at(start);
            let on_line = line_column(&self.text, rec.span_of(&path).start).0 == line;
            let key = if on_line && !path.is_empty() {
                path.to_string()
            } else {
                String::new()
            };
            return RobotError::File {
                file: self.file.clone(),
                line,
                column,
                key,
                kind: ErrorKind::Syntax,
                message: msg,
            };
        };
        let at = doc.path_at(start);
        let quoted = |prefix: &str| {
            msg.strip_prefix(prefix)
                .and_then(|r| r.split('`').next())
                .map(str::to_string)
        };
        let (kind, key) = if msg.starts_with("unknown field") {
            (ErrorKind::UnknownKey, at.to_string())
        } else if let Some(field) = quoted("missing field `") {
            // The span is the table missing the key: the path is that table's plus the field.
            (ErrorKind::MissingKey, at.key(&field).to_string())
        } else if msg.starts_with("invalid type")
            || msg.starts_with("invalid length")
            || msg.starts_with("invalid value")
        {
            (ErrorKind::WrongType, at.to_string())
        } else {
            (ErrorKind::Invalid, at.to_string())
        };
        // `at.key` of an empty path gives the bare field name: a missing top-level key.
        RobotError::File {
            file: self.file.clone(),
            line,
            column,
            key,
            kind,
            message: msg,
        }
    }
}

fn positive(src: &Source, path: &KeyPath, v: f64, unit: &str) -> Result<f64, RobotError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(src.error(
            path,
            ErrorKind::Invalid,
            format!("must be finite and > 0 {unit} (got {v})"),
        ))
    }
}

fn finite(src: &Source, path: &KeyPath, v: f64) -> Result<f64, RobotError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(src.error(
            path,
            ErrorKind::Invalid,
            format!("must be finite (got {v})"),
        ))
    }
}

impl Robot {
    /// Parses and validates a robot file's text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, RobotError> {
        let src = Source {
            file: file.to_string(),
            text: text.to_string(),
        };
        let doc = Document::parse(text).map_err(|e| src.toml_error(None, &e))?;
        let raw: RawRobot = toml::from_str(text).map_err(|e| src.toml_error(Some(&doc), &e))?;
        drop(doc);
        build(raw, src)
    }

    /// Reads, parses and validates the robot file at `path`.
    pub fn from_path(path: &Path) -> Result<Self, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The file name errors use.
    pub fn file(&self) -> &str {
        &self.source.file
    }

    /// The channel reading `reading` on link `link` (0-based), if the robot has one.
    pub fn channel(&self, reading: Reading, link: usize) -> Option<&ChannelSpec> {
        self.channels
            .iter()
            .find(|c| c.channel.reading == reading && c.channel.link == link)
    }

    /// The flexible modes' circular frequencies (rad/s, ω > 0) of the modal model.
    pub fn flexible_omegas(&self) -> Vec<f64> {
        self.modal
            .omega
            .iter()
            .copied()
            .filter(|&w| w > 0.0)
            .collect()
    }
}

/// The readings arrangement `a` needs on every link (`JointReadings`' docs: the motor always,
/// the platform joint for A, B and D, the elbow for A′ and B, the tip slope for C, the platform
/// rotation for D and E — which robot files refuse, see [`Robot`]'s loading).
pub fn readings_of(a: Arrangement) -> &'static [Reading] {
    match a {
        Arrangement::PlatformJoint => &[Reading::Motor, Reading::Platform],
        Arrangement::Elbow => &[Reading::Motor, Reading::Elbow],
        Arrangement::PlatformAndElbow => &[Reading::Motor, Reading::Platform, Reading::Elbow],
        Arrangement::RootTangentSlope => &[Reading::Motor, Reading::TipSlope],
        Arrangement::PlatformJointAndImu => {
            &[Reading::Motor, Reading::Platform, Reading::PlatformRotation]
        }
        Arrangement::Imu => &[Reading::Motor, Reading::PlatformRotation],
    }
}

/// The file's name of a reading: `motor`, `platform`, `elbow`, `tip_slope`.
pub fn reading_name(r: Reading) -> &'static str {
    match r {
        Reading::Motor => "motor",
        Reading::Platform => "platform",
        Reading::Elbow => "elbow",
        Reading::TipSlope => "tip_slope",
        Reading::PlatformRotation => "platform_rotation",
        _ => "unknown",
    }
}

const READINGS: [Reading; 4] = [
    Reading::Motor,
    Reading::Platform,
    Reading::Elbow,
    Reading::TipSlope,
];

fn build(raw: RawRobot, src: Source) -> Result<Robot, RobotError> {
    if raw.schema != SCHEMA {
        return Err(src.error(
            &KeyPath::root("schema"),
            ErrorKind::Invalid,
            format!("must be \"{SCHEMA}\" (got \"{}\")", raw.schema),
        ));
    }
    let g = &raw.geometry;
    let gp = KeyPath::root("geometry");
    let a = positive(&src, &gp.key("base_radius"), g.base_radius, "m")?;
    let ua = positive(&src, &gp.key("upper_arm_length"), g.upper_arm_length, "m")?;
    let r = positive(&src, &gp.key("platform_radius"), g.platform_radius, "m")?;
    let beta = g.beta.unwrap_or(DeltaGeometry::paper().beta());
    for (i, b) in beta.iter().enumerate() {
        finite(&src, &gp.key("beta").index(i), *b)?;
    }
    let motor_range = g.motor_range.unwrap_or(DEFAULT_MOTOR_RANGE);
    let mr = gp.key("motor_range");
    for (i, q) in motor_range.iter().enumerate() {
        finite(&src, &mr.index(i), *q)?;
        if q.abs() >= std::f64::consts::PI {
            return Err(src.error(
                &mr.index(i),
                ErrorKind::Invalid,
                format!("must lie in (−π, π) rad (got {q})"),
            ));
        }
    }
    if !(motor_range[0] < motor_range[1]) {
        return Err(src.error(
            &mr,
            ErrorKind::Invalid,
            format!(
                "must be [min, max] with min < max, rad (got [{}, {}])",
                motor_range[0], motor_range[1]
            ),
        ));
    }
    let link = link_model(&raw.link, &src)?;
    let geometry = DeltaGeometry::new(a, ua, link.length, r, beta).map_err(|e| match e {
        DeltaError::InvalidGeometry {
            parameter: "beta",
            value,
        } => src.error(
            &gp.key("beta"),
            ErrorKind::Inconsistent,
            format!(
                "two arms at the same angle β = {value} rad (modulo 2π): the arms must be in \
                 distinct planes"
            ),
        ),
        e => src.error(&gp, ErrorKind::Invalid, e.to_string()),
    })?;
    // The robot must assemble in the middle of its motor range.
    let mid = 0.5 * (motor_range[0] + motor_range[1]);
    if let Err(e) = geometry.forward([mid; 3]) {
        let reach = a + ua * mid.cos() - r;
        let why = match e {
            DeltaError::NoIntersection => format!(
                "the three lower-link spheres do not meet: link.length = {} m is shorter than the \
                 horizontal distance {reach:.6} m from an elbow to the base axis \
                 (base_radius + upper_arm_length · cos q − platform_radius)",
                link.length
            ),
            e => e.to_string(),
        };
        return Err(src.error(
            &KeyPath::root("link").key("length"),
            ErrorKind::Inconsistent,
            format!(
                "the Delta does not assemble at motor angles q = {mid} rad (the middle of \
                 geometry.motor_range): {why}"
            ),
        ));
    }
    let modal = modal_model(&link, &src)?;
    let masses = masses(&raw, &src)?;

    let sp = KeyPath::root("sensor");
    let arrangement: Arrangement = raw.sensor.arrangement.parse().map_err(|e| {
        src.error(
            &sp.key("arrangement"),
            ErrorKind::Invalid,
            format!("unknown arrangement \"{}\": {e}", raw.sensor.arrangement),
        )
    })?;
    if arrangement.measures_platform_rotation() {
        // A robot file's channels are encoders; the IMU's gyroscope channels and their log
        // columns are not part of the schema yet.
        return Err(src.error(
            &sp.key("arrangement"),
            ErrorKind::Invalid,
            format!(
                "arrangement {} ({}) reads a platform IMU, which robot files do not describe \
                 yet: use A, A′, B or C",
                arrangement.letter(),
                arrangement
            ),
        ));
    }
    let modes = raw.sensor.modes;
    if !(1..=2).contains(&modes) {
        return Err(src.error(
            &sp.key("modes"),
            ErrorKind::Invalid,
            format!("must be 1 or 2 (got {modes})"),
        ));
    }
    let sample_rate = positive(&src, &sp.key("sample_rate"), raw.sensor.sample_rate, "Hz")?;
    let sensor = sensor(&geometry, &link, &modal, arrangement, modes, &src)?;
    let channels = channels(&raw.channels, arrangement, &src)?;
    let differentiator = differentiator(&raw.differentiator, &src)?;
    let robot = Robot {
        name: raw.name,
        geometry,
        motor_range,
        link,
        modal,
        masses,
        arrangement,
        modes,
        sensor,
        sample_rate,
        differentiator,
        channels,
        source: src,
    };
    check_differentiators(&robot)?;
    Ok(robot)
}

fn link_model(l: &RawLink, src: &Source) -> Result<LinkModel, RobotError> {
    let p = KeyPath::root("link");
    let length = positive(src, &p.key("length"), l.length, "m")?;
    let section_keys = [
        ("width", l.width),
        ("thickness", l.thickness),
        ("youngs_modulus", l.youngs_modulus),
        ("density", l.density),
    ];
    let stiffness_keys = [("ei", l.ei), ("rho_a", l.rho_a)];
    let any_section = section_keys.iter().any(|(_, v)| v.is_some());
    let any_stiffness = stiffness_keys.iter().any(|(_, v)| v.is_some());
    let section = match (any_section, any_stiffness) {
        (true, true) => {
            let k = stiffness_keys
                .iter()
                .find(|(_, v)| v.is_some())
                .map_or("ei", |(k, _)| k);
            return Err(src.error(
                &p.key(k),
                ErrorKind::Inconsistent,
                "give either the section (width, thickness, youngs_modulus, density) or ei and \
                 rho_a, not both"
                    .into(),
            ));
        }
        (false, false) => {
            return Err(src.error(
                &p.key("thickness"),
                ErrorKind::MissingKey,
                "the link needs its section: width, thickness, youngs_modulus and density (or ei \
                 and rho_a)"
                    .into(),
            ));
        }
        (true, false) => {
            let mut v = [0.0; 4];
            for (i, (k, x)) in section_keys.iter().enumerate() {
                let Some(x) = x else {
                    return Err(src.error(
                        &p.key(k),
                        ErrorKind::MissingKey,
                        "the section needs width, thickness, youngs_modulus and density (or give \
                         ei and rho_a instead)"
                            .into(),
                    ));
                };
                let unit = ["m", "m", "Pa", "kg/m³"][i];
                v[i] = positive(src, &p.key(k), *x, unit)?;
            }
            LinkSection::Rectangular {
                width: v[0],
                thickness: v[1],
                youngs_modulus: v[2],
                density: v[3],
            }
        }
        (false, true) => {
            let mut v = [0.0; 2];
            for (i, (k, x)) in stiffness_keys.iter().enumerate() {
                let Some(x) = x else {
                    return Err(src.error(
                        &p.key(k),
                        ErrorKind::MissingKey,
                        "give both ei and rho_a (or the section instead)".into(),
                    ));
                };
                v[i] = positive(src, &p.key(k), *x, ["N m²", "kg/m"][i])?;
            }
            LinkSection::Stiffness {
                ei: v[0],
                rho_a: v[1],
            }
        }
    };
    let platens = l.platens.unwrap_or(1);
    if !(1..=2).contains(&platens) {
        return Err(src.error(
            &p.key("platens"),
            ErrorKind::Invalid,
            format!("must be 1 or 2 (got {platens})"),
        ));
    }
    let boundary: Boundary = match &l.boundary {
        None => Boundary::PinnedPinned,
        Some(b) => b.parse().map_err(|_| {
            src.error(
                &p.key("boundary"),
                ErrorKind::Invalid,
                format!(
                    "unknown boundary model \"{b}\" (clamped-free, pinned-pinned, clamped-pinned, \
                     clamped-clamped, free-free or pinned-free, root first)"
                ),
            )
        })?,
    };
    let elements = l.elements.unwrap_or(DEFAULT_ELEMENTS);
    if !(1..=MAX_ELEMENTS).contains(&elements) {
        return Err(src.error(
            &p.key("elements"),
            ErrorKind::Invalid,
            format!("must be between 1 and {MAX_ELEMENTS} (got {elements})"),
        ));
    }
    Ok(LinkModel {
        length,
        section,
        platens,
        boundary,
        elements,
    })
}

fn modal_model(link: &LinkModel, src: &Source) -> Result<ModalModel, RobotError> {
    let p = KeyPath::root("link");
    let fem = link
        .fem_link()
        .map_err(|e| src.error(&p, ErrorKind::Invalid, e.to_string()))?;
    let n = fem.free_dofs().len().min(8);
    solve_dense(&fem, Some(n)).map_err(|e| {
        src.error(
            &p.key("boundary"),
            ErrorKind::Inconsistent,
            format!("the modal analysis of the link failed: {e}"),
        )
    })
}

fn masses(raw: &RawRobot, src: &Source) -> Result<Masses, RobotError> {
    let m = &raw.masses;
    let p = KeyPath::root("masses");
    let mut out = Masses {
        upper_arm: positive(src, &p.key("upper_arm"), m.upper_arm, "kg")?,
        upper_arm_inertia: m.upper_arm_inertia,
        platform: positive(src, &p.key("platform"), m.platform, "kg")?,
        platform_inertia: m.platform_inertia,
        joint_cross: 1.0e-3,
        joint_cross_inertia: 1.0e-6,
    };
    for (i, v) in m.upper_arm_inertia.iter().enumerate() {
        positive(src, &p.key("upper_arm_inertia").index(i), *v, "kg m²")?;
    }
    for (i, v) in m.platform_inertia.iter().enumerate() {
        positive(src, &p.key("platform_inertia").index(i), *v, "kg m²")?;
    }
    if let Some(v) = m.joint_cross {
        out.joint_cross = positive(src, &p.key("joint_cross"), v, "kg")?;
    }
    if let Some(v) = m.joint_cross_inertia {
        out.joint_cross_inertia = positive(src, &p.key("joint_cross_inertia"), v, "kg m²")?;
    }
    Ok(out)
}

fn shape<const K: usize>(
    link: &LinkModel,
    modal: &ModalModel,
) -> Result<LinkShape<K>, flexkin::closed_loop::LoopError> {
    if link.boundary == Boundary::PinnedPinned {
        LinkShape::pinned_pinned(link.length)
    } else {
        // The FEM link rebuilt: validated already.
        let fem =
            link.fem_link()
                .map_err(|_| flexkin::closed_loop::LoopError::InvalidParameter {
                    parameter: "link",
                    value: link.length,
                })?;
        LinkShape::from_modal(&fem, modal)
    }
}

fn sensor(
    geometry: &DeltaGeometry,
    link: &LinkModel,
    modal: &ModalModel,
    arrangement: Arrangement,
    modes: usize,
    src: &Source,
) -> Result<Sensor, RobotError> {
    let err = |e: flexkin::closed_loop::LoopError| {
        src.error(
            &KeyPath::root("sensor").key("modes"),
            ErrorKind::Inconsistent,
            format!(
                "arrangement {arrangement} with {modes} mode(s) per link and a {} link: {e}",
                link.boundary
            ),
        )
    };
    Ok(if modes == 1 {
        Sensor::One(
            LoopSensor::new(*geometry, shape(link, modal).map_err(err)?, arrangement)
                .map_err(err)?,
        )
    } else {
        Sensor::Two(
            LoopSensor::new(*geometry, shape(link, modal).map_err(err)?, arrangement)
                .map_err(err)?,
        )
    })
}

fn channels(
    raw: &[RawChannel],
    arrangement: Arrangement,
    src: &Source,
) -> Result<Vec<ChannelSpec>, RobotError> {
    let p = KeyPath::root("channels");
    let needs = readings_of(arrangement);
    let names: Vec<&str> = needs.iter().map(|r| reading_name(*r)).collect();
    let mut out: Vec<ChannelSpec> = Vec::with_capacity(raw.len());
    for (i, c) in raw.iter().enumerate() {
        let cp = p.index(i);
        if c.name.trim().is_empty() {
            return Err(src.error(
                &cp.key("name"),
                ErrorKind::Invalid,
                "must not be empty".into(),
            ));
        }
        // The log reader splits a line at commas, trims each cell and keeps `t` for the time:
        // a name no header could match is refused here, not at the first log.
        let unmatchable = if c.name == "t" {
            Some("is the log's time column")
        } else if c.name.contains(',') {
            Some("contains a comma, which separates the log's columns")
        } else if c.name.trim() != c.name {
            Some("has leading or trailing spaces, which the log reader trims from a header")
        } else {
            None
        };
        if let Some(why) = unmatchable {
            return Err(src.error(
                &cp.key("name"),
                ErrorKind::Invalid,
                format!("\"{}\" {why}: no log header can name this channel", c.name),
            ));
        }
        if let Some(j) = out.iter().position(|o| o.name == c.name) {
            return Err(src.error(
                &cp.key("name"),
                ErrorKind::Inconsistent,
                format!("\"{}\" is already the name of channels[{j}]", c.name),
            ));
        }
        let reading = READINGS
            .into_iter()
            .find(|r| reading_name(*r) == c.reading)
            .ok_or_else(|| {
                src.error(
                    &cp.key("reading"),
                    ErrorKind::Invalid,
                    format!(
                        "unknown reading \"{}\" (motor, platform, elbow or tip_slope)",
                        c.reading
                    ),
                )
            })?;
        if !(1..=3).contains(&c.link) {
            return Err(src.error(
                &cp.key("link"),
                ErrorKind::Invalid,
                format!("must be 1, 2 or 3 (got {})", c.link),
            ));
        }
        if !needs.contains(&reading) {
            return Err(src.error(
                &cp.key("reading"),
                ErrorKind::Inconsistent,
                format!(
                    "arrangement {arrangement} does not read the {} angle (it reads {} on each \
                     link)",
                    c.reading,
                    names.join(", ")
                ),
            ));
        }
        let channel = Channel {
            reading,
            link: c.link - 1,
        };
        if let Some(j) = out.iter().position(|o| o.channel == channel) {
            return Err(src.error(
                &cp,
                ErrorKind::Inconsistent,
                format!("reads the same joint as channels[{j}] ({channel})"),
            ));
        }
        if c.counts_per_rev < 2 {
            return Err(src.error(
                &cp.key("counts_per_rev"),
                ErrorKind::Invalid,
                format!("must be ≥ 2 (got {})", c.counts_per_rev),
            ));
        }
        if c.counts_per_rev > 1 << 40 {
            return Err(src.error(
                &cp.key("counts_per_rev"),
                ErrorKind::Invalid,
                format!("must be ≤ 2^40 (got {})", c.counts_per_rev),
            ));
        }
        let zero_offset = finite(src, &cp.key("zero_offset"), c.zero_offset.unwrap_or(0.0))?;
        let direction = match c.direction.unwrap_or(1) {
            1 => 1.0,
            -1 => -1.0,
            d => {
                return Err(src.error(
                    &cp.key("direction"),
                    ErrorKind::Invalid,
                    format!("must be 1 or -1 (got {d})"),
                ));
            }
        };
        out.push(ChannelSpec {
            name: c.name.clone(),
            channel,
            counts_per_rev: c.counts_per_rev,
            zero_offset,
            direction,
        });
    }
    for link in 0..3 {
        for r in needs {
            if !out
                .iter()
                .any(|c| c.channel.reading == *r && c.channel.link == link)
            {
                return Err(src.error(
                    &p,
                    ErrorKind::MissingKey,
                    format!(
                        "no {} channel for link {} (arrangement {arrangement} reads {} on each \
                         link)",
                        reading_name(*r),
                        link + 1,
                        names.join(", ")
                    ),
                ));
            }
        }
    }
    Ok(out)
}

fn differentiator(d: &RawDifferentiator, src: &Source) -> Result<DifferentiatorSpec, RobotError> {
    let p = KeyPath::root("differentiator");
    let only = |key: &str, present: bool, kind: &str| {
        if present {
            Err(src.error(
                &p.key(key),
                ErrorKind::Inconsistent,
                format!("not a setting of the {kind} differentiator"),
            ))
        } else {
            Ok(())
        }
    };
    match d.kind.as_str() {
        "savitzky-golay" => {
            only("accel_noise", d.accel_noise.is_some(), "savitzky-golay")?;
            only("zeta", d.zeta.is_some(), "savitzky-golay")?;
            only("noise_counts", d.noise_counts.is_some(), "savitzky-golay")?;
            let window = d.window.ok_or_else(|| {
                src.error(
                    &p.key("window"),
                    ErrorKind::MissingKey,
                    "the window length in samples is required".into(),
                )
            })?;
            let order = d.order.ok_or_else(|| {
                src.error(
                    &p.key("order"),
                    ErrorKind::MissingKey,
                    "the polynomial order (2, 3 or 4) is required".into(),
                )
            })?;
            if !(2..=MAX_ORDER).contains(&order) {
                return Err(src.error(
                    &p.key("order"),
                    ErrorKind::Invalid,
                    format!("must be between 2 and {MAX_ORDER} (got {order})"),
                ));
            }
            if window < order + 1 || window > MAX_WINDOW {
                return Err(src.error(
                    &p.key("window"),
                    ErrorKind::Invalid,
                    format!(
                        "must be between order + 1 = {} and {MAX_WINDOW} samples (got {window})",
                        order + 1
                    ),
                ));
            }
            let lag = d.lag.unwrap_or((window - 1) / 2);
            if lag >= window || lag > MAX_CHANNEL_LAG {
                return Err(src.error(
                    &p.key("lag"),
                    ErrorKind::Invalid,
                    format!(
                        "must be below the window ({window}) and at most {MAX_CHANNEL_LAG} samples \
                         (got {lag})"
                    ),
                ));
            }
            Ok(DifferentiatorSpec::SavitzkyGolay { window, order, lag })
        }
        "modal-kalman" => {
            only("window", d.window.is_some(), "modal-kalman")?;
            only("order", d.order.is_some(), "modal-kalman")?;
            only("lag", d.lag.is_some(), "modal-kalman")?;
            let accel_noise = d.accel_noise.clone().ok_or_else(|| {
                src.error(
                    &p.key("accel_noise"),
                    ErrorKind::MissingKey,
                    "one acceleration-noise intensity per oscillator (rigid part, then link modes) \
                     is required"
                        .into(),
                )
            })?;
            if accel_noise.is_empty() || accel_noise.len() > MAX_OSCILLATORS {
                return Err(src.error(
                    &p.key("accel_noise"),
                    ErrorKind::Invalid,
                    format!(
                        "must hold 1 to {MAX_OSCILLATORS} values (got {})",
                        accel_noise.len()
                    ),
                ));
            }
            for (i, v) in accel_noise.iter().enumerate() {
                positive(src, &p.key("accel_noise").index(i), *v, "rad s^-3/2")?;
            }
            let zeta = d.zeta.unwrap_or(0.0);
            if !(zeta.is_finite() && (0.0..1.0).contains(&zeta)) {
                return Err(src.error(
                    &p.key("zeta"),
                    ErrorKind::Invalid,
                    format!("must lie in [0, 1) (got {zeta})"),
                ));
            }
            let noise_counts = d.noise_counts.unwrap_or(0.0);
            if !(noise_counts.is_finite() && noise_counts >= 0.0) {
                return Err(src.error(
                    &p.key("noise_counts"),
                    ErrorKind::Invalid,
                    format!("must be finite and ≥ 0 counts (got {noise_counts})"),
                ));
            }
            Ok(DifferentiatorSpec::ModalKalman {
                accel_noise,
                zeta,
                noise_counts,
            })
        }
        other => Err(src.error(
            &p.key("type"),
            ErrorKind::Invalid,
            format!("unknown differentiator \"{other}\" (savitzky-golay or modal-kalman)"),
        )),
    }
}

/// The lag, delay (s) and warm-up (samples) of a channel's differentiator, built by the core.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelTiming {
    /// Lag of the derivatives, samples.
    pub lag: usize,
    /// Delay of the derivatives, s.
    pub delay: f64,
    /// Samples before the first output.
    pub warm_up: usize,
}

impl Robot {
    /// Lag, delay and warm-up of channel `i`'s differentiator ([`Robot::encoder_channel`]).
    pub fn channel_timing(
        &self,
        i: usize,
    ) -> Result<ChannelTiming, flexkin::encoder::EncoderError> {
        let c = self.encoder_channel(i)?;
        Ok(ChannelTiming {
            lag: c.lag(),
            delay: c.delay(),
            warm_up: c.warm_up(),
        })
    }
}

fn check_differentiators(robot: &Robot) -> Result<(), RobotError> {
    let src = &robot.source;
    let p = KeyPath::root("differentiator");
    if let DifferentiatorSpec::ModalKalman { accel_noise, .. } = &robot.differentiator {
        let omegas = robot.flexible_omegas();
        let nyquist = std::f64::consts::PI * robot.sample_rate;
        for k in 1..accel_noise.len() {
            match omegas.get(k - 1) {
                None => {
                    return Err(src.error(
                        &p.key("accel_noise").index(k),
                        ErrorKind::Inconsistent,
                        format!(
                            "oscillator {k} is the link's flexible mode {k}, but the modal model \
                             has only {} flexible modes",
                            omegas.len()
                        ),
                    ));
                }
                Some(&w) if w >= nyquist => {
                    return Err(src.error(
                        &p.key("accel_noise").index(k),
                        ErrorKind::Inconsistent,
                        format!(
                            "the link's flexible mode {k} ({:.3} Hz) is above the Nyquist \
                             frequency {:.3} Hz of sensor.sample_rate",
                            w / std::f64::consts::TAU,
                            robot.sample_rate / 2.0
                        ),
                    ));
                }
                _ => {}
            }
        }
    }
    for (i, c) in robot.channels.iter().enumerate() {
        robot.channel_timing(i).map_err(|e| {
            src.error(
                &KeyPath::root("channels").index(i).key("counts_per_rev"),
                ErrorKind::Inconsistent,
                format!(
                    "the differentiator cannot be built for this channel ({} counts/rev at {} Hz): {e}",
                    c.counts_per_rev, robot.sample_rate
                ),
            )
        })?;
    }
    Ok(())
}
