//! The closed-loop sensor evaluated on records: every sensing arrangement and link model of
//! [`flexkin::closed_loop`] evaluated on a reference Delta record, from the joint angles the
//! simulator records (`l{i}_motor_angle`, `l{i}_platform_joint_y`, `l{i}_elbow_q_na`,
//! `l{i}_tip_slope`, each with `_rate` and `_acc`) and the platform IMU (`platform_rot_*` with
//! its rates for exact inputs, `imu_gyro_*` through a gyroscope model otherwise), exact or through
//! quantised encoders and the Savitzky–Golay differentiator.

// Index loops read parallel per-link arrays.
#![allow(clippy::needless_range_loop)]

use flexkin::closed_loop::{
    Arrangement, JointReadings, LinkShape, LoopError, LoopEstimate, LoopObserver, LoopSensor,
    SampleStatus, amplitude_variances,
};
use flexkin::encoder::ModeObserver;
use flexkin::encoder::{Encoder, EncoderChannel, SavitzkyGolay};
use flexkin::imu::{Gyro, GyroAttitude, ImuChannel, ImuSample};
use flexkin_sim::{DeltaConfig, Record};
use serde::Serialize;

use crate::evaluation::{LinkErrors, StudyError, kinematics_for, link_errors};
use crate::metrics::{AxisError, axis_error};

/// One variant of the closed-loop sensor: arrangement and number of pinned-pinned modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct Variant {
    /// Short label (A1, A'1, B1, B2, C1, D1, D2, E1).
    pub label: &'static str,
    /// Arrangement A, A′, B, C, D or E (docs/design.md §4).
    #[serde(skip)]
    pub arrangement: Arrangement,
    /// What is measured, in words.
    pub measured: &'static str,
    /// Pinned-pinned modes per link.
    pub modes: usize,
}

/// The variants `reproduce` evaluates: the single-encoder arrangements (A, A′) first, the
/// platform-IMU ones (D, E) last.
pub const VARIANTS: [Variant; 8] = [
    Variant {
        label: "A1",
        arrangement: Arrangement::PlatformJoint,
        measured: "platform-joint encoder φ_i (one per link)",
        modes: 1,
    },
    Variant {
        label: "A'1",
        arrangement: Arrangement::Elbow,
        measured: "elbow encoder q_na,i (one per link)",
        modes: 1,
    },
    Variant {
        label: "B1",
        arrangement: Arrangement::PlatformAndElbow,
        measured: "platform-joint φ_i and elbow q_na,i encoders, least squares",
        modes: 1,
    },
    Variant {
        label: "B2",
        arrangement: Arrangement::PlatformAndElbow,
        measured: "platform-joint φ_i and elbow q_na,i encoders",
        modes: 2,
    },
    Variant {
        label: "C1",
        arrangement: Arrangement::RootTangentSlope,
        measured: "root-tangent tip slope θ_i (the paper's idealised input)",
        modes: 1,
    },
    Variant {
        label: "D1",
        arrangement: Arrangement::PlatformJointAndImu,
        measured: "platform-joint encoder φ_i (one per link) and the platform IMU's attitude, least squares",
        modes: 1,
    },
    Variant {
        label: "D2",
        arrangement: Arrangement::PlatformJointAndImu,
        measured: "platform-joint encoder φ_i (one per link) and the platform IMU's attitude",
        modes: 2,
    },
    Variant {
        label: "E1",
        arrangement: Arrangement::Imu,
        measured: "the platform IMU's attitude only (motor encoders, no passive-joint encoder)",
        modes: 1,
    },
];

/// The platform IMU's gyroscope in the real-time inputs: rate noise density, rad/s/√Hz (a
/// mid-range MEMS part, 0.01 °/s/√Hz).
pub const GYRO_NOISE_DENSITY: f64 = 0.01 * std::f64::consts::PI / 180.0;

/// The gyroscope's constant bias per axis, rad/s (0.05 °/s, signs mixed).
pub const GYRO_BIAS: [f64; 3] = [
    0.05 * std::f64::consts::PI / 180.0,
    -0.05 * std::f64::consts::PI / 180.0,
    0.05 * std::f64::consts::PI / 180.0,
];

/// Seconds of gyro samples at standstill before the run from which the bias is calibrated
/// ([`GyroAttitude::calibrate_at_rest`]): the residual bias is `N/√T` ≈ 0.003 °/s, so the
/// attitude drifts by ≈ 0.3 mrad over the 5 s run.
pub const GYRO_CALIBRATION_S: f64 = 10.0;

/// Seed of the gyroscope's noise.
pub const GYRO_SEED: u64 = 0x1a2b_3c4d;

/// The IMU channel of the real-time inputs for every sample of `rec` at `sample_rate`: the
/// recorded body rate (`imu_gyro_*`) read by a [`Gyro`] ([`GYRO_NOISE_DENSITY`], [`GYRO_BIAS`]),
/// the bias calibrated on [`GYRO_CALIBRATION_S`] of standstill first, the attitude integrated
/// from the rigid start (zero rotation, as the reference starts) by an [`ImuChannel`].
pub fn imu_samples(rec: &Record, sample_rate: f64) -> Result<Vec<ImuSample>, StudyError> {
    let e = |x: flexkin::imu::ImuError| StudyError(format!("platform IMU: {x}"));
    let w: Vec<&[f64]> = ["x", "y", "z"]
        .iter()
        .map(|a| col(rec, &format!("imu_gyro_{a}")))
        .collect::<Result<_, _>>()?;
    let mut gyro = Gyro::new(GYRO_NOISE_DENSITY, GYRO_BIAS, sample_rate, GYRO_SEED).map_err(e)?;
    let rest = (GYRO_CALIBRATION_S * sample_rate).round() as usize;
    let still: Vec<[f64; 3]> = (0..rest)
        .map(|_| gyro.read([0.0; 3]))
        .collect::<Result<_, _>>()
        .map_err(e)?;
    let mut att = GyroAttitude::new([0.0; 3], sample_rate).map_err(e)?;
    att.calibrate_at_rest(&still).map_err(e)?;
    let mut ch = ImuChannel::new(att);
    (0..w[0].len())
        .map(|k| ch.read(gyro.read([w[0][k], w[1][k], w[2][k]])?))
        .collect::<Result<_, _>>()
        .map_err(e)
}

/// Per-sample variance (rad²) of each platform-rotation component the observer design
/// ([`amplitude_variances`]) assumes: the attitude's random-walk increment `N² / f_s`.
fn rotation_variance(sample_rate: f64) -> f64 {
    GYRO_NOISE_DENSITY * GYRO_NOISE_DENSITY / sample_rate
}

/// Not a sensor: arrangement A fed with its platform readings minus the part B2 attributes to
/// the second pinned-pinned mode ([`second_mode_removed`]), to show how much of A1's error that
/// one mode causes.
pub const A1_WITHOUT_MODE_2: Variant = Variant {
    label: "A1*",
    arrangement: Arrangement::PlatformJoint,
    measured: "platform-joint φ_i with B2's second-mode part removed, φ + 2π a₂/L",
    modes: 1,
};

/// Per-sample inputs of the sensor: readings with their rates and accelerations.
#[derive(Clone, Debug, Default)]
pub struct LoopInputs {
    /// Readings, rad.
    pub value: Vec<JointReadings>,
    /// Rates, rad/s.
    pub rate: Vec<JointReadings>,
    /// Accelerations, rad/s².
    pub acc: Vec<JointReadings>,
}

/// Truth for the same samples: per link `[δ, δ̇, δ̈]` and the TCP per axis.
#[derive(Clone, Debug, Default)]
pub struct LoopTruth {
    /// Per link: tip deflection, m; rate, m/s; acceleration, m/s².
    pub links: [[Vec<f64>; 3]; 3],
    /// TCP x, y, z, m.
    pub tcp: [Vec<f64>; 3],
}

/// Errors of one variant on one input set.
#[derive(Clone, Debug, Serialize)]
pub struct VariantErrors {
    /// The variant.
    pub variant: Variant,
    /// Per link 1–3.
    pub links: Vec<LinkErrors>,
    /// TCP per axis x, y, z.
    pub tcp: [AxisError; 3],
    /// Largest platform rotation estimated, rad.
    pub max_platform_rotation: f64,
    /// Largest Newton iteration count in a cycle.
    pub max_iterations: usize,
    /// Mean wall time per cycle in this run (not a benchmark; see BENCHMARKS.md), s.
    pub wall_time_per_cycle_s: f64,
    /// Two-mode variants only, per link: what the second pinned-pinned mode carries, as
    /// estimated — `[max |δ₂| / max |δ|, max |θ_c,2| / max |θ_c|]`, δ₂ = −2π a₂ its share of the
    /// tip deflection and θ_c,2 = 2π a₂ / L its share of the chord-frame tip slope (what a
    /// platform encoder's flexible part reads, to first order). A one-mode model with one
    /// encoder cannot separate it from mode 1; then the same share of the tip-deflection rate
    /// and acceleration, `max |2π ȧ₂| / max |δ̇|`, `max |2π ä₂| / max |δ̈|`.
    pub second_mode_share: Option<Vec<[f64; 4]>>,
    /// What the sensor's self-checks reported over the run.
    pub quality: RunQuality,
    /// The errors where the sensor vouches for its estimate: worst link's tip deflection, rate
    /// and acceleration, max |error| over the samples solved and not flagged (status ok or
    /// unchecked: no hold, condition within the limit) over max |truth| of all samples
    /// (docs/design.md §5's denominator); zero when no sample qualifies.
    pub unflagged: [f64; 3],
    /// Fraction of the evaluated samples held or flagged ill-conditioned.
    pub flagged_fraction: f64,
}

/// Per-run record of the sensor's self-checks: how many samples had each status
/// ([`SampleStatus`]), where, and the extremes of the quality record.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RunQuality {
    /// Samples solved and checked against the prediction.
    pub ok: usize,
    /// Samples solved without a prediction to check (run start, re-acquisition).
    pub unchecked: usize,
    /// Samples solved with a loop-Jacobian condition estimate above the limit.
    pub ill_conditioned: usize,
    /// Samples whose cycle failed, the last good estimate held: by error kind.
    pub held: HeldCounts,
    /// Time spans (s, first and last sample, from the start of the inputs) where the
    /// estimate was ill-conditioned or held, merged across gaps under 10 ms; at most 20.
    pub flagged_spans_s: Vec<[f64; 2]>,
    /// Largest condition estimate, and its time (s).
    pub max_condition: [f64; 2],
    /// Condition estimate: median over the run.
    pub median_condition: f64,
    /// Largest innovation of an accepted sample (scaled max-norm).
    pub max_innovation: f64,
    /// Largest distance of an accepted solution from its prediction (scaled max-norm).
    pub max_prediction_distance: f64,
    /// Largest fresh-factor refreshes in a cycle.
    pub max_refreshes: usize,
    /// Samples accepted at the residual floor (step above tolerance).
    pub at_residual_floor: usize,
    /// Largest residual of an accepted sample: position gap m, orientation rad.
    pub max_residual: [f64; 2],
}

/// Held samples by the error that failed them.
#[derive(Clone, Debug, Default, Serialize)]
pub struct HeldCounts {
    /// Readings inconsistent with the prediction (innovation).
    pub inconsistent: usize,
    /// Solution jumped away from the prediction, or onto a branch beyond the model's range
    /// (`LoopError::OutOfRange`).
    pub branch_jump: usize,
    /// Newton did not converge (both phases).
    pub not_converged: usize,
    /// Anything else (singular, non-finite, kinematics).
    pub other: usize,
}

impl RunQuality {
    /// Total held samples.
    pub fn held_total(&self) -> usize {
        let h = &self.held;
        h.inconsistent + h.branch_jump + h.not_converged + h.other
    }

    fn flag(&mut self, t: f64) {
        let spans = &mut self.flagged_spans_s;
        if let Some(span) = spans.last_mut().filter(|s| t - s[1] < 0.010) {
            span[1] = t;
        } else if spans.len() < 20 {
            spans.push([t, t]);
        }
    }

    /// Records a sample that failed before any had been solved (no estimate to hold): held.
    pub fn record_unacquired(&mut self, t: f64, err: &LoopError) {
        self.record_held(t, err);
    }

    fn record_held(&mut self, t: f64, err: &LoopError) {
        match err {
            LoopError::Inconsistent { .. } => self.held.inconsistent += 1,
            LoopError::BranchJump { .. } | LoopError::OutOfRange { .. } => {
                self.held.branch_jump += 1
            }
            LoopError::NotConverged { .. } => self.held.not_converged += 1,
            _ => self.held.other += 1,
        }
        self.flag(t);
    }

    /// Records one sample's status (and quality when solved).
    pub fn record<const K: usize>(
        &mut self,
        t: f64,
        e: &flexkin::closed_loop::LoopEstimate<K>,
        status: &SampleStatus,
        conditions: &mut Vec<f64>,
    ) {
        match status {
            SampleStatus::Held(err) => {
                self.record_held(t, err);
                return;
            }
            SampleStatus::IllConditioned => {
                self.ill_conditioned += 1;
                self.flag(t);
            }
            SampleStatus::Unchecked => self.unchecked += 1,
            _ => self.ok += 1,
        }
        let q = &e.quality;
        conditions.push(q.condition);
        if q.condition > self.max_condition[0] {
            self.max_condition = [q.condition, t];
        }
        self.max_innovation = self.max_innovation.max(q.innovation.unwrap_or(0.0));
        self.max_prediction_distance = self
            .max_prediction_distance
            .max(q.prediction_distance.unwrap_or(0.0));
        self.max_refreshes = self.max_refreshes.max(q.refreshes);
        self.at_residual_floor += usize::from(q.at_residual_floor);
        self.max_residual[0] = self.max_residual[0].max(q.residual_position);
        self.max_residual[1] = self.max_residual[1].max(q.residual_angle);
    }

    /// Sets the median condition from the values recorded.
    pub fn finish(&mut self, mut conditions: Vec<f64>) {
        conditions.sort_by(f64::total_cmp);
        self.median_condition = conditions.get(conditions.len() / 2).copied().unwrap_or(0.0);
    }
}

const CHANNELS: [&str; 4] = ["motor_angle", "platform_joint_y", "elbow_q_na", "tip_slope"];

fn col<'a>(rec: &'a Record, name: &str) -> Result<&'a [f64], StudyError> {
    rec.get(name)
        .ok_or_else(|| StudyError(format!("the record has no column '{name}'")))
}

fn set(r: &mut JointReadings, channel: usize, link: usize, v: f64) {
    match channel {
        0 => r.motor[link] = v,
        1 => r.platform[link] = v,
        2 => r.elbow[link] = v,
        _ => r.tip_slope[link] = v,
    }
}

/// Exact inputs (the simulator's joint angles and platform rotation with their exact rates and
/// accelerations) and the truth, all samples.
pub fn exact_inputs(rec: &Record) -> Result<(LoopInputs, LoopTruth), StudyError> {
    let n = col(rec, "t")?.len();
    let mut inp = LoopInputs {
        value: vec![JointReadings::default(); n],
        rate: vec![JointReadings::default(); n],
        acc: vec![JointReadings::default(); n],
    };
    for (c, ch) in CHANNELS.iter().enumerate() {
        for i in 0..3 {
            let base = format!("l{}_{ch}", i + 1);
            for (suffix, dst) in [
                ("", &mut inp.value),
                ("_rate", &mut inp.rate),
                ("_acc", &mut inp.acc),
            ] {
                for (k, v) in col(rec, &format!("{base}{suffix}"))?.iter().enumerate() {
                    set(&mut dst[k], c, i, *v);
                }
            }
        }
    }
    for (i, a) in ["x", "y", "z"].iter().enumerate() {
        for (suffix, dst) in [
            ("", &mut inp.value),
            ("_rate", &mut inp.rate),
            ("_acc", &mut inp.acc),
        ] {
            let name = format!("platform_rot_{a}{suffix}");
            for (k, v) in col(rec, &name)?.iter().enumerate() {
                dst[k].platform_rotation[i] = *v;
            }
        }
    }
    Ok((inp, truth(rec, 0, n)?))
}

fn truth(rec: &Record, from: usize, to: usize) -> Result<LoopTruth, StudyError> {
    let mut t = LoopTruth::default();
    for i in 0..3 {
        for (m, suffix) in ["", "_rate", "_acc"].iter().enumerate() {
            t.links[i][m] =
                col(rec, &format!("l{}_tip_deflection{suffix}", i + 1))?[from..to].to_vec();
        }
    }
    for (a, name) in ["tcp_x", "tcp_y", "tcp_z"].iter().enumerate() {
        t.tcp[a] = col(rec, name)?[from..to].to_vec();
    }
    Ok(t)
}

/// Polynomial order of the Savitzky–Golay differentiator (7 samples) used with encoders.
pub const SG_ORDER: usize = 4;

/// Quantised inputs: every channel read by an encoder of `counts` per revolution at the
/// record's sample rate, rates and accelerations from a Savitzky–Golay differentiator (7
/// samples, order [`SG_ORDER`], `lag_samples` of lag: 3 is the centred, least noisy fit, 0 the
/// undelayed endpoint fit). `aligned`: angles, rates and accelerations all refer to
/// `k − lag` and are compared with the truth there (the estimator's accuracy with real data,
/// delay reported separately); otherwise the newest quantised angle with the delayed rates and
/// accelerations, compared with the truth now (what a controller gets). The platform rotation
/// is the IMU's ([`imu_samples`], no delay: taken at the same sample as the angles). Returns the
/// inputs, the matching truth and the differentiator delay (s).
pub fn encoder_inputs(
    rec: &Record,
    counts: u64,
    sample_rate: f64,
    lag_samples: usize,
    aligned: bool,
) -> Result<(LoopInputs, LoopTruth, f64), StudyError> {
    let e = |x: flexkin::encoder::EncoderError| StudyError(format!("encoder {counts}: {x}"));
    let n = col(rec, "t")?.len();
    let channel = || -> Result<(Encoder, EncoderChannel<SavitzkyGolay<7>>), StudyError> {
        let enc = Encoder::new(counts, sample_rate).map_err(e)?;
        let sg = SavitzkyGolay::<7>::for_encoder(&enc, SG_ORDER, lag_samples).map_err(e)?;
        Ok((enc, EncoderChannel::new(sg).map_err(e)?))
    };
    let proto = channel()?.1;
    let (lag, first, delay) = (proto.lag(), proto.warm_up(), proto.delay());
    if n <= first {
        return Err(StudyError(
            "record shorter than the differentiator window".into(),
        ));
    }
    let m = n - first;
    let mut inp = LoopInputs {
        value: vec![JointReadings::default(); m],
        rate: vec![JointReadings::default(); m],
        acc: vec![JointReadings::default(); m],
    };
    for (c, name) in CHANNELS.iter().enumerate() {
        for i in 0..3 {
            let x = col(rec, &format!("l{}_{name}", i + 1))?;
            let (mut enc, mut ch) = channel()?;
            for &v in x {
                if let Some(smp) = ch.read(&mut enc, v).map_err(e)? {
                    let s = smp.index - first;
                    let angle = if aligned {
                        smp.angle_at_stamp
                    } else {
                        smp.angle
                    };
                    set(&mut inp.value[s], c, i, angle);
                    set(&mut inp.rate[s], c, i, smp.derivatives.rate);
                    set(&mut inp.acc[s], c, i, smp.derivatives.acceleration);
                }
            }
        }
    }
    let (from, to) = if aligned {
        (first - lag, n - lag)
    } else {
        (first, n)
    };
    let imu = imu_samples(rec, sample_rate)?;
    for (s, smp) in imu[from..to].iter().enumerate() {
        inp.value[s].platform_rotation = smp.rotation;
        inp.rate[s].platform_rotation = smp.rotation_rate;
        inp.acc[s].platform_rotation = smp.rotation_acc;
    }
    Ok((inp, truth(rec, from, to)?, delay))
}

fn sensor_for<const K: usize>(
    cfg: &DeltaConfig,
    variant: Variant,
) -> Result<LoopSensor<K>, StudyError> {
    let kin = kinematics_for(&cfg.geometry, &cfg.link)?;
    let err = |e: LoopError| StudyError(format!("{}: {e}", variant.label));
    let shape = LinkShape::<K>::pinned_pinned(cfg.link.length).map_err(err)?;
    LoopSensor::new(kin, shape, variant.arrangement).map_err(err)
}

fn run_variant<const K: usize>(
    cfg: &DeltaConfig,
    variant: Variant,
    inp: &LoopInputs,
    truth: &LoopTruth,
) -> Result<VariantErrors, StudyError> {
    let mut sensor = sensor_for::<K>(cfg, variant)?;
    run_cycles(cfg, variant, inp, truth, 0, |r, d, a| {
        sensor.estimate_or_hold(r, d, a)
    })
}

/// Runs `cycle` on every sample of `inp` and compares the estimates from sample `skip` on
/// with the truth.
fn run_cycles<const K: usize>(
    cfg: &DeltaConfig,
    variant: Variant,
    inp: &LoopInputs,
    truth: &LoopTruth,
    skip: usize,
    mut cycle: impl FnMut(
        &JointReadings,
        &JointReadings,
        &JointReadings,
    ) -> Result<(LoopEstimate<K>, SampleStatus), LoopError>,
) -> Result<VariantErrors, StudyError> {
    let n = inp.value.len();
    let mut est: [[Vec<f64>; 3]; 3] = Default::default();
    let mut tcp: [Vec<f64>; 3] = Default::default();
    let (mut rot, mut iters) = (0.0f64, 0usize);
    // Per link: max |δ₂|, max |θ_c,2|, max |θ_c| (chord-frame tip slope θ − atan(δ/X) ≈ θ − δ/L).
    let mut share = [[0.0f64; 5]; 3];
    let l = cfg.link.length;
    let started = std::time::Instant::now();
    let mut quality = RunQuality::default();
    let mut conditions = Vec::with_capacity(n);
    // Per evaluated sample: whether the sensor vouches for it.
    let mut vouched = Vec::with_capacity(n);
    // The first solved sample; the samples before it failed with nothing to hold (an
    // arrangement that cannot see at the run's start, E and D2 on the robot's axis): a
    // controller waits for acquisition, so they count as held and the errors start after them.
    let mut acquired = None;
    let mut unacquired = 0usize;
    for k in 0..n {
        // Never stop on a failed cycle: hold the last good estimate and count the sample.
        let t = k as f64 / cfg.sample_rate;
        let (e, status) = match cycle(&inp.value[k], &inp.rate[k], &inp.acc[k]) {
            Ok(v) => v,
            Err(err) if acquired.is_none() => {
                quality.record_unacquired(t, &err);
                unacquired += usize::from(k >= skip);
                continue;
            }
            Err(err) => {
                return Err(StudyError(format!(
                    "{} at sample {k} (a cycle failed after acquisition without a hold): {err}",
                    variant.label
                )));
            }
        };
        let first = *acquired.get_or_insert(k);
        quality.record(t, &e, &status, &mut conditions);
        if k < skip.max(first) {
            continue;
        }
        vouched.push(matches!(status, SampleStatus::Ok | SampleStatus::Unchecked));
        for i in 0..3 {
            est[i][0].push(e.deflection[i]);
            est[i][1].push(e.deflection_rate[i]);
            est[i][2].push(e.deflection_acc[i]);
        }
        for a in 0..3 {
            tcp[a].push(e.tcp[a]);
        }
        rot = rot.max(e.platform_rotation.norm());
        if K == 2 {
            for i in 0..3 {
                let a2 = e.amplitudes[i][K - 1];
                let chord = e.tip_slope[i] - e.deflection[i] / l;
                share[i][0] = share[i][0].max((2.0 * std::f64::consts::PI * a2).abs());
                share[i][1] = share[i][1].max((2.0 * std::f64::consts::PI * a2 / l).abs());
                share[i][2] = share[i][2].max(chord.abs());
                let tau = 2.0 * std::f64::consts::PI;
                share[i][3] = share[i][3].max((tau * e.amplitude_rates[i][K - 1]).abs());
                share[i][4] = share[i][4].max((tau * e.amplitude_accs[i][K - 1]).abs());
            }
        }
        iters = iters.max(e.iterations);
    }
    let wall = started.elapsed().as_secs_f64() / n.max(1) as f64;
    quality.finish(conditions);
    let Some(first) = acquired else {
        return Err(StudyError(format!(
            "{}: no sample of the run could be solved",
            variant.label
        )));
    };
    let skip = skip.max(first);
    let cut = |v: &[f64]| v[skip.min(v.len())..].to_vec();
    let links = (0..3)
        .map(|i| link_errors(&est[i], &truth.links[i].clone().map(|v| cut(&v))))
        .collect::<Result<Vec<_>, _>>()?;
    let mut unflagged = [0.0f64; 3];
    for i in 0..3 {
        for q in 0..3 {
            let t = cut(&truth.links[i][q]);
            let peak = t.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let worst = est[i][q]
                .iter()
                .zip(&t)
                .zip(&vouched)
                .filter(|(_, ok)| **ok)
                .fold(0.0f64, |m, ((e, t), _)| m.max((e - t).abs()));
            if peak > 0.0 {
                unflagged[q] = unflagged[q].max(worst / peak);
            }
        }
    }
    let flagged_fraction = (vouched.iter().filter(|ok| !**ok).count() + unacquired) as f64
        / (vouched.len() + unacquired).max(1) as f64;
    let axis = |a: usize| {
        axis_error(&tcp[a], &cut(&truth.tcp[a]))
            .map_err(|e| StudyError(format!("TCP axis {a}: {e}")))
    };
    Ok(VariantErrors {
        variant,
        links,
        tcp: [axis(0)?, axis(1)?, axis(2)?],
        max_platform_rotation: rot,
        max_iterations: iters,
        wall_time_per_cycle_s: wall,
        quality,
        unflagged,
        flagged_fraction,
        second_mode_share: (K == 2).then(|| {
            (0..3)
                .map(|i| {
                    let mx = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    let tl = truth.links[i].clone().map(|v| cut(&v));
                    [
                        share[i][0] / mx(&tl[0]),
                        share[i][1] / share[i][2],
                        share[i][3] / mx(&tl[1]),
                        share[i][4] / mx(&tl[2]),
                    ]
                })
                .collect()
        }),
    })
}

/// Forcing-noise intensities the observer design chooses from, m²/s⁷ (half decades).
pub const FORCING_NOISE_GRID: [f64; 11] = [
    1e6, 3.16e6, 1e7, 3.16e7, 1e8, 3.16e8, 1e9, 3.16e9, 1e10, 3.16e10, 1e11,
];

/// Start-up time excluded from the observer's errors, s: its state starts at rest (rate and
/// force zero) while the robot may already move.
pub const OBSERVER_SETTLE_S: f64 = 0.2;

/// How [`evaluate_observed`] designed the observers of one variant.
#[derive(Clone, Debug, Serialize)]
pub struct ObserverDesign {
    /// Per mode: circular frequency ω_k of the link's pinned-pinned mode k, rad/s.
    pub omega: Vec<f64>,
    /// Per mode: damping ratio ζ_k (the config's damping law).
    pub zeta: Vec<f64>,
    /// Per link and mode: measurement variance of the solved amplitude, m² (quantisation and,
    /// for D and E, the attitude's noise through the sensor, [`amplitude_variances`]).
    pub measurement_variance: Vec<Vec<f64>>,
    /// Per mode: the forcing-noise intensity chosen, m²/s⁷.
    pub forcing_noise: Vec<f64>,
}

/// The pinned-pinned mode `k` (0-based) of the config's link: `ω_k = ((k+1)π/L)² √(EI/ρA)`
/// and `ζ_k = damping_ratio · ω_k / ω_1,cf` (the simulator's stiffness-proportional law, the
/// link's damping as a user of this robot would state it).
pub fn pinned_pinned_mode(cfg: &DeltaConfig, k: usize) -> (f64, f64) {
    let l = &cfg.link;
    let beta = (k as f64 + 1.0) * std::f64::consts::PI / l.length;
    let omega = beta * beta * (l.ei() / l.rho_a()).sqrt();
    (omega, cfg.damping_ratio * omega / l.clamped_free_omega(0))
}

/// Negative log-likelihood of the innovations of observers with forcing noise `q` on the
/// amplitudes `amps[sample][link][mode]`, mode `m`, summed over links, from sample `skip` on;
/// a held sample (`None`) is coasted over, as [`LoopObserver`] does (its reset after
/// [`flexkin::closed_loop::COAST_SAMPLES`] left out: the design only ranks the noise levels).
fn innovation_nll<const K: usize>(
    amps: &[Option<[[f64; K]; 3]>],
    m: usize,
    (omega, zeta): (f64, f64),
    var: &[[f64; K]; 3],
    sample_rate: f64,
    q: f64,
    skip: usize,
) -> Option<f64> {
    let mut nll = 0.0;
    for i in 0..3 {
        let mut o = ModeObserver::new(omega, zeta, sample_rate, var[i][m], q).ok()?;
        let s = o.innovation_variance();
        for (k, a) in amps.iter().enumerate() {
            let Some(a) = a else {
                o.predict();
                continue;
            };
            let nu = o.update(a[i][m]).ok()?.innovation;
            if k >= skip {
                nll += 0.5 * (nu * nu / s + s.ln());
            }
        }
    }
    nll.is_finite().then_some(nll)
}

fn run_observed<const K: usize>(
    cfg: &DeltaConfig,
    variant: Variant,
    inp: &LoopInputs,
    truth: &LoopTruth,
    quantum: f64,
) -> Result<(VariantErrors, ObserverDesign), StudyError> {
    let err = |e: LoopError| StudyError(format!("{} observer: {e}", variant.label));
    let sensor = sensor_for::<K>(cfg, variant)?;
    // The measurement variances at the first pose the sensor can solve (an arrangement that
    // cannot see at the run's start, E or D2 on the robot's axis, waits for acquisition).
    let rv = rotation_variance(cfg.sample_rate);
    let mut last = LoopError::InvalidParameter {
        parameter: "readings (none given)",
        value: 0.0,
    };
    let var = inp
        .value
        .iter()
        .find_map(|r| {
            amplitude_variances(&sensor, r, quantum, rv)
                .map_err(|e| last = e)
                .ok()
        })
        .ok_or_else(|| err(last))?;
    // The design uses the run's own measurements only: the sensor's amplitudes, and the
    // forcing noise whose innovations are most likely (never the truth).
    let mut s = sensor;
    let mut amps = Vec::with_capacity(inp.value.len());
    for k in 0..inp.value.len() {
        match s.estimate_or_hold(&inp.value[k], &inp.rate[k], &inp.acc[k]) {
            // A held sample's amplitudes are stale: coasted over, as `LoopObserver` does.
            Ok((e, status)) => {
                amps.push((!matches!(status, SampleStatus::Held(_))).then_some(e.amplitudes))
            }
            // Before acquisition: nothing to design on yet.
            Err(_) if amps.is_empty() => {}
            Err(e) => return Err(err(e)),
        }
    }
    let skip = (OBSERVER_SETTLE_S * cfg.sample_rate).round() as usize;
    let modes: Vec<(f64, f64)> = (0..K).map(|k| pinned_pinned_mode(cfg, k)).collect();
    let mut chosen = [0.0; K];
    for m in 0..K {
        chosen[m] = FORCING_NOISE_GRID
            .iter()
            .filter_map(|&q| {
                innovation_nll(&amps, m, modes[m], &var, cfg.sample_rate, q, skip).map(|v| (q, v))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .ok_or_else(|| StudyError(format!("{}: no observer design", variant.label)))?
            .0;
    }
    let enc = |e: flexkin::encoder::EncoderError| StudyError(format!("{}: {e}", variant.label));
    let mut obs = [[None; K]; 3];
    for i in 0..3 {
        for m in 0..K {
            let (w, z) = modes[m];
            obs[i][m] =
                Some(ModeObserver::new(w, z, cfg.sample_rate, var[i][m], chosen[m]).map_err(enc)?);
        }
    }
    let obs = obs.map(|row| row.map(|o| o.expect("every observer built")));
    let mut lo = LoopObserver::new(sensor, obs);
    let errors = run_cycles(cfg, variant, inp, truth, skip, |r, d, a| {
        lo.estimate_or_hold(r, d, a)
    })?;
    Ok((
        errors,
        ObserverDesign {
            omega: modes.iter().map(|m| m.0).collect(),
            zeta: modes.iter().map(|m| m.1).collect(),
            measurement_variance: var.iter().map(|v| v.to_vec()).collect(),
            forcing_noise: chosen.to_vec(),
        },
    ))
}

/// Evaluates one variant with the observer in the loop ([`LoopObserver`]): the sensor solves
/// positions from the readings of `inp` (encoders of `quantum` rad), one [`ModeObserver`] per
/// link and mode gives the deflection rates and accelerations at the newest sample. Errors are
/// compared with the truth from [`OBSERVER_SETTLE_S`] on.
pub fn evaluate_observed(
    cfg: &DeltaConfig,
    variant: Variant,
    inp: &LoopInputs,
    truth: &LoopTruth,
    quantum: f64,
) -> Result<(VariantErrors, ObserverDesign), StudyError> {
    match variant.modes {
        1 => run_observed::<1>(cfg, variant, inp, truth, quantum),
        2 => run_observed::<2>(cfg, variant, inp, truth, quantum),
        m => Err(StudyError(format!(
            "{}: {m} modes not supported",
            variant.label
        ))),
    }
}

/// The inputs of `inp` with the second pinned-pinned mode, as B2 estimates it from the same
/// inputs, taken out of the platform readings: `φ_i + 2π a₂,i / L` and likewise its rate and
/// acceleration. Mode 2 (`w_c = a₂ sin 2πx/L`) leaves the tip's slope relative to the root
/// tangent unchanged but moves the tip by `δ = −2π a₂` in the root-tangent frame, so with the
/// tip held by the platform the root tangent — and the platform joint with it — turns by
/// `−2π a₂ / L` (the opposite sign doubles A1's error instead; checked). What remains for A1 is
/// the part of the signal one mode can represent.
pub fn second_mode_removed(cfg: &DeltaConfig, inp: &LoopInputs) -> Result<LoopInputs, StudyError> {
    let kin = kinematics_for(&cfg.geometry, &cfg.link)?;
    let err = |e: flexkin::closed_loop::LoopError| StudyError(format!("B2 (attribution): {e}"));
    let l = cfg.link.length;
    let shape = LinkShape::<2>::pinned_pinned(l).map_err(err)?;
    let mut sensor = LoopSensor::new(kin, shape, Arrangement::PlatformAndElbow).map_err(err)?;
    let mut out = inp.clone();
    let g = 2.0 * std::f64::consts::PI / l;
    for k in 0..inp.value.len() {
        let (e, _) = sensor
            .estimate_or_hold(&inp.value[k], &inp.rate[k], &inp.acc[k])
            .map_err(|e| StudyError(format!("B2 (attribution) at sample {k}: {e}")))?;
        for i in 0..3 {
            out.value[k].platform[i] += g * e.amplitudes[i][1];
            out.rate[k].platform[i] += g * e.amplitude_rates[i][1];
            out.acc[k].platform[i] += g * e.amplitude_accs[i][1];
        }
    }
    Ok(out)
}

/// Evaluates one variant.
pub fn evaluate(
    cfg: &DeltaConfig,
    variant: Variant,
    inp: &LoopInputs,
    truth: &LoopTruth,
) -> Result<VariantErrors, StudyError> {
    match variant.modes {
        1 => run_variant::<1>(cfg, variant, inp, truth),
        2 => run_variant::<2>(cfg, variant, inp, truth),
        m => Err(StudyError(format!(
            "{}: {m} modes not supported",
            variant.label
        ))),
    }
}

/// Rows of the report for one input set (one line per variant: worst link and per link, TCP).
pub fn report_rows(out: &mut String, rows: &[VariantErrors]) {
    use std::fmt::Write;
    let pcts = |sh: &[[f64; 4]], k: usize| {
        sh.iter()
            .map(|s| format!("{:.1} %", 100.0 * s[k]))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let _ = writeln!(
        out,
        "  {:<4} {:<6} {:>26} {:>26} {:>26}   {:>8} {:>8} {:>8}   {:>9} {:>9}",
        "var",
        "link",
        "defl % (max |err| m)",
        "vel % (m/s)",
        "acc % (m/s²)",
        "TCP x %",
        "TCP y %",
        "TCP z %",
        "tilt rad",
        "µs/cycle"
    );
    for r in rows {
        for (i, l) in r.links.iter().enumerate() {
            let f = |e: &crate::metrics::SeriesError| {
                format!(
                    "{:>8.3} ({:.2e})",
                    100.0 * e.relative_error,
                    e.max_abs_error
                )
            };
            if i == 0 {
                let _ = writeln!(
                    out,
                    "  {:<4} link {} {:>26} {:>26} {:>26}   {:>8.4} {:>8.4} {:>8.4}   {:>9.4} {:>9.1}",
                    r.variant.label,
                    i + 1,
                    f(&l.tip_deflection),
                    f(&l.tip_deflection_rate),
                    f(&l.tip_deflection_acc),
                    100.0 * r.tcp[0].relative_error,
                    100.0 * r.tcp[1].relative_error,
                    100.0 * r.tcp[2].relative_error,
                    r.max_platform_rotation,
                    1e6 * r.wall_time_per_cycle_s
                );
            } else {
                let _ = writeln!(
                    out,
                    "  {:<4} link {} {:>26} {:>26} {:>26}",
                    "",
                    i + 1,
                    f(&l.tip_deflection),
                    f(&l.tip_deflection_rate),
                    f(&l.tip_deflection_acc)
                );
            }
        }
    }
    for r in rows {
        if let Some(sh) = &r.second_mode_share {
            let _ = writeln!(
                out,
                "  {}: the second pinned-pinned mode carries (links 1/2/3) {} of the tip deflection, {} of the chord-frame tip slope a platform encoder reads, {} of the deflection rate, {} of the acceleration",
                r.variant.label,
                pcts(sh, 0),
                pcts(sh, 1),
                pcts(sh, 2),
                pcts(sh, 3)
            );
        }
    }
    let _ = writeln!(
        out,
        "  TCP absolute max errors (m): {}",
        rows.iter()
            .map(|r| format!(
                "{} {:.2e}/{:.2e}/{:.2e}",
                r.variant.label,
                r.tcp[0].max_abs_error,
                r.tcp[1].max_abs_error,
                r.tcp[2].max_abs_error
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
}

/// One line per variant of what the sensor's self-checks reported.
pub fn quality_rows(out: &mut String, rows: &[VariantErrors]) {
    use std::fmt::Write;
    for r in rows {
        let q = &r.quality;
        let spans = q
            .flagged_spans_s
            .iter()
            .map(|s| format!("{:.3}–{:.3} s", s[0], s[1]))
            .collect::<Vec<_>>();
        let _ = writeln!(
            out,
            "  {} self-checks: ok {}, unchecked {}, ill-conditioned (κ > limit) {}, held {} (inconsistent {}, branch jump {}, not converged {}, other {}); κ median {:.0}, max {:.3e} at {:.3} s; accepted at the residual floor {}; max refreshes/cycle {}; flagged: {}",
            r.variant.label,
            q.ok,
            q.unchecked,
            q.ill_conditioned,
            q.held_total(),
            q.held.inconsistent,
            q.held.branch_jump,
            q.held.not_converged,
            q.held.other,
            q.median_condition,
            q.max_condition[0],
            q.max_condition[1],
            q.at_residual_floor,
            q.max_refreshes,
            if spans.is_empty() {
                "none".to_string()
            } else {
                spans.join(", ")
            }
        );
    }
}
