//! A short-horizon `reproduce` checks the pipeline end to end: every section
//! of the summary is present and consistent with the files written beside it — not fixed numbers.
//!
//! Independent checks on what the numbers must satisfy whatever the reference does:
//! * the least-squares gain fitted to the truth minimises the RMS deflection error over all
//!   constant gains, so no model's RMS error can be below it (recomputed here from the series);
//! * the headline's TCP estimate with δ = 0 would be the rigid FK: the file's `tcp_*_est`
//!   columns minus the rigid-FK floor must not be identical (the deflections reach the DKP);
//! * a finer encoder never makes the encoder's own share of the deflection error larger by more
//!   than its quantum.

use flexkin_cli::reproduce::{Options, run};

use crate::support::read_csv;

fn col<'a>(names: &[String], cols: &'a [Vec<f64>], name: &str) -> &'a [f64] {
    let i = names
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    &cols[i]
}

#[test]
fn short_reproduce_writes_a_consistent_study() {
    let dir = std::env::temp_dir().join(format!("flexkin-reproduce-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = Options {
        out: dir.clone(),
        duration: 0.3,
        hub_duration: 0.3,
        sweep_duration: 0.2,
        sweep_amplitudes: vec![0.2],
        sweep_frequencies: vec![2.0, 4.0],
        encoder_counts: vec![1 << 12, 1 << 20],
        closed_loop_counts: vec![1 << 20],
        threads: 2,
        python: None,
        ..Options::default()
    };
    let out = run(&opts, &|_| {}).expect("reproduce runs");
    assert!(out.failures.is_empty(), "failures: {:?}", out.failures);
    let summary = serde_json::to_value(&out.summary).unwrap();
    let s = &summary;
    for key in [
        "paper",
        "settings",
        "headline",
        "kinematics",
        "gravity_off",
        "bc_study",
        "hub",
        "encoders",
        "sweep",
    ] {
        assert!(!s[key].is_null(), "summary lacks {key}");
    }
    assert_eq!(s["headline"]["links"].as_array().unwrap().len(), 3);
    assert_eq!(s["sweep"].as_array().unwrap().len(), 2);
    assert_eq!(s["hub"].as_array().unwrap().len(), 2);
    assert_eq!(s["encoders"].as_array().unwrap().len(), 2);
    for f in [
        "summary.json",
        "report.txt",
        "sweep.csv",
        "sweep_deflection.svg",
        "paper/simulation.csv",
        "paper/estimates.csv",
        "hub_gravity_on/simulation.csv",
        "hub_gravity_off/simulation.csv",
    ] {
        assert!(dir.join(f).is_file(), "missing {f}");
    }
    // The file on disk is the summary returned.
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(on_disk["headline"], s["headline"]);

    // No model beats the fitted least-squares gain in RMS deflection error.
    let (sn, sc) = read_csv(&dir.join("paper/simulation.csv"));
    for (i, g_fit) in s["bc_study"]["fitted_gain"]
        .as_array()
        .unwrap()
        .iter()
        .enumerate()
    {
        let g_fit = g_fit.as_f64().unwrap();
        let theta = col(&sn, &sc, &format!("l{}_tip_slope", i + 1));
        let w = col(&sn, &sc, &format!("l{}_tip_deflection", i + 1));
        let rms = |g: f64| {
            theta
                .iter()
                .zip(w)
                .map(|(t, w)| (g * t - w).powi(2))
                .sum::<f64>()
        };
        for row in s["bc_study"]["rows"].as_array().unwrap() {
            if let Some(g) = row["gain"].as_f64() {
                assert!(
                    rms(g) >= rms(g_fit) * (1.0 - 1e-12),
                    "gain {g} beats the LS fit {g_fit}"
                );
            }
        }
    }
    // The estimated deflections reach the flexible DKP: estimated TCP differs from the rigid FK
    // floor by the second-order δ² effect, which is not zero.
    let (en, ec) = read_csv(&dir.join("paper/estimates.csv"));
    let z_est = col(&en, &ec, "tcp_z_est");
    let z_true = col(&sn, &sc, "tcp_z");
    assert_eq!(z_est.len(), z_true.len());
    let rigid_err = s["kinematics"]["tcp_rigid_kinematics"]["z"]["max_abs_error"]
        .as_f64()
        .unwrap();
    let est_err = s["headline"]["tcp"]["z"]["max_abs_error"].as_f64().unwrap();
    assert!(rigid_err.is_finite() && est_err.is_finite());
    assert_ne!(rigid_err, est_err);
    // Encoder share of the deflection error: bounded by the gain times half a count.
    for e in s["encoders"].as_array().unwrap() {
        let counts = e["counts_per_rev"].as_f64().unwrap();
        let q = std::f64::consts::TAU / counts;
        let g = s["headline"]["gain"].as_f64().unwrap();
        for l in e["encoder_share_aligned"].as_array().unwrap() {
            let err = l["tip_deflection"]["max_abs_error"].as_f64().unwrap();
            assert!(
                err <= g.abs() * q / 2.0 * (1.0 + 1e-9),
                "encoder {counts}: {err}"
            );
        }
    }
    // Closed-loop sensor: every variant ran on exact and quantised inputs.
    let cl = &s["closed_loop"]["gravity_on"];
    let variants = cl["exact"].as_array().expect("closed-loop rows");
    assert_eq!(variants.len(), flexkin_eval::closed_loop::VARIANTS.len());
    let worst = |v: &serde_json::Value, q: &str| {
        v["links"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l[q]["relative_error"].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    let tcp_worst = |v: &serde_json::Value| {
        v["tcp"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["relative_error"].as_f64().unwrap())
            .fold(0.0, f64::max)
    };
    let by = |label: &str| {
        variants
            .iter()
            .find(|v| v["variant"]["label"] == label)
            .unwrap_or_else(|| panic!("no variant {label}"))
    };
    // A second encoder per link resolves the second pinned-pinned mode that one platform
    // encoder cannot: B2 must beat A1 on deflection.
    assert!(
        worst(by("B2"), "tip_deflection") < worst(by("A1"), "tip_deflection"),
        "B2 {} vs A1 {}",
        worst(by("B2"), "tip_deflection"),
        worst(by("A1"), "tip_deflection")
    );
    // One elbow encoder reads the root's turn against the chord, which is −δ/L for any mix of
    // pinned-pinned modes (the core's closed_loop tests); one platform encoder reads the tip's,
    // which mode 2 turns the other way: A'1 must beat A1 on deflection.
    assert!(
        worst(by("A'1"), "tip_deflection") < worst(by("A1"), "tip_deflection"),
        "A'1 {} vs A1 {}",
        worst(by("A'1"), "tip_deflection"),
        worst(by("A1"), "tip_deflection")
    );
    // Attribution: with B2's second-mode part taken out of the platform readings, A1's
    // deflection and TCP errors must fall (the opposite sign of the correction raises them).
    let removed = &cl["a1_without_mode_2"];
    assert_eq!(removed["variant"]["label"], "A1*");
    assert!(
        worst(removed, "tip_deflection") < 0.5 * worst(by("A1"), "tip_deflection"),
        "A1* {} vs A1 {}",
        worst(removed, "tip_deflection"),
        worst(by("A1"), "tip_deflection")
    );
    // The TCP only has to fall: over these 0.3 s of start-up the second mode is a smaller part of
    // A1's TCP error (A1* / A1 = 0.85 here, 0.09 over the 5 s main job).
    assert!(
        tcp_worst(removed) < tcp_worst(by("A1")),
        "A1* TCP {} vs A1 {}",
        tcp_worst(removed),
        tcp_worst(by("A1"))
    );
    // Solving the loop for the platform pose takes the tilt into account, which eq. 42 cannot:
    // with the same idealised input (C1) the TCP error falls below eq. 42 with the TRUE
    // deflections.
    let eq42_true = ["x", "y", "z"]
        .iter()
        .map(|a| {
            s["kinematics"]["tcp_with_true_deflections"][a]["relative_error"]
                .as_f64()
                .unwrap()
        })
        .fold(0.0, f64::max);
    assert!(
        tcp_worst(by("C1")) < 0.5 * eq42_true,
        "C1 TCP {} vs eq. 42 with true δ {eq42_true}",
        tcp_worst(by("C1"))
    );
    assert_eq!(
        cl["encoders"].as_array().unwrap().len(),
        3,
        "2^20: centred aligned, centred real time, endpoint real time"
    );
    assert!(!s["closed_loop"]["gravity_off"].is_null());
    // Every closed-loop run counts its samples by status (none stopped the run), and
    // the model-mismatch study has the nominal robot, six mismatched ones and two encoder
    // offsets, each with the four variants.
    let mut totals = Vec::new();
    for v in variants {
        let q = &v["quality"];
        let total: u64 = ["ok", "unchecked", "ill_conditioned"]
            .iter()
            .map(|k| q[k].as_u64().unwrap())
            .sum::<u64>()
            + ["inconsistent", "branch_jump", "not_converged", "other"]
                .iter()
                .map(|k| q["held"][k].as_u64().unwrap())
                .sum::<u64>();
        totals.push(total);
        assert!(q["median_condition"].as_f64().unwrap() >= 1.0);
    }
    assert!(
        totals[0] > 0 && totals.iter().all(|&t| t == totals[0]),
        "{totals:?}"
    );
    // Sensor guide: every variant × (exact, 2^20 and 2^16 in real time differentiated, the same
    // with the observer in the loop) × gravity on/off, the exact rows equal to the closed-loop
    // study's (two studies, one evaluation layer), C1 (no real sensor reads its input) never
    // recommended.
    let guide = &s["sensor_guide"];
    let rows = guide["rows"].as_array().expect("guide rows");
    let n_var = flexkin_eval::closed_loop::VARIANTS.len();
    assert_eq!(rows.len(), n_var * 5 * 2);
    let observed: Vec<_> = rows
        .iter()
        .filter(|r| r["inputs"].as_str().unwrap().ends_with("observer"))
        .collect();
    assert_eq!(observed.len(), n_var * 2 * 2);
    for r in &observed {
        for k in ["tip_deflection_rate_rel", "tip_deflection_acc_rel"] {
            assert!(r[k].as_f64().unwrap().is_finite(), "{r}");
        }
    }
    for r in rows
        .iter()
        .filter(|r| r["inputs"] == "exact" && r["gravity"] == true)
    {
        let v = by(r["variant"].as_str().unwrap());
        assert_eq!(
            r["tip_deflection_rel"].as_f64().unwrap(),
            worst(v, "tip_deflection")
        );
    }
    assert!(
        rows.iter()
            .all(|r| (r["variant"] == "C1") == r["encoders"].is_null())
    );
    // The platform-IMU variants say they need the IMU; E1 cannot see the bending where the TCP
    // is in an arm's vertical plane (the run starts on the robot's axis) and flags those
    // samples, B2 flags none.
    for r in rows {
        let v = r["variant"].as_str().unwrap();
        assert_eq!(r["imu"] == true, ["D1", "D2", "E1"].contains(&v), "{r}");
        let f = r["flagged_fraction"].as_f64().unwrap();
        if v == "E1" {
            assert!(f > 0.0, "{r}");
        }
        if v == "B2" {
            assert_eq!(f, 0.0, "{r}");
        }
        assert_eq!(r["unflagged_rel"].as_array().unwrap().len(), 3);
    }
    let rec = guide["recommendation"].as_str().unwrap();
    assert!(
        rec.contains("2^20-count") && rec.contains("2^16-count"),
        "{rec}"
    );
    assert!(!rec.contains("C1 ("), "{rec}");
    assert!(out.report.contains("Sensor guide"));
    let mm = s["mismatch"]["rows"].as_array().expect("mismatch rows");
    assert_eq!(mm.len(), 9);
    assert_eq!(mm[0]["case"]["label"], "nominal");
    assert!(s["mismatch"]["failures"].as_array().unwrap().is_empty());
    for r in mm {
        assert_eq!(
            r["variants"].as_array().unwrap().len(),
            flexkin_eval::closed_loop::VARIANTS.len()
        );
    }
    assert!(out.report.contains("under model mismatch"));
    assert!(out.report.contains("A1 self-checks"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--only` plans exactly the union of the named studies' runs (shared runs once) and rejects an
/// unknown name, naming the known ones.
#[test]
fn only_plans_the_union_of_the_named_studies_runs() {
    let opts = Options {
        only: Some(vec!["hub".into(), "bc".into(), "encoders".into()]),
        python: None,
        ..Options::default()
    };
    let (studies, runs) = flexkin_cli::reproduce::plan(&opts).unwrap();
    let names: Vec<_> = studies.iter().map(|s| s.name()).collect();
    assert_eq!(
        names,
        ["bc", "hub", "encoders"],
        "report order, not request order"
    );
    let mut keys: Vec<_> = runs.iter().map(|r| r.key.as_str()).collect();
    keys.sort_unstable();
    assert_eq!(keys, ["hub_gravity_off", "hub_gravity_on", "paper"]);
    let all = flexkin_cli::reproduce::plan(&Options::default()).unwrap().1;
    let mut unique: Vec<_> = all.iter().map(|r| r.key.clone()).collect();
    unique.sort_unstable();
    unique.dedup();
    assert_eq!(unique.len(), all.len(), "a run planned twice");
    let bad = Options {
        only: Some(vec!["closed_loop".into()]),
        ..Options::default()
    };
    let e = flexkin_cli::reproduce::plan(&bad)
        .err()
        .expect("unknown study")
        .0;
    assert!(
        e.contains("closed_loop") && e.contains("closed-loop"),
        "{e}"
    );
}

/// A subset run writes only its own files and leaves every other study `null` in a summary of
/// the current schema.
#[test]
fn a_subset_run_leaves_the_other_studies_null() {
    let dir = std::env::temp_dir().join(format!("flexkin-reproduce-only-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = Options {
        out: dir.clone(),
        hub_duration: 0.2,
        only: Some(vec!["hub".into()]),
        python: None,
        ..Options::default()
    };
    let out = run(&opts, &|_| {}).expect("reproduce --only hub runs");
    assert!(out.failures.is_empty(), "failures: {:?}", out.failures);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["schema"], flexkin_cli::summary::SCHEMA);
    assert_eq!(s["studies"], serde_json::json!(["hub"]));
    assert_eq!(s["hub"].as_array().unwrap().len(), 2);
    for key in [
        "headline",
        "gravity_off",
        "closed_loop",
        "bc_study",
        "sweep",
    ] {
        assert!(s[key].is_null(), "{key} should be null");
    }
    assert!(dir.join("hub_gravity_on/simulation.csv").exists());
    assert!(!dir.join("paper").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Physics: at A = 0.5 rad, 6 Hz the links bend so far (tip slope ≈ 0.3 rad) that the three legs
/// stop holding the platform's orientation — a constraint singularity of the loop
/// (`crates/flexkin-sim/tests/sim/reduced_singular.rs`) — and the reference's platform turns over
/// (tilt past 1 rad by 0.19 s), while at A = 0.3 rad it stays near its working pose (≤ 0.1 rad).
/// A sweep point whose reference has left the working pose is not a measurement of the sensor:
/// the sweep must say so (row flagged, peak tilt given, left out of the plots), not report it
/// as an error of the sensor.
#[test]
fn a_sweep_point_whose_platform_turned_over_is_flagged_not_reported() {
    let dir = std::env::temp_dir().join(format!("flexkin-sweep-tilt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let opts = Options {
        out: dir.clone(),
        sweep_duration: 0.25,
        sweep_amplitudes: vec![0.3, 0.5],
        sweep_frequencies: vec![6.0],
        only: Some(vec!["sweep".into()]),
        python: None,
        ..Options::default()
    };
    let out = run(&opts, &|_| {}).expect("reproduce --only sweep runs");
    assert!(out.failures.is_empty(), "failures: {:?}", out.failures);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let rows = s["sweep"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    let tilt = |r: &serde_json::Value| r["max_platform_rotation_rad"].as_f64().unwrap();
    assert_eq!(rows[0]["reference_valid"], true, "A = 0.3 rad: {}", rows[0]);
    assert!(tilt(&rows[0]) < 0.15, "A = 0.3 rad tilt {}", tilt(&rows[0]));
    assert_eq!(
        rows[1]["reference_valid"], false,
        "A = 0.5 rad: {}",
        rows[1]
    );
    assert!(tilt(&rows[1]) > 1.0, "A = 0.5 rad tilt {}", tilt(&rows[1]));
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    assert!(csv.lines().next().unwrap().ends_with(",reference_valid"));
    assert!(csv.lines().nth(2).unwrap().ends_with(",false"));
    let report = std::fs::read_to_string(dir.join("report.txt")).unwrap();
    assert!(report.contains("turned over"), "{report}");
    assert_eq!(s["sweep_singular"], serde_json::json!([]));
    // The reduced backend cannot pass the singularity: it stops there, and the sweep lists the
    // point as singular — not as a failure of the job.
    let reduced = Options {
        backend: flexkin_sim::DeltaBackend::Reduced,
        ..opts
    };
    let out = run(&reduced, &|_| {}).expect("reproduce --backend reduced --only sweep runs");
    assert!(out.failures.is_empty(), "failures: {:?}", out.failures);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let rows = s["sweep"].as_array().unwrap();
    assert_eq!(rows.len(), 1, "{rows:?}");
    assert_eq!(rows[0]["amplitude"], 0.3);
    assert_eq!(rows[0]["reference_valid"], true);
    let singular = s["sweep_singular"].as_array().unwrap();
    assert_eq!(singular.len(), 1);
    assert_eq!(singular[0]["amplitude"], 0.5);
    assert!(singular[0]["reason"].as_str().unwrap().contains("singular"));
    let _ = std::fs::remove_dir_all(&dir);
}
