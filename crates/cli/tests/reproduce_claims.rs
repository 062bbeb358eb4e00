//! The report's claims that hold in the full run (docs/CLAIMS.md), checked on the full-mode
//! sections that run in seconds: fixed duty cycles, the reference and the ideal case, the reset at n = 1, averaged control, the trained policies, the held-out grid,
//! time-varying stiffness, robustness, specialised training, command profiles and contact transitions. (The optimal-n and
//! stability sections' claims are checked by `sweep_claims.rs` and `stability_claims.rs` /
//! `stability_arm_claims.rs` in the core crate, on the same computations.)
//!
//! The test also pins the findings: the claims the report states do *not* hold here. If one of
//! them starts to hold (or a holding one fails), docs/CLAIMS.md and the report text are out of
//! date, and this test says which.

use std::path::Path;
use std::process::Command;

/// Claims (by the start of their statement) that hold in our simulator.
const HOLD: &[&str] = &[
    "In soft contact (10 N/m) admittance control beats impedance control",
    "In soft contact the hybrid improves as n tends to 1",
    "In stiff contact (3200 N/m) impedance control beats admittance",
    "In stiff contact admittance control keeps oscillating while impedance",
    "At an intermediate stiffness (1300 N/m) some n in (0, 1) beats both",
    "The best fixed n decreases as the stiffness rises",
    "Arm, soft wall (10 N/m): n = 1 gives a better error than n = 0",
    "Arm, stiff wall (3200 N/m): n = 0 gives a better error than n = 1",
    "Arm, intermediate wall (1400 N/m): the hybrid can do better than both",
    "1-DOF: the adaptive hybrid beats both pure controllers in at least 90",
    "1-DOF: the adaptive hybrid is comparable to the best fixed n at each",
    "Figs 6.10–6.11 — 1-DOF, piecewise-constant k_e, unit steps: on fresh",
    "Arm, piecewise-constant k_e (10 → 3000 → 300 → 2000 N/m), 0.5 m",
    "A network trained at the known stiffness (1600 N/m) beats the best",
    "1-DOF: the reset makes n = 1 better behaved than pure admittance in stiff",
    "1-DOF: the reset enlarges the stable range of n = 1",
    // Section 2b (averaged control).
    "1-DOF: averaged control is less stable than pure admittance",
    "1-DOF: switching is more stable than averaging at the same n",
    "1-DOF: averaged control does not interpolate between the laws",
    "arm: averaged control is less stable than pure admittance",
    "arm: switching is more stable than averaging at the same n",
    "arm: averaged control does not interpolate between the laws",
    "The reference settles at the desired impedance's equilibrium",
    "Without uncertainty, delay and uncompensated friction, impedance control",
    // Section 3b (estimation).
    "1-DOF: the estimate tracks a jump of k_e",
    "arm: with the supervisor no run diverges",
    "arm: the estimate tracks a jump of k_e",
    // Section 9 (contact transitions): the premise at the two ends.
    "At a stiff impact (10000 N/m) impedance control is gentler than admittance",
    "In soft contact (10 N/m) admittance control is more accurate than impedance after",
    "Contact, arm: at a stiff impact (10000 N/m) impedance control is gentler",
    "Contact, arm: in soft contact (10 N/m) admittance control is more accurate",
    "Contact, arm, estimated map: keeps admittance's accuracy in soft contact",
    // Section 3c (training studies).
    "Training on the forward step only gives poor performance",
    "Two separate steps are the most suitable training command",
    "The final network improves on the thesis's intermediate weights",
    "Arm: narrowing the bounds around the first solution improves it",
];

/// Claims the report states and that do not hold here: the findings of docs/CLAIMS.md.
const FINDINGS: &[&str] = &[
    // Section 3c: the double step's networks are not split into the thesis's classes, and the
    // 1-DOF second stage changes almost nothing on fresh seeds.
    "With the double step, the GA finds different classes",
    "The second stage, within bounds narrowed around the first stage's solution",
    "The second stage improves on the first over the stiffness set",
    "1-DOF: the network's n settles near the best fixed n at each",
    "arm: the adaptive hybrid beats both pure controllers in at least 80 %",
    "arm: the adaptive hybrid is comparable to the best fixed n at each",
    "Arm: in soft contact (10 N/m) the network chooses pure admittance —",
    "Arm: along the wall the adaptive hybrid's largest error is around 1",
    "Figs 6.12–6.13 — 1-DOF, exponential k_e, one unit step: on fresh",
    "Figs 6.14–6.15 — arm, from 4500 N/m exponentially softer, 0.7 m step:",
    "Arm, k_e drifting 3000 → 10 → 3000 N/m, one 0.5 m step: on fresh",
    "1-DOF at 5000 N/m (outside the training range): the adaptive hybrid",
    "1-DOF, increased uncertainty: the adaptive hybrid beats both pure",
    "1-DOF, increased uncertainty: the adaptive hybrid performs similarly",
    "arm, increased uncertainty: the adaptive hybrid beats both pure",
    "arm, increased uncertainty: the adaptive hybrid performs similarly to",
    "1-DOF: the step-trained policy beats both pure controllers in at",
    "arm: the step-trained policy beats both pure controllers in at least",
    "1-DOF, recommended policy: beats both pure controllers",
    "1-DOF, recommended policy: its median J",
    "1-DOF, thesis procedure policy: beats both",
    "1-DOF, thesis procedure policy: its median J",
    "arm, thesis procedure policy: beats both",
    "arm, thesis procedure policy: its median J",
    "arm, recommended protocol, not shipped policy: beats both",
    "arm, recommended protocol, not shipped policy: its median J",
    "1-DOF: at 10 N/m the reset makes n = 1 better than pure admittance",
    "arm: at 10 N/m the reset makes n = 1 better than pure admittance",
    "arm: the reset makes n = 1 better behaved than pure admittance in stiff",
    "arm: the reset enlarges the stable range of n = 1",
    // Section 3b (estimation): targets of this project that the estimated map misses.
    "1-DOF: the estimate is within 10 % of k_e within 100 ms",
    "1-DOF: the estimated map's median J is within 1.15×",
    "1-DOF: with the supervisor no run diverges",
    "1-DOF: the estimated map meets the out-of-sample target",
    "1-DOF: on every time-varying profile the estimated map",
    "arm: the estimate is within 10 % of k_e within 100 ms",
    "arm: the estimated map's median J is within 1.15×",
    "arm: the estimated map meets the out-of-sample target",
    "arm: on every time-varying profile the estimated map",
    "1-DOF: admittance under the supervisor converges in every run",
    "arm: admittance under the supervisor converges in every run",
    // Section 9 (contact transitions): issue 18's expectation holds for no policy on either plant.
    "Contact, network: keeps admittance's accuracy in soft contact",
    "Contact, network: keeps impedance's gentleness at a stiff impact",
    "Contact, network: its median J is within 1.15×",
    "Contact, estimated map: keeps admittance's accuracy in soft contact",
    "Contact, estimated map: keeps impedance's gentleness at a stiff impact",
    "Contact, estimated map: its median J is within 1.15×",
    "Contact, contact-aware estimated map: keeps admittance's accuracy in soft",
    "Contact, contact-aware estimated map: keeps impedance's gentleness at a stiff",
    "Contact, contact-aware estimated map: its median J is within 1.15×",
    "Contact, arm, network: keeps admittance's accuracy in soft contact",
    "Contact, arm, network: keeps impedance's gentleness at a stiff impact",
    "Contact, arm, network: its median J is within 1.15×",
    "Contact, arm, estimated map: keeps impedance's gentleness at a stiff impact",
    "Contact, arm, estimated map: its median J is within 1.15×",
    "Contact, arm, contact-aware estimated map: keeps admittance's accuracy in",
    "Contact, arm, contact-aware estimated map: keeps impedance's gentleness at",
    "Contact, arm, contact-aware estimated map: its median J is within 1.15×",
    // Section 2b: in soft contact averaged control (≈ admittance) beats switching at n < 1.
    "1-DOF: averaged control does not give results as good as switching",
    "arm: averaged control does not give results as good as switching",
];

#[test]
fn claims_of_the_full_run_hold_and_findings_are_stated() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("report");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let o = Command::new(env!("CARGO_BIN_EXE_impadm"))
        .args([
            "reproduce",
            "-q",
            "--only",
            "fixed,reference,full_duty,averaged,trained,heldout,training_studies,estimation,varying,robustness,specialised,profiles,contact",
            "--out",
        ])
        .arg(&out)
        .arg("--data")
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "reproduce failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    let claims: Vec<(String, bool, String)> = report["sections"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| s["claims"].as_array().unwrap().iter())
        .map(|c| {
            (
                c["statement"].as_str().unwrap().to_string(),
                c["holds"].as_bool().unwrap(),
                c["measured"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    let mut wrong = Vec::new();
    for (list, want) in [(HOLD, true), (FINDINGS, false)] {
        for prefix in list {
            let found: Vec<_> = claims.iter().filter(|c| c.0.starts_with(prefix)).collect();
            match found.as_slice() {
                [c] if c.1 == want => {}
                [c] => wrong.push(format!(
                    "expected holds = {want}: {} — measured: {}",
                    c.0, c.2
                )),
                _ => wrong.push(format!("{} claims start with \"{prefix}\"", found.len())),
            }
        }
    }
    assert_eq!(
        claims.len(),
        HOLD.len() + FINDINGS.len(),
        "claims not in either list: {:?}",
        claims
            .iter()
            .filter(|c| !HOLD.iter().chain(FINDINGS).any(|p| c.0.starts_with(p)))
            .map(|c| &c.0)
            .collect::<Vec<_>>()
    );
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
    // The held-out counts of docs/TRAINING.md: the recommended 1-DOF network meets the win
    // target at 19 of the 22 held-out stiffnesses and the ratio target at 21; the thesis
    // procedure's at 17 and 17.
    for (prefix, count) in [
        (
            "1-DOF, recommended policy: beats both",
            "19 of 22 stiffnesses meet",
        ),
        (
            "1-DOF, recommended policy: its median J",
            "21 of 22 stiffnesses within",
        ),
        (
            "1-DOF, thesis procedure policy: beats both",
            "17 of 22 stiffnesses meet",
        ),
        (
            "1-DOF, thesis procedure policy: its median J",
            "17 of 22 stiffnesses within",
        ),
    ] {
        let c = claims.iter().find(|c| c.0.starts_with(prefix)).unwrap();
        assert!(c.2.contains(count), "{prefix}: {}", c.2);
    }
}
