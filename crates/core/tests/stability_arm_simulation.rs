//! The arm's linearised spectral radius decides what long simulations do (MODEL §5, §14).
//!
//! * Ordinary runs (`ArmSetup::run_hybrid`) of the nominal arm — model error, gravity, friction
//!   and noise off, the command held at the contact point, from rest at the initial
//!   configuration, so the gravity-compensation error starts a transient of about 2 cm — over
//!   8 s: every grid point with `ρ > 1.05` must end in a fault (the end effector leaves the
//!   0.5 m bound or the set-point leaves the workspace), every point with `ρ < 0.97` must stay
//!   bounded and settle (its final distance from the linearisation point below 1 % of the
//!   initial one). Between the two, seconds are too short to decide.
//! * Rates: long runs of the simulator's own `step` started at the fixed point plus a small
//!   deviation; the end effector's distance from its fixed-point position at period boundaries
//!   decays (or grows) at `ρ` per period. The rate is the slope of the log of block maxima
//!   (blocks one oscillation of the dominant mode long) over the window where the deviation is
//!   far above rounding and far below the nonlinearity (1e-12 to 1e-4 m): within 2e-3 of `ρ`
//!   (measured: see the failure message).

use impadm::Fault;
use impadm::arm::{ArmPlant, ArmSetup};
use impadm::control::Hybrid;
use impadm::plant::Plant;
use impadm::policy::FixedDuty;
use impadm::profile::CommandProfile;
use impadm::sim::Simulation;
use impadm::stability::{
    Duties, LinearisationOptions, arm_period_map, arm_period_map_with, arm_rho_grid, linear_setup,
    read_state, setup_at, write_state,
};
use nalgebra::Vector4;
use std::f64::consts::PI;

fn base(cv: f64) -> ArmSetup {
    let mut s = ArmSetup::nominal(1000.0);
    s.friction.viscous = cv;
    s.friction.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    s.command = CommandProfile::step(0.0);
    s.sim.divergence_bound = 0.5;
    s
}

#[test]
fn rho_above_one_faults_and_below_one_settles_in_long_runs() {
    let (mut unstable, mut stable, mut failures) = (0, 0, Vec::new());
    for cv in [0.0, 4.0] {
        let rows = arm_rho_grid(
            &base(cv),
            &[3000.0, 6000.0, 9000.0, 15000.0],
            Duties::List(&[0.0, 0.2, 0.4, 0.6, 0.8, 1.0]),
            &[0.005, 0.04],
            &[0.0, 3e-3],
        )
        .unwrap();
        for r in &rows {
            let diverges = r.rho > 1.05;
            if !diverges && r.rho >= 0.97 {
                continue;
            }
            let mut s = setup_at(&base(cv), r.period, r.delay, r.stiffness).unwrap();
            s.sim.samples = 8_000;
            let plant = s.plant();
            let wall = plant.wall();
            let start = wall.to_env(&(plant.position(&plant.initial_state()) - wall.contact()));
            let mut last = Vector4::zeros();
            let mut obs = impadm::sim::FnObserver(|smp: &impadm::sim::Sample<'_, ArmPlant>| {
                last = *smp.state;
            });
            let out = s.run_hybrid(FixedDuty(r.duty), &mut obs);
            let ok = if diverges {
                unstable += 1;
                matches!(
                    out.fault,
                    Some(Fault::Diverged { .. } | Fault::Control { .. })
                )
            } else {
                stable += 1;
                let p = wall.to_env(&(plant.position(&last) - wall.contact()));
                let d0 = (start.0 - r.normal_offset).hypot(start.1 - r.tangential_offset);
                let d1 = (p.0 - r.normal_offset).hypot(p.1 - r.tangential_offset);
                out.stable() && d1 < 1e-2 * d0
            };
            if !ok {
                failures.push(format!("c_v {cv}: {r:?} -> {out:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Both sides must be exercised (measured: 38 faulting, 60 settling).
    assert!(
        unstable >= 30 && stable >= 50,
        "{unstable} faulting, {stable} settling"
    );
    eprintln!("{unstable} faulting, {stable} settling");
}

/// `exp` of the least-squares slope of `ln max` over consecutive blocks of `block` samples.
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
    assert!(pts.len() >= 3, "window too short for blocks of {block}");
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    (sxy / sxx).exp()
}

/// The end effector's distance from its fixed-point position at each of `periods` period
/// boundaries of a run of the simulator's `step` started at `z* + dz`.
fn boundary_deviation(s: &ArmSetup, duty: f64, periods: usize, kick: f64) -> (f64, Vec<f64>) {
    // A fixed point to rounding, so its error does not floor the deviation.
    let opts = LinearisationOptions {
        tolerance: 1e-14,
        ..LinearisationOptions::DEFAULT
    };
    let m = arm_period_map_with(s, duty, &opts).unwrap();
    assert!(m.fixed_point.converged, "{:?}", m.fixed_point);
    let mut lin = linear_setup(s).unwrap();
    let p = lin.sim.timing.period_samples as usize;
    lin.sim.samples = periods * p;
    let plant = lin.plant();
    let task = lin.task();
    let mut c = Hybrid::new(lin.laws(), FixedDuty(duty), p as u32);
    let mut sim = Simulation::new(&plant, &mut c, &task, &lin.sim);
    // A deviation in every coordinate, `kick` times its scale.
    let scales = m.coordinates.scales(lin.sim.timing.sample_period);
    let mut w = m.fixed_point.z.clone();
    for (j, (wj, sj)) in w.iter_mut().zip(&scales).enumerate() {
        *wj += kick * sj * (1.0 + j as f64).sin();
    }
    let mut z = vec![0.0; m.map.layout.dim()];
    m.coordinates.embed(&w, &mut z);
    write_state(&mut sim, &m.map.layout, &z);
    let wall = plant.wall();
    let star = wall.from_env(m.offset.0, m.offset.1) + wall.contact();
    let mut dev = Vec::with_capacity(periods + 1);
    while !sim.is_done() {
        if sim.sample_index().is_multiple_of(p) {
            dev.push((plant.position(sim.plant_state()) - star).norm());
        }
        sim.step(&mut ());
    }
    assert!(sim.outcome().stable(), "{:?}", sim.outcome());
    (m.spectral_radius(), dev)
}

fn dominant_arg(s: &ArmSetup, duty: f64) -> f64 {
    arm_period_map(s, duty)
        .unwrap()
        .map
        .eigenvalues()
        .into_iter()
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .unwrap()
        .arg()
        .abs()
}

#[test]
fn deviation_decays_or_grows_at_rho_per_period() {
    // (c_v, k_e, δ, T_d, n): the three phase patterns, stable and unstable. Not soft contact:
    // there the normal and tangential modes have nearly the same modulus (e.g. 0.86962 and
    // 0.86936 at 10 N/m, n = 1) and beat over hundreds of periods, longer than the window;
    // `linearised_map_predicts_long_runs_near_the_steady_state` covers it.
    let cases = [
        (0.0, 1400.0, 0.02, 0.0, 1.0),
        (4.0, 1400.0, 0.02, 2e-3, 0.6),
        (0.0, 3200.0, 0.02, 2e-3, 1.0),
        (0.0, 5000.0, 0.01, 0.0, 0.5),
        (4.0, 3200.0, 0.04, 3e-3, 0.6),
        (0.0, 8000.0, 0.005, 0.0, 0.8),
        (0.0, 8000.0, 0.02, 2e-3, 1.0),
        (0.0, 9000.0, 0.02, 3e-3, 0.0),
        (4.0, 6000.0, 0.04, 2e-3, 0.8),
    ];
    let mut report = Vec::new();
    let mut ok = true;
    for (cv, ke, period, delay, duty) in cases {
        let s = setup_at(&base(cv), period, delay, ke).unwrap();
        let rho = arm_period_map(&s, duty).unwrap().spectral_radius();
        // Decay from 3e-5 of the scales to below 1e-12 m, or growth from 1e-13 to 1e-4 m.
        let (kick, decades) = if rho < 1.0 { (3e-5, 8.5) } else { (1e-13, 9.5) };
        let periods = (decades * 10f64.ln() / rho.ln().abs()).ceil() as usize + 30;
        let (rho, dev) = boundary_deviation(&s, duty, periods, kick);
        // The window starts after the first 1.5 decades, when the other modes have faded.
        let (lo, hi) = if rho < 1.0 {
            (1e-12, 1e-6)
        } else {
            (3e-10, 1e-4)
        };
        let inside = |v: &f64| *v > lo && *v < hi;
        let k1 = dev.iter().position(inside).unwrap();
        let k2 = dev.iter().rposition(inside).unwrap();
        let block = (2.0 * PI / dominant_arg(&s, duty).max(1e-3)).ceil() as usize + 1;
        let rate = envelope_rate(&dev[k1..=k2], block.min((k2 - k1) / 4));
        let good = (rate - rho).abs() < 2e-3;
        ok &= good;
        report.push(format!(
            "c_v {cv}, k_e {ke}, δ {period}, T_d {delay}, n {duty}: measured {rate:.6} per \
             period, ρ = {rho:.6} (window {k1}..{k2}, blocks of {block}){}",
            if good { "" } else { "  <-- off" }
        ));
    }
    assert!(ok, "{}", report.join("\n"));
    eprintln!("{}", report.join("\n"));
}

#[test]
fn linearised_map_predicts_long_runs_near_the_steady_state() {
    // A run of the simulator's step from z* + dz against z* + Φ^k dz, at every period boundary
    // for 100 periods: the difference is the map's second-order term, O(|dz|²), plus the
    // difference error; below 1e-3 of the largest deviation (measured: at most 6e-5).
    // Soft contact included (its modes are nearly degenerate), and an unstable point.
    let mut report = Vec::new();
    let mut ok = true;
    for (cv, ke, period, delay, duty) in [
        (0.0, 10.0, 0.02, 2e-3, 0.0),
        (0.0, 10.0, 0.02, 2e-3, 1.0),
        (4.0, 10.0, 0.02, 2e-3, 0.5),
        (0.0, 3200.0, 0.005, 3e-3, 0.4),
        (0.0, 8000.0, 0.02, 2e-3, 1.0),
    ] {
        let s = setup_at(&base(cv), period, delay, ke).unwrap();
        let opts = LinearisationOptions {
            tolerance: 1e-14,
            ..LinearisationOptions::DEFAULT
        };
        let m = arm_period_map_with(&s, duty, &opts).unwrap();
        let mut lin = linear_setup(&s).unwrap();
        let p = lin.sim.timing.period_samples as usize;
        let periods = 100;
        lin.sim.samples = periods * p;
        let plant = lin.plant();
        let task = lin.task();
        let mut c = Hybrid::new(lin.laws(), FixedDuty(duty), p as u32);
        let mut sim = Simulation::new(&plant, &mut c, &task, &lin.sim);
        let layout = m.map.layout;
        let coords = m.coordinates;
        let scales = coords.scales(lin.sim.timing.sample_period);
        // 1e-6 of the scales, less if the deviation will grow.
        let kick = 1e-6 * m.spectral_radius().powi(-(periods as i32)).min(1.0);
        let dz: Vec<f64> = scales
            .iter()
            .enumerate()
            .map(|(j, sj)| kick * sj * (1.0 + j as f64).sin())
            .collect();
        let w0: Vec<f64> = m
            .fixed_point
            .z
            .iter()
            .zip(&dz)
            .map(|(a, b)| a + b)
            .collect();
        let mut z = vec![0.0; layout.dim()];
        coords.embed(&w0, &mut z);
        write_state(&mut sim, &layout, &z);
        let mut pred = nalgebra::DVector::from_vec(dz);
        let (mut worst, mut size) = (0.0f64, 0.0f64);
        let mut w = vec![0.0; coords.dim()];
        for _ in 0..periods {
            for _ in 0..p {
                sim.step(&mut ());
            }
            pred = &m.map.matrix * pred;
            read_state(&sim, &layout, &mut z);
            coords.project(&z, &mut w);
            for j in 0..coords.dim() {
                let got = (w[j] - m.fixed_point.z[j]) / scales[j];
                let want = pred[j] / scales[j];
                worst = worst.max((got - want).abs());
                size = size.max(want.abs());
            }
        }
        let rel = worst / size;
        let good = rel < 1e-3;
        ok &= good;
        report.push(format!(
            "c_v {cv}, k_e {ke}, δ {period}, T_d {delay}, n {duty}: largest deviation {size:.3e} \
             (scaled), largest difference from Φ^k dz {worst:.3e} ({rel:.2e} relative){}",
            if good { "" } else { "  <-- off" }
        ));
    }
    assert!(ok, "{}", report.join("\n"));
    eprintln!("{}", report.join("\n"));
}
