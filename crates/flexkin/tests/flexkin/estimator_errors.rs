//! Non-finite inputs and ill-conditioned or invalid sensor sets give typed
//! errors, the estimator state is unchanged by a rejected sample, and no input panics.
// Index loops over DOFs and samples mirror the maths.
#![allow(clippy::needless_range_loop)]
use crate::estimator_support;

use estimator_support::*;
use flexkin::encoder::{Encoder, EncoderError, SavitzkyGolay, SplitMix64};
use flexkin::estimator::{
    Estimator, EstimatorError, GainError, Measurement, Sample, TipSensor, design_gains,
    tip_slope_gains,
};

const BAD: [f64; 4] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN];

#[test]
fn non_finite_samples_are_rejected_and_state_kept() {
    let m = platen();
    let g = design_gains(
        &m,
        &[0, 1],
        &[
            Measurement::Slope { node: 3 },
            Measurement::Deflection { node: 1 },
        ],
    )
    .unwrap();
    let mut est: Estimator<8, 2> = g.to_estimator().unwrap();
    let good = Sample {
        position: [1e-3, 2e-4],
        rate: Some([0.1, 0.02]),
        acceleration: Some([10.0, 2.0]),
    };
    let kept = *est.step(&good).unwrap();
    for bad in BAD {
        for slot in 0..6 {
            let mut s = good;
            let (arr, i) = match slot {
                0 | 1 => (&mut s.position, slot),
                2 | 3 => (s.rate.as_mut().unwrap(), slot - 2),
                _ => (s.acceleration.as_mut().unwrap(), slot - 4),
            };
            arr[i] = bad;
            assert_eq!(
                est.step(&s),
                Err(EstimatorError::NonFiniteInput { index: i }),
                "slot {slot}"
            );
            assert_eq!(*est.last(), kept);
        }
        let tip = TipSensor::new(0.29).unwrap();
        assert!(tip.deflection(bad).is_err());
        assert_eq!(
            tip.kinematics(0.0, 0.0, bad),
            Err(EstimatorError::NonFiniteInput { index: 2 })
        );
        assert_eq!(TipSensor::new(bad), Err(EstimatorError::NonFiniteGain));
        assert_eq!(
            Estimator::<4, 1>::new([[bad], [0.0], [0.0], [1.0]]),
            Err(EstimatorError::NonFiniteGain)
        );
        assert!(g.estimate(&[bad, 0.0]).is_err());
    }
    // Finite but overflowing: typed error, state unchanged.
    let huge = Sample::position([f64::MAX, f64::MAX]);
    assert_eq!(est.step(&huge), Err(EstimatorError::Overflow));
    assert_eq!(*est.last(), kept);
    let tip = TipSensor::new(2.0).unwrap();
    assert_eq!(tip.deflection(f64::MAX), Err(EstimatorError::Overflow));
    assert_eq!(
        tip.kinematics(0.0, f64::MAX, 0.0),
        Err(EstimatorError::Overflow)
    );
    assert_eq!(
        Estimator::<5, 1>::new([[0.0]; 5]),
        Err(EstimatorError::BadDimension { dofs: 5 })
    );
    assert_eq!(
        Estimator::<2, 1>::new([[0.0]; 2]),
        Err(EstimatorError::BadDimension { dofs: 2 })
    );
    assert!(g.to_estimator::<8, 1>().is_err());
    assert!(g.to_tip_sensor().is_err());
    assert!(
        !EstimatorError::NonFiniteInput { index: 0 }
            .to_string()
            .is_empty()
    );
}

/// `GainMatrix::estimate`, the offline path, refuses what `Estimator::step` refuses: a wrong
/// length, a non-finite measurement, and finite measurements whose product with the gains
/// overflows (instead of returning ±inf).
#[test]
fn offline_gain_product_refuses_overflow() {
    let m = platen();
    // The slope at the first interior node is smaller than the tip's: gains above 1 there.
    let g = design_gains(&m, &[0], &[Measurement::Slope { node: 1 }]).unwrap();
    assert!((0..g.n_dof()).any(|d| g.row(d).unwrap()[0].abs() > 1.0));
    let q = g.estimate(&[1e-3]).unwrap();
    assert!(q.iter().all(|v| v.is_finite()));
    assert_eq!(g.estimate(&[f64::MAX]), Err(EstimatorError::Overflow));
    assert_eq!(
        g.estimate(&[f64::NAN]),
        Err(EstimatorError::NonFiniteInput { index: 0 })
    );
    assert!(g.estimate(&[1e-3, 0.0]).is_err());
}

#[test]
fn invalid_designs_are_typed_errors() {
    let m = platen();
    let tip = Measurement::Slope { node: 3 };
    assert_eq!(design_gains(&m, &[], &[tip]), Err(GainError::NoModes));
    assert!(matches!(
        design_gains(&m, &[6], &[tip]),
        Err(GainError::ModeOutOfRange {
            mode: 6,
            n_modes: 6
        })
    ));
    assert_eq!(
        design_gains(&m, &[0, 0], &[tip, tip]),
        Err(GainError::DuplicateMode { mode: 0 })
    );
    assert!(matches!(
        design_gains(&m, &[0, 1], &[tip]),
        Err(GainError::TooFewMeasurements {
            measurements: 1,
            modes: 2
        })
    ));
    for bad in [
        Measurement::Slope { node: 4 },
        Measurement::Deflection { node: usize::MAX },
        Measurement::DeflectionAt { x: -1e-9 },
        Measurement::DeflectionAt { x: L * 1.000001 },
        Measurement::DeflectionAt { x: f64::NAN },
        Measurement::Strain {
            x: 0.1,
            half_thickness: 0.0,
        },
        Measurement::Strain {
            x: 0.1,
            half_thickness: -1e-3,
        },
        Measurement::Strain {
            x: 0.1,
            half_thickness: f64::NAN,
        },
        Measurement::Strain {
            x: f64::INFINITY,
            half_thickness: 1e-3,
        },
    ] {
        let e = design_gains(&m, &[0], &[tip, bad]).unwrap_err();
        assert!(
            matches!(e, GainError::InvalidMeasurement { index: 1, .. }),
            "{bad:?}: {e:?}"
        );
        assert!(e.to_string().contains("measurement 1"));
    }
    // Root sensors read nothing of any clamped-free mode.
    assert!(matches!(
        design_gains(&m, &[0], &[Measurement::Slope { node: 0 }]),
        Err(GainError::ModeNotObserved { mode: 0, .. })
    ));
    // Corrupt models.
    let mut nan = m.clone();
    nan.shapes[0][5] = f64::NAN;
    assert!(matches!(
        design_gains(&nan, &[0], &[tip]),
        Err(GainError::InvalidModel(_))
    ));
    let mut short = m.clone();
    short.shapes[0].pop();
    assert!(matches!(
        design_gains(&short, &[0], &[tip]),
        Err(GainError::InvalidModel(_))
    ));
    let mut unordered = m.clone();
    unordered.node_x.swap(1, 2);
    assert!(matches!(
        design_gains(&unordered, &[0], &[tip]),
        Err(GainError::InvalidModel(_))
    ));
    let mut lonely = m.clone();
    lonely.node_x.truncate(1);
    assert!(design_gains(&lonely, &[0], &[tip]).is_err());
    let mut mism = m.clone();
    mism.omega.pop();
    assert!(design_gains(&mism, &[0], &[tip]).is_err());
    assert!(!GainError::NoModes.to_string().is_empty());
}

#[test]
fn encoder_rejects_bad_parameters() {
    assert_eq!(
        Encoder::new(0, 1000.0),
        Err(EncoderError::InvalidCountsPerRev)
    );
    for bad in BAD.into_iter().chain([0.0, -1.0]) {
        assert!(Encoder::new(1024, bad).is_err());
        assert!(SavitzkyGolay::<7>::new(1e-6, bad, 4, 3).is_err());
        assert!(SavitzkyGolay::<7>::new(bad, 1000.0, 4, 3).is_err());
        if bad != 0.0 {
            assert_eq!(
                Encoder::new(1024, 1000.0).unwrap().with_noise(bad, 1),
                Err(EncoderError::InvalidNoise)
            );
        }
    }
    let mut e = Encoder::new(1 << 16, 1000.0)
        .unwrap()
        .with_noise(0.5, 3)
        .unwrap();
    let before = e;
    assert_eq!(e.read(f64::NAN), Err(EncoderError::NonFiniteAngle));
    assert_eq!(e, before, "state unchanged on error");
    assert_eq!(e.read(1e20), Err(EncoderError::AngleOutOfRange));
    assert!(matches!(
        SavitzkyGolay::<7>::new(1e-6, 1e3, 1, 3),
        Err(EncoderError::InvalidWindow { .. })
    ));
    assert!(matches!(
        SavitzkyGolay::<7>::new(1e-6, 1e3, 5, 3),
        Err(EncoderError::InvalidWindow { .. })
    ));
    assert!(matches!(
        SavitzkyGolay::<4>::new(1e-6, 1e3, 4, 0),
        Err(EncoderError::InvalidWindow { .. })
    ));
    assert!(matches!(
        SavitzkyGolay::<7>::new(1e-6, 1e3, 4, 7),
        Err(EncoderError::InvalidLag { .. })
    ));
}

/// Sweep of pseudo-random and extreme inputs through every public entry point: results are
/// values or typed errors, never panics, never a non-finite value passed on.
#[test]
fn no_panic_on_any_input() {
    let m = platen();
    let g = tip_slope_gains(&m, 0).unwrap();
    let mut est: Estimator<8, 1> = g.to_estimator().unwrap();
    let tip = g.to_tip_sensor().unwrap();
    let mut rng = SplitMix64::new(42);
    let extremes = [
        0.0,
        -0.0,
        1e-308,
        5e-324,
        1e308,
        -1e308,
        f64::MAX,
        f64::MIN,
        f64::NAN,
        f64::INFINITY,
    ];
    let draw = |rng: &mut SplitMix64| {
        let u = rng.next_u64();
        if u.is_multiple_of(3) {
            extremes[(u >> 8) as usize % extremes.len()]
        } else {
            f64::from_bits(rng.next_u64())
        }
    };
    let mut enc = Encoder::new(1 << 23, 1e4).unwrap();
    let mut sg = SavitzkyGolay::<9>::for_encoder(&enc, 4, 4).unwrap();
    for _ in 0..20_000 {
        let (a, b, c) = (draw(&mut rng), draw(&mut rng), draw(&mut rng));
        let before = *est.last();
        match est.step(&Sample {
            position: [a],
            rate: Some([b]),
            acceleration: Some([c]),
        }) {
            Ok(e) => {
                assert!(e.position.iter().all(|v| v.is_finite()));
                assert!(e.rate.unwrap().iter().all(|v| v.is_finite()));
                assert!(e.acceleration.unwrap().iter().all(|v| v.is_finite()));
            }
            Err(_) => assert_eq!(*est.last(), before),
        }
        if let Ok(k) = tip.kinematics(a, b, c) {
            assert!(k.deflection.is_finite() && k.rate.is_finite() && k.acceleration.is_finite());
        }
        if let Ok(d) = tip.deflection(a) {
            assert!(d.is_finite());
        }
        if let Ok(cnt) = enc.read(a) {
            let _ = sg.push(cnt);
        }
        let _ = sg.push(rng.next_u64() as i64); // wrapping arithmetic on extreme counts
        let _ = design_gains(
            &m,
            &[(rng.next_u64() % 8) as usize],
            &[Measurement::Strain {
                x: a,
                half_thickness: b,
            }],
        );
        let _ = design_gains(&m, &[0], &[Measurement::DeflectionAt { x: c }]);
        let _ = sg.response_error((rng.next_u64() % 4) as usize, a);
        if rng.next_u64().is_multiple_of(100) {
            let _ = sg.bandwidth(1, b.abs().min(10.0));
        }
    }
}

/// A free-free link's two rigid-body modes share ω = 0, so "mode 1" is any mix of the two
/// (the eigensolver's choice; `flexkin modal` printed tip ratios from 0.23 L to −0.58 L as the
/// mesh changed). A gain from one of them alone is not defined: refused, naming the partner.
/// Retaining both (with sensors that see them) is well posed.
#[test]
fn a_mode_whose_frequency_another_mode_shares_is_refused_unless_both_are_retained() {
    use flexkin::fem::{Boundary, Link, Section};
    use flexkin::modal::solve_dense;
    let sec = Section::new(ei(), rho_a()).unwrap();
    let link = Link::uniform(0.4, sec, 4, Boundary::FreeFree).unwrap();
    let m = solve_dense(&link, None).unwrap();
    assert_eq!((m.omega[0], m.omega[1]), (0.0, 0.0));
    let err = design_gains(&m, &[0], &[Measurement::Slope { node: 4 }]).unwrap_err();
    assert!(
        matches!(
            err,
            GainError::DegenerateMode {
                mode: 0,
                other: 1,
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("mode 1"), "{err}");
    assert!(matches!(
        tip_slope_gains(&m, 1),
        Err(GainError::DegenerateMode {
            mode: 1,
            other: 0,
            ..
        })
    ));
    // Both rigid modes, two sensors that tell them apart: a gain exists (the rigid motion).
    let both = design_gains(
        &m,
        &[0, 1],
        &[
            Measurement::Deflection { node: 0 },
            Measurement::Slope { node: 4 },
        ],
    );
    assert!(both.is_ok(), "{both:?}");
    // The first flexible mode is distinct: fine.
    assert!(tip_slope_gains(&m, 2).is_ok());
}
