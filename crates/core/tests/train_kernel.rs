//! The batched kernels compute what the scalar simulator computes.
//!
//! Claim: for every candidate (networks that behave, networks that diverge, fixed duties, pure
//! impedance and admittance, a map) and every training run, the batched 1-DOF kernel's cost and
//! its state at every sample equal `impadm::sim::simulate`'s. The 1-DOF kernel performs the scalar
//! code's floating-point operations in the same order, so the tolerance is zero: any difference
//! means the kernel reads SPEC §1–5 differently from the simulator.
#![allow(clippy::float_cmp)]

use impadm::mass::MassPlant;
use impadm::policy::{DutyMap, NeuralPolicy};
use impadm::sim::{FnObserver, Sample};
use impadm::train::kernel::{LaneDuty, MASS_WIDTH, lane_duty};
use impadm::train::{BatchFitness, Candidate, PlantTemplate, TrainingSet, evaluate_reference};
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand::RngExt;

/// Thesis table 5.2, neuron by neuron.
const THESIS_5_2: [f64; 19] = [
    -1338.19, -50.85, 3.08, -1479.27, -33.98, -6.09, 1284.81, 43.52, 0.22, 412.88, 40.00, 0.26,
    9.94, 1.71, -2.62, 3.26, 4.13, 0.46, -4.37,
];

fn candidates(n_random: usize, seed: u64) -> Vec<Candidate> {
    let mut c = vec![
        Candidate::Neural(NeuralPolicy::from_params(3, &THESIS_5_2).unwrap()),
        Candidate::Impedance,
        Candidate::Admittance,
        Candidate::Fixed(0.35),
        Candidate::Fixed(0.8),
        Candidate::Map(DutyMap::new(vec![10.0, 1610.0, 3210.0], vec![1.0, 0.6, 0.4]).unwrap()),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..n_random {
        // Scales like table 5.1's bounds, so the duty reacts to the state within a run.
        let scale = [1500.0, 100.0, 10.0];
        let p: Vec<f64> = (0..19)
            .map(|i| {
                let s = if i < 12 { scale[i % 3] } else { 10.0 };
                s * (2.0 * rng.random::<f64>() - 1.0)
            })
            .collect();
        c.push(Candidate::Neural(NeuralPolicy::from_params(3, &p).unwrap()));
    }
    c
}

fn check_costs(set: TrainingSet, cands: &[Candidate]) -> usize {
    let fit = BatchFitness::new(set.clone()).unwrap();
    let batch = fit.costs(cands);
    let mut diverged = 0;
    for (ci, c) in cands.iter().enumerate() {
        let outcomes = impadm::train::simulate_set(&set, c).unwrap();
        for (r, o) in outcomes.iter().enumerate() {
            assert_eq!(
                batch[ci][r].map(f64::to_bits),
                o.cost.map(f64::to_bits),
                "candidate {ci} ({c:?}), run {r}: kernel {:?} vs simulate {:?} ({:?})",
                batch[ci][r],
                o.cost,
                o.fault
            );
            diverged += usize::from(o.cost.is_none());
        }
        let want = evaluate_reference(&set, c).unwrap();
        let got = &fit.evaluate(std::slice::from_ref(c))[0];
        assert_eq!(got, &want, "candidate {ci}");
    }
    diverged
}

#[test]
fn mass_kernel_costs_equal_the_scalar_simulator_bit_for_bit() {
    let set = TrainingSet::thesis_mass();
    let cands = candidates(2 * MASS_WIDTH + 3, 7);
    check_costs(set, &cands);
}

#[test]
fn mass_kernel_agrees_on_runs_that_diverge() {
    // With a 0.3 m bound, steps of ±0.5 m leave it in soft contact: those runs end as diverged
    // at the sample the scalar loop stops at.
    let mut set = TrainingSet::thesis_mass();
    let PlantTemplate::Mass(m) = &mut set.plant else {
        unreachable!()
    };
    m.sim.divergence_bound = 0.3;
    let diverged = check_costs(set, &candidates(MASS_WIDTH, 11));
    assert!(diverged > 20, "only {diverged} runs diverged");
}

#[test]
fn mass_kernel_agrees_with_a_fractional_delay_and_without_noise() {
    let mut set = TrainingSet::thesis_mass();
    set.stiffness = vec![10.0, 1300.0, 3200.0];
    let PlantTemplate::Mass(m) = &mut set.plant else {
        unreachable!()
    };
    m.sim.sensor.delay = 2.35e-3;
    check_costs(set.clone(), &candidates(5, 3));
    let PlantTemplate::Mass(m) = &mut set.plant else {
        unreachable!()
    };
    m.sim.sensor.noise = 0.0;
    m.sim.sensor.delay = 0.0;
    check_costs(set, &candidates(5, 4));
}

#[test]
fn mass_kernel_states_equal_the_scalar_states_at_every_sample() {
    let set = TrainingSet::thesis_mass();
    let fit = BatchFitness::new(set.clone()).unwrap();
    let kernel = fit.mass_kernel().unwrap();
    let cands = candidates(MASS_WIDTH - 6, 5);
    let period = set.plant.sim().timing.period_samples;
    for r in [0, 13, 33] {
        let spec = set.run(r);
        let lanes: Vec<LaneDuty> = cands.iter().map(|c| lane_duty(c, spec.stiffness, period)).collect();
        let mut states = vec![Vec::new(); lanes.len()];
        kernel.block(r, &lanes, |_, x, v, alive| {
            for (i, s) in states.iter_mut().enumerate() {
                if alive[i] {
                    s.push((x.0[i], v.0[i]));
                }
            }
        });
        let setup = set.mass_setup(&spec).unwrap();
        for (i, c) in cands.iter().enumerate() {
            let mut want = Vec::new();
            let mut obs = FnObserver(|s: &Sample<'_, MassPlant>| want.push((s.state[0], s.state[1])));
            setup.run_spec(&c.spec(spec.stiffness), &mut obs).unwrap();
            assert_eq!(states[i].len(), want.len(), "run {r}, candidate {i}: samples");
            for (k, (a, b)) in states[i].iter().zip(&want).enumerate() {
                assert!(
                    a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits(),
                    "run {r}, candidate {i}, sample {k}: kernel {a:?} vs simulate {b:?}"
                );
            }
        }
    }
}

#[test]
fn fitness_does_not_depend_on_lane_position_or_thread_count() {
    let set = TrainingSet::thesis_mass();
    let fit = BatchFitness::new(set).unwrap();
    let pop: Vec<Vec<f64>> = candidates(MASS_WIDTH + 5, 9)
        .into_iter()
        .filter_map(|c| match c {
            Candidate::Neural(n) => Some(n.params()),
            _ => None,
        })
        .collect();
    let a = fit.fitness(&pop);
    let mut rev = pop.clone();
    rev.reverse();
    let mut b = fit.fitness(&rev);
    b.reverse();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let c = one.install(|| fit.fitness(&pop));
    assert_eq!(a, b);
    assert_eq!(a, c);
    assert!(a.iter().all(|f| f.is_finite()));
}
