//! The exact period map is the simulator's own map (MODEL §14).
//!
//! `Φ` is assembled from `Simulation::step`, so running the simulator over many periods from any
//! state must give `Φ^m z_0` up to the rounding of the matrix products, including across the
//! period boundaries of one continuous run (where the controller's carried state is the real
//! one, not the one the columns were built from). The parts left out of the state vector must be
//! dead: perturbing them changes nothing, bit for bit.

#![allow(clippy::float_cmp)] // bit-for-bit comparisons are the point of some tests

use impadm::control::Hybrid;
use impadm::mass::{ControllerKind, MassPlant, MassSetup};
use impadm::policy::FixedDuty;
use impadm::profile::CommandProfile;
use impadm::sim::{FnObserver, Sample, Simulation};
use impadm::stability::{
    StateLayout, linear_setup, period_map, read_state, run_period, setup_at, write_state,
};
use nalgebra::DVector;

/// Friction and noise off, `(k_e, δ, T_d)` as given.
fn setup(ke: f64, period: f64, delay: f64) -> MassSetup {
    let mut s = MassSetup::nominal(ke);
    s.plant.viscous = 0.0;
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    setup_at(&s, period, delay, ke).unwrap()
}

/// A deterministic, non-trivial state vector.
fn probe(dim: usize) -> DVector<f64> {
    DVector::from_fn(dim, |i, _| {
        (1.7 * i as f64 + 0.3).sin() * 10f64.powi(-(i as i32 % 3))
    })
}

fn rel_diff(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / b.amax()
}

/// `(k_e, δ, T_d, n, c_v)`: the three phase patterns, whole and fractional delays, viscous
/// friction (linear, kept by the analysis).
const CASES: [(f64, f64, f64, f64, f64); 6] = [
    (3200.0, 0.02, 2e-3, 0.0, 0.0),
    (3200.0, 0.02, 2e-3, 0.6, 0.0),
    (3200.0, 0.02, 2e-3, 1.0, 0.0),
    (1300.0, 0.01, 2.5e-3, 0.3, 0.0),
    (8000.0, 0.005, 0.0, 0.8, 0.0),
    (2000.0, 0.04, 3e-3, 0.45, 1.0),
];

#[test]
fn map_power_predicts_the_simulators_state_after_many_periods() {
    let periods = 25;
    for (ke, period, delay, duty, cv) in CASES {
        let mut s = setup(ke, period, delay);
        s.plant.viscous = cv;
        let map = period_map(&s, duty).unwrap();
        let z0 = probe(map.layout.dim());
        let predicted = map.matrix.pow(periods as u32) * &z0;

        // One continuous run of `periods` periods from z0.
        let mut lin = linear_setup(&s).unwrap();
        let p = lin.sim.timing.period_samples as usize;
        lin.sim.samples = periods * p;
        let (plant, task) = (lin.plant(), lin.task());
        let mut c = Hybrid::new(lin.laws(), FixedDuty(duty), p as u32);
        let mut sim = Simulation::new(&plant, &mut c, &task, &lin.sim);
        write_state(&mut sim, &map.layout, z0.as_slice());
        for _ in 0..periods * p {
            sim.step(&mut ());
        }
        let mut z = vec![0.0; map.layout.dim()];
        read_state(&sim, &map.layout, &mut z);
        let simulated = DVector::from_vec(z);

        let d = rel_diff(&predicted, &simulated);
        assert!(
            d < 1e-11,
            "k_e {ke}, δ {period}, T_d {delay}, n {duty}, c_v {cv}: |Φ^m z0 − sim| / |sim| = {d:e}\n\
             predicted x {:e}, simulated x {:e}, ρ = {}",
            predicted[0],
            simulated[0],
            map.spectral_radius()
        );
    }
}

#[test]
fn step_response_of_simulate_is_the_affine_period_recursion() {
    // A constant command adds a constant term: z_{k+1} = Φ z_k + c, with c one period from rest.
    let periods = 40;
    for (ke, period, delay, duty, cv) in CASES {
        let mut s = setup(ke, period, delay);
        s.plant.viscous = cv;
        let map = period_map(&s, duty).unwrap();
        let mut lin = linear_setup(&s).unwrap();
        lin.command = CommandProfile::step(0.5);
        let p = lin.sim.timing.period_samples as usize;
        let (plant, task) = (lin.plant(), lin.task());
        let mut c = Hybrid::new(lin.laws(), FixedDuty(duty), p as u32);
        let dim = map.layout.dim();
        let mut cvec = vec![0.0; dim];
        run_period(
            &plant,
            &mut c,
            &task,
            &lin.sim,
            &map.layout,
            &vec![0.0; dim],
            &mut cvec,
        );
        let cvec = DVector::from_vec(cvec);

        // The real run: from rest at the contact point; a first admittance sample starts the
        // model at the plant state, x_d = x = 0, so the state vector starts at zero.
        let mut z: DVector<f64> = DVector::zeros(dim);
        let mut run = lin.clone();
        run.sim.samples = periods * p;
        run.sim.divergence_bound = 1e6;
        let mut xs = Vec::new();
        let mut obs = FnObserver(|smp: &Sample<'_, MassPlant>| {
            if smp.k.is_multiple_of(p) {
                xs.push(smp.position);
            }
        });
        let out = run
            .run_observed(ControllerKind::Hybrid { duty }, &mut obs)
            .unwrap();
        assert!(out.stable(), "{out:?}");
        for (k, x) in xs.iter().enumerate() {
            let err = (z[0] - x).abs();
            assert!(
                err <= 1e-12 * (1.0 + x.abs()),
                "k_e {ke}, δ {period}, T_d {delay}, n {duty}: period {k}: recursion x = {:e}, \
                 simulate x = {x:e}",
                z[0]
            );
            z = &map.matrix * z + &cvec;
        }
    }
}

#[test]
fn parts_left_out_of_the_state_are_dead_at_a_period_boundary() {
    for (ke, period, delay, duty, _) in CASES {
        let s = linear_setup(&setup(ke, period, delay)).unwrap();
        let p = s.sim.timing.period_samples;
        let (plant, task) = (s.plant(), s.task());
        let mut c = Hybrid::new(s.laws(), FixedDuty(duty), p);
        // The full layout: plant, delay line, admittance state, last impedance command.
        let full = {
            let sim = Simulation::new(&plant, &mut c, &task, &s.sim);
            StateLayout::of(&sim, true, true)
        };
        let dim = full.dim();
        let n_a = (duty * f64::from(p) + 0.5).floor() as u32;
        let z = probe(dim);
        let mut z_dead = z.clone();
        // Perturb what the period map leaves out: the last command always, the admittance
        // state unless the period starts in admittance.
        z_dead[dim - 1] += 123.0;
        if n_a < p {
            z_dead[dim - 3] -= 0.7;
            z_dead[dim - 2] += 4.0;
        }
        let (mut a, mut b) = (vec![0.0; dim], vec![0.0; dim]);
        run_period(&plant, &mut c, &task, &s.sim, &full, z.as_slice(), &mut a);
        run_period(
            &plant,
            &mut c,
            &task,
            &s.sim,
            &full,
            z_dead.as_slice(),
            &mut b,
        );
        // Everything but the never-rewritten last command (n = 1) is bit-identical.
        let cmp = if n_a == p { dim - 1 } else { dim };
        assert_eq!(
            a[..cmp],
            b[..cmp],
            "k_e {ke}, δ {period}, T_d {delay}, n {duty}"
        );
    }
}

#[test]
fn delay_line_rows_hold_the_force_of_the_plant_state() {
    for (ke, period, delay, duty, _) in CASES {
        let map = period_map(&setup(ke, period, delay), duty).unwrap();
        let l = map.layout;
        let newest = l.plant + l.history - 1;
        let oldest = l.plant;
        // The newest sample is −k_e x, bit for bit, in every column.
        for j in 0..l.dim() {
            assert_eq!(
                map.matrix[(newest, j)],
                -ke * map.matrix[(0, j)],
                "column {j} ({})",
                map.labels[j]
            );
        }
        // A whole-step delay never reads the oldest sample: its column is zero.
        // (The setups use the nominal plant step h = 0.1 ms.)
        let steps = delay / 1e-4;
        if (steps - steps.round()).abs() < 1e-9 {
            assert!(
                map.matrix.column(oldest).iter().all(|&v| v == 0.0),
                "k_e {ke}, T_d {delay}: oldest column {:?}",
                map.matrix.column(oldest)
            );
        }
        assert_eq!(map.labels[0], "x");
        assert_eq!(map.labels[newest], "force[-0h]");
        assert_eq!(map.labels.len(), l.dim());
        let expect_dim = 2
            + l.history
            + if map.admittance_samples == map.period_samples {
                2
            } else {
                0
            };
        assert_eq!(l.dim(), expect_dim);
    }
}
