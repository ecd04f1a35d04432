//! One encoder channel: counts through a [`Differentiator`] into angle, rate and acceleration,
//! with the quantised angle both at the newest sample and at the derivatives' time stamp.
//!
//! The pipeline every user of an encoder writes: read counts, keep the quantised angle, feed the
//! differentiator, and line its delayed rate and acceleration up with the angle they refer to.

use super::{Derivatives, Differentiator, Encoder, EncoderError};
use crate::online::Online;

/// Longest differentiator lag (samples) an [`EncoderChannel`] can line up.
pub const MAX_CHANNEL_LAG: usize = 63;

/// What an [`EncoderChannel`] gives for one sample once its differentiator answers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChannelSample {
    /// Index of this (the newest) input sample, counted from construction or
    /// [`EncoderChannel::reset`] (0-based).
    pub index: usize,
    /// The newest count.
    pub counts: i64,
    /// Quantised angle of the newest sample, `counts · quantum` in rad (no delay).
    pub angle: f64,
    /// Index of the sample the derivatives refer to: `index − lag`.
    pub stamp: usize,
    /// Quantised angle of sample `stamp` in rad: the raw reading aligned with the derivatives.
    pub angle_at_stamp: f64,
    /// The differentiator's output (its smoothed angle, rate, acceleration and delay) at `stamp`.
    pub derivatives: Derivatives,
}

/// An encoder channel over differentiator `D` (`no_std`, no allocation): feed it counts (or true
/// angles with [`Self::read`]); from input [`Self::warm_up`] on it returns a [`ChannelSample`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EncoderChannel<D> {
    differentiator: D,
    /// The last `lag + 1` counts, ring-indexed by input index.
    history: [i64; MAX_CHANNEL_LAG + 1],
    seen: usize,
}

impl<D: Differentiator> EncoderChannel<D> {
    /// A channel over `differentiator` (which is reset). Errors if its lag exceeds
    /// [`MAX_CHANNEL_LAG`].
    pub fn new(mut differentiator: D) -> Result<Self, EncoderError> {
        let lag = differentiator.lag();
        if lag > MAX_CHANNEL_LAG {
            return Err(EncoderError::InvalidLag {
                lag,
                window: MAX_CHANNEL_LAG + 1,
            });
        }
        differentiator.reset();
        Ok(Self {
            differentiator,
            history: [0; MAX_CHANNEL_LAG + 1],
            seen: 0,
        })
    }

    /// The differentiator.
    pub fn differentiator(&self) -> &D {
        &self.differentiator
    }

    /// Lag of the derivatives in samples.
    pub fn lag(&self) -> usize {
        self.differentiator.lag()
    }

    /// Delay of the derivatives in s.
    pub fn delay(&self) -> f64 {
        self.differentiator.delay()
    }

    /// Index of the first input that gives a [`ChannelSample`] (the differentiator's warm-up).
    pub fn warm_up(&self) -> usize {
        self.differentiator.warm_up()
    }

    /// Forgets every sample (indices restart at 0).
    pub fn reset(&mut self) {
        self.differentiator.reset();
        self.seen = 0;
    }

    /// Pushes the newest count; `Ok(None)` while the differentiator fills. An error of the
    /// differentiator is passed on and the channel left unchanged (the differentiators of this
    /// crate never refuse a count).
    pub fn push(&mut self, counts: i64) -> Result<Option<ChannelSample>, EncoderError> {
        let out = self.differentiator.step(counts)?;
        let index = self.seen;
        self.history[index % (MAX_CHANNEL_LAG + 1)] = counts;
        self.seen += 1;
        // An answer before `lag` older samples exist has no sample to line up with: none yet.
        let (Some(derivatives), Some(stamp)) = (out, index.checked_sub(self.differentiator.lag()))
        else {
            return Ok(None);
        };
        let q = self.differentiator.quantum();
        Ok(Some(ChannelSample {
            index,
            counts,
            angle: counts as f64 * q,
            stamp,
            angle_at_stamp: self.history[stamp % (MAX_CHANNEL_LAG + 1)] as f64 * q,
            derivatives,
        }))
    }

    /// Reads `encoder` at the true angle `angle` (rad) and pushes the count. The encoder's quantum
    /// should be the differentiator's (e.g. built with `for_encoder`).
    pub fn read(
        &mut self,
        encoder: &mut Encoder,
        angle: f64,
    ) -> Result<Option<ChannelSample>, EncoderError> {
        let counts = encoder.read(angle)?;
        self.push(counts)
    }
}

impl<D: Differentiator> Online for EncoderChannel<D> {
    type Input = i64;
    type Output = Option<ChannelSample>;
    type Error = EncoderError;

    /// [`EncoderChannel::push`].
    fn step(&mut self, counts: i64) -> Result<Option<ChannelSample>, EncoderError> {
        self.push(counts)
    }
}
