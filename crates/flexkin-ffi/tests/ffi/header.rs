//! `include/flexkin.h` is what cbindgen generates from the sources now: a stale header fails
//! here (regenerate with `FLEXKIN_BLESS=1`).

use std::path::Path;

#[test]
fn header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let bindings = cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let fresh = String::from_utf8(fresh).unwrap();
    let path = dir.join("include/flexkin.h");
    if std::env::var_os("FLEXKIN_BLESS").is_some() {
        std::fs::write(&path, &fresh).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "include/flexkin.h is stale: regenerate with FLEXKIN_BLESS=1 cargo test -p flexkin-ffi --test ffi header_is_current"
    );
}
