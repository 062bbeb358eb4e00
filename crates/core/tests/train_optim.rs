//! The optimisers' claims: the GA keeps its best (elitism), stays inside its bounds, and solves
//! known test functions; CMA-ES with restarts solves a multimodal one; both are reproducible
//! from the seed on any thread count, and a run resumed from a serialised state (a checkpoint)
//! ends exactly where an uninterrupted run ends.
#![allow(clippy::float_cmp)]

use impadm::train::optim::{
    Bounds, CmaesSettings, FnObjective, GaSettings, MutationKind, Objective, OptimizerSettings,
    Plan, Refine, StopReason, Trainer, run,
};
use std::f64::consts::PI;

/// The sphere shifted to `(1, −2, 3, …)`: minimum 0.
fn sphere(x: &[f64]) -> f64 {
    x.iter()
        .enumerate()
        .map(|(i, v)| {
            let s = if i % 2 == 0 {
                i as f64 + 1.0
            } else {
                -(i as f64) - 1.0
            };
            (v - s).powi(2)
        })
        .sum()
}

/// Rastrigin shifted by 0.5 in every coordinate: minimum 0 at 0.5, many local minima.
fn rastrigin(x: &[f64]) -> f64 {
    10.0 * x.len() as f64
        + x.iter()
            .map(|v| {
                let y = v - 0.5;
                y * y - 10.0 * (2.0 * PI * y).cos()
            })
            .sum::<f64>()
}

fn ga_plan(dim: usize, pop: usize, bounds: Bounds) -> Plan {
    let mut s = GaSettings::matlab(dim);
    s.population = pop;
    Plan {
        optimizer: OptimizerSettings::Ga(s),
        bounds,
        refine: None,
    }
}

fn finish(plan: Plan, seed: u64, obj: &dyn Objective) -> Trainer {
    let mut t = Trainer::new(plan, seed).unwrap();
    run(&mut t, obj, &mut ());
    t
}

#[test]
fn elitism_keeps_the_best_and_bounds_are_respected() {
    let dim = 4;
    let obj = FnObjective { dim, f: sphere };
    let bounds = Bounds {
        lower: vec![Some(-5.0), None, Some(0.0), Some(-1.0)],
        upper: vec![Some(5.0), Some(0.0), None, Some(1.0)],
        init: Bounds::INIT,
    };
    let mut t = Trainer::new(ga_plan(dim, 60, bounds.clone()), 3).unwrap();
    let mut last = f64::INFINITY;
    let mut generations = 0;
    while !t.finished() && generations < 150 {
        let s = t.step(&obj);
        assert!(
            s.best <= last,
            "generation {}: best {} after {last}",
            s.generation,
            s.best
        );
        last = s.best;
        let impadm::train::optim::Stage::Ga(ga) = &t.current else {
            unreachable!()
        };
        for x in &ga.population {
            assert!(
                bounds.contains(x),
                "generation {}: {x:?} leaves the bounds",
                s.generation
            );
        }
        generations += 1;
    }
    // The constrained optimum: (1, −2, 3, 1) with the last coordinate clipped at 1: f = 9.
    let (x, f) = t.best().unwrap();
    assert!(f < 9.0 + 1e-3, "best {f} at {x:?}");
}

#[test]
fn ga_solves_the_shifted_sphere_unbounded_and_bounded() {
    let dim = 6;
    let obj = FnObjective { dim, f: sphere };
    for (bounds, mutation) in [
        (Bounds::unbounded(dim), "gaussian"),
        (Bounds::uniform(dim, -10.0, 10.0), "adaptive-feasible"),
    ] {
        let mut plan = ga_plan(dim, 100, bounds);
        // Gaussian mutation shrinks linearly to 0 at the generation limit, so the limit sets
        // how long it explores before it refines.
        if let OptimizerSettings::Ga(s) = &mut plan.optimizer {
            s.stall_test = impadm::train::optim::StallTest::Relative;
            s.max_generations = Some(150);
        }
        let t = finish(plan, 1, &obj);
        let (x, f) = t.best().unwrap();
        assert!(
            f < 1e-2,
            "{mutation}: f = {f:.3e} at {x:?} after {} generations ({:?})",
            t.generation(),
            t.stop_reason()
        );
    }
}

#[test]
fn ga_reaches_the_global_basin_of_a_2d_rastrigin_in_most_runs() {
    let obj = FnObjective {
        dim: 2,
        f: rastrigin,
    };
    // MATLAB's own example, `ga(@rastriginsfcn, 2)` with every default (population 50,
    // unbounded: Gaussian mutation, initial range [−10, 10]), finds the global basin in most
    // runs, not all, and stops on its stall test before it has converged there (MATLAB's
    // documented result is about 0.1 away in f): the claim is the basin, over five seeds.
    let mut found = 0;
    let mut report = Vec::new();
    for seed in 0..5 {
        let plan = ga_plan(2, 50, Bounds::unbounded(2));
        let t = finish(plan, seed, &obj);
        let (x, f) = t.best().unwrap();
        found += usize::from(x.iter().all(|v| (v - 0.5).abs() < 0.25));
        report.push(format!(
            "seed {seed}: f = {f:.3e} at ({:.3}, {:.3})",
            x[0], x[1]
        ));
    }
    assert!(found >= 3, "{}", report.join("\n"));
}

#[test]
fn cmaes_with_restarts_solves_a_10d_rastrigin() {
    let dim = 10;
    let obj = FnObjective { dim, f: rastrigin };
    let plan = Plan {
        optimizer: OptimizerSettings::Cmaes(CmaesSettings {
            max_evaluations: Some(200_000),
            fitness_limit: Some(1e-8),
            ..CmaesSettings::default()
        }),
        bounds: Bounds::uniform(dim, -5.12, 5.12),
        refine: None,
    };
    let t = finish(plan, 4, &obj);
    let (x, f) = t.best().unwrap();
    assert!(
        f < 1e-6,
        "f = {f:.3e} at {x:?} after {} evaluations, stop {:?}",
        t.evaluations(),
        t.stop_reason()
    );
    assert!(Bounds::uniform(dim, -5.12, 5.12).contains(&x));
}

#[test]
fn matlab_stall_test_is_absolute_below_one() {
    // With fitness values below 1 MATLAB's test divides by max(1, |f|): a run whose best
    // improves by less than 1e-6 × 50 over 50 generations stops, however small its fitness.
    let obj = FnObjective {
        dim: 3,
        f: |x: &[f64]| 1e-7 * sphere(x),
    };
    let t = finish(ga_plan(3, 40, Bounds::unbounded(3)), 5, &obj);
    assert_eq!(t.stop_reason(), Some(StopReason::Stall));
    assert!(
        t.generation() <= 60,
        "stopped at generation {}",
        t.generation()
    );
}

/// Runs `plan` to the end; and again, serialising the trainer to JSON and back after every
/// generation, on one thread: the results are the same to the bit.
fn resume_check(plan: Plan, obj: &dyn Objective) {
    let a = finish(plan.clone(), 7, obj);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = one.install(|| {
        let mut t = Trainer::new(plan, 7).unwrap();
        while !t.finished() {
            t.step(obj);
            let json = serde_json::to_string(&t).unwrap();
            t = serde_json::from_str(&json).unwrap();
        }
        t
    });
    assert_eq!(a, b);
}

#[test]
fn ga_resumed_after_every_generation_ends_where_an_uninterrupted_run_ends() {
    let dim = 5;
    let obj = FnObjective { dim, f: rastrigin };
    let mut plan = ga_plan(dim, 30, Bounds::uniform(dim, -5.0, 5.0));
    if let OptimizerSettings::Ga(s) = &mut plan.optimizer {
        s.max_generations = Some(40);
    }
    let mut second = GaSettings::matlab(dim);
    second.population = 20;
    second.max_generations = Some(20);
    second.mutation = MutationKind::Gaussian;
    plan.refine = Some(Refine {
        optimizer: OptimizerSettings::Ga(second),
        relative: 0.1,
        absolute: 0.5,
    });
    resume_check(plan, &obj);
}

#[test]
fn cmaes_resumed_after_every_generation_ends_where_an_uninterrupted_run_ends() {
    let dim = 5;
    let obj = FnObjective { dim, f: rastrigin };
    let plan = Plan {
        optimizer: OptimizerSettings::Cmaes(CmaesSettings {
            max_evaluations: Some(3000),
            ..CmaesSettings::default()
        }),
        bounds: Bounds::uniform(dim, -5.0, 5.0),
        refine: None,
    };
    resume_check(plan, &obj);
}

#[test]
fn the_two_stage_schedule_narrows_around_the_first_best_and_keeps_it() {
    let dim = 4;
    let obj = FnObjective { dim, f: sphere };
    let mut plan = ga_plan(dim, 40, Bounds::uniform(dim, -20.0, 20.0));
    if let OptimizerSettings::Ga(s) = &mut plan.optimizer {
        s.max_generations = Some(15);
    }
    let mut second = GaSettings::matlab(dim);
    second.population = 20;
    second.max_generations = Some(30);
    plan.refine = Some(Refine {
        optimizer: OptimizerSettings::Ga(second),
        relative: 0.2,
        absolute: 0.5,
    });
    let mut stages = Vec::new();
    let t = {
        let mut t = Trainer::new(plan, 9).unwrap();
        run(
            &mut t,
            &obj,
            &mut impadm::train::optim::FnObserver(
                |s: &impadm::train::optim::GenerationStats, _: &Trainer| {
                    stages.push((s.stage, s.best_so_far));
                    std::ops::ControlFlow::Continue(())
                },
            ),
        );
        t
    };
    assert_eq!(t.done.len(), 1);
    let first = &t.done[0];
    let b = t.bounds();
    for (i, v) in first.best.iter().enumerate() {
        let d = 0.2 * v.abs() + 0.5;
        assert!((b.lower[i].unwrap() - (v - d).max(-20.0)).abs() < 1e-12);
        assert!((b.upper[i].unwrap() - (v + d).min(20.0)).abs() < 1e-12);
    }
    assert!(stages.iter().any(|s| s.0 == 1));
    assert!(
        stages.windows(2).all(|w| w[1].1 <= w[0].1),
        "best so far never rises"
    );
    assert!(t.best().unwrap().1 <= first.fitness);
}

#[test]
fn a_resumed_state_that_contradicts_its_plan_is_refused() {
    let dim = 3;
    let obj = FnObjective { dim, f: sphere };
    let bounds = Bounds {
        lower: vec![Some(-5.0); dim],
        upper: vec![Some(5.0); dim],
        init: Bounds::INIT,
    };
    let mut t = Trainer::new(ga_plan(dim, 20, bounds), 1).unwrap();
    t.step(&obj);
    t.step(&obj);
    t.check_state().unwrap();
    let json = serde_json::to_string(&t).unwrap();
    let back: Trainer = serde_json::from_str(&json).unwrap();
    back.check_state().unwrap();
    // An elite count above the population (it made `breed` overflow), a short individual, a
    // missing score: each refused with what is wrong.
    let mut bad = back.clone();
    let impadm::train::optim::Stage::Ga(g) = &mut bad.current else {
        panic!("a GA stage")
    };
    g.settings.elite_count = Some(50);
    assert!(bad.check_state().unwrap_err().contains("settings"));
    let mut bad = back.clone();
    let impadm::train::optim::Stage::Ga(g) = &mut bad.current else {
        panic!()
    };
    g.population[3].pop();
    assert!(bad.check_state().unwrap_err().contains("individual"));
    let mut bad = back;
    let impadm::train::optim::Stage::Ga(g) = &mut bad.current else {
        panic!()
    };
    g.scores.pop();
    assert!(bad.check_state().unwrap_err().contains("scores"));
}
