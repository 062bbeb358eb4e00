#![allow(clippy::float_cmp)] // bit-for-bit comparisons are the claim of some tests here
//! Claims about the arm's controllers (MODEL §5, §7–§9):
//!
//! * with an exact model, no friction, delay or noise, impedance control reproduces the normal
//!   reference up to the zero-order hold's error, which is first order in `T`;
//! * the servo torque at every impedance → admittance switch equals the impedance torque of that
//!   sample (the transfer inverts the servo), up to rounding amplified by `k_p`;
//! * `n = 0` is pure impedance and `n = 1` pure admittance, bit for bit;
//! * a set-point outside the workspace ends the run with a control fault, never a NaN;
//! * invalid parameters are reported with the scenario file's field names.

use impadm::arm::{
    ArmAdmittance, ArmIo, ArmPlant, ArmSetup, ControllerKind, Linkage, joint_transfer,
};
use impadm::control::{AdmittanceControl, ImpedanceControl, Phase, SwitchedLaws};
use impadm::error::{Fault, FaultReason};
use impadm::plant::{Input, IoCommand, Plant};
use impadm::policy::FixedDuty;
use impadm::sim::{FnObserver, Outcome, Sample};
use impadm::timing::Timing;
use nalgebra::{Vector2, Vector4};
use proptest::prelude::*;

/// What an observer keeps of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Rec {
    t: f64,
    state: Vector4<f64>,
    measured: Vector2<f64>,
    effort: Vector2<f64>,
    command: Option<IoCommand<ArmIo>>,
    phase: Phase,
    reference: f64,
    position: f64,
}

fn record(s: &Sample<'_, ArmPlant>) -> Rec {
    Rec {
        t: s.t,
        state: *s.state,
        measured: s.measured,
        effort: s.effort,
        command: s.command.copied(),
        phase: s.phase,
        reference: s.reference,
        position: s.position,
    }
}

fn run_recorded(setup: &ArmSetup, kind: ControllerKind) -> (Outcome, Vec<Rec>) {
    let mut recs = Vec::new();
    let o = setup
        .run_observed(
            kind,
            &mut FnObserver(|s: &Sample<'_, ArmPlant>| recs.push(record(s))),
        )
        .unwrap();
    (o, recs)
}

/// The 1-DOF analogue of the ideal arm under impedance control, as a sampled-data system.
///
/// With an exact model, the held torque `τ_k = M q̈*_k + C q̇ + G − Jᵀ F_k` gives the Cartesian
/// acceleration `p̈ = ẍ*_k + Λ⁻¹ (F_ext(t) − F_k)` (`Λ⁻¹ = J M⁻¹ Jᵀ`) plus the drift of `M, C, G,
/// J` over the sample. Along `n̂` with `Λ⁻¹` frozen at `q(0)` this is a point of mass `m_n =
/// 1/(n̂ᵀ Λ⁻¹ n̂)` whose desired acceleration is held while the wall force acts continuously:
/// `ẍ = a_k − (k_e/m_n)(x − x_k)`, `a_k = ẍ_0 + (−D_d ẋ_k − K_d (x_k − x_0) − k_e x_k)/M_d`.
/// Returns its cost against the same reference.
fn sampled_point_cost(setup: &ArmSetup) -> f64 {
    let ke = setup.stiffness.constant().unwrap();
    let q0 = setup.initial;
    let l = setup.arm.linkage();
    let d = impadm::arm::ArmDynamics::new(&setup.arm);
    let j = l.jacobian(&q0);
    let lambda_inv = j * d.inertia(&q0).try_inverse().unwrap() * j.transpose();
    let n = setup.wall().normal();
    let m_n = 1.0 / n.dot(&(lambda_inv * n));
    let g = setup.target.normal;
    let timing = setup.sim.timing;
    let (dt, h) = (timing.sample_period, timing.plant_step());
    let mut x = Vector2::<f64>::zeros();
    let mut reference = impadm::reference::Reference::new(g);
    let mut cost = impadm::cost::Cost::new();
    for k in 0..=setup.sim.samples {
        let t = k as f64 * dt;
        cost.add(x[0] - reference.position());
        if k == setup.sim.samples {
            break;
        }
        let r = setup.command.eval(t);
        let a_k = r.acc
            + (-g.damping * (x[1] - r.vel) - g.stiffness * (x[0] - r.pos) - ke * x[0]) / g.inertia;
        let x_k = x[0];
        for s in 0..timing.substeps {
            let ts = t + f64::from(s) * h;
            x = impadm::integrate::rk4(
                |_t, y: &Vector2<f64>| Vector2::new(y[1], a_k - ke / m_n * (y[0] - x_k)),
                ts,
                &x,
                h,
            );
            reference.step(ts, h, &setup.stiffness, &setup.contact, &setup.command);
        }
    }
    cost.value(dt)
}

#[test]
fn ideal_impedance_follows_the_normal_reference() {
    // With M̂ = M, no friction, no delay and no noise, the computed torque makes the Cartesian
    // closed loop exactly the desired impedance against the wall (the reference model of MODEL §10
    // along n̂, and error 0 along t̂) -- except that the torque is held over each sample. What
    // remains is the hold error, which (i) is first order in T, so halving T divides J by ~4,
    // and (ii) is that of the 1-DOF analogue, a point of the arm's Cartesian mass along n̂ with
    // the same sample-and-hold (`sampled_point_cost`): we assert J within 0.8…1.25 of it
    // (the rest is the drift of M, C, G and J over the sample). The
    // tangential excursion is the same hold error leaking through the arm's coupling, smaller
    // than the normal one.
    for ke in [10.0, 1400.0, 3200.0] {
        let setup = ArmSetup::ideal(ke);
        let plant = setup.plant();
        let (o, recs) = run_recorded(&setup, ControllerKind::Impedance);
        let j = o.cost.expect("stable");
        let j_point = sampled_point_cost(&setup);
        let tangential = recs
            .iter()
            .map(|r| plant.tangential_position(&r.state).abs())
            .fold(0.0, f64::max);
        assert!(
            (0.8..1.25).contains(&(j / j_point)),
            "k_e = {ke}: J = {j:e} vs the sampled 1-DOF analogue {j_point:e}; max |x − x_r| = {:e} m",
            o.max_abs_error
        );
        assert!(
            tangential < o.max_abs_error,
            "k_e = {ke}: tangential excursion {tangential:e} m vs normal error {:e} m",
            o.max_abs_error
        );

        let mut half = setup.clone();
        half.sim.timing = Timing::new(5e-4, 10, 0.02).unwrap();
        half.sim.samples = 2000;
        let j_half = half.run(ControllerKind::Impedance).unwrap().cost.unwrap();
        let ratio = j / j_half;
        assert!(
            (3.0..5.5).contains(&ratio),
            "k_e = {ke}: J(T) / J(T/2) = {ratio} (J(T) = {j:e}, J(T/2) = {j_half:e})"
        );
    }
}

/// The impedance torque the controller computes from a recorded sample.
fn impedance_at(setup: &ArmSetup, plant: &ArmPlant, r: &Rec) -> Vector2<f64> {
    let input = Input {
        t: r.t,
        kin: plant.kinematics(&r.state),
        force: r.measured,
        reference: plant.reference(setup.command.eval(r.t)),
    };
    setup.laws().impedance(&input)
}

#[test]
fn torque_is_continuous_at_every_impedance_to_admittance_switch() {
    // At a switch the set-point is q_d = q + k_p⁻¹(τ_i − Ĉq̇ − Ĝ + k_v q̇), sent through
    // p_d = FK(q_d) and back through IK, so the servo torque k_p(q_d − q) − k_v q̇ + Ĉq̇ + Ĝ
    // equals τ_i up to k_p times the rounding of q_d: a few ulps of |q| ≈ 2 rad through FK and
    // IK (conditioning 1/|sin q2| ≈ 1.2 here). Tolerance: k_p · 16 ε · (1 + |q|) ≈ 1e-8 N m,
    // against torques of tens of N m (measured: at most 5.4e-10 N m).
    for (ke, duty) in [(10.0, 0.5), (1400.0, 0.3), (3200.0, 0.8)] {
        let setup = ArmSetup::nominal(ke);
        let plant = setup.plant();
        let (o, recs) = run_recorded(&setup, ControllerKind::Hybrid { duty });
        assert!(o.stable(), "{o:?}");
        let kp = setup.servo.kp.max();
        let mut switches = 0;
        let mut worst: f64 = 0.0;
        for w in recs.windows(2) {
            if w[0].phase == Phase::Impedance && w[1].phase == Phase::Admittance {
                switches += 1;
                let tau_i = impedance_at(&setup, &plant, &w[1]);
                let diff = (w[1].effort - tau_i).abs().max();
                let qmax = w[1].state.fixed_rows::<2>(0).abs().max();
                let tol = kp * 16.0 * f64::EPSILON * (1.0 + qmax);
                worst = worst.max(diff);
                assert!(
                    diff < tol,
                    "k_e = {ke}, n = {duty}, t = {}: servo {} vs impedance {tau_i} (|Δ| = {diff:e} > {tol:e})",
                    w[1].t,
                    w[1].effort
                );
                // Before the switch the command was the impedance torque itself.
                assert!(matches!(w[0].command, Some(IoCommand::<ArmIo>::Effort(_))));
            }
        }
        // 1 s = 50 periods of 20 samples, each with one switch.
        assert_eq!(switches, 50, "k_e = {ke}, n = {duty}");
    }
}

proptest! {
    #[test]
    fn joint_transfer_reproduces_the_torque_and_its_rate(
        q1 in 0.5..2.5f64, q2 in -2.8..-0.3f64, w1 in -3.0..3.0f64, w2 in -3.0..3.0f64,
        t1 in -50.0..50.0f64, t2 in -50.0..50.0f64, r1 in -5e3..5e3f64, r2 in -5e3..5e3f64,
        fx in -100.0..100.0f64, fy in -100.0..100.0f64,
    ) {
        let setup = ArmSetup::nominal(1000.0);
        let laws = setup.laws();
        let (m, l, servo) = (laws.dynamics(), laws.linkage(), setup.servo);
        let (q, w) = (Vector2::new(q1, q2), Vector2::new(w1, w2));
        let (tau, rate, f) = (Vector2::new(t1, t2), Vector2::new(r1, r2), Vector2::new(fx, fy));
        let sp = joint_transfer(m, l, &servo, &q, &w, &f, &tau, &rate);
        // The servo's torque at the switch instant is τ_i.
        let servo_tau = servo.kp.component_mul(&(sp.q - q)) - servo.kv.component_mul(&w)
            + m.coriolis_torque(&q, &w) + m.gravity(&q);
        let tol = servo.kp.max() * 8.0 * f64::EPSILON * (1.0 + q.abs().max());
        prop_assert!((servo_tau - tau).abs().max() < tol, "{servo_tau} vs {tau}");
        // Its rate, with the model's prediction of q̈ (and Ĉq̇ + Ĝ held), is τ̇_i.
        let qdd = m.solve(&q, &(tau + l.jacobian(&q).transpose() * f
            - m.coriolis_torque(&q, &w) - m.gravity(&q)));
        let servo_rate = servo.kp.component_mul(&(sp.q_dot - w)) - servo.kv.component_mul(&qdd);
        prop_assert!((servo_rate - rate).abs().max() < 1e-6 * (1.0 + rate.abs().max()),
            "{servo_rate} vs {rate}");
    }
}

#[test]
fn duty_zero_is_impedance_and_duty_one_is_admittance_bit_for_bit() {
    for ke in [10.0, 3200.0] {
        let setup = ArmSetup::nominal(ke);
        for (pure, duty) in [
            (ControllerKind::Impedance, 0.0),
            (ControllerKind::Admittance, 1.0),
        ] {
            let (a, ra) = run_recorded(&setup, pure);
            let (b, rb) = run_recorded(&setup, ControllerKind::Hybrid { duty });
            assert_eq!(a, b, "k_e = {ke}: {pure:?} vs n = {duty}");
            assert_eq!(ra.len(), rb.len());
            for (x, y) in ra.iter().zip(rb.iter()) {
                assert_eq!(x.state, y.state, "t = {}", x.t);
                assert_eq!(x.command, y.command, "t = {}", x.t);
                assert_eq!(x.position.to_bits(), y.position.to_bits());
            }
        }
    }
}

#[test]
fn same_seed_same_run_bit_for_bit() {
    let setup = ArmSetup::nominal(1400.0);
    let kind = ControllerKind::Hybrid { duty: 0.45 };
    let (a, ra) = run_recorded(&setup, kind);
    let (b, rb) = run_recorded(&setup, kind);
    assert_eq!(a, b);
    assert_eq!(ra, rb);
    let mut other = setup.clone();
    other.sim.seed = 1;
    assert_ne!(other.run(kind).unwrap().cost, a.cost);
}

#[test]
fn a_setpoint_outside_the_workspace_is_a_control_fault() {
    // A 2 m step along n̂ puts p_0 beyond the 1.2 m reach; in soft contact the admittance model
    // carries p_d after it until inverse kinematics refuses.
    let mut setup = ArmSetup::nominal(10.0);
    setup.command = impadm::profile::CommandProfile::step(2.0);
    let o = setup.run(ControllerKind::Admittance).unwrap();
    match o.fault {
        Some(Fault::Control {
            time,
            reason,
            position,
        }) => {
            let r = Vector2::new(position[0], position[1]).norm();
            assert!(time > 0.0 && time < 1.0, "{o:?}");
            match reason {
                FaultReason::Unreachable => assert!(r > 1.2, "|p_d| = {r}"),
                FaultReason::Singular => assert!((r - 1.2).abs() < 1e-5, "|p_d| = {r}"),
            }
        }
        other => panic!("expected a control fault, got {other:?} ({o:?})"),
    }
    assert_eq!(o.cost, None);
    assert!(o.max_abs_error.is_finite());

    // The law itself, at the first sample, with a desired point 1 m beyond the reach.
    let setup = ArmSetup::nominal(10.0);
    let plant = setup.plant();
    let laws = setup.laws();
    let x0 = plant.initial_state();
    let input = Input {
        t: 0.0,
        kin: plant.kinematics(&x0),
        force: Vector2::zeros(),
        reference: plant.reference(setup.command.eval(0.0)),
    };
    let far = ArmAdmittance {
        p: input.reference.pos + setup.wall().normal() * 1.0,
        p_dot: Vector2::zeros(),
    };
    let err = laws.setpoint(&far, &input).unwrap_err();
    assert_eq!(err.reason, FaultReason::Unreachable, "{err:?}");
    // At the plant state the set-point is the measured configuration.
    let here = laws.admittance_from_plant(&input);
    let sp = laws.setpoint(&here, &input).unwrap();
    assert!((sp.q - input.kin.q).abs().max() < 1e-14, "{sp:?}");
    assert!(sp.q_dot.abs().max() < 1e-14, "{sp:?}");
}

#[test]
fn features_are_base_frame_relative_to_the_contact_point() {
    let setup = ArmSetup::nominal(1400.0);
    let plant = setup.plant();
    let laws = setup.laws();
    let mut x = plant.initial_state();
    let input = |x: &Vector4<f64>, f: Vector2<f64>| Input {
        t: 0.0,
        kin: plant.kinematics(x),
        force: f,
        reference: plant.reference(setup.command.eval(0.0)),
    };
    let f = Vector2::new(1.5, -2.5);
    assert_eq!(
        laws.features(&input(&x, f)),
        [0.0, 0.0, 1.5, 0.0, 0.0, -2.5]
    );
    x[2] = 0.3;
    x[3] = -0.2;
    x[0] += 0.01;
    let feat = laws.features(&input(&x, f));
    let l: Linkage = setup.arm.linkage();
    let q = Vector2::new(x[0], x[1]);
    let p = l.position(&q) - setup.wall().contact();
    let v = l.jacobian(&q) * Vector2::new(x[2], x[3]);
    let want = [p[0], v[0], 1.5, p[1], v[1], -2.5];
    for (a, b) in feat.iter().zip(want.iter()) {
        assert!((a - b).abs() < 1e-14, "{feat:?} vs {want:?}");
    }
}

#[test]
fn the_wall_pushes_back_along_its_normal() {
    let setup = ArmSetup::nominal(2000.0);
    let plant = setup.plant();
    let w = setup.wall();
    let c = std::f64::consts::FRAC_1_SQRT_2;
    assert!((w.normal() - Vector2::new(c, -c)).abs().max() < 1e-15);
    assert!((w.tangent() - Vector2::new(c, c)).abs().max() < 1e-15);
    // Move the tip 1 cm into the wall: F = −k_e · 0.01 n̂; τ_ext = Jᵀ F.
    let l = setup.arm.linkage();
    let q0 = setup.initial;
    let dq = l.jacobian(&q0).try_inverse().unwrap() * (w.normal() * 0.01);
    let mut x = plant.initial_state();
    x[0] += dq[0];
    x[1] += dq[1];
    let xn = plant.normal_position(&x);
    let f = plant.contact_force(0.0, &x);
    assert!((f + w.normal() * (2000.0 * xn)).abs().max() < 1e-12, "{f}");
    assert!((xn - 0.01).abs() < 1e-3, "x_n = {xn}");
    // The command is lifted along n̂.
    let r = plant.reference(impadm::profile::Ref1 {
        pos: 0.5,
        vel: 0.1,
        acc: -2.0,
    });
    assert!((r.pos - (w.contact() + w.normal() * 0.5)).abs().max() < 1e-15);
    assert!((r.vel - w.normal() * 0.1).abs().max() < 1e-15);
    assert!((r.acc + w.normal() * 2.0).abs().max() < 1e-15);
}

#[test]
fn invalid_parameters_name_their_field() {
    let base = ArmSetup::nominal(100.0);
    assert!(base.validate().is_ok());
    type Edit = fn(&mut ArmSetup);
    let cases: [(&str, Edit); 10] = [
        ("arm.link_length_1", |s| s.arm.link_length_1 = -0.7),
        ("arm.coulomb", |s| s.friction.coulomb = f64::NAN),
        ("arm.initial_angle_2", |s| s.initial[1] = 0.0),
        ("model.motor_inertia_2", |s| s.model.motor_inertia_2 = 0.0),
        ("model.point_mass_1", |s| s.model.point_mass_1 = -1.0),
        ("target.tangential.inertia", |s| {
            s.target.tangential.inertia = 0.0;
        }),
        ("servo.kv_2", |s| s.servo.kv[1] = -500.0),
        ("environment.angle", |s| s.wall_angle = f64::INFINITY),
        ("environment.stiffness", |s| {
            s.stiffness = impadm::profile::Stiffness::Constant(-1.0);
        }),
        ("sensor.delay", |s| s.sim.sensor.delay = -1e-3),
    ];
    for (field, edit) in cases {
        let mut s = base.clone();
        edit(&mut s);
        let e = s.validate().unwrap_err();
        assert_eq!(e.field, field, "{e}");
    }
    let e = base.run(ControllerKind::Hybrid { duty: 1.5 }).unwrap_err();
    assert_eq!(e.field, "controller.duty");
}

#[test]
fn pure_controllers_from_laws_match_the_setup_runs() {
    let setup = ArmSetup::nominal(700.0);
    let a = setup.run(ControllerKind::Impedance).unwrap();
    let b = setup.run_with(&mut ImpedanceControl::new(setup.laws()), &mut ());
    assert_eq!(a, b);
    let a = setup.run(ControllerKind::Admittance).unwrap();
    let b = setup.run_with(&mut AdmittanceControl::new(setup.laws()), &mut ());
    assert_eq!(a, b);
    let a = setup.run(ControllerKind::Hybrid { duty: 0.35 }).unwrap();
    let b = setup.run_hybrid(FixedDuty(0.35), &mut ());
    assert_eq!(a, b);
}
