//! `flexkin estimate` end to end against independent truth: a log written from a simulation of
//! the paper's robot (`examples/robot/paper.toml`, arrangement B, two modes, 2^20-count encoders
//! at 1 kHz), its joint angles quantised here to counts, goes through the command, and the
//! estimated tip deflections are compared with the simulator's own `l{i}_tip_deflection`
//! columns (and with the closed-loop study's evaluation of the same record). The same log
//! re-ordered with extra columns, or in radians, gives the identical CSV; every bad-log class
//! gives its one error naming line and column.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

use flexkin_robot::Robot;
use flexkin_sim::{Config, Record};

use crate::support::{flexkin, read_csv, repo, scratch_dir};

fn temp_dir(name: &str) -> PathBuf {
    scratch_dir("estimate", name)
}

fn paper_toml() -> PathBuf {
    repo().join("examples/robot/paper.toml")
}

/// The paper robot's run (the paper's excitation), 0.5 s, simulated once per test binary.
fn run() -> &'static (Config, Record) {
    static RUN: OnceLock<(Config, Record)> = OnceLock::new();
    RUN.get_or_init(|| {
        let robot = Robot::from_path(&paper_toml()).unwrap();
        let mut cfg = robot.paper_run().unwrap();
        if let Config::Delta(c) = &mut cfg {
            c.duration = 0.5;
        }
        let rec = flexkin_sim::simulate(&cfg).unwrap();
        (cfg, rec)
    })
}

/// The simulator's column each paper.toml channel reads (all zero offset, direction 1).
fn sim_column(channel: &str) -> String {
    let (kind, link) = channel.split_at(channel.len() - 1);
    let q = match kind {
        "q_a" => "motor_angle",
        "phi" => "platform_joint_y",
        "q_na" => "elbow_q_na",
        _ => panic!("{channel}"),
    };
    format!("l{link}_{q}")
}

const CHANNELS: [&str; 9] = [
    "q_a1", "q_a2", "q_a3", "phi1", "phi2", "phi3", "q_na1", "q_na2", "q_na3",
];

/// Counts of a 2^20 encoder at `angle`: round to nearest (independent of the crate's code).
fn counts(angle: f64) -> i64 {
    (angle / (std::f64::consts::TAU / (1u64 << 20) as f64)).round() as i64
}

/// The log text: header `columns` (channel names, `t`, or `extra:<name>`), rows `rows`, of the
/// paper robot's run.
fn log_text(columns: &[&str], rows: std::ops::Range<usize>, radians: bool) -> String {
    let rec = &run().1;
    let col = |name: &str| rec.get(name).unwrap();
    log_of(&col, columns, rows, radians)
}

/// The log text of any run whose simulator column `name` is `col(name)`.
fn log_of<'a>(
    col: &dyn Fn(&str) -> &'a [f64],
    columns: &[&str],
    rows: std::ops::Range<usize>,
    radians: bool,
) -> String {
    let t = col("t");
    let data: Vec<Option<&[f64]>> = columns
        .iter()
        .map(|c| (CHANNELS.contains(c)).then(|| col(&sim_column(c))))
        .collect();
    let mut s = String::new();
    let names: Vec<&str> = columns
        .iter()
        .map(|c| c.strip_prefix("extra:").unwrap_or(c))
        .collect();
    s.push_str(&names.join(","));
    s.push('\n');
    let q = std::f64::consts::TAU / (1u64 << 20) as f64;
    for k in rows {
        for (i, c) in columns.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            match (c, data[i]) {
                (&"t", _) => write!(s, "{:?}", t[k]).unwrap(),
                (_, Some(x)) if radians => write!(s, "{:?}", counts(x[k]) as f64 * q).unwrap(),
                (_, Some(x)) => write!(s, "{}", counts(x[k])).unwrap(),
                _ => write!(s, "junk{k}").unwrap(),
            }
        }
        s.push('\n');
    }
    s
}

fn standard_columns() -> Vec<&'static str> {
    let mut c = vec!["t"];
    c.extend(CHANNELS);
    c
}

fn estimate(dir: &Path, log: &str, extra: &[&str]) -> Output {
    estimate_with(&paper_toml(), dir, log, extra)
}

fn estimate_with(robot: &Path, dir: &Path, log: &str, extra: &[&str]) -> Output {
    let path = dir.join("log.csv");
    std::fs::write(&path, log).unwrap();
    estimate_files(robot, &path, dir, extra)
}

/// `flexkin estimate --robot <robot> --log <log> --out <out> --quiet <extra…>`.
fn estimate_files(robot: &Path, log: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "estimate",
        "--robot",
        robot.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    flexkin(&args)
}

#[test]
fn estimate_of_a_simulated_log_matches_the_simulated_truth() {
    let (cfg, rec) = run();
    let n = rec.len();
    let dir = temp_dir("truth");
    let o = estimate(&dir, &log_text(&standard_columns(), 0..n, false), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains(&format!("estimates from {n} log samples")),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // The pair is the simulator's layout: the metadata's length and CRC match the CSV.
    flexkin_sim::output::check_pair(&dir.join("estimates.csv"), &dir.join("estimates.json"))
        .unwrap();
    let (names, cols) = read_csv(&dir.join("estimates.csv"));
    let col = |name: &str| &cols[names.iter().position(|c| c == name).unwrap()];
    let t = col("t");
    // Centred 7-sample Savitzky–Golay: 6 warm-up samples, 3 samples of lag.
    assert_eq!(t.len(), n - 6);
    let rt = rec.get("t").unwrap();
    assert_eq!(t[0], rt[3]);
    assert_eq!(*t.last().unwrap(), rt[n - 4]);
    assert!(
        col("status").iter().all(|&s| s == 0.0 || s == 1.0),
        "no held or ill-conditioned sample"
    );

    // The closed-loop study's evaluation of the same record (B2, 2^20, centred, aligned).
    let Config::Delta(dc) = cfg else { panic!() };
    let study = b2_study(dc, rec);
    for i in 0..3 {
        let est = col(&format!("l{}_tip_deflection_est", i + 1));
        let tru = &rec.get(&format!("l{}_tip_deflection", i + 1)).unwrap()[3..n - 3];
        let max_err = est
            .iter()
            .zip(tru)
            .map(|(e, x)| (e - x).abs())
            .fold(0.0, f64::max);
        let max_tru = tru.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let rel = max_err / max_tru;
        let s = study.links[i].tip_deflection.relative_error;
        eprintln!(
            "link {}: estimate error {:.4} % of max |δ| = {:.3e} m (study on this record {:.4} %)",
            i + 1,
            100.0 * rel,
            max_tru,
            100.0 * s
        );
        // The closed-loop study's bound for B2 with 2^20 encoders (README table: 0.14–0.63 %).
        assert!(rel <= 0.0063, "link {}: {rel}", i + 1);
        // The same pipeline as the study's: the same number to round-off.
        assert!(
            (rel - s).abs() <= 1e-9,
            "link {}: {rel} vs study {s}",
            i + 1
        );
    }
}

#[test]
fn reordered_columns_extra_columns_and_radians_give_the_identical_csv() {
    let n = 300;
    let dir = temp_dir("order");
    let o = estimate(&dir, &log_text(&standard_columns(), 0..n, false), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let reference = std::fs::read(dir.join("estimates.csv")).unwrap();

    let dir2 = temp_dir("order2");
    let cols = [
        "phi3",
        "extra:temperature",
        "q_na1",
        "q_a2",
        "t",
        "phi1",
        "q_na3",
        "extra:note",
        "q_a1",
        "q_na2",
        "phi2",
        "q_a3",
    ];
    let o = estimate(&dir2, &log_text(&cols, 0..n, false), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(dir2.join("estimates.csv")).unwrap(),
        reference
    );

    let dir3 = temp_dir("order3");
    let o = estimate(
        &dir3,
        &log_text(&standard_columns(), 0..n, true),
        &["--units", "rad"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(dir3.join("estimates.csv")).unwrap(),
        reference
    );
}

/// Runs the command on `log` and returns its one error line (asserting exit 1, no output pair).
fn error_of(name: &str, log: &str) -> String {
    let dir = temp_dir(name);
    let o = estimate(&dir, log, &[]);
    let err = String::from_utf8_lossy(&o.stderr).trim().to_string();
    assert_eq!(o.status.code(), Some(1), "{name}: {err}");
    assert!(
        !dir.join("estimates.json").exists(),
        "{name}: metadata written"
    );
    assert!(
        !dir.join("estimates.csv").exists(),
        "{name}: a CSV published"
    );
    assert_eq!(err.lines().count(), 1, "{name}: {err}");
    eprintln!("{name}: {err}");
    err
}

/// The 60-row log as lines, to be spoiled.
fn lines() -> Vec<String> {
    log_text(&standard_columns(), 0..60, false)
        .lines()
        .map(str::to_string)
        .collect()
}

fn join(lines: &[String]) -> String {
    lines.join("\n") + "\n"
}

/// The 60-row log with cell `column` of row line `row` (0 = header) replaced by `value`.
fn with_cell(row: usize, column: usize, value: &str) -> String {
    let mut l = lines();
    let mut c: Vec<String> = l[row].split(',').map(str::to_string).collect();
    c[column] = value.into();
    l[row] = c.join(",");
    join(&l)
}

#[test]
fn a_log_with_a_gap_needs_resampling() {
    let mut l = lines();
    l.remove(30); // the sample of line 31: line 31 is now the one after it
    let e = error_of("gap", &join(&l));
    assert!(
        e.contains("log.csv:31: column \"t\": time step 2.000000e-3 s from line 30"),
        "{e}"
    );
    assert!(e.contains("must be resampled to 1000 Hz"), "{e}");
}

#[test]
fn each_bad_log_class_gives_its_one_error() {
    // Missing channel column: named, with what it is.
    let mut l = lines();
    l.iter_mut().for_each(|r| {
        let c: Vec<&str> = r.split(',').collect();
        *r = [&c[..5], &c[6..]].concat().join(",");
    });
    let e = error_of("missing", &join(&l));
    assert!(
        e.contains(
            "log.csv:1: missing column \"phi2\" (channels[4]: the platform encoder of link 2)"
        ),
        "{e}"
    );

    // Missing time column.
    let mut l = lines();
    l[0] = l[0].replacen("t,", "time,", 1);
    let e = error_of("no_t", &join(&l));
    assert!(e.contains("missing column \"t\" (time, s)"), "{e}");

    // Non-numeric cell and a non-integer count.
    let e = error_of("nonnumeric", &with_cell(20, 1, "abc"));
    assert!(
        e.contains("log.csv:21: column \"q_a1\": \"abc\" is not an integer encoder count"),
        "{e}"
    );
    let e = error_of("fraction", &with_cell(20, 4, "12.5"));
    assert!(
        e.contains("log.csv:21: column \"phi1\": \"12.5\" is not an integer encoder count"),
        "{e}"
    );
    let e = error_of("nan_time", &with_cell(20, 0, "nan"));
    assert!(
        e.contains("log.csv:21: column \"t\": \"nan\" is not a finite time in s"),
        "{e}"
    );

    // Non-monotonic time: a sample stamped with the previous one's time, and time going back.
    for (name, back) in [("repeated", 1), ("backwards", 2)] {
        let mut l = lines();
        let prev: String = l[21 - back].split(',').next().unwrap().to_string();
        let mut c: Vec<String> = l[21].split(',').map(str::to_string).collect();
        c[0] = prev.clone();
        l[21] = c.join(",");
        let e = error_of(name, &join(&l));
        let expect = format!(
            "log.csv:22: column \"t\": time {prev} s does not increase from {} s at line 21",
            l[20].split(',').next().unwrap()
        );
        assert!(e.contains(&expect), "{e}");
        assert!(
            e.contains("the log must be sorted by strictly increasing time"),
            "{e}"
        );
    }

    // Irregular step (another rate): 1.5 ms.
    let mut l = lines();
    for (k, r) in l.iter_mut().enumerate().skip(1) {
        let mut c: Vec<String> = r.split(',').map(str::to_string).collect();
        c[0] = format!("{:?}", (k - 1) as f64 * 0.0015);
        *r = c.join(",");
    }
    let e = error_of("rate", &join(&l));
    assert!(
        e.contains("log.csv:3: column \"t\": time step 1.500000e-3 s"),
        "{e}"
    );
    assert!(e.contains("is not the robot's sample period 1.000000e-3 s (sensor.sample_rate = 1000 Hz) within ±5.0 %"), "{e}");

    // Empty logs: no header; a header only.
    assert!(error_of("empty", "").contains("log.csv: empty log: no header line"));
    let e = error_of("header_only", &(lines()[0].clone() + "\n"));
    assert!(
        e.contains("log.csv: empty log: a header and no samples"),
        "{e}"
    );
    // Shorter than the differentiator's window.
    let e = error_of("short", &join(&lines()[..5]));
    assert!(
        e.contains("4 samples, but the differentiator gives its first output after 7"),
        "{e}"
    );

    // A count jump: 0.2 rad more in 1 ms (≈ 200 rad/s), above the 100 rad/s bound.
    let mut l = lines();
    let mut c: Vec<String> = l[40].split(',').map(str::to_string).collect();
    let before: i64 = l[39].split(',').nth(7).unwrap().parse().unwrap();
    let jumped = c[7].parse::<i64>().unwrap() + counts(0.2);
    c[7] = jumped.to_string();
    l[40] = c.join(",");
    let e = error_of("jump", &join(&l));
    let expect = format!(
        "log.csv:41: column \"q_na1\": the count jumps by {}",
        jumped - before
    );
    assert!(e.contains(&expect), "{e}");
    // ⌈100 rad/s · 1 ms / (2π / 2^20)⌉ = ⌈16688.4⌉.
    assert!(
        e.contains("more than the 16689 counts a joint at 100 rad/s can turn in one sample period"),
        "{e}"
    );

    // A ragged row.
    let mut l = lines();
    l[10].push_str(",7");
    let e = error_of("ragged", &join(&l));
    assert!(
        e.contains("log.csv:11: 11 cells, but the header has 10 columns"),
        "{e}"
    );

    // A duplicate column.
    let mut l = lines();
    l[0] = l[0].replacen("phi1", "q_a1", 1);
    let e = error_of("duplicate", &join(&l));
    assert!(
        e.contains("log.csv:1: column \"q_a1\" appears twice in the header"),
        "{e}"
    );
}

#[test]
fn zero_offset_and_direction_are_applied_to_the_counts() {
    // The same robot with phi1 counting against the model's angle from an offset of 0.3 rad,
    // and q_a2 with an offset of −0.1 rad: counts written for that encoder (independently here:
    // c = d · round((angle − z) / q)) give the estimates of the plain log, to round-off (the
    // quantisation grid moves with the offset, by less than one count).
    let text = std::fs::read_to_string(paper_toml()).unwrap();
    let mut parts: Vec<String> = text.split("[[channels]]").map(str::to_string).collect();
    // parts[1..] are the channels in file order: q_a1, q_a2, q_a3, phi1, …
    parts[2] = parts[2].replace("zero_offset = 0.0", "zero_offset = -0.1");
    parts[4] = parts[4]
        .replace("zero_offset = 0.0", "zero_offset = 0.3")
        .replace("direction = 1", "direction = -1");
    let dir = temp_dir("offset");
    let robot = dir.join("robot.toml");
    std::fs::write(&robot, parts.join("[[channels]]")).unwrap();
    let n = 200;
    let plain = log_text(&standard_columns(), 0..n, false);
    let rec = &run().1;
    let q = std::f64::consts::TAU / (1u64 << 20) as f64;
    let mut shifted = String::new();
    for (k, line) in plain.lines().enumerate() {
        let mut c: Vec<String> = line.split(',').map(str::to_string).collect();
        if k > 0 {
            let phi1 = rec.get("l1_platform_joint_y").unwrap()[k - 1];
            let qa2 = rec.get("l2_motor_angle").unwrap()[k - 1];
            c[4] = (-((phi1 - 0.3) / q).round() as i64).to_string();
            c[2] = (((qa2 + 0.1) / q).round() as i64).to_string();
        }
        shifted.push_str(&c.join(","));
        shifted.push('\n');
    }
    let o = estimate(&dir, &plain, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, a) = read_csv(&dir.join("estimates.csv"));
    let log = dir.join("log.csv");
    std::fs::write(&log, shifted).unwrap();
    let out = dir.join("shifted");
    let o = estimate_files(&robot, &log, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, b) = read_csv(&out.join("estimates.csv"));
    for i in 1..=3 {
        let c = names
            .iter()
            .position(|x| *x == format!("l{i}_tip_deflection_est"))
            .unwrap();
        let diff = a[c]
            .iter()
            .zip(&b[c])
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        // One count of the platform joint moves the tip by about L/2 · q ≈ 1.2e-6 m.
        assert!(diff < 2e-6, "link {i}: {diff}");
        assert!(
            a[c].iter().any(|x| x.abs() > 1e-3),
            "link {i}: the run bends the link"
        );
    }
    // The test can fail: the shifted log read with the plain robot file (offsets 0, direction
    // 1) is another robot — refused, or far from the plain estimates.
    let wrong = dir.join("wrong");
    let o = estimate_files(&paper_toml(), &log, &wrong, &[]);
    if o.status.success() {
        let (_, w) = read_csv(&wrong.join("estimates.csv"));
        let c = names
            .iter()
            .position(|x| x == "l1_tip_deflection_est")
            .unwrap();
        let diff = a[c]
            .iter()
            .zip(&w[c])
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(diff > 1e-3, "{diff}");
    } else {
        eprintln!("wrong robot: {}", String::from_utf8_lossy(&o.stderr));
    }
}

#[test]
fn a_modal_kalman_robot_estimates_every_sample_without_delay() {
    // The paper robot with the modal Kalman observer instead of Savitzky–Golay: lag 0 and no
    // warm-up, so one estimate per log sample at the log's own times. The deflection comes from
    // the angles alone (the loop closure; rates enter only the rate equations), the same
    // quantised angles as the centred filter's, so the B2 bound holds for it too.
    let text = std::fs::read_to_string(paper_toml()).unwrap();
    let text = text
        .replace(
            "type = \"savitzky-golay\"",
            "type = \"modal-kalman\"\naccel_noise = [300.0, 3000.0, 3000.0]",
        )
        .lines()
        .filter(|l| {
            !(l.starts_with("window =") || l.starts_with("order =") || l.starts_with("lag ="))
        })
        .collect::<Vec<_>>()
        .join("\n");
    let dir = temp_dir("kalman");
    let robot = dir.join("robot.toml");
    std::fs::write(&robot, text).unwrap();
    let rec = &run().1;
    let n = rec.len();
    let log = dir.join("log.csv");
    std::fs::write(&log, log_text(&standard_columns(), 0..n, false)).unwrap();
    let o = estimate_files(&robot, &log, &dir, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, cols) = read_csv(&dir.join("estimates.csv"));
    let col = |name: &str| &cols[names.iter().position(|c| c == name).unwrap()];
    assert_eq!(col("t").as_slice(), rec.get("t").unwrap());
    assert!(col("status").iter().all(|&s| s <= 1.0));
    for i in 1..=3 {
        let est = col(&format!("l{i}_tip_deflection_est"));
        let tru = rec.get(&format!("l{i}_tip_deflection")).unwrap();
        let max_err = est
            .iter()
            .zip(tru)
            .map(|(e, x)| (e - x).abs())
            .fold(0.0, f64::max);
        let rel = max_err / tru.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        eprintln!(
            "modal Kalman, link {i}: deflection error {:.4} %",
            100.0 * rel
        );
        assert!(rel <= 0.0063, "link {i}: {rel}");
    }
}

/// A user's robot — other dimensions (a = 0.12, L = 0.18, l_T = 0.45, r = 0.045 m) and 2-platen
/// links — goes from its robot file through `flexkin simulate --robot` and `flexkin estimate`
/// with no code but the test's own quantiser of the simulated joint angles. Truth: the
/// simulator's `l{i}_tip_deflection`; the error must stay within the B2 2^20 bound of the
/// paper's robot (0.63 %, README closed-loop table) widened to 1 % for a robot the bound was not
/// measured on, and equal the closed-loop study's evaluation of the same record.
#[test]
fn a_two_platen_robot_goes_from_its_file_through_simulate_and_estimate() {
    let robot = repo().join("examples/robot/two_platen.toml");
    let dir = temp_dir("two-platen");
    let sim = dir.join("sim");
    let o = flexkin(&[
        "simulate",
        "--robot",
        robot.to_str().unwrap(),
        "--paper",
        "--duration",
        "0.5",
        "--out",
        sim.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (names, cols) = read_csv(&sim.join("simulation.csv"));
    let col = |name: &str| -> &[f64] { &cols[names.iter().position(|c| c == name).unwrap()] };
    let n = col("t").len();
    let o = estimate_with(
        &robot,
        &dir,
        &log_of(&col, &standard_columns(), 0..n, false),
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (enames, ecols) = read_csv(&dir.join("estimates.csv"));
    let ecol = |name: &str| &ecols[enames.iter().position(|c| c == name).unwrap()];
    assert!(ecol("status").iter().all(|&s| s == 0.0 || s == 1.0));
    let cfg = flexkin_robot::Robot::from_path(&robot)
        .unwrap()
        .paper_run()
        .unwrap();
    let Config::Delta(mut dc) = cfg else { panic!() };
    dc.duration = 0.5;
    let rec = flexkin_sim::simulate(&Config::Delta(dc.clone())).unwrap();
    let study = b2_study(&dc, &rec);
    for i in 0..3 {
        let est = ecol(&format!("l{}_tip_deflection_est", i + 1));
        let tru = &col(&format!("l{}_tip_deflection", i + 1))[3..n - 3];
        let max_err = est
            .iter()
            .zip(tru)
            .map(|(e, x)| (e - x).abs())
            .fold(0.0, f64::max);
        let max_tru = tru.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let rel = max_err / max_tru;
        let s = study.links[i].tip_deflection.relative_error;
        eprintln!(
            "two-platen link {}: estimate error {:.4} % of max |δ| = {:.3e} m (study {:.4} %)",
            i + 1,
            100.0 * rel,
            max_tru,
            100.0 * s
        );
        assert!(max_tru > 1e-4, "the links bend: {max_tru}");
        assert!(rel <= 0.01, "link {}: {rel}", i + 1);
        // The CSV round-trip (17 significant digits) keeps the study's number to round-off.
        assert!(
            (rel - s).abs() <= 1e-6,
            "link {}: {rel} vs study {s}",
            i + 1
        );
    }
}

/// The closed-loop study's evaluation of `rec`: B2 through 2^20-count encoders at 1 kHz, the
/// centred 7-sample fit compared at its time stamp.
fn b2_study(
    dc: &flexkin_sim::DeltaConfig,
    rec: &flexkin_sim::Record,
) -> flexkin_eval::closed_loop::VariantErrors {
    let (inp, truth, _) =
        flexkin_eval::closed_loop::encoder_inputs(rec, 1 << 20, 1000.0, 3, true).unwrap();
    let b2 = flexkin_eval::closed_loop::VARIANTS
        .into_iter()
        .find(|v| v.label == "B2")
        .unwrap();
    flexkin_eval::closed_loop::evaluate(dc, b2, &inp, &truth).unwrap()
}

/// Found by a bad-input probe: with the log (or the robot file) where an output goes
/// (`--log DIR/estimates.csv --out DIR`), `estimate` exited 0 and replaced the measurement log
/// by its estimates; and a run that failed on a bad line after a good run left the good run's
/// `estimates.csv` alone (its metadata removed), a result of another log. Now the first is
/// refused before anything is written, and a failed run leaves no output of the stem at all.
#[test]
fn outputs_never_overwrite_the_inputs_and_a_failed_run_leaves_no_old_result() {
    let good = log_text(&standard_columns(), 0..60, false);
    for (name, extra) in [("same_log", "estimates.csv"), ("same_stem", "log.csv")] {
        let dir = temp_dir(name);
        let log = dir.join(extra);
        std::fs::write(&log, &good).unwrap();
        let stem = if extra == "log.csv" {
            "log"
        } else {
            "estimates"
        };
        let o = estimate_files(&paper_toml(), &log, &dir, &["--stem", stem]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(err.contains("--log"), "{name}: {err}");
        assert_eq!(
            std::fs::read_to_string(&log).unwrap(),
            good,
            "{name}: log changed"
        );
    }
    // The robot file where the metadata goes.
    let dir = temp_dir("same_robot");
    let robot = dir.join("estimates.json");
    std::fs::copy(paper_toml(), &robot).unwrap();
    let before = std::fs::read(&robot).unwrap();
    let o = estimate_with(&robot, &dir, &good, &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--robot"));
    assert_eq!(std::fs::read(&robot).unwrap(), before, "robot file changed");
    // A good run, then a failing one into the same place: nothing of the old pair is left.
    let dir = temp_dir("stale");
    assert_eq!(estimate(&dir, &good, &[]).status.code(), Some(0));
    assert!(dir.join("estimates.csv").exists() && dir.join("estimates.json").exists());
    let o = estimate(&dir, &with_cell(40, 1, "x"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!dir.join("estimates.csv").exists(), "an old CSV left");
    assert!(!dir.join("estimates.json").exists(), "an old JSON left");
}

/// Found by a bad-input probe. (1) A log at 961.5 Hz for a 1 kHz robot (every step 1.04 ms,
/// within the 5 % step tolerance) was estimated silently, its rates ≈ 4 % off: the mean rate
/// is checked too. (2) Counts beyond 2^52 were accepted and lost precision in f64 (a whole
/// number of turns added moved the deflections by 0.6 %). (3) Invalid UTF-8 gave an error
/// without its line.
#[test]
fn a_log_at_another_rate_counts_beyond_f64_and_bad_bytes_name_their_line() {
    // (1) Every time stamp stretched by 4 %.
    let mut l = lines();
    for r in l.iter_mut().skip(1) {
        let mut c: Vec<String> = r.split(',').map(str::to_string).collect();
        let t: f64 = c[0].parse().unwrap();
        c[0] = format!("{:?}", t * 1.04);
        *r = c.join(",");
    }
    let e = error_of("drift", &join(&l));
    assert!(e.contains("column \"t\"") && e.contains("mean"), "{e}");
    assert!(e.contains("1000 Hz"), "{e}");
    // The same log at the right mean rate with ±2 % jitter on each stamp is fine.
    let mut l = lines();
    for (k, r) in l.iter_mut().enumerate().skip(1) {
        let mut c: Vec<String> = r.split(',').map(str::to_string).collect();
        let t: f64 = c[0].parse().unwrap();
        c[0] = format!("{:?}", t + 2e-5 * if k % 2 == 0 { 1.0 } else { -1.0 });
        *r = c.join(",");
    }
    let dir = temp_dir("jitter");
    assert_eq!(estimate(&dir, &join(&l), &[]).status.code(), Some(0));
    // (2) A count of 2^52 + 1.
    let big = (1i64 << 52) + 1;
    let e = error_of("huge_count", &with_cell(20, 1, &big.to_string()));
    assert!(
        e.contains("log.csv:21: column \"q_a1\"") && e.contains("2^52"),
        "{e}"
    );
    // (3) A byte that is not UTF-8 on line 31.
    let mut bytes = Vec::new();
    for (k, r) in lines().iter().enumerate() {
        bytes.extend_from_slice(r.as_bytes());
        if k == 30 {
            bytes.push(0xE9);
        }
        bytes.push(b'\n');
    }
    let dir = temp_dir("utf8");
    let path = dir.join("log.csv");
    std::fs::write(&path, &bytes).unwrap();
    let o = estimate_files(&paper_toml(), &path, &dir, &[]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("log.csv:31"), "{e}");
}

/// Found by a bad-input probe: Ctrl-C four seconds into a 1.5 M-row log left a 216 MB
/// `estimates.csv.<pid>.….tmp` (the process died before the temporary file's drop). The run
/// now stops at the next sample and removes it; nothing of the stem is left.
#[cfg(unix)]
#[test]
fn an_interrupted_estimate_leaves_no_file_behind() {
    // The robot at rest for 300 s (the first sample of the simulated log, repeated).
    let l = lines();
    let first: Vec<&str> = l[1].split(',').collect();
    let mut text = l[0].clone() + "\n";
    for k in 0..300_000 {
        write!(text, "{:?}", k as f64 * 1e-3).unwrap();
        for c in &first[1..] {
            text.push(',');
            text.push_str(c);
        }
        text.push('\n');
    }
    let dir = temp_dir("interrupt");
    let log = dir.join("log.csv");
    std::fs::write(&log, text).unwrap();
    let out = dir.join("out");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_flexkin"))
        .args([
            "estimate",
            "--robot",
            paper_toml().to_str().unwrap(),
            "--log",
        ])
        .arg(&log)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Until the temporary CSV exists (the run is under way), then SIGINT.
    let t0 = std::time::Instant::now();
    while std::fs::read_dir(&out).map_or(true, |d| d.count() == 0) {
        assert!(t0.elapsed().as_secs() < 60, "no output started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: a plain signal to our own child process.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("interrupted"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}
