//! Velocity and acceleration kinematics against finite differences of the closed-form FK
//!, and the singularity measure against a hand derivation.
#![allow(clippy::needless_range_loop)] // index loops over the three arms

use std::f64::consts::PI;

use flexkin::delta::{DeltaGeometry, DeltaPose};
use nalgebra::Vector3;

/// A smooth test motion: the paper's excitation (docs/design.md §2 reading of eq. 40) for the motors
/// and 2–15 mm deflections at other frequencies. Returns (value, first, second derivative).
fn motion(t: f64) -> ([[f64; 3]; 3], [[f64; 3]; 3]) {
    let f = [3.0, 2.25, 3.6];
    let mut q = [[0.0; 3]; 3];
    let mut d = [[0.0; 3]; 3];
    for k in 0..3 {
        let w = 2.0 * PI * f[k];
        q[0][k] = 0.5 * (w * t).sin();
        q[1][k] = 0.5 * w * (w * t).cos();
        q[2][k] = -0.5 * w * w * (w * t).sin();
        let (amp, wd, ph) = (
            [0.015, 0.008, 0.012][k],
            2.0 * PI * [7.0, 11.0, 5.0][k],
            [0.3, 1.1, 2.0][k],
        );
        d[0][k] = 0.002 + amp * (wd * t + ph).sin();
        d[1][k] = amp * wd * (wd * t + ph).cos();
        d[2][k] = -amp * wd * wd * (wd * t + ph).sin();
    }
    (q, d)
}

fn pose_at(g: &DeltaGeometry, t: f64) -> DeltaPose {
    let (q, d) = motion(t);
    g.forward_flex(q[0], d[0]).unwrap()
}

/// Relative column error of an analytic Jacobian against central differences of FK, at motor
/// angles along the excitation and deflections of 5–20 mm of either sign (a δ column is
/// proportional to δ_i, so a near-zero δ would only measure FD round-off).
#[test]
fn jacobians_match_central_differences() {
    let g = DeltaGeometry::paper();
    let (mut worst_q, mut worst_d): (f64, f64) = (0.0, 0.0);
    for k in 0..40 {
        let (q, _) = motion(k as f64 * 0.123);
        let q = q[0];
        let d = [0, 1, 2].map(|i| {
            let m = 0.005 + 0.015 * (0.7 * (k * (i + 1)) as f64).sin().abs();
            if (k + i) % 2 == 0 { m } else { -m }
        });
        let jac = g.forward_flex(q, d).unwrap().jacobians(&g).unwrap();
        for i in 0..3 {
            let h = 1e-6;
            let (mut qp, mut qm) = (q, q);
            qp[i] += h;
            qm[i] -= h;
            let fd =
                (g.forward_flex(qp, d).unwrap().p - g.forward_flex(qm, d).unwrap().p) / (2.0 * h);
            let col = jac.jq.column(i).into_owned();
            worst_q = worst_q.max((col - fd).amax() / col.amax());

            let (mut dp, mut dm) = (d, d);
            dp[i] += h;
            dm[i] -= h;
            let fd =
                (g.forward_flex(q, dp).unwrap().p - g.forward_flex(q, dm).unwrap().p) / (2.0 * h);
            let col = jac.jdelta.column(i).into_owned();
            worst_d = worst_d.max((col - fd).amax() / col.amax());
        }
    }
    println!(
        "worst relative Jacobian column error vs central FD: J_q {worst_q:e}, J_δ {worst_d:e}"
    );
    assert!(worst_q < 1e-7, "{worst_q:e}");
    assert!(worst_d < 1e-7, "{worst_d:e}");
}

/// Along the trajectory: ṗ agrees with central differences of FK positions, p̈ with central
/// differences of ṗ, and the matrix and matrix-free velocity paths agree. Errors relative to
/// the largest |ṗ| / |p̈| seen.
#[test]
fn velocities_and_accelerations_along_a_trajectory() {
    let g = DeltaGeometry::paper();
    let h = 1e-5;
    let (mut ev, mut ea, mut vmax, mut amax, mut ej): (f64, f64, f64, f64, f64) =
        (0.0, 0.0, 0.0, 0.0, 0.0);
    let vel = |t: f64| {
        let (q, d) = motion(t);
        pose_at(&g, t).tcp_velocity(&g, q[1], d[1]).unwrap()
    };
    for k in 0..500 {
        let t = k as f64 * 0.01;
        let (q, d) = motion(t);
        let pose = pose_at(&g, t);
        let (v, a) = pose.tcp_acceleration(&g, q[1], q[2], d[1], d[2]).unwrap();
        let fd_v = (pose_at(&g, t + h).p - pose_at(&g, t - h).p) / (2.0 * h);
        let fd_a = (vel(t + h) - vel(t - h)) / (2.0 * h);
        let jac = pose.jacobians(&g).unwrap();
        let vj = jac.jq * Vector3::from(q[1]) + jac.jdelta * Vector3::from(d[1]);
        ev = ev.max((v - fd_v).amax());
        ea = ea.max((a - fd_a).amax());
        ej = ej.max((v - vj).amax());
        vmax = vmax.max(v.amax());
        amax = amax.max(a.amax());
    }
    println!(
        "max |v| = {vmax:.3} m/s, max |a| = {amax:.3} m/s²; FD errors: v {ev:e} m/s, a {ea:e} m/s², matrix path {ej:e}"
    );
    assert!(ev / vmax < 1e-7, "{}", ev / vmax);
    assert!(ea / amax < 1e-7, "{}", ea / amax);
    assert!(ej / vmax < 1e-14);
}

/// Inverse velocity kinematics undoes the forward one.
#[test]
fn motor_rates_invert_tcp_velocity() {
    let g = DeltaGeometry::paper();
    for k in 0..50 {
        let (q, d) = motion(k as f64 * 0.097);
        let pose = pose_at(&g, k as f64 * 0.097);
        let v = pose.tcp_velocity(&g, q[1], d[1]).unwrap();
        let qd = pose.motor_rates(&g, &v, d[1]).unwrap();
        for i in 0..3 {
            assert!((qd[i] - q[1][i]).abs() < 1e-12 * (1.0 + q[1][i].abs()));
        }
    }
}

/// At home, by hand: each unit chord is u_i = (−0.21 e_r,i − h e_z)/0.4 with h = 0.340441…, so
/// |det[u_1 u_2 u_3]| = h·0.21²·|det[[cos β_i, sin β_i, 1]]|/0.4³ = h·0.0441·(3√3/2)/0.064, and
/// the elbow velocity is along −z, so |û_i·b̂_i| = h/0.4.
#[test]
fn singularity_measure_at_home_by_hand() {
    let g = DeltaGeometry::paper();
    let s = g.forward_flex([0.0; 3], [0.0; 3]).unwrap().singularity(&g);
    let h = (0.4f64 * 0.4 - 0.21 * 0.21).sqrt();
    let direct = h * 0.0441 * (1.5 * 3f64.sqrt()) / 0.064;
    assert!(
        (s.direct - direct).abs() < 1e-14,
        "{} vs {direct}",
        s.direct
    );
    for m in s.inverse {
        assert!((m - h / 0.4).abs() < 1e-14);
    }
    assert!((s.min() - direct.min(h / 0.4)).abs() < 1e-14);
}
