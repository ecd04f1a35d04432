//! Hub-driven link: config keys, derivative consistency (acceptance 5), determinism, output.

use flexkin_sim::{Config, simulate};

fn hub_toml(extra: &str) -> String {
    format!(
        "scenario = \"hub\"\nhub_radius = 0.15\nduration = 0.3\namplitude = 0.3\nfrequency_hz = 3.0\n\
         gravity = true\nsegments = 8\ndamping_ratio = 0.05\nsample_rate = 5000.0\n{extra}"
    )
}

#[test]
fn hub_config_keys_parse_and_record_has_the_issue_columns() {
    let c = Config::from_toml_str(&hub_toml("dt = 2e-4\n")).unwrap();
    let r = simulate(&c).unwrap();
    for name in [
        "t",
        "tip_deflection",
        "tip_deflection_rate",
        "tip_deflection_acc",
        "tip_slope",
        "tip_slope_rate",
        "tip_slope_acc",
    ] {
        assert!(r.get(name).is_some(), "missing column {name}");
    }
    let t = r.get("t").unwrap();
    assert_eq!(t.len(), 1501);
    assert!((t[1] - 2e-4).abs() < 1e-15);
    // the hub angle follows the prescription exactly
    let h = r.get("hub_angle").unwrap();
    for (ti, hi) in t.iter().zip(h) {
        assert!((hi - 0.3 * (std::f64::consts::TAU * 3.0 * ti).sin()).abs() < 1e-12);
    }
}

/// Recorded rates and accelerations are the derivatives of the recorded series at the sample
/// time: sampled at every step (Δ = dt = 2e-4 s), the rapier rate and acceleration are the
/// fourth-order central differences of the recorded positions over two steps each side
/// (`runner::RateStamp::FromPositions`: rapier's own velocities lag its positions,
/// `recorded_rates.rs`), to round-off. Before the rates were centred, the rate matched
/// the central difference only to 1.4 % and the acceleration was centred half a step early.
#[test]
fn recorded_rates_and_accelerations_match_finite_differences() {
    let c = Config::from_toml_str(&hub_toml("dt = 2e-4\n")).unwrap();
    let r = simulate(&c).unwrap();
    let dt = 2e-4;
    let mut checked = 0;
    for col in r.columns.iter().filter(|c| c.name.ends_with("_rate")) {
        let base = col.name.trim_end_matches("_rate");
        let x = r.get(base).unwrap();
        let v = &col.data;
        let a = r.get(&format!("{base}_acc")).unwrap();
        let vmax = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let amax = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // w_chord_n and w_chord_0 are zero by construction (round-off only)
        if vmax < 1e-9 {
            continue;
        }
        let (mut ev, mut ea) = (0.0f64, 0.0f64);
        for k in 2..x.len() - 2 {
            let d1 = (-x[k + 2] + 8.0 * x[k + 1] - 8.0 * x[k - 1] + x[k - 2]) / (12.0 * dt);
            let d2 = (-x[k + 2] + 16.0 * x[k + 1] - 30.0 * x[k] + 16.0 * x[k - 1] - x[k - 2])
                / (12.0 * dt * dt);
            ev = ev.max((d1 - v[k]).abs());
            ea = ea.max((d2 - a[k]).abs());
        }
        eprintln!(
            "{base}: rate err {:.2e} of max, acc err {:.2e} of max",
            ev / vmax,
            ea / amax
        );
        assert!(ev < 1e-9 * vmax, "{base}: rate mismatch {ev} (max {vmax})");
        assert!(
            ea < 1e-6 * amax,
            "{base}: acceleration mismatch {ea} (max {amax})"
        );
        checked += 1;
    }
    assert!(checked >= 12, "only {checked} series checked");
}

#[test]
fn same_config_gives_bit_identical_output_and_files_are_atomic() {
    let c = Config::from_toml_str(
        &hub_toml("dt = 5e-4\n")
            .replace("duration = 0.3", "duration = 0.1")
            .replace("sample_rate = 5000.0", "sample_rate = 1000.0"),
    )
    .unwrap();
    let r1 = simulate(&c).unwrap();
    let r2 = simulate(&c).unwrap();
    let dir = std::env::temp_dir().join(format!("flexkin-sim-test-{}", std::process::id()));
    let (csv1, json1) = flexkin_sim::output::write_record(&r1, &dir, "a").unwrap();
    let (csv2, _) = flexkin_sim::output::write_record(&r2, &dir, "b").unwrap();
    assert_eq!(std::fs::read(&csv1).unwrap(), std::fs::read(&csv2).unwrap());
    assert_eq!(
        flexkin_sim::metadata_without_timing(&r1),
        flexkin_sim::metadata_without_timing(&r2)
    );
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
    // round trip: the CSV holds the exact f64 values
    let (names, cols) = flexkin_sim::output::read_csv(&csv1).unwrap();
    assert_eq!(names, r1.names());
    for (c, d) in r1.columns.iter().zip(&cols) {
        assert_eq!(&c.data, d);
    }
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json1).unwrap()).unwrap();
    assert_eq!(meta["config"]["hub_radius"], 0.15);
    assert!(meta["columns"].as_array().unwrap().len() == names.len());
    // the metadata's config parses back to the same config
    let back: Config = serde_json::from_value(meta["config"].clone()).unwrap();
    assert_eq!(back, c);
    std::fs::remove_dir_all(&dir).ok();
}
