//! Savitzky–Golay differentiators: a least-squares polynomial on the last `N` counts, `N` chosen
//! at run time ([`SavitzkyGolayRuntime`], up to a fixed capacity) or at compile time
//! ([`SavitzkyGolay<N>`], the same code with `N` a constant).

use super::{
    Derivatives, Differentiator, Encoder, EncoderError, NoiseCriterion, NoiseGains, modulus,
};
use crate::math;
use crate::online::Online;

/// Largest polynomial order supported by the Savitzky–Golay differentiators.
pub const MAX_ORDER: usize = 4;

/// Default capacity of [`SavitzkyGolayRuntime`]: the longest window it accepts, in samples
/// (64 samples are 6.4 ms at 10 kHz; a longer window's bandwidth is below the platen's f1).
pub const MAX_WINDOW: usize = 64;

/// Savitzky–Golay differentiator on the last `N` encoder counts, `N` chosen at run time up to the
/// capacity `CAP` ([`MAX_WINDOW`] by default; `no_std`, no allocation, `3N` multiply-adds per
/// sample). [`SavitzkyGolay<N>`] is the same filter with `N` fixed at compile time; both give
/// bit-identical outputs.
///
/// A polynomial of order `p` (2..=4) is least-squares fitted to the last `N` samples and its
/// value, first and second derivatives are evaluated `lag` samples before the newest
/// (`lag = (N−1)/2` is the centred, linear-phase filter with the lowest noise; `lag = 0` is causal
/// with no delay but a larger noise gain and bias). The outputs are exact for any polynomial
/// signal of order ≤ `p`.
///
/// - **Delay**: `lag / f_s` s (the time stamp of the output, [`Self::delay`]).
/// - **Bandwidth**: the filter passes a sinusoid of frequency `f` with the error
///   [`Self::response_error`]; [`Self::bandwidth`] returns the frequency up to which the error
///   stays below a relative tolerance. For `N = 9, p = 4` at 1 kHz the 1% acceleration bandwidth
///   is ≈ 0.06 f_s; for the centred filter it grows roughly as `f_s / N`.
/// - **Noise**: [`Self::noise_gains`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SavitzkyGolayRuntime<const CAP: usize = MAX_WINDOW> {
    /// `coef[d][i]`: weight of sample `i` (0 = oldest) for derivative `d`, including `1/hᵈ` and
    /// the quantum (input in counts, output in rad, rad/s, rad/s²).
    coef: [[f64; CAP]; 3],
    buf: [i64; CAP],
    /// Window length `N ≤ CAP` in samples.
    window: usize,
    head: usize,
    filled: usize,
    lag: usize,
    order: usize,
    sample_rate: f64,
    quantum: f64,
}

impl<const CAP: usize> SavitzkyGolayRuntime<CAP> {
    /// A differentiator on the last `window` counts (`window ≤ CAP`) of quantum `quantum`
    /// rad/count sampled at `sample_rate` Hz, polynomial order `order` (2..=4), output `lag`
    /// samples before the newest (`lag < window`).
    // Index loops: small dense linear algebra reads clearer with explicit indices.
    #[allow(clippy::needless_range_loop)]
    pub fn new(
        window: usize,
        quantum: f64,
        sample_rate: f64,
        order: usize,
        lag: usize,
    ) -> Result<Self, EncoderError> {
        if !(quantum.is_finite() && quantum > 0.0) {
            return Err(EncoderError::InvalidParameter("quantum"));
        }
        if !(sample_rate.is_finite() && sample_rate > 0.0) {
            return Err(EncoderError::InvalidParameter("sample rate"));
        }
        if window > CAP {
            return Err(EncoderError::WindowTooLong {
                window,
                capacity: CAP,
            });
        }
        let n = window;
        if !(2..=MAX_ORDER).contains(&order) || n < order + 1 {
            return Err(EncoderError::InvalidWindow { window, order });
        }
        if lag >= n {
            return Err(EncoderError::InvalidLag { lag, window });
        }
        let h = 1.0 / sample_rate;
        let p1 = order + 1;
        // Sample offsets from the evaluation instant, in units of `m` samples (conditioning).
        let m = if n > 2 { (n - 1) as f64 / 2.0 } else { 1.0 };
        let s = |i: usize| (i as f64 - (n - 1) as f64 + lag as f64) / m;
        // Normal equations (VᵀV) Z = Vᵀ, V[i][j] = s_iʲ; Z row d gives the d-th coefficient.
        let mut a = [[0.0f64; MAX_ORDER + 1]; MAX_ORDER + 1];
        let mut z = [[0.0f64; CAP]; MAX_ORDER + 1];
        for i in 0..n {
            let si = s(i);
            let mut pw = [1.0f64; 2 * MAX_ORDER + 1];
            for k in 1..2 * p1 - 1 {
                pw[k] = pw[k - 1] * si;
            }
            for r in 0..p1 {
                for c in 0..p1 {
                    a[r][c] += pw[r + c];
                }
                z[r][i] = pw[r];
            }
        }
        // Gauss–Jordan with partial pivoting (VᵀV is SPD for n ≥ p+1 distinct points).
        for col in 0..p1 {
            let piv = (col..p1)
                .max_by(|&x, &y| math::abs(a[x][col]).total_cmp(&math::abs(a[y][col])))
                .unwrap_or(col);
            a.swap(col, piv);
            z.swap(col, piv);
            let d = a[col][col];
            if math::abs(d).partial_cmp(&0.0) != Some(core::cmp::Ordering::Greater) {
                return Err(EncoderError::InvalidWindow { window, order });
            }
            for c in 0..p1 {
                a[col][c] /= d;
            }
            for i in 0..n {
                z[col][i] /= d;
            }
            for r in 0..p1 {
                if r != col {
                    let f = a[r][col];
                    for c in 0..p1 {
                        a[r][c] -= f * a[col][c];
                    }
                    for i in 0..n {
                        z[r][i] -= f * z[col][i];
                    }
                }
            }
        }
        let mut coef = [[0.0; CAP]; 3];
        // d-th derivative at s = 0 is d!·a_d, per (m·h)ᵈ seconds.
        let scale = [quantum, quantum / (m * h), 2.0 * quantum / (m * h * m * h)];
        // Every product the differentiator forms must stay finite: `coef · Δcounts` for count
        // differences up to 2^64 summed over the window, `coef / quantum`
        // ([`Self::coefficients`]), the delay `lag / sample_rate`, and `h` itself.
        let span = n as f64 * (u64::MAX as f64);
        for d in 0..3 {
            for i in 0..n {
                coef[d][i] = z[d][i] * scale[d];
                let c = coef[d][i];
                if !((c * span).is_finite() && (c / quantum).is_finite()) {
                    return Err(EncoderError::OutOfRange(
                        "differentiator coefficients overflow for this quantum and sample rate",
                    ));
                }
            }
        }
        if !(h.is_finite()
            && (lag as f64 / sample_rate).is_finite()
            && (quantum * span).is_finite())
        {
            return Err(EncoderError::OutOfRange(
                "sample period or delay overflows for this sample rate",
            ));
        }
        Ok(Self {
            coef,
            buf: [0; CAP],
            window,
            head: 0,
            filled: 0,
            lag,
            order,
            sample_rate,
            quantum,
        })
    }

    /// A differentiator on `window` counts matched to `encoder`'s quantum and sample rate.
    pub fn for_encoder(
        encoder: &Encoder,
        window: usize,
        order: usize,
        lag: usize,
    ) -> Result<Self, EncoderError> {
        Self::new(window, encoder.quantum(), encoder.sample_rate(), order, lag)
    }

    /// Window length `N` in samples.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Quantum of the counts in rad.
    pub fn quantum(&self) -> f64 {
        self.quantum
    }

    /// Sample rate in Hz.
    pub fn sample_rate(&self) -> f64 {
        self.sample_rate
    }

    /// Polynomial order.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Lag of the output in samples.
    pub fn lag(&self) -> usize {
        self.lag
    }

    /// Delay of the output (age of its time stamp relative to the newest sample) in s.
    pub fn delay(&self) -> f64 {
        self.lag as f64 / self.sample_rate
    }

    /// Forgets all samples.
    pub fn reset(&mut self) {
        self.filled = 0;
        self.head = 0;
    }

    /// Pushes the newest count; returns the derivatives once `N` samples have arrived.
    pub fn push(&mut self, counts: i64) -> Option<Derivatives> {
        self.push_window(counts, self.window)
    }

    /// [`Self::push`] with the window passed in: `n == self.window` always. Inlined so that
    /// [`SavitzkyGolay<N>`] passes its `N` as a constant and keeps its unrolled loops.
    #[inline(always)]
    fn push_window(&mut self, counts: i64, n: usize) -> Option<Derivatives> {
        debug_assert_eq!(n, self.window);
        self.buf[self.head] = counts;
        self.head = (self.head + 1) % n;
        if self.filled < n {
            self.filled += 1;
        }
        if self.filled < n {
            return None;
        }
        // Work relative to the newest count: exact in f64 and keeps the sums small.
        let newest = counts;
        let mut out = [0.0f64; 3];
        for i in 0..n {
            let c = self.buf[(self.head + i) % n].wrapping_sub(newest) as f64;
            out[0] += self.coef[0][i] * c;
            out[1] += self.coef[1][i] * c;
            out[2] += self.coef[2][i] * c;
        }
        Some(Derivatives {
            angle: out[0] + newest as f64 * self.quantum,
            rate: out[1],
            acceleration: out[2],
            delay: self.delay(),
        })
    }

    /// Coefficients (in rad/sᵈ per rad of input, oldest sample first, `N` of them) for
    /// derivative `d` ≤ 2.
    pub fn coefficients(&self, d: usize) -> Option<impl ExactSizeIterator<Item = f64> + '_> {
        let q = self.quantum;
        Some(self.coef.get(d)?[..self.window].iter().map(move |v| v / q))
    }

    /// Output noise per unit input noise (rad) for angle, rate, acceleration: `‖c‖₂` (RMS) or
    /// `‖c‖₁` (worst case). `position` is 1: the deflection uses the raw reading, undelayed.
    pub fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        let norm = |d: usize| {
            let mut acc = 0.0;
            for i in 0..self.window {
                let c = self.coef[d][i] / self.quantum;
                acc += match criterion {
                    NoiseCriterion::Rms => c * c,
                    NoiseCriterion::WorstCase => math::abs(c),
                };
            }
            match criterion {
                NoiseCriterion::Rms => math::sqrt(acc),
                NoiseCriterion::WorstCase => acc,
            }
        };
        NoiseGains {
            position: 1.0,
            rate: norm(1),
            acceleration: norm(2),
        }
    }

    /// Bias of derivative `d` (0, 1, 2) for a unit-amplitude sinusoid of circular frequency
    /// `omega` (rad/s): `|Σ cᵢ e^{iω uᵢ h} − (iω)ᵈ|` with `uᵢ h` the sample times relative to the
    /// output time stamp. A sinusoid of amplitude `A` is differentiated with an error of at most
    /// `A` times this (rad/sᵈ), independent of resolution. `None` for `d > 2`, bad `omega`, or an
    /// `omega` so large that the error overflows `f64` (`ω² > 1.8e308` for `d = 2`).
    pub fn response_error(&self, d: usize, omega: f64) -> Option<f64> {
        if d > 2 || !omega.is_finite() || omega < 0.0 {
            return None;
        }
        let h = 1.0 / self.sample_rate;
        let (mut re, mut im) = (0.0, 0.0);
        for i in 0..self.window {
            let u = (i as f64 - (self.window - 1) as f64 + self.lag as f64) * h;
            let (s, c) = math::sin_cos(omega * u);
            let k = self.coef[d][i] / self.quantum;
            re += k * c;
            im += k * s;
        }
        // (iω)^d: d = 0 → 1, 1 → iω, 2 → −ω².
        match d {
            0 => re -= 1.0,
            1 => im -= omega,
            _ => re += omega * omega,
        }
        modulus(re, im)
    }

    /// Lowest frequency in Hz (below Nyquist) at which the relative error of derivative `d`,
    /// `response_error(d, ω) / ωᵈ`, reaches `tolerance` (e.g. 0.01); Nyquist if never.
    /// `None` for bad arguments.
    pub fn bandwidth(&self, d: usize, tolerance: f64) -> Option<f64> {
        if d > 2 || !(tolerance.is_finite() && tolerance > 0.0) {
            return None;
        }
        let nyq = 0.5 * self.sample_rate;
        let rel = |f: f64| {
            let w = 2.0 * core::f64::consts::PI * f;
            let e = self.response_error(d, w).unwrap_or(f64::INFINITY);
            e / match d {
                0 => 1.0,
                1 => w,
                _ => w * w,
            }
        };
        let steps = 2000;
        let mut lo = 0.0;
        for s in 1..=steps {
            let f = nyq * s as f64 / steps as f64;
            if rel(f) >= tolerance {
                let mut hi = f;
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    if rel(mid) >= tolerance {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                return Some(hi);
            }
            lo = f;
        }
        Some(nyq)
    }
}

impl<const CAP: usize> Online for SavitzkyGolayRuntime<CAP> {
    type Input = i64;
    type Output = Option<Derivatives>;
    type Error = EncoderError;

    /// [`SavitzkyGolayRuntime::push`]; never an error.
    #[inline]
    fn step(&mut self, counts: i64) -> Result<Option<Derivatives>, EncoderError> {
        Ok(self.push(counts))
    }
}

impl<const CAP: usize> Differentiator for SavitzkyGolayRuntime<CAP> {
    fn quantum(&self) -> f64 {
        self.quantum
    }
    fn sample_rate(&self) -> f64 {
        self.sample_rate
    }
    fn lag(&self) -> usize {
        self.lag
    }
    fn delay(&self) -> f64 {
        SavitzkyGolayRuntime::delay(self)
    }
    fn warm_up(&self) -> usize {
        self.window - 1
    }
    fn reset(&mut self) {
        SavitzkyGolayRuntime::reset(self)
    }
    fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        SavitzkyGolayRuntime::noise_gains(self, criterion)
    }
    fn response_error(&self, d: usize, omega: f64) -> Option<f64> {
        SavitzkyGolayRuntime::response_error(self, d, omega)
    }
}

/// Savitzky–Golay differentiator on the last `N` encoder counts with `N` fixed at compile time
/// (`no_std`, `3N` multiply-adds per sample): [`SavitzkyGolayRuntime`] with capacity and window
/// both `N`, so its outputs are bit-identical to the runtime filter's for the same window. See
/// [`SavitzkyGolayRuntime`] for the method, delay, bandwidth and noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SavitzkyGolay<const N: usize>(SavitzkyGolayRuntime<N>);

impl<const N: usize> SavitzkyGolay<N> {
    /// A differentiator for counts of quantum `quantum` rad/count sampled at `sample_rate` Hz,
    /// polynomial order `order` (2..=4), output `lag` samples before the newest (`lag < N`).
    pub fn new(
        quantum: f64,
        sample_rate: f64,
        order: usize,
        lag: usize,
    ) -> Result<Self, EncoderError> {
        SavitzkyGolayRuntime::new(N, quantum, sample_rate, order, lag).map(Self)
    }

    /// A differentiator matched to `encoder`'s quantum and sample rate.
    pub fn for_encoder(encoder: &Encoder, order: usize, lag: usize) -> Result<Self, EncoderError> {
        Self::new(encoder.quantum(), encoder.sample_rate(), order, lag)
    }

    /// The same filter as a runtime-window differentiator of capacity `N`.
    pub fn as_runtime(&self) -> &SavitzkyGolayRuntime<N> {
        &self.0
    }

    /// Polynomial order.
    pub fn order(&self) -> usize {
        self.0.order()
    }

    /// Lag of the output in samples.
    pub fn lag(&self) -> usize {
        self.0.lag()
    }

    /// Delay of the output (age of its time stamp relative to the newest sample) in s.
    pub fn delay(&self) -> f64 {
        self.0.delay()
    }

    /// Forgets all samples.
    pub fn reset(&mut self) {
        self.0.reset()
    }

    /// Pushes the newest count; returns the derivatives once `N` samples have arrived.
    #[inline]
    pub fn push(&mut self, counts: i64) -> Option<Derivatives> {
        self.0.push_window(counts, N)
    }

    /// Coefficients (in rad/sᵈ per rad of input, oldest sample first) for derivative `d` ≤ 2.
    pub fn coefficients(&self, d: usize) -> Option<[f64; N]> {
        let mut c = [0.0; N];
        for (v, k) in c.iter_mut().zip(self.0.coefficients(d)?) {
            *v = k;
        }
        Some(c)
    }

    /// Output noise per unit input noise (rad) for angle, rate, acceleration: `‖c‖₂` (RMS) or
    /// `‖c‖₁` (worst case). `position` is 1: the deflection uses the raw reading, undelayed.
    pub fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        self.0.noise_gains(criterion)
    }

    /// Bias of derivative `d` for a unit sinusoid of circular frequency `omega` (rad/s); see
    /// [`SavitzkyGolayRuntime::response_error`].
    pub fn response_error(&self, d: usize, omega: f64) -> Option<f64> {
        self.0.response_error(d, omega)
    }

    /// Frequency in Hz up to which the relative error of derivative `d` stays below
    /// `tolerance`; see [`SavitzkyGolayRuntime::bandwidth`].
    pub fn bandwidth(&self, d: usize, tolerance: f64) -> Option<f64> {
        self.0.bandwidth(d, tolerance)
    }
}

impl<const N: usize> Online for SavitzkyGolay<N> {
    type Input = i64;
    type Output = Option<Derivatives>;
    type Error = EncoderError;

    /// [`SavitzkyGolay::push`]; never an error.
    #[inline]
    fn step(&mut self, counts: i64) -> Result<Option<Derivatives>, EncoderError> {
        Ok(self.push(counts))
    }
}

impl<const N: usize> Differentiator for SavitzkyGolay<N> {
    fn quantum(&self) -> f64 {
        self.0.quantum
    }
    fn sample_rate(&self) -> f64 {
        self.0.sample_rate
    }
    fn lag(&self) -> usize {
        self.0.lag
    }
    fn delay(&self) -> f64 {
        self.0.delay()
    }
    fn warm_up(&self) -> usize {
        N - 1
    }
    fn reset(&mut self) {
        self.0.reset()
    }
    fn noise_gains(&self, criterion: NoiseCriterion) -> NoiseGains {
        self.0.noise_gains(criterion)
    }
    fn response_error(&self, d: usize, omega: f64) -> Option<f64> {
        self.0.response_error(d, omega)
    }
}
