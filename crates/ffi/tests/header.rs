//! `include/impadm.h` is what cbindgen generates from the source today. Refresh it with
//! `IMPADM_BLESS=1 cargo test -p impadm-ffi --test header` (then commit it).

use std::path::Path;

#[test]
fn the_checked_in_header_is_current() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut generated = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(dir.join("src/lib.rs"))
        .generate()
        .expect("cbindgen parses the crate")
        .write(&mut generated);
    let generated = String::from_utf8(generated).expect("UTF-8 header");
    let path = dir.join("include/impadm.h");
    if std::env::var_os("IMPADM_BLESS").is_some() {
        std::fs::write(&path, &generated).expect("write include/impadm.h");
        return;
    }
    let checked_in = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        checked_in == generated,
        "crates/ffi/include/impadm.h is stale (the C ABI changed): refresh it with\n  \
         IMPADM_BLESS=1 cargo test -p impadm-ffi --test header\nand commit it"
    );
    // The opaque handle stays opaque and every entry point is declared.
    assert!(generated.contains("typedef struct impadm_controller impadm_controller;"));
    for f in [
        "impadm_mass_update",
        "impadm_arm_update",
        "impadm_last_error_message",
    ] {
        assert!(generated.contains(&format!(" {f}(")), "{f} missing");
    }
}
