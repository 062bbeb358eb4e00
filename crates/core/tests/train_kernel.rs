//! The batched kernels compute what the scalar simulator computes.
//!
//! Claim: for every candidate (networks that behave, networks that diverge, fixed duties, pure
//! impedance and admittance, a map) and every training run, the batched 1-DOF kernel's cost and
//! its state at every sample equal `impadm::sim::simulate`'s, and a run that diverges does so at
//! the same sample. The kernel evaluates the same RK4 stages with the acceleration's terms
//! grouped per sample (and fused multiply-adds where the build targets FMA), so the two differ
//! by rounding only. Tolerances: 1e-12 m and 1e-12 m/s on the state at every sample (the
//! rounding of a 0.5 m position is 6e-17 m; 10 000 RK4 steps accumulate ~1e-14); 1e-11 relative
//! on `J`, which sums squares of `x − x_r`, a difference ~1e-3 of `x`, so it carries the states'
//! rounding magnified a thousandfold. Anything larger means the kernel reads MODEL §2–§11
//! differently from the simulator.
#![allow(clippy::float_cmp)]

use impadm::mass::MassPlant;
use impadm::policy::{DutyMap, NeuralPolicy};
use impadm::sim::{FnObserver, Sample};
use impadm::train::kernel::{ARM_WIDTH, LaneDuty, MASS_WIDTH_AVX512, lane_duty};
use impadm::train::{
    BatchFitness, Candidate, PlantTemplate, SimdPath, TrainingSet, evaluate_reference,
};
use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;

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
    check_costs_within(set, cands, 1e-11)
}

/// The paths this CPU can run: the portable one, and AVX-512 where it has it.
fn paths() -> Vec<SimdPath> {
    let mut p = vec![SimdPath::Portable];
    if SimdPath::detect() == SimdPath::Avx512 {
        p.push(SimdPath::Avx512);
    } else {
        println!("no AVX-512 on this CPU: the portable path only");
    }
    p
}

fn check_costs_within(set: TrainingSet, cands: &[Candidate], rel: f64) -> usize {
    let mut diverged = 0;
    for simd in paths() {
        diverged = check_costs_on(simd, set.clone(), cands, rel);
    }
    diverged
}

fn check_costs_on(simd: SimdPath, set: TrainingSet, cands: &[Candidate], rel: f64) -> usize {
    let fit = BatchFitness::with_simd(set.clone(), simd).unwrap();
    assert_eq!(fit.simd(), simd);
    let batch = fit.costs(cands);
    let mut diverged = 0;
    let mut worst = 0.0f64;
    for (ci, c) in cands.iter().enumerate() {
        let outcomes = impadm::train::simulate_set(&set, c).unwrap();
        for (r, o) in outcomes.iter().enumerate() {
            let same = match (batch[ci][r], o.cost) {
                (Some(a), Some(b)) => close(a, b, rel),
                (None, None) => true,
                _ => false,
            };
            assert!(
                same,
                "{simd:?}: candidate {ci} ({c:?}), run {r}: kernel {:?} vs simulate {:?} ({:?})",
                batch[ci][r], o.cost, o.fault
            );
            if let (Some(a), Some(b)) = (batch[ci][r], o.cost) {
                worst = worst.max(((a - b) / b).abs());
            }
            diverged += usize::from(o.cost.is_none());
        }
        let want = evaluate_reference(&set, c).unwrap();
        let got = &fit.evaluate(std::slice::from_ref(c))[0];
        assert_eq!(got.finished, want.finished, "candidate {ci}");
        assert!(
            close(got.fitness, want.fitness, rel),
            "candidate {ci}: F = {} vs {}",
            got.fitness,
            want.fitness
        );
    }
    println!("{simd:?}: largest relative cost difference: {worst:.2e}");
    diverged
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

#[test]
fn mass_kernel_costs_equal_the_scalar_simulator() {
    let set = TrainingSet::thesis_mass();
    let cands = candidates(13, 7);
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
    let diverged = check_costs(set, &candidates(8, 11));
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
    for simd in paths() {
        mass_states_on(simd);
    }
}

fn mass_states_on(simd: SimdPath) {
    let set = TrainingSet::thesis_mass();
    let fit = BatchFitness::with_simd(set.clone(), simd).unwrap();
    let kernel = fit.mass_kernel().unwrap();
    let cands = candidates(MASS_WIDTH_AVX512 - 6, 5);
    let period = set.plant.sim().timing.period_samples;
    for r in [0, 13, 33] {
        let spec = set.run(r);
        let lanes: Vec<LaneDuty> = cands
            .iter()
            .map(|c| lane_duty(c, spec.stiffness, period))
            .collect();
        let mut states = vec![Vec::new(); lanes.len()];
        kernel.block::<MASS_WIDTH_AVX512, _>(r, &lanes, |_, x, v, _, alive| {
            for (i, s) in states.iter_mut().enumerate() {
                if alive[i] {
                    s.push((x.0[i], v.0[i]));
                }
            }
        });
        let setup = set.mass_setup(&spec).unwrap();
        for (i, c) in cands.iter().enumerate() {
            let mut want = Vec::new();
            let mut obs =
                FnObserver(|s: &Sample<'_, MassPlant>| want.push((s.state[0], s.state[1])));
            setup.run_spec(&c.spec(spec.stiffness), &mut obs).unwrap();
            assert_eq!(
                states[i].len(),
                want.len(),
                "run {r}, candidate {i}: samples"
            );
            for (k, (a, b)) in states[i].iter().zip(&want).enumerate() {
                assert!(
                    (a.0 - b.0).abs() <= 1e-12 && (a.1 - b.1).abs() <= 1e-12,
                    "{simd:?}: run {r}, candidate {i}, sample {k}: kernel {a:?} vs simulate {b:?}"
                );
            }
        }
    }
}

#[test]
fn fitness_does_not_depend_on_lane_position_or_thread_count() {
    let set = TrainingSet::thesis_mass();
    let fit = BatchFitness::new(set).unwrap();
    let pop: Vec<Vec<f64>> = candidates(MASS_WIDTH_AVX512 + 5, 9)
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
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let c = one.install(|| fit.fitness(&pop));
    assert_eq!(a, b);
    assert_eq!(a, c);
    assert!(a.iter().all(|f| f.is_finite()));
}

fn arm_candidates(n_random: usize, seed: u64) -> Vec<Candidate> {
    let mut c = vec![
        Candidate::Impedance,
        Candidate::Admittance,
        Candidate::Fixed(0.45),
        Candidate::Map(DutyMap::new(vec![10.0, 3210.0], vec![0.9, 0.3]).unwrap()),
    ];
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..n_random {
        // Scales like table 5.4's bounds (position 1500, velocity 1000, force 10).
        let scale = [1500.0, 1000.0, 10.0, 1500.0, 1000.0, 10.0];
        let p: Vec<f64> = (0..31)
            .map(|i| {
                let s = if i < 24 { 0.05 * scale[i % 6] } else { 10.0 };
                s * (2.0 * rng.random::<f64>() - 1.0)
            })
            .collect();
        c.push(Candidate::Neural(NeuralPolicy::from_params(6, &p).unwrap()));
    }
    c
}

/// The arm kernel's sines, cosines and `atan2` are vectorised (within 2 ulp of libm). The
/// admittance set-point comes from inverse kinematics through `atan2`, and the joint servo
/// (`k_p = 1e6`, about 1000 rad/s) turns its last-bit differences into ~1e-13 rad/s per sample,
/// which add up over 1000 samples: the tolerances are 1e-11 rad and rad/s on the state at every
/// sample (measured: up to ~2e-12) and 1e-10 relative on `J`; a run that diverges or fails does
/// so at the same sample.
#[test]
fn arm_kernel_costs_and_states_equal_the_scalar_simulator() {
    let mut set = TrainingSet::thesis_arm();
    set.stiffness = vec![10.0, 1410.0, 3210.0];
    let cands = arm_candidates(8, 21);
    check_costs_within(set.clone(), &cands, 1e-10);
    for simd in paths() {
        arm_states_on(simd, &set, &cands);
    }
}

fn arm_states_on(simd: SimdPath, set: &TrainingSet, cands: &[Candidate]) {
    let fit = BatchFitness::with_simd(set.clone(), simd).unwrap();
    let kernel = fit.arm_kernel().unwrap();
    let period = set.plant.sim().timing.period_samples;
    for r in [0, 5] {
        let spec = set.run(r);
        let lanes: Vec<LaneDuty> = cands[..ARM_WIDTH.min(cands.len())]
            .iter()
            .map(|c| lane_duty(c, spec.stiffness, period))
            .collect();
        let mut states = vec![Vec::new(); lanes.len()];
        kernel.block(r, &lanes, |_, x, _, alive| {
            for (i, s) in states.iter_mut().enumerate() {
                if alive[i] {
                    s.push([x[0].0[i], x[1].0[i], x[2].0[i], x[3].0[i]]);
                }
            }
        });
        let setup = set.arm_setup(&spec).unwrap();
        for (i, c) in cands[..lanes.len()].iter().enumerate() {
            let mut want = Vec::new();
            let mut obs = FnObserver(|s: &Sample<'_, impadm::arm::ArmPlant>| {
                want.push([s.state[0], s.state[1], s.state[2], s.state[3]])
            });
            setup.run_spec(&c.spec(spec.stiffness), &mut obs).unwrap();
            assert_eq!(
                states[i].len(),
                want.len(),
                "run {r}, candidate {i}: samples"
            );
            let worst = states[i]
                .iter()
                .zip(&want)
                .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
                .fold(0.0, f64::max);
            println!("{simd:?}: run {r} candidate {i}: largest state difference {worst:.2e}");
            for (k, (a, b)) in states[i].iter().zip(&want).enumerate() {
                assert!(
                    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-11),
                    "{simd:?}: run {r}, candidate {i}, sample {k}: kernel {a:?} vs simulate {b:?}"
                );
            }
        }
    }
}

#[test]
fn arm_kernel_agrees_on_runs_that_fail_outside_the_workspace() {
    // A 1.2 m step along the normal leaves the reachable annulus (|p| < 1.2 m): admittance
    // set-points become unreachable and the run fails at the sample the scalar loop fails at.
    let mut set = TrainingSet::thesis_arm();
    set.stiffness = vec![10.0, 2010.0];
    set.steps = vec![1.2, -0.5];
    let failed = check_costs_within(set, &arm_candidates(3, 2), 1e-10);
    assert!(failed >= 3, "only {failed} runs failed");
}

/// The AVX-512 and the portable path run the same lane operations in the same order (no fused
/// multiply-adds on either unless the whole build targets FMA; the same trigonometry): the
/// fitness of both plants is bit-identical.
#[test]
fn the_avx512_and_portable_paths_give_the_same_fitness() {
    if SimdPath::detect() != SimdPath::Avx512 {
        println!("no AVX-512 on this CPU: nothing to compare");
        return;
    }
    let mass = TrainingSet::thesis_mass();
    let pop: Vec<Vec<f64>> = candidates(2 * MASS_WIDTH_AVX512 + 11, 17)
        .into_iter()
        .filter_map(|c| match c {
            Candidate::Neural(n) => Some(n.params()),
            _ => None,
        })
        .collect();
    let a = BatchFitness::with_simd(mass.clone(), SimdPath::Avx512).unwrap();
    let p = BatchFitness::with_simd(mass, SimdPath::Portable).unwrap();
    assert_eq!((a.simd(), p.simd()), (SimdPath::Avx512, SimdPath::Portable));
    let (fa, fp) = (a.fitness(&pop), p.fitness(&pop));
    for (i, (x, y)) in fa.iter().zip(&fp).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "mass candidate {i}: {x} vs {y}");
    }
    let mut arm = TrainingSet::thesis_arm();
    arm.stiffness = vec![10.0, 1410.0, 3210.0];
    let pop: Vec<Vec<f64>> = arm_candidates(12, 23)
        .into_iter()
        .filter_map(|c| match c {
            Candidate::Neural(n) => Some(n.params()),
            _ => None,
        })
        .collect();
    let a = BatchFitness::with_simd(arm.clone(), SimdPath::Avx512).unwrap();
    let p = BatchFitness::with_simd(arm, SimdPath::Portable).unwrap();
    let (fa, fp) = (a.fitness(&pop), p.fitness(&pop));
    for (i, (x, y)) in fa.iter().zip(&fp).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "arm candidate {i}: {x} vs {y}");
    }
}
