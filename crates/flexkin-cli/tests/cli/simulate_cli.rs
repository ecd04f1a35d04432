//! `flexkin simulate` end to end on a short hub run, and its error path.
use std::process::Command;

#[test]
fn simulate_writes_csv_and_json_and_rejects_bad_configs() {
    let dir = std::env::temp_dir().join(format!("flexkin-cli-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("hub.toml");
    std::fs::write(
        &cfg,
        "scenario = \"hub\"\nduration = 0.05\nsegments = 4\ndt = 5e-4\nsubsteps = 4\n",
    )
    .unwrap();
    let out = dir.join("out");
    let st = Command::new(env!("CARGO_BIN_EXE_flexkin"))
        .args(["simulate", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    let csv = std::fs::read_to_string(out.join("simulation.csv")).unwrap();
    assert!(csv.starts_with("t,tip_deflection,tip_deflection_rate,tip_deflection_acc,"));
    assert_eq!(csv.lines().count(), 1 + 51);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("simulation.json")).unwrap())
            .unwrap();
    assert_eq!(meta["config"]["scenario"], "hub");

    std::fs::write(&cfg, "scenario = \"hub\"\nsegments = 0\n").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_flexkin"))
        .args(["simulate", "--quiet", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("`segments`"));
    std::fs::remove_dir_all(&dir).ok();
}

/// Found by a bad-input probe: `simulate --config DIR/simulation.json --out DIR` replaced its
/// own config by the run's metadata. Refused before the run.
#[test]
fn simulate_refuses_to_write_over_its_config_or_robot_file() {
    let dir = crate::support::scratch_dir("simulate", "same_config");
    let cfg = dir.join("simulation.json");
    let text = r#"{"scenario": "hub", "duration": 0.05, "segments": 4, "dt": 5e-4, "substeps": 4}"#;
    std::fs::write(&cfg, text).unwrap();
    let o = crate::support::flexkin(&[
        "simulate",
        "--config",
        cfg.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("--config"), "{err}");
    assert_eq!(std::fs::read_to_string(&cfg).unwrap(), text);
}
