//! `impadm stability` end to end: outputs, their agreement with the core's grid, independence of
//! the thread count, and bad configs that fail cleanly (non-zero exit, the key and value named,
//! nothing written).

use impadm::stability::{Duties, arm_rho_grid, rho_grid};
use impadm_scenario::Setup;
use impadm_scenario::stability::load_stability_file;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn impadm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_impadm"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

const MASS: &str = r#"
title = "tiny mass grid"
[setup]
plant = "mass"
mass = { viscous = 0.0 }
[grid]
stiffness = [10, 3200, 8000]
duty = [0, 0.5, 1]
periods = [0.01, 0.02]
delays = [0, 0.002]
"#;

const ARM: &str = r#"
title = "tiny arm grid"
scenario = "SCENARIOS/fig3_3_arm_ke1400.toml"
[setup]
arm = { viscous = 0.0 }
[grid]
stiffness = [1400, 6000]
duty = [0, 1]
periods = [0.01]
delays = [0.0, 0.001]
"#;

fn write_config(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    let scenarios = repo().join("scenarios");
    std::fs::write(
        &p,
        text.replace("SCENARIOS", &scenarios.display().to_string()),
    )
    .unwrap();
    p
}

fn run(config: &Path, out: &Path, extra: &[&str]) -> Output {
    impadm()
        .arg("stability")
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

/// `rho.csv` parsed: header and rows of numbers.
fn read_csv(dir: &Path) -> (String, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("rho.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn mass_grid_writes_every_output_and_matches_the_core_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "mass.toml", MASS);
    let out = tmp.path().join("out");
    let o = run(&cfg, &out, &["-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stdout.is_empty(), "-q printed {:?}", o.stdout);
    let mut want = vec![
        ".impadm-output".to_string(), // impadm's marker: the folder may be replaced
        "max_stable_duty.png".into(),
        "max_stable_duty.svg".into(),
        "rho.csv".into(),
        "stability.resolved.toml".into(),
        "summary.json".into(),
    ];
    for p in ["10", "20"] {
        for d in ["0", "2"] {
            for ext in ["png", "svg"] {
                want.push(format!("rho_period{p}ms_delay{d}ms.{ext}"));
            }
        }
    }
    want.sort();
    assert_eq!(files(&out), want);
    let png = std::fs::read(out.join("rho_period20ms_delay2ms.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(out.join("max_stable_duty.svg")).unwrap();
    assert!(svg.starts_with("<svg"));
    // The header and every value, against the core's grid on the same setup.
    let (header, rows) = read_csv(&out);
    assert_eq!(header, "period,delay,stiffness,duty,rho,rho_eq46");
    let config = load_stability_file(&cfg).unwrap();
    let Setup::Mass(setup) = &config.setup else {
        panic!("not the mass")
    };
    let core = rho_grid(
        setup,
        &[10.0, 3200.0, 8000.0],
        Duties::List(&[0.0, 0.5, 1.0]),
        &[0.01, 0.02],
        &[0.0, 0.002],
    )
    .unwrap();
    assert_eq!(rows.len(), core.len());
    for (r, c) in rows.iter().zip(&core) {
        let want = [
            c.period,
            c.delay,
            c.stiffness,
            c.duty,
            c.rho_exact,
            c.rho_eq46,
        ];
        assert!(
            r.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{r:?} vs {want:?}"
        );
    }
    // The summary's limits follow from the rows: at δ = 20 ms, T_d = 2 ms, 8000 N/m the
    // exact map is stable at n = 0 and unstable at n = 0.5 (ρ = 1.0675 at n = 0.6 in
    // docs/stability.md), so the largest stable listed duty is 0.
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["points"], 36);
    let map = s["maps"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["period"] == 0.02 && m["delay"] == 0.002)
        .unwrap();
    assert_eq!(map["max_stable_duty"][2]["stiffness"], 8000.0);
    assert_eq!(map["max_stable_duty"][2]["duty"], 0.0);
    // The resolved config runs again to the same bytes.
    let again = tmp.path().join("again");
    let o = run(&out.join("stability.resolved.toml"), &again, &["-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(out.join("rho.csv")).unwrap(),
        std::fs::read(again.join("rho.csv")).unwrap()
    );
}

#[test]
fn one_and_two_threads_write_identical_files() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "mass.toml", MASS);
    let (a, b) = (tmp.path().join("one"), tmp.path().join("two"));
    for (dir, n) in [(&a, "1"), (&b, "2")] {
        let o = run(&cfg, dir, &["-q", "--threads", n]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(files(&a), files(&b));
    for f in files(&a) {
        assert!(
            std::fs::read(a.join(&f)).unwrap() == std::fs::read(b.join(&f)).unwrap(),
            "{f} differs between 1 and 2 threads"
        );
    }
}

#[test]
fn arm_grid_matches_the_core_and_reports_the_linearisation_point() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "arm.toml", ARM);
    let out = tmp.path().join("out");
    let o = run(&cfg, &out, &["--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("maps/s") && stdout.contains("wrote"),
        "{stdout}"
    );
    let (header, rows) = read_csv(&out);
    assert_eq!(
        header,
        "period,delay,stiffness,duty,rho,normal_offset,tangential_offset,fixed_point_residual,converged"
    );
    assert!(rows.iter().all(|r| r[8].to_bits() == 1.0f64.to_bits()));
    let config = load_stability_file(&cfg).unwrap();
    let Setup::Arm(setup) = &config.setup else {
        panic!("not the arm")
    };
    // The scenario's friction is overridden, its controller and stiffness replaced.
    assert_eq!(setup.friction.viscous.to_bits(), 0.0f64.to_bits());
    let core = arm_rho_grid(
        setup,
        &[1400.0, 6000.0],
        Duties::List(&[0.0, 1.0]),
        &[0.01],
        &[0.0, 0.001],
    )
    .unwrap();
    assert_eq!(rows.len(), core.len());
    for (r, c) in rows.iter().zip(&core) {
        let want = [
            c.period,
            c.delay,
            c.stiffness,
            c.duty,
            c.rho,
            c.normal_offset,
            c.tangential_offset,
            c.residual,
        ];
        assert!(
            r.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()),
            "{r:?} vs {want:?}"
        );
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["plant"], "arm");
    assert_eq!(s["linearisation"]["not_converged"], 0);
    // The gravity-compensation error moves the steady state off the contact point, by less
    // than 2 cm.
    let t = s["linearisation"]["max_abs_tangential_offset"]
        .as_f64()
        .unwrap();
    assert!(t > 1e-3 && t < 2e-2, "{t}");
}

/// Runs a bad config: must fail, name `needles` on stderr and leave no output folder.
fn rejects(name: &str, text: &str, needles: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = write_config(tmp.path(), "bad.toml", text);
    let out = tmp.path().join("out");
    let o = run(&cfg, &out, &["-q"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{name}: accepted");
    for n in needles {
        assert!(err.contains(n), "{name}: stderr lacks {n:?}:\n{err}");
    }
    assert!(!out.exists(), "{name}: left {out:?} behind");
}

#[test]
fn bad_configs_fail_naming_the_key_and_value_and_write_nothing() {
    let grid = "[grid]\nstiffness = [10, 3200]\nperiods = [0.02]\ndelays = [0.002]\n";
    rejects(
        "unknown key",
        &format!("[setup]\nplant = \"mass\"\n{grid}colour = \"red\"\n"),
        &["grid.colour", "unknown field"],
    );
    rejects(
        "unknown plant key",
        &format!("[setup]\nplant = \"mass\"\nmass = {{ viscuous = 0 }}\n{grid}"),
        &["setup.mass.viscuous", "unknown field"],
    );
    rejects(
        "negative stiffness",
        "[setup]\nplant = \"mass\"\n[grid]\nstiffness = [-5, 10]\n",
        &["grid.stiffness[0] = -5", ">= 0"],
    );
    rejects(
        "period not a multiple of T",
        "[setup]\nplant = \"mass\"\n[grid]\nstiffness = [10]\nperiods = [0.01, 0.0155]\n",
        &["grid.periods[1] = 0.0155", "whole multiple", "0.001"],
    );
    rejects(
        "stiffness not increasing",
        "[grid]\nstiffness = [3200, 10]\n",
        &["grid.stiffness[1] = 10", "greater than"],
    );
    rejects(
        "duty outside [0, 1]",
        "[grid]\nstiffness = [10]\nduty = [0, 1.5]\n",
        &["grid.duty[1] = 1.5", "[0, 1]"],
    );
    rejects(
        "negative delay",
        "[grid]\nstiffness = [10]\ndelays = [0, -0.001]\n",
        &["grid.delays[1] = -0.001"],
    );
    rejects(
        "controller in setup",
        &format!("[setup]\ncontroller = {{ duty = 0.5 }}\n{grid}"),
        &["setup.controller", "[grid]"],
    );
    rejects(
        "stiffness in setup",
        &format!("[setup]\nenvironment = {{ stiffness = 10 }}\n{grid}"),
        &["setup.environment.stiffness"],
    );
    rejects(
        "invalid plant value",
        &format!("[setup]\nplant = \"mass\"\nmass = {{ mass = -1 }}\n{grid}"),
        &["setup.mass.mass = -1"],
    );
    rejects(
        "linearisation for the mass",
        &format!("{grid}[linearisation]\nrel_step = 1e-6\n"),
        &["linearisation", "arm"],
    );
    rejects("no grid", "[setup]\nplant = \"mass\"\n", &["grid"]);
    rejects(
        "missing scenario file",
        &format!("scenario = \"nope.toml\"\n{grid}"),
        &["scenario", "nope.toml"],
    );
}

#[test]
fn missing_config_fails() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = run(&tmp.path().join("absent.toml"), &out, &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("absent.toml"));
    assert!(!out.exists());
}

#[test]
fn help_explains_every_flag() {
    let o = impadm().args(["stability", "--help"]).output().unwrap();
    assert!(o.status.success());
    let h = String::from_utf8_lossy(&o.stdout);
    for flag in [
        "--out",
        "--threads",
        "--quiet",
        "CONFIG",
        "rho.csv",
        "summary.json",
    ] {
        assert!(h.contains(flag), "--help lacks {flag}:\n{h}");
    }
}

#[test]
fn shipped_configs_load() {
    for name in ["stability_mass.toml", "stability_arm.toml"] {
        let c = load_stability_file(&repo().join("configs").join(name))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(c.points() > 10_000, "{name}: {} points", c.points());
    }
}

/// Issue 11 item 7: an arm point whose fixed-point iteration did not converge was counted
/// stable when its `ρ` was below 1, and rho.csv did not say which points had not converged.
#[test]
fn an_unconverged_arm_point_is_not_stable_and_is_flagged() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!("{ARM}[linearisation]\nmax_iterations = 1\ntolerance = 1e-300\n");
    let cfg = write_config(tmp.path(), "arm.toml", &text);
    let out = tmp.path().join("out");
    let o = run(&cfg, &out, &["-q"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (header, rows) = read_csv(&out);
    assert!(header.ends_with(",converged"), "{header}");
    assert!(
        rows.iter().all(|r| r[8].to_bits() == 0.0f64.to_bits()),
        "{rows:?}"
    );
    assert!(
        rows.iter().any(|r| r[4] < 1.0),
        "no point has rho < 1: {rows:?}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["linearisation"]["not_converged"], rows.len());
    assert_eq!(s["stable_points"], 0, "{s}");
    for m in s["maps"].as_array().unwrap() {
        assert_eq!(m["stable_points"], 0, "{m}");
        assert!(
            m["max_stable_duty"]
                .as_array()
                .unwrap()
                .iter()
                .all(|d| d["duty"].is_null())
        );
    }
}
