//! Regressions found by a bad-input probe in the simulator crate: the work and memory a config may ask for are
//! capped (nodes = 1e6 was accepted and aborted on allocation; substeps = 1e9 ran for minutes
//! without a progress call), the CSV/JSON pair is verifiable, temporary names are unique, stems
//! are plain file names and i/o errors name their path.
use flexkin_sim::output::{AtomicFile, check_pair, check_stem, crc32, write_atomic, write_record};
use flexkin_sim::{Config, SimError};

fn hub() -> flexkin_sim::config::HubConfig {
    flexkin_sim::config::HubConfig {
        duration: 0.001,
        ..Default::default()
    }
}

fn field(r: Result<(), SimError>) -> String {
    match r {
        Err(SimError::InvalidConfig { field, .. }) => field,
        other => panic!("{other:?}"),
    }
}

#[test]
fn work_and_memory_caps() {
    let mut c = hub();
    c.nodes = 1_000_000;
    assert_eq!(field(Config::Hub(c).validate()), "nodes");
    let mut c = hub();
    c.substeps = 1_000_000_000;
    assert_eq!(field(Config::Hub(c).validate()), "substeps");
    // Each cap on its own: 500 substeps are fine for a short run, not for 100 s.
    let mut c = hub();
    c.substeps = 500;
    assert!(Config::Hub(c.clone()).validate().is_ok());
    c.duration = 100.0;
    assert_eq!(field(Config::Hub(c).validate()), "substeps");
    // The record itself: 1000 nodes for a second at 1 kHz is 3.7e7 values, allowed; 10 s is not.
    let mut c = hub();
    c.nodes = 1000;
    c.duration = 1.0;
    assert!(Config::Hub(c.clone()).validate().is_ok());
    c.duration = 10.0;
    assert_eq!(field(Config::Hub(c).validate()), "nodes");
    // The presets stay valid.
    assert!(Config::paper().validate().is_ok());
    assert!(Config::Hub(Default::default()).validate().is_ok());
    assert!(Config::Cantilever(Default::default()).validate().is_ok());
}

#[test]
fn stems_must_be_plain_file_names() {
    for bad in ["", ".", "..", "../escape", "a/b", "a\\b", "nul\0"] {
        assert!(check_stem(bad).is_err(), "{bad:?}");
    }
    for good in ["simulation", "run-1", "a.b", "ünïcode"] {
        assert!(check_stem(good).is_ok(), "{good:?}");
    }
}

#[test]
fn crc32_is_zlibs() {
    // zlib.crc32(b"123456789") == 0xCBF43926, the standard check value.
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32(b""), 0);
}

#[test]
fn a_streamed_file_appears_only_when_committed() {
    use std::io::Write;
    let dir = std::env::temp_dir().join(format!("flexkin-stream-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.csv");
    // Dropped before the commit (an error mid-run): nothing at the path, no temporary left.
    let mut f = AtomicFile::create(&path).unwrap();
    f.write_all(b"partial").unwrap();
    drop(f);
    assert!(!path.exists());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    // Written in pieces and committed: the bytes, their count and the one-shot CRC.
    let mut f = AtomicFile::create(&path).unwrap();
    for piece in [&b"1234"[..], b"5", b"6789"] {
        f.write_all(piece).unwrap();
        assert!(!path.exists());
    }
    assert_eq!(f.commit().unwrap(), (9, 0xCBF4_3926));
    assert_eq!(std::fs::read(&path).unwrap(), b"123456789");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
}

#[test]
fn concurrent_atomic_writes_into_one_directory() {
    let dir = std::env::temp_dir().join(format!("flexkin-atomic-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("x.csv");
    std::thread::scope(|s| {
        for t in 0..4u8 {
            let path = &path;
            s.spawn(move || {
                for _ in 0..50 {
                    write_atomic(path, &[t; 1000]).unwrap();
                }
            });
        }
    });
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len(), 1000);
    assert!(bytes.iter().all(|&b| b == bytes[0]));
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn pairs_are_verifiable_and_errors_name_paths() {
    let dir = std::env::temp_dir().join(format!("flexkin-pair-{}", std::process::id()));
    let r1 = flexkin_sim::simulate(&Config::Hub(hub())).unwrap();
    let mut c = hub();
    c.duration = 0.002;
    let r2 = flexkin_sim::simulate(&Config::Hub(c)).unwrap();
    let (csv1, json1) = write_record(&r1, &dir.join("one"), "simulation").unwrap();
    let (csv2, _) = write_record(&r2, &dir.join("two"), "simulation").unwrap();
    check_pair(&csv1, &json1).unwrap();
    std::fs::copy(&csv2, &csv1).unwrap();
    assert!(
        matches!(check_pair(&csv1, &json1), Err(SimError::Parse(m)) if m.contains("does not belong"))
    );
    assert!(matches!(
        write_record(&r1, &dir, "../escape"),
        Err(SimError::InvalidConfig { field, .. }) if field == "stem"
    ));
    let missing = dir.join("nowhere").join("x.toml");
    let e = Config::from_path(&missing).unwrap_err();
    assert!(e.to_string().contains(missing.to_str().unwrap()), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
