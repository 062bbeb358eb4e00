//! The stability statements of thesis §2.6.2 (attributed to Ott et al.), checked on the exact
//! period maps of the simulator (MODEL §14).
//!
//! > "The stability region of the system decreases as the switching period δ increases. Moreover
//! > instabilities can occur in very stiff environment with n close to one."
//!
//! The grid: δ ∈ {5, 10, 20, 40} ms, force delay T_d ∈ {0, 2, 3} ms, k_e up to 24 000 N/m,
//! friction and noise off, the nominal model (m = 1 kg, m̂ = M_d = 0.8 kg). Duties common to all
//! four periods are the multiples of 0.2 (P = 5 at δ = 5 ms); δ = 20 ms is also scanned on its
//! full 1/20 grid. `n = 1` is pure admittance (MODEL §9, §16).

#![allow(clippy::float_cmp)] // grid keys (delay, duty) are the exact values given, compared as such

use impadm::mass::MassSetup;
use impadm::stability::{
    Duties, GridRow, admittance_matrix, continuous_model_radius, max_stable_duty, rho_grid,
    setup_at, spectral_radius,
};

const PERIODS: [f64; 4] = [0.005, 0.01, 0.02, 0.04];
const DELAYS: [f64; 3] = [0.0, 2e-3, 3e-3];
const COMMON_DUTIES: [f64; 6] = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];

fn base() -> MassSetup {
    let mut s = MassSetup::nominal(1000.0);
    s.plant.viscous = 0.0;
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    s
}

/// `k_e = step, 2 step, …, count · step` (N/m).
fn stiffnesses(step: f64, count: u32) -> Vec<f64> {
    (1..=count).map(|i| step * f64::from(i)).collect()
}

/// The smallest grid stiffness at which `rows` (one duty, increasing k_e) is unstable.
fn first_unstable(rows: &[&GridRow]) -> Option<f64> {
    rows.iter().find(|r| !r.stable()).map(|r| r.stiffness)
}

#[test]
fn claim_stable_region_shrinks_as_the_switching_period_grows() {
    let kes = stiffnesses(1000.0, 24);
    let rows = rho_grid(
        &base(),
        &kes,
        Duties::List(&COMMON_DUTIES),
        &PERIODS,
        &DELAYS,
    )
    .unwrap();
    let per_period = DELAYS.len() * kes.len() * COMMON_DUTIES.len();
    let at = |p: usize| &rows[p * per_period..(p + 1) * per_period];
    for p in 1..PERIODS.len() {
        let (short, long) = (at(p - 1), at(p));
        let mut report = String::new();
        // Containment: every point stable at the longer period is stable at the shorter one.
        for (a, b) in short.iter().zip(long) {
            assert_eq!(
                (a.delay, a.stiffness, a.duty),
                (b.delay, b.stiffness, b.duty)
            );
            if b.stable() && !a.stable() {
                report += &format!("\n  {a:?}\n  {b:?}");
            }
        }
        assert!(
            report.is_empty(),
            "stable at the longer period only:{report}"
        );
        // And the region really shrinks, for every delay.
        for d in DELAYS {
            let count = |rs: &[GridRow]| rs.iter().filter(|r| r.delay == d && r.stable()).count();
            assert!(
                count(long) < count(short),
                "T_d {d}: stable points {} at δ {} vs {} at δ {}",
                count(long),
                PERIODS[p],
                count(short),
                PERIODS[p - 1]
            );
        }
    }
    // n = 0 (pure impedance) is stable on the whole grid; n = 1 (pure admittance) does not
    // switch, so its verdict does not depend on δ: ρ(Φ_δ) = ρ(M)^P, e.g. ρ_40 = ρ_20².
    for (r20, r40) in at(2).iter().zip(at(3)) {
        if r20.duty == 0.0 {
            assert!(r20.stable() && r40.stable(), "{r20:?} {r40:?}");
        }
        if r20.duty == 1.0 {
            let q = r40.rho_exact / (r20.rho_exact * r20.rho_exact);
            assert!(
                (q - 1.0).abs() < 1e-9,
                "{r20:?} {r40:?}: ρ_40 / ρ_20² = {q}"
            );
        }
    }
}

#[test]
fn claim_instabilities_appear_in_stiff_environments_with_n_close_to_one() {
    let kes = stiffnesses(500.0, 24);
    for d in DELAYS {
        let s = setup_at(&base(), 0.02, d, 1000.0).unwrap();
        let rows = rho_grid(&s, &kes, Duties::Grid, &[0.02], &[d]).unwrap();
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
        // n* falls as k_e grows; n = 1 is the first duty to go unstable.
        let limits = max_stable_duty(&s, &kes).unwrap();
        for (w, k) in limits.windows(2).zip(&kes[1..]) {
            assert!(
                w[1] <= w[0],
                "T_d {d}: max stable n rises at k_e {k}: {w:?}"
            );
        }
        let first_any = kes
            .iter()
            .zip(&limits)
            .find(|(_, l)| **l != Some(1.0))
            .map(|(k, _)| *k);
        let n1: Vec<&GridRow> = rows.iter().filter(|r| r.duty == 1.0).collect();
        assert_eq!(first_any, first_unstable(&n1), "T_d {d}");
        // What we found (pure admittance's limit, docs/stability.md): between 6500 and
        // 7000 N/m without delay, 3000–3500 at 2 ms, 2500–3000 at 3 ms.
        let (lo, hi) = [(6500.0, 7000.0), (3000.0, 3500.0), (2500.0, 3000.0)]
            [DELAYS.iter().position(|x| *x == d).unwrap()];
        let k1 = first_unstable(&n1).unwrap();
        assert!(
            lo < k1 && k1 <= hi,
            "T_d {d}: first unstable k_e at n = 1 is {k1}"
        );
        // Pure impedance stays stable everywhere.
        assert!(limits.iter().all(Option::is_some), "T_d {d}: {limits:?}");
    }
}

#[test]
fn eq46_model_is_optimistic_about_the_stiffness_limit() {
    // The thesis's continuous, delay-free model (eq 4.6) against the exact map, δ = 20 ms.
    let kes = stiffnesses(500.0, 48);
    let rows = rho_grid(
        &base(),
        &kes,
        Duties::List(&COMMON_DUTIES),
        &[0.02],
        &DELAYS,
    )
    .unwrap();
    for d in DELAYS {
        for (j, n) in COMMON_DUTIES.iter().enumerate() {
            let col: Vec<&GridRow> = rows
                .iter()
                .filter(|r| r.delay == d)
                .skip(j)
                .step_by(COMMON_DUTIES.len())
                .collect();
            let exact = first_unstable(&col).unwrap_or(f64::INFINITY);
            let model = col
                .iter()
                .find(|r| r.rho_eq46 >= 1.0)
                .map_or(f64::INFINITY, |r| r.stiffness);
            assert!(
                exact <= model,
                "T_d {d}, n {n}: exact limit {exact} N/m above eq 4.6's {model} N/m"
            );
        }
        // Below 12 000 N/m eq 4.6 predicts a faster decay than the simulator everywhere.
        for r in rows
            .iter()
            .filter(|r| r.delay == d && r.stiffness <= 12_000.0)
        {
            assert!(r.rho_exact > r.rho_eq46, "{r:?}");
        }
    }
    // At n = 1 the gap is large: eq 4.6 (with the thesis's reset) goes unstable only near
    // 10 000 N/m; the simulator's pure admittance at 6500–7000 N/m even without delay.
    let n1 = |d: f64| {
        rows.iter()
            .filter(move |r| r.delay == d && r.duty == 1.0)
            .collect::<Vec<_>>()
    };
    let model_limit = n1(0.0)
        .iter()
        .find(|r| r.rho_eq46 >= 1.0)
        .map(|r| r.stiffness);
    assert!(
        matches!(model_limit, Some(k) if (9000.0..=11000.0).contains(&k)),
        "{model_limit:?}"
    );
}

#[test]
fn claim_reset_at_n_equal_one_helps_in_the_thesis_model_only() {
    // Thesis §2.6.2: "with n = 1 the hybrid system behaves like an Admittance Control with a
    // resetting action that improves the stability with respect to the pure one". In eq 4.6 the
    // n = 1 period starts with a transfer (the reset); pure continuous admittance is e^{A_a δ}.
    for ke in [1000.0, 3200.0, 5000.0, 8000.0, 12000.0, 20000.0] {
        for period in PERIODS {
            let s = setup_at(&base(), period, 0.0, ke).unwrap();
            let reset = continuous_model_radius(&s, 1.0).unwrap();
            let a = admittance_matrix(&s, ke) * period;
            let pure = spectral_radius(&nalgebra::DMatrix::from_column_slice(
                4,
                4,
                a.exp().as_slice(),
            ));
            assert!(
                reset < pure,
                "k_e {ke}, δ {period}: reset ρ {reset} vs pure admittance ρ {pure}"
            );
        }
    }
}
