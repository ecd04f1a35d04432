//! Regressions found by a bad-input probe at the command line: element counts that panicked (exit 101),
//! aborted (exit 134) or gave a wrong frequency; `reproduce` durations too short for its
//! metrics; `--stem` escaping `--out`; an i/o error without its path. Every bad input must exit
//! with status 1 and a message, before any work.
use std::path::{Path, PathBuf};

use std::process::Output;

use crate::support::{flexkin, scratch_dir};

fn scratch(name: &str) -> PathBuf {
    scratch_dir("hardening", name)
}

fn fails_with(o: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "stderr: {err}");
    assert!(err.contains(needle), "{needle:?} not in: {err}");
}

/// Defects 1, 3, 4: `--elements 200000` printed 16.04 Hz (15.418 is right), `usize::MAX`
/// panicked and `1e9` aborted on allocation.
#[test]
fn modal_refuses_element_counts_beyond_the_cap() {
    for n in ["200000", "1000000000", "18446744073709551615"] {
        let o = flexkin(&["modal", "--elements", n, "--modes", "2"]);
        fails_with(&o, "exceeds the maximum 50000");
        assert!(
            o.stdout.is_empty(),
            "printed: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
}

/// Defect 8: `--sweep-duration 1e-9` exited 0 with null per-link errors, `--duration 1e-6`
/// failed deep inside a metric. Both are refused before anything runs.
#[test]
fn reproduce_refuses_durations_too_short_for_its_metrics() {
    let dir = scratch("reproduce");
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    for (flag, v) in [
        ("--sweep-duration", "1e-9"),
        ("--duration", "1e-6"),
        ("--hub-duration", "0.01"),
    ] {
        let o = flexkin(&[
            "reproduce",
            "--quiet",
            "--no-figures",
            "--out",
            out_s,
            flag,
            v,
        ]);
        fails_with(&o, &format!("{flag} must be a number of seconds >= 0.2"));
    }
    assert!(!out.exists(), "wrote {}", out.display());
    std::fs::remove_dir_all(&dir).ok();
}

fn hub_config(dir: &Path) -> PathBuf {
    let cfg = dir.join("hub.toml");
    std::fs::write(
        &cfg,
        "scenario = \"hub\"\nduration = 0.01\nsegments = 2\ndt = 5e-4\nsubsteps = 2\n",
    )
    .unwrap();
    cfg
}

/// Defect 12: `--stem ../escape` wrote outside `--out`, `--stem ''` wrote `.csv` and `.json`.
#[test]
fn simulate_refuses_a_stem_that_is_no_plain_file_name() {
    let dir = scratch("stem");
    let cfg = hub_config(&dir);
    let out = dir.join("D");
    for stem in ["../escape", "", "a/b", ".."] {
        let o = flexkin(&[
            "simulate",
            "--quiet",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--stem",
            stem,
        ]);
        fails_with(&o, "invalid config field `stem`");
    }
    assert!(!dir.join("escape.csv").exists());
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// Defect 10: a missing config file gave "i/o error: No such file or directory" without the path.
#[test]
fn simulate_names_the_config_file_it_cannot_read() {
    let dir = scratch("nofile");
    let missing = dir.join("nonexistent").join("x.toml");
    let o = flexkin(&[
        "simulate",
        "--quiet",
        "--config",
        missing.to_str().unwrap(),
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    fails_with(&o, missing.to_str().unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

/// Defect 6: the metadata written by `simulate` holds the CSV's length and CRC-32, and
/// `check_pair` refuses the CSV of one run beside the metadata of another.
#[test]
fn simulate_writes_a_verifiable_pair() {
    let dir = scratch("pair");
    let cfg = hub_config(&dir);
    let run = |out: &Path, duration: &str| {
        let o = flexkin(&[
            "simulate",
            "--quiet",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--duration",
            duration,
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&dir.join("a"), "0.01");
    run(&dir.join("b"), "0.02");
    let (csv_a, json_a) = (dir.join("a/simulation.csv"), dir.join("a/simulation.json"));
    flexkin_sim::output::check_pair(&csv_a, &json_a).unwrap();
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json_a).unwrap()).unwrap();
    assert_eq!(
        meta["csv_bytes"].as_u64(),
        Some(std::fs::metadata(&csv_a).unwrap().len())
    );
    // The new CSV beside the earlier run's metadata (a run killed between its two renames).
    std::fs::copy(dir.join("b/simulation.csv"), &csv_a).unwrap();
    let e = flexkin_sim::output::check_pair(&csv_a, &json_a).unwrap_err();
    assert!(e.to_string().contains("does not belong to"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Found by a bad-input probe: `modal --bc clamped-clamped -n 4 --sensor-dof 5` (the mid-span
/// slope, a node of the symmetric first mode) printed gains of −3e14 m/rad with exit 0 (the
/// shape there is a round-off 1e-17, not an exact zero), and `--bc free-free` printed a
/// "gain" from one of the two rigid-body modes (both 0 Hz, so any mix of them; the tip ratio
/// moved from 0.23 L to −0.58 L with the mesh). Both now say why there is no gain; a
/// well-placed sensor still gets the mode-shape ratios.
#[test]
fn modal_prints_no_gain_for_a_sensor_at_a_node_or_a_mode_without_a_unique_shape() {
    let text = |o: &Output| {
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    for bc in ["clamped-clamped", "pinned-pinned"] {
        let s = text(&flexkin(&[
            "modal",
            "--bc",
            bc,
            "-n",
            "4",
            "--sensor-dof",
            "5",
        ]));
        let gain = s.split("Virtual-sensor gain").nth(1).unwrap();
        assert!(
            gain.contains("no gain") && gain.contains("node of mode 1"),
            "{bc}: {gain}"
        );
        assert!(
            !gain.contains("e14") && !gain.contains("00000000."),
            "{bc}: {gain}"
        );
    }
    for k in ["1", "3"] {
        let s = text(&flexkin(&[
            "modal",
            "--bc",
            "free-free",
            "-n",
            "4",
            "--modes",
            k,
        ]));
        let gain = s.split("Virtual-sensor gain").nth(1).unwrap();
        assert!(
            gain.contains("no gain") && gain.contains("mode 2"),
            "--modes {k}: {gain}"
        );
        // Only the requested modes are printed.
        let table = s.split("Natural frequencies").nth(1).unwrap();
        let rows = table.split("Mode shapes").next().unwrap().lines().count();
        assert_eq!(
            rows,
            3 + k.parse::<usize>().unwrap(),
            "--modes {k}: {table}"
        );
    }
    // The paper's link: the tip-slope gains, tip deflection / tip slope 0.7265 L
    // (docs/design.md §2; 3 elements give 0.72648 L).
    let s = text(&flexkin(&["modal"]));
    assert!(s.contains("= 0.7265 L"), "{s}");
    assert!(!s.contains("no gain"), "{s}");
}
