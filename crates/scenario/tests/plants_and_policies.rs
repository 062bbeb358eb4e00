#![allow(clippy::float_cmp)] // parameters are copied, not computed: exact comparison

//! Arm scenarios and the three duty policies in scenario files.

use impadm::arm::ArmSetup;
use impadm::control::ControllerSpec;
use impadm::policy::Policy;
use impadm_scenario::{Override, Setup, load_str, load_str_at};
use std::path::Path;

const WEIGHTS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../weights/thesis_table_5_2.json"
);

fn sets(v: &[&str]) -> Vec<Override> {
    v.iter().map(|s| Override::parse(s).unwrap()).collect()
}

#[test]
fn an_arm_scenario_defaults_to_the_thesis_arm() {
    let s = load_str(
        "plant = \"arm\"\n[controller]\nkind = \"impedance\"\n[environment]\nstiffness = 1400\n",
        &[],
    )
    .unwrap();
    let Setup::Arm(a) = &s.runs[0].setup else {
        panic!("not an arm")
    };
    let mut want = ArmSetup::nominal(1400.0);
    want.sim.divergence_bound = 1.0;
    assert_eq!(a.arm, want.arm);
    assert_eq!(a.model, want.model);
    assert_eq!(a.servo, want.servo);
    assert_eq!(a.target, want.target);
    assert!(
        (a.initial - want.initial).norm() < 1e-15 && (a.wall_angle - want.wall_angle).abs() < 1e-15
    );
    assert_eq!(a.sim, want.sim);
    // The resolved document loads back to the same setup.
    let doc = toml::to_string(&s.runs[0].resolved).unwrap();
    let again = load_str(&doc, &[]).unwrap();
    assert_eq!(again.runs[0].setup, s.runs[0].setup, "{doc}");
}

#[test]
fn arm_errors_name_the_scenario_keys() {
    let base =
        "plant = \"arm\"\n[controller]\nkind = \"impedance\"\n[environment]\nstiffness = 1400\n";
    let err = |o: &[&str]| load_str(base, &sets(o)).unwrap_err().to_string();
    let e = err(&["arm.initial_angle_2_deg=0"]);
    assert!(
        e.contains("arm.initial_angle_2_deg = 0") && e.contains("singular"),
        "{e}"
    );
    let e = err(&["mass.mass=2"]);
    assert!(e.contains("mass") && e.contains("plant = \"arm\""), "{e}");
    let e = err(&["environment.angle_deg=nan"]);
    assert!(e.contains("environment.angle_deg = nan"), "{e}");
    let e = err(&["arm.link_length_1=-0.7"]);
    assert!(e.contains("arm.link_length_1 = -0.7"), "{e}");
    let e = err(&["model.point_mass_scale=inf"]);
    assert!(e.contains("model.point_mass_scale = inf"), "{e}");
    let mass =
        "plant = \"mass\"\n[controller]\nkind = \"impedance\"\n[environment]\nstiffness = 10\n";
    let e = load_str(mass, &sets(&["model.link_mass_scale=0.5"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("model") && e.contains("mass.model_mass"), "{e}");
}

#[test]
fn a_weights_file_gives_the_neural_policy() {
    let text = format!("[controller]\nweights = \"{WEIGHTS}\"\n[environment]\nstiffness = 700\n");
    let s = load_str(&text, &[]).unwrap();
    let ControllerSpec::Hybrid(Policy::Neural(net)) = &s.runs[0].controller else {
        panic!("{:?}", s.runs[0].controller)
    };
    assert_eq!(net.params()[0], -1338.19);
    assert_eq!(s.runs[0].name, "hybrid (neural)");
    // The same file refused for the arm, naming the mismatch.
    let e = load_str(&format!("plant = \"arm\"\n{text}"), &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controller.weights") && e.contains("plant = \"mass\""),
        "{e}"
    );
    // Missing and ambiguous.
    let e = load_str(
        "[controller]\nweights = \"nope.json\"\n[environment]\nstiffness = 1\n",
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("controller.weights") && e.contains("nope.json"),
        "{e}"
    );
    let e = load_str(&text, &sets(&["controller.duty=0.5"]))
        .unwrap_err()
        .to_string();
    assert!(e.contains("controller.policy"), "{e}");
    // An explicit policy settles it.
    let s = load_str(
        &text,
        &sets(&["controller.duty=0.5", "controller.policy=fixed"]),
    )
    .unwrap();
    assert!(matches!(
        s.runs[0].controller,
        ControllerSpec::Hybrid(Policy::Fixed(_))
    ));
}

#[test]
fn a_map_file_gives_the_map_policy_relative_to_the_scenario() {
    let dir = tempfile_dir();
    std::fs::write(
        dir.join("optimal.csv"),
        "stiffness,duty,cost\n10,0.95,1e-6\n3210,0.35,1e-6\n",
    )
    .unwrap();
    let text = "[controller]\nmap = \"optimal.csv\"\n[environment]\nstiffness = 1610\n";
    let s = load_str_at(text, &[], &dir).unwrap();
    let ControllerSpec::Hybrid(Policy::Map(m)) = &s.runs[0].controller else {
        panic!()
    };
    assert!((m.map.at(1610.0) - 0.65).abs() < 1e-12);
    let e = load_str_at(text, &[], Path::new("/nonexistent"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("controller.map"), "{e}");
    std::fs::remove_dir_all(dir).ok();
}

fn tempfile_dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("impadm-scn-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}
