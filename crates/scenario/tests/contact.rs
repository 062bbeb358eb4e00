//! `[environment] contact`, `damping`, `exponent`, `gap` (MODEL §6a), and the shipped policies
//! in free space and at a stiff impact (issue 18).

#![allow(clippy::float_cmp)] // the values are read back exactly as written

mod common;

use common::{BASE, fails_naming, load_with};
use impadm::contact::Contact;
use impadm::control::{AnyController, ControllerSpec};
use impadm::mass::MassPlant;
use impadm::sim::{Sample, Simulation};
use impadm_scenario::{Override, Setup, load_file};
use std::path::Path;

fn contact_of(sets: &[&str]) -> Contact {
    let s = load_with(BASE, sets).unwrap();
    match &s.runs[0].setup {
        Setup::Mass(m) => m.contact,
        Setup::Arm(a) => a.contact,
    }
}

#[test]
fn the_contact_keys_select_the_law_and_default_to_the_bilateral_spring() {
    assert_eq!(contact_of(&[]), Contact::BILATERAL);
    assert_eq!(
        contact_of(&["environment.contact=\"bilateral\""]),
        Contact::BILATERAL
    );
    assert_eq!(
        contact_of(&[
            "environment.contact=\"spring_damper\"",
            "environment.damping=20",
            "environment.gap=0.05"
        ]),
        Contact::spring_damper(20.0, 0.05)
    );
    assert_eq!(
        contact_of(&[
            "environment.contact=\"hunt_crossley\"",
            "environment.damping=300"
        ]),
        Contact::hunt_crossley(300.0, 1.0, 0.0)
    );
    assert_eq!(
        contact_of(&[
            "environment.contact=\"hunt_crossley\"",
            "environment.exponent=1.5",
            "plant=\"arm\""
        ]),
        Contact::hunt_crossley(0.0, 1.5, 0.0)
    );
}

#[test]
fn bad_contact_settings_name_the_key_and_the_value() {
    fails_naming(
        &["environment.contact=\"sticky\""],
        &["environment.contact", "sticky", "hunt_crossley"],
    );
    fails_naming(
        &[
            "environment.contact=\"spring_damper\"",
            "environment.damping=-1",
        ],
        &["environment.damping", "-1"],
    );
    fails_naming(
        &[
            "environment.contact=\"spring_damper\"",
            "environment.gap=-0.1",
        ],
        &["environment.gap", "-0.1"],
    );
    fails_naming(
        &["environment.gap=0.1"],
        &["environment.gap", "0.1", "unilateral"],
    );
    fails_naming(&["environment.damping=5"], &["environment.damping", "5"]);
    fails_naming(
        &[
            "environment.contact=\"spring_damper\"",
            "environment.exponent=2",
        ],
        &["environment.exponent", "2", "hunt_crossley"],
    );
    fails_naming(
        &[
            "environment.contact=\"hunt_crossley\"",
            "environment.exponent=0",
        ],
        &["environment.exponent", "0"],
    );
    fails_naming(
        &[
            "environment.contact=\"hunt_crossley\"",
            "environment.damping=nan",
        ],
        &["environment.damping", "nan"],
    );
}

fn shipped(sets: &[&str]) -> impadm_scenario::Scenario {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/contact_mass.toml"
    ));
    let o: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    load_file(path, &o).unwrap()
}

#[test]
fn the_shipped_contact_scenario_is_a_hunt_crossley_wall_5_cm_away() {
    let s = shipped(&[]);
    let Setup::Mass(m) = &s.runs[0].setup else {
        panic!("not the mass")
    };
    assert_eq!(m.contact, Contact::hunt_crossley(1500.0, 1.0, 0.05));
}

/// Per sample: true force, measured force, duty, the estimate `(k̂, σ_k)` if the policy keeps one.
type Row = (f64, f64, f64, Option<(f64, f64)>);

/// Runs `spec` on `m` and returns, per sample, the true force, the measured force, the duty and
/// the policy's stiffness estimate `(k̂, σ_k)` if it keeps one.
fn trace(m: &impadm::mass::MassSetup, spec: &ControllerSpec) -> (impadm::sim::Outcome, Vec<Row>) {
    let plant: MassPlant = m.plant();
    let task = m.task();
    let mut c = AnyController::new(m.laws(), spec, &m.sim.timing, "x, ẋ, F̃").unwrap();
    let mut rows = Vec::new();
    let mut sim = Simulation::new(&plant, &mut c, &task, &m.sim);
    let mut last = (0.0, 0.0, 0.0);
    while !sim.is_done() {
        let mut obs = impadm::sim::FnObserver(|s: &Sample<'_, MassPlant>| {
            last = (s.force, s.measured, s.duty);
        });
        sim.step(&mut obs);
        let est = match sim.controller() {
            AnyController::Hybrid(h) => h
                .policy()
                .estimate()
                .map(|e| (e.stiffness, e.stiffness_std)),
            _ => None,
        };
        rows.push((last.0, last.1, last.2, est));
    }
    (sim.outcome(), rows)
}

#[test]
fn the_policies_see_free_space_and_survive_a_stiff_impact() {
    // 10 000 N/m, a step: the hardest impact of the report's grid, on the fresh seeds.
    for seed in [1001, 1005, 1010] {
        let seed = format!("seed={seed}");
        let s = shipped(&[
            "environment.stiffness=10000",
            "environment.damping=5000",
            "command={ kind = \"step\", amplitude = 0.3 }",
            &seed,
        ]);
        for run in &s.runs {
            let Setup::Mass(m) = &run.setup else {
                panic!("not the mass")
            };
            let (o, rows) = trace(m, &run.controller);
            assert!(o.stable(), "{}: {o:?}", run.name);
            assert!(o.cost.unwrap().is_finite());
            assert!(
                rows.iter()
                    .all(|r| r.2.is_finite() && (0.0..=1.0).contains(&r.2))
            );
            let first = rows.iter().position(|r| r.0 != 0.0).unwrap();
            assert!(first > 5, "{}: contact at sample {first}", run.name);
            let est = |k: usize| rows[k].3.unwrap();
            let after = first + 100;
            if run.name == "estimated map" {
                // As shipped (section 3b), the estimator regresses every sample. In free space
                // F̃ is noise about zero while x moves, so it reports a soft "environment"
                // (k̂ ≈ 0, what free space is), never a confident stiff one.
                for k in 20..first {
                    let (kh, std) = est(k);
                    assert!(
                        kh.is_finite() && kh - 2.0 * std < 500.0,
                        "{seed}, {k}: {kh} ± {std}"
                    );
                }
                // The finding (MODEL §6a, report section 9): through the bounces it fits one
                // line to contact and flight samples together, and is confidently wrong — 0.1 s
                // after the impact its k̂ + 2σ is still below the wall's 10 000 N/m.
                let (kh, std) = est(after);
                assert!(kh + 2.0 * std < 1e4, "{seed}: {kh} ± {std}");
            }
            if run.name == "estimated map, contact-aware" {
                // Told about the wall, it learns nothing in free space: the prior stays, so it
                // is not confident and the policy holds its default duty.
                for k in 0..first {
                    let (kh, std) = est(k);
                    assert!(
                        (kh - 1000.0).abs() < 1.0 && std > 9000.0,
                        "{seed}, {k}: {kh} ± {std}"
                    );
                }
                // 0.1 s after the impact it is within 10 % of k_e, and the duty near impedance.
                let (kh, _) = est(after);
                assert!((kh - 1e4).abs() < 1e3, "{seed}: k̂ = {kh}");
                assert!(rows[after].2 <= 0.1, "{seed}: n = {}", rows[after].2);
            }
        }
    }
}
