//! The safety layer (MODEL §17): each guard made to act, and the claims it makes.
//!
//! With every guard off the wrapper changes nothing, bit for bit; each guard then bounds what it
//! promises to bound (and acts: its counter moves); a sensor fault that makes an unguarded run
//! diverge is survived with the guard; the force filter's state is part of the exact stability
//! map, which then predicts the filtered simulation.

#![allow(clippy::float_cmp)] // bit-for-bit comparisons are the point of some tests

use impadm::RunLabel;
use impadm::arm::ArmSetup;
use impadm::control::{
    AnyController, ControlError, Controller, ControllerKind, ControllerSpec, Hybrid, Phase,
};
use impadm::error::FaultReason;
use impadm::mass::{MassIo, MassLaws, MassPlant, MassSetup};
use impadm::plant::{Command, IoCommand, IoInput};
use impadm::policy::DutyPolicy;
use impadm::safety::{FaultKind, Guarded, LawsMut, SafetyParams, guarded};
use impadm::sim::{FnObserver, GlitchKind, Sample, SensorGlitch};
use impadm::stability::{linear_setup, period_map, setup_at};
use impadm::target::TargetImpedance;

fn spec(duty: f64) -> ControllerSpec {
    ControllerKind::Hybrid { duty }.into()
}

fn guard(
    s: &MassSetup,
    c: &ControllerSpec,
    p: SafetyParams,
) -> Guarded<MassLaws, MassIo, AnyController<MassLaws, MassIo>> {
    guarded(s.laws(), c, &s.sim.timing, "x, ẋ, F̃", &p).unwrap()
}

/// The commands and duties of a run.
fn commands(
    s: &MassSetup,
    c: &mut impl Controller<MassIo>,
) -> (Vec<IoCommand<MassIo>>, Vec<f64>, Option<f64>) {
    let mut cmds = Vec::new();
    let mut duties = Vec::new();
    let out = s.run_with(
        c,
        &mut FnObserver(|x: &Sample<'_, MassPlant>| {
            if let Some(u) = x.command {
                cmds.push(*u);
                duties.push(x.duty);
            }
        }),
    );
    (cmds, duties, out.cost)
}

#[test]
fn with_every_guard_off_the_wrapper_changes_nothing() {
    // The ramp time of a retarget is a setting, not a guard.
    assert!(
        SafetyParams {
            retarget_time: 0.5,
            ..SafetyParams::OFF
        }
        .is_off()
    );
    assert!(
        !SafetyParams {
            stale_after: Some(0.01),
            ..SafetyParams::OFF
        }
        .is_off()
    );
    for (ke, n) in [(1300.0, 0.6), (10.0, 1.0), (3200.0, 0.0)] {
        let mut s = MassSetup::nominal(ke);
        s.sim.seed = 3;
        let bare = s.run_spec(&spec(n), &mut ()).unwrap();
        let mut g = guard(&s, &spec(n), SafetyParams::OFF);
        let wrapped = s.run_with(&mut g, &mut ());
        assert_eq!(
            bare.cost.unwrap().to_bits(),
            wrapped.cost.unwrap().to_bits(),
            "k_e {ke}"
        );
        assert_eq!(g.activity(), Default::default());
    }
    let a = ArmSetup::nominal(700.0);
    let bare = a.run_spec(&spec(0.5), &mut ()).unwrap();
    let mut g = guarded(
        a.laws(),
        &spec(0.5),
        &a.sim.timing,
        "x, ẋ, F_x, y, ẏ, F_y",
        &SafetyParams::OFF,
    )
    .unwrap();
    let wrapped = a.run_with(&mut g, &mut ());
    assert_eq!(
        bare.cost.unwrap().to_bits(),
        wrapped.cost.unwrap().to_bits()
    );
}

#[test]
fn effort_saturation_bounds_every_effort_and_acts() {
    let s = MassSetup::nominal(1300.0);
    let (free, _, _) = commands(
        &s,
        &mut guard(&s, &ControllerSpec::Impedance, SafetyParams::OFF),
    );
    let peak = |c: &[IoCommand<MassIo>]| {
        c.iter()
            .filter_map(|u| match u {
                Command::Effort(e) => Some(e.abs()),
                _ => None,
            })
            .fold(0.0, f64::max)
    };
    let limit = 0.5 * peak(&free);
    let p = SafetyParams {
        effort_limit: Some(limit),
        ..SafetyParams::OFF
    };
    let mut g = guard(&s, &ControllerSpec::Impedance, p);
    let (limited, _, cost) = commands(&s, &mut g);
    assert!(peak(&limited) <= limit, "{} > {limit}", peak(&limited));
    assert!(g.activity().saturated > 0);
    assert!(cost.is_some());
}

#[test]
fn setpoint_limits_bound_the_set_points_speed_and_acceleration() {
    let s = MassSetup::nominal(10.0);
    let (vmax, amax) = (0.2, 4.0);
    let p = SafetyParams {
        setpoint_velocity_limit: Some(vmax),
        setpoint_acceleration_limit: Some(amax),
        ..SafetyParams::OFF
    };
    let mut g = guard(&s, &ControllerSpec::Admittance, p);
    let (cmds, _, _) = commands(&s, &mut g);
    let xs: Vec<f64> = cmds
        .iter()
        .map(|u| match u {
            Command::Setpoint(sp) => sp.x,
            _ => panic!("admittance sends set-points"),
        })
        .collect();
    let dt = s.sim.timing.sample_period;
    let v: Vec<f64> = xs.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
    let vpeak = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    let apeak = v
        .windows(2)
        .fold(0.0_f64, |m, w| m.max(((w[1] - w[0]) / dt).abs()));
    assert!(vpeak <= vmax * (1.0 + 1e-9), "speed {vpeak}");
    assert!(apeak <= amax * (1.0 + 1e-6), "acceleration {apeak}");
    assert!(g.activity().rate_limited > 0);
    // Without the limits the 0.5 m step's set-point moves faster than the bound.
    let (free, _, _) = commands(
        &s,
        &mut guard(&s, &ControllerSpec::Admittance, SafetyParams::OFF),
    );
    let fx: Vec<f64> = free
        .iter()
        .map(|u| match u {
            Command::Setpoint(sp) => sp.x,
            _ => unreachable!(),
        })
        .collect();
    let fpeak = fx
        .windows(2)
        .fold(0.0_f64, |m, w| m.max(((w[1] - w[0]) / dt).abs()));
    assert!(
        fpeak > 2.0 * vmax,
        "the unlimited set-point is faster: {fpeak}"
    );
}

/// Asks n = 0 and n = 1 in turn.
#[derive(Clone)]
struct Alternate(bool);

impl DutyPolicy for Alternate {
    fn duty(&mut self, _t: f64, _f: &[f64]) -> f64 {
        self.0 = !self.0;
        if self.0 { 1.0 } else { 0.0 }
    }
    fn reset(&mut self) {
        self.0 = false;
    }
}

#[test]
fn the_duty_bound_limits_the_change_per_period() {
    let s = MassSetup::nominal(1300.0);
    let p = SafetyParams {
        duty_step_limit: Some(0.25),
        ..SafetyParams::OFF
    };
    let period = s.sim.timing.period_samples;
    let step = p.duty_step_samples(period).unwrap();
    assert_eq!(step, 5);
    let mut free = Hybrid::for_timing(s.laws(), Alternate(false), &s.sim.timing);
    let mut bounded = Hybrid::for_timing(s.laws(), Alternate(false), &s.sim.timing)
        .with_duty_step_limit(Some(step));
    let per_period = |d: &[f64]| {
        d.iter()
            .step_by(period as usize)
            .copied()
            .collect::<Vec<_>>()
    };
    let (_, df, _) = commands(&s, &mut free);
    let (_, db, _) = commands(&s, &mut bounded);
    let (df, db) = (per_period(&df), per_period(&db));
    assert!(
        df.windows(2).all(|w| (w[1] - w[0]).abs() == 1.0),
        "the policy alternates"
    );
    let biggest = db
        .windows(2)
        .fold(0.0_f64, |m, w| m.max((w[1] - w[0]).abs()));
    assert!(biggest <= 0.25 + 1e-12, "{biggest}");
    assert!(biggest > 0.2, "the bound is reached: {biggest}");
    assert_eq!(db[0], 1.0, "the first period's duty is free");
}

#[test]
fn a_change_of_the_desired_impedance_ramps_without_a_bump() {
    // Impedance control pressing into a 1300 N/m wall; at 0.5 s K_d goes from 100 to 400 N/m.
    let s = MassSetup::nominal(1300.0);
    let new = TargetImpedance::with_damping_ratio(0.8, 400.0, 0.7);
    let jump = |ramp: f64| {
        let p = SafetyParams {
            retarget_time: ramp,
            effort_limit: Some(1e9), // a guard on, so the wrapper is the one under test
            ..SafetyParams::OFF
        };
        let mut g = guard(&s, &ControllerSpec::Impedance, p);
        let plant = s.plant();
        let task = s.task();
        let mut sim = impadm::sim::Simulation::new(&plant, &mut g, &task, &s.sim);
        let mut efforts = Vec::new();
        let mut k = 0;
        while !sim.is_done() {
            if k == 500 {
                sim.controller_mut().retarget(new).unwrap();
            }
            sim.step(&mut FnObserver(|x: &Sample<'_, MassPlant>| {
                if let Some(Command::Effort(e)) = x.command {
                    efforts.push(*e);
                }
            }));
            k += 1;
        }
        assert_eq!(sim.controller().target(), new, "the new target is reached");
        let around: Vec<f64> = efforts[495..700]
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .collect();
        around.iter().fold(0.0_f64, |m, &x| m.max(x))
    };
    let instant = jump(0.0);
    let ramped = jump(0.1);
    assert!(
        instant > 10.0 * ramped,
        "instant {instant} N, ramped {ramped} N per sample"
    );
}

#[test]
fn a_target_with_a_bad_parameter_is_refused_with_its_field() {
    let s = MassSetup::nominal(1300.0);
    let mut g = guard(&s, &spec(0.5), SafetyParams::OFF);
    let e = g
        .retarget(TargetImpedance {
            inertia: 0.8,
            damping: 10.0,
            stiffness: -5.0,
        })
        .unwrap_err();
    assert_eq!(e.field, "target.stiffness");
}

fn glitched(kind: GlitchKind) -> MassSetup {
    let mut s = MassSetup::nominal(1300.0);
    s.sim.glitch = Some(SensorGlitch {
        kind,
        start: 0.4,
        duration: 0.05,
    });
    s
}

#[test]
fn a_nan_force_diverges_the_bare_run_and_the_guard_survives_it() {
    let s = glitched(GlitchKind::Nan);
    let bare = s.run_spec(&spec(0.6), &mut ()).unwrap();
    assert_eq!(bare.label, RunLabel::Diverged);
    assert!(bare.cost.is_none());
    let p = SafetyParams {
        recover_after: Some(0.1),
        ..SafetyParams::OFF
    };
    let mut g = guard(&s, &spec(0.6), p);
    let mut fallback_phase = Vec::new();
    let out = s.run_with(
        &mut g,
        &mut FnObserver(|x: &Sample<'_, MassPlant>| {
            if (0.4..0.45).contains(&x.t) {
                fallback_phase.push(x.phase);
            }
        }),
    );
    assert!(out.cost.is_some(), "{:?}", out.fault);
    assert_eq!(out.label, RunLabel::Converged);
    let a = g.activity();
    assert_eq!((a.faults, a.recoveries), (1, 1));
    // The fault cleared, and the record keeps it.
    assert!(g.fault().is_none());
    let last = g.record().last_fault.expect("recorded");
    assert_eq!(last.kind, FaultKind::Force);
    assert!((last.time - 0.4).abs() < 1e-9);
    // The fault covers 50 samples; recovery waits 100 good ones.
    assert!((150..=152).contains(&a.fallback), "{}", a.fallback);
    assert!(fallback_phase.iter().all(|&p| p == Phase::Impedance));
    // The guarded run's cost stays close to the run without a fault.
    let clean = MassSetup::nominal(1300.0)
        .run_spec(&spec(0.6), &mut ())
        .unwrap();
    assert!(out.cost.unwrap() < 3.0 * clean.cost.unwrap());
}

/// A guard that never acts here (a 1 s staleness bound): any guard on turns the measurement
/// check and the fallback on.
fn checking() -> SafetyParams {
    SafetyParams {
        stale_after: Some(1.0),
        ..SafetyParams::OFF
    }
}

#[test]
fn a_latched_fault_stays_until_cleared() {
    let s = glitched(GlitchKind::Nan);
    let mut g = guard(&s, &spec(0.6), checking());
    s.run_with(&mut g, &mut ());
    let f = g.fault().expect("latched");
    assert_eq!(f.kind, FaultKind::Force);
    assert!((f.time - 0.4).abs() < 1e-9);
    assert_eq!(g.activity().recoveries, 0);
    assert_eq!(g.clear_fault().map(|f| f.kind), Some(FaultKind::Force));
    assert!(g.fault().is_none());
}

#[test]
fn a_frozen_force_is_stale_and_trips_the_guard() {
    let s = glitched(GlitchKind::Freeze);
    let p = SafetyParams {
        stale_after: Some(0.0055),
        ..SafetyParams::OFF
    };
    let mut g = guard(&s, &spec(0.6), p);
    s.run_with(&mut g, &mut ());
    let f = g.fault().expect("stale");
    match f.kind {
        FaultKind::Stale(age) => assert!((age - 0.006).abs() < 1e-9, "{age}"),
        k => panic!("{k:?}"),
    }
    // The freeze starts at 0.4 s: the force is 6 ms old at 0.406 s, the first sample past 5.5 ms.
    assert!((f.time - 0.406).abs() < 1e-9, "{}", f.time);
    // Without the staleness bound nothing trips.
    let mut g = guard(&s, &spec(0.6), SafetyParams::OFF);
    s.run_with(&mut g, &mut ());
    assert!(g.fault().is_none());
}

/// A controller that fails from 0.3 s on (as an arm's IK does at an unreachable set-point).
#[derive(Clone)]
struct FailsLater(AnyController<MassLaws, MassIo>);

impl Controller<MassIo> for FailsLater {
    fn update(&mut self, input: &IoInput<MassIo>) -> Result<IoCommand<MassIo>, ControlError> {
        if input.t >= 0.3 {
            return Err(ControlError {
                reason: FaultReason::Unreachable,
                position: [input.kin.x, 0.0],
            });
        }
        self.0.update(input)
    }
    fn phase(&self) -> Phase {
        self.0.phase()
    }
    fn duty(&self) -> f64 {
        self.0.duty()
    }
    fn reset(&mut self) {
        self.0.reset();
    }
}

impl LawsMut<MassLaws> for FailsLater {
    fn laws_mut(&mut self) -> &mut MassLaws {
        self.0.laws_mut()
    }
}

#[test]
fn a_control_error_becomes_a_fault_and_the_fallback_holds_the_run() {
    let s = MassSetup::nominal(1300.0);
    let inner = AnyController::new(s.laws(), &spec(0.6), &s.sim.timing, "x, ẋ, F̃").unwrap();
    let bare = s.run_with(&mut FailsLater(inner.clone()), &mut ());
    assert_eq!(bare.label, RunLabel::Failed);
    // With every guard off the wrapper is transparent: the error ends the run, as bare.
    let mut off = Guarded::new(s.laws(), FailsLater(inner.clone()), SafetyParams::OFF);
    assert_eq!(s.run_with(&mut off, &mut ()).label, RunLabel::Failed);
    let mut g = Guarded::new(s.laws(), FailsLater(inner), checking());
    let out = s.run_with(&mut g, &mut ());
    assert!(out.cost.is_some());
    let f = g.fault().unwrap();
    assert_eq!(f.kind, FaultKind::Control(FaultReason::Unreachable));
    assert!((f.time - 0.3).abs() < 1e-9);
    // The fallback is the impedance law: from 0.3 s the run is the impedance run's, which
    // converges at 1300 N/m.
    assert_eq!(out.label, RunLabel::Converged);
}

#[test]
fn the_force_filter_is_a_state_of_the_exact_map() {
    let mut s = MassSetup::nominal(3200.0);
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    let s = setup_at(&s, 0.02, 2e-3, 3200.0).unwrap();
    let bare = period_map(&s, 0.6).unwrap();
    let mut f = s.clone();
    f.safety.force_filter = Some(30.0);
    let filtered = period_map(&f, 0.6).unwrap();
    assert_eq!(filtered.layout.filter, 1);
    assert_eq!(filtered.layout.dim(), bare.layout.dim() + 1);
    assert_eq!(filtered.labels.last().unwrap(), "filter[0]");
    // The other guards are left out of the linear analysis: the same map with them on.
    f.safety.effort_limit = Some(1.0);
    f.safety.setpoint_velocity_limit = Some(0.01);
    assert_eq!(period_map(&f, 0.6).unwrap().matrix, filtered.matrix);
    // A filter near the Nyquist frequency barely changes ρ; a slow one changes it.
    let mut fast = s.clone();
    fast.safety.force_filter = Some(450.0);
    let r_bare = bare.spectral_radius();
    let r_fast = period_map(&fast, 0.6).unwrap().spectral_radius();
    assert!(
        (r_fast - r_bare).abs() < 0.05 * r_bare,
        "{r_fast} vs {r_bare}"
    );
    assert!((filtered.spectral_radius() - r_bare).abs() > 1e-3);
    // The linear setup keeps the guards; the map takes the filter from them.
    assert_eq!(linear_setup(&f).unwrap().safety.force_filter, Some(30.0));
}

#[test]
fn the_filters_delay_costs_stable_duty_and_simulation_agrees() {
    // At 3200 N/m the hybrid is stable up to some n; a slow force filter (10 Hz) shrinks that.
    let mut s = MassSetup::nominal(3200.0);
    s.plant.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    let mut f = s.clone();
    f.safety.force_filter = Some(10.0);
    let duties: Vec<f64> = (0..=20).map(|i| f64::from(i) / 20.0).collect();
    let rho = |x: &MassSetup, n: f64| period_map(x, n).unwrap().spectral_radius();
    let pick = duties
        .iter()
        .copied()
        .find(|&n| rho(&s, n) < 0.99 && rho(&f, n) > 1.01)
        .expect("a duty the filter makes unstable");
    eprintln!(
        "n = {pick}: rho {:.4} without the filter, {:.4} with it",
        rho(&s, pick),
        rho(&f, pick)
    );
    // The simulations agree with the maps: without the filter the run settles, with it the
    // error grows (labelled diverging, or past the bound).
    let mut long = s.clone();
    long.sim.samples = 3000;
    let mut longf = f.clone();
    longf.sim.samples = 3000;
    let a = long.run_spec(&spec(pick), &mut ()).unwrap();
    let b = longf.run_spec(&spec(pick), &mut ()).unwrap();
    assert_eq!(a.label, RunLabel::Converged, "n = {pick}");
    assert!(
        matches!(
            b.label,
            RunLabel::Diverging | RunLabel::Diverged | RunLabel::Oscillating
        ),
        "n = {pick}: {:?}",
        b.label
    );
}

#[test]
fn bad_safety_parameters_name_their_field() {
    let mut s = MassSetup::nominal(1300.0);
    s.safety.effort_limit = Some(-1.0);
    assert_eq!(s.validate().unwrap_err().field, "safety.effort_limit");
    s.safety = SafetyParams {
        duty_step_limit: Some(1.5),
        ..SafetyParams::OFF
    };
    assert_eq!(s.validate().unwrap_err().field, "safety.duty_step_limit");
    s.safety = SafetyParams {
        force_filter: Some(600.0),
        ..SafetyParams::OFF
    };
    let e = s.validate().unwrap_err();
    assert_eq!(e.field, "safety.force_filter");
    assert!(e.to_string().contains("Nyquist"), "{e}");
    s.safety = SafetyParams::OFF;
    s.sim.glitch = Some(SensorGlitch {
        kind: GlitchKind::Nan,
        start: 0.1,
        duration: 0.0,
    });
    assert_eq!(s.validate().unwrap_err().field, "sensor.glitch.duration");
}

#[test]
fn the_arms_linearised_map_carries_the_filter_and_simulation_agrees() {
    use impadm::stability::arm_period_map;
    let mut s = ArmSetup::nominal(3200.0);
    s.friction.coulomb = 0.0;
    s.sim.sensor.noise = 0.0;
    let mut f = s.clone();
    f.safety.force_filter = Some(10.0);
    let m = arm_period_map(&f, 0.5).unwrap();
    assert_eq!(m.map.layout.filter, 2);
    assert_eq!(
        m.map.labels[m.map.labels.len() - 2..],
        ["filter[0]", "filter[1]"]
    );
    let rho = |x: &ArmSetup, n: f64| arm_period_map(x, n).unwrap().spectral_radius();
    let pick = (0..=10)
        .map(|i| f64::from(i) / 10.0)
        .find(|&n| rho(&s, n) < 0.99 && rho(&f, n) > 1.01)
        .expect("a duty the filter makes unstable on the arm");
    eprintln!(
        "arm, n = {pick}: rho {:.4} without the filter, {:.4} with it",
        rho(&s, pick),
        rho(&f, pick)
    );
    let (mut a, mut b) = (s.clone(), f.clone());
    a.sim.samples = 3000;
    b.sim.samples = 3000;
    let (oa, ob) = (
        a.run_spec(&spec(pick), &mut ()).unwrap(),
        b.run_spec(&spec(pick), &mut ()).unwrap(),
    );
    assert_eq!(oa.label, RunLabel::Converged, "n = {pick}");
    assert_ne!(ob.label, RunLabel::Converged, "n = {pick}");
}
