//! `[controller.estimator]` and `[controller.supervisor]`: the estimated-map policy and the
//! oscillation supervisor from a scenario (MODEL §12a).

#![allow(clippy::float_cmp)] // the values are read back exactly as written

use impadm::control::ControllerSpec;
use impadm::policy::Policy;
use impadm_scenario::{Setup, load_str, load_str_at};
use std::path::Path;

fn maps() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../maps"))
}

fn cost(s: &impadm_scenario::Scenario) -> Option<f64> {
    let r = &s.runs[0];
    match &r.setup {
        Setup::Mass(m) => m.run_spec(&r.controller, &mut ()).unwrap().cost,
        Setup::Arm(a) => a.run_spec(&r.controller, &mut ()).unwrap().cost,
    }
}

const MASS: &str = "plant = \"mass\"\nseed = 1001\n[controller]\nmap = \"mass_optimal.csv\"\n\
                    [controller.estimator]\nforgetting = 0.98\n[environment]\nstiffness = 2000\n";

#[test]
fn an_estimator_table_with_a_map_selects_the_estimated_policy_and_resolves_every_value() {
    let s = load_str_at(MASS, &[], maps()).unwrap();
    let ControllerSpec::Hybrid(Policy::Estimated(p)) = &s.runs[0].controller else {
        panic!("{:?}", s.runs[0].controller.label());
    };
    assert_eq!(p.estimator().params().forgetting, 0.98);
    // The sensor's delay at T = 1 ms is 2 samples; its noise 1 N.
    assert_eq!(p.estimator().params().delay_samples, 2.0);
    assert_eq!(p.estimator().params().noise, 1.0);
    let doc = toml::to_string(&s.runs[0].resolved).unwrap();
    for key in [
        "policy = \"estimated\"",
        "forgetting = 0.98",
        "default_duty = 0.95",
    ] {
        assert!(doc.contains(key), "{key} missing from\n{doc}");
    }
    // The resolved file loads back and repeats the run bit for bit.
    let again = load_str(&doc, &[]).unwrap();
    assert_eq!(again.runs[0].setup, s.runs[0].setup);
    assert_eq!(cost(&again), cost(&s));
    assert!(cost(&s).is_some());
}

#[test]
fn the_supervisor_wraps_any_hybrid_policy_and_the_arm_estimates_along_the_wall_normal() {
    let text = MASS.replace(
        "[environment]",
        "[controller.supervisor]\nstep_down = 0.5\n[environment]",
    );
    let s = load_str_at(&text, &[], maps()).unwrap();
    let ControllerSpec::Hybrid(Policy::Supervised(sup)) = &s.runs[0].controller else {
        panic!("{}", s.runs[0].controller.label());
    };
    assert!(matches!(sup.inner, Policy::Estimated(_)));
    assert_eq!(sup.supervisor.params().step_down, 0.5);
    assert_eq!(
        s.runs[0].controller.label(),
        "hybrid (estimated map) + supervisor"
    );
    let doc = toml::to_string(&s.runs[0].resolved).unwrap();
    assert!(
        doc.contains("[controller.supervisor]") || doc.contains("supervisor"),
        "{doc}"
    );
    assert_eq!(cost(&load_str(&doc, &[]).unwrap()), cost(&s));
    // On a fixed duty, empty table: the defaults.
    let fixed = "plant = \"mass\"\n[controller]\nduty = 1.0\nsupervisor = {}\n[environment]\nstiffness = 5000\n";
    let s = load_str(fixed, &[]).unwrap();
    assert_eq!(s.runs[0].controller.label(), "hybrid n=1.00 + supervisor");
    // The arm: the estimate converges to the wall's stiffness along its normal.
    let arm = MASS
        .replace("plant = \"mass\"", "plant = \"arm\"")
        .replace("mass_optimal", "arm_optimal");
    let s = load_str_at(&arm, &[], maps()).unwrap();
    let r = &s.runs[0];
    let Setup::Arm(a) = &r.setup else { panic!() };
    let ControllerSpec::Hybrid(policy) = &r.controller else {
        panic!()
    };
    let mut c = impadm::control::Hybrid::for_timing(a.laws(), policy.clone(), &a.sim.timing);
    let out = a.run_with(&mut c, &mut ());
    assert!(out.cost.is_some());
    let e = c.policy().estimate().unwrap();
    assert!((e.stiffness - 2000.0).abs() < 0.1 * 2000.0, "{e:?}");
}

#[test]
fn bad_estimator_and_supervisor_settings_name_the_key_and_the_value() {
    let err = |text: &str| load_str_at(text, &[], maps()).unwrap_err().to_string();
    let e = err(&MASS.replace("forgetting = 0.98", "forgetting = 1.5"));
    assert!(
        e.contains("controller.estimator.forgetting") && e.contains("1.5"),
        "{e}"
    );
    let e = err(&MASS.replace("forgetting = 0.98", "default_duty = -0.1"));
    assert!(
        e.contains("controller.estimator.default_duty") && e.contains("-0.1"),
        "{e}"
    );
    let e = err(&MASS.replace("forgetting = 0.98", "forgeting = 0.9"));
    assert!(e.contains("forgeting"), "{e}");
    let e = err(&MASS.replace("map = \"mass_optimal.csv\"\n", ""));
    assert!(e.contains("controller.map"), "{e}");
    let e = err(&MASS.replace("map = \"mass_optimal.csv\"", "duty = 0.5"));
    assert!(
        e.contains("controller.estimator") && e.contains("\"fixed\""),
        "{e}"
    );
    let e = err(&MASS.replace(
        "[environment]",
        "[controller.supervisor]\nstep_up = 2\n[environment]",
    ));
    assert!(
        e.contains("controller.supervisor.step_up") && e.contains('2'),
        "{e}"
    );
    let e = err(
        "plant = \"mass\"\n[controller]\nkind = \"admittance\"\nsupervisor = {}\n[environment]\nstiffness = 10\n",
    );
    assert!(
        e.contains("controller.supervisor") && e.contains("duty = 1"),
        "{e}"
    );
    // A delay the estimator cannot align is refused naming the sensor's delay.
    let e = err(&MASS.replace("[environment]", "[sensor]\ndelay = 0.1\n[environment]"));
    assert!(e.contains("sensor.delay") && e.contains("0.1"), "{e}");
}
