//! The stability statements of thesis §2.6.2 (attributed to Ott et al.), checked on the arm's
//! period maps linearised about the steady state (MODEL §5, §14), and where the arm
//! disagrees.
//!
//! > "The stability region of the system decreases as the switching period δ increases. Moreover
//! > instabilities can occur in very stiff environment with n close to one."
//!
//! The grid: δ ∈ {5, 10, 20, 40} ms, T_d ∈ {0, 2, 3} ms, k_e = 1000 … 20 000 N/m, friction and
//! noise off, the nominal model (`M̂ = 0.8 M`, `m̂ = 0.9 m`, `Ĵ = 0.8 J`), the command at the
//! contact point. Duties common to all periods: the multiples of 0.2; δ = 20 ms is also scanned
//! on its full 1/20 grid.

#![allow(clippy::float_cmp)] // grid keys (delay, duty) are the exact values given, compared as such

use impadm::arm::ArmSetup;
use impadm::stability::{ArmGridRow, Duties, arm_max_stable_duty, arm_rho_grid, setup_at};
use std::sync::OnceLock;

const PERIODS: [f64; 4] = [0.005, 0.01, 0.02, 0.04];
const DELAYS: [f64; 3] = [0.0, 2e-3, 3e-3];
const COMMON_DUTIES: [f64; 6] = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];

fn base() -> ArmSetup {
    let mut s = ArmSetup::nominal(1000.0);
    s.friction.viscous = 0.0;
    s.friction.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    s
}

fn stiffnesses(step: f64, count: u32) -> Vec<f64> {
    (1..=count).map(|i| step * f64::from(i)).collect()
}

/// The common-duty grid over every period and delay (computed once for the tests here).
fn common_grid() -> &'static (Vec<f64>, Vec<ArmGridRow>) {
    static GRID: OnceLock<(Vec<f64>, Vec<ArmGridRow>)> = OnceLock::new();
    GRID.get_or_init(|| {
        let kes = stiffnesses(1000.0, 20);
        let rows = arm_rho_grid(
            &base(),
            &kes,
            Duties::List(&COMMON_DUTIES),
            &PERIODS,
            &DELAYS,
        )
        .unwrap();
        (kes, rows)
    })
}

fn at_period(p: usize) -> &'static [ArmGridRow] {
    let (kes, rows) = common_grid();
    let per = DELAYS.len() * kes.len() * COMMON_DUTIES.len();
    &rows[p * per..(p + 1) * per]
}

fn stable_count(rows: &[ArmGridRow], d: f64) -> usize {
    rows.iter().filter(|r| r.delay == d && r.stable()).count()
}

#[test]
fn claim_arm_stable_region_shrinks_with_the_switching_period_only_with_delay() {
    let counts: Vec<Vec<usize>> = DELAYS
        .iter()
        .map(|&d| (0..4).map(|p| stable_count(at_period(p), d)).collect())
        .collect();
    let report = format!("stable points per δ (5, 10, 20, 40 ms) for T_d = 0, 2, 3 ms: {counts:?}");
    // With a force delay the region shrinks as δ grows (never grows, and is smaller at 40 ms
    // than at 5 ms).
    for c in &counts[1..] {
        assert!(
            c.windows(2).all(|w| w[1] <= w[0]) && c[3] < c[0],
            "{report}"
        );
    }
    // Without delay δ barely matters, in no consistent direction: the counts differ by less
    // than 3 % of the points and are not monotone — the arm does not follow the thesis here.
    let c0 = &counts[0];
    let (lo, hi) = (c0.iter().min().unwrap(), c0.iter().max().unwrap());
    let points = common_grid().0.len() * COMMON_DUTIES.len();
    assert!((hi - lo) * 100 < 3 * points, "{report}");
    let monotone = c0.windows(2).all(|w| w[1] <= w[0]) || c0.windows(2).all(|w| w[1] >= w[0]);
    assert!(!monotone, "{report}");
    // Containment (stable at a longer δ ⇒ stable at the shorter) fails only at a few points
    // on the boundary.
    let mut broken = Vec::new();
    for p in 1..4 {
        for (a, b) in at_period(p - 1).iter().zip(at_period(p)) {
            assert_eq!(
                (a.delay, a.stiffness, a.duty),
                (b.delay, b.stiffness, b.duty)
            );
            if b.stable() && !a.stable() {
                broken.push((a.rho, b.rho));
            }
        }
    }
    assert!(
        broken.len() * 50 < 3 * points && broken.iter().all(|(a, b)| *a < 1.01 && *b > 0.99),
        "{report}; stable at the longer δ only (ρ short, ρ long): {broken:?}"
    );
    eprintln!("{report}; containment broken at {broken:?}");
}

#[test]
fn pure_impedance_and_pure_admittance_do_not_depend_on_the_switching_period() {
    // n = 0 and n = 1 do not switch: the period map is the sample map to the P-th power about
    // the same equilibrium, so ρ at 40 ms is ρ at 20 ms squared (up to the linearisation's
    // difference error).
    for (r20, r40) in at_period(2).iter().zip(at_period(3)) {
        if r20.duty == 0.0 || r20.duty == 1.0 {
            let q = r40.rho / (r20.rho * r20.rho);
            assert!(
                (q - 1.0).abs() < 1e-7,
                "{r20:?} {r40:?}: ρ_40 / ρ_20² = {q}"
            );
        }
    }
}

#[test]
fn claim_arm_instabilities_appear_in_stiff_environments_with_n_close_to_one() {
    let kes = stiffnesses(1000.0, 20);
    let mut report = Vec::new();
    for (i, d) in DELAYS.into_iter().enumerate() {
        let s = setup_at(&base(), 0.02, d, 1000.0).unwrap();
        let rows = arm_rho_grid(&s, &kes, Duties::Grid, &[0.02], &[d]).unwrap();
        // At each stiffness the unstable duties are an upper interval [n*, 1].
        for c in rows.chunks(21) {
            if let Some(f) = c.iter().position(|r| !r.stable()) {
                let back = c[f..].iter().find(|r| r.stable());
                assert!(
                    back.is_none(),
                    "T_d {d}: stable again above {:?}: {back:?}",
                    c[f]
                );
            }
        }
        // n* falls as k_e grows, and n = 1 is the first duty to go unstable.
        let limits = arm_max_stable_duty(&s, &kes).unwrap();
        for (w, k) in limits.windows(2).zip(&kes[1..]) {
            let (a, b) = (w[0].unwrap_or(-1.0), w[1].unwrap_or(-1.0));
            assert!(b <= a, "T_d {d}: max stable n rises at k_e {k}: {w:?}");
        }
        let first = |n: f64| {
            rows.iter()
                .filter(|r| r.duty == n && !r.stable())
                .map(|r| r.stiffness)
                .next()
        };
        let first_any = kes
            .iter()
            .zip(&limits)
            .find(|(_, l)| **l != Some(1.0))
            .map(|(k, _)| *k);
        assert_eq!(first_any, first(1.0), "T_d {d}: {limits:?}");
        // What we found: pure admittance goes unstable at 14 000 N/m without delay, 5000 at
        // 2 ms, 4000 at 3 ms (1000 N/m grid).
        assert_eq!(
            first(1.0),
            Some([14_000.0, 5000.0, 4000.0][i]),
            "T_d {d}: {limits:?}"
        );
        // Where the arm disagrees with the 1-DOF mass: with a delay even pure impedance goes
        // unstable in stiff contact, from 9000 N/m at 2 ms, 7000 at 3 ms (never up to
        // 20 000 N/m without delay). The computed torque applies the Cartesian force
        // (Λ̂/M_d − 1) F̃ + …, and the arm's model inertia along the wall normal,
        // Λ̂_n ≈ 2.8 kg at q(0), is far from M_d = 1 kg: the delayed force is fed back with
        // gain ≈ 1.8, where the mass's m̂ = M_d makes that gain zero.
        assert_eq!(
            first(0.0),
            [None, Some(9000.0), Some(7000.0)][i],
            "T_d {d}: {limits:?}"
        );
        report.push(format!("T_d {d}: {limits:?}"));
    }
    eprintln!("{}", report.join("\n"));
}
