//! The schema of `summary.json` ([`SCHEMA`]): one typed [`Summary`], filled by the studies through
//! [`Part`]s. Pure data: every type here is what a study produces and the file records; the
//! numbers are computed in `flexkin_eval::evaluation`, `flexkin_eval::closed_loop` and `crate::studies`.
//!
//! A study that was not requested (`--only`) or failed leaves its key `null`; `studies` lists the
//! ones that ran and `failures` says why a requested part is missing. The README's "summary.json"
//! paragraph documents the keys.

use flexkin_sim::HubConfig;
use serde::Serialize;

use crate::plan::Options;
use flexkin_eval::closed_loop::VariantErrors;
use flexkin_eval::evaluation::{
    DeltaEvaluation, KinematicFloor, LinkErrors, LinkModelChoice, TcpErrors,
};

/// The schema version written in `summary.json`'s `schema`. Version 2 (typed summary): adds
/// `studies`; every study key may be `null` (not requested, or failed: see `failures`);
/// `settings.reference` and `settings.estimator` are `null` when the headline run was not made.
/// Version 3: adds `sensor_guide`; the closed-loop variants include A'1.
pub const SCHEMA: &str = "flexkin.reproduce/3";

/// The whole `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// [`SCHEMA`].
    pub schema: &'static str,
    /// The studies that ran, in report order.
    pub studies: Vec<&'static str>,
    /// The paper's reported errors (§4, docs/design.md §5).
    pub paper: PaperValues,
    /// The options and the reference's settings.
    pub settings: Settings,
    /// The paper's sensor on the headline run (gravity on).
    pub headline: Option<DeltaEvaluation>,
    /// The TCP error of the kinematics alone on the headline run.
    pub kinematics: Option<KinematicFloor>,
    /// The paper's sensor with gravity off.
    pub gravity_off: Option<GravityOffPart>,
    /// The reference's d'Alembert quasi-static self-check.
    pub quasi_static_check: Option<QuasiStaticPart>,
    /// The closed-loop sensor, gravity on and off.
    pub closed_loop: Option<ClosedLoopPart>,
    /// Which sensors the Delta needs: every variant, exact and real-time inputs.
    pub sensor_guide: Option<SensorGuidePart>,
    /// The closed-loop sensor under model mismatch.
    pub mismatch: Option<MismatchPart>,
    /// Boundary conditions and tip mass of the sensor's model.
    pub bc_study: Option<BcPart>,
    /// The hub-driven link, gravity on and off.
    pub hub: Option<Vec<HubRow>>,
    /// Real encoders on the tip slope.
    pub encoders: Option<Vec<EncoderRow>>,
    /// The amplitude × frequency sweep.
    pub sweep: Option<Vec<SweepRow>>,
    /// Sweep points with no reference record because the simulation stopped at the loop's
    /// constraint singularity (the reduced backend; rapier runs on and its rows are flagged
    /// [`SweepRow::reference_valid`] `false` instead).
    pub sweep_singular: Option<Vec<SweepSingular>>,
    /// Named partial failures (empty when every requested study ran).
    pub failures: Vec<String>,
    /// Wall time of the run, s.
    pub wall_time_s: WallTime,
}

/// One study's contribution to the [`Summary`].
// A handful of parts per run, each moved once into the summary: their size does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum Part {
    /// `headline`.
    Headline(DeltaEvaluation),
    /// `kinematics`.
    Kinematics(KinematicFloor),
    /// `settings.reference` (the headline record's metadata) and `settings.estimator`.
    Reference(serde_json::Value, EstimatorSettings),
    /// `gravity_off`.
    GravityOff(GravityOffPart),
    /// `quasi_static_check`.
    QuasiStatic(QuasiStaticPart),
    /// `closed_loop`.
    ClosedLoop(ClosedLoopPart),
    /// `sensor_guide`.
    SensorGuide(SensorGuidePart),
    /// `mismatch`.
    Mismatch(MismatchPart),
    /// `bc_study`.
    Bc(BcPart),
    /// `hub`.
    Hub(Vec<HubRow>),
    /// `encoders`.
    Encoders(Vec<EncoderRow>),
    /// `sweep`.
    Sweep(Vec<SweepRow>, Vec<SweepSingular>),
}

impl Summary {
    /// An empty summary of a run with `opts` (every study key `null`).
    pub fn new(opts: &Options) -> Self {
        Summary {
            schema: SCHEMA,
            studies: vec![],
            paper: PaperValues::paper(),
            settings: Settings {
                options: opts.clone(),
                reference: None,
                excitation: EXCITATION.into(),
                estimator: None,
            },
            headline: None,
            kinematics: None,
            gravity_off: None,
            quasi_static_check: None,
            closed_loop: None,
            sensor_guide: None,
            mismatch: None,
            bc_study: None,
            hub: None,
            encoders: None,
            sweep: None,
            sweep_singular: None,
            failures: vec![],
            wall_time_s: WallTime::default(),
        }
    }

    /// Puts `part` under its key.
    pub fn set(&mut self, part: Part) {
        match part {
            Part::Headline(v) => self.headline = Some(v),
            Part::Kinematics(v) => self.kinematics = Some(v),
            Part::Reference(meta, est) => {
                self.settings.reference = Some(meta);
                self.settings.estimator = Some(est);
            }
            Part::GravityOff(v) => self.gravity_off = Some(v),
            Part::QuasiStatic(v) => self.quasi_static_check = Some(v),
            Part::ClosedLoop(v) => self.closed_loop = Some(v),
            Part::SensorGuide(v) => self.sensor_guide = Some(v),
            Part::Mismatch(v) => self.mismatch = Some(v),
            Part::Bc(v) => self.bc_study = Some(v),
            Part::Hub(v) => self.hub = Some(v),
            Part::Encoders(v) => self.encoders = Some(v),
            Part::Sweep(v, singular) => {
                self.sweep = Some(v);
                self.sweep_singular = Some(singular);
            }
        }
    }
}

/// The excitation, in words (docs/design.md §2).
pub const EXCITATION: &str =
    "eq. 40 read as q_a,k = 0.5 sin(2π f_k t), f = 3, 2.25, 3.6 Hz (docs/design.md §2)";

/// One of the paper's reported errors: relative (of max |truth| or of range) and absolute.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Claim {
    /// Relative error, fraction.
    pub relative_error: f64,
    /// Largest absolute error, SI unit of the quantity.
    pub max_abs_error: f64,
}

/// The paper's TCP claims per axis.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PaperTcp {
    /// x, m.
    pub x: Claim,
    /// y, m.
    pub y: Claim,
    /// z, m.
    pub z: Claim,
}

/// The paper's reported errors (§4, docs/design.md §5).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct PaperValues {
    /// Tip deflection, m.
    pub tip_deflection: Claim,
    /// Tip deflection rate, m/s.
    pub tip_deflection_rate: Claim,
    /// Tip deflection acceleration, m/s².
    pub tip_deflection_acc: Claim,
    /// TCP per axis, m.
    pub tcp: PaperTcp,
}

impl PaperValues {
    /// The values of the paper's §4.
    pub fn paper() -> Self {
        let c = |relative_error, max_abs_error| Claim {
            relative_error,
            max_abs_error,
        };
        PaperValues {
            tip_deflection: c(0.02, 1e-4),
            tip_deflection_rate: c(0.06, 3e-3),
            tip_deflection_acc: c(0.13, 0.2),
            tcp: PaperTcp {
                x: c(3e-4, 1e-4),
                y: c(2e-4, 5e-5),
                z: c(7e-5, 1.5e-5),
            },
        }
    }
}

/// `settings`.
#[derive(Clone, Debug, Serialize)]
pub struct Settings {
    /// The options of the run.
    pub options: Options,
    /// The headline record's metadata (every simulator setting and derived quantity).
    pub reference: Option<serde_json::Value>,
    /// The excitation, in words.
    pub excitation: String,
    /// The headline's sensor.
    pub estimator: Option<EstimatorSettings>,
}

/// `settings.estimator`: the paper's sensor as built.
#[derive(Clone, Debug, Serialize)]
pub struct EstimatorSettings {
    /// The link model.
    pub model: LinkModelChoice,
    /// Tip gain, m/rad.
    pub gain_m_per_rad: f64,
    /// First flexible frequency of the model, Hz.
    pub f1_hz: f64,
    /// What the sensor reads, in words.
    pub input: String,
}

/// `gravity_off`.
#[derive(Clone, Debug, Serialize)]
pub struct GravityOffPart {
    /// The paper's sensor.
    pub evaluation: DeltaEvaluation,
    /// The kinematics alone.
    pub kinematics: KinematicFloor,
}

/// `quasi_static_check`.
#[derive(Clone, Debug, Serialize)]
pub struct QuasiStaticPart {
    /// How the check is made.
    pub settings: QuasiStaticSettings,
    /// On the headline run.
    pub gravity_on: Option<QuasiStaticRun>,
    /// On the gravity-off run.
    pub gravity_off: Option<QuasiStaticRun>,
}

/// `quasi_static_check.settings`.
#[derive(Clone, Debug, Serialize)]
pub struct QuasiStaticSettings {
    /// Instants of the check, s.
    pub instants_s: Vec<f64>,
    /// The bound on low-passed dynamic / quasi-static.
    pub bound: [f64; 2],
    /// Low-pass cutoff, Hz.
    pub cutoff_hz: f64,
    /// Smallest quasi-static tip deflection rated, m.
    pub min_deflection_m: f64,
    /// Settling time of the quasi-static solve, s.
    pub settle_s: f64,
    /// Damping ratio while settling.
    pub settle_damping_ratio: f64,
    /// Step of the central differences of the rigid motion, s.
    pub difference_step_s: f64,
    /// The method, in words.
    pub method: String,
}

/// One run's quasi-static check.
#[derive(Clone, Debug, Serialize)]
pub struct QuasiStaticRun {
    /// Per instant.
    pub rows: Vec<QuasiStaticInstant>,
    /// Smallest and largest rated ratio.
    pub ratio_range: Option<[f64; 2]>,
    /// Every rated ratio within the bound.
    pub within_bound: bool,
}

/// One instant of the quasi-static check (per link 1–3).
#[derive(Clone, Debug, Serialize)]
pub struct QuasiStaticInstant {
    /// Instant, s.
    pub t: f64,
    /// Quasi-static tip deflection, m.
    pub quasi_static_tip_deflection: Vec<f64>,
    /// Dynamic tip deflection low-passed, m.
    pub dynamic_lowpassed_tip_deflection: Vec<f64>,
    /// Their ratio where the quasi-static deflection is rated.
    pub ratio: Vec<Option<f64>>,
    /// Quasi-static TCP, m (world frame).
    pub quasi_static_tcp: [f64; 3],
    /// Quasi-static platform rotation, rad.
    pub quasi_static_platform_rotation: f64,
    /// Drift of the settled solution, m.
    pub drift: f64,
}

/// `sensor_guide`.
#[derive(Clone, Debug, Serialize)]
pub struct SensorGuidePart {
    /// The link errors a row must meet (the paper's, [`PaperValues`]).
    pub targets: PaperValues,
    /// Per variant × inputs × gravity setting.
    pub rows: Vec<GuideRow>,
    /// The recommendation in plain words (also in the report).
    pub recommendation: String,
}

/// One row of the sensor guide: a closed-loop variant on one kind of input and one run.
#[derive(Clone, Debug, Serialize)]
pub struct GuideRow {
    /// The variant's label (A1, A'1, B1, B2, C1, D1, D2, E1).
    pub variant: &'static str,
    /// `exact`, `2^20, real time`, `2^16, real time` (differentiated readings) or `2^20, real
    /// time, observer`, `2^16, real time, observer` (the observer in the loop).
    pub inputs: &'static str,
    /// Encoder counts per revolution on every joint (`null`: exact readings).
    pub counts_per_rev: Option<u64>,
    /// The headline run (true) or the gravity-off run (false).
    pub gravity: bool,
    /// Worst link's tip-deflection max |error| / max |truth| (docs/design.md §5), fraction.
    pub tip_deflection_rel: f64,
    /// Worst link's tip-deflection-rate relative error, fraction.
    pub tip_deflection_rate_rel: f64,
    /// Worst link's tip-deflection-acceleration relative error, fraction.
    pub tip_deflection_acc_rel: f64,
    /// TCP relative error per axis x, y, z (max |error| / range), fraction.
    pub tcp_rel: [f64; 3],
    /// What must be mounted on the robot, in words.
    pub sensors: &'static str,
    /// Encoders needed (`null` for C1: no encoder reads its input).
    pub encoders: Option<usize>,
    /// Whether a platform IMU (3-axis gyroscope) is needed too (D, E); in real time its
    /// attitude is integrated from a gyro of 0.01 °/s/√Hz and 0.05 °/s bias calibrated at rest.
    pub imu: bool,
    /// Mean wall time per cycle in this run, s (not a benchmark).
    pub wall_time_per_cycle_s: f64,
    /// Samples whose estimate was held (the sensor could not solve them).
    pub held_samples: usize,
    /// Fraction of the samples held or flagged ill-conditioned: where the sensor says it cannot
    /// see (E and D2 near the robot's axis, where bending does not tilt the platform).
    pub flagged_fraction: f64,
    /// Worst link's tip deflection / rate / acceleration relative error over the samples the
    /// sensor vouches for (not held, not flagged), normalised as the full-run errors, fraction.
    pub unflagged_rel: [f64; 3],
}

/// `closed_loop`.
#[derive(Clone, Debug, Serialize)]
pub struct ClosedLoopPart {
    /// On the headline run.
    pub gravity_on: Option<ClosedLoopRun>,
    /// On the gravity-off run.
    pub gravity_off: Option<ClosedLoopRun>,
}

/// The closed-loop sensor on one run.
#[derive(Clone, Debug, Serialize)]
pub struct ClosedLoopRun {
    /// Exact joint angles, rates and accelerations, per variant.
    pub exact: Vec<VariantErrors>,
    /// A1 with B2's second-mode part removed (an attribution, not a sensor).
    pub a1_without_mode_2: VariantErrors,
    /// Per encoder resolution and differentiator setting.
    pub encoders: Vec<ClosedLoopEncoderRow>,
}

/// The closed-loop sensor from quantised encoders.
#[derive(Clone, Debug, Serialize)]
pub struct ClosedLoopEncoderRow {
    /// Counts per revolution of every joint encoder.
    pub counts_per_rev: u64,
    /// The differentiator's lag, samples.
    pub lag_samples: usize,
    /// Compared with the truth at the filter's time stamp (else: now).
    pub aligned: bool,
    /// The differentiator's delay, s.
    pub delay_s: f64,
    /// Per variant.
    pub variants: Vec<VariantErrors>,
}

/// One mismatch case: how the reference robot differs from the sensor's model.
#[derive(Clone, Debug, Serialize)]
pub struct MismatchCase {
    /// Short label, e.g. `EI +10 %`.
    pub label: String,
    /// What differs, in words.
    pub description: String,
    /// Encoder zero offset added to every reading, rad (0 for the robot cases).
    pub encoder_offset_rad: f64,
}

/// One mismatch row: a case and every variant's errors on it.
#[derive(Clone, Debug, Serialize)]
pub struct MismatchRow {
    /// The case.
    pub case: MismatchCase,
    /// Per variant (A1, B1, B2, C1).
    pub variants: Vec<VariantErrors>,
}

/// `mismatch`.
#[derive(Clone, Debug, Serialize)]
pub struct MismatchPart {
    /// Simulated duration of each case, s.
    pub duration_s: f64,
    /// What the sensor reads, in words.
    pub inputs: String,
    /// Nominal first, then the robot cases, then the encoder offsets.
    pub rows: Vec<MismatchRow>,
    /// Cases whose run failed.
    pub failures: Vec<String>,
}

/// `bc_study`.
#[derive(Clone, Debug, Serialize)]
pub struct BcPart {
    /// Per boundary-condition set, without and with the tip mass.
    pub rows: Vec<DeltaEvaluation>,
    /// The model with the smallest worst-link tip-deflection error.
    pub best_model: Option<String>,
    /// The least-squares gain fitted to the truth per link, m/rad.
    pub fitted_gain: Vec<f64>,
    /// The errors of the fitted gains.
    pub fitted_gain_errors: Vec<LinkErrors>,
}

/// One hub-driven run.
#[derive(Clone, Debug, Serialize)]
pub struct HubRow {
    /// Its config.
    pub config: HubConfig,
    /// The paper sensor's gain, m/rad.
    pub gain: f64,
    /// Its errors.
    pub link: LinkErrors,
}

/// The differentiator of the encoder study.
#[derive(Clone, Debug, Serialize)]
pub struct DifferentiatorSettings {
    /// `savitzky-golay`.
    pub kind: String,
    /// Window, samples.
    pub window: usize,
    /// Polynomial order.
    pub order: usize,
    /// Lag, samples.
    pub lag: usize,
    /// Delay, s.
    pub delay_s: f64,
}

/// One encoder resolution on the headline run.
#[derive(Clone, Debug, Serialize)]
pub struct EncoderRow {
    /// Counts per revolution.
    pub counts_per_rev: u64,
    /// The differentiator.
    pub differentiator: DifferentiatorSettings,
    /// Per link, against the truth now.
    pub real_time: Vec<LinkErrors>,
    /// Per link, against the truth at the filter's time stamp.
    pub aligned: Vec<LinkErrors>,
    /// Per link, the encoder's own share (against the ideal-input estimate, aligned).
    pub encoder_share_aligned: Vec<LinkErrors>,
    /// TCP from the quantised deflections.
    pub tcp: TcpErrors,
}

/// One sweep point (worst link).
#[derive(Clone, Debug, Serialize)]
pub struct SweepRow {
    /// Amplitude, rad.
    pub amplitude: f64,
    /// Motor-1 frequency, Hz.
    pub frequency_hz: f64,
    /// Over the model's first frequency.
    pub f_over_f1: f64,
    /// Worst-link tip-deflection relative error.
    pub tip_deflection: f64,
    /// Worst-link rate relative error.
    pub tip_deflection_rate: f64,
    /// Worst-link acceleration relative error.
    pub tip_deflection_acc: f64,
    /// Worst TCP axis relative error.
    pub tcp: f64,
    /// Per link.
    pub links: Vec<LinkErrors>,
    /// TCP per axis.
    pub tcp_axes: TcpErrors,
    /// Largest platform rotation of the reference run, rad (`None` if its record has no such
    /// column).
    pub max_platform_rotation_rad: Option<f64>,
    /// Whether the reference stayed near its working pose (peak platform rotation at most
    /// `flexkin_eval::evaluation::TURNED_OVER_RAD`). When false the run passed the loop's constraint
    /// singularity and its platform turned over: the errors above are not a measurement of the
    /// sensor, and the row is left out of the plots.
    pub reference_valid: bool,
}

/// A sweep point whose simulation stopped at the loop's constraint singularity.
#[derive(Clone, Debug, Serialize)]
pub struct SweepSingular {
    /// Amplitude, rad.
    pub amplitude: f64,
    /// Motor-1 frequency, Hz.
    pub frequency_hz: f64,
    /// The simulator's words (time, conditioning, platform tilt).
    pub reason: String,
}

/// `wall_time_s`.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct WallTime {
    /// The simulations, s.
    pub simulations: f64,
    /// The whole run, s.
    pub total: f64,
}
