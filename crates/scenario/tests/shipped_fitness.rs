//! Every shipped weights folder's recorded training-set figures are what this code computes
//! (issue 11: "the shipped weights record F = 1.3250584639436198e-05 where this build computes
//! …438085e-05 for the same parameters; the tests should pin the shipped figures to what the
//! code gives").
//!
//! For each `weights/<name>/` the test loads `config.resolved.toml` (the training set the
//! folder was trained on), evaluates `weights.json`'s parameters on it with the scalar
//! reference simulator (what `impadm train` records: `BatchFitness::reference`), and compares
//! `F` and the per-step rewards `R` with `weights.json`'s provenance and `evaluation.json`,
//! bit for bit. The reference is plain scalar `f64` code (no SIMD dispatch, and Rust does not
//! contract `a * b + c` into FMA), so its result does not depend on the CPU path the kernels
//! take; `IMPADM_SIMD` does not reach it. It is deterministic: the folders trained on
//! 2026-12-16 (`mass`, `arm_normalised`) match what training recorded bit for bit.
//!
//! Two causes of drift were found (issue 11): the scenario crate parsed JSON numbers without
//! serde_json's `float_roundtrip` (1 ULP off at times: `weights/mass`'s F read as
//! …949577 for …949574, and a parameter can be read off the same way), fixed in its
//! Cargo.toml; and the five folders trained on 2026-12-12 predate simulator changes of
//! 2026-12-15/16 (run labels, training-set draws) that moved their F by 1e-13 to 5e-12
//! relative. Their recorded figures (never their parameters) were updated to this code's.
//!
//! `IMPADM_UPDATE_SHIPPED=1` rewrites a folder's recorded figures (weights.json
//! `provenance.fitness` and its notes' `R per step`, evaluation.json `F`, `R`, the per-step
//! `R_*` and each run's cost) to what the code computes, leaving the parameters alone.

use impadm::train::{Candidate, PlantTemplate, evaluate_reference};
use impadm_scenario::PlantKind;
use impadm_scenario::train::load_train_str;
use impadm_scenario::weights::WeightsFile;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../weights")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The shipped trained folders: every `weights/*/` with a `weights.json`.
fn folders() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    // A study's folders one level down (weights/command_study/<variant>_seed<n>/).
    let nested: Vec<PathBuf> = v
        .iter()
        .filter(|p| !p.join("weights.json").is_file())
        .flat_map(|p| std::fs::read_dir(p).unwrap().map(|e| e.unwrap().path()))
        .collect();
    v.extend(nested);
    v.retain(|p| p.join("weights.json").is_file());
    v.sort();
    v
}

/// The plant a training set simulates.
fn plant(c: &impadm_scenario::train::TrainConfig) -> PlantKind {
    match c.set.plant {
        PlantTemplate::Mass(_) => PlantKind::Mass,
        PlantTemplate::Arm(_) => PlantKind::Arm,
    }
}

/// What `dir` records against what the code computes: the mismatches, described.
fn check(dir: &Path) -> Vec<String> {
    let mut wrong = Vec::new();
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let config = load_train_str(&read(&dir.join("config.resolved.toml")))
        .unwrap_or_else(|e| panic!("{name}/config.resolved.toml: {e}"));
    let (file, net) = WeightsFile::parse(&read(&dir.join("weights.json")), plant(&config))
        .unwrap_or_else(|e| panic!("{name}/weights.json: {e}"));
    let eval = evaluate_reference(&config.set, &Candidate::Neural(net)).unwrap();
    let report: serde_json::Value =
        serde_json::from_str(&read(&dir.join("evaluation.json"))).unwrap();
    let recorded_r: Vec<f64> = report["R"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let shipped = [
        ("weights.json provenance.fitness", file.provenance.fitness),
        ("evaluation.json F", report["F"].as_f64()),
    ];
    for (what, v) in shipped {
        if v.map(f64::to_bits) != Some(eval.fitness.to_bits()) {
            wrong.push(format!(
                "{name}: {what} = {v:?}, this code computes {:?}",
                eval.fitness
            ));
        }
    }
    let bits = |r: &[f64]| r.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    if bits(&recorded_r) != bits(&eval.rewards) {
        wrong.push(format!(
            "{name}: evaluation.json R = {recorded_r:?}, this code computes {:?}",
            eval.rewards
        ));
    }
    println!("{name}: F = {:e}", eval.fitness);
    if !wrong.is_empty() && std::env::var_os("IMPADM_UPDATE_SHIPPED").is_some() {
        update(dir, &file, &eval, &recorded_r);
        println!("{name}: recorded figures updated");
        return Vec::new();
    }
    wrong
}

/// Rewrites `dir`'s recorded figures to `eval`'s (see the module's doc).
fn update(dir: &Path, file: &WeightsFile, eval: &impadm::train::Evaluation, recorded_r: &[f64]) {
    let wpath = dir.join("weights.json");
    let mut text = read(&wpath);
    let old_f = file.provenance.fitness.unwrap();
    let json = |v: f64| serde_json::to_string(&v).unwrap();
    text = text.replace(
        &format!("\"fitness\": {},", json(old_f)),
        &format!("\"fitness\": {},", json(eval.fitness)),
    );
    text = text.replace(
        &format!("R per step {recorded_r:?}"),
        &format!("R per step {:?}", eval.rewards),
    );
    let (back, _) = WeightsFile::parse(&text, plant_of(file)).unwrap();
    assert_eq!(
        back.parameters, file.parameters,
        "the parameters must not change"
    );
    assert_eq!(
        back.provenance.fitness,
        Some(eval.fitness),
        "{}",
        wpath.display()
    );
    std::fs::write(&wpath, text).unwrap();
    let epath = dir.join("evaluation.json");
    let etext = read(&epath);
    let mut report: serde_json::Value = serde_json::from_str(&etext).unwrap();
    assert_eq!(
        serde_json::to_string_pretty(&report).unwrap() + "\n",
        etext,
        "{} does not round-trip; update it by hand",
        epath.display()
    );
    report["F"] = eval.fitness.into();
    report["R"] = eval.rewards.clone().into();
    let steps = report["training_set"]["steps"].clone();
    for (d, s) in steps.as_array().unwrap().iter().enumerate() {
        let key = if s.as_f64().unwrap() > 0.0 {
            "R_fwd"
        } else {
            "R_bwd"
        };
        report[key] = eval.rewards[d].into();
    }
    let runs = report["runs"].as_array_mut().unwrap();
    assert_eq!(runs.len(), eval.costs.len());
    for (r, (&c, &ok)) in runs.iter_mut().zip(eval.costs.iter().zip(&eval.finished)) {
        r["cost"] = if ok {
            c.into()
        } else {
            serde_json::Value::Null
        };
        r["finished"] = ok.into();
    }
    std::fs::write(
        &epath,
        serde_json::to_string_pretty(&report).unwrap() + "\n",
    )
    .unwrap();
}

fn plant_of(file: &WeightsFile) -> PlantKind {
    file.plant
}

/// One thread per folder (the two large normalised sets dominate: about 500 one-second runs).
#[test]
fn every_shipped_folder_records_the_fitness_this_code_computes() {
    let dirs = folders();
    assert!(dirs.len() >= 7, "shipped folders: {dirs:?}");
    let wrong: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = dirs.iter().map(|d| s.spawn(|| check(d))).collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
