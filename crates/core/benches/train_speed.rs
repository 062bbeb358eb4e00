//! Fitness throughput of the batched kernels, in CPU time and wall time.
//!
//! `cargo bench -p impadm --bench train_speed [-- mass|arm] [generations]`
//!
//! Prints, for one generation of 200 candidates on the thesis's training set: the CPU time of one
//! thread (from `/proc/thread-self/schedstat`, so a loaded machine does not inflate it), the ns
//! per controller step per core that gives, and the wall time on all cores. Machine load is
//! printed too: wall times taken while others compute are not the machine's speed.

use impadm::train::{BatchFitness, TrainingSet};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::time::Instant;

/// CPU time of the calling thread (ns), if the kernel reports it.
fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn population(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    // Table 5.1's scales for the hidden weights, [-10, 10] for the rest.
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let inputs = (dim - 7) / 4;
    let scale: Vec<f64> = if inputs == 3 {
        vec![1500.0, 100.0, 10.0]
    } else {
        vec![1500.0, 1000.0, 10.0, 1500.0, 1000.0, 10.0]
    };
    (0..n)
        .map(|_| {
            (0..dim)
                .map(|i| {
                    let s = if i < 4 * inputs { scale[i % inputs] } else { 10.0 };
                    s * (2.0 * rng.random::<f64>() - 1.0)
                })
                .collect()
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).filter(|a| !a.starts_with("--")).collect();
    let plant = args.first().map_or("mass", String::as_str);
    let gens: usize = args.get(1).and_then(|g| g.parse().ok()).unwrap_or(3);
    let set = match plant {
        "arm" => TrainingSet::thesis_arm(),
        _ => TrainingSet::thesis_mass(),
    };
    let steps = set.runs() as f64 * set.plant.sim().samples as f64;
    let t0 = Instant::now();
    let fit = BatchFitness::new(set).unwrap();
    println!("{plant}: precomputation {:.1} ms", t0.elapsed().as_secs_f64() * 1e3);
    let dim = fit.set().plant.parameter_count();
    let pop = population(200, dim, 1);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average: {}", load.trim());
    // One thread: CPU time per generation.
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (cpu, wall) = one.install(|| {
        let (c0, w0) = (thread_cpu_ns(), Instant::now());
        for _ in 0..gens {
            std::hint::black_box(fit.fitness(&pop));
        }
        (thread_cpu_ns().zip(c0).map(|(a, b)| (a - b) as f64 * 1e-9), w0.elapsed().as_secs_f64())
    });
    let per_gen = cpu.unwrap_or(wall) / gens as f64;
    println!(
        "1 thread: {:.1} ms CPU per generation of 200 ({:.1} ms wall), {:.2} ns per controller step, {:.0} evaluations/s per core",
        per_gen * 1e3,
        wall / gens as f64 * 1e3,
        per_gen * 1e9 / (200.0 * steps),
        200.0 / per_gen
    );
    // All threads: wall time.
    let w0 = Instant::now();
    for _ in 0..gens {
        std::hint::black_box(fit.fitness(&pop));
    }
    let wall = w0.elapsed().as_secs_f64() / gens as f64;
    println!(
        "{} threads: {:.1} ms wall per generation of 200, {:.0} evaluations/s",
        rayon::current_num_threads(),
        wall * 1e3,
        200.0 / wall
    );
}
