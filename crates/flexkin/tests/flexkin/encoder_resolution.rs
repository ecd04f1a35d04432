//! The paper's open question, answered: encoder resolution for a required tip-deflection /
//! velocity / acceleration accuracy. `required_resolution` is checked against simulated
//! quantised signals: at the resolution it returns the requirement holds, two bits coarser it
//! fails.
// Index loops over DOFs and samples mirror the maths.
#![allow(clippy::needless_range_loop)]
use crate::encoder_support;

use encoder_support::*;
use flexkin::encoder::{
    AccuracySpec, Encoder, EncoderError, NoiseCriterion, Quantity, SavitzkyGolay,
    required_resolution,
};

/// Tip-deflection gain of the platen's mode-1 tip-slope sensor (acceptance 1), m/rad.
const G: f64 = 0.290_59;

/// Quantisation-only errors of the tip deflection, its rate and acceleration (m, m/s, m/s²):
/// (max, rms) each, for `cpr` at 1 kHz through the centred 7-tap quartic.
fn simulate(cpr: u64) -> [(f64, f64); 3] {
    let mut enc = Encoder::new(cpr, 1000.0).unwrap();
    let st = run::<7>(cpr, 1000.0, 4, 3, 1.0);
    // Deflection uses the raw reading: error g·(counts·q − θ).
    let (mut m, mut s2, mut n) = (0.0f64, 0.0, 0usize);
    for i in 0..1000 {
        let th = theta(i as f64 / 1000.0)[0];
        let c = enc.read(th).unwrap();
        let e = G * (enc.angle(c) - th);
        m = m.max(e.abs());
        s2 += e * e;
        n += 1;
    }
    [
        (m, (s2 / n as f64).sqrt()),
        (G * st.q_rate_max, G * st.q_rate_rms),
        (G * st.q_acc_max, G * st.q_acc_rms),
    ]
}

#[test]
fn required_resolution_meets_spec_and_two_bits_less_fails() {
    let sg = SavitzkyGolay::<7>::new(1e-6, 1000.0, 4, 3).unwrap();
    let cases = [
        (
            AccuracySpec {
                deflection: Some(1e-6),
                ..Default::default()
            },
            Quantity::Deflection,
            0,
        ),
        (
            AccuracySpec {
                rate: Some(1e-4),
                ..Default::default()
            },
            Quantity::Rate,
            1,
        ),
        (
            AccuracySpec {
                acceleration: Some(0.2),
                ..Default::default()
            },
            Quantity::Acceleration,
            2,
        ),
    ];
    for crit in [NoiseCriterion::Rms, NoiseCriterion::WorstCase] {
        let ng = sg.noise_gains(crit);
        for (spec, which, idx) in &cases {
            let res = required_resolution(spec, G, &ng, crit).unwrap();
            assert_eq!(res.limited_by, *which);
            assert!(res.counts_per_rev as f64 >= res.min_counts_per_rev);
            assert!(((res.counts_per_rev / 2) as f64) < res.min_counts_per_rev);
            let tol = [spec.deflection, spec.rate, spec.acceleration][*idx].unwrap();
            let pick = |e: [(f64, f64); 3]| match crit {
                NoiseCriterion::Rms => e[*idx].1,
                NoiseCriterion::WorstCase => e[*idx].0,
            };
            let ok = pick(simulate(res.counts_per_rev));
            let coarse = pick(simulate(res.counts_per_rev / 4));
            println!(
                "{crit:?} {which:?} tol {tol:.1e}: {} bits ({:.3e} counts/rev min); error {ok:.3e} at 2^{}, {coarse:.3e} at 2^{}",
                res.bits,
                res.min_counts_per_rev,
                res.bits,
                res.bits - 2
            );
            assert!(ok <= tol, "{crit:?} {which:?}: {ok} > {tol}");
            // Two bits coarser: 4× the quantum, the requirement must break (for the worst case
            // the bound is not always attained, so test the RMS criterion only).
            if crit == NoiseCriterion::Rms {
                assert!(coarse > tol, "{which:?}: {coarse} <= {tol}");
            }
        }
    }
    // Combined spec: the tightest requirement decides.
    let ng = sg.noise_gains(NoiseCriterion::Rms);
    let all = AccuracySpec {
        deflection: Some(1e-6),
        rate: Some(1e-4),
        acceleration: Some(0.2),
    };
    let r = required_resolution(&all, G, &ng, NoiseCriterion::Rms).unwrap();
    let bits: Vec<u32> = cases
        .iter()
        .map(|(s, _, _)| {
            required_resolution(s, G, &ng, NoiseCriterion::Rms)
                .unwrap()
                .bits
        })
        .collect();
    assert_eq!(r.bits, *bits.iter().max().unwrap());
}

/// The paper's reported estimation errors (0.1 mm, 3e-3 m/s, 0.2 m/s²) as requirements: bits
/// needed at 1 kHz (7-tap) and 10 kHz (41-tap), printed for the README.
#[test]
fn paper_accuracies_as_requirements() {
    let spec = AccuracySpec {
        deflection: Some(1e-4),
        rate: Some(3e-3),
        acceleration: Some(0.2),
    };
    let sg1 = SavitzkyGolay::<7>::new(1e-6, 1000.0, 4, 3).unwrap();
    let sg10 = SavitzkyGolay::<41>::new(1e-6, 10000.0, 4, 20).unwrap();
    for (name, ng_rms, ng_wc) in [
        (
            "1 kHz, SG 7/4 centred",
            sg1.noise_gains(NoiseCriterion::Rms),
            sg1.noise_gains(NoiseCriterion::WorstCase),
        ),
        (
            "10 kHz, SG 41/4 centred",
            sg10.noise_gains(NoiseCriterion::Rms),
            sg10.noise_gains(NoiseCriterion::WorstCase),
        ),
    ] {
        let r = required_resolution(&spec, G, &ng_rms, NoiseCriterion::Rms).unwrap();
        let w = required_resolution(&spec, G, &ng_wc, NoiseCriterion::WorstCase).unwrap();
        println!(
            "{name}: RMS {} bits (limited by {:?}), worst case {} bits (limited by {:?})",
            r.bits, r.limited_by, w.bits, w.limited_by
        );
        assert!(w.bits >= r.bits);
        assert_eq!(r.limited_by, Quantity::Acceleration);
    }
}

#[test]
fn resolution_errors_are_typed() {
    let sg = SavitzkyGolay::<7>::new(1e-6, 1000.0, 4, 3).unwrap();
    let ng = sg.noise_gains(NoiseCriterion::Rms);
    let crit = NoiseCriterion::Rms;
    assert_eq!(
        required_resolution(&AccuracySpec::default(), G, &ng, crit),
        Err(EncoderError::EmptySpec)
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let spec = AccuracySpec {
            rate: Some(bad),
            ..Default::default()
        };
        assert!(matches!(
            required_resolution(&spec, G, &ng, crit),
            Err(EncoderError::InvalidParameter(_))
        ));
        let ok = AccuracySpec {
            rate: Some(1e-3),
            ..Default::default()
        };
        if bad != -1.0 {
            assert!(required_resolution(&ok, bad, &ng, crit).is_err());
        }
    }
    let tiny = AccuracySpec {
        acceleration: Some(1e-300),
        ..Default::default()
    };
    assert_eq!(
        required_resolution(&tiny, G, &ng, crit),
        Err(EncoderError::Unreachable)
    );
}
