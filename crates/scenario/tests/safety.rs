//! `[safety]` and `[sensor.glitch]` (MODEL §17): read into the setup, echoed by the resolved
//! document, refused with the field and the value when wrong, and honoured by the runs.
#![allow(clippy::float_cmp)] // the values read are the values written

use impadm::RunLabel;
use impadm::safety::SafetyParams;
use impadm::sim::GlitchKind;
use impadm_scenario::{Setup, load_str};

const BASE: &str = "plant = \"mass\"\nseed = 1\n[controller]\nkind = \"hybrid\"\nduty = 0.6\n[environment]\nstiffness = 1300\n";

fn safety_of(s: &impadm_scenario::Scenario) -> SafetyParams {
    match &s.runs[0].setup {
        Setup::Mass(m) => m.safety,
        Setup::Arm(a) => a.safety,
    }
}

#[test]
fn the_safety_table_reaches_the_setup_and_round_trips() {
    let text = format!(
        "{BASE}[safety]\neffort_limit = 80\nsetpoint_velocity_limit = 0.5\nduty_step_limit = 0.2\nstale_after = 0.004\nforce_filter = 60\n[sensor]\nglitch = {{ kind = \"freeze\", start = 0.3, duration = 0.02 }}\n"
    );
    let s = load_str(&text, &[]).unwrap();
    let p = safety_of(&s);
    assert_eq!(p.effort_limit, Some(80.0));
    assert_eq!(p.setpoint_velocity_limit, Some(0.5));
    assert_eq!(p.setpoint_acceleration_limit, None);
    assert_eq!(p.duty_step_limit, Some(0.2));
    assert_eq!(p.stale_after, Some(0.004));
    assert_eq!(p.force_filter, Some(60.0));
    assert_eq!(p.retarget_time, 0.1);
    let Setup::Mass(m) = &s.runs[0].setup else {
        unreachable!()
    };
    let g = m.sim.glitch.unwrap();
    assert_eq!(
        (g.kind, g.start, g.duration),
        (GlitchKind::Freeze, 0.3, 0.02)
    );
    let doc = toml::to_string(&s.runs[0].resolved).unwrap();
    assert!(
        doc.contains("[safety]") && doc.contains("retarget_time = 0.1"),
        "{doc}"
    );
    assert_eq!(load_str(&doc, &[]).unwrap().runs[0].setup, s.runs[0].setup);
    // Without the table every guard is off and the resolved document has none.
    let plain = load_str(BASE, &[]).unwrap();
    assert!(safety_of(&plain).is_off());
    assert!(
        !toml::to_string(&plain.runs[0].resolved)
            .unwrap()
            .contains("safety")
    );
}

#[test]
fn bad_guards_name_their_field_and_value() {
    for (table, field, value) in [
        ("effort_limit = -3", "safety.effort_limit", "-3"),
        ("duty_step_limit = 1.5", "safety.duty_step_limit", "1.5"),
        ("force_filter = 700", "safety.force_filter", "700"),
        ("retarget_time = -1", "safety.retarget_time", "-1"),
    ] {
        let e = load_str(&format!("{BASE}[safety]\n{table}\n"), &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains(field) && e.contains(value), "{table}: {e}");
    }
    let e = load_str(&format!("{BASE}[safety]\neffort_limt = 3\n"), &[])
        .unwrap_err()
        .to_string();
    assert!(e.contains("effort_limt"), "{e}");
    let e = load_str(
        &format!("{BASE}[sensor]\nglitch = {{ kind = \"nan\", start = 0.3, duration = 0 }}\n"),
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("sensor.glitch.duration"), "{e}");
    let e = load_str(
        &format!("{BASE}[sensor]\nglitch = {{ kind = \"spike\", start = 0.3, duration = 0.1 }}\n"),
        &[],
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("spike"), "{e}");
}

#[test]
fn the_shipped_glitch_scenarios_diverge_unguarded_and_finish_guarded() {
    for rel in ["safety_mass_glitch.toml", "safety_arm_glitch.toml"] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenarios")
            .join(rel);
        let s = impadm_scenario::load_file(&path, &[]).unwrap();
        let run = |name: &str| {
            let r = s.runs.iter().find(|r| r.name.starts_with(name)).unwrap();
            match &r.setup {
                Setup::Mass(m) => m.run_spec(&r.controller, &mut ()).unwrap(),
                Setup::Arm(a) => a.run_spec(&r.controller, &mut ()).unwrap(),
            }
        };
        let (clean, bare, guarded) = (run("no fault"), run("unguarded"), run("guarded"));
        assert_eq!(bare.label, RunLabel::Diverged, "{rel}");
        assert_eq!(guarded.label, RunLabel::Converged, "{rel}");
        let ratio = guarded.cost.unwrap() / clean.cost.unwrap();
        assert!((1.0..1.5).contains(&ratio), "{rel}: {ratio}");
    }
}
