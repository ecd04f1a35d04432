//! Acceptance 6: bad configs are rejected before simulating, naming the field.
use flexkin_sim::{Config, SimError, simulate};

fn field_of(toml: &str) -> String {
    match Config::from_toml_str(toml).and_then(|c| simulate(&c).map(|_| ())) {
        Err(SimError::InvalidConfig { field, .. }) => field,
        Err(SimError::Parse(m)) => format!("parse: {m}"),
        Err(SimError::Unreachable(m)) => format!("unreachable: {m}"),
        Err(e) => format!("other: {e}"),
        Ok(()) => "accepted".into(),
    }
}

#[test]
fn bad_values_name_their_field() {
    assert_eq!(
        field_of("scenario = \"cantilever\"\n[link]\nyoungs_modulus = -1.0\n"),
        "link.youngs_modulus"
    );
    assert_eq!(field_of("scenario = \"hub\"\nsegments = 0\n"), "segments");
    assert_eq!(field_of("scenario = \"hub\"\ndt = 0.0\n"), "dt");
    assert_eq!(field_of("scenario = \"hub\"\ndt = -1e-4\n"), "dt");
    assert_eq!(
        field_of("scenario = \"delta\"\ndamping_ratio = -0.1\n"),
        "damping_ratio"
    );
    assert_eq!(
        field_of("scenario = \"cantilever\"\nsample_rate = 3000.0\ndt = 1e-3\n"),
        "sample_rate"
    );
    assert_eq!(
        field_of("scenario = \"cantilever\"\n[link]\nplatens = 3\n"),
        "link.platens"
    );
    assert_eq!(
        field_of("scenario = \"delta\"\n[geometry]\nplatform_mass = 0.0\n"),
        "geometry.platform_mass"
    );
}

#[test]
fn unknown_keys_are_rejected_with_their_name() {
    let f = field_of("scenario = \"hub\"\nhub_radus = 0.1\n");
    assert!(f.starts_with("parse") && f.contains("hub_radus"), "{f}");
    let f = field_of("scenario = \"delta\"\n[geometry]\nbase_radiuss = 0.1\n");
    assert!(f.starts_with("parse") && f.contains("base_radiuss"), "{f}");
    let f = field_of("scenario = \"rocket\"\n");
    assert!(f.starts_with("parse"), "{f}");
    let j = Config::from_json_str(r#"{"scenario": "hub", "gravty": true}"#);
    assert!(matches!(j, Err(SimError::Parse(m)) if m.contains("gravty")));
}

#[test]
fn unreachable_initial_pose_is_rejected() {
    // lower arms too short to reach a common platform point
    let f = field_of("scenario = \"delta\"\n[link]\nlength = 0.05\n");
    assert!(f.starts_with("unreachable"), "{f}");
    let f = field_of(
        "scenario = \"delta\"\n[[motors]]\ntype = \"constant\"\nangle = 0.0\n[[motors]]\ntype = \"constant\"\nangle = 0.0\n[[motors]]\ntype = \"constant\"\nangle = 3.0\n[link]\nlength = 0.2\n",
    );
    assert!(f.starts_with("unreachable"), "{f}");
}

#[test]
fn errors_display_the_field() {
    let e = Config::from_toml_str("scenario = \"hub\"\nsegments = 0\n")
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("`segments`"), "{e}");
}
