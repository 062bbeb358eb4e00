//! Every bad input names its key and its value (issue: "Bad input gets a clear error naming the
//! key and the value").

mod common;

use common::{BASE, fails_naming};
use impadm_scenario::{Override, ScenarioError, load_str};

/// [`BASE`] with the `--set` overrides `sets`.
fn load_with(sets: &[&str]) -> Result<impadm_scenario::Scenario, ScenarioError> {
    common::load_with(BASE, sets)
}

#[test]
fn the_five_line_scenario_loads_with_nominal_defaults() {
    let s = load_with(&[]).unwrap();
    assert_eq!(s.runs.len(), 1);
    let impadm_scenario::Setup::Mass(m) = &s.runs[0].setup else {
        panic!("not a mass")
    };
    assert_eq!(m, &{
        let mut n = impadm::mass::MassSetup::nominal(1300.0);
        n.sim.seed = 0;
        n
    });
}

#[test]
fn unknown_keys_are_named() {
    fails_naming(&["controller.dutty=0.5"], &["controller", "dutty"]);
    fails_naming(&["sensr.delay=0.1"], &["sensr"]);
    fails_naming(
        &["environment.stiffness={ kind = \"ramp\", from = 1, to = 2, end = 1, tau = 3 }"],
        &["environment.stiffness", "tau"],
    );
}

#[test]
fn negative_stiffness_is_rejected() {
    fails_naming(
        &["environment.stiffness=-5"],
        &["environment.stiffness", "-5"],
    );
    fails_naming(
        &["environment.stiffness={ kind = \"piecewise\", times = [0, 1], values = [10, -3] }"],
        &["environment.stiffness.values[1]", "-3"],
    );
}

#[test]
fn non_positive_masses_gains_and_periods_are_rejected() {
    fails_naming(&["mass.mass=0"], &["mass.mass", "0"]);
    fails_naming(&["mass.model_mass=-0.8"], &["mass.model_mass", "-0.8"]);
    fails_naming(&["target.inertia=-1"], &["target.inertia", "-1"]);
    fails_naming(&["target.stiffness=0"], &["target.stiffness"]);
    fails_naming(&["servo.kp=-1e6"], &["servo.kp", "-1000000"]);
    fails_naming(&["servo.kv=0"], &["servo.kv"]);
    fails_naming(&["controller.period=0"], &["controller.period", "0"]);
    fails_naming(
        &["timing.sample_period=-0.001"],
        &["timing.sample_period", "-0.001"],
    );
    fails_naming(&["duration=0"], &["duration", "0"]);
}

#[test]
fn a_switching_period_that_is_not_a_multiple_of_t_is_rejected() {
    fails_naming(
        &["controller.period=0.0205"],
        &["controller.period", "0.0205", "multiple"],
    );
}

#[test]
fn negative_delay_and_noise_are_rejected() {
    fails_naming(&["sensor.delay=-0.002"], &["sensor.delay", "-0.002"]);
    fails_naming(&["sensor.noise=-1"], &["sensor.noise", "-1"]);
}

#[test]
fn nan_and_infinity_are_rejected() {
    fails_naming(
        &["environment.stiffness=nan"],
        &["environment.stiffness", "nan"],
    );
    fails_naming(&["mass.viscous=inf"], &["mass.viscous", "inf"]);
    fails_naming(&["command.amplitude=-inf"], &["command.amplitude", "-inf"]);
}

#[test]
fn zero_substeps_is_rejected() {
    fails_naming(&["timing.substeps=0"], &["timing.substeps", "0"]);
    fails_naming(&["timing.substeps=-3"], &["timing.substeps", "-3"]);
}

#[test]
fn duty_outside_the_unit_interval_is_rejected() {
    fails_naming(
        &["controller.duty=1.2"],
        &["controller.duty", "1.2", "[0, 1]"],
    );
    fails_naming(&["controller.duty=-0.1"], &["controller.duty", "-0.1"]);
}

#[test]
fn wrong_types_and_missing_keys_are_named() {
    fails_naming(
        &["environment.stiffness=soft"],
        &["environment.stiffness", "string"],
    );
    fails_naming(&["controller.kind=pid"], &["controller.kind", "pid"]);
    let e = load_str(
        "[controller]\nkind = \"hybrid\"\n[environment]\nstiffness = 10\n",
        &[],
    )
    .unwrap_err();
    assert!(e.to_string().contains("controller.duty"), "{e}");
    let e = load_str("[controller]\nkind = \"impedance\"\n", &[]).unwrap_err();
    assert!(e.to_string().contains("environment.stiffness"), "{e}");
}

#[test]
fn syntax_errors_give_the_line() {
    let e = load_str("plant = \"mass\"\n[controller\nkind = 1\n", &[]).unwrap_err();
    assert!(matches!(e, ScenarioError::Syntax(_)), "{e:?}");
    assert!(e.to_string().contains("line 2"), "{e}");
}

#[test]
fn delay_longer_than_the_run_is_rejected() {
    fails_naming(&["sensor.delay=2"], &["sensor.delay", "2"]);
}

#[test]
fn runs_override_the_base_and_overrides_win() {
    let text = format!(
        "{BASE}\n[[runs]]\nname = \"imp\"\ncontroller = {{ kind = \"impedance\" }}\n[[runs]]\nname = \"hyb\"\n"
    );
    let s = load_str(&text, &[Override::parse("controller.duty=0.3").unwrap()]).unwrap();
    assert_eq!(s.runs.len(), 2);
    assert_eq!(
        s.runs[0].controller,
        impadm::control::ControllerKind::Impedance.into()
    );
    assert_eq!(
        s.runs[1].controller,
        impadm::control::ControllerKind::Hybrid { duty: 0.3 }.into()
    );
    let s = load_str(
        &text,
        &[Override::parse("runs.imp.environment.stiffness=10").unwrap()],
    )
    .unwrap();
    let (impadm_scenario::Setup::Mass(a), impadm_scenario::Setup::Mass(b)) =
        (&s.runs[0].setup, &s.runs[1].setup)
    else {
        panic!("not mass runs")
    };
    assert_eq!(a.stiffness.constant(), Some(10.0));
    assert_eq!(b.stiffness.constant(), Some(1300.0));
    let e = load_str(&text, &[Override::parse("runs.nope.seed=1").unwrap()]).unwrap_err();
    assert!(e.to_string().contains("nope"), "{e}");
    let dup = format!("{BASE}\n[[runs]]\nname = \"a\"\n[[runs]]\nname = \"a\"\n");
    assert!(
        load_str(&dup, &[])
            .unwrap_err()
            .to_string()
            .contains("two runs")
    );
}

#[test]
fn the_resolved_document_loads_back_to_the_same_runs() {
    let s = load_with(&[
        "command.kind=ramp",
        "command.amplitude=0.3",
        "command.rise=0.2",
    ])
    .unwrap();
    let doc = toml::to_string(&s.runs[0].resolved).unwrap();
    let again = load_str(&doc, &[]).unwrap();
    assert_eq!(
        again.runs[0].setup, s.runs[0].setup,
        "resolved document:\n{doc}"
    );
    assert_eq!(again.runs[0].controller, s.runs[0].controller);
}

#[test]
#[ignore = "prints the messages for a human to read"]
fn print_messages() {
    for s in [
        "controller.dutty=0.5",
        "environment.stiffness=-5",
        "controller.period=0.0205",
        "timing.substeps=-3",
        "environment.stiffness=soft",
        "controller.kind=pid",
        "mass.viscous=inf",
        "environment.stiffness={ kind = \"ramp\", from = 1, to = 2, end = 1, tau = 3 }",
        "command.kind=ramp",
    ] {
        println!("{s}\n   -> {}", load_with(&[s]).unwrap_err());
    }
}

/// A target impedance the reference integrator cannot resolve at the plant step is refused up
/// front, naming the field as written (bug report: `[target] damping = 3e4` gave a NaN cost
/// reported as a stable run; `target.inertia = 8e-8` on the arm likewise).
#[test]
fn a_target_too_fast_for_the_plant_step_is_refused() {
    fails_naming(
        &["controller.kind=\"admittance\"", "target.damping=3e4"],
        &["target.damping = 30000: ", "plant step", "RK4"],
    );
    // More substeps make the same target resolvable (h = 1e-5 s: 3.75 → 0.375).
    load_with(&["target.damping=3e4", "timing.substeps=100"]).unwrap();
    let arm = r#"
plant = "arm"
[controller]
kind = "admittance"
[environment]
stiffness = 3200
[target]
inertia = 8e-8
"#;
    let msg = load_str(arm, &[]).map(|_| ()).unwrap_err().to_string();
    assert!(msg.contains("target.inertia = 8e-8: "), "{msg}");
}
