//! Issue 11 item 9, the part that needs the CLI: a fixed-seed mutation fuzz over the checkpoint
//! format of `impadm train`, and over what `impadm simulate` writes for mutated scenarios
//! (the scenario, config, weights and map formats themselves are fuzzed in
//! `crates/scenario/tests/format_fuzz.rs`, with the same mutations).
//!
//! - **Checkpoints**: a short training leaves a real `checkpoint.json`; each mutation replaces
//!   one of its numbers with a hostile value or deletes a line, half of them with the checksum
//!   recomputed so the mutation reaches the checks behind it; and every scalar field set to
//!   -1 and to one other hostile value, resealed. `--resume` must refuse, naming
//!   the checkpoint (or its log), or continue; never panic or hang, and what it continues from
//!   must be a state it can write and resume again.
//! - **Outputs**: every shipped scenario is mutated; of the mutations that load, short ones
//!   (at most [`MAX_SAMPLES`] samples over all runs) are simulated, one in [`EVERY`]. Then no
//!   number in `summary.json` or `trace.csv` is NaN or infinite, no run is `stable` without a
//!   finite cost, and `scenario.resolved.toml` loads again to the same runs.
//!
//! Deterministic. `IMPADM_FUZZ_ROUNDS` (default 40) scales both, as in the scenario crate's
//! fuzz test.

mod common;
#[path = "../../scenario/tests/common/mutation.rs"]
mod mutation;

use common::{impadm, os};
use mutation::{HOSTILE, JSON_HOSTILE, Rng, mutate, rounds};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Two stiffnesses, 0.2 s runs, a GA of 16 for 3 generations.
const SMALL: &str = r#"
title = "fuzz"
plant = "mass"
seed = 3
[training_set]
stiffness = [10, 1610]
duration = 0.2
[bounds]
hidden_lower = [-1500, -100, -10]
hidden_upper = [1500, 100, 10]
[optimizer]
kind = "ga"
population = 16
max_generations = 3
"#;

/// The checkpoint's checksum, as `impadm train` computes it (FNV-1a 64 of the covered fields).
fn checksum(log_rows: u64, config: &str, source: &str, state: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in format!("{log_rows}\n{config:?}\n{source:?}\n{state}").bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// `text` with its checksum recomputed, if it still parses as a checkpoint whose trainer reads
/// back (else `text` unchanged: the CLI refuses it as unreadable anyway).
fn reseal(text: &str) -> String {
    let Ok(mut v) = serde_json::from_str::<Value>(text) else {
        return text.to_string();
    };
    let fields = (
        v.get("log_rows").and_then(Value::as_u64),
        v.get("config").and_then(Value::as_str),
        v.get("source").and_then(Value::as_str),
        v.get("trainer")
            .cloned()
            .and_then(|t| serde_json::from_value::<impadm::train::optim::Trainer>(t).ok()),
    );
    let (Some(rows), Some(config), Some(source), Some(trainer)) = fields else {
        return text.to_string();
    };
    let state = serde_json::to_string(&trainer).unwrap();
    let sum = checksum(rows, config, source, &state);
    v["checksum"] = Value::String(sum);
    serde_json::to_string_pretty(&v).unwrap()
}

/// Copies the files of `from` (a flat folder) into a fresh `to`.
fn copy_folder(from: &Path, to: &Path) {
    let _ = std::fs::remove_dir_all(to);
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_file() {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// Every number in a JSON value, with where it is.
fn json_numbers(v: &Value, at: &str, out: &mut Vec<(String, f64)>) {
    match v {
        Value::Number(n) => out.push((at.to_string(), n.as_f64().unwrap_or(f64::NAN))),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                json_numbers(x, &format!("{at}[{i}]"), out);
            }
        }
        Value::Object(o) => {
            for (k, x) in o {
                json_numbers(x, &format!("{at}.{k}"), out);
            }
        }
        _ => {}
    }
}

#[test]
fn mutated_checkpoints_are_refused_naming_the_file_or_resumed_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("fuzz.toml");
    std::fs::write(&cfg, SMALL).unwrap();
    let pristine = tmp.path().join("pristine");
    let (ok, _, err) = impadm(
        &[
            os("train"),
            cfg.as_os_str(),
            os("--out"),
            pristine.as_os_str(),
            os("--stop-after"),
            os("1"),
            os("--threads"),
            os("1"),
            os("-q"),
        ],
        Duration::from_secs(120),
    );
    assert!(ok, "the short training failed: {err}");
    // Pretty-printed (the CLI reads any layout), so a deleted line is one field or value.
    let text = serde_json::to_string_pretty(
        &serde_json::from_str::<Value>(
            &std::fs::read_to_string(pristine.join("checkpoint.json")).unwrap(),
        )
        .unwrap(),
    )
    .unwrap();
    assert_eq!(reseal(&text), text, "the test's checksum is the CLI's");
    let mut rng = Rng(0x5eed_c0de_0bad_f00d);
    let dir = tmp.path().join("resume");
    // Every scalar field (a line `"key": number`) once with a hostile value, resealed, then
    // random mutations, half of them resealed.
    let lines: Vec<&str> = text.lines().collect();
    let scalars: Vec<usize> = (0..lines.len())
        .filter(|&i| {
            let l = lines[i].trim_start();
            l.starts_with('"')
                && l.split_once("\": ")
                    .is_some_and(|(_, v)| v.trim_end_matches(',').parse::<f64>().is_ok())
        })
        .collect();
    assert!(scalars.len() > 10, "{} scalar fields", scalars.len());
    let mut mutants: Vec<String> = Vec::new();
    for (k, &i) in scalars.iter().enumerate() {
        let (key, v) = lines[i].split_once("\": ").unwrap();
        let comma = if v.ends_with(',') { "," } else { "" };
        for hostile in ["-1", JSON_HOSTILE[k % JSON_HOSTILE.len()]] {
            let line = format!("{key}\": {hostile}{comma}");
            let mut m = lines.clone();
            m[i] = &line;
            mutants.push(reseal(&m.join("\n")));
        }
    }
    for round in 0..rounds() {
        let m = mutate(&text, &mut rng, JSON_HOSTILE);
        mutants.push(if round % 2 == 0 { reseal(&m) } else { m });
    }
    let (mut refused, mut resumed) = (0, 0);
    for m in mutants {
        copy_folder(&pristine, &dir);
        std::fs::write(dir.join("checkpoint.json"), &m).unwrap();
        let resume = [
            os("train"),
            os("--resume"),
            dir.as_os_str(),
            os("--stop-after"),
            os("1"),
            os("--threads"),
            os("1"),
            os("-q"),
        ];
        let (ok, _, err) = impadm(&resume, Duration::from_secs(60));
        assert!(
            !err.contains("panicked"),
            "resume panicked: {err}\n--- checkpoint\n{m}"
        );
        if !ok {
            refused += 1;
            assert!(
                err.contains("checkpoint.json") || err.contains("log.csv"),
                "a refusal that does not name the checkpoint or its log: {err}\n--- checkpoint\n{m}"
            );
            continue;
        }
        resumed += 1;
        // What it continued from it writes again as a checkpoint that resumes, with finite
        // numbers (the wall time a statistic, but never negative).
        let written = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap();
        let mut nums = Vec::new();
        json_numbers(&serde_json::from_str(&written).unwrap(), "", &mut nums);
        for (at, x) in &nums {
            assert!(
                x.is_finite(),
                "{at} = {x} in the checkpoint written after\n{m}"
            );
        }
        let wall: f64 = serde_json::from_str::<Value>(&written).unwrap()["wall_time_s"]
            .as_f64()
            .unwrap();
        assert!(wall >= 0.0, "wall_time_s = {wall} after resuming from\n{m}");
        let (ok, _, err) = impadm(&resume, Duration::from_secs(60));
        assert!(
            ok,
            "the checkpoint written after a resume does not resume: {err}\n--- from\n{m}"
        );
    }
    println!("checkpoints: {refused} mutations refused, {resumed} resumed");
    assert!(refused > 0);
}

/// The most samples (over all runs) a simulated mutation may have.
const MAX_SAMPLES: usize = 12_000;
/// One in this many short loaded mutations is simulated.
const EVERY: usize = 3;

fn samples(s: &impadm_scenario::Scenario) -> usize {
    s.runs
        .iter()
        .map(|r| match &r.setup {
            impadm_scenario::Setup::Mass(m) => m.sim.samples,
            impadm_scenario::Setup::Arm(a) => a.sim.samples,
        })
        .sum()
}

/// Whether a run of `s` injects NaN into the measured force (`[sensor] glitch`, kind "nan"): its
/// trace shows the NaN reading, and the unguarded run's last command, by construction.
fn injects_nan(s: &impadm_scenario::Scenario) -> bool {
    use impadm::sim::GlitchKind;
    s.runs.iter().any(|r| {
        let g = match &r.setup {
            impadm_scenario::Setup::Mass(m) => m.sim.glitch,
            impadm_scenario::Setup::Arm(a) => a.sim.glitch,
        };
        g.is_some_and(|g| g.kind == GlitchKind::Nan)
    })
}

/// Checks the outputs of one simulated scenario in `out` (the trace's numbers only if
/// `finite_trace`).
fn check_outputs(out: &Path, what: &str, finite_trace: bool) {
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let mut nums = Vec::new();
    json_numbers(&summary, "", &mut nums);
    for (at, x) in &nums {
        assert!(x.is_finite(), "summary.json{at} = {x}\n{what}");
    }
    let runs = summary["runs"].as_array().unwrap();
    for r in runs {
        if r["stable"] == Value::Bool(true) {
            assert!(
                r["cost"].as_f64().is_some_and(f64::is_finite),
                "run {} is stable with cost {}\n{what}",
                r["name"],
                r["cost"]
            );
        }
    }
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let rows = if finite_trace {
        trace.lines().count()
    } else {
        0
    };
    for (i, line) in trace.lines().enumerate().take(rows).skip(1) {
        for cell in line.split(',') {
            if let Ok(x) = cell.parse::<f64>() {
                assert!(
                    x.is_finite(),
                    "trace.csv row {i}: {cell} in {line:?}\n{what}"
                );
            }
        }
    }
    let resolved = std::fs::read_to_string(out.join("scenario.resolved.toml")).unwrap();
    match impadm_scenario::load_str_at(&resolved, &[], out) {
        Ok(s) => assert_eq!(s.runs.len(), runs.len(), "{what}"),
        Err(e) => {
            panic!("scenario.resolved.toml does not load: {e}\n{what}\n--- resolved\n{resolved}")
        }
    }
}

#[test]
fn mutated_scenarios_that_load_simulate_to_finite_outputs() {
    let mut rng = Rng(0x0ddb_a115_ca1a_b1e0);
    let tmp = tempfile::tempdir().unwrap();
    let mut files: Vec<PathBuf> = std::fs::read_dir(repo().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let scenarios = std::fs::canonicalize(repo().join("scenarios")).unwrap();
    let root = scenarios.parent().unwrap().display().to_string();
    let (mut short, mut simulated, mut refused) = (0, 0, 0);
    for path in files {
        // The shipped files name weights and maps relative to scenarios/: made absolute, the
        // mutation runs from any folder.
        let text = std::fs::read_to_string(&path)
            .unwrap()
            .replace("\"../", &format!("\"{root}/"));
        for _ in 0..rounds().div_ceil(8) {
            let m = mutate(&text, &mut rng, HOSTILE);
            let Ok(s) = impadm_scenario::load_str_at(&m, &[], &scenarios) else {
                continue;
            };
            if samples(&s) > MAX_SAMPLES {
                continue;
            }
            short += 1;
            if short % EVERY != 0 {
                continue;
            }
            let file = tmp.path().join("m.toml");
            std::fs::write(&file, &m).unwrap();
            let out = tmp.path().join("out");
            let what = format!("{}, mutated:\n{m}", path.display());
            let (ok, _, err) = impadm(
                &[
                    os("simulate"),
                    file.as_os_str(),
                    os("--out"),
                    out.as_os_str(),
                    os("-q"),
                ],
                Duration::from_secs(60),
            );
            assert!(!err.contains("panicked"), "{err}\n{what}");
            if !ok {
                refused += 1;
                continue;
            }
            simulated += 1;
            check_outputs(&out, &what, !injects_nan(&s));
        }
    }
    println!(
        "scenarios: {short} short mutations loaded, {simulated} simulated, {refused} refused by simulate"
    );
    assert!(simulated > 0);
}
