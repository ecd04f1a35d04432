//! Test-only: simulate the quantised two-tone signal through the Savitzky–Golay differentiator
//! and measure its errors against the analytic derivatives.
#![allow(dead_code)]

use flexkin::encoder::{Encoder, NoiseCriterion, SavitzkyGolay};
use std::f64::consts::TAU;

pub const A1: f64 = 1e-2;
pub const F1: f64 = 15.4;
pub const A2: f64 = 1e-3;
pub const F2: f64 = 96.6;
pub const PH2: f64 = 0.7;

pub fn theta(t: f64) -> [f64; 3] {
    let (w1, w2) = (TAU * F1, TAU * F2);
    let (s1, c1) = (w1 * t).sin_cos();
    let (s2, c2) = (w2 * t + PH2).sin_cos();
    [
        A1 * s1 + A2 * s2,
        A1 * w1 * c1 + A2 * w2 * c2,
        -A1 * w1 * w1 * s1 - A2 * w2 * w2 * s2,
    ]
}

/// Measured errors of one configuration.
#[derive(Debug, Clone, Copy)]
pub struct Stats {
    pub rate_max: f64,
    pub rate_rms: f64,
    pub acc_max: f64,
    pub acc_rms: f64,
    /// Same, of the quantisation part only (filter on quantised − filter on exact samples).
    pub q_rate_max: f64,
    pub q_rate_rms: f64,
    pub q_acc_max: f64,
    pub q_acc_rms: f64,
    /// Derived bounds: bias (frequency response) and quantisation (q/2 ‖c‖₁), RMS prediction.
    pub rate_bias: f64,
    pub acc_bias: f64,
    pub rate_qbound: f64,
    pub acc_qbound: f64,
    pub rate_qrms: f64,
    pub acc_qrms: f64,
    pub delay: f64,
}

pub fn run<const N: usize>(cpr: u64, fs: f64, order: usize, lag: usize, secs: f64) -> Stats {
    let mut enc = Encoder::new(cpr, fs).unwrap();
    let q = enc.quantum();
    let mut sg = SavitzkyGolay::<N>::for_encoder(&enc, order, lag).unwrap();
    let c1 = sg.coefficients(1).unwrap();
    let c2 = sg.coefficients(2).unwrap();
    let h = 1.0 / fs;
    let n = (secs * fs) as usize;
    let mut exact = std::collections::VecDeque::new();
    let (mut s, mut cnt) = ([0.0f64; 8], 0usize);
    for i in 0..n {
        let t = i as f64 * h;
        let th = theta(t);
        let counts = enc.read(th[0]).unwrap();
        exact.push_back(th[0]);
        if exact.len() > N {
            exact.pop_front();
        }
        if let Some(d) = sg.push(counts) {
            let truth = theta(t - d.delay);
            let fr: f64 = exact.iter().zip(c1.iter()).map(|(x, c)| x * c).sum();
            let fa: f64 = exact.iter().zip(c2.iter()).map(|(x, c)| x * c).sum();
            let e = [
                d.rate - truth[1],
                d.acceleration - truth[2],
                d.rate - fr,
                d.acceleration - fa,
            ];
            for k in 0..4 {
                s[2 * k] = s[2 * k].max(e[k].abs());
                s[2 * k + 1] += e[k] * e[k];
            }
            cnt += 1;
        }
    }
    let rms = |v: f64| (v / cnt as f64).sqrt();
    let (w1, w2) = (TAU * F1, TAU * F2);
    let bias = |d| A1 * sg.response_error(d, w1).unwrap() + A2 * sg.response_error(d, w2).unwrap();
    let wc = sg.noise_gains(NoiseCriterion::WorstCase);
    let rm = sg.noise_gains(NoiseCriterion::Rms);
    Stats {
        rate_max: s[0],
        rate_rms: rms(s[1]),
        acc_max: s[2],
        acc_rms: rms(s[3]),
        q_rate_max: s[4],
        q_rate_rms: rms(s[5]),
        q_acc_max: s[6],
        q_acc_rms: rms(s[7]),
        rate_bias: bias(1),
        acc_bias: bias(2),
        rate_qbound: 0.5 * q * wc.rate,
        acc_qbound: 0.5 * q * wc.acceleration,
        rate_qrms: q / 12f64.sqrt() * rm.rate,
        acc_qrms: q / 12f64.sqrt() * rm.acceleration,
        delay: sg.delay(),
    }
}
