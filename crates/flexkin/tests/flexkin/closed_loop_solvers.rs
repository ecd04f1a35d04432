//! The structured solver (the default) against the dense reference solver it replaced
//! (`LoopSolver::Dense`, today's algorithm kept in the crate), run side by side on the paper's
//! excitation with a 43 Hz, 30 mrad tip-slope oscillation for every arrangement and model: both
//! converge to the same solution of the loop closure, so they must agree to within the
//! convergence tolerances (1e-11 m, 1e-10 rad) times the conditioning, and the structured
//! solution must itself close the loop (residual at round-off for the square arrangements).
#![allow(clippy::needless_range_loop)]

use flexkin::closed_loop::{
    Arrangement, JointReadings, LinkShape, LoopOptions, LoopSensor, LoopSolver, RESIDUAL_FLOOR,
};
use flexkin::delta::DeltaGeometry;
use std::f64::consts::PI;

type Cycle = (JointReadings, JointReadings, JointReadings);

/// 1.5 s of 1 kHz samples; the readings of A and B are those C's solution implies.
fn trajectory() -> Vec<Cycle> {
    let f = [3.0, 2.25, 3.6];
    let wf = 2.0 * PI * 43.0;
    let g = DeltaGeometry::paper();
    let mut c = LoopSensor::new(
        g,
        LinkShape::<1>::pinned_pinned(g.lower_arm()).unwrap(),
        Arrangement::RootTangentSlope,
    )
    .unwrap();
    (0..1500)
        .map(|s| {
            let t = s as f64 * 1e-3;
            let (mut x, mut v, mut a) = Default::default();
            let (x, v, a): (&mut JointReadings, &mut JointReadings, &mut JointReadings) =
                (&mut x, &mut v, &mut a);
            for i in 0..3 {
                let w = 2.0 * PI * f[i];
                let (sn, cs) = (w * t).sin_cos();
                x.motor[i] = 0.5 * sn;
                v.motor[i] = 0.5 * w * cs;
                a.motor[i] = -0.5 * w * w * sn;
                let (sn, cs) = (wf * t + i as f64).sin_cos();
                x.tip_slope[i] = 0.03 * sn;
                v.tip_slope[i] = 0.03 * wf * cs;
                a.tip_slope[i] = -0.03 * wf * wf * sn;
            }
            let e = c.estimate(x, v, a).unwrap();
            for i in 0..3 {
                x.platform[i] = e.joints[i][3];
                x.elbow[i] = e.joints[i][0];
            }
            (*x, *v, *a)
        })
        .collect()
}

fn sensor<const K: usize>(arr: Arrangement, solver: LoopSolver) -> LoopSensor<K> {
    let g = DeltaGeometry::paper();
    let mut o = LoopOptions::default();
    o.solver = solver;
    LoopSensor::new(
        g,
        LinkShape::<K>::pinned_pinned(g.lower_arm()).unwrap(),
        arr,
    )
    .unwrap()
    .with_options(o)
    .unwrap()
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

fn compare<const K: usize>(arr: Arrangement, traj: &[Cycle]) {
    let mut s = sensor::<K>(arr, LoopSolver::Structured);
    let mut d = sensor::<K>(arr, LoopSolver::Dense);
    let square = s.unknowns() == 18;
    let (mut wx, mut wv, mut wa, mut wk) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut floor = 0usize;
    for (k, (x, v, a)) in traj.iter().enumerate() {
        let es = s
            .estimate(x, v, a)
            .unwrap_or_else(|e| panic!("{arr:?} K={K} {k}: {e}"));
        let ed = d.estimate(x, v, a).unwrap();
        assert_eq!(s.status(&es), d.status(&ed), "{arr:?} K={K} {k}");
        if square {
            // Closed to the step tolerances (1e-10 rad, 1e-11 m / l_T), most cycles to round-off.
            assert!(es.residual <= 1e-10, "{arr:?} {k}: {:e}", es.residual);
            floor += usize::from(es.residual <= RESIDUAL_FLOOR);
        } else {
            // The model's misfit (one mode cannot follow C's readings exactly): the same
            // least-squares minimum.
            let dr = (es.residual - ed.residual).abs();
            assert!(
                dr <= 1e-10,
                "{arr:?} {k}: {:e} vs {:e}",
                es.residual,
                ed.residual
            );
        }
        for i in 0..3 {
            wx = wx.max(rel(es.deflection[i], ed.deflection[i], 1.0));
            wx = wx.max(rel(es.tcp[i], ed.tcp[i], 1.0));
            for m in 0..4 {
                wx = wx.max(rel(es.joints[i][m], ed.joints[i][m], 1.0));
            }
            // Rates and accelerations relative to their size on this run (≈ 0.02 m/s,
            // 10 m/s² for the deflection; the TCP's ≈ 1 m/s, 30 m/s²).
            wv = wv.max(rel(es.deflection_rate[i], ed.deflection_rate[i], 0.02));
            wv = wv.max(rel(es.tcp_rate[i], ed.tcp_rate[i], 1.0));
            wa = wa.max(rel(es.deflection_acc[i], ed.deflection_acc[i], 10.0));
            wa = wa.max(rel(es.tcp_acc[i], ed.tcp_acc[i], 30.0));
        }
        let (ks, kd) = (es.quality.condition, ed.quality.condition);
        wk = wk.max(rel(ks, kd, kd));
    }
    println!(
        "{arr:?} K={K}: at the floor {floor}, state {wx:.2e}, rates {wv:.2e}, accelerations {wa:.2e}, condition {wk:.2e}"
    );
    if square {
        assert!(
            floor * 10 >= traj.len() * 9,
            "{arr:?} K={K}: {floor} at the floor"
        );
    }
    // The state: both solutions within the step tolerances of the one root (κ ≲ 1e3).
    assert!(wx < 1e-9, "{arr:?} K={K}: state differs by {wx:e}");
    // Rates: J ż = −R_u u̇ at states 1e-10 apart; accelerations: plus the central second
    // difference of both, whose round-off ε/h² ≈ 1e-8 of the residual's scale, amplified by κ.
    assert!(wv < 1e-7, "{arr:?} K={K}: rates differ by {wv:e}");
    assert!(wa < 3e-5, "{arr:?} K={K}: accelerations differ by {wa:e}");
    // Both estimate ‖J‖_F / σ_min by the same inverse iteration on JᵀJ.
    assert!(
        wk < 1e-3,
        "{arr:?} K={K}: condition estimates differ by {wk:e}"
    );
}

#[test]
fn the_structured_solver_agrees_with_the_dense_reference() {
    let traj = trajectory();
    compare::<1>(Arrangement::PlatformJoint, &traj);
    compare::<1>(Arrangement::PlatformAndElbow, &traj);
    compare::<2>(Arrangement::PlatformAndElbow, &traj);
    compare::<1>(Arrangement::RootTangentSlope, &traj);
}
