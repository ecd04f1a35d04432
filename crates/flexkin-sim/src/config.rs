//! Simulation configuration: the three scenarios (clamped cantilever, hub-driven link, flexible
//! Delta), their defaults, the paper preset, parsing from TOML/JSON (unknown keys rejected) and
//! validation with messages naming the field.
//!
//! Units are SI everywhere (m, kg, s, rad, N, Pa).

use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::geometry::DeltaKinematics;

/// One simulation run. The `scenario` key selects the variant (`"cantilever"`, `"hub"`,
/// `"delta"`); every other key belongs to that variant and unknown keys are rejected.
// A config is built once per run; boxing the Delta variant would only complicate the API.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "scenario", rename_all = "snake_case")]
pub enum Config {
    /// A link clamped at its root to the fixed world (validation case: statics, pluck, energy).
    Cantilever(CantileverConfig),
    /// A link clamped radially to a hub turning with a prescribed angle (paper Fig. 2 setting).
    Hub(HubConfig),
    /// The flexible Delta robot of docs/design.md §3 with prescribed motor angles.
    Delta(DeltaConfig),
}

/// The compliant link: a uniform platen bending about its local y axis (thin direction along
/// local z), discretised by the simulator into rigid segments joined by springs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkSpec {
    /// Length `l_T` of the link in m (root to tip).
    pub length: f64,
    /// Young's modulus `E` in Pa.
    pub youngs_modulus: f64,
    /// Mass density `ρ` in kg/m³.
    pub density: f64,
    /// Width `b` (along local y) in m.
    pub width: f64,
    /// Thickness `h` (along local z, the bending direction) in m.
    pub thickness: f64,
    /// Number of identical platens the equivalent link carries (1 or 2): `EI` and `ρA` both scale
    /// with it, so frequencies and mode shapes do not change but the link's mass does.
    pub platens: u32,
}

impl Default for LinkSpec {
    /// The AW5083 platen of the paper's Table 2: 0.400 × 0.015 × 0.003 m, E = 71 GPa,
    /// ρ = 2740 kg/m³, one platen.
    fn default() -> Self {
        LinkSpec {
            length: 0.400,
            youngs_modulus: 71.0e9,
            density: 2740.0,
            width: 0.015,
            thickness: 0.003,
            platens: 1,
        }
    }
}

impl LinkSpec {
    /// Bending stiffness `EI` of the equivalent link in N m² (`platens · E b h³ / 12`).
    pub fn ei(&self) -> f64 {
        f64::from(self.platens) * self.youngs_modulus * self.width * self.thickness.powi(3) / 12.0
    }

    /// Mass per unit length `ρA` of the equivalent link in kg/m (`platens · ρ b h`).
    pub fn rho_a(&self) -> f64 {
        f64::from(self.platens) * self.density * self.width * self.thickness
    }

    /// Total mass of the equivalent link in kg.
    pub fn mass(&self) -> f64 {
        self.rho_a() * self.length
    }

    /// Analytic Euler–Bernoulli clamped-free natural frequency of mode `k` (0-based, k < 3)
    /// in rad/s: `(β_k L)² √(EI / ρA L⁴)`.
    pub fn clamped_free_omega(&self, k: usize) -> f64 {
        const BETA_L: [f64; 3] = [
            1.875_104_068_711_961,
            4.694_091_132_974_175,
            7.854_757_438_237_613,
        ];
        BETA_L[k].powi(2) * (self.ei() / (self.rho_a() * self.length.powi(4))).sqrt()
    }

    fn validate(&self, prefix: &str) -> Result<(), SimError> {
        positive(&format!("{prefix}.length"), self.length)?;
        positive(&format!("{prefix}.youngs_modulus"), self.youngs_modulus)?;
        positive(&format!("{prefix}.density"), self.density)?;
        positive(&format!("{prefix}.width"), self.width)?;
        positive(&format!("{prefix}.thickness"), self.thickness)?;
        if !(1..=2).contains(&self.platens) {
            return Err(SimError::invalid(
                format!("{prefix}.platens"),
                format!("must be 1 or 2 (got {})", self.platens),
            ));
        }
        Ok(())
    }
}

/// Time stepping, discretisation and recording settings shared by every scenario (a view of the
/// scenario's `dt`, `substeps`, `nodes` and `encoder_counts_per_rev` keys).
#[derive(Clone, Debug, PartialEq)]
pub struct Numerics {
    /// Step length in s handed to rapier.
    pub dt: f64,
    /// Solver iterations per step (rapier's `num_solver_iterations`, which sub-steps the
    /// integration: the effective implicit step is `h = dt / substeps`).
    pub substeps: usize,
    /// FEM node count `n`: quantities are recorded at `x_j = j · l_T / n`, `j = 0..=n`.
    pub nodes: usize,
    /// Encoder resolution in counts per revolution for the quantised tip-slope reading.
    pub encoder_counts_per_rev: u64,
}

/// Clamped cantilever: root clamped to the fixed world at the origin, link along world +x,
/// bending in the x–z plane (gravity, when on, along −z, i.e. in the bending plane).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CantileverConfig {
    /// The link.
    pub link: LinkSpec,
    /// Number `N` of springs (mid-point lumping, docs/design.md §7).
    pub segments: usize,
    /// Simulated time in s.
    pub duration: f64,
    /// Gravity on (9.81 m/s² along −z) or off.
    pub gravity: bool,
    /// Modal damping ratio of mode 1 (stiffness-proportional damping, see crate docs).
    pub damping_ratio: f64,
    /// Recording rate in Hz (must divide `1/dt`).
    pub sample_rate: f64,
    /// Constant dead tip load in N along world +z, applied throughout.
    pub tip_load: f64,
    /// Pluck: the link starts at rest in the static shape of the (linearised) chain under this tip
    /// load along +z, in N, and is released at t = 0. 0 = start straight.
    pub initial_tip_load: f64,
    /// Step length in s handed to rapier.
    pub dt: f64,
    /// Solver iterations per step (rapier's `num_solver_iterations`, which sub-steps the
    /// integration: the effective implicit step is `h = dt / substeps`).
    pub substeps: usize,
    /// FEM node count `n`: quantities are recorded at `x_j = j · l_T / n`, `j = 0..=n`.
    pub nodes: usize,
    /// Encoder resolution in counts per revolution for the quantised tip-slope reading.
    pub encoder_counts_per_rev: u64,
}

impl Default for CantileverConfig {
    fn default() -> Self {
        CantileverConfig {
            link: LinkSpec::default(),
            segments: 20,
            duration: 1.0,
            gravity: false,
            damping_ratio: 0.0,
            sample_rate: 1000.0,
            tip_load: 0.0,
            initial_tip_load: 0.0,
            dt: 1.0e-4,
            substeps: 4,
            nodes: 3,
            encoder_counts_per_rev: 1 << 16,
        }
    }
}

/// Hub-driven link (paper Fig. 2 setting): a hub turns about world y through the origin with
/// `θ_hub(t) = amplitude · sin(2π frequency_hz t)` (right-hand about +y, so positive turns the
/// link tip toward −z); the link is clamped radially at `hub_radius`, along the hub's x axis,
/// bending in the plane of rotation (x–z). Gravity, when on, acts along −z, in that plane.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HubConfig {
    /// Radius in m from the hub axis to the link root.
    pub hub_radius: f64,
    /// Simulated time in s.
    pub duration: f64,
    /// Hub angle amplitude in rad.
    pub amplitude: f64,
    /// Hub angle frequency in Hz.
    pub frequency_hz: f64,
    /// Gravity on (9.81 m/s² along −z) or off.
    pub gravity: bool,
    /// Number `N` of springs (mid-point lumping).
    pub segments: usize,
    /// Modal damping ratio of mode 1 (clamped-free), stiffness-proportional.
    pub damping_ratio: f64,
    /// Recording rate in Hz.
    pub sample_rate: f64,
    /// The link.
    pub link: LinkSpec,
    /// Step length in s handed to rapier.
    pub dt: f64,
    /// Solver iterations per step (rapier's `num_solver_iterations`, which sub-steps the
    /// integration: the effective implicit step is `h = dt / substeps`).
    pub substeps: usize,
    /// FEM node count `n`: quantities are recorded at `x_j = j · l_T / n`, `j = 0..=n`.
    pub nodes: usize,
    /// Encoder resolution in counts per revolution for the quantised tip-slope reading.
    pub encoder_counts_per_rev: u64,
    /// How the hub's prescribed rotation is imposed (default `joint`, the Delta's mechanism).
    pub drive: HubDrive,
}

/// How the hub-driven link's prescribed rotation is simulated. Both give the same dynamics; the
/// second exists as an independent cross-check of the first.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HubDrive {
    /// A kinematic hub joint in the world frame, driven by the prescribed-motion mechanism the
    /// Delta's motors use (velocity written each step plus the inertial loads of its acceleration
    /// on every body, `crates/flexkin-sim/src/drive.rs`).
    #[default]
    Joint,
    /// The link in the hub frame: the clamp fixed, each segment loaded with the exact fictitious
    /// forces of the prescribed rotation (Euler, centrifugal, Coriolis, Euler torque) and gravity
    /// rotated into the hub frame.
    HubFrame,
}

impl Default for HubConfig {
    fn default() -> Self {
        HubConfig {
            hub_radius: 0.15,
            duration: 5.0,
            amplitude: 0.5,
            frequency_hz: 3.0,
            gravity: true,
            segments: 12,
            damping_ratio: 0.005,
            sample_rate: 1000.0,
            link: LinkSpec::default(),
            dt: 2.0e-4,
            substeps: 8,
            nodes: 3,
            encoder_counts_per_rev: 1 << 16,
            drive: HubDrive::Joint,
        }
    }
}

/// A prescribed motor angle `q_a(t)` in rad (docs/design.md §3: right-hand about the arm's y axis,
/// positive moves the elbow down; 0 = upper arm horizontal).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotorProfile {
    /// `q(t) = offset + amplitude · sin(2π frequency_hz t + phase)`.
    Sine {
        /// Constant offset in rad.
        offset: f64,
        /// Amplitude in rad.
        amplitude: f64,
        /// Frequency in Hz.
        frequency_hz: f64,
        /// Phase in rad.
        phase: f64,
    },
    /// `q(t) = angle` (held still).
    Constant {
        /// Angle in rad.
        angle: f64,
    },
}

impl MotorProfile {
    /// Angle in rad at time `t`.
    pub fn angle(&self, t: f64) -> f64 {
        match *self {
            MotorProfile::Sine {
                offset,
                amplitude,
                frequency_hz,
                phase,
            } => offset + amplitude * (std::f64::consts::TAU * frequency_hz * t + phase).sin(),
            MotorProfile::Constant { angle } => angle,
        }
    }

    /// Angular rate in rad/s at time `t`.
    pub fn rate(&self, t: f64) -> f64 {
        match *self {
            MotorProfile::Sine {
                amplitude,
                frequency_hz,
                phase,
                ..
            } => {
                let w = std::f64::consts::TAU * frequency_hz;
                amplitude * w * (w * t + phase).cos()
            }
            MotorProfile::Constant { .. } => 0.0,
        }
    }

    fn validate(&self, field: &str) -> Result<(), SimError> {
        match *self {
            MotorProfile::Sine {
                offset,
                amplitude,
                frequency_hz,
                phase,
            } => {
                finite(&format!("{field}.offset"), offset)?;
                finite(&format!("{field}.amplitude"), amplitude)?;
                non_negative(&format!("{field}.frequency_hz"), frequency_hz)?;
                finite(&format!("{field}.phase"), phase)
            }
            MotorProfile::Constant { angle } => finite(&format!("{field}.angle"), angle),
        }
    }
}

/// Geometry and rigid-body inertia of the Delta (docs/design.md §3, paper Table 1).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeltaSpec {
    /// `|a_i|`: base radius in m (motor axis distance from the base centre).
    pub base_radius: f64,
    /// `L_i`: upper arm length in m.
    pub upper_arm_length: f64,
    /// `|d_i|`: platform radius in m (platform joint distance from the TCP).
    pub platform_radius: f64,
    /// Upper arm mass in kg (centre of mass at mid-length).
    pub upper_arm_mass: f64,
    /// Upper arm principal inertia about its centre of mass, [xx, yy, zz] in the arm frame
    /// (x along the arm, y the motor axis), kg m².
    pub upper_arm_inertia: [f64; 3],
    /// Platform mass in kg.
    pub platform_mass: f64,
    /// Platform principal inertia about the TCP, [xx, yy, zz] in world axes, kg m².
    pub platform_inertia: [f64; 3],
    /// Mass in kg of each universal-joint cross (one at every elbow, one at every platform
    /// joint): rapier needs a body between the two revolute axes of a universal joint.
    pub joint_cross_mass: f64,
    /// Principal inertia (same about every axis) of each joint cross in kg m².
    pub joint_cross_inertia: f64,
}

impl Default for DeltaSpec {
    /// Omron Mini Delta (paper Table 1); joint crosses of 1 g, 1e-6 kg m² (smaller cross inertias
    /// add a fast spurious mode that does not converge in dt).
    fn default() -> Self {
        DeltaSpec {
            base_radius: 0.100,
            upper_arm_length: 0.150,
            platform_radius: 0.040,
            upper_arm_mass: 0.0365,
            upper_arm_inertia: [1.0e-6, 8.7001e-5, 8.6422e-5],
            platform_mass: 0.1278,
            platform_inertia: [4.6225e-5, 4.6225e-5, 9.1472e-5],
            joint_cross_mass: 1.0e-3,
            joint_cross_inertia: 1.0e-6,
        }
    }
}

// Built here, not in `geometry`, so that the kinematics know nothing of configs (config →
// geometry only; the validation below needs the kinematics for reachability).
impl DeltaKinematics {
    /// The rigid kinematics of the config geometry `g` with the lower link length `l_T` in m.
    pub fn new(g: &DeltaSpec, lower_arm_length: f64) -> Self {
        DeltaKinematics {
            base_radius: g.base_radius,
            upper_arm_length: g.upper_arm_length,
            lower_arm_length,
            platform_radius: g.platform_radius,
        }
    }
}

/// The flexible Delta robot (docs/design.md §3): three arms at β = 0, 2π/3, 4π/3, motor angles
/// prescribed exactly, each lower link a segmented compliant chain, the platform a free rigid
/// body joined to each link tip by a universal joint (revolute about the link's z in the arm's
/// multibody, then an impulse revolute about the arm's y axis), so that a rigid robot's platform
/// only translates.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DeltaConfig {
    /// Geometry and rigid-body inertias.
    pub geometry: DeltaSpec,
    /// The equivalent lower link (same for all three arms).
    pub link: LinkSpec,
    /// Prescribed motor angles, one per arm.
    pub motors: [MotorProfile; 3],
    /// Number `N` of springs per lower link (mid-point lumping).
    pub segments: usize,
    /// Simulated time in s.
    pub duration: f64,
    /// Gravity on (9.81 m/s² along −z) or off.
    pub gravity: bool,
    /// Stiffness-proportional damping stated as the damping ratio it gives the link's clamped-free
    /// mode 1 (any mode of frequency ω gets `ζ = damping_ratio · ω / ω_1,cf`).
    pub damping_ratio: f64,
    /// Recording rate in Hz.
    pub sample_rate: f64,
    /// Impulse-joint (loop-closure) solver iterations per substep (rapier's
    /// `num_internal_pgs_iterations`): 1 leaves ≈ 1e-4 rad axis misalignment at the platform
    /// joints, 8 ≈ 1e-5 rad at no measurable cost (the multibody solve dominates).
    pub pgs_iterations: usize,
    /// Which model integrates the run: `rapier` (the reference, default) or `reduced` (the
    /// reduced-order model of `crates/flexkin-sim/src/reduced/`: modal links, exact closure).
    pub backend: DeltaBackend,
    /// Reduced backend only: modes per link (1 ≤ m ≤ `segments`).
    pub reduced_modes: usize,
    /// Reduced backend only: the RK4 step in s (`1/(reduced_dt · sample_rate)` must be whole;
    /// default 5e-4 s, inside RK4's stability limit for up to 4 modes and converged to 0.003 %,
    /// crates/flexkin-sim/README.md; a step beyond the limit is refused).
    pub reduced_dt: f64,
    /// Start with the rigid-kinematics velocities of the prescribed motion (true) or at rest
    /// (false; the motors then jerk to their initial rate).
    pub consistent_initial_velocity: bool,
    /// Step length in s handed to rapier.
    pub dt: f64,
    /// Solver iterations per step (rapier's `num_solver_iterations`, which sub-steps the
    /// integration: the effective implicit step is `h = dt / substeps`).
    pub substeps: usize,
    /// FEM node count `n`: quantities are recorded at `x_j = j · l_T / n`, `j = 0..=n`.
    pub nodes: usize,
    /// Encoder resolution in counts per revolution for the quantised tip-slope reading.
    pub encoder_counts_per_rev: u64,
}

/// The model behind a Delta run. Both record the same columns.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DeltaBackend {
    /// rapier multibodies with segmented links (the reference).
    #[default]
    Rapier,
    /// The reduced-order model: each link's chain angles restricted to its lowest clamped
    /// modes, the loop closed exactly, Lagrange's equations in the modal coordinates, RK4.
    Reduced,
}

/// The paper's excitation (docs/design.md §2, eq. 40 reading): `q_a,k(t) = 0.5 sin(2π f_k t)` rad,
/// f = 3, 2.25, 3.6 Hz.
pub fn paper_motors() -> [MotorProfile; 3] {
    let m = |f: f64| MotorProfile::Sine {
        offset: 0.0,
        amplitude: 0.5,
        frequency_hz: f,
        phase: 0.0,
    };
    [m(3.0), m(2.25), m(3.6)]
}

impl Default for DeltaConfig {
    fn default() -> Self {
        DeltaConfig {
            geometry: DeltaSpec::default(),
            link: LinkSpec::default(),
            motors: paper_motors(),
            segments: 12,
            duration: 5.0,
            gravity: true,
            damping_ratio: 0.005,
            sample_rate: 1000.0,
            consistent_initial_velocity: true,
            pgs_iterations: 8,
            backend: DeltaBackend::Rapier,
            reduced_modes: 3,
            reduced_dt: 1.0e-4,
            dt: 2.0e-4,
            substeps: 8,
            nodes: 3,
            encoder_counts_per_rev: 1 << 16,
        }
    }
}

macro_rules! numerics_view {
    ($t:ty) => {
        impl $t {
            /// The step, sub-step, node and encoder settings of this scenario.
            pub fn numerics(&self) -> Numerics {
                Numerics {
                    dt: self.dt,
                    substeps: self.substeps,
                    nodes: self.nodes,
                    encoder_counts_per_rev: self.encoder_counts_per_rev,
                }
            }
        }
    };
}
numerics_view!(CantileverConfig);
numerics_view!(HubConfig);
numerics_view!(DeltaConfig);

impl Config {
    /// The paper preset: the Delta of docs/design.md §3 under the eq. 40 excitation, 0–5 s, default
    /// numerics.
    pub fn paper() -> Self {
        Config::Delta(DeltaConfig::default())
    }

    /// Parses a TOML document (unknown keys rejected). Does not validate; see [`Config::validate`].
    pub fn from_toml_str(s: &str) -> Result<Self, SimError> {
        toml::from_str(s).map_err(|e| SimError::Parse(e.to_string()))
    }

    /// Parses a JSON document (unknown keys rejected). Does not validate.
    pub fn from_json_str(s: &str) -> Result<Self, SimError> {
        serde_json::from_str(s).map_err(|e| SimError::Parse(e.to_string()))
    }

    /// Reads a config file: `.json` is parsed as JSON, anything else as TOML.
    pub fn from_path(path: &std::path::Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path).map_err(|e| SimError::io(path, e))?;
        if path.extension().and_then(|e| e.to_str()) == Some("json") {
            Self::from_json_str(&text)
        } else {
            Self::from_toml_str(&text)
        }
    }

    /// The scenario name as written in the `scenario` key.
    pub fn scenario(&self) -> &'static str {
        match self {
            Config::Cantilever(_) => "cantilever",
            Config::Hub(_) => "hub",
            Config::Delta(_) => "delta",
        }
    }

    /// Checks every parameter (finite, positive where it must be, consistent step/sample rates,
    /// reachable initial Delta pose). The error names the offending field.
    pub fn validate(&self) -> Result<(), SimError> {
        match self {
            Config::Cantilever(c) => {
                c.link.validate("link")?;
                common(
                    c.segments,
                    c.duration,
                    c.damping_ratio,
                    c.sample_rate,
                    &c.numerics(),
                )?;
                finite("tip_load", c.tip_load)?;
                finite("initial_tip_load", c.initial_tip_load)
            }
            Config::Hub(c) => {
                c.link.validate("link")?;
                common(
                    c.segments,
                    c.duration,
                    c.damping_ratio,
                    c.sample_rate,
                    &c.numerics(),
                )?;
                non_negative("hub_radius", c.hub_radius)?;
                finite("amplitude", c.amplitude)?;
                non_negative("frequency_hz", c.frequency_hz)
            }
            Config::Delta(c) => {
                c.link.validate("link")?;
                common(
                    c.segments,
                    c.duration,
                    c.damping_ratio,
                    c.sample_rate,
                    &c.numerics(),
                )?;
                let g = &c.geometry;
                if c.pgs_iterations == 0 {
                    return Err(SimError::invalid("pgs_iterations", "must be ≥ 1 (got 0)"));
                }
                if c.reduced_modes == 0 || c.reduced_modes > c.segments {
                    return Err(SimError::invalid(
                        "reduced_modes",
                        format!(
                            "must be between 1 and segments = {} (got {})",
                            c.segments, c.reduced_modes
                        ),
                    ));
                }
                positive("reduced_dt", c.reduced_dt)?;
                // The reduced backend's work: RK4 steps times its modal coordinates.
                let work = c.duration / c.reduced_dt * (3 * c.reduced_modes) as f64;
                if c.backend == DeltaBackend::Reduced && work > MAX_REDUCED_WORK {
                    return Err(SimError::invalid(
                        "reduced_dt",
                        format!(
                            "duration / reduced_dt · 3 · reduced_modes = {work:.3e}, at most \
                             {MAX_REDUCED_WORK:.0e} allowed (shorten duration, raise reduced_dt or \
                             lower reduced_modes)"
                        ),
                    ));
                }
                if c.backend == DeltaBackend::Reduced {
                    let per = 1.0 / (c.reduced_dt * c.sample_rate);
                    if (per - per.round()).abs() > 1e-9 * per || per.round() < 1.0 {
                        return Err(SimError::invalid(
                            "reduced_dt",
                            format!(
                                "1/(reduced_dt · sample_rate) must be a whole number ≥ 1 (got {per})"
                            ),
                        ));
                    }
                }
                positive("geometry.base_radius", g.base_radius)?;
                positive("geometry.upper_arm_length", g.upper_arm_length)?;
                non_negative("geometry.platform_radius", g.platform_radius)?;
                positive("geometry.upper_arm_mass", g.upper_arm_mass)?;
                positive("geometry.platform_mass", g.platform_mass)?;
                positive("geometry.joint_cross_mass", g.joint_cross_mass)?;
                positive("geometry.joint_cross_inertia", g.joint_cross_inertia)?;
                for (i, v) in g.upper_arm_inertia.iter().enumerate() {
                    positive(&format!("geometry.upper_arm_inertia[{i}]"), *v)?;
                }
                for (i, v) in g.platform_inertia.iter().enumerate() {
                    positive(&format!("geometry.platform_inertia[{i}]"), *v)?;
                }
                for (i, m) in c.motors.iter().enumerate() {
                    m.validate(&format!("motors[{i}]"))?;
                }
                let q0 = [
                    c.motors[0].angle(0.0),
                    c.motors[1].angle(0.0),
                    c.motors[2].angle(0.0),
                ];
                DeltaKinematics::new(g, c.link.length)
                    .inverse_passive(q0)
                    .map(|_| ())
            }
        }
    }
}

fn common(
    segments: usize,
    duration: f64,
    damping_ratio: f64,
    sample_rate: f64,
    n: &Numerics,
) -> Result<(), SimError> {
    if segments == 0 {
        return Err(SimError::invalid("segments", "must be ≥ 1 (got 0)"));
    }
    if segments > 400 {
        return Err(SimError::invalid(
            "segments",
            format!("must be ≤ 400 (got {segments}); the multibody cost grows ≈ N^2.7"),
        ));
    }
    positive("duration", duration)?;
    non_negative("damping_ratio", damping_ratio)?;
    positive("dt", n.dt)?;
    positive("sample_rate", sample_rate)?;
    if n.substeps == 0 {
        return Err(SimError::invalid("substeps", "must be ≥ 1 (got 0)"));
    }
    if n.nodes == 0 {
        return Err(SimError::invalid("nodes", "must be ≥ 1 (got 0)"));
    }
    if n.encoder_counts_per_rev == 0 {
        return Err(SimError::invalid(
            "encoder_counts_per_rev",
            "must be ≥ 1 (got 0)",
        ));
    }
    let ratio = 1.0 / (n.dt * sample_rate);
    if ratio < 1.0 - 1e-9 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
        return Err(SimError::invalid(
            "sample_rate",
            format!(
                "1 / (dt · sample_rate) must be a whole number ≥ 1 (dt = {} s, sample_rate = {} Hz give {ratio})",
                n.dt, sample_rate
            ),
        ));
    }
    if duration / n.dt > 1.0e9 {
        return Err(SimError::invalid("dt", "more than 1e9 steps requested"));
    }
    work_caps(duration, sample_rate, n)
}

/// Most solver iterations per step a config may ask for.
pub const MAX_SUBSTEPS: usize = 1000;
/// Most recording nodes per link a config may ask for.
pub const MAX_NODES: usize = 1000;
/// Most reduced-backend work (`duration / reduced_dt · 3 · reduced_modes`, RK4 steps times modal
/// coordinates) a run may ask for: 1e7, 20 times the 5 s paper preset with the defaults.
pub const MAX_REDUCED_WORK: f64 = 1.0e7;
/// Most integration sub-steps (`duration / dt · substeps`) a run may ask for: 1e7, 50 times the
/// paper preset's 2e5 and 30 times the 32-substep, 2 s convergence run (3.2e5, 89 s of wall
/// time): about half an hour at most. A run reports progress, and Python checks for Ctrl-C, about
/// 200 times, so at worst every ~10 s.
pub const MAX_SUBSTEP_WORK: f64 = 1.0e7;
/// Most recorded values (`samples · columns`) a run may ask for: 5e7, 400 MB as `f64` (about
/// 1.2 GB of CSV).
pub const MAX_RECORDED_VALUES: f64 = 5.0e7;

/// The caps on the work and memory a config asks for.
fn work_caps(duration: f64, sample_rate: f64, n: &Numerics) -> Result<(), SimError> {
    if n.substeps > MAX_SUBSTEPS {
        return Err(SimError::invalid(
            "substeps",
            format!("must be ≤ {MAX_SUBSTEPS} (got {})", n.substeps),
        ));
    }
    if n.nodes > MAX_NODES {
        return Err(SimError::invalid(
            "nodes",
            format!("must be ≤ {MAX_NODES} (got {})", n.nodes),
        ));
    }
    let work = duration / n.dt * n.substeps as f64;
    if work > MAX_SUBSTEP_WORK {
        return Err(SimError::invalid(
            "substeps",
            format!(
                "duration / dt · substeps = {work:.3e} integration sub-steps requested, at most \
                 {MAX_SUBSTEP_WORK:.0e} allowed (shorten duration, raise dt or lower substeps)"
            ),
        ));
    }
    // Per node and link: 4 quantities with rate and acceleration; 3 links at most (the Delta);
    // ~40 further columns (time, TCP, motors, tips).
    let samples = duration * sample_rate + 1.0;
    let columns = 3.0 * (12.0 * (n.nodes as f64 + 1.0) + 24.0) + 40.0;
    let values = samples * columns;
    if values > MAX_RECORDED_VALUES {
        return Err(SimError::invalid(
            "nodes",
            format!(
                "the record would hold ~{values:.3e} values ({:.2} GB as f64; {samples:.0} samples \
                 of ~{columns:.0} columns), at most {MAX_RECORDED_VALUES:.0e} allowed (fewer nodes, \
                 a lower sample_rate or a shorter duration)",
                values * 8.0 / 1e9
            ),
        ));
    }
    Ok(())
}

pub(crate) fn finite(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SimError::invalid(
            field,
            format!("must be finite (got {v})"),
        ))
    }
}

pub(crate) fn positive(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            field,
            format!("must be finite and > 0 (got {v})"),
        ))
    }
}

pub(crate) fn non_negative(field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::invalid(
            field,
            format!("must be finite and ≥ 0 (got {v})"),
        ))
    }
}
