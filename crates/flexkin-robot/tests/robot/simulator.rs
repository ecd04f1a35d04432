//! The robot in the simulator's config: what the simulator cannot build is refused at the robot
//! file's key, and a run config may not set what the robot file sets.

use flexkin_robot::{ErrorKind, Robot};
use flexkin_sim::Config;

use crate::{PAPER, TWO_PLATEN};

fn robot(text: &str) -> Robot {
    Robot::from_toml_str(text, "robot.toml").unwrap()
}

#[test]
fn run_config_gives_the_excitation_and_the_robot_the_rest() {
    let r = robot(TWO_PLATEN);
    let run = "scenario = \"delta\"\nduration = 0.5\ngravity = false\n";
    let Config::Delta(c) = r.run_from_toml_str(run, "run.toml").unwrap() else {
        panic!("a delta config expected")
    };
    assert_eq!(c.duration, 0.5);
    assert!(!c.gravity);
    assert_eq!(c.link.platens, 2);
    assert_eq!(c.geometry.platform_mass, 0.2);
    // The paper preset's run on this robot differs from it only in the robot's keys.
    let Config::Delta(p) = r.paper_run().unwrap() else {
        panic!()
    };
    assert_eq!(p.motors, flexkin_sim::DeltaConfig::default().motors);
    assert_eq!(p.geometry, c.geometry);
}

#[test]
fn run_config_may_not_set_the_robots_keys() {
    let r = robot(PAPER);
    for (text, key, line, col) in [
        (
            "scenario = \"delta\"\n[geometry]\nbase_radius = 0.2\n",
            "geometry",
            2,
            2,
        ),
        (
            "scenario = \"delta\"\nduration = 1.0\nsample_rate = 500.0\n",
            "sample_rate",
            3,
            1,
        ),
    ] {
        let e = r.run_from_toml_str(text, "run.toml").unwrap_err();
        assert_eq!(e.kind(), Some(ErrorKind::Inconsistent), "{e}");
        assert_eq!(e.key(), Some(key), "{e}");
        assert_eq!(e.position(), Some((line, col)), "{e}");
        assert!(
            e.to_string()
                .starts_with(&format!("run.toml:{line}:{col}: {key}: ")),
            "{e}"
        );
    }
    let e = r
        .run_from_toml_str("scenario = \"hub\"\n", "run.toml")
        .unwrap_err();
    assert_eq!(e.key(), Some("scenario"), "{e}");
    // The run config's own mistakes are placed in the run config.
    let e = r
        .run_from_toml_str("scenario = \"delta\"\nsegmnets = 4\n", "run.toml")
        .unwrap_err();
    assert_eq!(e.kind(), Some(ErrorKind::UnknownKey), "{e}");
    assert_eq!(e.position(), Some((2, 1)), "{e}");
    let e = r
        .run_from_toml_str("scenario = \"delta\"\nduration = -1.0\n", "run.toml")
        .unwrap_err();
    assert_eq!(e.key(), Some("duration"), "{e}");
    assert_eq!(e.position(), Some((2, 1)), "{e}");
}

#[test]
fn what_the_simulator_cannot_build_is_refused_at_the_robots_key() {
    // EI and ρA directly: fine for the sensor, not for the simulator's segments.
    let start = PAPER.find("width = 0.015").unwrap();
    let end = PAPER.find("platens = 1").unwrap();
    let ei = format!(
        "{}ei = 2.39625\nrho_a = 0.1233\n{}",
        &PAPER[..start],
        &PAPER[end..]
    );
    let r = robot(&ei);
    assert!((r.link.ei() - 2.39625).abs() < 1e-12);
    let e = r.paper_run().unwrap_err();
    assert_eq!(e.kind(), Some(ErrorKind::Unsupported), "{e}");
    assert_eq!(e.key(), Some("link.ei"), "{e}");
    let line = ei.lines().position(|l| l.starts_with("ei =")).unwrap() + 1;
    assert_eq!(e.position(), Some((line, 1)), "{e}");
    // Arms at other angles.
    let skew = PAPER.replace(
        "beta = [0.0, 2.0943951023931953, 4.1887902047863905]",
        "beta = [0.0, 2.0, 4.1887902047863905]",
    );
    let e = robot(&skew).paper_run().unwrap_err();
    assert_eq!(e.key(), Some("geometry.beta[1]"), "{e}");
    // A sample rate the simulator's step does not divide: dt = 2e-4 s, 300 Hz.
    let slow = PAPER.replace("sample_rate = 1000.0", "sample_rate = 300.0");
    let r = robot(&slow);
    let e = r.paper_run().unwrap_err();
    assert_eq!(e.key(), Some("sensor.sample_rate"), "{e}");
    assert_eq!(e.kind(), Some(ErrorKind::Unsupported), "{e}");
    let line = slow
        .lines()
        .position(|l| l.starts_with("sample_rate"))
        .unwrap()
        + 1;
    assert_eq!(e.position(), Some((line, 1)), "{e}");
    assert!(e.to_string().contains("1 / (dt · sample_rate)"), "{e}");
}
