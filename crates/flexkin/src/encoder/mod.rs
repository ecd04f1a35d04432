//! Encoder quantisation model, an online differentiator from counts, and encoder-resolution
//! requirements — the "real sensing" questions the paper leaves open (paper §4, docs/design.md §6).
//!
//! Everything here is `no_std` and allocation-free.
//!
//! - [`Encoder`]: an ideal incremental encoder (counts per revolution, sample rate) with optional
//!   deterministic, seeded Gaussian noise ([`SplitMix64`]) added before quantisation.
//! - [`Differentiator`]: the contract every differentiator of counts implements (through
//!   [`Online::step`](crate::online::Online::step)); [`EncoderChannel`] runs one on an encoder's
//!   counts and lines its delayed outputs up with the quantised angle.
//! - [`SavitzkyGolay`]: a fixed-window least-squares polynomial (Savitzky–Golay) differentiator
//!   on the last `N` counts ([`SavitzkyGolayRuntime`]: the same with `N` chosen at run time), giving angle, rate and acceleration at a chosen lag; `3N`
//!   multiply-adds per sample. Its delay, noise gains and accuracy bandwidth are computed from its
//!   coefficients ([`SavitzkyGolay::delay`], [`SavitzkyGolay::noise_gains`],
//!   [`SavitzkyGolay::response_error`], [`SavitzkyGolay::bandwidth`]).
//! - [`ModalKalman`]: a steady-state Kalman observer of the angle as a sum of the link's modes
//!   (frequencies from the modal model): no delay, `≈ 7·S` multiply-adds per sample, and per-mode
//!   outputs that separate modes from one sensor.
//! - [`ModeObserver`]: a steady-state Kalman observer of one modal coordinate measured directly
//!   (a mode amplitude the closed-loop sensor solves) as an oscillator driven by an unknown,
//!   smooth force it estimates: rate and acceleration at the newest sample.
//! - [`required_resolution`]: the paper's open question — for a required tip-deflection,
//!   -velocity or -acceleration accuracy, with the virtual sensor's gain and the differentiator's
//!   noise gains (which encode its bandwidth and the sample rate), the encoder resolution needed.
//!
//! # Derivation of the resolution requirement
//! Rounding to a quantum `q = 2π / counts_per_rev` leaves an error `e` with `|e| ≤ q/2`; when the
//! angle moves many counts per sample it is close to white with standard deviation `q/√12`. A
//! linear differentiator `ŷ⁽ᵈ⁾ = Σ cᵢ yᵢ` (coefficients including `1/hᵈ`) turns it into an output
//! error bounded by `(q/2)·‖c‖₁` (always) with RMS `(q/√12)·‖c‖₂` (white-noise model). The
//! virtual sensor multiplies by its gain `g` (m/rad). Requiring `g·(q/2)·‖c‖₁ ≤ tol`
//! (worst case) or `g·(q/√12)·‖c‖₂ ≤ tol` (RMS) gives the largest admissible `q`, hence the
//! counts per revolution and bits. The differentiator's own bias (finite bandwidth, see
//! [`SavitzkyGolay::response_error`]) is separate and does not shrink with resolution.
//!
//! # Differentiator accuracy: the contract the tests hold
//! Errors are judged against the analytic derivatives at the estimate's time stamp (newest
//! sample minus [`SavitzkyGolay::delay`]; the observer's at the newest sample), so they measure
//! accuracy, not delay. Each differentiator's worst case is derived from its coefficients:
//! `bias + (q/2)‖c‖₁`, the bias from the filter's frequency response at the signal's tones
//! (for [`ModalKalman`], from its impulse response). `tests/flexkin/encoder_accuracy.rs` and
//! `tests/flexkin/encoder_kalman.rs` assert every measured maximum lies below that bound and the
//! quantisation-only RMS within ±25 % of the white-noise prediction `(q/√12)‖c‖₂`, on the tip
//! slope `θ(t) = 1e-2 sin(2π·15.4 t) + 1e-3 sin(2π·96.6 t + 0.7)` rad (the platen's f1, f2;
//! docs/design.md §2) from 2^16 to 2^23 counts per revolution at 1 and 10 kHz. The measured
//! tables are in the README ("Differentiator accuracy").
//!
//! Reading them: at coarse resolution quantisation dominates and a longer window helps; at fine
//! resolution the bias at the second mode dominates and a shorter window (wider bandwidth) helps —
//! the best window depends on the resolution, which is what [`required_resolution`] and
//! [`SavitzkyGolay::response_error`] let a designer trade. A causal Savitzky–Golay filter
//! (`lag = 0`) has no delay but much more acceleration noise and bias: online use needs either
//! the delay or the model-based observer [`ModalKalman`], whose accuracy at fine resolution is
//! limited by the error of its model frequencies, not by the encoder.
//!
//! From one tip-slope encoder the observer also separates the modes by frequency
//! ([`ModalKalman::mode`]): with each mode's share multiplied by its own tip gain, the tip
//! acceleration error on a platen moving in modes 1 + 2 (1e-2 / 1e-3 rad of tip slope, 2^20,
//! 10 kHz) drops well below the paper's one-gain sensor's (the test `mode_separation_fixes_mode_two_error`
//! asserts it; the README gives the numbers).

mod channel;
mod differentiator;
mod error;
mod kalman;
mod mode_observer;
mod quantiser;
mod resolution;
mod rng;
mod savitzky_golay;

pub use channel::{ChannelSample, EncoderChannel, MAX_CHANNEL_LAG};
use differentiator::modulus;
pub use differentiator::{Derivatives, Differentiator, NoiseCriterion, NoiseGains};
pub use error::EncoderError;
pub use kalman::{KalmanOutput, ModalKalman, OscillatorMode};
pub use mode_observer::{ModeEstimate, ModeObserver};
pub use quantiser::{Encoder, MAX_NOISE_COUNTS};
pub use resolution::{AccuracySpec, Quantity, Resolution, required_resolution};
pub use rng::SplitMix64;
pub use savitzky_golay::{MAX_ORDER, MAX_WINDOW, SavitzkyGolay, SavitzkyGolayRuntime};
