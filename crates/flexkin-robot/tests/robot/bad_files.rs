//! One bad file per class of mistake: each gives one error that names the key and its line and
//! column. Expected positions are found here by searching the bad text, not taken from the
//! parser.

use flexkin_robot::{ErrorKind, Robot, RobotError};

use crate::PAPER;

/// 1-based (line, column in characters) of the first occurrence of `needle` at or after the
/// first occurrence of `after`.
fn pos_of(text: &str, after: &str, needle: &str) -> (usize, usize) {
    let start = text.find(after).expect("anchor in text");
    let at = start + text[start..].find(needle).expect("needle in text");
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before[before.rfind('\n').map_or(0, |i| i + 1)..]
        .chars()
        .count()
        + 1;
    (line, col)
}

fn error(text: &str) -> RobotError {
    let e = Robot::from_toml_str(text, "bad.toml").expect_err("the bad file must be refused");
    eprintln!("{e}");
    e
}

#[track_caller]
fn assert_error(e: &RobotError, kind: ErrorKind, key: &str, at: (usize, usize), says: &str) {
    assert_eq!(e.kind(), Some(kind), "{e}");
    assert_eq!(e.key(), Some(key), "{e}");
    assert_eq!(e.position(), Some(at), "{e}");
    let shown = e.to_string();
    assert!(
        shown.starts_with(&format!("bad.toml:{}:{}: {key}: ", at.0, at.1)),
        "{shown}"
    );
    assert!(shown.contains(says), "{shown} lacks {says:?}");
}

#[test]
fn unknown_key() {
    let bad = PAPER.replace("thickness = 0.003", "thicknes = 0.003");
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::UnknownKey,
        "link.thicknes",
        pos_of(&bad, "[link]", "thicknes"),
        "unknown field `thicknes`",
    );
    // In an array of tables too: the path carries the index.
    let bad = PAPER.replacen("direction = 1\n", "direction = 1\nsign = 1\n", 5);
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::UnknownKey,
        "channels[0].sign",
        pos_of(&bad, "sign = 1", "sign"),
        "unknown field `sign`",
    );
}

#[test]
fn wrong_type() {
    let bad = PAPER.replace("thickness = 0.003", "thickness = \"3 mm\"");
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::WrongType,
        "link.thickness",
        pos_of(&bad, "[link]", "\"3 mm\""),
        "invalid type",
    );
    // An integer key given a float.
    let bad = PAPER.replace("modes = 2", "modes = 2.5");
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::WrongType,
        "sensor.modes",
        pos_of(&bad, "[sensor]", "2.5"),
        "invalid type",
    );
}

#[test]
fn missing_key() {
    // The third channel loses its resolution: the error points at that channel's table.
    let third = PAPER.match_indices("[[channels]]").nth(2).unwrap().0;
    let (head, tail) = PAPER.split_at(third);
    let bad = format!(
        "{head}{}",
        tail.replacen("counts_per_rev = 1048576   # 2^20\n", "", 1)
    );
    let e = error(&bad);
    assert_eq!(e.kind(), Some(ErrorKind::MissingKey), "{e}");
    assert_eq!(e.key(), Some("channels[2].counts_per_rev"), "{e}");
    let (line, _) = e.position().unwrap();
    let header = pos_of(&bad, &bad[third..], "[[channels]]").0;
    // The table that lacks it: its `[[channels]]` header.
    assert_eq!(line, header, "{e}");
    assert!(
        e.to_string().contains("missing field `counts_per_rev`"),
        "{e}"
    );
    // A missing top-level table.
    let start = PAPER.find("[masses]").unwrap();
    let end = PAPER.find("[sensor]").unwrap();
    let bad = format!("{}{}", &PAPER[..start], &PAPER[end..]);
    let e = error(&bad);
    assert_eq!(e.kind(), Some(ErrorKind::MissingKey), "{e}");
    assert_eq!(e.key(), Some("masses"), "{e}");
    // A missing half of the section: found by the validation, placed at the link table.
    let bad = PAPER.replace("density = 2740.0", "");
    let e = error(&bad);
    // The key of the table that lacks it: `link` in `[link]`.
    assert_error(
        &e,
        ErrorKind::MissingKey,
        "link.density",
        pos_of(&bad, "[link]", "link"),
        "the section needs",
    );
}

#[test]
fn non_physical_value() {
    let bad = PAPER.replace("thickness = 0.003", "thickness = -0.003");
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "link.thickness",
        pos_of(&bad, "[link]", "thickness"),
        "must be finite and > 0 m (got -0.003)",
    );
    let bad = PAPER.replace("youngs_modulus = 71.0e9", "youngs_modulus = nan");
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "link.youngs_modulus",
        pos_of(&bad, "[link]", "youngs_modulus"),
        "got NaN",
    );
    // An encoder of one count per revolution.
    let bad = PAPER.replacen("counts_per_rev = 1048576", "counts_per_rev = 1", 2);
    let e = error(&bad);
    let second = bad.match_indices("[[channels]]").nth(1).unwrap().0;
    assert_error(
        &e,
        ErrorKind::Invalid,
        "channels[0].counts_per_rev",
        pos_of(&bad, "[[channels]]", "counts_per_rev"),
        "must be ≥ 2 (got 1)",
    );
    assert!(second > 0);
    let bad = PAPER.replacen("direction = 1", "direction = 2", 1);
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "channels[0].direction",
        pos_of(&bad, "[[channels]]", "direction"),
        "must be 1 or -1",
    );
    let bad = PAPER.replace(
        "arrangement = \"platform-and-elbow\"",
        "arrangement = \"F\"",
    );
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "sensor.arrangement",
        pos_of(&bad, "[sensor]", "arrangement"),
        "unknown arrangement \"F\"",
    );
    // A platform-IMU arrangement is known but not describable in a robot file yet.
    let bad = PAPER.replace(
        "arrangement = \"platform-and-elbow\"",
        "arrangement = \"E\"",
    );
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "sensor.arrangement",
        pos_of(&bad, "[sensor]", "arrangement"),
        "reads a platform IMU, which robot files do not describe yet",
    );
}

#[test]
fn unreachable_or_inconsistent_geometry() {
    // A lower link too short to reach the axis: 0.100 + 0.150 − 0.040 = 0.21 m > 0.2 m.
    let bad = PAPER.replace("length = 0.400", "length = 0.200");
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Inconsistent,
        "link.length",
        pos_of(&bad, "[link]", "length"),
        "does not assemble",
    );
    assert!(e.to_string().contains("0.210000 m"), "{e}");
    // Two arms in one plane.
    let bad = PAPER.replace(
        "beta = [0.0, 2.0943951023931953, 4.1887902047863905]",
        "beta = [0.0, 0.0, 4.1887902047863905]",
    );
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Inconsistent,
        "geometry.beta",
        pos_of(&bad, "[geometry]", "beta"),
        "same angle",
    );
    // Two modes from one platform encoder per link (arrangement A).
    let bad = PAPER.replace(
        "arrangement = \"platform-and-elbow\"",
        "arrangement = \"A\"",
    );
    let e = error(&bad);
    // (The sensor is checked before the channels, so the error names the modes, not the elbow
    // channels A does not read.)
    assert_error(
        &e,
        ErrorKind::Inconsistent,
        "sensor.modes",
        pos_of(&bad, "[sensor]", "modes"),
        "platform-joint",
    );
    // The section and EI both given.
    let bad = PAPER.replace("density = 2740.0", "density = 2740.0\nei = 2.4");
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Inconsistent,
        "link.ei",
        pos_of(&bad, "[link]", "ei ="),
        "not both",
    );
    // A channel the arrangement does not read, and a joint read twice.
    let bad = PAPER.replace(
        "reading = \"elbow\"\nlink = 1",
        "reading = \"tip_slope\"\nlink = 1",
    );
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Inconsistent,
        "channels[6].reading",
        pos_of(&bad, "q_na1", "reading"),
        "does not read the tip_slope angle",
    );
    let bad = PAPER.replace(
        "reading = \"elbow\"\nlink = 2",
        "reading = \"elbow\"\nlink = 1",
    );
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Inconsistent,
        "channels[7]",
        pos_of(&bad, "[[channels]]\nname = \"q_na2\"", "[[channels]]"),
        "same joint as channels[6]",
    );
}

#[test]
fn syntax_error() {
    let bad = PAPER.replace("width = 0.015", "width = 0.015 0.016");
    let e = error(&bad);
    assert_eq!(e.kind(), Some(ErrorKind::Syntax), "{e}");
    let (line, col) = e.position().unwrap();
    let (want_line, value_col) = pos_of(&bad, "[link]", "0.015 0.016");
    assert_eq!(line, want_line, "{e}");
    // Somewhere on the offending value.
    assert!(col >= value_col && col <= value_col + 12, "{e}");
    assert!(
        e.to_string()
            .starts_with(&format!("bad.toml:{line}:{col}: ")),
        "{e}"
    );
    let bad = PAPER.replace("[masses]", "[masses");
    let e = error(&bad);
    assert_eq!(e.kind(), Some(ErrorKind::Syntax), "{e}");
    assert_eq!(
        e.position().unwrap().0,
        pos_of(&bad, "", "[masses").0,
        "{e}"
    );
}

#[test]
fn wrong_schema_is_named() {
    let bad = PAPER.replace(
        "schema = \"flexkin.robot/1\"",
        "schema = \"flexkin.robot/2\"",
    );
    let e = error(&bad);
    assert_error(
        &e,
        ErrorKind::Invalid,
        "schema",
        pos_of(&bad, "", "schema ="),
        "must be \"flexkin.robot/1\"",
    );
}

/// Found by a bad-input probe: `robot check` passed channels named `t` (the log's time
/// column), `q,a2` (a comma, which splits a log cell) and ` q_a2` (spaces, which the log reader
/// trims), none of which any log header can match. Each is refused, naming the key.
#[test]
fn a_channel_name_no_log_header_can_match_is_refused() {
    for (name, says) in [
        ("t", "the log's time column"),
        ("q,a2", "comma"),
        (" q_a2", "spaces"),
        ("q_a2 ", "spaces"),
    ] {
        let bad = PAPER.replacen("name = \"q_a2\"", &format!("name = {name:?}"), 1);
        assert_ne!(bad, PAPER, "the paper file names q_a2");
        let e = error(&bad);
        assert_eq!(e.kind(), Some(ErrorKind::Invalid), "{name:?}: {e}");
        assert_eq!(e.key(), Some("channels[1].name"), "{name:?}: {e}");
        assert!(e.to_string().contains(says), "{name:?}: {e}");
    }
}
