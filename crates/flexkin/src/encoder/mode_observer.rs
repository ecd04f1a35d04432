//! The forced-mode observer: one modal coordinate, measured directly, as a damped oscillator
//! driven by an unknown, smooth modal force.

use super::EncoderError;
use crate::math;

/// States of a [`ModeObserver`]: amplitude, its rate, the modal force and its rate.
const N: usize = 4;

/// Steady-state Kalman observer of one modal coordinate `a(t)` (m) measured directly each
/// sample — e.g. a mode amplitude the closed-loop sensor solves from the encoders
/// ([`crate::closed_loop::LoopObserver`]) — with the model
///
/// `ä = −ω² a − 2ζω ȧ + f`,  `f̈ = w`  (`w` white, intensity `forcing_noise`, m²/s⁷)
///
/// i.e. the mode's own dynamics (frequency and damping known from the link's modal model) forced
/// by a modal force per unit modal mass `f` (m/s²) that is unknown but smooth (an integrated
/// random walk: it may ramp, not jump). The force stands for everything the oscillator alone
/// leaves out — the inertial and gravity loads of the robot's motion, the axial-load shift of
/// the frequency, coupling to other modes — so the observer needs no model of them. Measurement:
/// `y = a + v`, `v` white with variance `measurement_variance` (m²), e.g. the encoders'
/// quantisation propagated through the sensor.
///
/// Outputs at the newest sample (**no delay**): `a`, `ȧ` and `ä = −ω² a − 2ζω ȧ + f` from the
/// corrected state. The continuous model is discretised exactly (matrix exponential of the Van
/// Loan block matrix, so the process noise is exact too); the steady-state gain is found at
/// construction by iterating the Riccati recursion. Per sample: 16 + 4 multiply-adds, `no_std`,
/// no allocation. Compared with [`super::ModalKalman`] (a sum of free oscillators seen by one
/// encoder, acceleration `−ω²η − 2ζωη̇` only), this one estimates the force, so forced and
/// quasi-static motion is differentiated rather than attributed to a mode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeObserver {
    phi: [[f64; N]; N],
    gain: [f64; N],
    /// `−ω²`, `−2ζω`: the acceleration's model part.
    acc: [f64; 2],
    /// Innovation variance of the steady state, `H P⁻ Hᵀ + r`, m².
    innovation_variance: f64,
    x: [f64; N],
    started: bool,
}

/// What one [`ModeObserver::update`] returns: the estimate at the newest sample and the
/// innovation it was corrected by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModeEstimate {
    /// Amplitude, m.
    pub value: f64,
    /// Its rate, m/s.
    pub rate: f64,
    /// Its acceleration, m/s².
    pub acceleration: f64,
    /// The estimated modal force per unit modal mass `f`, m/s².
    pub force: f64,
    /// Measurement minus prediction, m (0 on the first sample).
    pub innovation: f64,
}

impl ModeObserver {
    /// An observer of a mode of circular frequency `omega` (rad/s, ≥ 0, `ω h < π`) and damping
    /// ratio `zeta` (`0 ≤ ζ < 1`), sampled at `sample_rate` (Hz), measured with noise variance
    /// `measurement_variance` (m², > 0), forced by an integrated random walk of intensity
    /// `forcing_noise` (m²/s⁷, > 0: larger follows faster forcing, with more noise).
    /// Errors: a non-finite or out-of-range parameter (named), or a Riccati iteration that does
    /// not converge ([`EncoderError::DesignNotConverged`]).
    pub fn new(
        omega: f64,
        zeta: f64,
        sample_rate: f64,
        measurement_variance: f64,
        forcing_noise: f64,
    ) -> Result<Self, EncoderError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(sample_rate) {
            return Err(EncoderError::InvalidParameter("sample rate"));
        }
        let h = 1.0 / sample_rate;
        if !(omega.is_finite() && omega >= 0.0 && omega * h < core::f64::consts::PI) {
            return Err(EncoderError::InvalidRange(
                "mode frequency omega must be finite, >= 0 and below Nyquist (omega / sample_rate < pi)",
            ));
        }
        if !(zeta.is_finite() && (0.0..1.0).contains(&zeta)) {
            return Err(EncoderError::InvalidRange(
                "damping ratio zeta must be finite, >= 0 and < 1",
            ));
        }
        if !pos(measurement_variance) {
            return Err(EncoderError::InvalidParameter("measurement variance"));
        }
        if !pos(forcing_noise) {
            return Err(EncoderError::InvalidParameter("forcing noise"));
        }
        // Scaled states s = D x, D = diag(1, 1/ωs, 1/ωs², 1/ωs³): every entry of the scaled
        // system matrix is O(ωs), so the exponential of A h is well conditioned.
        let ws = omega.max(1.0 / h);
        let mut a = [[0.0; N]; N];
        a[0][1] = ws;
        a[1][0] = -omega * omega / ws;
        a[1][1] = -2.0 * zeta * omega;
        a[1][2] = ws;
        a[2][3] = ws;
        let g3 = 1.0 / (ws * ws * ws); // the noise enters the scaled f̈ row
        // Van Loan: exp([[−A, G q Gᵀ], [0, Aᵀ]] h) = [[·, Φ⁻¹Q], [0, Φᵀ]].
        let mut m = [[0.0; 2 * N]; 2 * N];
        for i in 0..N {
            for j in 0..N {
                m[i][j] = -a[i][j] * h;
                m[N + i][N + j] = a[j][i] * h;
            }
        }
        m[3][N + 3] = forcing_noise * g3 * g3 * h;
        let e = expm(&m);
        let mut phi_s = [[0.0; N]; N];
        let mut phi_inv_q = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                phi_s[i][j] = e[N + j][N + i];
                phi_inv_q[i][j] = e[i][N + j];
            }
        }
        let q_s = mul(&phi_s, &phi_inv_q);
        // Back to SI: Φ = D⁻¹ Φs D, Q = D⁻¹ Qs D⁻ᵀ.
        let d = [1.0, 1.0 / ws, 1.0 / (ws * ws), g3];
        let mut phi = [[0.0; N]; N];
        let mut q = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                phi[i][j] = phi_s[i][j] * d[j] / d[i];
                q[i][j] = 0.5 * (q_s[i][j] + q_s[j][i]) / (d[i] * d[j]);
            }
        }
        let (gain, innovation_variance) =
            riccati(&phi, &q, measurement_variance).ok_or(EncoderError::DesignNotConverged {
                parameters: "omega, zeta, sample_rate, measurement_variance and forcing_noise",
            })?;
        Ok(Self {
            phi,
            gain,
            acc: [-omega * omega, -2.0 * zeta * omega],
            innovation_variance,
            x: [0.0; N],
            started: false,
        })
    }

    /// Steady-state gain (per m of innovation), state order `[a, ȧ, f, ḟ]` in SI units.
    pub fn gain(&self) -> &[f64; N] {
        &self.gain
    }

    /// Steady-state innovation variance `H P⁻ Hᵀ + r`, m²: what a consistent model's
    /// innovations scatter by (their likelihood chooses `forcing_noise` from data alone).
    pub fn innovation_variance(&self) -> f64 {
        self.innovation_variance
    }

    /// Forgets the state (the next measurement re-initialises it).
    pub fn reset(&mut self) {
        self.started = false;
        self.x = [0.0; N];
    }

    /// Advances one sample with no measurement (the model's prediction, `x ← Φ x`) and returns
    /// the estimate there, innovation 0: for a sample whose measurement is not to be trusted
    /// (the closed-loop sensor flagged or refused it). `None` before the first measurement.
    pub fn predict(&mut self) -> Option<ModeEstimate> {
        if !self.started {
            return None;
        }
        let mut xp = [0.0; N];
        for (v, row) in xp.iter_mut().zip(self.phi.iter()) {
            *v = row.iter().zip(self.x.iter()).map(|(p, x)| p * x).sum();
        }
        self.x = xp;
        Some(self.estimate(0.0))
    }

    fn estimate(&self, innovation: f64) -> ModeEstimate {
        let x = &self.x;
        ModeEstimate {
            value: x[0],
            rate: x[1],
            acceleration: self.acc[0] * x[0] + self.acc[1] * x[1] + x[2],
            force: x[2],
            innovation,
        }
    }

    /// Corrects with the newest measurement `y` (m) and returns the estimate at that sample.
    /// The first measurement sets `a = y`, the rest of the state zero (a start-up transient
    /// follows). A non-finite measurement is refused ([`EncoderError::NonFiniteAngle`]), and so
    /// is one whose update would overflow the state ([`EncoderError::InvalidRange`]); the state
    /// is then kept.
    pub fn update(&mut self, y: f64) -> Result<ModeEstimate, EncoderError> {
        if !y.is_finite() {
            return Err(EncoderError::NonFiniteAngle);
        }
        let kept = (self.x, self.started);
        let innovation = if self.started {
            let mut xp = [0.0; N];
            for (v, row) in xp.iter_mut().zip(self.phi.iter()) {
                *v = row.iter().zip(self.x.iter()).map(|(p, x)| p * x).sum();
            }
            let nu = y - xp[0];
            for ((x, p), k) in self.x.iter_mut().zip(xp).zip(self.gain) {
                *x = p + k * nu;
            }
            nu
        } else {
            self.x = [y, 0.0, 0.0, 0.0];
            self.started = true;
            0.0
        };
        let e = self.estimate(innovation);
        if !(e.value + e.rate + e.acceleration + e.force + e.innovation).is_finite() {
            (self.x, self.started) = kept;
            return Err(EncoderError::InvalidRange(
                "measurement: the observer's state would overflow (a reading far beyond any \
                 deflection); refused, the state kept",
            ));
        }
        Ok(e)
    }
}

fn mul<const M: usize>(a: &[[f64; M]; M], b: &[[f64; M]; M]) -> [[f64; M]; M] {
    let mut c = [[0.0; M]; M];
    for i in 0..M {
        for k in 0..M {
            for j in 0..M {
                c[i][j] += a[i][k] * b[k][j];
            }
        }
    }
    c
}

/// `exp(m)` by scaling and squaring with an 18-term Taylor series (the argument scaled to a
/// max-row-sum norm ≤ 1/2, where the truncation error is below 1e-20).
fn expm<const M: usize>(m: &[[f64; M]; M]) -> [[f64; M]; M] {
    let norm = m
        .iter()
        .map(|r| r.iter().map(|v| math::abs(*v)).sum::<f64>())
        .fold(0.0f64, f64::max);
    let mut s = 0u32;
    let mut scale = 1.0;
    while norm * scale > 0.5 && s < 60 {
        scale *= 0.5;
        s += 1;
    }
    let mut a = *m;
    for r in a.iter_mut() {
        for v in r.iter_mut() {
            *v *= scale;
        }
    }
    let mut e = [[0.0; M]; M];
    let mut term = [[0.0; M]; M];
    for i in 0..M {
        e[i][i] = 1.0;
        term[i][i] = 1.0;
    }
    for k in 1..=18 {
        term = mul(&term, &a);
        let inv = 1.0 / k as f64;
        for (er, tr) in e.iter_mut().zip(term.iter_mut()) {
            for (ev, tv) in er.iter_mut().zip(tr.iter_mut()) {
                *tv *= inv;
                *ev += *tv;
            }
        }
    }
    for _ in 0..s {
        e = mul(&e, &e);
    }
    e
}

/// Steady-state a-posteriori gain and innovation variance for `x⁺ = Φx + w`, `y = x₀ + v`.
#[allow(clippy::needless_range_loop)]
fn riccati(phi: &[[f64; N]; N], q: &[[f64; N]; N], r: f64) -> Option<([f64; N], f64)> {
    let mut p = *q;
    let mut k_old = [0.0; N];
    for iter in 0..200_000 {
        // P⁻ = Φ P Φᵀ + Q.
        let t = mul(phi, &p);
        let mut pp = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                pp[i][j] = (0..N).map(|l| t[i][l] * phi[j][l]).sum::<f64>() + q[i][j];
            }
        }
        let s = pp[0][0] + r;
        if !(s.is_finite() && s > 0.0) {
            return None;
        }
        let mut k = [0.0; N];
        for i in 0..N {
            k[i] = pp[i][0] / s;
        }
        for i in 0..N {
            for j in 0..N {
                p[i][j] = pp[i][j] - k[i] * pp[0][j];
            }
        }
        let mut dk = 0.0f64;
        let mut nk = 0.0f64;
        for i in 0..N {
            dk = dk.max(math::abs(k[i] - k_old[i]) / (math::abs(k[i]) + f64::MIN_POSITIVE));
            nk = nk.max(math::abs(k[i]));
        }
        if !nk.is_finite() {
            return None;
        }
        if iter > 10 && dk <= 1e-12 {
            return Some((k, s));
        }
        k_old = k;
    }
    None
}
