//! The prescribed-motion mechanism (`drive.rs`) on the smallest scenario that has it: one link
//! clamped to a kinematically driven hub — the Delta's upper arm with its link, without the loop.
//!
//! Physics: a kinematic joint whose velocity is overwritten carries its children rigidly; only
//! the inertial loads of its acceleration bend them. `hub_inertial_load.rs` checks both drives
//! against the quasi-static Euler load; here the truth is a second formulation of the same dynamics: the link in the hub frame with the exact
//! fictitious forces (`drive = "hub_frame"`), at the paper's hub excitation (3 Hz, 0.5 rad,
//! ≈ f1/5: dynamic, with centrifugal and Coriolis terms), gravity on and off. Without the loads
//! the joint-driven link stays straight and the rms difference is 100 % of the signal.

use flexkin_sim::{Config, HubConfig, HubDrive, simulate};

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt()
}

#[test]
fn joint_drive_and_hub_frame_agree_in_dynamics() {
    for gravity in [false, true] {
        let run = |drive| {
            let cfg = HubConfig {
                duration: 1.0,
                gravity,
                drive,
                ..HubConfig::default()
            };
            simulate(&Config::Hub(cfg)).unwrap()
        };
        let a = run(HubDrive::Joint);
        let b = run(HubDrive::HubFrame);
        for col in ["tip_deflection", "tip_deflection_rate", "tip_slope"] {
            let (x, y) = (a.get(col).unwrap(), b.get(col).unwrap());
            let d: Vec<f64> = x.iter().zip(y).map(|(p, q)| p - q).collect();
            let (rd, rs) = (rms(&d), rms(y));
            eprintln!("gravity {gravity}, {col}: rms difference {rd:e} of rms {rs:e}");
            assert!(rs > 0.0);
            assert!(
                rd < 0.01 * rs,
                "gravity {gravity}, {col}: rms difference {rd:e} against rms {rs:e}"
            );
        }
    }
}
