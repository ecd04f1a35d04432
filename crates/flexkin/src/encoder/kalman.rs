//! The steady-state modal Kalman observer: the measured angle as a sum of the link's modes.

use super::Differentiator;
use super::{Derivatives, EncoderError, NoiseCriterion, NoiseGains, modulus};
use crate::math;
use crate::online::Online;

/// One oscillator of a [`ModalKalman`] observer: a mode of the link as seen by the encoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OscillatorMode {
    /// Circular natural frequency ω in rad/s (≥ 0; 0 gives a constant-velocity "rigid" part),
    /// e.g. `ModalModel::omega[k]`.
    pub omega: f64,
    /// Damping ratio ζ in `[0, 1)`.
    pub zeta: f64,
    /// Intensity `σ_a` of the white modal acceleration noise driving this mode, in rad·s^-3/2
    /// (process-noise covariance `σ_a² [[h³/3, h²/2], [h²/2, h]]` per sample). Larger values
    /// widen the observer's bandwidth around ω and raise its noise gain.
    pub accel_noise: f64,
}

/// What a [`ModalKalman`] frequency response refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KalmanOutput {
    /// Derivative `d` (0, 1, 2) of the measured angle (sum of all modes).
    Total(usize),
    /// Derivative `d` (0, 1, 2) of mode `k`'s contribution alone.
    Mode(usize, usize),
}

/// Steady-state Kalman observer of the measured angle as a sum of `S/2` damped oscillators (the
/// link's modes, frequencies from the modal model), updated from encoder counts (`no_std`, no
/// allocation; per sample `≈ 7·S` multiply-adds).
///
/// State per mode `k`: its contribution `η_k` (rad) to the measured angle and `η̇_k`; measurement
/// `y = Σ η_k + v`, `v` quantisation (`q²/12`) plus optional encoder noise. Discretisation of each
/// oscillator is exact; the process noise uses the white-acceleration form (accurate for
/// `ω h ≪ 1`). The steady-state gain is found at construction by iterating the Riccati
/// recursion.
///
/// Outputs at the newest sample (**no delay**): angle `Σ η_k`, rate `Σ η̇_k`, and acceleration
/// from the model, `Σ (−ω_k² η_k − 2ζ_k ω_k η̇_k)` — so motion outside the modelled modes (forced,
/// quasi-static) is not differentiated but attributed to the nearest mode. Per-mode outputs
/// ([`Self::mode`]) separate the modes by frequency from a single sensor, which the paper's
/// one-gain sensor cannot do. Bandwidth and noise: [`Self::frequency_response`],
/// [`Self::response_error`], [`Self::noise_gains`] (from the observer's impulse response).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalKalman<const S: usize> {
    /// `phi[i] = [a, b]`: state `i`'s row of its mode's 2×2 transition block.
    phi: [[f64; 2]; S],
    /// `acc[2k] = −ω_k²`, `acc[2k+1] = −2ζ_k ω_k`.
    acc: [f64; S],
    gain: [f64; S],
    x: [f64; S],
    started: bool,
    quantum: f64,
    sample_rate: f64,
}

impl<const S: usize> ModalKalman<S> {
    /// An observer for `modes` (exactly `S/2` of them), counts of `quantum` rad at `sample_rate`
    /// Hz, extra Gaussian encoder noise `noise_counts` (counts, ≥ 0) beside quantisation.
    /// Errors on invalid parameters, `ω h ≥ π` (mode above Nyquist) or a Riccati iteration that
    /// does not converge.
    pub fn new(
        modes: &[OscillatorMode],
        quantum: f64,
        sample_rate: f64,
        noise_counts: f64,
    ) -> Result<Self, EncoderError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(quantum) {
            return Err(EncoderError::InvalidParameter("quantum"));
        }
        if !pos(sample_rate) {
            return Err(EncoderError::InvalidParameter("sample rate"));
        }
        if !(noise_counts.is_finite() && noise_counts >= 0.0) {
            return Err(EncoderError::InvalidNoise);
        }
        if S == 0 || !S.is_multiple_of(2) || modes.len() != S / 2 {
            return Err(EncoderError::InvalidParameter(
                "mode count (S must be 2 × number of modes)",
            ));
        }
        let h = 1.0 / sample_rate;
        let mut phi = [[0.0; 2]; S];
        let mut acc = [0.0; S];
        let mut qn = [[0.0; 2]; S];
        for (k, m) in modes.iter().enumerate() {
            if !(m.omega.is_finite() && m.omega >= 0.0 && m.omega * h < core::f64::consts::PI) {
                return Err(EncoderError::InvalidRange(
                    "mode frequency omega must be finite, >= 0 and below Nyquist (omega / sample_rate < pi)",
                ));
            }
            if !(m.zeta.is_finite() && (0.0..1.0).contains(&m.zeta)) {
                return Err(EncoderError::InvalidRange(
                    "damping ratio zeta must be finite, >= 0 and < 1",
                ));
            }
            if !pos(m.accel_noise) {
                return Err(EncoderError::InvalidParameter("mode acceleration noise"));
            }
            let (w, z) = (m.omega, m.zeta);
            let block = if w == 0.0 {
                [[1.0, h], [0.0, 1.0]]
            } else {
                let wd = w * math::sqrt(1.0 - z * z);
                let (s, c) = math::sin_cos(wd * h);
                let e = math::exp(-z * w * h);
                let zr = z * w / wd;
                [
                    [e * (c + zr * s), e * s / wd],
                    [-e * w * w * s / wd, e * (c - zr * s)],
                ]
            };
            phi[2 * k] = block[0];
            phi[2 * k + 1] = block[1];
            acc[2 * k] = -w * w;
            acc[2 * k + 1] = -2.0 * z * w;
            let sa2 = m.accel_noise * m.accel_noise;
            qn[2 * k] = [sa2 * h * h * h / 3.0, sa2 * h * h / 2.0];
            qn[2 * k + 1] = [sa2 * h * h / 2.0, sa2 * h];
        }
        let r = quantum * quantum * (1.0 / 12.0 + noise_counts * noise_counts);
        let gain = Self::riccati(&phi, &qn, r).ok_or(EncoderError::DesignNotConverged {
            parameters: "accel_noise, noise_counts, quantum and sample_rate",
        })?;
        Ok(Self {
            phi,
            acc,
            gain,
            x: [0.0; S],
            started: false,
            quantum,
            sample_rate,
        })
    }

    /// Steady-state Kalman gain (a posteriori form) by iterating the Riccati recursion.
    #[allow(clippy::needless_range_loop)]
    fn riccati(phi: &[[f64; 2]; S], qn: &[[f64; 2]; S], r: f64) -> Option<[f64; S]> {
        let blk = |i: usize| i & !1;
        let mut p = [[0.0f64; S]; S];
        let mut k_old = [0.0f64; S];
        for iter in 0..1_000_000 {
            // Pp = Φ P Φᵀ + Q (Φ block-diagonal).
            let mut t = [[0.0f64; S]; S]; // Φ P
            for i in 0..S {
                let b = blk(i);
                for j in 0..S {
                    t[i][j] = phi[i][0] * p[b][j] + phi[i][1] * p[b + 1][j];
                }
            }
            let mut pp = [[0.0f64; S]; S];
            for i in 0..S {
                for j in 0..S {
                    let b = blk(j);
                    pp[i][j] = t[i][b] * phi[j][0] + t[i][b + 1] * phi[j][1];
                }
                let b = blk(i);
                pp[i][b] += qn[i][0];
                pp[i][b + 1] += qn[i][1];
            }
            // H = [1, 0, 1, 0, …].
            let mut ph = [0.0f64; S];
            let mut hph = 0.0;
            for i in 0..S {
                ph[i] = (0..S).step_by(2).map(|j| pp[i][j]).sum();
                if i % 2 == 0 {
                    hph += ph[i];
                }
            }
            let sden = hph + r;
            if !(sden.is_finite() && sden > 0.0) {
                return None;
            }
            let mut k = [0.0f64; S];
            for i in 0..S {
                k[i] = ph[i] / sden;
            }
            for i in 0..S {
                for j in 0..S {
                    p[i][j] = pp[i][j] - k[i] * ph[j];
                }
            }
            let (mut dk, mut nk) = (0.0f64, 0.0f64);
            for i in 0..S {
                dk = dk.max(math::abs(k[i] - k_old[i]));
                nk = nk.max(math::abs(k[i]));
            }
            if !nk.is_finite() {
                return None;
            }
            if iter > 10 && dk <= 1e-13 * nk {
                return Some(k);
            }
            k_old = k;
        }
        None
    }

    /// The steady-state gain (per rad of innovation), state order `[η_0, η̇_0, η_1, η̇_1, …]`.
    pub fn gain(&self) -> &[f64; S] {
        &self.gain
    }

    /// Forgets the state (the next count re-initialises it).
    pub fn reset(&mut self) {
        self.started = false;
        self.x = [0.0; S];
    }

    #[inline]
    fn predict(&self, x: &[f64; S]) -> [f64; S] {
        let mut xp = [0.0; S];
        for (i, (v, p)) in xp.iter_mut().zip(self.phi.iter()).enumerate() {
            let b = i & !1;
            *v = p[0] * x[b] + p[1] * x[b + 1];
        }
        xp
    }

    #[inline]
    fn correct(&self, xp: &mut [f64; S], innovation: f64) {
        for (x, k) in xp.iter_mut().zip(self.gain.iter()) {
            *x += k * innovation;
        }
    }

    fn outputs(&self, x: &[f64; S]) -> Derivatives {
        let (mut a, mut r, mut c) = (0.0, 0.0, 0.0);
        for k in (0..S).step_by(2) {
            a += x[k];
            r += x[k + 1];
            c += self.acc[k] * x[k] + self.acc[k + 1] * x[k + 1];
        }
        Derivatives {
            angle: a,
            rate: r,
            acceleration: c,
            delay: 0.0,
        }
    }

    /// Pushes the newest count and returns angle, rate and acceleration at that sample (see
    /// [`Self::update`]).
    pub fn push(&mut self, counts: i64) -> Derivatives {
        let y = counts as f64 * self.quantum;
        self.advance(y)
    }

    /// Updates from an angle reading in rad (any angle sensor; [`Self::push`] for counts).
    /// The first reading initialises the lowest mode's `η` to it (a start-up transient of
    /// [`Self::settling_samples`] follows). A non-finite reading is rejected and the state kept.
    pub fn update(&mut self, angle: f64) -> Result<Derivatives, EncoderError> {
        if !angle.is_finite() {
            return Err(EncoderError::NonFiniteAngle);
        }
        Ok(self.advance(angle))
    }

    fn advance(&mut self, y: f64) -> Derivatives {
        if !self.started {
            self.x = [0.0; S];
            self.x[0] = y;
            self.started = true;
            return self.outputs(&self.x);
        }
        let mut xp = self.predict(&self.x);
        let yp: f64 = (0..S).step_by(2).map(|i| xp[i]).sum();
        self.correct(&mut xp, y - yp);
        self.x = xp;
        self.outputs(&self.x)
    }

    /// Samples until the observer's state impulse response has decayed to `tolerance` of its
    /// peak (≤ 10⁶): the start-up and disturbance settling time in samples. `None` for a bad
    /// tolerance or no decay within 10⁶ samples.
    pub fn settling_samples(&self, tolerance: f64) -> Option<usize> {
        if !(tolerance.is_finite() && tolerance > 0.0 && tolerance < 1.0) {
            return None;
        }
        let mut x = self.gain;
        let mut peak = 0.0f64;
        for j in 0..1_000_000 {
            let size = x.iter().fold(0.0f64, |m, v| m.max(math::abs(*v)));
            peak = peak.max(size);
            if j > 0 && size <= tolerance * peak {
                return Some(j);
            }
            let mut xp = self.predict(&x);
            let yp: f64 = (0..S).step_by(2).map(|i| xp[i]).sum();
            self.correct(&mut xp, -yp);
            x = xp;
        }
        None
    }

    /// Mode `k`'s contribution `[η_k, η̇_k, η̈_k]` (rad, rad/s, rad/s², model acceleration) after
    /// the last [`push`](Self::push); `None` if `k ≥ S/2`.
    pub fn mode(&self, k: usize) -> Option<[f64; 3]> {
        (2 * k + 1 < S).then(|| {
            let (e, ed) = (self.x[2 * k], self.x[2 * k + 1]);
            [e, ed, self.acc[2 * k] * e + self.acc[2 * k + 1] * ed]
        })
    }

    fn output_row(&self, out: KalmanOutput) -> Option<[f64; S]> {
        let mut c = [0.0; S];
        let (range, d) = match out {
            KalmanOutput::Total(d) => ((0, S / 2), d),
            KalmanOutput::Mode(k, d) if k < S / 2 => ((k, k + 1), d),
            KalmanOutput::Mode(..) => return None,
        };
        for k in range.0..range.1 {
            match d {
                0 => c[2 * k] = 1.0,
                1 => c[2 * k + 1] = 1.0,
                2 => {
                    c[2 * k] = self.acc[2 * k];
                    c[2 * k + 1] = self.acc[2 * k + 1];
                }
                _ => return None,
            }
        }
        Some(c)
    }

    /// Walks the observer's impulse response for output row `c` until it has decayed to 1e-16 of
    /// its largest value (or 10⁶ samples), calling `f(j, h_j)`.
    fn impulse(&self, c: &[f64; S], mut f: impl FnMut(usize, f64)) {
        let dot = |x: &[f64; S]| -> f64 { x.iter().zip(c.iter()).map(|(a, b)| a * b).sum() };
        let mut x = self.gain; // response to a unit reading at j = 0 from zero state
        let mut peak = 0.0f64;
        for j in 0..1_000_000 {
            let hj = dot(&x);
            f(j, hj);
            let size = x.iter().fold(0.0f64, |m, v| m.max(math::abs(*v)));
            peak = peak.max(size);
            if j > 10 && size <= 1e-16 * peak {
                break;
            }
            let mut xp = self.predict(&x);
            let yp: f64 = (0..S).step_by(2).map(|i| xp[i]).sum();
            self.correct(&mut xp, -yp);
            x = xp;
        }
    }

    /// Complex frequency response `(re, im)` of `out` to a unit reading `e^{iωt}` (rad), relative
    /// to `e^{iωt}` at the output sample; `None` for bad arguments. The ideal for
    /// `Total(d)` is `(iω)ᵈ`.
    pub fn frequency_response(&self, out: KalmanOutput, omega: f64) -> Option<(f64, f64)> {
        if !omega.is_finite() || omega < 0.0 {
            return None;
        }
        let c = self.output_row(out)?;
        let h = 1.0 / self.sample_rate;
        let (mut re, mut im) = (0.0, 0.0);
        self.impulse(&c, |j, hj| {
            let (s, co) = math::sin_cos(omega * j as f64 * h);
            re += hj * co;
            im -= hj * s;
        });
        Some((re, im))
    }

    /// Bias of total derivative `d` for a unit sinusoid of circular frequency `omega`:
    /// `|H_d(ω) − (iω)ᵈ|` (rad/sᵈ per rad), as [`SavitzkyGolay::response_error`](super::SavitzkyGolay::response_error) (`None` also
    /// when it overflows).
    pub fn response_error(&self, d: usize, omega: f64) -> Option<f64> {
        let (mut re, mut im) = self.frequency_response(KalmanOutput::Total(d), omega)?;
        match d {
            0 => re -= 1.0,
            1 => im -= omega,
            _ => re += omega * omega,
        }
        modulus(re, im)
    }

    /// Output noise of `out` per unit input noise: 2-norm (RMS) or 1-norm (worst case) of the
    /// observer's impulse response. `None` for an invalid output.
    pub fn noise_gain(&self, out: KalmanOutput, criterion: NoiseCriterion) -> Option<f64> {
        let c = self.output_row(out)?;
        let mut acc = 0.0;
        self.impulse(&c, |_, hj| {
            acc += match criterion {
                NoiseCriterion::Rms => hj * hj,
                NoiseCriterion::WorstCase => math::abs(hj),
            }
        });
        Some(match criterion {
            NoiseCriterion::Rms => math::sqrt(acc),
            NoiseCriterion::WorstCase => acc,
        })
    }

    /// [`Self::noise_gain`] of the total angle, rate and acceleration, for
    /// [`required_resolution`](crate::encoder::required_resolution). `position` is the filtered angle's gain.
    pub fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        let g = |d| {
            self.noise_gain(KalmanOutput::Total(d), criterion)
                .unwrap_or(f64::INFINITY)
        };
        NoiseGains {
            position: g(0),
            rate: g(1),
            acceleration: g(2),
        }
    }
}

impl<const S: usize> Online for ModalKalman<S> {
    type Input = i64;
    type Output = Option<Derivatives>;
    type Error = EncoderError;

    /// [`ModalKalman::push`]: always `Some` (the observer answers from its first count on).
    #[inline]
    fn step(&mut self, counts: i64) -> Result<Option<Derivatives>, EncoderError> {
        Ok(Some(self.push(counts)))
    }
}

impl<const S: usize> Differentiator for ModalKalman<S> {
    fn quantum(&self) -> f64 {
        self.quantum
    }
    fn sample_rate(&self) -> f64 {
        self.sample_rate
    }
    /// 0: the observer's outputs refer to the newest sample.
    fn lag(&self) -> usize {
        0
    }
    fn delay(&self) -> f64 {
        0.0
    }
    /// 0: the first count gives an output (after a start-up transient of
    /// [`ModalKalman::settling_samples`]).
    fn warm_up(&self) -> usize {
        0
    }
    fn reset(&mut self) {
        ModalKalman::reset(self)
    }
    fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        ModalKalman::noise_gains(self, criterion)
    }
    fn response_error(&self, d: usize, omega: f64) -> Option<f64> {
        ModalKalman::response_error(self, d, omega)
    }
}
