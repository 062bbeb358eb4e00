//! Issue 11 item 9 (part): a mutation fuzz over the shipped scenario, training-config,
//! stability-config, weights and map files. Each mutation replaces one number of a shipped file
//! with a hostile value (0, negatives, 1e-13, 1e300, nan, inf, integers past 2^53, …) or
//! deletes a line; loading must not panic, and whatever loads must write a resolved document
//! that loads again. Deterministic (a fixed-seed generator); `IMPADM_FUZZ_ROUNDS` sets the
//! mutations per file (default 40: a few seconds).
//!
//! Training configs with a normalised set are left out (loading one runs every fixed n).
//! Not covered here: the checkpoint format (internal to the CLI) and the simulation outputs
//! (NaN/inf, `stable` without a finite cost), which need runs of the CLI.

use impadm_scenario::stability::load_stability_str_at;
use impadm_scenario::train::load_train_str;
use impadm_scenario::weights::{WeightsFile, parse_map_csv};
use impadm_scenario::{PlantKind, load_str_at};
use std::path::{Path, PathBuf};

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

/// xorshift64*: a fixed, dependency-free stream.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

const HOSTILE: &[&str] = &[
    "0",
    "-1",
    "-0.5",
    "1e-13",
    "1e300",
    "-1e300",
    "nan",
    "inf",
    "-inf",
    "9007199254740993",
    "99999999999999999999",
    "0.0",
    "1",
    "2",
    "1e5",
    "\"x\"",
    "[]",
    "true",
];

/// Byte ranges of the numbers in `text` (digits with an optional sign, point and exponent).
fn numbers(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'));
        if starts {
            let s = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            let mut j = i;
            while j < b.len() && (b[j].is_ascii_digit() || b".eE_+-".contains(&b[j])) {
                j += 1;
            }
            out.push((s, j));
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// One mutation of `text`: a number replaced by a hostile value, or a line deleted.
fn mutate(text: &str, rng: &mut Rng, hostile: &[&str]) -> String {
    let nums = numbers(text);
    if nums.is_empty() || rng.below(5) == 0 {
        let lines: Vec<&str> = text.lines().collect();
        let k = rng.below(lines.len().max(1));
        return lines
            .iter()
            .enumerate()
            .filter(|&(i, _)| i != k)
            .map(|(_, l)| *l)
            .collect::<Vec<_>>()
            .join("\n");
    }
    let (s, e) = nums[rng.below(nums.len())];
    format!(
        "{}{}{}",
        &text[..s],
        hostile[rng.below(hostile.len())],
        &text[e..]
    )
}

fn rounds() -> usize {
    std::env::var("IMPADM_FUZZ_ROUNDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40)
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
        // A normalised training set runs every fixed n at load (its cost scale): too slow here.
        if text.contains("normalise") {
            continue;
        }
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
            } else if let Ok(c) = load_train_str(&m)
                && let Err(e) = load_train_str(&c.resolved_toml())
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
    let json_hostile = &[
        "0", "-1", "1e308", "-1e308", "1e999", "null", "\"x\"", "[]", "1.5",
    ];
    let mut weights: Vec<PathBuf> = std::fs::read_dir(repo().join("weights"))
        .unwrap()
        .map(|e| e.unwrap().path().join("weights.json"))
        .filter(|p| p.is_file())
        .collect();
    weights.push(repo().join("weights/thesis_table_5_2.json"));
    for path in weights {
        let text = std::fs::read_to_string(&path).unwrap();
        for _ in 0..rounds() {
            let m = mutate(&text, &mut rng, json_hostile);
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
