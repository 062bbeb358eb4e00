//! GA vs CMA-ES on the 1-DOF training fitness at equal evaluation budgets (BENCHMARKS.md).
//!
//! `cargo bench -p impadm --bench train_compare -- [seeds] [budget] [ga|cmaes|cmaes_200 …]`
//!
//! Runs the GA (MATLAB defaults, table 5.1 bounds, its stall test off so it spends the
//! budget), CMA-ES (defaults: λ = 12, IPOP restarts, the same bounds) and CMA-ES with λ = 200
//! (the GA's population) for each seed until `budget` evaluations, and prints the best F at
//! 2 000, 10 000 and 50 000 evaluations (or the budget): best, median and worst over the seeds.

use impadm::train::optim::{
    Bounds, CmaesSettings, GaSettings, OptimizerSettings, Plan, Trainer, run,
};
use impadm::train::{BatchFitness, TrainingSet};
use std::time::Instant;

/// Thesis table 5.1: hidden weights of x, ẋ, F̃ within ±1500, ±100, ±10; the rest unbounded.
fn table_5_1() -> Bounds {
    let mut b = Bounds::unbounded(19);
    for k in 0..4 {
        for (i, w) in [1500.0, 100.0, 10.0].iter().enumerate() {
            b.lower[3 * k + i] = Some(-w);
            b.upper[3 * k + i] = Some(*w);
        }
    }
    b
}

/// Best F so far after each generation, as (evaluations, best).
fn trace(plan: Plan, seed: u64, fit: &BatchFitness) -> Vec<(u64, f64)> {
    let mut t = Trainer::new(plan, seed).unwrap();
    let mut out = Vec::new();
    run(
        &mut t,
        fit,
        &mut impadm::train::optim::FnObserver(
            |s: &impadm::train::optim::GenerationStats, _: &Trainer| {
                out.push((s.evaluations, s.best_so_far));
                std::ops::ControlFlow::Continue(())
            },
        ),
    );
    out
}

fn at(trace: &[(u64, f64)], budget: u64) -> f64 {
    trace
        .iter()
        .filter(|(e, _)| *e <= budget)
        .map(|(_, f)| *f)
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let raw: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let args: Vec<u64> = raw.iter().filter_map(|a| a.parse().ok()).collect();
    let names: Vec<&str> = raw
        .iter()
        .filter(|a| a.parse::<u64>().is_err())
        .map(String::as_str)
        .collect();
    let names = if names.is_empty() {
        vec!["ga", "cmaes", "cmaes_200"]
    } else {
        names
    };
    let seeds = args.first().copied().unwrap_or(5);
    let budget = args.get(1).copied().unwrap_or(50_000);
    let fit = BatchFitness::new(TrainingSet::thesis_mass()).unwrap();
    let marks: Vec<u64> = [2_000, 10_000, 50_000]
        .into_iter()
        .filter(|m| *m <= budget)
        .collect();
    for name in names {
        let mut rows: Vec<Vec<f64>> = vec![Vec::new(); marks.len()];
        let t0 = Instant::now();
        for seed in 0..seeds {
            let optimizer = if name == "ga" {
                let mut s = GaSettings::matlab(19);
                s.stall_generations = u64::MAX;
                s.max_generations = Some(u64::MAX);
                s.max_evaluations = Some(budget);
                OptimizerSettings::Ga(s)
            } else {
                OptimizerSettings::Cmaes(CmaesSettings {
                    max_evaluations: Some(budget),
                    population: (name == "cmaes_200").then_some(200),
                    ..CmaesSettings::default()
                })
            };
            let plan = Plan {
                optimizer,
                bounds: table_5_1(),
                refine: None,
            };
            let tr = trace(plan, seed, &fit);
            for (m, row) in marks.iter().zip(&mut rows) {
                row.push(at(&tr, *m));
            }
            eprintln!(
                "{name} seed {seed}: {:?}",
                marks.iter().map(|m| at(&tr, *m)).collect::<Vec<_>>()
            );
        }
        println!(
            "{name} ({seeds} seeds, {:.0} s):",
            t0.elapsed().as_secs_f64()
        );
        for (m, row) in marks.iter().zip(&mut rows) {
            row.sort_by(f64::total_cmp);
            println!(
                "  {m:>6} evaluations: best {:.4e}  median {:.4e}  worst {:.4e}",
                row[0],
                row[row.len() / 2],
                row[row.len() - 1]
            );
        }
    }
}
