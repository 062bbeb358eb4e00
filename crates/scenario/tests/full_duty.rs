//! `[controller] full_duty`: what the hybrid does at `n = 1`.

use impadm::control::FullDuty;
use impadm_scenario::{Setup, load_str};

fn full_duty(text: &str) -> FullDuty {
    let s = load_str(text, &[]).unwrap();
    match &s.runs[0].setup {
        Setup::Mass(m) => m.sim.timing.full_duty,
        Setup::Arm(a) => a.sim.timing.full_duty,
    }
}

#[test]
fn full_duty_defaults_to_admittance_and_reads_reset() {
    let base = "plant = \"mass\"\n[controller]\nduty = 1.0\n[environment]\nstiffness = 10\n";
    assert_eq!(full_duty(base), FullDuty::Admittance);
    let reset = base.replace("duty = 1.0", "duty = 1.0\nfull_duty = \"reset\"");
    assert_eq!(full_duty(&reset), FullDuty::Reset);
    let arm = reset.replace("plant = \"mass\"", "plant = \"arm\"");
    assert_eq!(full_duty(&arm), FullDuty::Reset);
    // The resolved document keeps it and loads back to the same setup.
    let s = load_str(&reset, &[]).unwrap();
    let doc = toml::to_string(&s.runs[0].resolved).unwrap();
    assert!(doc.contains("full_duty = \"reset\""), "{doc}");
    assert_eq!(load_str(&doc, &[]).unwrap().runs[0].setup, s.runs[0].setup);
}

#[test]
fn a_bad_full_duty_names_the_key_and_the_value() {
    let text = "plant = \"mass\"\n[controller]\nduty = 1.0\nfull_duty = \"resett\"\n";
    let e = load_str(text, &[]).unwrap_err().to_string();
    assert!(e.contains("full_duty") && e.contains("resett"), "{e}");
}
