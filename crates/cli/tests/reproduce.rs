//! `impadm reproduce --quick`: every section is present, every image it references exists and is
//! a valid PNG/SVG, every claim has a measured value, and the page is self-contained.

use std::path::Path;
use std::process::Command;

#[test]
fn quick_report_is_complete_and_self_contained() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    let report = quick_report(&out, &[]);
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let sections = report["sections"].as_array().unwrap();
    let ids: Vec<&str> = sections.iter().map(|s| s["id"].as_str().unwrap()).collect();
    for want in [
        "fixed",
        "reference",
        "full_duty",
        "averaged",
        "trained",
        "training_studies",
        "estimation",
        "varying",
        "robustness",
        "specialised",
        "profiles",
        "contact",
        "safety",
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
    // Issue 14: the data path showed as `…/crates/cli/../..`; Markdown backticks showed
    // literally; 78 MB of trace CSVs were written by default.
    let data_row = html.split("<th>data</th><td>").nth(1).unwrap();
    let data_row = data_row.split("</td>").next().unwrap();
    assert!(
        !data_row.contains("/..") && !data_row.contains("/./"),
        "data path not normalised: {data_row}"
    );
    assert!(!html.contains('`'), "a literal backtick in the page");
    assert!(html.contains("<code>impadm sweep</code>"));
    let traces = files_named(&out, "trace.csv");
    assert!(traces.is_empty(), "traces without --traces: {traces:?}");
}

/// Every file below `dir` whose name starts with `prefix`.
fn files_named(dir: &Path, prefix: &str) -> Vec<std::path::PathBuf> {
    let mut found = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            found.extend(files_named(&p, prefix));
        } else if p
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with(prefix))
        {
            found.push(p);
        }
    }
    found
}

/// `--traces` keeps every scenario's trace, gzip-compressed, with the header and one row per
/// sample of every run.
#[test]
fn traces_are_kept_compressed_on_request() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    quick_report(&out, &["--only", "fixed", "--traces"]);
    let traces = files_named(&out, "trace.csv");
    assert_eq!(traces.len(), 6, "{traces:?}");
    for t in &traces {
        assert!(
            t.to_string_lossy().ends_with("trace.csv.gz"),
            "{}",
            t.display()
        );
        let mut text = String::new();
        std::io::Read::read_to_string(
            &mut flate2::read::GzDecoder::new(std::fs::File::open(t).unwrap()),
            &mut text,
        )
        .unwrap();
        let mut lines = text.lines();
        assert!(
            lines.next().unwrap().starts_with("run,t,"),
            "{}",
            t.display()
        );
        assert!(lines.count() > 1000, "{}", t.display());
    }
}

/// The "adaptive median J" column of the trained-policy table (over the fresh seeds).
fn adaptive_costs(report: &serde_json::Value) -> Vec<String> {
    let s = report["sections"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["id"] == "trained")
        .expect("a trained section");
    let t = &s["tables"][0];
    let col = t["header"]
        .as_array()
        .unwrap()
        .iter()
        .position(|h| h == "adaptive median J")
        .expect("an adaptive median J column");
    t["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r[col].as_str().unwrap().to_string())
        .collect()
}

fn quick_report(out: &Path, extra: &[&str]) -> serde_json::Value {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let o = Command::new(env!("CARGO_BIN_EXE_impadm"))
        .args(["reproduce", "--quick", "-q", "--out"])
        .arg(out)
        .arg("--data")
        .arg(&data)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "reproduce {extra:?} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap()
}

/// `--retrain` trains new weights (cut short in quick mode), keeps them in the report folder,
/// and the experiments use them: the adaptive policy's costs change.
#[test]
fn retrain_uses_the_newly_trained_weights() {
    let tmp = tempfile::tempdir().unwrap();
    let shipped = quick_report(&tmp.path().join("shipped"), &[]);
    let out = tmp.path().join("retrained");
    let retrained = quick_report(&out, &["--retrain"]);
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for name in [
        "mass",
        "arm",
        "mass_budget",
        "mass_specialised_1600",
        "arm_table_5_4",
    ] {
        let new =
            std::fs::read_to_string(out.join(format!("retrained/weights/{name}/weights.json")))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        let old =
            std::fs::read_to_string(data.join(format!("weights/{name}/weights.json"))).unwrap();
        assert_ne!(new, old, "{name} was not retrained");
        assert!(
            out.join(format!("retrained/weights/{name}/log.csv"))
                .is_file()
        );
    }
    let policies = retrained["provenance"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p[0] == "policies")
        .unwrap()[1]
        .as_str()
        .unwrap()
        .to_string();
    assert!(policies.starts_with("retrained"), "{policies}");
    let (a, b) = (adaptive_costs(&shipped), adaptive_costs(&retrained));
    assert_eq!(a.len(), b.len());
    assert_ne!(a, b, "the retrained policy gave the shipped policy's costs");
}
