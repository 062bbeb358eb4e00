//! The README's short scenario gives the number its table and its comment state (issue 14: the
//! scenario ran at the default seed 0 and gave 1.235e-6 where the table, at seed 1, says
//! 1.18e-6).

use std::path::Path;
use std::process::Command;

#[test]
fn the_readme_scenario_gives_the_readme_table_number() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    let after = readme
        .split_once("A scenario of a few lines is a complete experiment")
        .expect("the README's scenario paragraph")
        .1;
    let toml = after
        .split_once("```toml\n")
        .and_then(|(_, r)| r.split_once("```"))
        .expect("a toml block")
        .0;
    assert!(toml.contains("stiffness = 1300") && toml.contains("duty = 0.6"));
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("my.toml");
    std::fs::write(&file, toml).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_impadm"))
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(tmp.path().join("my"))
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("my/summary.json")).unwrap())
            .unwrap();
    let j = summary["runs"][0]["cost"].as_f64().expect("a cost");
    // The table's row at 1300 N/m: the best hybrid on n ∈ {0.2, …, 0.8} is n = 0.6.
    let row = readme
        .lines()
        .find(|l| l.starts_with("| 1300 |"))
        .expect("the table's 1300 N/m row");
    let best = row.split('|').nth(4).unwrap().trim();
    assert_eq!(
        best,
        format!("{j:.2e} (n = 0.6)"),
        "README table vs its scenario"
    );
    // The comment beside the command.
    assert!(
        after.contains(&format!("J = {j:.4e} m² s")),
        "README comment vs its scenario: J = {j:.4e}"
    );
}
