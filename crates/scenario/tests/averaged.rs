//! `[controller] kind = "averaged"`: averaged control (thesis §2.6.1, MODEL §9a).
#![allow(clippy::float_cmp)] // exact values are the claim

use impadm::control::{ControllerSpec, Mixing};
use impadm::policy::Policy;
use impadm_scenario::{Setup, load_str};

const BASE: &str = "plant = \"mass\"\n[controller]\nkind = \"averaged\"\nduty = 0.6\n[environment]\nstiffness = 1300\n";

fn mixing(s: &impadm_scenario::Scenario) -> Mixing {
    match &s.runs[0].setup {
        Setup::Mass(m) => m.sim.timing.mixing,
        Setup::Arm(a) => a.sim.timing.mixing,
    }
}

#[test]
fn averaged_sets_the_mixing_keeps_the_policy_and_names_the_run() {
    let s = load_str(BASE, &[]).unwrap();
    assert_eq!(mixing(&s), Mixing::Average);
    assert!(matches!(
        s.runs[0].controller,
        ControllerSpec::Hybrid(Policy::Fixed(d)) if d.0 == 0.6
    ));
    assert_eq!(s.runs[0].name, "averaged n=0.60");
    let hybrid = load_str(&BASE.replace("averaged", "hybrid"), &[]).unwrap();
    assert_eq!(mixing(&hybrid), Mixing::Switch);
    assert_eq!(hybrid.runs[0].name, "hybrid n=0.60");
    // Both plants; the resolved document loads back to the same setup.
    let arm = load_str(&BASE.replace("\"mass\"", "\"arm\""), &[]).unwrap();
    assert_eq!(mixing(&arm), Mixing::Average);
    let doc = toml::to_string(&s.runs[0].resolved).unwrap();
    assert!(doc.contains("kind = \"averaged\""), "{doc}");
    assert_eq!(load_str(&doc, &[]).unwrap().runs[0].setup, s.runs[0].setup);
}

#[test]
fn averaged_needs_a_duty_and_refuses_the_reset_by_name() {
    let e = load_str(&BASE.replace("duty = 0.6\n", ""), &[])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controller.duty") && e.contains("averaged"),
        "{e}"
    );
    let e = load_str(
        &BASE.replace("duty = 0.6", "duty = 0.6\nfull_duty = \"reset\""),
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("controller.full_duty") && e.contains("reset"),
        "{e}"
    );
    let e = load_str(&BASE.replace("averaged", "averagd"), &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("averagd"), "{e}");
}

#[test]
fn averaged_runs_and_differs_from_switching() {
    let run = |text: &str| {
        let s = load_str(text, &[]).unwrap();
        let Setup::Mass(m) = &s.runs[0].setup else {
            unreachable!()
        };
        m.run_spec(&s.runs[0].controller, &mut ())
            .unwrap()
            .cost
            .unwrap()
    };
    let (av, sw) = (run(BASE), run(&BASE.replace("averaged", "hybrid")));
    assert!(av.is_finite() && sw.is_finite());
    assert_ne!(av, sw);
}
