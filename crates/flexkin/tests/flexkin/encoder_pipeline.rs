//! End to end, as on a controller: a platen vibrating in modes 1 and 2 (truth: exact modal
//! superposition of the independent eigen solve), a quantised tip-slope encoder, the
//! Savitzky–Golay differentiator and the paper's one-gain tip sensor. The tip deflection, rate and
//! acceleration errors are bounded by the sum of what each stage predicts: the mode-1 model's
//! error on the mode-2 content (exact, from the mode shapes), and the differentiator's bias and
//! quantisation bounds times the gain.
// Index loops over DOFs and samples mirror the maths.
#![allow(clippy::needless_range_loop)]
use crate::estimator_support;

use estimator_support::platen;
use flexkin::encoder::{Encoder, NoiseCriterion, SavitzkyGolay};
use flexkin::estimator::tip_slope_gains;

#[test]
fn encoder_to_tip_kinematics_errors_are_predicted() {
    let m = platen();
    let tip = tip_slope_gains(&m, 0).unwrap().to_tip_sensor().unwrap();
    let g = tip.gain();
    let (x1, x2) = (m.shape(0), m.shape(1));
    let (w1, w2) = (m.omega[0], m.omega[1]);
    // Modal amplitudes giving 1e-2 and 1e-3 rad of tip slope.
    let (a1, a2) = (1e-2 / x1[7], 1e-3 / x2[7]);
    let truth = |t: f64| {
        let (s1, c1) = (w1 * t).sin_cos();
        let (s2, c2) = (w2 * t + 0.7).sin_cos();
        let q = |i: usize, d: u32| {
            let (p1, p2) = match d {
                0 => (s1, s2),
                1 => (w1 * c1, w2 * c2),
                _ => (-w1 * w1 * s1, -w2 * w2 * s2),
            };
            a1 * x1[i] * p1 + a2 * x2[i] * p2
        };
        ([q(7, 0), q(7, 1), q(7, 2)], [q(6, 0), q(6, 1), q(6, 2)])
    };
    let fs = 10_000.0;
    let mut enc = Encoder::new(1 << 20, fs).unwrap();
    let q = enc.quantum();
    let mut sg = SavitzkyGolay::<41>::for_encoder(&enc, 4, 20).unwrap();
    let (mut emax, mut tmax) = ([0.0f64; 3], [0.0f64; 3]);
    for i in 0..10_000 {
        let t = i as f64 / fs;
        let (th, de) = truth(t);
        let c = enc.read(th[0]).unwrap();
        // Deflection from the raw reading (no delay).
        let d_now = tip.deflection(enc.angle(c)).unwrap();
        emax[0] = emax[0].max((d_now - de[0]).abs());
        tmax[0] = tmax[0].max(de[0].abs());
        if let Some(d) = sg.push(c) {
            let (_, de_then) = truth(t - d.delay);
            let k = tip.kinematics(d.angle, d.rate, d.acceleration).unwrap();
            emax[1] = emax[1].max((k.rate - de_then[1]).abs());
            emax[2] = emax[2].max((k.acceleration - de_then[2]).abs());
            tmax[1] = tmax[1].max(de_then[1].abs());
            tmax[2] = tmax[2].max(de_then[2].abs());
        }
    }
    // Predicted bounds: model error of mode 2 at the tip, |a2 (g X2[θ] − X2[w])| ωᵈ, plus the
    // differentiator's bias and worst-case quantisation, times g.
    let model = (a2 * (g * x2[7] - x2[6])).abs();
    let wc = sg.noise_gains(NoiseCriterion::WorstCase);
    let tip_amp = [1e-2, 1e-3];
    let bias = |d| {
        tip_amp[0] * sg.response_error(d, w1).unwrap()
            + tip_amp[1] * sg.response_error(d, w2).unwrap()
    };
    let bound = [
        model + g * 0.5 * q,
        model * w2 + g * (bias(1) + 0.5 * q * wc.rate),
        model * w2 * w2 + g * (bias(2) + 0.5 * q * wc.acceleration),
    ];
    for (i, name) in ["deflection", "rate", "acceleration"].iter().enumerate() {
        println!(
            "tip {name}: max error {:.3e} ({:.2}% of max {:.3e}), bound {:.3e}, of which mode-2 model error {:.3e}",
            emax[i],
            100.0 * emax[i] / tmax[i],
            tmax[i],
            bound[i],
            model * [1.0, w2, w2 * w2][i]
        );
        assert!(emax[i] <= bound[i] * (1.0 + 1e-9), "{name}");
    }
    // Mode-2 content is what limits the paper's sensor here, not the encoder: the model error
    // dominates the acceleration bound.
    assert!(model * w2 * w2 > g * (bias(2) + 0.5 * q * wc.acceleration));
}
