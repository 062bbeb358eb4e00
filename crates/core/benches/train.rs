//! Fitness throughput of the batched kernels (see BENCHMARKS.md).

use criterion::{Criterion, criterion_group, criterion_main};
use impadm::train::{BatchFitness, TrainingSet};
use std::hint::black_box;

fn mass_generation(c: &mut Criterion) {
    let fit = BatchFitness::new(TrainingSet::thesis_mass()).unwrap();
    let pop: Vec<Vec<f64>> = (0..200)
        .map(|i| {
            let mut p = vec![
                -1338.19, -50.85, 3.08, -1479.27, -33.98, -6.09, 1284.81, 43.52, 0.22, 412.88,
                40.00, 0.26, 9.94, 1.71, -2.62, 3.26, 4.13, 0.46, -4.37,
            ];
            p[18] += 0.01 * f64::from(i);
            p
        })
        .collect();
    let mut g = c.benchmark_group("train_mass");
    g.sample_size(10);
    g.bench_function("generation_200x34", |b| {
        b.iter(|| black_box(fit.fitness(black_box(&pop))))
    });
    g.finish();
}

criterion_group!(benches, mass_generation);
criterion_main!(benches);
