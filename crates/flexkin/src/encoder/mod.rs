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
//! # Differentiator accuracy
//! Measured by the test `tests/flexkin/encoder_accuracy.rs` on the tip slope
//! `θ(t) = 1e-2 sin(2π·15.4 t) + 1e-3 sin(2π·96.6 t + 0.7)` rad (the platen's f1, f2; docs/design.md
//! §2), 1 s, quantised by rounding, noiseless encoder. Errors are against the analytic derivatives
//! at the estimate's time stamp (newest sample minus [`SavitzkyGolay::delay`]), so they measure
//! accuracy, not delay. "(bound)" is the derived worst case `bias + (q/2)‖c‖₁` (bias from the
//! filter's frequency response at the two tones); the tests assert every measured maximum is
//! below it and that the quantisation-only RMS is within ±25% of the white-noise prediction
//! `(q/√12)‖c‖₂`. Percentages are of the peak rate 1.575 rad/s and peak acceleration 462 rad/s²
//! (sums of the tones' amplitudes). Multiply by the tip gain 0.29059 m/rad for the tip
//! deflection rate (m/s) and acceleration (m/s²).
//!
//! | counts/rev | f_s | SG (N, order, lag) | delay | rate max err, rad/s (bound) | % of 1.575 | acc max err, rad/s² (bound) | % of 462 | quantisation-only acc rms: meas / pred |
//! |---|---|---|---|---|---|---|---|---|
//! | 2^16 | 1 kHz | 9, 4, 4 | 4.0 ms | 6.73e-2 (8.89e-2) | 4.27% | 4.96e1 (7.46e1) | 10.74% | 1.23e1 / 1.23e1 |
//! | 2^16 | 1 kHz | 7, 4, 3 | 3.0 ms | 5.49e-2 (7.13e-2) | 3.49% | 7.48e1 (1.02e2) | 16.19% | 2.58e1 / 2.56e1 |
//! | 2^16 | 10 kHz | 41, 4, 20 | 2.0 ms | 3.77e-2 (9.39e-2) | 2.40% | 9.72e1 (2.43e2) | 21.05% | 2.21e1 / 2.43e1 |
//! | 2^16 | 10 kHz | 21, 4, 10 | 1.0 ms | 9.75e-2 (1.78e-1) | 6.19% | 6.01e2 (9.44e2) | 130.03% | 1.24e2 / 1.32e2 |
//! | 2^20 | 1 kHz | 9, 4, 4 | 4.0 ms | 4.56e-2 (4.75e-2) | 2.90% | 1.81e1 (1.99e1) | 3.92% | 7.51e-1 / 7.67e-1 |
//! | 2^20 | 1 kHz | 7, 4, 3 | 3.0 ms | 1.73e-2 (1.88e-2) | 1.10% | 9.06e0 (1.11e1) | 1.96% | 1.62e0 / 1.60e0 |
//! | 2^20 | 10 kHz | 41, 4, 20 | 2.0 ms | 4.41e-3 (8.43e-3) | 0.28% | 5.75e0 (1.62e1) | 1.25% | 1.52e0 / 1.52e0 |
//! | 2^20 | 10 kHz | 21, 4, 10 | 1.0 ms | 5.70e-3 (1.13e-2) | 0.36% | 3.26e1 (5.91e1) | 7.06% | 8.20e0 / 8.23e0 |
//! | 2^23 | 1 kHz | 9, 4, 4 | 4.0 ms | 4.49e-2 (4.51e-2) | 2.85% | 1.64e1 (1.67e1) | 3.56% | 9.64e-2 / 9.58e-2 |
//! | 2^23 | 1 kHz | 7, 4, 3 | 3.0 ms | 1.56e-2 (1.58e-2) | 0.99% | 5.54e0 (5.79e0) | 1.20% | 1.97e-1 / 2.00e-1 |
//! | 2^23 | 10 kHz | 41, 4, 20 | 2.0 ms | 2.91e-3 (3.44e-3) | 0.18% | 1.62e0 (2.94e0) | 0.35% | 1.87e-1 / 1.90e-1 |
//! | 2^23 | 10 kHz | 21, 4, 10 | 1.0 ms | 8.91e-4 (1.58e-3) | 0.06% | 3.96e0 (7.45e0) | 0.86% | 1.02e0 / 1.03e0 |
//!
//! Reading it: at coarse resolution quantisation dominates and a longer window helps; at fine
//! resolution the bias at 96.6 Hz dominates and a shorter window (wider bandwidth) helps — the
//! best window depends on the resolution, which is what [`required_resolution`] and
//! [`SavitzkyGolay::response_error`] let a designer trade. The causal filter (`lag = 0`) has no
//! delay but, for `N = 7`, order 4 at 1 kHz, 4.7× the acceleration noise and a bias of 193 vs
//! 5 rad/s² on this signal: online use needs either the delay or a model-based observer.
//!
//! **The model-based observer** [`ModalKalman`] (two oscillators, `σ_a = 0.1` rad·s^-3/2 each,
//! same signal, errors at the newest sample — no delay; measured by `tests/flexkin/encoder_kalman.rs`
//! after its settling time, with the same kind of derived bound, here from the observer's
//! impulse response). "FEM 3-el" uses the 3-element model's f1, f2 (+0.1%, +0.35% off the
//! signal's): the resulting bias, not resolution, limits acceleration at 2^20 and finer.
//!
//! | counts/rev | f_s | model frequencies | settling (1e-9) | rate max err, rad/s (bound) | % of 1.575 | acc max err, rad/s² (bound) | % of 462 | quantisation-only acc rms: meas / pred |
//! |---|---|---|---|---|---|---|---|---|
//! | 2^16 | 1 kHz | FEM 3-el 15.42, 96.94 Hz | 210 ms | 4.21e-2 (6.50e-2) | 2.68% | 1.90e1 (3.20e1) | 4.11% | 3.23e0 / 2.93e0 |
//! | 2^16 | 1 kHz | exact 15.4, 96.6 Hz | 215 ms | 2.40e-2 (4.64e-2) | 1.52% | 1.06e1 (2.26e1) | 2.29% | 3.22e0 / 2.91e0 |
//! | 2^16 | 10 kHz | FEM 3-el 15.42, 96.94 Hz | 79 ms | 2.44e-2 (7.54e-2) | 1.55% | 8.69e0 (3.00e1) | 1.88% | 1.17e0 / 1.25e0 |
//! | 2^16 | 10 kHz | exact 15.4, 96.6 Hz | 80 ms | 1.70e-2 (6.52e-2) | 1.08% | 4.18e0 (2.36e1) | 0.90% | 1.16e0 / 1.24e0 |
//! | 2^20 | 1 kHz | FEM 3-el 15.42, 96.94 Hz | 98 ms | 8.02e-3 (9.70e-3) | 0.51% | 5.69e0 (7.44e0) | 1.23% | 6.44e-1 / 6.53e-1 |
//! | 2^20 | 1 kHz | exact 15.4, 96.6 Hz | 99 ms | 5.88e-3 (7.11e-3) | 0.37% | 1.72e0 (2.60e0) | 0.37% | 6.42e-1 / 6.50e-1 |
//! | 2^20 | 10 kHz | FEM 3-el 15.42, 96.94 Hz | 89 ms | 7.63e-3 (1.21e-2) | 0.48% | 6.00e0 (8.82e0) | 1.30% | 5.16e-1 / 5.15e-1 |
//! | 2^20 | 10 kHz | exact 15.4, 96.6 Hz | 90 ms | 6.22e-3 (1.02e-2) | 0.40% | 1.70e0 (4.13e0) | 0.37% | 5.14e-1 / 5.13e-1 |
//! | 2^23 | 1 kHz | FEM 3-el 15.42, 96.94 Hz | 92 ms | 2.51e-3 (2.76e-3) | 0.16% | 4.79e0 (5.00e0) | 1.04% | 1.67e-1 / 1.64e-1 |
//! | 2^23 | 1 kHz | exact 15.4, 96.6 Hz | 92 ms | 1.34e-3 (1.46e-3) | 0.09% | 4.47e-1 (5.59e-1) | 0.10% | 1.67e-1 / 1.63e-1 |
//! | 2^23 | 10 kHz | FEM 3-el 15.42, 96.94 Hz | 70 ms | 2.95e-3 (3.63e-3) | 0.19% | 4.95e0 (5.53e0) | 1.07% | 3.28e-1 / 3.31e-1 |
//! | 2^23 | 10 kHz | exact 15.4, 96.6 Hz | 70 ms | 2.69e-3 (3.07e-3) | 0.17% | 9.98e-1 (1.28e0) | 0.22% | 3.27e-1 / 3.30e-1 |
//!
//! From one tip-slope encoder the observer also separates the modes by frequency
//! ([`ModalKalman::mode`]): with each mode's share multiplied by its own tip gain, the tip
//! acceleration error on a platen moving in modes 1 + 2 (1e-2 / 1e-3 rad of tip slope, 2^20,
//! 10 kHz) drops from 132% (the paper's one-gain sensor) to 0.24% (`mode_separation_fixes_mode_two_error`).

mod channel;
mod differentiator;
mod error;
mod kalman;
mod quantiser;
mod resolution;
mod rng;
mod savitzky_golay;

pub use channel::{ChannelSample, EncoderChannel, MAX_CHANNEL_LAG};
use differentiator::modulus;
pub use differentiator::{Derivatives, Differentiator, NoiseCriterion, NoiseGains};
pub use error::EncoderError;
pub use kalman::{KalmanOutput, ModalKalman, OscillatorMode};
pub use quantiser::{Encoder, MAX_NOISE_COUNTS};
pub use resolution::{AccuracySpec, Quantity, Resolution, required_resolution};
pub use rng::SplitMix64;
pub use savitzky_golay::{MAX_ORDER, MAX_WINDOW, SavitzkyGolay, SavitzkyGolayRuntime};
