//! The sensor guide: which sensors a flexible Delta needs. Every closed-loop variant
//! ([`VARIANTS`]) on the headline runs, gravity on and off, fed exact joint readings and then
//! what a controller has now from real encoders at the recording rate (2^20 and 2^16 counts per
//! revolution on every joint, the undelayed 7-sample endpoint Savitzky–Golay fit, compared with
//! the truth at the newest sample; the platform IMU of D and E through a mid-range gyro model,
//! bias calibrated at rest); one row per variant × inputs × gravity, with the share of the run
//! each variant flags or holds and its errors where it vouches, and a recommendation in plain
//! words: the fewest sensors (an IMU counting as one) that meet the paper's errors
//! (docs/design.md §5) in real time on both runs.

use std::fmt::Write;

use flexkin::closed_loop::Arrangement;
use flexkin_sim::{DeltaConfig, Record};

use crate::plan::{GRAVITY_OFF, Options, PAPER, Run, headline_run};
use crate::studies::study::{Context, Study, StudyOutput, pct_cell};
use crate::summary::{GuideRow, PaperValues, Part, SensorGuidePart};
use flexkin_eval::closed_loop::{
    VARIANTS, VariantErrors, encoder_inputs, evaluate, evaluate_observed, exact_inputs,
};
use flexkin_eval::evaluation::{StudyError, worst};

/// Encoder resolutions of the guide's real-time rows, counts per revolution.
pub const GUIDE_COUNTS: [u64; 2] = [1 << 20, 1 << 16];

/// The `inputs` of the rows with the observer in the loop, per [`GUIDE_COUNTS`].
pub const OBSERVER_INPUTS: [&str; 2] = ["2^20, real time, observer", "2^16, real time, observer"];

/// The sensor-guide study.
pub struct SensorGuideStudy;

impl Study for SensorGuideStudy {
    fn name(&self) -> &'static str {
        "sensor-guide"
    }

    fn runs(&self, opts: &Options) -> Vec<Run> {
        vec![headline_run(opts, true), headline_run(opts, false)]
    }

    fn evaluate(&self, ctx: &Context<'_>) -> StudyOutput {
        let mut rows = Vec::new();
        let mut failures = Vec::new();
        for (key, gravity) in [(PAPER, true), (GRAVITY_OFF, false)] {
            match ctx
                .record(key)
                .and_then(|rec| guide_rows(rec, &ctx.headline_config(gravity), gravity))
            {
                Ok(r) => rows.extend(r),
                Err(e) => failures.push(format!(
                    "sensor guide (gravity {}): {e}",
                    if gravity { "on" } else { "off" }
                )),
            }
        }
        if !failures.is_empty() {
            return StudyOutput {
                parts: vec![],
                report: String::new(),
                failures,
                fatal: None,
            };
        }
        let recommendation = recommend(&rows, &PaperValues::paper());
        let report = report(&rows, &recommendation);
        StudyOutput {
            parts: vec![Part::SensorGuide(SensorGuidePart {
                targets: PaperValues::paper(),
                rows,
                recommendation,
            })],
            report,
            failures,
            fatal: None,
        }
    }
}

/// What the arrangement needs mounted on the robot, in words, and how many encoders (`None`:
/// not a real sensor); whether it needs the platform IMU is
/// [`Arrangement::measures_platform_rotation`].
pub fn sensors_needed(a: Arrangement) -> (&'static str, Option<usize>) {
    match a {
        Arrangement::PlatformJoint => ("3 motor + 3 platform-joint encoders", Some(6)),
        Arrangement::Elbow => ("3 motor + 3 elbow encoders", Some(6)),
        Arrangement::PlatformAndElbow => ("3 motor + 3 platform-joint + 3 elbow encoders", Some(9)),
        Arrangement::RootTangentSlope => (
            "3 motor encoders + the root-tangent tip slope (idealised: no encoder reads it)",
            None,
        ),
        Arrangement::PlatformJointAndImu => (
            "3 motor + 3 platform-joint encoders + a platform IMU (3-axis gyro)",
            Some(6),
        ),
        Arrangement::Imu => ("3 motor encoders + a platform IMU (3-axis gyro)", Some(3)),
    }
}

/// The sensors counted for "fewest first": the encoders, and the IMU as one more.
fn sensor_count(a: Arrangement) -> Option<usize> {
    sensors_needed(a)
        .1
        .map(|n| n + usize::from(a.measures_platform_rotation()))
}

/// "6 encoders", or "3 encoders + IMU".
fn count_words(a: Arrangement) -> String {
    let n = sensors_needed(a).1.unwrap_or(0);
    if a.measures_platform_rotation() {
        format!("{n} encoders + IMU")
    } else {
        format!("{n} encoders")
    }
}

fn row(e: &VariantErrors, inputs: &'static str, counts: Option<u64>, gravity: bool) -> GuideRow {
    let (sensors, encoders) = sensors_needed(e.variant.arrangement);
    GuideRow {
        variant: e.variant.label,
        inputs,
        counts_per_rev: counts,
        gravity,
        tip_deflection_rel: worst(&e.links, |l| l.tip_deflection.relative_error),
        tip_deflection_rate_rel: worst(&e.links, |l| l.tip_deflection_rate.relative_error),
        tip_deflection_acc_rel: worst(&e.links, |l| l.tip_deflection_acc.relative_error),
        tcp_rel: e.tcp.map(|a| a.relative_error),
        sensors,
        encoders,
        imu: e.variant.arrangement.measures_platform_rotation(),
        wall_time_per_cycle_s: e.wall_time_per_cycle_s,
        held_samples: e.quality.held_total(),
        flagged_fraction: e.flagged_fraction,
        unflagged_rel: e.unflagged,
    }
}

/// The guide's rows of one record: every variant on exact readings, then on each resolution of
/// [`GUIDE_COUNTS`] in real time.
pub fn guide_rows(
    rec: &Record,
    cfg: &DeltaConfig,
    gravity: bool,
) -> Result<Vec<GuideRow>, StudyError> {
    let mut rows = Vec::new();
    let (inp, tr) = exact_inputs(rec)?;
    for v in VARIANTS {
        rows.push(row(&evaluate(cfg, v, &inp, &tr)?, "exact", None, gravity));
    }
    for (c, inputs) in GUIDE_COUNTS
        .into_iter()
        .zip(["2^20, real time", "2^16, real time"])
    {
        // lag 0: the endpoint fit, no delay; compared with the truth now (not aligned).
        let (inp, tr, _) = encoder_inputs(rec, c, cfg.sample_rate, 0, false)?;
        for v in VARIANTS {
            rows.push(row(&evaluate(cfg, v, &inp, &tr)?, inputs, Some(c), gravity));
        }
    }
    // The same encoders with the observer in the loop: positions from the sensor, rates and
    // accelerations from a mode observer per link and mode.
    for (c, inputs) in GUIDE_COUNTS.into_iter().zip(OBSERVER_INPUTS) {
        let (inp, tr, _) = encoder_inputs(rec, c, cfg.sample_rate, 0, false)?;
        let quantum = std::f64::consts::TAU / c as f64;
        for v in VARIANTS {
            let (e, _) = evaluate_observed(cfg, v, &inp, &tr, quantum)?;
            rows.push(row(&e, inputs, Some(c), gravity));
        }
    }
    Ok(rows)
}

fn meets(r: &GuideRow, t: &PaperValues) -> bool {
    r.tip_deflection_rel <= t.tip_deflection.relative_error
        && r.tip_deflection_rate_rel <= t.tip_deflection_rate.relative_error
        && r.tip_deflection_acc_rel <= t.tip_deflection_acc.relative_error
        && r.held_samples == 0
}

/// A relative error in %, in words: one decimal, or "over 1000 %" (an estimate that lost the
/// robot, not a percentage to read).
fn pct(x: f64) -> String {
    if x > 10.0 {
        "over 1000 %".into()
    } else {
        format!("{:.1} %", 100.0 * x)
    }
}

fn triple(r: &GuideRow) -> String {
    format!(
        "{:.2} / {:.2} / {:.2} %",
        100.0 * r.tip_deflection_rel,
        100.0 * r.tip_deflection_rate_rel,
        100.0 * r.tip_deflection_acc_rel
    )
}

fn runs(rs: &[&GuideRow]) -> String {
    rs.iter()
        .map(|r| {
            format!(
                "gravity {} {}",
                if r.gravity { "on" } else { "off" },
                triple(r)
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The quantities (and runs) where `rs` miss the targets `t`, in words (a NaN is a miss).
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn misses(rs: &[&GuideRow], t: &PaperValues) -> String {
    let mut m = Vec::new();
    for r in rs {
        let g = if r.gravity { "on" } else { "off" };
        for (name, got, target) in [
            (
                "deflection",
                r.tip_deflection_rel,
                t.tip_deflection.relative_error,
            ),
            (
                "rate",
                r.tip_deflection_rate_rel,
                t.tip_deflection_rate.relative_error,
            ),
            (
                "acceleration",
                r.tip_deflection_acc_rel,
                t.tip_deflection_acc.relative_error,
            ),
        ] {
            if !(got <= target) {
                m.push(format!(
                    "{name} {} > {:.0} % (gravity {g})",
                    pct(got),
                    100.0 * target
                ));
            }
        }
        if r.held_samples > 0 {
            m.push(format!("{} samples held (gravity {g})", r.held_samples));
        }
        if r.flagged_fraction > 0.01 {
            m.push(format!(
                "{:.0} % of the run held or flagged, where it cannot see (gravity {g})",
                100.0 * r.flagged_fraction
            ));
        }
    }
    m.join(", ")
}

/// The recommendation: for exact readings and each real-time resolution, the real arrangements
/// meeting the paper's link errors `t` on both runs (no held sample), fewest sensors first (the
/// encoders, a platform IMU counting as one more), then
/// the smallest worst deflection error; what each cheaper one misses; and when none meets them,
/// whether the miss is the sensors' or the differentiator's (every arrangement within 10 % of
/// the same error on the failing quantity: the differentiator's).
pub fn recommend(rows: &[GuideRow], t: &PaperValues) -> String {
    let mut out = format!(
        "To meet the paper's {:.0} / {:.0} / {:.0} % (worst-link tip deflection / rate / \
         acceleration, max |error| / max |truth|) on both runs (gravity on and off):",
        100.0 * t.tip_deflection.relative_error,
        100.0 * t.tip_deflection_rate.relative_error,
        100.0 * t.tip_deflection_acc.relative_error
    );
    let inputs: [(&str, &str); 5] = [
        (
            "exact",
            "with exact joint readings and rates (the sensors' own limit)",
        ),
        (
            "2^20, real time",
            "in real time with 2^20-count encoders at 1 kHz, differentiated",
        ),
        (
            "2^16, real time",
            "in real time with 2^16-count encoders at 1 kHz, differentiated",
        ),
        (
            OBSERVER_INPUTS[0],
            "in real time with 2^20-count encoders at 1 kHz and the observer in the loop",
        ),
        (
            OBSERVER_INPUTS[1],
            "in real time with 2^16-count encoders at 1 kHz and the observer in the loop",
        ),
    ];
    for (c, words) in inputs {
        let of = |label: &str| -> Vec<&GuideRow> {
            rows.iter()
                .filter(|r| r.inputs == c && r.variant == label)
                .collect()
        };
        // (label, sensors, worst deflection of the two runs, both meet, rows)
        let mut cands: Vec<(&str, usize, f64, bool, Vec<&GuideRow>)> = VARIANTS
            .iter()
            .filter_map(|v| {
                let n = sensor_count(v.arrangement)?;
                let rs = of(v.label);
                if rs.is_empty() {
                    return None;
                }
                let d = rs.iter().map(|r| r.tip_deflection_rel).fold(0.0, f64::max);
                let ok = rs.iter().all(|r| meets(r, t));
                Some((v.label, n, d, ok, rs))
            })
            .collect();
        cands.sort_by(|a, b| a.1.cmp(&b.1).then(a.2.total_cmp(&b.2)));
        let _ = write!(out, "\n- {words}: ");
        let sensors = |label: &str| {
            sensors_needed(
                VARIANTS
                    .iter()
                    .find(|v| v.label == label)
                    .unwrap()
                    .arrangement,
            )
            .0
        };
        if let Some(best) = cands.iter().find(|c| c.3) {
            let _ = write!(out, "{} ({}): {}.", best.0, sensors(best.0), runs(&best.4));
            for cheaper in cands.iter().filter(|x| x.1 <= best.1 && !x.3) {
                let arrangement = VARIANTS
                    .iter()
                    .find(|v| v.label == cheaper.0)
                    .expect("a candidate is a variant")
                    .arrangement;
                let _ = write!(
                    out,
                    " {} ({}) misses: {}.",
                    cheaper.0,
                    count_words(arrangement),
                    misses(&cheaper.4, t)
                );
            }
            continue;
        }
        let Some(closest) = cands.iter().min_by(|a, b| a.2.total_cmp(&b.2)) else {
            out.push_str("no real arrangement was evaluated.");
            continue;
        };
        let _ = write!(
            out,
            "none of the arrangements built meets them; closest {} ({}) misses: {}.",
            closest.0,
            sensors(closest.0),
            misses(&closest.4, t)
        );
        // Is the miss the sensors' or the differentiator's? Compare the failing quantity across
        // the arrangements that solve (no held sample) on the same run.
        for r in &closest.4 {
            for (name, get, target) in [
                (
                    "rate",
                    (|r: &GuideRow| r.tip_deflection_rate_rel) as fn(&GuideRow) -> f64,
                    t.tip_deflection_rate.relative_error,
                ),
                (
                    "acceleration",
                    |r: &GuideRow| r.tip_deflection_acc_rel,
                    t.tip_deflection_acc.relative_error,
                ),
            ] {
                if get(r) <= target {
                    continue;
                }
                let same: Vec<f64> = rows
                    .iter()
                    .filter(|o| o.inputs == c && o.gravity == r.gravity && o.held_samples == 0)
                    .map(get)
                    .collect();
                let (lo, hi) = same
                    .iter()
                    .fold((f64::INFINITY, 0.0f64), |(l, h), &x| (l.min(x), h.max(x)));
                if same.len() > 1 && hi <= 1.1 * lo {
                    let (limit, cure) = if c.contains("observer") {
                        ("the observer", "a higher sample rate")
                    } else {
                        (
                            "the differentiator",
                            "an observer in the loop or a higher sample rate",
                        )
                    };
                    let _ = write!(
                        out,
                        " Every arrangement that solves is at {:.1}–{:.1} % {name} (gravity {}): \
                         {limit}, not the sensors, limits it — {cure} is what would meet it.",
                        100.0 * lo,
                        100.0 * hi,
                        if r.gravity { "on" } else { "off" }
                    );
                }
            }
        }
    }
    out
}

fn report(rows: &[GuideRow], recommendation: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "\nSensor guide (closed-loop sensor on the headline runs; real time = endpoint 7-sample \
         Savitzky–Golay fit at 1 kHz, no delay, against the truth now; observer = the sensor's \
         positions with a mode observer per link and mode for the rates, errors after its first \
         0.2 s; worst link, max |error| in % of max |truth|, TCP in % of range, \
         docs/design.md §5):"
    );
    let _ = writeln!(
        out,
        "  {:<4} {:<26} {:<7} {:>8} {:>8} {:>8}   {:>8} {:>8} {:>8}  {:>8}  {:>5}  {:>6}  {:<22}  sensors",
        "var",
        "inputs",
        "gravity",
        "defl %",
        "vel %",
        "acc %",
        "TCP x %",
        "TCP y %",
        "TCP z %",
        "µs/cyc",
        "held",
        "flag %",
        "unflagged d / v / a %"
    );
    for r in rows {
        let _ = writeln!(
            out,
            "  {:<4} {:<26} {:<7} {:>8} {:>8} {:>8}   {:>8.4} {:>8.4} {:>8.4}  {:>8.1}  {:>5}  {:>6.1}  {:<22}  {}",
            r.variant,
            r.inputs,
            if r.gravity { "on" } else { "off" },
            pct_cell(r.tip_deflection_rel, 2),
            pct_cell(r.tip_deflection_rate_rel, 2),
            pct_cell(r.tip_deflection_acc_rel, 2),
            100.0 * r.tcp_rel[0],
            100.0 * r.tcp_rel[1],
            100.0 * r.tcp_rel[2],
            1e6 * r.wall_time_per_cycle_s,
            r.held_samples,
            100.0 * r.flagged_fraction,
            format!(
                "{} / {} / {}",
                pct_cell(r.unflagged_rel[0], 2),
                pct_cell(r.unflagged_rel[1], 2),
                pct_cell(r.unflagged_rel[2], 2)
            ),
            r.sensors
        );
    }
    let _ = writeln!(
        out,
        "  (µs/cycle: wall time in this run, not a benchmark — `cargo bench --bench closed_loop`)"
    );
    let _ = writeln!(out, "  {}", recommendation.replace('\n', "\n  "));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(
        variant: &'static str,
        counts: Option<u64>,
        gravity: bool,
        e: [f64; 3],
        held: usize,
    ) -> GuideRow {
        let a = VARIANTS
            .iter()
            .find(|v| v.label == variant)
            .unwrap()
            .arrangement;
        let (sensors, encoders) = sensors_needed(a);
        GuideRow {
            variant,
            inputs: match counts {
                None => "exact",
                Some(c) if c == 1 << 20 => "2^20, real time",
                Some(_) => "2^16, real time",
            },
            counts_per_rev: counts,
            gravity,
            tip_deflection_rel: e[0],
            tip_deflection_rate_rel: e[1],
            tip_deflection_acc_rel: e[2],
            tcp_rel: [0.0; 3],
            sensors,
            encoders,
            imu: a.measures_platform_rotation(),
            wall_time_per_cycle_s: 1e-5,
            held_samples: held,
            flagged_fraction: 0.0,
            unflagged_rel: e,
        }
    }

    #[test]
    fn the_cheapest_arrangement_meeting_every_target_on_both_runs_is_recommended() {
        let mut rows = Vec::new();
        for g in [true, false] {
            // Exact: A'1 (6 encoders) meets on both runs, B2 (9) too: A'1 is recommended; A1
            // (6, larger deflection) misses and is named.
            rows.push(r("A1", None, g, [0.3, 0.5, 0.9], 0));
            rows.push(r("A'1", None, g, [0.015, 0.02, 0.01], 0));
            rows.push(r("B2", None, g, [0.005, 0.002, 0.01], 0));
            rows.push(r("C1", None, g, [0.001, 0.001, 0.001], 0));
            // 2^20: only gravity off's acceleration fails, at the same level for all: the
            // differentiator's miss.
            let acc = if g { 0.12 } else { 0.29 };
            rows.push(r("A'1", Some(1 << 20), g, [0.015, 0.03, acc], 0));
            rows.push(r("B2", Some(1 << 20), g, [0.005, 0.03, acc * 1.01], 0));
            // 2^16: B2 meets, A'1 holds samples.
            rows.push(r("A'1", Some(1 << 16), g, [0.015, 0.03, 0.05], 3));
            rows.push(r("B2", Some(1 << 16), g, [0.005, 0.03, 0.05], 0));
        }
        let text = recommend(&rows, &PaperValues::paper());
        let lines: Vec<&str> = text.lines().collect();
        // The two observer lines have no rows here.
        assert_eq!(lines.len(), 6, "{text}");
        assert!(
            lines[4].contains("no real arrangement was evaluated"),
            "{text}"
        );
        assert!(
            lines[1].contains(": A'1 (3 motor + 3 elbow encoders)"),
            "{}",
            lines[1]
        );
        assert!(
            lines[1].contains("A1 (6 encoders) misses: deflection 30.0 % > 2 %"),
            "{}",
            lines[1]
        );
        assert!(!text.contains("C1"), "C1 is not a real sensor: {text}");
        assert!(
            lines[2].contains("none of the arrangements built meets them"),
            "{}",
            lines[2]
        );
        assert!(
            lines[2].contains("closest B2 (3 motor + 3 platform-joint + 3 elbow encoders) misses: acceleration 29.3 % > 13 % (gravity off)"),
            "{}",
            lines[2]
        );
        assert!(
            lines[2].contains("the differentiator, not the sensors"),
            "{}",
            lines[2]
        );
        assert!(lines[3].contains(": B2 ("), "{}", lines[3]);
        assert!(
            lines[3].contains("A'1 (6 encoders) misses: 3 samples held"),
            "{}",
            lines[3]
        );
    }
}
