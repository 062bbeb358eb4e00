//! Helpers shared by the scenario suites: the five-line base scenario, loading a scenario with
//! `--set` overrides, and checking that a refusal's message names what the user wrote.
#![allow(dead_code)]

pub mod mutation;

use impadm_scenario::{Override, Scenario, ScenarioError, load_str};

/// A complete five-line scenario: the 1-DOF mass, hybrid at n = 0.6, 1300 N/m.
pub const BASE: &str = r#"
plant = "mass"
[controller]
kind = "hybrid"
duty = 0.6
[environment]
stiffness = 1300
"#;

/// Loads `text` with the `--set` overrides `sets`.
pub fn load_with(text: &str, sets: &[&str]) -> Result<Scenario, ScenarioError> {
    let o: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    load_str(text, &o)
}

/// The message of a refusal (a panic if it was accepted).
pub fn message(r: Result<impl std::fmt::Debug, ScenarioError>) -> String {
    match r {
        Ok(v) => panic!("accepted: {v:?}"),
        Err(e) => e.to_string(),
    }
}

/// Asserts that `msg` mentions every needle.
pub fn has_all(msg: &str, needles: &[&str]) {
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} does not mention {n:?}");
    }
}

/// Asserts that `sets` applied to [`BASE`] fail with a message holding every `needle`.
pub fn fails_naming(sets: &[&str], needles: &[&str]) {
    let msg = match load_with(BASE, sets) {
        Ok(_) => panic!("{sets:?} was accepted"),
        Err(e) => e.to_string(),
    };
    for n in needles {
        assert!(
            msg.contains(n),
            "{sets:?}: message {msg:?} does not mention {n:?}"
        );
    }
}
