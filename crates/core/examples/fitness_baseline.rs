//! impadm's side of the Python baseline (`benches/python/`, issue 15): one 1-DOF training
//! generation, timed, with everything an independent implementation needs to check its numbers.
//!
//! `cargo run --release -p impadm --example fitness_baseline -- OUT.json [repetitions]`
//!
//! Writes to `OUT.json`: the population (200 networks of 19 parameters, the same draw as
//! `benches/train_speed.rs`), the training set's noise `σ z_k` per run (ChaCha8 draws, which a
//! Python implementation takes as given rather than re-implementing the generator), impadm's
//! per-run costs of every candidate (`null`: did not finish), its fitness, and the best wall time
//! of one generation on all threads over the repetitions (with the load average at the time).

use impadm::train::{BatchFitness, Candidate, TrainingSet};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use std::time::Instant;

/// 200 networks with thesis table 5.1's scales for the hidden weights, `[-10, 10]` for the rest.
fn population(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let scale = [1500.0, 100.0, 10.0];
    (0..n)
        .map(|_| {
            (0..dim)
                .map(|i| {
                    let s = if i < 12 { scale[i % 3] } else { 10.0 };
                    s * (2.0 * rng.random::<f64>() - 1.0)
                })
                .collect()
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(out) = args.first() else {
        eprintln!("usage: fitness_baseline OUT.json [repetitions]");
        std::process::exit(2);
    };
    let reps: usize = args.get(1).and_then(|r| r.parse().ok()).unwrap_or(7);
    let set = TrainingSet::thesis_mass();
    let sim = *set.plant.sim();
    let fit = BatchFitness::new(set.clone()).expect("the thesis set is valid");
    let pop = population(200, 19, 1);
    // The noise of each run exactly as the simulator draws it (MODEL §3, §13).
    let noise: Vec<Vec<f64>> = set
        .run_specs()
        .map(|r| {
            let s = set.sim_config(&r);
            let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
            rng.set_stream(s.stream);
            (0..=s.samples)
                .map(|_| {
                    let z: f64 = rng.sample(StandardNormal);
                    s.sensor.noise * z
                })
                .collect()
        })
        .collect();
    let candidates: Vec<Candidate> = pop
        .iter()
        .map(|p| Candidate::neural(&set, p).expect("19 finite parameters"))
        .collect();
    let costs = fit.costs(&candidates);
    let fitness = fit.fitness(&pop);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t0 = Instant::now();
        std::hint::black_box(fit.fitness(&pop));
        best = best.min(t0.elapsed().as_secs_f64());
    }
    let runs: Vec<serde_json::Value> = set
        .run_specs()
        .map(|r| serde_json::json!({"stiffness": r.stiffness, "step": r.step}))
        .collect();
    let doc = serde_json::json!({
        "kernel_path": fit.simd().name(),
        "threads": rayon::current_num_threads(),
        "repetitions": reps,
        "generation_seconds": best,
        "load_average": load.trim(),
        "noise_sigma": sim.sensor.noise,
        "penalty": set.penalty,
        "runs": runs,
        "population": pop,
        "noise": noise,
        "costs": costs,
        "fitness": fitness,
    });
    std::fs::write(out, serde_json::to_string(&doc).expect("serialisable"))
        .unwrap_or_else(|e| panic!("cannot write {out}: {e}"));
    println!(
        "impadm ({} path, {} threads): {:.1} ms per generation of 200 (best of {reps}), load {}",
        fit.simd().name(),
        rayon::current_num_threads(),
        best * 1e3,
        load.trim()
    );
}
