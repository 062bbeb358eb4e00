//! Reproducibility (MODEL §3): the same seed gives the same run bit for bit; another seed gives
//! other noise.
#![allow(clippy::float_cmp)]

mod common;

use common::record;
use impadm::control::ControllerKind;
use impadm::mass::MassSetup;

#[test]
fn same_seed_gives_an_identical_trace() {
    let mut s = MassSetup::nominal(1300.0);
    s.sim.seed = 42;
    let kind = ControllerKind::Hybrid { duty: 0.6 };
    let (o1, r1) = record(&s, kind);
    let (o2, r2) = record(&s, kind);
    assert_eq!(r1, r2);
    assert_eq!(o1, o2);
}

#[test]
fn different_seeds_give_different_noise() {
    let kind = ControllerKind::Hybrid { duty: 0.6 };
    let run = |seed: u64, stream: u64| {
        let mut s = MassSetup::nominal(1300.0);
        s.sim.seed = seed;
        s.sim.stream = stream;
        record(&s, kind)
    };
    let (o1, r1) = run(1, 0);
    let (o2, r2) = run(2, 0);
    let (o3, r3) = run(1, 1);
    let noise = |r: &[common::Row]| r.iter().map(|x| x.measured).collect::<Vec<_>>();
    assert_ne!(
        noise(&r1),
        noise(&r2),
        "seeds 1 and 2 gave the same force noise"
    );
    assert_ne!(
        noise(&r1),
        noise(&r3),
        "streams 0 and 1 gave the same force noise"
    );
    assert_ne!(o1.cost, o2.cost);
    assert_ne!(o1.cost, o3.cost);
    // The noise is zero-mean with σ = 1 N: the measured minus the delayed true force.
    let mut s = MassSetup::nominal(1300.0);
    s.sim.sensor.noise = 0.0;
    let (_, clean) = record(&s, kind);
    assert_eq!(
        clean[..3].iter().map(|r| r.measured).collect::<Vec<_>>(),
        vec![0.0, 0.0, 0.0]
    );
}
