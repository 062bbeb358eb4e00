//! What the figures show (issue 14).

use std::path::Path;
use std::process::Command;

fn simulate(scenario: &str, out: &Path) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(scenario);
    let o = Command::new(env!("CARGO_BIN_EXE_impadm"))
        .arg("simulate")
        .arg(&path)
        .arg("--out")
        .arg(out)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(out.join("error.svg")).unwrap()
}

/// The time-varying figures (thesis 6.10–6.15) draw the environment's stiffness k_e(t) they
/// vary; figures at a constant stiffness do not get the panel.
#[test]
fn time_varying_figures_draw_the_stiffness() {
    let tmp = tempfile::tempdir().unwrap();
    let svg = simulate("fig6_10_mass_piecewise.toml", &tmp.path().join("varying"));
    assert!(
        svg.contains("k_e (N/m)") && svg.contains("k_e(t)"),
        "no k_e(t) panel"
    );
    let svg = simulate("fig2_11_mass_ke1300.toml", &tmp.path().join("constant"));
    assert!(
        !svg.contains("k_e (N/m)"),
        "a k_e panel at constant stiffness"
    );
}
