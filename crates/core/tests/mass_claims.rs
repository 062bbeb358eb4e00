//! The thesis's 1-DOF claims (ch. 2, §4.3; MODEL §10, §15) with nominal parameters: noise on
//! (σ = 1 N, seed 0), delay 2 ms, friction, m̂ = 0.8 kg, step 0 → 0.5 m, 1 s.

mod common;

use common::{best_duty, cost, record};
use impadm::control::ControllerKind;
use impadm::mass::MassSetup;
use impadm::timing::Timing;

/// MODEL §10 / thesis fig 4.6: "Impedance Control can guarantee exactly the behavior described by
/// equation 2.19 in absence of uncertainties, delay and uncompensated friction ... in any
/// environment". What remains is the zero-order hold of the force over T: an O(T) position error,
/// so J must be small and fall ~4× when T halves. Bound: 2e-7 m² s at T = 1 ms is 1/1000 of the
/// nominal impedance cost at 10 N/m (2.6e-4), and a 1.3 mm peak error.
#[test]
fn claim_ideal_impedance_reproduces_the_reference() {
    for ke in [10.0, 1300.0, 3200.0] {
        let j = |t: f64| {
            let mut s = MassSetup::ideal(ke);
            s.sim.timing = Timing::new(t, 10, 0.02).unwrap();
            s.sim.samples = (1.0 / t).round() as usize;
            cost(&s, ControllerKind::Impedance)
        };
        let (j1, j2) = (j(1e-3), j(5e-4));
        assert!(j1 < 2e-7, "k_e = {ke}: ideal J = {j1:.3e} m² s at T = 1 ms");
        let ratio = j2 / j1;
        assert!(
            (0.2..0.3).contains(&ratio),
            "k_e = {ke}: J(T/2)/J(T) = {ratio:.3} (J = {j1:.3e}, {j2:.3e}); an O(T) hold error gives 1/4"
        );
    }
}

/// Thesis §2.7, fig 2.9: "the Admittance Control presents better performances than Impedance
/// Control; indeed in the latter case unmodeled friction effect produces a tracking and steady
/// state error." Checked at 10 N/m: J and the error at 1 s; and the error is the friction's:
/// without friction it shrinks.
#[test]
fn claim_admittance_beats_impedance_in_soft_contact() {
    let s = MassSetup::nominal(10.0);
    let (oi, _) = record(&s, ControllerKind::Impedance);
    let (oa, _) = record(&s, ControllerKind::Admittance);
    let (ji, ja) = (oi.cost.unwrap(), oa.cost.unwrap());
    assert!(
        ja < ji,
        "k_e = 10: J_adm = {ja:.3e} not below J_imp = {ji:.3e}"
    );
    assert!(
        oi.final_error.abs() > 5.0 * oa.final_error.abs(),
        "k_e = 10: steady error at 1 s impedance {:.3e} m vs admittance {:.3e} m",
        oi.final_error,
        oa.final_error
    );
    let mut frictionless = s.clone();
    frictionless.plant.coulomb = 0.0;
    frictionless.plant.viscous = 0.0;
    let ofr = frictionless.run(ControllerKind::Impedance).unwrap();
    assert!(
        ofr.final_error.abs() < 0.5 * oi.final_error.abs(),
        "impedance error at 1 s with friction {:.3e} m, without {:.3e} m",
        oi.final_error,
        ofr.final_error
    );
}

/// Thesis §2.7, fig 2.10: "when the stiffness increases Admittance Control performances
/// deteriorates resulting in large oscillations ... In this case Impedance Control guarantees well
/// damped oscillations". At 3200 N/m: J_imp < J_adm, and over 0.5–1 s the admittance error keeps
/// an RMS of at least 30 % of its peak (a sustained oscillation) while impedance's falls below
/// 15 % of its peak (damped).
#[test]
fn claim_impedance_beats_admittance_in_stiff_contact_and_admittance_oscillates() {
    let s = MassSetup::nominal(3200.0);
    let late = |rows: &[common::Row]| {
        let late: Vec<f64> = rows
            .iter()
            .filter(|r| r.t >= 0.5)
            .map(|r| r.error())
            .collect();
        let rms = (late.iter().map(|e| e * e).sum::<f64>() / late.len() as f64).sqrt();
        let peak = rows.iter().fold(0.0f64, |m, r| m.max(r.error().abs()));
        rms / peak
    };
    let (oi, ri) = record(&s, ControllerKind::Impedance);
    let (oa, ra) = record(&s, ControllerKind::Admittance);
    let (ji, ja) = (oi.cost.unwrap(), oa.cost.unwrap());
    assert!(
        ji < ja,
        "k_e = 3200: J_imp = {ji:.3e} not below J_adm = {ja:.3e}"
    );
    let (li, la) = (late(&ri), late(&ra));
    assert!(
        la > 0.3,
        "admittance late RMS / peak = {la:.3} (not a sustained oscillation)"
    );
    assert!(
        li < 0.15,
        "impedance late RMS / peak = {li:.3} (not well damped)"
    );
}

/// Thesis §2.7, fig 2.11: "for intermediate values of environment stiffness an appropriate choice
/// of n can provide the best performances". At 1300 N/m some n in (0, 1) beats both pure laws.
#[test]
fn claim_an_intermediate_duty_beats_both_at_1300() {
    let s = MassSetup::nominal(1300.0);
    let (ji, ja) = (
        cost(&s, ControllerKind::Impedance),
        cost(&s, ControllerKind::Admittance),
    );
    let (n, jn) = (1..20)
        .map(|i| {
            (
                f64::from(i) * 0.05,
                cost(
                    &s,
                    ControllerKind::Hybrid {
                        duty: f64::from(i) * 0.05,
                    },
                ),
            )
        })
        .fold(
            (0.0, f64::INFINITY),
            |b, (n, c)| if c < b.1 { (n, c) } else { b },
        );
    assert!(
        jn < ji.min(ja),
        "best interior n = {n:.2}: J = {jn:.3e}; impedance {ji:.3e}, admittance {ja:.3e}"
    );
}

/// Thesis §2.7 / §4.3 / §6.1: "as k_e increases the best n decreases" — about 1 at 10 N/m and
/// about 0.4 at 3200 N/m (MODEL §15). Non-increasing within one 0.05 step over the range.
#[test]
fn claim_the_best_fixed_duty_falls_as_stiffness_rises() {
    let kes = [10.0, 410.0, 810.0, 1300.0, 2010.0, 2610.0, 3200.0];
    let best: Vec<f64> = kes
        .iter()
        .map(|&ke| best_duty(&MassSetup::nominal(ke)).0)
        .collect();
    let table: Vec<String> = kes
        .iter()
        .zip(&best)
        .map(|(k, n)| format!("{k}: {n:.2}"))
        .collect();
    assert!(
        best[0] >= 0.8,
        "best n at 10 N/m = {:.2}; table {table:?}",
        best[0]
    );
    assert!(
        best[6] <= 0.6,
        "best n at 3200 N/m = {:.2}; table {table:?}",
        best[6]
    );
    for w in best.windows(2) {
        assert!(
            w[1] <= w[0] + 0.05 + 1e-12,
            "best n rises with k_e: {table:?}"
        );
    }
}

/// MODEL §15: three costs from an independent implementation of the model (noise off). A
/// disagreement beyond a few percent means the two read the model differently.
#[test]
fn golden_costs_of_the_independent_implementation() {
    for (ke, kind, golden) in [
        (10.0, ControllerKind::Impedance, 2.6156e-4),
        (1300.0, ControllerKind::Hybrid { duty: 0.6 }, 1.2354e-6),
        (3200.0, ControllerKind::Admittance, 4.0668e-5),
    ] {
        let mut s = MassSetup::nominal(ke);
        s.sim.sensor.noise = 0.0;
        let j = cost(&s, kind);
        assert!(
            ((j - golden) / golden).abs() < 0.01,
            "{kind:?} at {ke}: J = {j:.5e}, golden {golden:.4e}"
        );
        s.command = impadm::profile::CommandProfile::step(-0.5);
        let jb = cost(&s, kind);
        assert!(
            ((jb - j) / j).abs() < 1e-9,
            "noise off, ±0.5 m must give equal J: {j:e} vs {jb:e}"
        );
    }
}
