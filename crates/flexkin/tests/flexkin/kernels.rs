//! The kernels the adapters call: the runtime-window Savitzky–Golay against the compile-time one,
//! the `Differentiator` trait and `Online` convention, the encoder channel against the pipeline
//! written out by hand, the slice and batch forms of the gain product against the allocating one,
//! and the text names of the enums a user types.
use crate::estimator_support;

use estimator_support::platen;
use flexkin::delta::IkBranch;
use flexkin::encoder::{
    Differentiator, Encoder, EncoderChannel, EncoderError, MAX_WINDOW, ModalKalman, NoiseCriterion,
    OscillatorMode, Quantity, SavitzkyGolay, SavitzkyGolayRuntime, SplitMix64,
};
use flexkin::estimator::{
    BatchOutput, Estimator, EstimatorError, Measurement, Sample, TipSensor, design_gains,
};
use flexkin::modal::ReferenceLine;
use flexkin::online::Online;

/// A count stream that moves several counts per sample and jumps now and then (random walk
/// plus a slow sine), so every coefficient of the window matters.
fn counts(n: usize, seed: u64) -> Vec<i64> {
    let mut rng = SplitMix64::new(seed);
    let mut c = 0i64;
    (0..n)
        .map(|k| {
            c += (rng.next_u64() % 41) as i64 - 20;
            c + (5000.0 * (k as f64 * 0.03).sin()) as i64
        })
        .collect()
}

/// Runtime window `n` of capacity `MAX_WINDOW` against `SavitzkyGolay<n>`: every output,
/// coefficient, noise gain and response error bit for bit.
fn same_as_const<const N: usize>(order: usize, lag: usize) {
    let (q, fs) = (2.0 * std::f64::consts::PI / 65536.0, 1000.0);
    let mut fixed = SavitzkyGolay::<N>::new(q, fs, order, lag).unwrap();
    let mut run: SavitzkyGolayRuntime = SavitzkyGolayRuntime::new(N, q, fs, order, lag).unwrap();
    let mut outputs = 0;
    for (k, &c) in counts(400, N as u64 * 31 + order as u64).iter().enumerate() {
        let (a, b) = (fixed.push(c), run.push(c));
        assert_eq!(
            a.is_some(),
            b.is_some(),
            "N={N} p={order} lag={lag} sample {k}"
        );
        if let (Some(a), Some(b)) = (a, b) {
            for (x, y) in [
                (a.angle, b.angle),
                (a.rate, b.rate),
                (a.acceleration, b.acceleration),
                (a.delay, b.delay),
            ] {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "N={N} p={order} lag={lag} sample {k}"
                );
            }
            outputs += 1;
        }
    }
    assert_eq!(outputs, 400 - (N - 1));
    for d in 0..3 {
        let a = fixed.coefficients(d).unwrap();
        let b: Vec<f64> = run.coefficients(d).unwrap().collect();
        assert_eq!(b.len(), N);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
        for w in [0.0, 10.0, 300.0, 2000.0] {
            assert_eq!(fixed.response_error(d, w), run.response_error(d, w));
        }
    }
    for c in [NoiseCriterion::Rms, NoiseCriterion::WorstCase] {
        assert_eq!(fixed.noise_gains(c), run.noise_gains(c));
    }
    assert_eq!(fixed.bandwidth(2, 0.01), run.bandwidth(2, 0.01));
    assert_eq!(run.window(), N);
    assert_eq!((fixed.lag(), fixed.order()), (run.lag(), run.order()));
}

#[test]
fn runtime_savitzky_golay_equals_const_bit_for_bit() {
    for order in 2..=4 {
        for lag in [0, 1] {
            same_as_const::<5>(order, lag);
            same_as_const::<7>(order, lag);
            same_as_const::<9>(order, lag);
            same_as_const::<21>(order, lag);
            same_as_const::<41>(order, lag);
            same_as_const::<64>(order, lag);
        }
        same_as_const::<5>(order, 4);
        same_as_const::<7>(order, 3);
        same_as_const::<9>(order, 4);
        same_as_const::<21>(order, 10);
        same_as_const::<41>(order, 40);
    }
    same_as_const::<3>(2, 1);
    same_as_const::<4>(3, 2);
}

#[test]
fn runtime_window_is_checked() {
    let (q, fs) = (1e-4, 1000.0);
    assert_eq!(
        SavitzkyGolayRuntime::<MAX_WINDOW>::new(MAX_WINDOW + 1, q, fs, 4, 3),
        Err(EncoderError::WindowTooLong {
            window: MAX_WINDOW + 1,
            capacity: MAX_WINDOW
        })
    );
    assert_eq!(
        SavitzkyGolayRuntime::<16>::new(4, q, fs, 4, 1),
        Err(EncoderError::InvalidWindow {
            window: 4,
            order: 4
        })
    );
    assert_eq!(
        SavitzkyGolayRuntime::<16>::new(9, q, fs, 4, 9),
        Err(EncoderError::InvalidLag { lag: 9, window: 9 })
    );
    // A window shorter than the capacity leaves the rest of the buffer out of every sum: a
    // constant stream of any size gives zero rate and acceleration exactly.
    let mut sg = SavitzkyGolayRuntime::<64>::new(7, q, fs, 4, 3).unwrap();
    let d = (0..7).filter_map(|_| sg.push(123_456)).last().unwrap();
    assert_eq!((d.rate, d.acceleration), (0.0, 0.0));
    assert_eq!(d.angle, 123_456.0 * q);
}

#[test]
fn differentiators_work_as_trait_objects() {
    let enc = Encoder::new(1 << 16, 1000.0).unwrap();
    let modes = [OscillatorMode {
        omega: 2.0 * std::f64::consts::PI * 15.4,
        zeta: 0.0,
        accel_noise: 0.1,
    }];
    let sg = SavitzkyGolay::<7>::for_encoder(&enc, 4, 3).unwrap();
    let rt = SavitzkyGolayRuntime::<MAX_WINDOW>::for_encoder(&enc, 9, 4, 4).unwrap();
    let kf = ModalKalman::<2>::new(&modes, enc.quantum(), enc.sample_rate(), 0.0).unwrap();
    let (mut sg_ref, mut rt_ref, mut kf_ref) = (sg, rt, kf);
    let mut all: Vec<Box<dyn Differentiator>> = vec![Box::new(sg), Box::new(rt), Box::new(kf)];
    assert_eq!(
        all.iter()
            .map(|d| (d.lag(), d.warm_up()))
            .collect::<Vec<_>>(),
        [(3, 6), (4, 8), (0, 0)]
    );
    assert_eq!(all[0].delay(), 0.003);
    assert_eq!(all[2].delay(), 0.0);
    assert_eq!(
        all[0].noise_gains(NoiseCriterion::Rms),
        sg.noise_gains(NoiseCriterion::Rms)
    );
    assert_eq!(all[2].response_error(1, 50.0), kf.response_error(1, 50.0));
    for (k, c) in counts(60, 7).into_iter().enumerate() {
        let got: Vec<_> = all.iter_mut().map(|d| d.step(c).unwrap()).collect();
        assert_eq!(got[0], sg_ref.push(c), "sample {k}");
        assert_eq!(got[1], rt_ref.push(c), "sample {k}");
        assert_eq!(got[2], Some(kf_ref.push(c)), "sample {k}");
        assert_eq!(got[0].is_some(), k >= 6);
        assert_eq!(got[1].is_some(), k >= 8);
    }
    for d in &mut all {
        d.reset();
    }
    assert_eq!(all[0].step(5).unwrap(), None);
}

#[test]
fn encoder_channel_equals_the_pipeline_written_out() {
    for lag in [0usize, 3, 6] {
        let mut enc = Encoder::new(1 << 14, 1000.0).unwrap();
        let mut by_hand_enc = enc;
        let sg = SavitzkyGolay::<7>::for_encoder(&enc, 4, lag).unwrap();
        let mut by_hand = sg;
        let mut ch = EncoderChannel::new(sg).unwrap();
        assert_eq!(
            (ch.warm_up(), ch.lag(), ch.delay()),
            (6, lag, lag as f64 / 1000.0)
        );
        let mut angles = Vec::new();
        for k in 0..200 {
            let theta = 0.3 * (k as f64 * 0.05).sin() + 0.01 * (k as f64 * 0.9).cos();
            let got = ch.read(&mut enc, theta).unwrap();
            let c = by_hand_enc.read(theta).unwrap();
            angles.push(by_hand_enc.angle(c));
            match (got, by_hand.push(c)) {
                (None, None) => assert!(k < 6),
                (Some(s), Some(d)) => {
                    assert_eq!((s.index, s.stamp, s.counts), (k, k - lag, c));
                    assert_eq!(s.angle.to_bits(), angles[k].to_bits());
                    assert_eq!(s.angle_at_stamp.to_bits(), angles[k - lag].to_bits());
                    assert_eq!(s.derivatives, d);
                }
                (a, b) => panic!("sample {k}: channel {a:?}, by hand {b:?}"),
            }
        }
        ch.reset();
        assert_eq!(ch.push(0).unwrap(), None);
    }
    // The observer answers from the first count, undelayed.
    let modes = [OscillatorMode {
        omega: 100.0,
        zeta: 0.0,
        accel_noise: 0.1,
    }];
    let kf = ModalKalman::<2>::new(&modes, 1e-4, 1000.0, 0.0).unwrap();
    let mut ch = EncoderChannel::new(kf).unwrap();
    let s = ch.push(10).unwrap().unwrap();
    assert_eq!((s.index, s.stamp, s.angle_at_stamp), (0, 0, 10.0 * 1e-4));
}

#[test]
fn estimate_into_and_batch_equal_estimate() {
    let model = platen();
    let tip = model.n_nodes() - 1;
    let one = design_gains(&model, &[0], &[Measurement::Slope { node: tip }]).unwrap();
    let two = design_gains(
        &model,
        &[0, 1],
        &[
            Measurement::Slope { node: tip },
            Measurement::Deflection { node: 2 },
        ],
    )
    .unwrap();
    let nodes = model.n_nodes();
    let mut overflow_checked = 0;
    for gm in [&one, &two] {
        let k = gm.n_measurements();
        let mut rng = SplitMix64::new(k as u64);
        let count = 37;
        let y: Vec<f64> = (0..count * k).map(|_| rng.next_gaussian() * 0.01).collect();
        let mut tip_out = vec![0.0; count];
        let mut w = vec![0.0; count * nodes];
        let mut th = vec![0.0; count * nodes];
        gm.estimate_batch(
            &y,
            BatchOutput {
                tip: &mut tip_out,
                deflection: Some(&mut w),
                slope: Some(&mut th),
            },
        )
        .unwrap();
        let mut tip_only = vec![0.0; count];
        gm.estimate_batch(
            &y,
            BatchOutput {
                tip: &mut tip_only,
                deflection: None,
                slope: None,
            },
        )
        .unwrap();
        let mut q = vec![0.0; gm.n_dof()];
        for s in 0..count {
            let ys = &y[s * k..(s + 1) * k];
            let want = gm.estimate(ys).unwrap();
            gm.estimate_into(ys, &mut q).unwrap();
            assert!(q.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!(tip_out[s].to_bits(), want[2 * nodes - 2].to_bits());
            assert_eq!(tip_only[s].to_bits(), want[2 * nodes - 2].to_bits());
            for j in 0..nodes {
                assert_eq!(w[s * nodes + j].to_bits(), want[2 * j].to_bits());
                assert_eq!(th[s * nodes + j].to_bits(), want[2 * j + 1].to_bits());
            }
        }
        // Errors name the sample, as the per-sample path names the measurement.
        let mut bad = y.clone();
        bad[5 * k + k - 1] = f64::NAN;
        let e = gm
            .estimate_batch(
                &bad,
                BatchOutput {
                    tip: &mut tip_out,
                    deflection: None,
                    slope: None,
                },
            )
            .unwrap_err();
        assert_eq!(e.sample, 5);
        assert!(matches!(e.error, EstimatorError::NonFiniteInput { .. }));
        // Finite inputs overflow only through a gain above 1 (f64::MAX · g).
        let g_max = (0..gm.n_dof())
            .flat_map(|d| gm.row(d).unwrap().to_vec())
            .fold(0.0f64, |m, g| m.max(g.abs()));
        if g_max > 1.0 {
            overflow_checked += 1;
            let mut huge = y.clone();
            for v in &mut huge[9 * k..10 * k] {
                *v = f64::MAX;
            }
            let e = gm
                .estimate_batch(
                    &huge,
                    BatchOutput {
                        tip: &mut tip_out,
                        deflection: Some(&mut w),
                        slope: Some(&mut th),
                    },
                )
                .unwrap_err();
            assert_eq!((e.sample, e.error), (9, EstimatorError::Overflow));
            assert_eq!(
                gm.estimate(&huge[9 * k..10 * k]),
                Err(EstimatorError::Overflow)
            );
        }
        assert_eq!(
            gm.estimate_into(&y[..k], &mut q[..1]),
            Err(EstimatorError::BadDimension { dofs: 1 })
        );
    }
    assert!(
        overflow_checked > 0,
        "no gain set could overflow: the check never ran"
    );
}

#[test]
fn estimators_follow_the_online_convention() {
    let model = platen();
    let gm = design_gains(&model, &[0], &[Measurement::Slope { node: 3 }]).unwrap();
    let mut est: Estimator<8, 1> = gm.to_estimator().unwrap();
    let mut reference = est;
    let sample = Sample {
        position: [0.01],
        rate: Some([0.2]),
        acceleration: None,
    };
    let got = Online::step(&mut est, sample).unwrap();
    assert_eq!(&got, reference.step(&sample).unwrap());
    assert!(Online::step(&mut est, Sample::position([f64::NAN])).is_err());
    assert_eq!(
        est.last(),
        &got,
        "a refused sample leaves the state unchanged"
    );
    let mut tip = TipSensor::new(0.29059).unwrap();
    assert_eq!(tip.step([0.01, 0.2, 3.0]), tip.kinematics(0.01, 0.2, 3.0));
}

#[test]
fn enums_named_as_text_round_trip() {
    for c in [NoiseCriterion::Rms, NoiseCriterion::WorstCase] {
        assert_eq!(c.to_string().parse::<NoiseCriterion>(), Ok(c));
    }
    assert_eq!("Worst_Case".parse(), Ok(NoiseCriterion::WorstCase));
    assert_eq!("max".parse(), Ok(NoiseCriterion::WorstCase));
    for q in [Quantity::Deflection, Quantity::Rate, Quantity::Acceleration] {
        assert_eq!(q.to_string().parse::<Quantity>(), Ok(q));
    }
    for l in [
        ReferenceLine::Undeformed,
        ReferenceLine::RootTangent,
        ReferenceLine::Chord,
    ] {
        assert_eq!(l.to_string().parse::<ReferenceLine>(), Ok(l));
    }
    assert_eq!("root_tangent".parse(), Ok(ReferenceLine::RootTangent));
    for b in [IkBranch::ElbowOut, IkBranch::ElbowIn] {
        assert_eq!(b.to_string().parse::<IkBranch>(), Ok(b));
    }
    let e = "sideways".parse::<ReferenceLine>().unwrap_err();
    assert_eq!(
        e.to_string(),
        "unknown reference line; expected 'undeformed', 'root-tangent' or 'chord'"
    );
    assert!("elbow".parse::<IkBranch>().is_err());
    assert!("".parse::<NoiseCriterion>().is_err());
}
