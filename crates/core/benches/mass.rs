//! One 1 s, 1-DOF run (1000 controller samples, 10 000 plant steps), nominal parameters.

use criterion::{Criterion, criterion_group, criterion_main};
use impadm::control::ControllerKind;
use impadm::mass::MassSetup;
use impadm::policy::FixedDuty;
use std::hint::black_box;

fn one_second_runs(c: &mut Criterion) {
    let setup = MassSetup::nominal(1300.0);
    let mut g = c.benchmark_group("mass_1s");
    g.bench_function("hybrid_n0.6", |b| {
        b.iter(|| black_box(setup.run_hybrid(FixedDuty(black_box(0.6)), &mut ())))
    });
    g.bench_function("impedance", |b| {
        b.iter(|| black_box(setup.run(ControllerKind::Impedance).unwrap()))
    });
    g.bench_function("admittance", |b| {
        b.iter(|| black_box(setup.run(ControllerKind::Admittance).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, one_second_runs);
criterion_main!(benches);
