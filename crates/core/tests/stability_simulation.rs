//! The spectral radius decides what long simulations do (MODEL §14, §11).
//!
//! Ordinary runs — `MassSetup::run`, friction and noise off, a 0.5 m step from rest — over many
//! seconds: every grid point with `ρ > 1.05` must end as `Fault::Diverged` (bound 10 m, twenty
//! times the step; the slowest measured divergence took 4.9 s of the 20 s allowed), every point
//! with `ρ < 0.97` must stay bounded. Between the two the margin is too thin to decide in a
//! run of seconds (at `ρ = 1.01` per 40 ms a deviation grows 1.3× per second). For stable
//! points the deviation from the final (periodic) steady state, sampled at period boundaries,
//! must decay at `ρ` per period: the slope of the log of its block maxima (blocks one
//! oscillation of the dominant mode long) matches `ρ` to 2e-3 (measured ≤ 1e-3, worst at
//! soft contact where few oscillations fit before the deviation reaches rounding).

use impadm::Fault;
use impadm::mass::{ControllerKind, MassPlant, MassSetup};
use impadm::sim::{FnObserver, Sample};
use impadm::stability::{Duties, period_map, rho_grid, setup_at};
use std::f64::consts::PI;

fn base() -> MassSetup {
    let mut s = MassSetup::nominal(1000.0);
    s.plant.viscous = 0.0;
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    s.sim.divergence_bound = 10.0;
    s
}

#[test]
fn rho_above_one_diverges_and_below_one_stays_bounded_in_long_runs() {
    let rows = rho_grid(
        &base(),
        &[3000.0, 5000.0, 8000.0, 12000.0],
        Duties::List(&[0.0, 0.2, 0.4, 0.6, 0.8, 1.0]),
        &[0.005, 0.01, 0.02, 0.04],
        &[0.0, 2e-3, 3e-3],
    )
    .unwrap();
    let (mut unstable, mut stable, mut failures) = (0, 0, Vec::new());
    for r in &rows {
        let diverges = r.rho_exact > 1.05;
        if !diverges && r.rho_exact >= 0.97 {
            continue;
        }
        let mut s = setup_at(&base(), r.period, r.delay, r.stiffness).unwrap();
        s.sim.samples = if diverges { 20_000 } else { 10_000 };
        let out = s.run(ControllerKind::Hybrid { duty: r.duty }).unwrap();
        let ok = if diverges {
            unstable += 1;
            matches!(out.fault, Some(Fault::Diverged { .. }))
        } else {
            stable += 1;
            out.stable()
        };
        if !ok {
            failures.push(format!("{r:?} -> {out:?}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The grid must exercise both sides (measured: 62 diverging, 131 bounded).
    assert!(
        unstable >= 40 && stable >= 100,
        "{unstable} diverging, {stable} bounded"
    );
}

/// `x` at every period boundary of a 0.5 m step response of `periods` periods.
fn boundary_positions(s: &MassSetup, duty: f64, periods: usize) -> Vec<f64> {
    let mut s = s.clone();
    let p = s.sim.timing.period_samples as usize;
    s.sim.samples = periods * p;
    let mut xs = Vec::with_capacity(periods + 1);
    let mut obs = FnObserver(|smp: &Sample<'_, MassPlant>| {
        if smp.k.is_multiple_of(p) {
            xs.push(smp.position);
        }
    });
    let out = s
        .run_observed(ControllerKind::Hybrid { duty }, &mut obs)
        .unwrap();
    assert!(out.stable(), "{out:?}");
    xs
}

/// `exp` of the least-squares slope of `ln max` over consecutive blocks of `block` samples of
/// `dev`: the decay per sample of its envelope.
fn envelope_rate(dev: &[f64], block: usize) -> f64 {
    let pts: Vec<(f64, f64)> = dev
        .chunks_exact(block)
        .enumerate()
        .map(|(b, c)| {
            let (i, m) = c
                .iter()
                .enumerate()
                .fold((0, 0.0), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
            ((b * block + i) as f64, m.ln())
        })
        .collect();
    assert!(pts.len() >= 2, "window too short for blocks of {block}");
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (sxy / sxx).exp()
}

#[test]
fn deviation_from_steady_state_decays_at_rho_per_period() {
    // (k_e, δ, T_d, n): soft, intermediate and stiff contact, the three phase patterns.
    let cases = [
        (10.0, 0.02, 2e-3, 0.0),
        (10.0, 0.02, 2e-3, 1.0),
        (1300.0, 0.02, 2e-3, 0.6),
        (3200.0, 0.02, 2e-3, 1.0),
        (5000.0, 0.01, 0.0, 0.5),
        (3200.0, 0.04, 3e-3, 0.6),
        (8000.0, 0.005, 0.0, 0.8),
    ];
    for (ke, period, delay, duty) in cases {
        let s = setup_at(&base(), period, delay, ke).unwrap();
        let map = period_map(&s, duty).unwrap();
        let rho = map.spectral_radius();
        let lam = map
            .eigenvalues()
            .into_iter()
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))
            .unwrap();
        // Long enough for the deviation to fall from 0.5 m to ~1e-13 m.
        let periods = (1e-13f64.ln() / rho.ln()).ceil() as usize + 50;
        let xs = boundary_positions(&s, duty, periods);
        let last = *xs.last().unwrap();
        let dev: Vec<f64> = xs.iter().map(|x| (x - last).abs()).collect();
        // The window where the deviation is small (linear regime) but far above rounding.
        let k1 = dev.iter().position(|&v| v < 1e-3).unwrap();
        let k2 = dev.iter().rposition(|&v| v > 1e-10).unwrap();
        let block = (2.0 * PI / lam.arg().abs().max(1e-3)).ceil() as usize + 1;
        let rate = envelope_rate(&dev[k1..k2], block);
        assert!(
            (rate - rho).abs() < 2e-3,
            "k_e {ke}, δ {period}, T_d {delay}, n {duty}: measured decay {rate:.6} per period, \
             ρ = {rho:.6} (dominant λ = {lam:.5}, window {k1}..{k2}, blocks of {block})"
        );
    }
}
