//! `flexkin robot check` and `flexkin simulate --robot` end to end on the example robot files:
//! a valid file exits 0 with the derived model, a bad file exits non-zero with its one error
//! (key and line:column), and the simulator run from a robot file is the run of the
//! equivalent hand-written simulator config, bit for bit.

use std::path::{Path, PathBuf};

use crate::support::{flexkin, repo, scratch_dir};

fn temp_dir(name: &str) -> PathBuf {
    scratch_dir("robot-cli", name)
}

#[test]
fn robot_check_prints_the_derived_model_of_the_examples() {
    for (file, f1, l) in [
        ("paper.toml", 43.28, 0.400),
        ("two_platen.toml", 0.0, 0.450),
    ] {
        let path = repo().join("examples/robot").join(file);
        let o = flexkin(&["robot", "check", path.to_str().unwrap()]);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(out.contains("valid robot file"), "{out}");
        assert!(out.contains("343 of 343 reachable"), "{out}");
        assert!(
            out.contains("arrangement platform-and-elbow (B), 2 mode(s)"),
            "{out}"
        );
        // The pinned-pinned constant gain is L/2.
        assert!(
            out.contains(&format!("= {:.6} m/rad = 0.5000 l_T", l / 2.0)),
            "{out}"
        );
        if f1 > 0.0 {
            assert!(out.contains(&format!("     1  {f1:>10.4}")), "{out}");
        }
    }
    // A coarser grid is the user's choice.
    let path = repo().join("examples/robot/paper.toml");
    let o = flexkin(&["robot", "check", "--grid", "3", path.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("27 of 27 reachable"));
}

#[test]
fn robot_check_refuses_a_bad_file_with_one_error() {
    let dir = temp_dir("check");
    let text = std::fs::read_to_string(repo().join("examples/robot/paper.toml")).unwrap();
    let line = text
        .lines()
        .position(|l| l.starts_with("thickness = 0.003"))
        .unwrap()
        + 1;
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        text.replace("thickness = 0.003", "thickness = -0.003"),
    )
    .unwrap();
    let o = flexkin(&["robot", "check", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(o.stdout.is_empty());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(&format!("bad.toml:{line}:1: link.thickness: invalid value")),
        "{err}"
    );
    let o = flexkin(&["robot", "check", dir.join("missing.toml").to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.toml"));
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn simulate_from_a_robot_file_is_the_equivalent_config_bit_for_bit() {
    let dir = temp_dir("sim");
    let robot = repo().join("examples/robot/two_platen.toml");
    let run = dir.join("run.toml");
    // A run config: the excitation and numerics, no robot.
    let head = "scenario = \"delta\"\nduration = 0.01\nsegments = 4\n";
    let motors = "\n[[motors]]\ntype = \"constant\"\nangle = 0.1\n\n[[motors]]\ntype = \"constant\"\nangle = 0.0\n\n[[motors]]\ntype = \"constant\"\nangle = -0.1\n";
    let run_text = format!("{head}{motors}");
    std::fs::write(&run, &run_text).unwrap();
    let a = dir.join("a");
    let o = flexkin(&[
        "simulate",
        "--quiet",
        "--robot",
        robot.to_str().unwrap(),
        "--config",
        run.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The same robot written by hand in the simulator's own schema (values copied from
    // examples/robot/two_platen.toml).
    let by_hand = dir.join("by_hand.toml");
    let robot_block = "\n[geometry]\nbase_radius = 0.120\nupper_arm_length = 0.180\nplatform_radius = 0.045\nupper_arm_mass = 0.0365\nupper_arm_inertia = [1.0e-6, 8.7001e-5, 8.6422e-5]\nplatform_mass = 0.2\nplatform_inertia = [4.6225e-5, 4.6225e-5, 9.1472e-5]\n\n[link]\nlength = 0.450\nwidth = 0.020\nthickness = 0.004\nyoungs_modulus = 71.0e9\ndensity = 2740.0\nplatens = 2\n";
    std::fs::write(
        &by_hand,
        format!("{head}sample_rate = 1000.0\n{motors}{robot_block}"),
    )
    .unwrap();
    let b = dir.join("b");
    let o = flexkin(&[
        "simulate",
        "--quiet",
        "--config",
        by_hand.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (ca, cb) = (
        read(&a.join("simulation.csv")),
        read(&b.join("simulation.csv")),
    );
    assert_eq!(ca.lines().count(), 1 + 11);
    assert!(
        ca == cb,
        "the robot file's run differs from the hand-written config's"
    );
    let meta: serde_json::Value = serde_json::from_str(&read(&a.join("simulation.json"))).unwrap();
    assert_eq!(meta["config"]["link"]["platens"], 2);
    assert_eq!(meta["config"]["geometry"]["base_radius"], 0.12);
    assert_eq!(meta["robot"]["file"], robot.to_str().unwrap());
    assert_eq!(meta["robot"]["name"], "a larger Delta with 2-platen links");

    // A run config may not set what the robot file sets: one error at its key and position.
    std::fs::write(&run, format!("{run_text}\n[link]\nthickness = 0.002\n")).unwrap();
    let line = run_text.lines().count() + 2;
    let o = flexkin(&[
        "simulate",
        "--quiet",
        "--robot",
        robot.to_str().unwrap(),
        "--config",
        run.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "run.toml:{line}:2: link: inconsistent robot: set by the robot file"
        )),
        "{err}"
    );
    // A bad robot file stops the run the same way `robot check` does.
    let bad = dir.join("bad_robot.toml");
    std::fs::write(&bad, read(&robot).replace("platens = 2", "platens = 3")).unwrap();
    let o = flexkin(&[
        "simulate",
        "--quiet",
        "--robot",
        bad.to_str().unwrap(),
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("link.platens: invalid value: must be 1 or 2 (got 3)")
    );
}
