//! Averaged control (thesis §2.6.1, MODEL §9a): `F = (1 − n) F_imp + n F_adm` at every sample,
//! the alternative to switching the thesis argues against.
#![allow(clippy::float_cmp)] // bit-for-bit comparisons are the claim

mod common;

use common::record;
use impadm::control::{ControllerKind, Mixing, SwitchedLaws};
use impadm::mass::MassSetup;
use impadm::plant::{Command, Input, Plant};
use impadm::stability::period_map;
use nalgebra::Vector2;

fn averaged(ke: f64) -> MassSetup {
    let mut s = MassSetup::nominal(ke);
    s.sim.timing.mixing = Mixing::Average;
    s
}

/// n = 0 is pure impedance and n = 1 pure admittance, bit for bit (noise, delay, friction on).
#[test]
fn limits_are_the_pure_controllers_bit_for_bit() {
    for ke in [10.0, 1300.0, 3200.0] {
        let s = MassSetup::nominal(ke);
        let a = averaged(ke);
        assert_eq!(
            record(&s, ControllerKind::Impedance),
            record(&a, ControllerKind::Hybrid { duty: 0.0 }),
            "k_e = {ke}: n = 0"
        );
        assert_eq!(
            record(&s, ControllerKind::Admittance),
            record(&a, ControllerKind::Hybrid { duty: 1.0 }),
            "k_e = {ke}: n = 1"
        );
    }
}

/// At 0 < n < 1 every sample commands both laws: the impedance law's effort at that sample's
/// measurement, and the set-point of an admittance model that runs without interruption (the
/// same set-points pure admittance would compute from the same measurements).
#[test]
fn every_sample_blends_the_impedance_effort_and_a_continuous_admittance_model() {
    let s = averaged(1300.0);
    let (_, rows) = record(&s, ControllerKind::Hybrid { duty: 0.6 });
    let laws = s.laws();
    let plant = s.plant();
    let mut model = None;
    for (k, r) in rows[..1000].iter().enumerate() {
        let input = Input {
            t: r.t,
            kin: plant.kinematics(&Vector2::new(r.x, r.v)),
            force: r.measured,
            reference: s.command.eval(r.t),
        };
        let f = laws.impedance(&input);
        let mut m = model.unwrap_or_else(|| laws.admittance_from_plant(&input));
        let sp = laws.setpoint(&m, &input).unwrap();
        laws.advance(&mut m, &input);
        model = Some(m);
        match r.command {
            Some(Command::Blend {
                effort,
                setpoint,
                weight,
            }) => {
                assert_eq!(weight, 0.6, "sample {k}");
                assert_eq!(effort, f, "sample {k}: the impedance effort");
                assert_eq!(setpoint, sp, "sample {k}: the admittance set-point");
            }
            other => panic!("sample {k}: {other:?}"),
        }
        assert_eq!(r.duty, 0.6);
    }
}

/// The drive applies `(1 − w)` times the effort plus `w` times the servo's output, at any
/// instant within the sample.
#[test]
fn the_drive_mixes_the_two_forces() {
    let s = MassSetup::nominal(1300.0);
    let plant = s.plant();
    let state = Vector2::new(0.01, -0.2);
    let sp = impadm::mass::MassSetpoint { x: 0.02, v: 0.3 };
    for (w, tau) in [(0.25, 0.0), (0.6, 4e-4), (0.95, 1e-3)] {
        let t_k = 0.5;
        let t = t_k + tau;
        let f_imp = plant.effort(t, &state, &Command::Effort(7.0), t_k);
        let f_adm = plant.effort(t, &state, &Command::Setpoint(sp), t_k);
        let f = plant.effort(
            t,
            &state,
            &Command::Blend {
                effort: 7.0,
                setpoint: sp,
                weight: w,
            },
            t_k,
        );
        assert_eq!(f_imp, 7.0);
        let want = (1.0 - w) * f_imp + w * f_adm;
        assert!(
            (f - want).abs() <= 1e-12 * want.abs(),
            "w = {w}: {f} vs {want}"
        );
    }
}

/// The exact period map holds the admittance model for 0 < n < 1 (it carries across every
/// boundary) and its verdict matches a long linear simulation: growing where ρ > 1, decaying
/// where ρ < 1.
#[test]
fn the_period_map_predicts_the_simulation() {
    for (ke, duty) in [(500.0, 0.6), (3000.0, 0.6), (8000.0, 0.8), (1300.0, 0.3)] {
        let s = averaged(ke);
        let map = period_map(&s, duty).unwrap();
        assert_eq!(map.layout.admittance, 2, "k_e = {ke}, n = {duty}");
        let rho = map.spectral_radius();
        let mut lin = impadm::stability::linear_setup(&s).unwrap();
        lin.command = impadm::profile::CommandProfile::step(0.01);
        lin.sim.samples = 4000;
        lin.sim.divergence_bound = 1e6;
        let (_, rows) = record(&lin, ControllerKind::Hybrid { duty });
        // Envelope of the deviation from the final steady value, early against late.
        let last = rows.last().unwrap().x;
        let env = |a: usize, b: usize| {
            rows[a..b]
                .iter()
                .map(|r| (r.x - last).abs())
                .fold(0.0_f64, f64::max)
        };
        if rho < 0.999 {
            let (early, late) = (env(200, 1200), env(2800, 3800));
            assert!(
                late < early,
                "k_e = {ke}, n = {duty}: ρ = {rho} but {early} → {late}"
            );
        } else if rho > 1.001 {
            let e = |a: usize, b: usize| {
                rows[a..b.min(rows.len())]
                    .iter()
                    .map(|r| (r.x - 0.01).abs())
                    .fold(0.0_f64, f64::max)
            };
            // Either it left the bound (the run stopped early) or it grew.
            assert!(
                rows.len() < 4001 || e(2800, 3800) > e(200, 1200),
                "k_e = {ke}, n = {duty}: ρ = {rho} but it did not grow"
            );
        }
        println!(
            "k_e = {ke}, n = {duty}: ρ = {rho:.4}, {} samples",
            rows.len()
        );
    }
}

/// Training refuses averaged control by name (the kernels implement the switch only).
#[test]
fn training_refuses_averaged_control() {
    let mut set = impadm::train::TrainingSet::thesis_mass();
    let impadm::train::PlantTemplate::Mass(m) = &mut set.plant else {
        unreachable!()
    };
    m.sim.timing.mixing = Mixing::Average;
    let e = set.validate().unwrap_err();
    assert_eq!(e.field, "controller.kind");
}
