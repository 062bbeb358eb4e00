//! The thesis's 2-DOF claims (§3.3, figs 3.2–3.4) with the nominal parameters: model
//! uncertainty, friction, a 2 ms force delay and 1 N noise (seed 0), a 0.5 m step along the
//! wall normal, 1 s.
//!
//! "better error responses for n = 1 in soft environment and for n = 0 in stiff one"; "the
//! Hybrid Control can interpolate between the responses of Admittance and Impedance Control".
//! The tangential error along the wall, `t̂ · (p − p_0)`, is reported as well (MODEL §11).
//!
//! Run with `--nocapture` to see the whole table.

use impadm::arm::{ArmPlant, ArmSetup, ControllerKind};
use impadm::sim::{FnObserver, Sample};
use std::fmt::Write;
use std::sync::OnceLock;

const STIFFNESSES: [f64; 3] = [10.0, 1400.0, 3200.0];

/// One run's numbers.
#[derive(Debug, Clone, Copy)]
struct Row {
    kind: ControllerKind,
    cost: Option<f64>,
    max_normal: f64,
    max_tangential: f64,
}

struct Table {
    rows: Vec<(f64, Vec<Row>)>,
    text: String,
}

fn kinds() -> Vec<ControllerKind> {
    let mut k = vec![ControllerKind::Impedance];
    k.extend((2..=8).map(|i| ControllerKind::Hybrid {
        duty: f64::from(i) / 10.0,
    }));
    k.push(ControllerKind::Admittance);
    k
}

fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut rows = Vec::new();
        let mut text = String::from(
            "k_e [N/m]  controller       J [m² s]     max|x−x_r| [m]  max|t̂·(p−p0)| [m]\n",
        );
        for ke in STIFFNESSES {
            let setup = ArmSetup::nominal(ke);
            let plant = setup.plant();
            let mut r = Vec::new();
            for kind in kinds() {
                let mut tang: f64 = 0.0;
                let o = setup
                    .run_observed(
                        kind,
                        &mut FnObserver(|s: &Sample<'_, ArmPlant>| {
                            tang = tang.max(plant.tangential_position(s.state).abs());
                        }),
                    )
                    .unwrap();
                let row = Row {
                    kind,
                    cost: o.cost,
                    max_normal: o.max_abs_error,
                    max_tangential: tang,
                };
                writeln!(
                    text,
                    "{ke:>9}  {:<15}  {:<11}  {:<14.3e}  {:.3e}",
                    kind.label(),
                    o.cost
                        .map_or(format!("{:?}", o.fault), |c| format!("{c:.3e}")),
                    row.max_normal,
                    row.max_tangential
                )
                .unwrap();
                r.push(row);
            }
            rows.push((ke, r));
        }
        Table { rows, text }
    })
}

fn rows(ke: f64) -> &'static [Row] {
    &table()
        .rows
        .iter()
        .find(|(k, _)| k.to_bits() == ke.to_bits())
        .unwrap()
        .1
}

fn cost(ke: f64, kind: ControllerKind) -> f64 {
    let row = rows(ke).iter().find(|r| r.kind == kind).unwrap();
    row.cost
        .unwrap_or_else(|| panic!("{ke} {kind:?} did not finish\n{}", table().text))
}

#[test]
fn every_run_finishes_and_the_table_is_printed() {
    let t = table();
    eprintln!("{}", t.text);
    for (ke, rows) in &t.rows {
        for r in rows {
            assert!(
                r.cost.is_some(),
                "k_e = {ke}, {:?} failed\n{}",
                r.kind,
                t.text
            );
        }
    }
}

#[test]
fn claim_admittance_beats_impedance_in_soft_contact() {
    let (imp, adm) = (
        cost(10.0, ControllerKind::Impedance),
        cost(10.0, ControllerKind::Admittance),
    );
    assert!(
        adm < imp,
        "k_e = 10: J(n=1) = {adm:e} !< J(n=0) = {imp:e}\n{}",
        table().text
    );
}

#[test]
fn claim_impedance_beats_admittance_in_stiff_contact() {
    let (imp, adm) = (
        cost(3200.0, ControllerKind::Impedance),
        cost(3200.0, ControllerKind::Admittance),
    );
    assert!(
        imp < adm,
        "k_e = 3200: J(n=0) = {imp:e} !< J(n=1) = {adm:e}\n{}",
        table().text
    );
}

/// Durations `n` in 0.2…0.8 whose cost lies strictly between impedance's and admittance's.
fn between(ke: f64) -> (f64, f64, Vec<f64>) {
    let (imp, adm) = (
        cost(ke, ControllerKind::Impedance),
        cost(ke, ControllerKind::Admittance),
    );
    let (lo, hi) = (imp.min(adm), imp.max(adm));
    let duties = rows(ke)
        .iter()
        .filter_map(|r| match r.kind {
            ControllerKind::Hybrid { duty } if r.cost.is_some_and(|c| lo < c && c < hi) => {
                Some(duty)
            }
            _ => None,
        })
        .collect();
    (lo, hi, duties)
}

#[test]
fn claim_hybrid_interpolates_in_soft_and_stiff_contact() {
    // At 10 and 3200 N/m some intermediate n has a cost between the two pure controllers'.
    // At 1400 N/m none does -- every n in 0.2…0.8 is better than both (see the next test); the
    // 1-DOF system shows the same at 1300 N/m, so this is the framework's behaviour, not the arm's.
    for ke in [10.0, 3200.0] {
        let (lo, hi, duties) = between(ke);
        assert!(
            !duties.is_empty(),
            "k_e = {ke}: no n in 0.2…0.8 with J between {lo:e} and {hi:e}\n{}",
            table().text
        );
    }
}

#[test]
fn claim_best_hybrid_at_least_as_good_as_both() {
    // MODEL §15: "the hybrid with the best n is at least as good as both". At 1400 N/m it is
    // strictly better than both for every n in 0.2…0.8 (measured), so it does not interpolate.
    for ke in STIFFNESSES {
        let best = rows(ke)
            .iter()
            .filter_map(|r| r.cost)
            .fold(f64::INFINITY, f64::min);
        let (imp, adm) = (
            cost(ke, ControllerKind::Impedance),
            cost(ke, ControllerKind::Admittance),
        );
        assert!(
            best <= imp.min(adm),
            "k_e = {ke}: best J {best:e} vs impedance {imp:e}, admittance {adm:e}\n{}",
            table().text
        );
    }
    let (lo, _, duties) = between(1400.0);
    let hybrids_below = rows(1400.0)
        .iter()
        .filter(|r| matches!(r.kind, ControllerKind::Hybrid { .. }))
        .all(|r| r.cost.is_some_and(|c| c < lo));
    assert!(
        hybrids_below && duties.is_empty(),
        "k_e = 1400: expected every n in 0.2…0.8 below both pure controllers (finding)\n{}",
        table().text
    );
}

#[test]
fn claim_tangential_error_stays_around_a_millimetre_in_stiff_contact() {
    // Generous bound: 5 mm, against a 0.5 m command; the measured values are in the table.
    for r in rows(3200.0) {
        assert!(
            r.max_tangential < 5e-3,
            "k_e = 3200, {:?}: max |t̂·(p − p_0)| = {:e} m\n{}",
            r.kind,
            r.max_tangential,
            table().text
        );
    }
}
