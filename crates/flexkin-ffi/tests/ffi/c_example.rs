//! `examples/c/loop_sensor.c` compiled with the system `cc` against the static library, run on
//! the joint readings of a short reference simulation, agrees with the Rust API's
//! `LoopSensor::estimate_or_hold` on the same readings to round-off (it is the same code; the
//! test checks the ABI: layouts, argument order, the text round trip of 17 digits; the bound
//! allows for libm's last digit against std's, see the assertion).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use flexkin::closed_loop::{Arrangement, JointReadings, LinkShape, LoopSensor};
use flexkin::delta::DeltaGeometry;
use flexkin_sim::{Config, Record};

/// The static library cargo built beside this test binary.
fn static_lib() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    for dir in [deps.parent().unwrap(), deps] {
        let p = dir.join("libflexkin_ffi.a");
        if p.exists() {
            return p;
        }
    }
    panic!("libflexkin_ffi.a not found beside {}", exe.display());
}

fn col<'a>(rec: &'a Record, name: &str) -> &'a [f64] {
    rec.get(name).unwrap_or_else(|| panic!("no column {name}"))
}

/// Per sample: value, rate, acceleration readings.
fn readings(rec: &Record) -> Vec<[JointReadings; 3]> {
    let n = col(rec, "t").len();
    (0..n)
        .map(|k| {
            [("", 0), ("_rate", 1), ("_acc", 2)].map(|(suffix, _)| {
                let f = |q: &str| [1, 2, 3].map(|i| col(rec, &format!("l{i}_{q}{suffix}"))[k]);
                JointReadings {
                    motor: f("motor_angle"),
                    platform: f("platform_joint_y"),
                    elbow: f("elbow_q_na"),
                    tip_slope: f("tip_slope"),
                    platform_rotation: [0.0; 3],
                }
            })
        })
        .collect()
}

fn compile(out_dir: &Path) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let exe = out_dir.join("loop_sensor");
    let status = Command::new("cc")
        .arg(root.join("../../examples/c/loop_sensor.c"))
        .arg("-std=c99")
        .arg("-Wall")
        .arg("-Werror")
        .arg("-I")
        .arg(root.join("include"))
        .arg(static_lib())
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(&exe)
        .status()
        .expect("the system C compiler `cc` runs");
    assert!(status.success(), "cc failed on examples/c/loop_sensor.c");
    exe
}

#[test]
fn c_example_matches_the_rust_api_on_a_recorded_run() {
    let Config::Delta(mut cfg) = Config::paper() else {
        unreachable!()
    };
    cfg.duration = 0.15;
    let rec = flexkin_sim::simulate(&Config::Delta(cfg.clone())).expect("simulation");
    let rows = readings(&rec);
    let g = &cfg.geometry;
    let dims = [
        g.base_radius,
        g.upper_arm_length,
        cfg.link.length,
        g.platform_radius,
    ];
    let tmp = std::env::temp_dir().join(format!("flexkin-ffi-c-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    let exe = compile(&tmp);
    for (arr, code, modes) in [
        (Arrangement::PlatformAndElbow, "1", 2usize),
        (Arrangement::PlatformJoint, "0", 1),
    ] {
        let mut child = Command::new(&exe)
            .args(dims.map(|d| format!("{d:?}")))
            .args([code, &modes.to_string()])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        {
            let mut input = String::from("readings\n");
            for r in &rows {
                let mut fields = Vec::new();
                for j in r {
                    for v in [j.motor, j.platform, j.elbow, j.tip_slope] {
                        fields.extend(v.map(|x| format!("{x:?}")));
                    }
                }
                input.push_str(&fields.join(","));
                input.push('\n');
            }
            child
                .stdin
                .take()
                .unwrap()
                .write_all(input.as_bytes())
                .unwrap();
        }
        let out = child.wait_with_output().unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let c_rows: Vec<Vec<f64>> = text
            .lines()
            .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
            .collect();
        assert_eq!(c_rows.len(), rows.len());
        // The Rust API on the same readings.
        let geometry = DeltaGeometry::new(
            dims[0],
            dims[1],
            dims[2],
            dims[3],
            [
                0.0,
                std::f64::consts::TAU / 3.0,
                2.0 * std::f64::consts::TAU / 3.0,
            ],
        )
        .unwrap();
        let mut worst = 0.0f64;
        macro_rules! run {
            ($k:literal) => {{
                let mut s = LoopSensor::<$k>::new(
                    geometry,
                    LinkShape::<$k>::pinned_pinned(dims[2]).unwrap(),
                    arr,
                )
                .unwrap();
                for (r, c) in rows.iter().zip(&c_rows) {
                    let (e, st) = s.estimate_or_hold(&r[0], &r[1], &r[2]).unwrap();
                    assert_eq!(c[0], f64::from(st.code()));
                    let rust: Vec<f64> = e
                        .deflection
                        .iter()
                        .chain(&e.deflection_rate)
                        .copied()
                        .chain(e.tcp.iter().copied())
                        .collect();
                    for (a, b) in rust.iter().zip(&c[1..]) {
                        worst = worst.max((a - b).abs() / a.abs().max(1e-3));
                    }
                }
            }};
        }
        if modes == 1 {
            run!(1)
        } else {
            run!(2)
        }
        // Bit-level agreement (measured ≤ 1e-15) holds when cargo unifies `flexkin`'s features
        // for the library and this test (the workspace build). Built alone (`-p flexkin-ffi`)
        // the library gets `flexkin` without `std`, whose sines and cosines are libm's, while
        // this test's side gets `std`'s through the dev-dependencies: a last-digit difference
        // that the loop's Newton solve carries to 9.6e-13 relative. Round-off either way; an
        // ABI mistake (a swapped field, a lost digit) would be ≥ 1e-6.
        assert!(worst <= 1e-11, "C vs Rust differ by {worst:e} ({arr:?})");
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
