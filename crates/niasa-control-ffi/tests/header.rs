//! The checked-in C header is cbindgen's output for the current source.

use std::path::Path;

/// Fails if `include/niasa_control.h` is stale: a function, struct field or doc comment of the
/// C ABI changed without regenerating the header (`NIASA_BLESS=1` rewrites it).
#[test]
fn header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen")
        .write(&mut generated);
    let path = dir.join("include/niasa_control.h");
    if std::env::var_os("NIASA_BLESS").is_some() {
        let tmp = path.with_extension("h.tmp");
        std::fs::write(&tmp, &generated).unwrap();
        std::fs::rename(&tmp, &path).unwrap();
    }
    let checked_in = std::fs::read(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "{} is stale: regenerate with NIASA_BLESS=1 cargo test -p niasa-control-ffi --test header",
        path.display()
    );
}
