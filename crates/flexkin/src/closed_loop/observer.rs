//! The closed-loop sensor with an observer in the loop: mode-amplitude rates and accelerations
//! at the newest sample from a [`ModeObserver`] per link and mode, instead of differentiated
//! readings.

use crate::encoder::{ModeEstimate, ModeObserver};

use super::{COAST_SAMPLES, JointReadings, LoopError, LoopEstimate, LoopSensor, SampleStatus};

/// [`LoopSensor`] at position level plus one [`ModeObserver`] per link and mode (`no_std`, no
/// allocation).
///
/// Each cycle the sensor solves the loop closure from the newest readings; its mode amplitudes
/// `a_ik` are the observers' measurements, and the observers' rates and accelerations replace
/// the implicit-function ones: `amplitude_rates`, `amplitude_accs` and, through the link shape
/// ([`super::LinkShape::tip_deflection_kinematics`]), `deflection_rate` and `deflection_acc`
/// (root-tangent frame `+z`, m/s and m/s², as [`LoopEstimate`]). Positions (`deflection`,
/// amplitudes, joints, TCP, tilt) are the sensor's; `tcp_rate` and `tcp_acc` stay the
/// sensor's from the reading rates given (pass zeros when only deflection rates are wanted).
///
/// Why: a differentiator of the readings at 1 kHz either lags (centred fit) or amplifies
/// quantisation and misses the link's first mode (endpoint fit); the observer knows each mode's
/// frequency and damping and estimates the force driving it, so it follows the vibration with
/// no delay (docs/design.md §6, "Real-time rates").
#[derive(Clone, Debug)]
pub struct LoopObserver<const K: usize> {
    sensor: LoopSensor<K>,
    modes: [[ModeObserver; K]; 3],
    last: [[Option<ModeEstimate>; K]; 3],
}

impl<const K: usize> LoopObserver<K> {
    /// The sensor with `modes[i][k]`, the observer of link `i`'s mode `k` amplitude (m).
    pub fn new(sensor: LoopSensor<K>, modes: [[ModeObserver; K]; 3]) -> Self {
        Self {
            sensor,
            modes,
            last: [[None; K]; 3],
        }
    }

    /// The sensor inside.
    pub fn sensor(&self) -> &LoopSensor<K> {
        &self.sensor
    }

    /// Forgets the sensor's warm start and every observer's state.
    pub fn reset(&mut self) {
        self.sensor.reset();
        for row in self.modes.iter_mut() {
            for m in row.iter_mut() {
                m.reset();
            }
        }
        self.last = [[None; K]; 3];
    }

    /// One cycle: [`LoopSensor::estimate_or_hold`] on the readings (and the reading rates and
    /// accelerations given, used for the TCP rates only), then every mode observer corrected
    /// with its amplitude (an ill-conditioned cycle's too: flagged, still the sensor's best).
    /// On a held cycle the amplitudes are stale: the observers coast on their model
    /// ([`ModeObserver::predict`]) for up to [`COAST_SAMPLES`] held cycles in a row, as the
    /// sensor's own prediction does, and beyond that restart from the next solved cycle (a
    /// steady-state gain cannot pull back a long extrapolation of the force it estimates).
    /// Errors: as [`LoopSensor::estimate_or_hold`].
    pub fn estimate_or_hold(
        &mut self,
        reading: &JointReadings,
        rate: &JointReadings,
        acc: &JointReadings,
    ) -> Result<(LoopEstimate<K>, SampleStatus), LoopError> {
        let (mut e, status) = self.sensor.estimate_or_hold(reading, rate, acc)?;
        let held = matches!(status, SampleStatus::Held(_));
        // Held cycles in a row: the sensor's own count of failed cycles since the last good one.
        let in_a_row = self.sensor.gap;
        for i in 0..3 {
            for k in 0..K {
                if !held {
                    // The sensor's amplitudes are finite (it refuses otherwise).
                    self.last[i][k] = self.modes[i][k].update(e.amplitudes[i][k]).ok();
                } else if in_a_row <= COAST_SAMPLES {
                    if let Some(m) = self.modes[i][k].predict() {
                        self.last[i][k] = Some(m);
                    }
                } else {
                    self.modes[i][k].reset();
                }
                if let Some(m) = self.last[i][k] {
                    e.amplitude_rates[i][k] = m.rate;
                    e.amplitude_accs[i][k] = m.acceleration;
                }
            }
            let d = self.sensor.shape().tip_deflection_kinematics(
                &e.amplitudes[i],
                &e.amplitude_rates[i],
                &e.amplitude_accs[i],
            );
            e.deflection_rate[i] = d[1];
            e.deflection_acc[i] = d[2];
        }
        Ok((e, status))
    }

    /// The last estimate of link `i`'s mode `k` (with its innovation), if any.
    pub fn mode_estimate(&self, link: usize, mode: usize) -> Option<ModeEstimate> {
        self.last.get(link)?.get(mode).copied().flatten()
    }
}

/// Variance (m²) of each mode amplitude the sensor solves when every encoder reading it uses
/// carries white quantisation noise of a `quantum` (rad) encoder and, for the arrangements that
/// read the platform IMU (D, E), each platform-rotation component white noise of variance
/// `rotation_variance` (rad²): `Σ_j σ_j² (∂a_ik/∂y_j)²` with `σ_j² = q²/12` for an encoder, at the
/// pose of `reading`. The sensitivities `∂a/∂y_j` are the sensor's amplitude rates for a unit
/// rate of reading `j` alone (implicit-function theorem), on a fresh copy of `sensor` (left
/// untouched). Errors: as [`LoopSensor::estimate`] at that pose; a non-positive or non-finite
/// quantum, a negative or non-finite rotation variance ([`LoopError::InvalidParameter`]).
pub fn amplitude_variances<const K: usize>(
    sensor: &LoopSensor<K>,
    reading: &JointReadings,
    quantum: f64,
    rotation_variance: f64,
) -> Result<[[f64; K]; 3], LoopError> {
    if !(quantum.is_finite() && quantum > 0.0) {
        return Err(LoopError::InvalidParameter {
            parameter: "quantum",
            value: quantum,
        });
    }
    if !(rotation_variance.is_finite() && rotation_variance >= 0.0) {
        return Err(LoopError::InvalidParameter {
            parameter: "rotation_variance",
            value: rotation_variance,
        });
    }
    let w = quantum * quantum / 12.0;
    let imu = sensor.arrangement().measures_platform_rotation();
    let mut var = [[0.0; K]; 3];
    let zero = JointReadings::default();
    for channel in 0..5 {
        if channel == 4 && !imu {
            break;
        }
        let weight = if channel == 4 { rotation_variance } else { w };
        for link in 0..3 {
            let mut unit = JointReadings::default();
            let slot = match channel {
                0 => &mut unit.motor,
                1 => &mut unit.platform,
                2 => &mut unit.elbow,
                3 => &mut unit.tip_slope,
                _ => &mut unit.platform_rotation,
            };
            slot[link] = 1.0;
            let mut s = *sensor;
            s.reset();
            let e = s.estimate(reading, &unit, &zero)?;
            for (v, r) in var.iter_mut().zip(e.amplitude_rates.iter()) {
                for (vk, rk) in v.iter_mut().zip(r.iter()) {
                    *vk += weight * rk * rk;
                }
            }
        }
    }
    Ok(var)
}
