//! `impadm simulate` end to end: outputs, overrides, and bad input that fails cleanly.

use std::path::{Path, PathBuf};
use std::process::Command;

fn impadm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_impadm"))
}

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn writes_trace_summary_resolved_scenario_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("fig");
    let st = impadm()
        .arg("simulate")
        .arg(scenarios().join("fig2_11_mass_ke1300.toml"))
        .arg("--out")
        .arg(&out)
        .arg("-q")
        .status()
        .unwrap();
    assert!(st.success());
    let s = summary(&out);
    let runs = s["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 6);
    for r in runs {
        assert!(r["stable"].as_bool().unwrap(), "{r}");
        let j = r["cost"].as_f64().unwrap();
        assert!(j > 0.0 && j < 1e-4, "{r}");
    }
    let png = std::fs::read(out.join("error.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        std::fs::read_to_string(out.join("error.svg"))
            .unwrap()
            .starts_with("<svg")
    );
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "run,t,x,x_ref,error,x_cmd,v,command,force,force_measured,duty,phase"
    );
    assert_eq!(csv.lines().count(), 1 + 6 * 1001);
    // The resolved scenario runs again to the same costs.
    let again = tmp.path().join("again");
    let st = impadm()
        .arg("simulate")
        .arg(out.join("scenario.resolved.toml"))
        .arg("--out")
        .arg(&again)
        .arg("-q")
        .status()
        .unwrap();
    assert!(st.success());
    assert_eq!(summary(&again)["runs"], s["runs"]);
    // No staging folder is left behind, inside or beside: only impadm's marker is hidden.
    assert_eq!(hidden(&out), vec![".impadm-output"]);
    assert!(hidden(tmp.path()).is_empty(), "{:?}", hidden(tmp.path()));
}

/// The hidden entries of a folder.
fn hidden(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    v.sort();
    v
}

fn simulate(args: &[&std::ffi::OsStr]) -> std::process::Output {
    impadm().arg("simulate").args(args).output().unwrap()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Issue 11 item 4a: an arm run's joints.png stayed beside the mass results written after it.
/// The new output replaces the folder as a whole, and says so.
#[test]
fn an_earlier_runs_files_do_not_survive_beside_a_new_one() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let arm = scenarios().join("fig3_2_arm_ke10.toml");
    let o = simulate(&[
        arm.as_os_str(),
        "--set".as_ref(),
        "duration=0.2".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("joints.png").is_file());
    let mass = scenarios().join("fig2_11_mass_ke1300.toml");
    let o = simulate(&[mass.as_os_str(), "--out".as_ref(), out.as_os_str()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !out.join("joints.png").exists() && !out.join("joints.svg").exists(),
        "the arm's joint plot survived the mass run"
    );
    assert!(out.join("error.png").is_file());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!(
            "replaced the earlier output in {} (impadm simulate,",
            out.display()
        )),
        "{stdout}"
    );
    assert_eq!(hidden(tmp.path()), Vec::<String>::new());
}

/// Issue 11 item 4c: a user's folder `trace.csv/` inside the output folder was deleted
/// recursively without a word. A folder impadm did not write is refused and left as it was.
#[test]
fn a_folder_impadm_did_not_write_is_refused_and_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let mass = scenarios().join("fig2_11_mass_ke1300.toml");
    let out = tmp.path().join("out");
    std::fs::create_dir_all(out.join("trace.csv")).unwrap();
    std::fs::write(out.join("trace.csv/notes.txt"), "mine").unwrap();
    let o = simulate(&[
        mass.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(!o.status.success(), "the user's folder was replaced");
    let e = stderr(&o);
    assert!(
        e.contains(&out.join("trace.csv").display().to_string()) && e.contains("--out"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    assert_eq!(
        std::fs::read_to_string(out.join("trace.csv/notes.txt")).unwrap(),
        "mine"
    );
    // Nor is a folder of the user's own files, nor a file the user added to impadm's output.
    let mine = tmp.path().join("mine");
    std::fs::create_dir(&mine).unwrap();
    std::fs::write(mine.join("thesis.tex"), "mine").unwrap();
    let o = simulate(&[
        mass.as_os_str(),
        "--out".as_ref(),
        mine.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains(&mine.join("thesis.tex").display().to_string()));
    assert!(mine.join("thesis.tex").is_file() && !mine.join("trace.csv").exists());
    let ours = tmp.path().join("ours");
    let o = simulate(&[
        mass.as_os_str(),
        "--out".as_ref(),
        ours.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(ours.join("notes.txt"), "mine").unwrap();
    let o = simulate(&[
        mass.as_os_str(),
        "--out".as_ref(),
        ours.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains(&ours.join("notes.txt").display().to_string()) && e.contains("did not write"),
        "{e}"
    );
    assert!(ours.join("notes.txt").is_file() && ours.join("trace.csv").is_file());
}

/// Issue 11 item 2, for simulate: an output folder another impadm run holds (its lock file
/// `.<name>.impadm-lock` beside it is locked) is refused, naming it.
#[test]
fn a_folder_in_use_by_another_run_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let lock = std::fs::File::create(tmp.path().join(".out.impadm-lock")).unwrap();
    lock.try_lock().unwrap();
    let mass = scenarios().join("fig2_11_mass_ke1300.toml");
    let o = simulate(&[
        mass.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(!o.status.success(), "ran while the folder was locked");
    let e = stderr(&o);
    assert!(
        e.contains(&format!(
            "{} is in use by another impadm run",
            out.display()
        )),
        "{e}"
    );
    assert!(!out.exists());
    drop(lock);
    let o = simulate(&[
        mass.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(
        o.status.success(),
        "a released lock is free: {}",
        stderr(&o)
    );
}

/// Issue 11 item 5: `simulate a/x.toml b/x.toml` wrote both into one folder, the second
/// silently over the first. Colliding output folders are refused, naming both inputs, before
/// anything runs.
#[test]
fn scenarios_sharing_an_output_folder_are_refused_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(scenarios().join("fig2_11_mass_ke1300.toml")).unwrap();
    let (a, b) = (tmp.path().join("a/x.toml"), tmp.path().join("b/x.toml"));
    for p in [&a, &b] {
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, &text).unwrap();
    }
    let res = tmp.path().join("res");
    let o = simulate(&[
        a.as_os_str(),
        b.as_os_str(),
        "--out".as_ref(),
        res.as_os_str(),
        "-q".as_ref(),
    ]);
    assert!(
        !o.status.success(),
        "both wrote into {}",
        res.join("x").display()
    );
    let e = stderr(&o);
    for needle in [a.display(), b.display(), res.join("x").display()] {
        assert!(e.contains(&needle.to_string()), "{e} lacks {needle}");
    }
    assert!(!res.exists(), "something ran");
    // The default folder (results/<stem>) too.
    let o = impadm()
        .current_dir(tmp.path())
        .args(["simulate", "a/x.toml", "b/x.toml", "-q"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("a/x.toml and b/x.toml"),
        "{}",
        stderr(&o)
    );
    assert!(!tmp.path().join("results").exists());
}

#[test]
fn set_overrides_every_run() {
    let tmp = tempfile::tempdir().unwrap();
    let st = impadm()
        .args([
            "simulate",
            "--set",
            "environment.stiffness=10",
            "--set",
            "sensor.noise=0",
            "-q",
            "--out",
        ])
        .arg(tmp.path())
        .arg(scenarios().join("fig2_11_mass_ke1300.toml"))
        .status()
        .unwrap();
    assert!(st.success());
    let s = summary(tmp.path());
    // MODEL §15 (independent reference values): impedance at 10 N/m, noise off: 2.6156e-4.
    let j = s["runs"][0]["cost"].as_f64().unwrap();
    assert!((j / 2.6156e-4 - 1.0).abs() < 0.01, "impedance J = {j}");
}

fn fails(args: &[&str], scenario_text: Option<&str>, needles: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    if let Some(t) = scenario_text {
        std::fs::write(&file, t).unwrap();
    }
    let out = tmp.path().join("out");
    let o = impadm()
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{args:?} succeeded");
    for n in needles {
        assert!(err.contains(n), "{args:?}: stderr {err:?} lacks {n:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .map(|d| d.map(|e| e.unwrap().file_name()).collect())
        .unwrap_or_default();
    assert!(leftovers.is_empty(), "partial output left: {leftovers:?}");
}

#[test]
fn bad_input_fails_with_the_key_and_value_and_no_output() {
    let good = "plant = \"mass\"\n[controller]\nkind = \"hybrid\"\nduty = 0.5\n[environment]\nstiffness = 100\n";
    fails(&[], None, &["cannot read scenario", "s.toml"]);
    fails(
        &[],
        Some("plant = \"mass\"\n[environment\n"),
        &["invalid TOML", "line 2"],
    );
    fails(
        &["--set", "environment.stiffness=-3"],
        Some(good),
        &["environment.stiffness = -3"],
    );
    fails(
        &["--set", "controller.duty=2"],
        Some(good),
        &["controller.duty = 2", "[0, 1]"],
    );
    fails(&["--set", "controler.duty=0.2"], Some(good), &["controler"]);
    fails(
        &["--set", "controller.period=0.0015"],
        Some(good),
        &["controller.period = 0.0015", "multiple"],
    );
    fails(
        &["--set", "sensor.delay=-1"],
        Some(good),
        &["sensor.delay = -1"],
    );
    fails(
        &["--set", "timing.substeps=0"],
        Some(good),
        &["timing.substeps = 0"],
    );
    fails(
        &["--set", "mass.mass=nan"],
        Some(good),
        &["mass.mass = nan"],
    );
    fails(&["--set", "nokeyvalue"], Some(good), &["KEY=VALUE"]);
}

#[test]
fn help_explains_the_command() {
    let o = impadm().args(["simulate", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success());
    for needle in ["--set", "--out", "summary.json", "trace.csv"] {
        assert!(text.contains(needle), "help lacks {needle}: {text}");
    }
}

/// Issue 11 item 7: summary.json showed the requested duty, not the one the run holds: with
/// `controller.period = T` (one sample a period) the duty is 0 or 1. And a duty given to a
/// pure controller was ignored without a word.
#[test]
fn the_summary_reports_the_effective_duty_and_ignored_keys_are_warned_about() {
    let tmp = tempfile::tempdir().unwrap();
    let scn = tmp.path().join("s.toml");
    std::fs::write(
        &scn,
        r#"
plant = "mass"
duration = 0.05
[environment]
stiffness = 1300
[[runs]]
name = "per_sample"
controller = { kind = "hybrid", duty = 0.6, period = 0.001 }
[[runs]]
name = "on_grid"
controller = { kind = "hybrid", duty = 0.6 }
[[runs]]
name = "rounded"
controller = { kind = "hybrid", duty = 0.62 }
[[runs]]
name = "pure"
controller = { kind = "impedance", duty = 0.3 }
"#,
    )
    .unwrap();
    let out = tmp.path().join("out");
    let o = impadm()
        .arg("simulate")
        .arg(&scn)
        .arg("--out")
        .arg(&out)
        .arg("-q")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("warning") && e.contains("controller.duty = 0.3") && e.contains("\"pure\""),
        "{e}"
    );
    let s = summary(&out);
    let runs = s["runs"].as_array().unwrap();
    assert_eq!(runs[0]["duty"], 1.0, "{}", runs[0]);
    assert_eq!(runs[0]["requested_duty"], 0.6);
    assert_eq!(runs[0]["duty_samples"], serde_json::json!([1, 1]));
    assert_eq!(runs[1]["duty"], 0.6);
    assert!(runs[1].get("requested_duty").is_none(), "{}", runs[1]);
    assert_eq!(runs[1]["duty_samples"], serde_json::json!([12, 20]));
    assert_eq!(runs[2]["duty"], 0.6);
    assert_eq!(runs[2]["requested_duty"], 0.62);
    assert!(runs[3]["duty"].is_null());
}

/// Issue 11 item 7: `duration = 1e-13` ran 0 samples, reported cost 0 and wrote a resolved
/// file (`duration = 0.0`) that did not load again. It is refused, naming the key and value.
#[test]
fn a_run_shorter_than_one_sample_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = impadm()
        .arg("simulate")
        .arg(scenarios().join("fig2_11_mass_ke1300.toml"))
        .args(["--set", "duration=1e-13", "-q", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("duration = 1e-13") && e.contains("one sample"),
        "{e}"
    );
    assert!(!out.exists());
}

#[test]
fn the_summary_reports_what_the_safety_layer_did() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("glitch");
    let o = impadm()
        .arg("simulate")
        .arg(scenarios().join("safety_mass_glitch.toml"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(
        table.contains(
            "safety layer: 1 fault(s) (last: force at 0.4000 s), 1 recovered, 150 fallback"
        ),
        "{table}"
    );
    let s = summary(&out);
    let runs = s["runs"].as_array().unwrap();
    let by = |n: &str| runs.iter().find(|r| r["name"] == n).unwrap();
    // Runs without [safety] guards carry no record; the guarded run says what happened.
    assert!(by("no fault").get("safety").is_none());
    assert!(by("unguarded, NaN burst").get("safety").is_none());
    let g = &by("guarded, NaN burst")["safety"];
    assert_eq!(g["faults"], 1);
    assert_eq!(g["recoveries"], 1);
    assert_eq!(g["fallback_samples"], 150);
    assert_eq!(g["last_fault"]["kind"], "force");
    assert_eq!(g["last_fault"]["time"], 0.4);
}
