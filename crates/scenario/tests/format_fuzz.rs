//! Issue 11 item 9 (part): a mutation fuzz over the shipped scenario, training-config,
//! stability-config, weights and map files. Each mutation replaces one number of a shipped file
//! with a hostile value (0, negatives, 1e-13, 1e300, nan, inf, integers past 2^53, …) or
//! deletes a line; loading must not panic, and whatever loads must write a resolved document
//! that loads again. Deterministic (a fixed-seed generator); `IMPADM_FUZZ_ROUNDS` sets the
//! mutations per file (default 40: a few seconds).
//!
//! Training configs are checked without computing a normalised set's cost scales (which runs
//! every fixed n). The checkpoint format (internal to the CLI) and the simulation outputs
//! (NaN/inf, `stable` without a finite cost) are fuzzed in `crates/cli/tests/format_fuzz.rs`,
//! with the mutations of `common/mutation.rs`.

use impadm_scenario::stability::load_stability_str_at;
use impadm_scenario::train::check_train_str;
use impadm_scenario::weights::{WeightsFile, parse_map_csv};
use impadm_scenario::{PlantKind, load_str_at};
use std::path::{Path, PathBuf};

mod common;

use common::mutation::{HOSTILE, JSON_HOSTILE, Rng, mutate, rounds};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn files(dir: &str, ext: &str) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(repo().join(dir))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    v.sort();
    v
}

#[test]
fn mutated_scenarios_never_panic_and_their_resolved_runs_reload() {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let (mut loaded, mut refused) = (0, 0);
    for path in files("scenarios", "toml") {
        let text = std::fs::read_to_string(&path).unwrap();
        let base = path.parent().unwrap();
        for _ in 0..rounds() {
            let m = mutate(&text, &mut rng, HOSTILE);
            match load_str_at(&m, &[], base) {
                Err(_) => refused += 1,
                Ok(s) => {
                    loaded += 1;
                    for run in &s.runs {
                        let resolved = toml::to_string(&run.resolved).unwrap();
                        if let Err(e) = load_str_at(&resolved, &[], base) {
                            panic!(
                                "{}: run {} of a mutation loads, its resolved document does not: {e}\n--- mutation\n{m}\n--- resolved\n{resolved}",
                                path.display(),
                                run.name
                            );
                        }
                    }
                }
            }
        }
    }
    println!("scenarios: {loaded} mutations loaded, {refused} refused");
    assert!(loaded > 0 && refused > 0);
}

#[test]
fn mutated_configs_never_panic_and_their_resolved_configs_reload() {
    let mut rng = Rng(0xdead_beef_cafe_f00d);
    for path in files("configs", "toml") {
        let text = std::fs::read_to_string(&path).unwrap();
        let base = path.parent().unwrap();
        let stability = path
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("stability");
        for _ in 0..rounds().div_ceil(4) {
            let m = mutate(&text, &mut rng, HOSTILE);
            if stability {
                if let Ok(c) = load_stability_str_at(&m, base)
                    && let Err(e) = load_stability_str_at(&c.resolved, base)
                {
                    panic!(
                        "{}: the resolved config does not load: {e}\n--- mutation\n{m}",
                        path.display()
                    );
                }
            } else if let Ok(c) = check_train_str(&m)
                && let Err(e) = check_train_str(&c.config().resolved_toml())
            {
                panic!(
                    "{}: the resolved config does not load: {e}\n--- mutation\n{m}",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn mutated_weights_and_maps_never_panic() {
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    let mut weights: Vec<PathBuf> = std::fs::read_dir(repo().join("weights"))
        .unwrap()
        .map(|e| e.unwrap().path().join("weights.json"))
        .filter(|p| p.is_file())
        .collect();
    weights.push(repo().join("weights/thesis_table_5_2.json"));
    for path in weights {
        let text = std::fs::read_to_string(&path).unwrap();
        for _ in 0..rounds() {
            let m = mutate(&text, &mut rng, JSON_HOSTILE);
            for plant in [PlantKind::Mass, PlantKind::Arm] {
                if let Ok((_, net)) = WeightsFile::parse(&m, plant) {
                    assert!(
                        net.params().iter().all(|v| v.is_finite()),
                        "{}: a network with a non-finite parameter loaded",
                        path.display()
                    );
                }
            }
        }
    }
    for path in files("maps", "csv") {
        let text = std::fs::read_to_string(&path).unwrap();
        for _ in 0..rounds() {
            let m = mutate(&text, &mut rng, HOSTILE);
            let _ = parse_map_csv(&m);
        }
    }
}
