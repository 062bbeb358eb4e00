//! Fitness throughput of the batched kernels, in CPU time and wall time.
//!
//! `cargo bench -p impadm --bench train_speed [-- mass|arm] [generations]`
//! (`IMPADM_SIMD=portable` forces the kernels' portable path; by default the CPU's fastest)
//!
//! Prints, for one generation of 200 candidates on the thesis's training set: the CPU time of one
//! thread (from `/proc/thread-self/schedstat`, so a loaded machine does not inflate it), the ns
//! per controller step per core that gives, and the wall time on all cores. Machine load is
//! printed too: wall times taken while others compute are not the machine's speed.

use impadm::train::{BatchFitness, SimdPath, TrainingSet};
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
                    let s = if i < 4 * inputs {
                        scale[i % inputs]
                    } else {
                        10.0
                    };
                    s * (2.0 * rng.random::<f64>() - 1.0)
                })
                .collect()
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let plant = args.first().map_or("mass", String::as_str);
    let gens: usize = args.get(1).and_then(|g| g.parse().ok()).unwrap_or(5);
    let set = match plant {
        "arm" => TrainingSet::thesis_arm(),
        _ => TrainingSet::thesis_mass(),
    };
    let steps = set.runs() as f64 * set.plant.sim().samples as f64;
    let t0 = Instant::now();
    let simd = match std::env::var("IMPADM_SIMD").as_deref() {
        Ok("portable") => SimdPath::Portable,
        _ => SimdPath::detect(),
    };
    let fit = BatchFitness::with_simd(set, simd).unwrap();
    println!(
        "{plant}: precomputation {:.1} ms, kernel path {}",
        t0.elapsed().as_secs_f64() * 1e3,
        fit.simd().name()
    );
    let dim = fit.set().plant.parameter_count();
    let pop = population(200, dim, 1);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!("load average: {}", load.trim());
    // One thread: CPU time per generation.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    // The minimum over the repetitions: interference from other processes only adds time.
    let min_time = |f: &(dyn Fn() + Sync)| {
        one.install(|| {
            let mut best = (f64::INFINITY, f64::INFINITY);
            for _ in 0..gens {
                let (c0, w0) = (thread_cpu_ns(), Instant::now());
                f();
                let w = w0.elapsed().as_secs_f64();
                let c = thread_cpu_ns()
                    .zip(c0)
                    .map_or(w, |(a, b)| (a - b) as f64 * 1e-9);
                best = (best.0.min(c), best.1.min(w));
            }
            best
        })
    };
    let (per_gen, wall) = min_time(&|| {
        std::hint::black_box(fit.fitness(&pop));
    });
    println!(
        "1 thread: {:.1} ms CPU per generation of 200 ({:.1} ms wall), {:.2} ns per controller step, {:.0} evaluations/s per core",
        per_gen * 1e3,
        wall * 1e3,
        per_gen * 1e9 / (200.0 * steps),
        200.0 / per_gen
    );
    // Fixed duties (no network): the plant and controller alone.
    let fixed: Vec<impadm::train::Candidate> = (0..200)
        .map(|i| impadm::train::Candidate::Fixed(f64::from(i % 21) * 0.05))
        .collect();
    let (cpu, _) = min_time(&|| {
        std::hint::black_box(fit.costs(&fixed));
    });
    println!(
        "1 thread, fixed duties: {:.2} ns per controller step",
        cpu * 1e9 / (200.0 * steps)
    );
    // All threads: wall time.
    let mut wall = f64::INFINITY;
    for _ in 0..gens {
        let w0 = Instant::now();
        std::hint::black_box(fit.fitness(&pop));
        wall = wall.min(w0.elapsed().as_secs_f64());
    }
    println!(
        "{} threads: {:.1} ms wall per generation of 200, {:.0} evaluations/s",
        rayon::current_num_threads(),
        wall * 1e3,
        200.0 / wall
    );
}
