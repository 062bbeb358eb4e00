//! What `n = 1` means ([`FullDuty`]): pure admittance by default, or the thesis's reset
//! (§2.6.2), which restarts the admittance model from the transfer at every period boundary.

#![allow(clippy::float_cmp)] // bit-for-bit comparisons are the point

use impadm::arm::ArmSetup;
use impadm::control::{Controller, ControllerKind, FullDuty, Hybrid, SwitchedLaws};
use impadm::mass::{MassIo, MassKinematics, MassSetup};
use impadm::plant::{Command, Input, IoInput};
use impadm::policy::FixedDuty;
use impadm::profile::Ref1;
use impadm::sim::Simulation;
use impadm::stability::{linear_setup, period_map, read_state, setup_at, write_state};
use nalgebra::DVector;

/// A deterministic, non-trivial measurement sequence (no plant: the controller alone).
fn inputs(n: usize) -> Vec<IoInput<MassIo>> {
    (0..n)
        .map(|k| {
            let t = k as f64 * 1e-3;
            Input {
                t,
                kin: MassKinematics {
                    x: 0.3 * (7.0 * t).sin() + 0.01 * (97.0 * t).cos(),
                    v: 2.1 * (7.0 * t).cos() - 0.97 * (97.0 * t).sin(),
                },
                force: -40.0 * (5.0 * t).sin() + 3.0 * (131.0 * t).cos(),
                reference: Ref1 {
                    pos: 0.5,
                    vel: 0.0,
                    acc: 0.0,
                },
            }
        })
        .collect()
}

/// The reset, written from its definition: the model starts at the plant state; at every later
/// period boundary it restarts from the transfer of the impedance command there and its
/// backward difference from the previous sample's impedance command; every command is the
/// model's set-point.
#[test]
fn the_reset_restarts_the_model_from_the_transfer_at_every_boundary() {
    let laws = MassSetup::nominal(1300.0).laws();
    let p = 20;
    let mut hybrid = Hybrid::new(laws, FixedDuty(1.0), p).with_full_duty(FullDuty::Reset);
    let mut state = None;
    let mut f_prev = 0.0;
    let mut restarts = 0;
    for (k, input) in inputs(10 * p as usize + 7).iter().enumerate() {
        let f = laws.impedance(input);
        let mut s = match state {
            None => laws.admittance_from_plant(input),
            Some(_) if k % p as usize == 0 => {
                restarts += 1;
                laws.transfer(input, f, (f - f_prev) / 1e-3)
            }
            Some(s) => s,
        };
        let expected = laws.setpoint(&s, input).unwrap();
        laws.advance(&mut s, input);
        state = Some(s);
        f_prev = f;
        match hybrid.update(input).unwrap() {
            Command::Setpoint(sp) => {
                assert!(
                    (sp.x - expected.x).abs() <= 1e-12 * expected.x.abs().max(1.0)
                        && (sp.v - expected.v).abs() <= 1e-9 * expected.v.abs().max(1.0),
                    "sample {k}: {sp:?} vs {expected:?}"
                );
            }
            other => panic!("sample {k}: n = 1 must command the servo, not {other:?}"),
        }
    }
    assert_eq!(restarts, 10);
}

/// Without the reset, the model at `n = 1` continues across boundaries: the hybrid at `n = 1`
/// is pure admittance, bit for bit; with it the run differs.
#[test]
fn by_default_n_one_is_pure_admittance_and_the_reset_changes_it() {
    for ke in [10.0, 3200.0] {
        let mut s = MassSetup::nominal(ke);
        s.sim.seed = 1001;
        let adm = s.run(ControllerKind::Admittance).unwrap().cost.unwrap();
        let hybrid = s
            .run(ControllerKind::Hybrid { duty: 1.0 })
            .unwrap()
            .cost
            .unwrap();
        assert_eq!(adm, hybrid, "k_e {ke}");
        s.sim.timing.full_duty = FullDuty::Reset;
        let reset = s
            .run(ControllerKind::Hybrid { duty: 1.0 })
            .unwrap()
            .cost
            .unwrap();
        assert!(reset != adm, "k_e {ke}: the reset changed nothing");
        // The pure controllers ignore the schedule.
        assert_eq!(
            s.run(ControllerKind::Admittance).unwrap().cost.unwrap(),
            adm
        );
    }
}

/// For `n < 1` every period starts in impedance, which restarts the model anyway: the two
/// readings are the same schedule, bit for bit, on both plants.
#[test]
fn below_n_one_the_reset_changes_nothing() {
    for duty in [0.0, 0.3, 0.6, 0.95] {
        let mut m = MassSetup::nominal(1300.0);
        m.sim.seed = 1002;
        let a = m.run(ControllerKind::Hybrid { duty }).unwrap();
        m.sim.timing.full_duty = FullDuty::Reset;
        let b = m.run(ControllerKind::Hybrid { duty }).unwrap();
        assert_eq!(a.cost, b.cost, "mass, n {duty}");
        let mut arm = ArmSetup::nominal(1300.0);
        arm.sim.seed = 1002;
        arm.sim.samples = 300;
        let a = arm.run(ControllerKind::Hybrid { duty }).unwrap();
        arm.sim.timing.full_duty = FullDuty::Reset;
        let b = arm.run(ControllerKind::Hybrid { duty }).unwrap();
        assert_eq!(a.cost, b.cost, "arm, n {duty}");
    }
}

/// The period map with the reset carries the last impedance command instead of the model
/// state, and that is all the memory there is: its powers predict one continuous run.
#[test]
fn the_period_map_with_the_reset_predicts_a_continuous_run() {
    let periods = 25;
    for (ke, period, delay) in [
        (3200.0, 0.02, 2e-3),
        (1300.0, 0.01, 2.5e-3),
        (8000.0, 0.005, 0.0),
    ] {
        let mut s = MassSetup::nominal(ke);
        s.plant.coulomb = 0.0;
        s.sim.sensor.noise = 0.0;
        let mut s = setup_at(&s, period, delay, ke).unwrap();
        s.sim.timing.full_duty = FullDuty::Reset;
        let map = period_map(&s, 1.0).unwrap();
        assert_eq!(
            map.layout.admittance, 0,
            "the model is rebuilt at the boundary"
        );
        assert_eq!(
            map.layout.effort, 1,
            "the backward difference's other end carries over"
        );
        let z0 = DVector::from_fn(map.layout.dim(), |i, _| {
            (1.7 * i as f64 + 0.3).sin() * 10f64.powi(-(i as i32 % 3))
        });
        let predicted = map.matrix.pow(periods) * &z0;
        let mut lin = linear_setup(&s).unwrap();
        let p = lin.sim.timing.period_samples as usize;
        lin.sim.samples = periods as usize * p;
        let (plant, task) = (lin.plant(), lin.task());
        let mut c = Hybrid::for_timing(lin.laws(), FixedDuty(1.0), &lin.sim.timing);
        let mut sim = Simulation::new(&plant, &mut c, &task, &lin.sim);
        write_state(&mut sim, &map.layout, z0.as_slice());
        for _ in 0..periods as usize * p {
            sim.step(&mut ());
        }
        let mut z = vec![0.0; map.layout.dim()];
        read_state(&sim, &map.layout, &mut z);
        let simulated = DVector::from_vec(z);
        let d = (&predicted - &simulated).amax() / simulated.amax();
        assert!(d < 1e-11, "k_e {ke}, δ {period}, T_d {delay}: {d:e}");
        // And the reset's map is not the pure-admittance map.
        let mut pure = s.clone();
        pure.sim.timing.full_duty = FullDuty::Admittance;
        let r_pure = period_map(&pure, 1.0).unwrap().spectral_radius();
        assert!((map.spectral_radius() - r_pure).abs() > 1e-6, "k_e {ke}");
    }
}

/// The training kernels implement `n = 1` as pure admittance only: a training set whose plant
/// asks for the reset is refused, naming the key, rather than trained on the other reading.
#[test]
fn training_refuses_the_reset() {
    use impadm::train::TrainingSet;
    use impadm::train::set::PlantTemplate;
    let mut set = TrainingSet::thesis_mass();
    let mut m = MassSetup::nominal(10.0);
    m.sim.timing.full_duty = FullDuty::Reset;
    set.plant = PlantTemplate::Mass(m);
    let e = set.validate().unwrap_err().to_string();
    assert!(
        e.contains("controller.full_duty") && e.contains("reset"),
        "{e}"
    );
}
