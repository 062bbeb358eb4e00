//! One 1 s hybrid run of the arm (n = 0.5, nominal parameters, k_e = 1400 N/m): 1000 controller
//! samples, 10 000 RK4 plant steps.

use criterion::{Criterion, criterion_group, criterion_main};
use impadm::arm::ArmSetup;
use impadm::policy::FixedDuty;
use std::hint::black_box;

fn arm_hybrid_run(c: &mut Criterion) {
    let setup = ArmSetup::nominal(1400.0);
    c.bench_function("arm hybrid n=0.5, 1 s", |b| {
        b.iter(|| black_box(&setup).run_hybrid(FixedDuty(black_box(0.5)), &mut ()))
    });
}

criterion_group!(benches, arm_hybrid_run);
criterion_main!(benches);
