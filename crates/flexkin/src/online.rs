//! The one convention of every online (per-sample, `no_std`, allocation-free) part of the crate.
//!
//! An online part is a value that is fed one input per sample and answers at once:
//!
//! ```text
//! fn step(&mut self, input: Self::Input) -> Result<Self::Output, Self::Error>
//! ```
//!
//! - `input` is everything the sample carries (a count, a measurement sample, a set of joint
//!   readings), passed by value (it is `Copy` and small);
//! - `Ok(output)` is the answer for this sample; parts that need a few samples before they can
//!   answer (a window filling) say so in their `Output` (e.g. `Option<_>`), not by an error;
//! - `Err(e)` is a typed error for an input that cannot be used (NaN, overflow); the part's state
//!   is then left as it was before the call, so the caller may skip the sample or hold the last
//!   answer.
//!
//! Implemented by the differentiators ([`crate::encoder::SavitzkyGolay`],
//! [`crate::encoder::SavitzkyGolayRuntime`], [`crate::encoder::ModalKalman`], all through
//! [`crate::encoder::Differentiator`]), the encoder channel ([`crate::encoder::EncoderChannel`]),
//! and the virtual sensors ([`crate::estimator::Estimator`], [`crate::estimator::TipSensor`]).
//! Their older named methods (`push`, `update`, `kinematics`, the estimator's own `step`) stay
//! and compute the same values; generic code uses [`Online::step`].

/// A per-sample online part (module docs give the convention).
pub trait Online {
    /// What one sample carries.
    type Input;
    /// The answer for one sample.
    type Output;
    /// Why an input could not be used (state unchanged).
    type Error;

    /// Consumes one sample and returns the answer for it (module docs).
    fn step(&mut self, input: Self::Input) -> Result<Self::Output, Self::Error>;
}
