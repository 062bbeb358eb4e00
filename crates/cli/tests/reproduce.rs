//! `impadm reproduce --quick`: every section is present, every image it references exists and is
//! a valid PNG/SVG, every claim has a measured value, and the page is self-contained.

use std::path::Path;
use std::process::Command;

#[test]
fn quick_report_is_complete_and_self_contained() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let o = Command::new(env!("CARGO_BIN_EXE_impadm"))
        .args(["reproduce", "--quick", "-q", "--out"])
        .arg(&out)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "reproduce failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let sections = report["sections"].as_array().unwrap();
    let ids: Vec<&str> = sections.iter().map(|s| s["id"].as_str().unwrap()).collect();
    for want in [
        "fixed",
        "trained",
        "varying",
        "robustness",
        "specialised",
        "profiles",
    ] {
        assert!(ids.contains(&want), "section {want} missing: {ids:?}");
        assert!(
            html.contains(&format!("id=\"{want}\"")),
            "section {want} not in the HTML"
        );
    }
    let mut images = 0;
    for s in sections {
        for f in s["figures"].as_array().unwrap() {
            for (key, magic) in [("png", &b"\x89PNG\r\n\x1a\n"[..]), ("svg", &b"<svg"[..])] {
                let rel = f[key].as_str().unwrap();
                assert!(
                    !rel.starts_with('/') && !rel.contains("://"),
                    "not relative: {rel}"
                );
                let bytes = std::fs::read(out.join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"));
                assert!(bytes.starts_with(magic), "{rel} is not a valid {key}");
                images += 1;
            }
            assert!(html.contains(&format!("src=\"{}\"", f["svg"].as_str().unwrap())));
        }
        let claims = s["claims"].as_array().unwrap();
        assert!(!claims.is_empty(), "section {} has no claims", s["id"]);
        for c in claims {
            let m = c["measured"].as_str().unwrap();
            assert!(
                !m.trim().is_empty() && m.chars().any(|ch| ch.is_ascii_digit()),
                "claim without a measured number: {c}"
            );
            assert!(c["holds"].is_boolean());
        }
    }
    assert!(images >= 40, "only {images} images");
    assert!(
        !html.contains("http://") && !html.contains("https://") && !html.contains("<script"),
        "the page must not fetch anything"
    );
}
