//! The unilateral wall (MODEL §6a) on both plants: oracles for the contact law in the plant, the
//! sensor and the reference, and the controllers in free space and at impact (issue 18).

#![allow(clippy::float_cmp)] // exact zeros and bit-equal delayed forces are the claims

use impadm::arm::ArmSetup;
use impadm::contact::{Contact, ContactMetrics};
use impadm::control::{ControllerKind, Phase};
use impadm::integrate::rk4;
use impadm::mass::{MassPlant, MassSetup};
use impadm::plant::{Command, Plant};
use impadm::profile::{CommandProfile, Stiffness};
use impadm::reference::Reference;
use impadm::sim::{FnObserver, Sample};
use nalgebra::Vector2;

const GAP: f64 = 0.05;

/// The ideal mass (no friction, exact model, no delay or noise) against `contact`.
fn ideal_mass(ke: f64, contact: Contact, command: CommandProfile) -> MassSetup {
    let mut s = MassSetup::ideal(ke);
    s.contact = contact;
    s.command = command;
    s
}

/// Integrates the frictionless mass with no drive force from `(0, v)` for `duration` s at the
/// plant step; returns `(t, x, ẋ, F_ext)` after every step.
fn coast(contact: Contact, ke: f64, v: f64, duration: f64) -> Vec<(f64, f64, f64, f64)> {
    let mut setup = MassSetup::ideal(ke);
    setup.contact = contact;
    let plant: MassPlant = setup.plant();
    let h = setup.sim.timing.plant_step();
    let u = Command::Effort(0.0);
    let mut s = Vector2::new(0.0, v);
    let steps = (duration / h).round() as usize;
    let mut out = Vec::with_capacity(steps);
    for i in 0..steps {
        let t = i as f64 * h;
        s = rk4(|tt, ss| plant.deriv(tt, ss, &u, t), t, &s, h);
        out.push((t + h, s[0], s[1], plant.contact_force(t + h, &s)));
    }
    out
}

#[test]
fn a_free_flight_at_constant_velocity_reaches_the_wall_at_gap_over_v() {
    let (v, ke) = (0.4, 1e4);
    for contact in [
        Contact::spring_damper(0.0, GAP),
        Contact::hunt_crossley(0.5 * ke, 1.0, GAP),
    ] {
        let tr = coast(contact, ke, v, 0.3);
        let first = tr.iter().position(|s| s.3 != 0.0).unwrap();
        let h = 1e-4;
        let arrival = GAP / v;
        assert!(
            (tr[first].0 - arrival).abs() <= h + 1e-12,
            "{contact:?}: first force at {} s, the wall is reached at {arrival} s",
            tr[first].0
        );
        // Before: no force, so exactly constant velocity.
        assert!(tr[..first].iter().all(|s| s.3 == 0.0 && s.2 == v));
        // The wall never pulls.
        assert!(tr.iter().all(|s| s.3 <= 0.0));
    }
}

#[test]
fn an_undamped_wall_returns_the_mass_at_its_impact_speed_after_half_a_period() {
    // A linear spring without damping: contact lasts π sqrt(m/k), the rebound is elastic.
    let (v, ke) = (0.4, 1e4);
    let tr = coast(Contact::spring_damper(0.0, GAP), ke, v, 0.3);
    let first = tr.iter().position(|s| s.3 != 0.0).unwrap();
    let last = first + tr[first..].iter().position(|s| s.3 == 0.0).unwrap();
    let duration = tr[last].0 - tr[first].0;
    let half = std::f64::consts::PI * (1.0 / ke).sqrt();
    assert!((duration - half).abs() < 2e-4, "{duration} vs {half}");
    assert!(
        (tr[last].2 + v).abs() < 1e-3 * v,
        "exit speed {}",
        tr[last].2
    );
    // Then free flight away from the wall: no further contact.
    assert!(tr[last..].iter().all(|s| s.3 == 0.0 && s.2 < 0.0));
    // Hunt–Crossley damping dissipates: the mass leaves slower (restitution < 1).
    let tr = coast(Contact::hunt_crossley(0.5 * ke, 1.0, GAP), ke, v, 0.3);
    let first = tr.iter().position(|s| s.3 != 0.0).unwrap();
    let last = first + tr[first..].iter().position(|s| s.3 == 0.0).unwrap();
    let e = -tr[last].2 / v;
    assert!((0.5..0.99).contains(&e), "restitution {e}");
}

#[test]
fn the_reference_sees_the_same_wall_from_the_same_gap() {
    // Static balance of the desired impedance against the wall: K_d (x − x_0) = −k_e (x − gap).
    let g = impadm::target::TargetImpedance::nominal_mass();
    let (ke, x0) = (1000.0, 0.3);
    for contact in [
        Contact::spring_damper(20.0, GAP),
        Contact::hunt_crossley(500.0, 1.0, GAP),
    ] {
        let mut r = Reference::new(g);
        let (k, c) = (Stiffness::Constant(ke), CommandProfile::step(x0));
        for i in 0..50_000 {
            r.step(f64::from(i) * 1e-4, 1e-4, &k, &contact, &c);
        }
        let want = (g.stiffness * x0 + ke * GAP) / (g.stiffness + ke);
        assert!((r.position() - want).abs() < 1e-9, "{contact:?}");
    }
    // A command short of the wall: free space, the reference settles at the command.
    let mut r = Reference::new(g);
    let c = CommandProfile::step(0.03);
    for i in 0..50_000 {
        r.step(
            f64::from(i) * 1e-4,
            1e-4,
            &Stiffness::Constant(ke),
            &Contact::spring_damper(20.0, GAP),
            &c,
        );
    }
    assert!((r.position() - 0.03).abs() < 1e-9);
}

/// Records `(k, true force, measured force, position, phase, effort, state)` per sample.
type Row = (usize, f64, f64, f64, Phase, f64, Vector2<f64>);

fn record(s: &MassSetup, kind: ControllerKind) -> (impadm::sim::Outcome, Vec<Row>) {
    let mut rows = Vec::new();
    let mut obs = FnObserver(|x: &Sample<'_, MassPlant>| {
        rows.push((
            x.k, x.force, x.measured, x.position, x.phase, x.effort, *x.state,
        ));
    });
    let o = s.run_observed(kind, &mut obs).unwrap();
    (o, rows)
}

#[test]
fn the_sensor_reads_the_contact_force_late_and_reads_zero_in_free_space() {
    // No noise; the 2 ms delay is exactly two samples, so F̃_k = F_ext(t_{k−2}) bit for bit.
    let mut s = MassSetup::nominal(3000.0);
    s.contact = Contact::hunt_crossley(1500.0, 1.0, GAP);
    s.command = CommandProfile::Ramp {
        amplitude: 0.3,
        start: 0.0,
        rise: 0.3,
    };
    s.sim.sensor.noise = 0.0;
    let (o, rows) = record(&s, ControllerKind::Impedance);
    assert!(o.stable());
    let first = rows.iter().position(|r| r.1 != 0.0).unwrap();
    assert!(first > 10, "contact at sample {first}");
    assert!(rows[..first + 2].iter().all(|r| r.2 == 0.0));
    for k in 2..rows.len() {
        assert_eq!(rows[k].2, rows[k - 2].1, "sample {k}");
    }
}

#[test]
fn ideal_impedance_reproduces_the_reference_through_an_impact() {
    // MODEL §6a: the reference is the desired impedance against the same unilateral wall, so the
    // thesis's fig 4.6 claim (MODEL §10) carries over through free flight, impact and contact.
    let ramp = CommandProfile::Ramp {
        amplitude: 0.3,
        start: 0.0,
        rise: 0.3,
    };
    for ke in [100.0, 3000.0] {
        for contact in [
            Contact::spring_damper(2.0 * (ke * 1.0f64).sqrt() * 0.1, GAP),
            Contact::hunt_crossley(0.5 * ke, 1.0, GAP),
        ] {
            let s = ideal_mass(ke, contact, ramp.clone());
            let o = s.run(ControllerKind::Impedance).unwrap();
            let j = o.cost.unwrap();
            assert!(
                j < 2e-7 && o.max_abs_error < 1e-3,
                "k_e {ke}, {contact:?}: J {j:.3e}, max error {:.3e}",
                o.max_abs_error
            );
        }
    }
}

#[test]
fn every_fixed_duty_survives_a_stiff_impact_without_nan() {
    // Nominal noise, delay, friction and model error; 10 000 N/m, a step (the hardest impact).
    for n in [0.0, 0.25, 0.5, 0.75, 1.0] {
        let mut s = MassSetup::nominal(1e4);
        s.contact = Contact::hunt_crossley(5e3, 1.0, GAP);
        s.command = CommandProfile::step(0.3);
        s.sim.seed = 1001;
        let (o, rows) = record(&s, ControllerKind::Hybrid { duty: n });
        assert!(o.stable() && o.cost.unwrap().is_finite(), "n = {n}: {o:?}");
        assert!(
            rows.iter()
                .all(|r| r.5.is_finite() && r.6.iter().all(|v| v.is_finite()))
        );
        let w: Vec<f64> = rows.iter().map(|r| -r.1).collect();
        let x: Vec<f64> = rows.iter().map(|r| r.3).collect();
        let m = ContactMetrics::of(1e-3, &w, &x);
        assert!(m.first_contact.is_some() && m.peak_force.is_finite());
    }
}

#[test]
fn the_transfer_is_continuous_at_a_switch_that_coincides_with_the_impact() {
    // n = 0.5: samples 10 … 19 of each 20-sample period are admittance. Among gaps 1 mm apart,
    // find one whose first measured force arrives at the first admittance sample of a period;
    // there the servo's force must equal the impedance command computed at that very sample
    // (MODEL §9), although the measured force has just jumped from zero.
    let mut found = 0;
    for i in 0..60 {
        let gap = 0.02 + 1e-3 * f64::from(i);
        let mut s = MassSetup::nominal(1e4);
        s.contact = Contact::hunt_crossley(5e3, 1.0, gap);
        s.command = CommandProfile::step(0.3);
        s.sim.sensor.noise = 0.0;
        let (o, rows) = record(&s, ControllerKind::Hybrid { duty: 0.5 });
        assert!(o.stable());
        let k = rows.iter().position(|r| r.2 != 0.0).unwrap();
        if k % 20 != 10 || rows[k].4 != Phase::Admittance || rows[k - 1].4 != Phase::Impedance {
            continue;
        }
        found += 1;
        let laws = s.laws();
        let r = s.command.eval(k as f64 * 1e-3);
        let (x, v) = (rows[k].6[0], rows[k].6[1]);
        let f_i = laws.impedance_force(x, v, rows[k].2, r.pos, r.vel, r.acc);
        let servo = rows[k].5;
        assert!(
            (servo - f_i).abs() <= 1e-6 * (1.0 + f_i.abs()),
            "gap {gap}: servo {servo} N vs impedance {f_i} N at the switch"
        );
        // The jump from the previous sample's command is the impact's, not the switch's.
        let jump = (servo - rows[k - 1].5).abs();
        let f_i_prev = {
            let r = s.command.eval((k - 1) as f64 * 1e-3);
            let (x, v) = (rows[k - 1].6[0], rows[k - 1].6[1]);
            laws.impedance_force(x, v, rows[k - 1].2, r.pos, r.vel, r.acc)
        };
        assert!((jump - (f_i - f_i_prev).abs()).abs() <= 1e-6 * (1.0 + jump));
    }
    assert!(found > 0, "no gap put the impact on a switch");
}

#[test]
fn the_arm_meets_its_wall_along_the_normal_and_is_never_pulled() {
    // The arm starts 5 cm off a unilateral wall and is commanded 0.3 m along n̂.
    let mut s = ArmSetup::nominal(3000.0);
    s.contact = Contact::hunt_crossley(1500.0, 1.0, GAP);
    s.command = CommandProfile::Ramp {
        amplitude: 0.3,
        start: 0.0,
        rise: 0.3,
    };
    s.sim.sensor.noise = 0.0;
    let plant = s.plant();
    let n = plant.wall().normal();
    let mut rows = Vec::new();
    let mut obs = FnObserver(|x: &Sample<'_, impadm::arm::ArmPlant>| {
        rows.push((x.position, -n.dot(&x.force), x.force));
    });
    let o = s.run_observed(ControllerKind::Impedance, &mut obs).unwrap();
    assert!(o.stable(), "{o:?}");
    // Force only while penetrating, along n̂, pushing.
    for (x, w, f) in &rows {
        if *x <= GAP {
            assert_eq!(*w, 0.0);
        }
        assert!(*w >= 0.0);
        assert!((f - n * (-w)).norm() < 1e-12);
    }
    let w: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let x: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let m = ContactMetrics::of(1e-3, &w, &x);
    assert!(m.first_contact.is_some());
    // At rest in contact: the desired impedance's balance against the wall.
    let want = 100.0 * (0.3 - x[x.len() - 1]);
    assert!(
        (m.final_force - want).abs() < 0.1 * want,
        "{} vs {want}",
        m.final_force
    );
}

#[test]
fn training_and_the_stability_analysis_refuse_a_unilateral_wall() {
    // Their kernels and period maps model the bilateral spring only (MODEL §6a).
    let mut s = MassSetup::nominal(1000.0);
    s.contact = Contact::spring_damper(10.0, GAP);
    let e = impadm::stability::linear_setup(&s).unwrap_err();
    assert_eq!(e.field, "environment.contact");
    let mut set = impadm::train::TrainingSet::thesis_mass();
    if let impadm::train::PlantTemplate::Mass(t) = &mut set.plant {
        t.contact = Contact::hunt_crossley(0.0, 1.0, 0.0);
    }
    let e = set.validate().unwrap_err();
    assert_eq!(e.field, "environment.contact");
    // The bilateral default passes both.
    assert!(impadm::stability::linear_setup(&MassSetup::nominal(1000.0)).is_ok());
    assert!(impadm::train::TrainingSet::thesis_mass().validate().is_ok());
}
