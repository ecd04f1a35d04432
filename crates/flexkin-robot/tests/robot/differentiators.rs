//! The differentiator block: Savitzky–Golay timing from the core, the modal Kalman observer on
//! the link's own modes, and the settings that do not fit.

use flexkin_robot::{DifferentiatorSpec, ErrorKind, Robot};

use crate::PAPER;

const SG: &str = "type = \"savitzky-golay\"\nwindow = 7\norder = 4\nlag = 3";

fn with(diff: &str, rate: &str) -> String {
    PAPER
        .replace(SG, diff)
        .replace("sample_rate = 1000.0", rate)
}

#[test]
fn savitzky_golay_timing_is_the_cores() {
    let r = Robot::from_toml_str(PAPER, "paper.toml").unwrap();
    let c = r.check(1).unwrap();
    // Centred 7-sample window at 1 kHz: lag 3, 3 ms, first output at the 7th sample.
    for t in &c.timing {
        assert_eq!((t.lag, t.warm_up), (3, 6));
        assert!((t.delay - 0.003).abs() < 1e-15);
    }
    // The lag defaults to the centre.
    let r = Robot::from_toml_str(&PAPER.replace("\nlag = 3", ""), "p.toml").unwrap();
    assert_eq!(
        r.differentiator,
        DifferentiatorSpec::SavitzkyGolay {
            window: 7,
            order: 4,
            lag: 3
        }
    );
}

#[test]
fn modal_kalman_runs_on_the_links_modes() {
    let text = with(
        "type = \"modal-kalman\"\naccel_noise = [1.0e4, 1.0e2]\nzeta = 0.005",
        "sample_rate = 1000.0",
    );
    let r = Robot::from_toml_str(&text, "k.toml").unwrap();
    let c = r.check(1).unwrap();
    assert!(c.timing.iter().all(|t| t.lag == 0 && t.delay == 0.0));
    // At 100 Hz the link's second mode (173 Hz) is above Nyquist: refused at its oscillator.
    let text = with(
        "type = \"modal-kalman\"\naccel_noise = [1.0e4, 1.0e2, 1.0]",
        "sample_rate = 100.0",
    );
    let e = Robot::from_toml_str(&text, "k.toml").unwrap_err();
    assert_eq!(e.key(), Some("differentiator.accel_noise[2]"), "{e}");
    assert_eq!(e.kind(), Some(ErrorKind::Inconsistent), "{e}");
    assert!(
        e.to_string()
            .contains("above the Nyquist frequency 50.000 Hz"),
        "{e}"
    );
    // A Savitzky–Golay setting on the observer.
    let text = with(
        "type = \"modal-kalman\"\naccel_noise = [1.0e4]\nwindow = 7",
        "sample_rate = 1000.0",
    );
    let e = Robot::from_toml_str(&text, "k.toml").unwrap_err();
    assert_eq!(e.key(), Some("differentiator.window"), "{e}");
    let line = text
        .lines()
        .position(|l| l.starts_with("window = 7"))
        .unwrap()
        + 1;
    assert_eq!(e.position(), Some((line, 1)), "{e}");
    // An unknown type.
    let e = Robot::from_toml_str(&with("type = \"euler\"", "sample_rate = 1000.0"), "k.toml")
        .unwrap_err();
    assert_eq!(e.key(), Some("differentiator.type"), "{e}");
    assert!(
        e.to_string().contains("savitzky-golay or modal-kalman"),
        "{e}"
    );
}

#[test]
fn savitzky_golay_settings_out_of_range() {
    for (diff, key, says) in [
        (
            "type = \"savitzky-golay\"\nwindow = 7\norder = 5",
            "differentiator.order",
            "between 2 and 4",
        ),
        (
            "type = \"savitzky-golay\"\nwindow = 4\norder = 4",
            "differentiator.window",
            "order + 1 = 5",
        ),
        (
            "type = \"savitzky-golay\"\nwindow = 7\norder = 4\nlag = 7",
            "differentiator.lag",
            "below the window",
        ),
        (
            "type = \"savitzky-golay\"\norder = 4",
            "differentiator.window",
            "required",
        ),
    ] {
        let e = Robot::from_toml_str(&with(diff, "sample_rate = 1000.0"), "d.toml").unwrap_err();
        assert_eq!(e.key(), Some(key), "{e}");
        assert!(e.to_string().contains(says), "{e}");
    }
}
