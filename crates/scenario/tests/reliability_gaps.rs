//! Issue 11 items 7 and 8 in the scenario formats: each test reproduces one reported gap (it
//! failed before the fix) and checks that the message names what the user wrote.

mod common;

use common::{BASE, has_all, load_with, message};
use impadm_scenario::stability::load_stability_str_at;
use impadm_scenario::train::load_train_str;
use impadm_scenario::{Override, load_str};
use std::path::Path;

/// Item 7: `duration = 1e-13` gave a run of 0 samples with cost 0, and a resolved file with
/// `duration = 0.0` that did not load again.
#[test]
fn a_duration_shorter_than_one_sample_is_refused() {
    let m = message(load_with(BASE, &["duration=1e-13"]));
    has_all(&m, &["duration", "1e-13", "one sample"]);
    let m = message(load_with(BASE, &["duration=4e-4"]));
    has_all(&m, &["duration", "0.0004"]);
    // One sample is a run.
    let s = load_with(BASE, &["duration=0.001", "sensor.delay=0"]).unwrap();
    let impadm_scenario::Setup::Mass(m) = &s.runs[0].setup else {
        panic!("not the mass")
    };
    assert_eq!(m.sim.samples, 1);
    let train = "plant = \"mass\"\n[training_set]\nduration = 1e-13\n";
    has_all(
        &message(load_train_str(train)),
        &["training_set.duration", "1e-13"],
    );
}

/// Item 7: text after a line break in a `--set` value was dropped (`v = 0.5\nw = 1` is two
/// keys, and only `v` was read).
#[test]
fn a_set_value_with_a_line_break_is_refused() {
    let e = Override::parse("controller.duty=0.5\nenvironment.stiffness = 10").unwrap_err();
    has_all(&e.to_string(), &["controller.duty", "line break"]);
    let e = Override::parse("controller.duty=0.5\r").unwrap_err();
    has_all(&e.to_string(), &["line break"]);
}

/// Item 8: `--set seed=99999999999999999999` became the string "99999999999999999999" and was
/// then refused as "invalid type: string".
#[test]
fn a_set_integer_out_of_range_is_named_as_such() {
    let e = Override::parse("seed=99999999999999999999").unwrap_err();
    has_all(
        &e.to_string(),
        &[
            "seed=99999999999999999999",
            "outside the range",
            "9223372036854775807",
        ],
    );
    assert!(Override::parse("seed=-99999999999999999999").is_err());
    // A word is still a string, and an integer in range an integer.
    assert_eq!(
        Override::parse("controller.kind=hybrid").unwrap().value,
        toml::Value::String("hybrid".into())
    );
    assert_eq!(
        Override::parse("seed=9223372036854775807").unwrap().value,
        toml::Value::Integer(i64::MAX)
    );
}

/// Item 8: `plant = 1` said "invalid type: unit variant, expected string only".
#[test]
fn a_name_of_the_wrong_type_names_the_value_and_the_choices() {
    let m = message(load_str(
        &BASE.replace("plant = \"mass\"", "plant = 1"),
        &[],
    ));
    has_all(&m, &["plant", "1", "`mass`", "`arm`"]);
    assert!(!m.contains("unit variant"), "{m}");
    let m = message(load_with(BASE, &["controller.kind=3"]));
    has_all(&m, &["controller.kind", "3", "hybrid", "impedance"]);
    let m = message(load_train_str("plant = true\n"));
    has_all(&m, &["plant", "true", "`mass`"]);
    let m = message(load_stability_str_at(
        "[setup]\nplant = 2\n[grid]\nstiffness = [10]\n",
        Path::new("."),
    ));
    has_all(&m, &["plant", "2", "`arm`"]);
}

const ARM: &str = r#"
plant = "arm"
[controller]
kind = "impedance"
[environment]
stiffness = 1300
"#;

/// Item 8: arm errors named the core's fields (`model.point_mass_1` where the user wrote
/// `model.point_mass_scale`, `servo.kp_1` where the file has `servo.kp`).
#[test]
fn arm_errors_name_the_keys_of_the_file() {
    let m = message(load_with(ARM, &["model.point_mass_scale=-1"]));
    has_all(&m, &["model.point_mass_scale", "-1"]);
    assert!(!m.contains("point_mass_1 ="), "{m}");
    let m = message(load_with(ARM, &["model.link_mass_scale=-0.5"]));
    has_all(&m, &["model.link_mass_scale", "-0.5"]);
    let m = message(load_with(ARM, &["model.motor_inertia_scale=-2"]));
    has_all(&m, &["model.motor_inertia_scale", "-2"]);
    let m = message(load_with(ARM, &["servo.kp=-5"]));
    has_all(&m, &["servo.kp", "-5"]);
    assert!(!m.contains("kp_1"), "{m}");
    let m = message(load_with(ARM, &["servo.kv=0"]));
    has_all(&m, &["servo.kv", "0"]);
    assert!(!m.contains("kv_1"), "{m}");
    let m = message(load_with(ARM, &["target.inertia=-1"]));
    has_all(&m, &["target.inertia", "-1"]);
    assert!(!m.contains("normal"), "{m}");
}

/// Item 7: `map`, `weights` and `duty` given to a pure controller were ignored silently.
#[test]
fn choices_a_pure_controller_ignores_are_warned_about() {
    let s = load_with(BASE, &["controller.kind=impedance"]).unwrap();
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    has_all(
        &s.warnings[0],
        &["controller.duty = 0.6", "ignored", "\"impedance\""],
    );
    let s = load_with(
        BASE,
        &[
            "controller.kind=admittance",
            "controller.map=optimal.csv",
            "controller.weights=w.json",
        ],
    )
    .unwrap();
    assert_eq!(s.warnings.len(), 3, "{:?}", s.warnings);
    has_all(&s.warnings[1], &["controller.map = \"optimal.csv\""]);
    has_all(&s.warnings[2], &["controller.weights = \"w.json\""]);
    assert!(load_with(BASE, &[]).unwrap().warnings.is_empty());
}

/// Item 7: a duplicated CSV column was used silently (the first of them).
#[test]
fn a_map_with_a_duplicated_column_is_refused() {
    let e = impadm_scenario::weights::parse_map_csv("stiffness,duty,duty\n10,0,1\n1600,1,0\n")
        .unwrap_err();
    has_all(&e, &["`duty` twice"]);
    assert!(impadm_scenario::weights::parse_map_csv("stiffness,duty\n10,0\n1600,1\n").is_ok());
}

/// Item 7: duties that quantise to one duty at a period gave two rows for one point.
#[test]
fn stability_duties_that_round_to_one_are_refused() {
    let text = |periods: &str, duties: &str| {
        format!(
            "[setup]\nplant = \"mass\"\n[grid]\nstiffness = [10]\nperiods = {periods}\ndelays = [0]\nduty = {duties}\n"
        )
    };
    let m = message(load_stability_str_at(
        &text("[0.02]", "[0, 0.5, 0.51]"),
        Path::new("."),
    ));
    has_all(
        &m,
        &[
            "grid.duty[2]",
            "0.51",
            "grid.duty[1] = 0.5",
            "grid.periods[0] = 0.02",
            "10/20",
        ],
    );
    // 0.3 and 0.4 differ at 20 samples but not at 2.
    let m = message(load_stability_str_at(
        &text("[0.002, 0.02]", "[0.3, 0.4]"),
        Path::new("."),
    ));
    has_all(
        &m,
        &["grid.duty[1]", "0.4", "grid.periods[0] = 0.002", "1/2"],
    );
    assert!(load_stability_str_at(&text("[0.002, 0.02]", "[0, 0.5, 1]"), Path::new(".")).is_ok());
}

/// Item 7: `fitness_limit = nan` was accepted, and `max_generations = 0` trained nothing and
/// logged `step = NaN`.
#[test]
fn training_settings_that_cannot_work_are_refused() {
    let cfg = |opt: &str| format!("plant = \"mass\"\n[optimizer]\nkind = \"ga\"\n{opt}\n");
    for v in ["nan", "inf", "-inf"] {
        let m = message(load_train_str(&cfg(&format!("fitness_limit = {v}"))));
        has_all(&m, &["optimizer.fitness_limit", v]);
    }
    let m = message(load_train_str(&cfg("max_generations = 0")));
    has_all(&m, &["optimizer.max_generations", "0", "at least 1"]);
    let cma = "plant = \"mass\"\n[optimizer]\nkind = \"cmaes\"\nmax_generations = 0\n";
    has_all(
        &message(load_train_str(cma)),
        &["optimizer.max_generations"],
    );
    let refine = "plant = \"mass\"\n[refine.optimizer]\nkind = \"cmaes\"\nfitness_limit = nan\n";
    has_all(
        &message(load_train_str(refine)),
        &["refine.optimizer.fitness_limit", "nan"],
    );
    assert!(load_train_str(&cfg("fitness_limit = 1e-6")).is_ok());
}

/// Item 6 (left over): loading a normalised config ran every fixed n on every run before the
/// caller could check anything else. `check_train_str` checks every key without a simulation;
/// `normalise` then computes the cost scales of the training and the validation set.
#[test]
fn a_normalised_config_is_checked_without_a_simulation() {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/mass.toml"),
    )
    .unwrap();
    let started = std::time::Instant::now();
    let checked = impadm_scenario::train::check_train_str(&text).unwrap();
    let seconds = started.elapsed().as_secs_f64();
    assert!(checked.normalises());
    let c = checked.config();
    assert!(
        c.set.cost_scale.is_empty(),
        "scales computed while checking"
    );
    let v = c.validation.as_ref().unwrap();
    assert!(v.set.cost_scale.is_empty());
    // Checking is parsing: far below the ~10^4 one-second runs the scales take.
    assert!(seconds < 2.0, "checking took {seconds} s");
    // A bad value after `normalise = true` is named by the check.
    let bad = text.replace("normalise = true\n", "normalise = true\npenalty = -1\n");
    has_all(
        &message(impadm_scenario::train::check_train_str(&bad)),
        &["training_set.penalty", "-1"],
    );
    // Normalising a small set fills the scales of both sets, one per (stiffness, step).
    let small = "plant = \"mass\"\n[training_set]\nstiffness = [10, 1610]\nduration = 0.2\nnormalise = true\n[validation]\nstiffness = [500]\ndraws = 1\n";
    let c = impadm_scenario::train::check_train_str(small)
        .unwrap()
        .normalise()
        .unwrap();
    assert_eq!(c.set.cost_scale.len(), 4);
    assert_eq!(c.validation.as_ref().unwrap().set.cost_scale.len(), 2);
    assert_eq!(c, load_train_str(small).unwrap());
}
