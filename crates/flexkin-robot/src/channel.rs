//! A robot channel run as a controller runs it: the file's differentiator (Savitzky–Golay or
//! modal Kalman, chosen at run time) behind one type, the core's [`EncoderChannel`] over it,
//! and the channel's counts ↔ model-angle convention (`zero_offset`, `direction`).
//!
//! No numerics of its own: the differentiators are the core's; this file only picks one and
//! applies the linear map of [`ChannelSpec::angle`] to what the core's channel returns.

use flexkin::encoder::{
    ChannelSample, Derivatives, Differentiator, Encoder, EncoderChannel, EncoderError, MAX_WINDOW,
    ModalKalman, NoiseCriterion, NoiseGains, OscillatorMode, SavitzkyGolayRuntime,
};
use flexkin::online::Online;

use crate::model::{ChannelSpec, DifferentiatorSpec, Robot};

/// The robot file's differentiator, built for one channel: dispatches to the core's
/// differentiator the file names (object-safe alternatives would box; this stays `Copy`).
// One value per channel, built once: its size (the Savitzky–Golay window's capacity) costs
// nothing, and boxing would lose `Copy` and add an allocation.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum RobotDifferentiator {
    /// `type = "savitzky-golay"`.
    SavitzkyGolay(SavitzkyGolayRuntime<MAX_WINDOW>),
    /// `type = "modal-kalman"` with the rigid oscillator only.
    Kalman1(ModalKalman<2>),
    /// Rigid oscillator and one link mode.
    Kalman2(ModalKalman<4>),
    /// Rigid oscillator and two link modes.
    Kalman3(ModalKalman<6>),
    /// Rigid oscillator and three link modes.
    Kalman4(ModalKalman<8>),
}

macro_rules! each {
    ($self:expr, $d:ident => $e:expr) => {
        match $self {
            RobotDifferentiator::SavitzkyGolay($d) => $e,
            RobotDifferentiator::Kalman1($d) => $e,
            RobotDifferentiator::Kalman2($d) => $e,
            RobotDifferentiator::Kalman3($d) => $e,
            RobotDifferentiator::Kalman4($d) => $e,
        }
    };
}

impl Online for RobotDifferentiator {
    type Input = i64;
    type Output = Option<Derivatives>;
    type Error = EncoderError;

    /// The chosen differentiator's [`Online::step`].
    fn step(&mut self, counts: i64) -> Result<Option<Derivatives>, EncoderError> {
        each!(self, d => d.step(counts))
    }
}

impl Differentiator for RobotDifferentiator {
    fn quantum(&self) -> f64 {
        each!(self, d => d.quantum())
    }
    fn sample_rate(&self) -> f64 {
        each!(self, d => d.sample_rate())
    }
    fn lag(&self) -> usize {
        each!(self, d => Differentiator::lag(d))
    }
    fn delay(&self) -> f64 {
        each!(self, d => Differentiator::delay(d))
    }
    fn warm_up(&self) -> usize {
        each!(self, d => Differentiator::warm_up(d))
    }
    fn reset(&mut self) {
        each!(self, d => Differentiator::reset(d))
    }
    fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        each!(self, d => Differentiator::noise_gains(d, criterion))
    }
    fn response_error(&self, d_order: usize, omega: f64) -> Option<f64> {
        each!(self, d => Differentiator::response_error(d, d_order, omega))
    }
}

/// One channel's sample in the model's convention (`zero_offset + direction · counts · q`):
/// what [`flexkin::closed_loop::LoopSensor`] takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelSample {
    /// Index of the newest input sample (0-based from the channel's start).
    pub index: usize,
    /// Index of the sample the derivatives refer to (`index − lag`).
    pub stamp: usize,
    /// The model's angle of the newest count, rad.
    pub angle: f64,
    /// The model's angle of the count at `stamp`, rad (the raw reading aligned with the
    /// derivatives).
    pub angle_at_stamp: f64,
    /// The model's angular rate at `stamp`, rad/s.
    pub rate: f64,
    /// The model's angular acceleration at `stamp`, rad/s².
    pub acceleration: f64,
}

impl ChannelSpec {
    /// `sample` (the core channel's output for this channel's counts) in the model's convention:
    /// angles through [`ChannelSpec::angle`], rate and acceleration times `direction`.
    pub fn model_sample(&self, sample: &ChannelSample) -> ModelSample {
        let d = &sample.derivatives;
        ModelSample {
            index: sample.index,
            stamp: sample.stamp,
            angle: self.angle(sample.counts),
            angle_at_stamp: self.zero_offset + self.direction * sample.angle_at_stamp,
            rate: self.direction * d.rate,
            acceleration: self.direction * d.acceleration,
        }
    }

    /// The count this channel's encoder reads at the model's angle `angle` (rad), the inverse of
    /// [`ChannelSpec::angle`]: `direction · round((angle − zero_offset) / q)` (the core's
    /// [`Encoder::read`], noiseless). Errors for a non-finite angle or one beyond 2^52 counts.
    pub fn counts(&self, angle: f64) -> Result<i64, EncoderError> {
        let mut enc = Encoder::new(self.counts_per_rev, 1.0)?;
        let c = enc.read(angle - self.zero_offset)?;
        Ok(if self.direction < 0.0 { -c } else { c })
    }
}

impl Robot {
    /// The differentiator of the file for channel `i` (its quantum, the robot's sample rate).
    /// Panics if `i` is not a channel index.
    pub fn differentiator_for(&self, i: usize) -> Result<RobotDifferentiator, EncoderError> {
        let (q, fs) = (self.channels[i].quantum(), self.sample_rate);
        Ok(match &self.differentiator {
            DifferentiatorSpec::SavitzkyGolay { window, order, lag } => {
                RobotDifferentiator::SavitzkyGolay(SavitzkyGolayRuntime::new(
                    *window, q, fs, *order, *lag,
                )?)
            }
            DifferentiatorSpec::ModalKalman {
                accel_noise,
                zeta,
                noise_counts,
            } => {
                let omegas = self.flexible_omegas();
                let modes: Vec<OscillatorMode> = accel_noise
                    .iter()
                    .enumerate()
                    .map(|(k, &a)| OscillatorMode {
                        omega: if k == 0 {
                            0.0
                        } else {
                            omegas.get(k - 1).copied().unwrap_or(f64::NAN)
                        },
                        zeta: if k == 0 { 0.0 } else { *zeta },
                        accel_noise: a,
                    })
                    .collect();
                match modes.len() {
                    1 => RobotDifferentiator::Kalman1(ModalKalman::new(
                        &modes,
                        q,
                        fs,
                        *noise_counts,
                    )?),
                    2 => RobotDifferentiator::Kalman2(ModalKalman::new(
                        &modes,
                        q,
                        fs,
                        *noise_counts,
                    )?),
                    3 => RobotDifferentiator::Kalman3(ModalKalman::new(
                        &modes,
                        q,
                        fs,
                        *noise_counts,
                    )?),
                    _ => RobotDifferentiator::Kalman4(ModalKalman::new(
                        &modes,
                        q,
                        fs,
                        *noise_counts,
                    )?),
                }
            }
        })
    }

    /// The core's encoder channel for channel `i`: counts in, angle, rate and acceleration out
    /// through the file's differentiator. Panics if `i` is not a channel index.
    pub fn encoder_channel(
        &self,
        i: usize,
    ) -> Result<EncoderChannel<RobotDifferentiator>, EncoderError> {
        EncoderChannel::new(self.differentiator_for(i)?)
    }
}
