//! The flexible Delta: short-horizon paper preset (acceptance 4, short), a robot at rest staying
//! at rest, and determinism.
use flexkin_sim::geometry::DeltaKinematics;
use flexkin_sim::{Config, DeltaConfig, MotorProfile, simulate};

#[test]
fn paper_preset_short_horizon_closes_loops_and_follows_the_motors() {
    let c = DeltaConfig {
        duration: 0.15,
        ..Default::default()
    };
    let r = simulate(&Config::Delta(c.clone())).unwrap();
    let kin = DeltaKinematics::new(&c.geometry, c.link.length);
    let t = r.get("t").unwrap();
    assert_eq!(t.len(), 151);
    // motor angles follow the prescription to round-off
    for i in 0..3 {
        let q = r.get(&format!("l{}_motor_angle", i + 1)).unwrap();
        for (tk, qk) in t.iter().zip(q) {
            assert!((qk - c.motors[i].angle(*tk)).abs() < 1e-12);
        }
    }
    // loop closure
    let le = r.get("loop_error_max").unwrap();
    let lmax = le.iter().cloned().fold(0.0, f64::max);
    eprintln!("max loop-closure error {lmax:e} m");
    assert!(lmax < 1e-6);
    // t = 0 is the independent rigid pose
    let p0 = kin.forward([0.0; 3]).unwrap();
    assert!((r.get("tcp_z").unwrap()[0] - p0.z).abs() < 1e-12);
    // TCP vs rigid kinematics from the recorded motor angles: the difference is the flexible
    // effect (second order in δ) plus the platform tilt (docs/design.md §6) times the platform radius
    let mut worst: f64 = 0.0;
    for k in 0..r.len() {
        let q = [1, 2, 3].map(|i| r.get(&format!("l{i}_motor_angle")).unwrap()[k]);
        let p = kin.forward(q).unwrap();
        let e = ((r.get("tcp_x").unwrap()[k] - p.x).powi(2)
            + (r.get("tcp_y").unwrap()[k] - p.y).powi(2)
            + (r.get("tcp_z").unwrap()[k] - p.z).powi(2))
        .sqrt();
        let delta_max = [1, 2, 3]
            .map(|i| r.get(&format!("l{i}_tip_deflection")).unwrap()[k].abs())
            .into_iter()
            .fold(0.0, f64::max);
        let tilt = r.get("platform_rot_angle").unwrap()[k];
        // bound: δ²/l per link, plus the tilt moving the three joint points by tilt · d, amplified
        // by the leg geometry (factor 3 allowance)
        let bound = 3.0
            * (delta_max * delta_max / c.link.length + tilt * c.geometry.platform_radius)
            + 1e-9;
        worst = worst.max(e / bound);
    }
    eprintln!("max |tcp − rigid| / bound = {worst:.3}");
    assert!(worst < 1.0);
}

#[test]
fn robot_at_rest_without_gravity_stays_at_rest() {
    let c = DeltaConfig {
        duration: 0.05,
        gravity: false,
        motors: [
            MotorProfile::Constant { angle: 0.2 },
            MotorProfile::Constant { angle: -0.1 },
            MotorProfile::Constant { angle: 0.3 },
        ],
        ..Default::default()
    };
    let r = simulate(&Config::Delta(c.clone())).unwrap();
    let kin = DeltaKinematics::new(&c.geometry, c.link.length);
    let p = kin.forward([0.2, -0.1, 0.3]).unwrap();
    let pose = kin.inverse_passive([0.2, -0.1, 0.3]).unwrap();
    for k in 0..r.len() {
        assert!((r.get("tcp_x").unwrap()[k] - p.x).abs() < 1e-9);
        assert!((r.get("tcp_z").unwrap()[k] - p.z).abs() < 1e-9);
        for i in 1..=3 {
            assert!(r.get(&format!("l{i}_tip_deflection")).unwrap()[k].abs() < 1e-9);
            let qna = r.get(&format!("l{i}_elbow_q_na")).unwrap()[k];
            assert!((qna - pose.q_na[i - 1]).abs() < 1e-8);
            // the platform encoder reads q_a + q_na for a rigid, untilted robot
            let py = r.get(&format!("l{i}_platform_joint_y")).unwrap()[k];
            let qa = r.get(&format!("l{i}_motor_angle")).unwrap()[k];
            assert!(
                (py - (qa + qna)).abs() < 1e-8,
                "arm {i}: {py} vs {}",
                qa + qna
            );
        }
    }
}

#[test]
fn delta_runs_are_bit_identical() {
    let c = Config::Delta(DeltaConfig {
        duration: 0.02,
        ..Default::default()
    });
    let a = simulate(&c).unwrap();
    let b = simulate(&c).unwrap();
    assert_eq!(a.columns, b.columns);
}

/// Rigid limit: with links 1000× stiffer the deflections shrink 1000× and the platform only
/// translates (rotation bounded by the loop-closure solver's axis misalignment), so the TCP is
/// the independent rigid forward kinematics of the recorded motor angles.
#[test]
fn stiff_links_recover_the_rigid_delta() {
    let mut c = DeltaConfig {
        duration: 0.1,
        ..Default::default()
    };
    c.link.youngs_modulus *= 1000.0;
    let r = simulate(&Config::Delta(c.clone())).unwrap();
    let kin = DeltaKinematics::new(&c.geometry, c.link.length);
    let rot = r
        .get("platform_rot_angle")
        .unwrap()
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for k in 0..r.len() {
        let q = [1, 2, 3].map(|i| r.get(&format!("l{i}_motor_angle")).unwrap()[k]);
        let p = kin.forward(q).unwrap();
        for (a, pa) in ["tcp_x", "tcp_y", "tcp_z"].iter().zip([p.x, p.y, p.z]) {
            worst = worst.max((r.get(a).unwrap()[k] - pa).abs());
        }
    }
    eprintln!("stiff links: max platform rotation {rot:e} rad, max |tcp − rigid FK| {worst:e} m");
    assert!(rot < 1e-4);
    assert!(worst < 1e-5);
}
