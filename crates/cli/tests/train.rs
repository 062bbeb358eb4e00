//! `impadm train` and `impadm evaluate` end to end, on a small training set so the suite stays
//! quick: outputs and provenance; `--resume` after a stop or a kill ends exactly where an
//! uninterrupted run ends; corrupt and mismatched checkpoints are refused with a clear message;
//! every kind of policy evaluates.

#![allow(clippy::float_cmp)] // F is checked to be exactly the larger reward

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn impadm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_impadm"))
}

/// Two stiffnesses, 0.2 s runs, a GA of 16 for 4 generations, then a refinement of 3.
const SMALL: &str = r#"
title = "small"
plant = "mass"
seed = 5
[training_set]
stiffness = [10, 1610]
duration = 0.2
[bounds]
hidden_lower = [-1500, -100, -10]
hidden_upper = [1500, 100, 10]
[optimizer]
kind = "ga"
population = 16
max_generations = 4
[refine]
[refine.optimizer]
kind = "ga"
population = 12
max_generations = 3
"#;

fn config(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("small.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn train(args: &[&str]) -> std::process::Output {
    let out = impadm().arg("train").args(args).arg("-q").output().unwrap();
    assert!(
        out.status.success(),
        "impadm train {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn train_fails(args: &[&str]) -> String {
    let out = impadm().arg("train").args(args).arg("-q").output().unwrap();
    assert!(!out.status.success(), "impadm train {args:?} succeeded");
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn training_writes_weights_log_plot_checkpoint_and_provenance() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path(), SMALL);
    let out = tmp.path().join("run");
    train(&[s(&cfg), "--out", s(&out)]);
    for f in [
        "weights.json",
        "log.csv",
        "checkpoint.json",
        "config.resolved.toml",
        "evaluation.json",
        "convergence.png",
        "convergence.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let w = json(&out.join("weights.json"));
    assert_eq!(w["format"], "impadm-weights");
    assert_eq!(w["parameters"].as_array().unwrap().len(), 19);
    let p = &w["provenance"];
    assert_eq!(p["seed"], 5);
    assert!(p["optimizer"]["optimizer"]["ga"]["population"] == 16, "{p}");
    assert_eq!(
        p["training_set"]["stiffness"],
        serde_json::json!([10.0, 1610.0])
    );
    assert!(p["fitness"].as_f64().unwrap() > 0.0);
    assert!(p["evaluations"].as_u64().unwrap() > 16);
    assert!(p["wall_time_s"].as_f64().is_some() && p["date"].as_str().is_some());
    // Both stages are in the log: 5 rows of the first (generations 0…4), 4 of the second.
    let log = std::fs::read_to_string(out.join("log.csv")).unwrap();
    let stages: Vec<&str> = log.lines().skip(1).map(|l| &l[..1]).collect();
    assert_eq!(
        stages,
        ["0", "0", "0", "0", "0", "1", "1", "1", "1"],
        "{log}"
    );
    // The recorded F is the one `impadm evaluate` finds for the weights file.
    let report = tmp.path().join("eval.json");
    let st = impadm()
        .args([
            "evaluate",
            s(&out.join("weights.json")),
            "--config",
            s(&cfg),
            "-q",
            "--out",
            s(&report),
        ])
        .status()
        .unwrap();
    assert!(st.success());
    assert_eq!(json(&report)["F"], p["fitness"]);
    // A folder that holds a training is not overwritten.
    let e = train_fails(&[s(&cfg), "--out", s(&out)]);
    assert!(
        e.contains("already holds a training checkpoint") && e.contains("--resume"),
        "{e}"
    );
}

#[test]
fn resume_after_a_stop_ends_where_an_uninterrupted_run_ends_on_any_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path(), SMALL);
    let whole = tmp.path().join("whole");
    train(&[s(&cfg), "--out", s(&whole), "--threads", "2"]);
    // Stop after 3 generations, then after 3 more (across the stage boundary), then finish,
    // on one thread.
    let parts = tmp.path().join("parts");
    train(&[
        s(&cfg),
        "--out",
        s(&parts),
        "--stop-after",
        "3",
        "--threads",
        "1",
    ]);
    assert!(!parts.join("weights.json").exists());
    train(&["--resume", s(&parts), "--stop-after", "3", "--threads", "1"]);
    train(&["--resume", s(&parts), "--threads", "1"]);
    let (a, b) = (
        json(&whole.join("weights.json")),
        json(&parts.join("weights.json")),
    );
    assert_eq!(a["parameters"], b["parameters"]);
    assert_eq!(a["provenance"]["fitness"], b["provenance"]["fitness"]);
    let cols = |p: &Path| -> Vec<String> {
        std::fs::read_to_string(p.join("log.csv"))
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_string())
            .collect()
    };
    assert_eq!(
        cols(&whole),
        cols(&parts),
        "the logs differ (elapsed time aside)"
    );
}

#[test]
fn resume_after_a_kill_loses_at_most_one_generation() {
    let tmp = tempfile::tempdir().unwrap();
    // A longer first stage (about a second), so the kill lands mid-run.
    let text = SMALL
        .replace(
            "stiffness = [10, 1610]",
            "stiffness = [10, 610, 1210, 1810, 2410, 3010]",
        )
        .replace("duration = 0.2", "duration = 0.5")
        .replace(
            "max_generations = 4",
            "max_generations = 150\nfunction_tolerance = 0",
        );
    let cfg = config(tmp.path(), &text);
    let whole = tmp.path().join("whole");
    train(&[s(&cfg), "--out", s(&whole)]);
    let killed = tmp.path().join("killed");
    let mut child = impadm()
        .args(["train", s(&cfg), "--out", s(&killed), "-q"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait for a few generations' checkpoints, then kill without warning.
    let t0 = std::time::Instant::now();
    while t0.elapsed().as_secs() < 60 {
        let rows = std::fs::read_to_string(killed.join("log.csv"))
            .map(|l| l.lines().count())
            .unwrap_or(0);
        if rows > 4 && killed.join("checkpoint.json").exists() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let cp = json(&killed.join("checkpoint.json"));
    let rows = std::fs::read_to_string(killed.join("log.csv"))
        .unwrap()
        .lines()
        .count() as u64
        - 1;
    let covered = cp["log_rows"].as_u64().unwrap();
    assert!(rows <= covered + 1, "log {rows} rows, checkpoint {covered}");
    assert!(
        !killed.join("weights.json").exists(),
        "the training finished before the kill"
    );
    train(&["--resume", s(&killed)]);
    assert_eq!(
        json(&whole.join("weights.json"))["parameters"],
        json(&killed.join("weights.json"))["parameters"]
    );
}

#[test]
fn corrupt_and_mismatched_checkpoints_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path(), SMALL);
    let out = tmp.path().join("run");
    train(&[s(&cfg), "--out", s(&out), "--stop-after", "2"]);
    let cp_path = out.join("checkpoint.json");
    let good = std::fs::read_to_string(&cp_path).unwrap();
    // Another configuration or seed.
    let other = tmp.path().join("other.toml");
    std::fs::write(&other, SMALL.replace("population = 16", "population = 18")).unwrap();
    let e = train_fails(&[s(&other), "--resume", s(&out)]);
    assert!(
        e.contains("does not match the configuration") && e.contains("population"),
        "{e}"
    );
    let e = train_fails(&["--resume", s(&out), "--seed", "6"]);
    assert!(e.contains("--seed 6") && e.contains("seed 5"), "{e}");
    // Truncated, edited, and not a checkpoint at all.
    std::fs::write(&cp_path, &good[..good.len() / 2]).unwrap();
    let e = train_fails(&["--resume", s(&out)]);
    assert!(e.contains("is corrupt"), "{e}");
    let edited = good.replacen("\"seed\":5", "\"seed\":6", 1);
    assert_ne!(edited, good);
    std::fs::write(&cp_path, edited).unwrap();
    let e = train_fails(&["--resume", s(&out)]);
    assert!(e.contains("checksum"), "{e}");
    // Issue 11 item 7: `log_rows` is covered by the checksum too (an edited count resumed
    // with the log cut to the wrong length).
    let rows = good.split("\"log_rows\":").nth(1).unwrap();
    let n: u64 = rows[..rows.find(',').unwrap()].parse().unwrap();
    let edited = good.replacen(
        &format!("\"log_rows\":{n}"),
        &format!("\"log_rows\":{}", n - 1),
        1,
    );
    assert_ne!(edited, good);
    std::fs::write(&cp_path, edited).unwrap();
    let e = train_fails(&["--resume", s(&out)]);
    assert!(e.contains("checksum"), "{e}");
    // Issue 11 item 8: a checkpoint that is not UTF-8 is corrupt, not missing.
    let mut bytes = good.clone().into_bytes();
    bytes[10] = 0xff;
    std::fs::write(&cp_path, bytes).unwrap();
    let e = train_fails(&["--resume", s(&out)]);
    assert!(
        e.contains("is corrupt") && e.contains("UTF-8") && !e.contains("no checkpoint"),
        "{e}"
    );
    std::fs::write(&cp_path, "{\"format\": 1}").unwrap();
    let e = train_fails(&["--resume", s(&out)]);
    assert!(e.contains("is corrupt"), "{e}");
    let e = train_fails(&["--resume", s(&tmp.path().join("nowhere"))]);
    assert!(e.contains("no checkpoint to resume"), "{e}");
    // The intact checkpoint resumes.
    std::fs::write(&cp_path, good).unwrap();
    train(&["--resume", s(&out)]);
    assert!(out.join("weights.json").is_file());
}

#[test]
fn evaluate_reports_every_kind_of_policy() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path(), SMALL);
    let map = tmp.path().join("map.csv");
    std::fs::write(&map, "stiffness,duty\n10,1.0\n1610,0.5\n").unwrap();
    let mut fs = Vec::new();
    for (i, args) in [
        vec!["impedance"],
        vec!["admittance"],
        vec!["--duty", "0.5"],
        vec![map.to_str().unwrap()],
    ]
    .into_iter()
    .enumerate()
    {
        let out = tmp.path().join(format!("e{i}.json"));
        let st = impadm()
            .arg("evaluate")
            .args(&args)
            .args([
                "--config",
                s(&cfg),
                "--stiffness",
                "10,1610",
                "-q",
                "--out",
                s(&out),
            ])
            .status()
            .unwrap();
        assert!(st.success(), "{args:?}");
        let r = json(&out);
        assert_eq!(r["runs"].as_array().unwrap().len(), 4, "{args:?}");
        let f = r["F"].as_f64().unwrap();
        assert!(
            f == r["R_fwd"]
                .as_f64()
                .unwrap()
                .max(r["R_bwd"].as_f64().unwrap()),
            "{r}"
        );
        fs.push(f);
    }
    // Impedance and admittance differ; the map equals the fixed duty at 1610 N/m and
    // admittance at 10 N/m run by run.
    assert!(fs[0] != fs[1]);
    let r = |i: usize| json(&tmp.path().join(format!("e{i}.json")));
    assert_eq!(r(3)["runs"][0]["cost"], r(1)["runs"][0]["cost"]);
    assert_eq!(r(3)["runs"][3]["cost"], r(2)["runs"][3]["cost"]);
    // The sweep writes the best fixed duty and the per-stiffness optimum as a map.
    let out = tmp.path().join("sweep.json");
    let st = impadm()
        .args([
            "evaluate",
            "--sweep",
            "--config",
            s(&cfg),
            "-q",
            "--out",
            s(&out),
        ])
        .status()
        .unwrap();
    assert!(st.success());
    let sw = json(&out);
    let best = sw["best_fixed"]["F"].as_f64().unwrap();
    let opt = sw["per_stiffness_optimal"]["F"].as_f64().unwrap();
    assert!(
        opt <= best * (1.0 + 1e-12),
        "optimal per stiffness {opt} vs best fixed {best}"
    );
    assert!(tmp.path().join("sweep.optimal.csv").is_file());
    // Bad input fails naming what is wrong.
    let bad = impadm()
        .args(["evaluate", "--duty", "1.5", "-q"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--duty 1.5"));
    let bad = impadm()
        .args([
            "evaluate",
            s(&map),
            "--plant",
            "arm",
            "--stiffness",
            "10",
            "-q",
            "--out",
            s(&out),
        ])
        .output()
        .unwrap();
    assert!(bad.status.success(), "a map works on the arm too");
    let w = tmp.path().join("w.json");
    std::fs::write(&w, "{\"format\": \"impadm-weights\"}").unwrap();
    let bad = impadm().args(["evaluate", s(&w), "-q"]).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("not a weights file"));
}

/// Issue 11 item 2: two trainings into one folder shared its temporary names; one died with
/// "cannot replace checkpoint.json", or both ended leaving config, weights, log and checkpoint
/// from different runs. The folder is locked for the whole run: a second training into it, or
/// a `--resume` of it, is refused naming the folder while the first runs.
#[test]
fn a_second_run_into_a_training_folder_is_refused_while_the_first_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let long = SMALL.replace(
        "max_generations = 4",
        "max_generations = 1000000\nstall_generations = 1000000\nfunction_tolerance = 0",
    );
    let cfg = config(tmp.path(), &long);
    let out = tmp.path().join("run");
    let mut first = impadm()
        .args(["train", s(&cfg), "--out", s(&out), "-q"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !out.join("checkpoint.json").exists() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let other = tmp.path().join("other.toml");
    std::fs::write(&other, SMALL).unwrap();
    let fresh = train_fails(&[s(&other), "--out", s(&out)]);
    let resume = train_fails(&["--resume", s(&out), "--stop-after", "1"]);
    let still_running = first.try_wait().unwrap().is_none();
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(
        still_running,
        "the first training ended before the test ran"
    );
    for e in [&fresh, &resume] {
        assert!(
            e.contains(&format!(
                "{} is in use by another impadm run",
                out.display()
            )),
            "{e}"
        );
    }
    // The folder is still the first run's: its configuration, not the refused one's.
    let resolved = std::fs::read_to_string(out.join("config.resolved.toml")).unwrap();
    assert!(resolved.contains("1000000"), "{resolved}");
    // A killed run's lock is no lock: the training resumes.
    train(&["--resume", s(&out), "--stop-after", "1"]);
}

/// Issue 11 item 5: the report was written in place, so a full disk left truncated JSON and
/// lost the earlier report. A file size limit (`ulimit -f`) stands in for the full disk: the
/// earlier report survives whole.
#[test]
#[cfg(unix)]
fn an_evaluation_report_is_replaced_whole_or_not_at_all() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report.json");
    let args = format!(
        "{} evaluate impedance --out '{}' -q",
        env!("CARGO_BIN_EXE_impadm"),
        s(&out)
    );
    let st = Command::new("sh").args(["-c", &args]).status().unwrap();
    assert!(st.success());
    let before = std::fs::read_to_string(&out).unwrap();
    assert!(before.len() > 2048, "the report is {} bytes", before.len());
    let st = Command::new("sh")
        .args(["-c", &format!("ulimit -f 1; exec {args}")])
        .status()
        .unwrap();
    assert!(!st.success(), "wrote more than the limit allows");
    let after = std::fs::read_to_string(&out).unwrap();
    assert!(
        after == before,
        "the report was damaged: {} bytes",
        after.len()
    );
    // The next run cleans up the temporary file the failed one left.
    let st = Command::new("sh").args(["-c", &args]).status().unwrap();
    assert!(st.success());
    let names: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["report.json"]);
}

/// Issue 11 item 5: `results/evaluate/<folder>.json` is the default report of any
/// `<folder>/weights.json`, so another folder of the same name overwrote the first's report
/// silently. The report records its policy file, and another's is not overwritten.
#[test]
fn default_reports_of_two_weights_files_do_not_overwrite_each_other() {
    let tmp = tempfile::tempdir().unwrap();
    let weights =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../weights/mass_budget/weights.json");
    for d in ["a/run", "b/run"] {
        std::fs::create_dir_all(tmp.path().join(d)).unwrap();
        std::fs::copy(&weights, tmp.path().join(d).join("weights.json")).unwrap();
    }
    let evaluate = |policy: &str, extra: &[&str]| {
        impadm()
            .current_dir(tmp.path())
            .args(["evaluate", policy, "--stiffness", "10,1610", "-q"])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = evaluate("a/run/weights.json", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = tmp.path().join("results/evaluate/run.json");
    let first = std::fs::read_to_string(&report).unwrap();
    let recorded = json(&report)["policy_source"].as_str().unwrap().to_string();
    assert!(recorded.ends_with("a/run/weights.json"), "{recorded}");
    let o = evaluate("b/run/weights.json", &[]);
    assert!(!o.status.success(), "b's report overwrote a's");
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("results/evaluate/run.json")
            && e.contains(&recorded)
            && e.contains("b/run/weights.json")
            && e.contains("--out"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&report).unwrap(), first);
    // The same file again replaces its own report; the other goes where --out says.
    let o = evaluate("a/run/weights.json", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = evaluate("b/run/weights.json", &["--out", "b.json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        json(&tmp.path().join("b.json"))["policy_source"]
            .as_str()
            .unwrap()
            .ends_with("b/run/weights.json")
    );
    // A report never replaces its own policy file.
    let o = evaluate("a/run/weights.json", &["--out", "a/run/weights.json"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("the policy file itself"));
}

/// Issue 11 item 5: `evaluate --sweep --out d/optimal.csv` wrote the JSON report there and
/// then the map over it. The two outputs get distinct names derived from --out.
#[test]
fn the_sweeps_report_and_map_have_distinct_names() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path(), SMALL);
    let st = impadm()
        .args(["evaluate", "--sweep", "--config", s(&cfg), "-q", "--out"])
        .arg(tmp.path().join("optimal.csv"))
        .status()
        .unwrap();
    assert!(st.success());
    let report = json(&tmp.path().join("optimal.json"));
    assert!(
        report["best_fixed"]["F"].as_f64().unwrap() > 0.0,
        "{report}"
    );
    let map = std::fs::read_to_string(tmp.path().join("optimal.optimal.csv")).unwrap();
    assert!(map.starts_with("stiffness,duty,cost\n"), "{map}");
    assert!(!tmp.path().join("optimal.csv").exists());
}

/// `IMPADM_SIMD` chooses the kernels' CPU path; every path trains to the same weights (the
/// paths are bit-identical), and a value that names no path is refused.
#[test]
fn every_simd_path_trains_to_the_same_weights() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path(), SMALL);
    let run = |name: &str, simd: &str| {
        let out = tmp.path().join(name);
        let o = impadm()
            .env("IMPADM_SIMD", simd)
            .args(["train", s(&cfg), "--out", s(&out), "-q"])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "IMPADM_SIMD={simd}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        json(&out.join("weights.json"))
    };
    let auto = run("auto", "auto");
    let portable = run("portable", "portable");
    assert_eq!(auto["parameters"], portable["parameters"]);
    assert_eq!(
        auto["provenance"]["fitness"],
        portable["provenance"]["fitness"]
    );
    let o = impadm()
        .env("IMPADM_SIMD", "sse9")
        .args(["train", s(&cfg), "--out", s(&tmp.path().join("bad")), "-q"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("IMPADM_SIMD"), "{err}");
    assert!(!tmp.path().join("bad").exists(), "nothing is written");
}

/// Issue 11 item 7: `--threads 0` was accepted (rayon's "all cores"), and item 8:
/// `evaluate --duty -0.5` was read as a flag `-0`, not as the value it names.
#[test]
fn zero_threads_and_negative_numbers_are_read_as_written() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(tmp.path(), SMALL);
    let out = tmp.path().join("run");
    let e = train_fails(&[s(&cfg), "--out", s(&out), "--threads", "0"]);
    assert!(e.contains("--threads 0") && e.contains("at least 1"), "{e}");
    assert!(!out.exists());
    let o = impadm()
        .args(["evaluate", "--duty", "-0.5", "-q"])
        .current_dir(tmp.path())
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(e.contains("--duty -0.5") && e.contains("[0, 1]"), "{e}");
    let e = train_fails(&[s(&cfg), "--out", s(&out), "--seed", "-3"]);
    assert!(
        e.contains("-3") && !e.contains("unexpected argument"),
        "{e}"
    );
}

/// `evaluate --config` with a normalised set and `--stiffness`: the cost scales are computed on
/// the stiffnesses evaluated (they were computed at load for the config's two, and the
/// evaluation of three was refused: "cost_scale = 4: needs one factor per (stiffness, step)
/// pair: 6").
#[test]
fn evaluate_normalises_on_the_stiffnesses_it_evaluates() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = config(
        tmp.path(),
        "plant = \"mass\"\n[training_set]\nstiffness = [10, 1610]\nduration = 0.2\nnormalise = true\n",
    );
    let out = tmp.path().join("e.json");
    let o = impadm()
        .args(["evaluate", "--duty", "0.5", "--config", s(&cfg)])
        .args(["--stiffness", "700,1500,2100", "--out", s(&out), "-q"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = json(&out);
    assert_eq!(r["runs"].as_array().unwrap().len(), 6);
    // Each pair's cost is over the best fixed n's of the 0.05 grid, which holds n = 0.5: every
    // ratio is at least 1, so each step's reward (a sum over 3 stiffnesses) at least 3.
    let f = r["F"].as_f64().unwrap();
    assert!(f >= 3.0 * (1.0 - 1e-9), "F = {f}");
}
