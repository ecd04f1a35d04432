//! The online estimator step, the tip sensor, the encoder read and the
//! differentiator allocate nothing (counting global allocator, per thread so that the test
//! harness's own threads do not interfere).
// Index loops over DOFs and samples mirror the maths.
#![allow(clippy::needless_range_loop)]
use crate::estimator_support;

use flexkin::encoder::{Encoder, ModalKalman, OscillatorMode, SavitzkyGolay};
use flexkin::estimator::{Estimator, Sample, tip_slope_gains};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocs() -> usize {
    ALLOCS.with(|c| c.get())
}

#[test]
fn online_path_allocates_nothing() {
    // Offline design allocates (and the counter sees it: the test can fail).
    let before = allocs();
    let model = estimator_support::platen();
    let g = tip_slope_gains(&model, 0).unwrap();
    assert!(allocs() > before, "counter does not count");

    let mut est: Estimator<8, 1> = g.to_estimator().unwrap();
    let tip = g.to_tip_sensor().unwrap();
    let mut enc = Encoder::new(1 << 20, 1000.0)
        .unwrap()
        .with_noise(0.3, 7)
        .unwrap();
    let mut sg = SavitzkyGolay::<9>::for_encoder(&enc, 4, 4).unwrap();
    let modes = [model.omega[0], model.omega[1]].map(|omega| OscillatorMode {
        omega,
        zeta: 0.0,
        accel_noise: 0.1,
    });
    let mut kf = ModalKalman::<4>::new(&modes, enc.quantum(), 1000.0, 0.0).unwrap();
    let start = allocs();
    let mut sink = 0.0;
    for i in 0..10_000 {
        let t = i as f64 * 1e-3;
        let th = 1e-2 * (96.0 * t).sin();
        let c = enc.read(th).unwrap();
        let k = kf.push(c);
        sink += k.acceleration + kf.mode(0).unwrap()[2];
        if let Some(d) = sg.push(c) {
            let s = Sample {
                position: [enc.angle(c)],
                rate: Some([d.rate]),
                acceleration: Some([d.acceleration]),
            };
            sink += est.step(&s).unwrap().tip_deflection();
            sink += tip.kinematics(th, d.rate, d.acceleration).unwrap().rate;
        }
        // Error paths must not allocate either.
        assert!(est.step(&Sample::position([f64::NAN])).is_err());
        assert!(enc.read(f64::INFINITY).is_err());
    }
    let used = allocs() - start;
    assert!(sink.is_finite());
    assert_eq!(used, 0, "online path allocated {used} times");
}

/// The closed-loop sensor's cycle (Newton, Jacobian, factorisation, rates) runs on the
/// stack too.
#[test]
fn closed_loop_cycle_allocates_nothing() {
    use flexkin::closed_loop::{Arrangement, JointReadings, LinkShape, LoopSensor};
    use flexkin::delta::DeltaGeometry;
    let g = DeltaGeometry::paper();
    let mut s = LoopSensor::new(
        g,
        LinkShape::<1>::pinned_pinned(g.lower_arm()).unwrap(),
        Arrangement::RootTangentSlope,
    )
    .unwrap();
    let before = allocs();
    let mut sum = 0.0;
    for k in 0..200 {
        let t = k as f64 * 1e-3;
        let mut x = JointReadings::default();
        let mut v = JointReadings::default();
        for i in 0..3 {
            let w = 2.0 * std::f64::consts::PI * (3.0 + i as f64);
            x.motor[i] = 0.3 * (w * t).sin();
            v.motor[i] = 0.3 * w * (w * t).cos();
            x.tip_slope[i] = 0.02 * (270.0 * t + i as f64).sin();
        }
        if (100..104).contains(&k) {
            // The failure path too: a garbage reading refused and held.
            x.tip_slope[1] += 0.5;
        }
        let (e, _) = s
            .estimate_or_hold(&x, &v, &JointReadings::default())
            .unwrap();
        sum += e.deflection[0] + e.tcp[2];
    }
    assert_eq!(allocs() - before, 0, "the closed-loop cycle allocated");
    assert!(sum.is_finite());
}
