//! The task-space controller for any number of joints (MODEL §18): the planar reduction gives
//! the arm's controller; the task-space inverse dynamics, the transfer and the damped inverse
//! kinematics hold on a redundant 7-joint robot; bad parameters are refused by name; updates do
//! not allocate.

use impadm::arm::{ArmLaws, ArmSetup, ControllerKind};
use impadm::control::{AnyController, Controller, ControllerSpec, Hybrid, SwitchedLaws};
use impadm::ndof::{
    JointServo, NdofConfig, NdofIo, NdofLaws, OnPlanarArm, PlanarArmModel, Posture, RobotState,
    TaskFrame, TaskReference, planar_config,
};
use impadm::plant::{Command, Input};
use impadm::policy::FixedDuty;
use impadm::target::TargetImpedance;
use nalgebra::{Matrix3, Rotation3, SMatrix, SVector, Vector2, Vector3, Vector6};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// The n-DOF controller on impadm's planar arm against the arm's own controller.
///
/// Impedance is the same computation (bit for bit here); pure admittance differs by the inverse
/// kinematics (one Gauss–Newton step with the robot's Jacobian at the measured `q` against the
/// arm's closed-form inverse), 6e-6 relative; the hybrid also by the transfer's desired
/// velocity, `J(q) q̇_d` against the arm's `J(q_d) q̇_d` (the robot gives no Jacobian at
/// `q_d`), first order in the servo deflection `q_d − q`: measured 5.7e-4 to 1.7e-3 relative
/// at 700 and 3200 N/m, 7.5e-3 (n = 0.6) and 9.1e-2 (n = 0.95) at 10 N/m, where a switch every
/// period and a fast soft-contact motion make it count (MODEL §18.6).
#[test]
fn the_planar_reduction_is_the_arms_controller() {
    for ke in [10.0, 700.0, 3200.0] {
        let setup = ArmSetup::nominal(ke);
        for (kind, tol) in [
            (ControllerKind::Impedance, 1e-12),
            (ControllerKind::Admittance, 1e-5),
            (
                ControllerKind::Hybrid { duty: 0.6 },
                if ke < 100.0 { 1e-2 } else { 3e-3 },
            ),
            (
                ControllerKind::Hybrid { duty: 0.95 },
                if ke < 100.0 { 0.12 } else { 3e-3 },
            ),
        ] {
            let spec: ControllerSpec = kind.into();
            let native = setup.run(kind).unwrap();
            let laws = NdofLaws::new(planar_config(&setup, 0.0)).unwrap();
            let inner =
                AnyController::new(laws, &spec, &setup.sim.timing, impadm::arm::POLICY_INPUTS)
                    .unwrap();
            let mut c = OnPlanarArm::new(inner, &setup.model);
            let ndof = setup.run_with(&mut c, &mut ());
            let (a, b) = (native.cost.unwrap(), ndof.cost.unwrap());
            assert!(
                rel(a, b) <= tol,
                "k_e = {ke}, {}: J {a:e} vs {b:e}",
                kind.label()
            );
        }
    }
}

/// The transfer against the arm's: the desired position agrees to second order and the desired
/// velocity to first order in the servo deflection `δ = q_d − q` (|∂J/∂q| ≤ l_1 + l_2).
#[test]
fn the_planar_transfer_is_the_arms_to_first_order() {
    use impadm::arm::ArmKinematics;
    let setup = ArmSetup::nominal(10.0);
    let arm = setup.laws();
    let laws = NdofLaws::new(planar_config(&setup, 0.0)).unwrap();
    let model = PlanarArmModel::new(&setup.model);
    let reach = setup.model.link_length_1 + setup.model.link_length_2;
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    for _ in 0..200 {
        let q =
            setup.initial + Vector2::new(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2));
        let q_dot = Vector2::new(rng.random_range(-1.5..1.5), rng.random_range(-1.5..1.5));
        let f = Vector2::new(rng.random_range(-10.0..10.0), rng.random_range(-10.0..10.0));
        let rate = Vector2::new(rng.random_range(-1e4..1e4), rng.random_range(-1e4..1e4));
        let r = impadm::arm::ArmReference {
            pos: Vector2::new(0.3, 0.5),
            vel: Vector2::zeros(),
            acc: Vector2::zeros(),
        };
        let ia = Input {
            t: 0.0,
            kin: ArmKinematics { q, q_dot },
            force: f,
            reference: r,
        };
        let tau = arm.impedance(&ia);
        let native = arm.transfer(&ia, tau, rate);
        let input = Input {
            t: 0.0,
            kin: model.state(&q, &q_dot),
            force: Vector6::new(f[0], f[1], 0.0, 0.0, 0.0, 0.0),
            reference: TaskReference {
                position: Vector3::new(r.pos[0], r.pos[1], 0.0),
                ..TaskReference::at_rest(Vector3::zeros(), Matrix3::identity())
            },
        };
        let ours = laws.transfer(&input, tau, rate);
        let frame = laws.config().frame;
        let p = frame.to_base(&ours.y);
        let v = frame.to_base(&ours.y_dot);
        let c = frame.contact();
        let dp = (Vector2::new(p[0] + c[0], p[1] + c[1]) - native.p).norm();
        let dv = (Vector2::new(v[0], v[1]) - native.p_dot).norm();
        let delta = (ours.q_null - q).norm();
        let qd_dot = ours.q_null_dot.norm();
        assert!(
            dp <= reach * delta * delta,
            "|Δp| = {dp:e} for |δ| = {delta:e}"
        );
        assert!(
            dv <= 2.0 * reach * delta * qd_dot,
            "|Δṗ| = {dv:e} for |δ| = {delta:e}, |q̇_d| = {qd_dot:e}"
        );
        assert!(dv > 0.0 || delta == 0.0);
    }
}

/// The impedance torque of the reduced controller is the arm's eq 3.12 at arbitrary states.
#[test]
fn the_planar_impedance_torque_is_eq_3_12() {
    let setup = ArmSetup::nominal(3200.0);
    let arm: ArmLaws = setup.laws();
    let laws = NdofLaws::new(planar_config(&setup, 0.0)).unwrap();
    let model = PlanarArmModel::new(&setup.model);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..200 {
        let q = Vector2::new(rng.random_range(0.8..2.3), rng.random_range(-2.5..-0.4));
        let q_dot = Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let f = Vector2::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0));
        let r = impadm::arm::ArmReference {
            pos: Vector2::new(rng.random_range(-0.5..0.5), rng.random_range(0.0..1.0)),
            vel: Vector2::new(rng.random_range(-0.2..0.2), rng.random_range(-0.2..0.2)),
            acc: Vector2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)),
        };
        let want = arm.impedance_torque(&q, &q_dot, &f, &r);
        let tr = TaskReference {
            position: Vector3::new(r.pos[0], r.pos[1], 0.0),
            velocity: Vector3::new(r.vel[0], r.vel[1], 0.0),
            acceleration: Vector3::new(r.acc[0], r.acc[1], 0.0),
            ..TaskReference::at_rest(Vector3::zeros(), Matrix3::identity())
        };
        let got = laws.impedance_torque(
            &model.state(&q, &q_dot),
            &Vector6::new(f[0], f[1], 0.0, 0.0, 0.0, 0.0),
            &tr,
        );
        assert!(
            (got - want).norm() <= 1e-9 * want.norm().max(1.0),
            "{got} vs {want}"
        );
    }
}

/// A random 7-joint robot state: `M` symmetric positive definite, a full-rank Jacobian.
fn robot7(rng: &mut ChaCha8Rng) -> RobotState<7> {
    let a = SMatrix::<f64, 7, 7>::from_fn(|_, _| rng.random_range(-0.5..0.5));
    let mass = a * a.transpose() + SMatrix::<f64, 7, 7>::identity() * 0.3;
    RobotState {
        q: SVector::from_fn(|_, _| rng.random_range(-1.0..1.0)),
        q_dot: SVector::from_fn(|_, _| rng.random_range(-0.5..0.5)),
        position: Vector3::new(0.5, 0.05, 0.35)
            + Vector3::from_fn(|_, _| rng.random_range(-0.01..0.01)),
        rotation: Rotation3::from_euler_angles(
            rng.random_range(-0.05..0.05) + std::f64::consts::PI,
            rng.random_range(-0.05..0.05),
            rng.random_range(-0.05..0.05),
        )
        .into_inner(),
        jacobian: SMatrix::from_fn(|_, _| rng.random_range(-0.6..0.6)),
        jdot_qdot: Vector6::from_fn(|_, _| rng.random_range(-0.1..0.1)),
        mass,
        coriolis: SVector::from_fn(|_, _| rng.random_range(-2.0..2.0)),
        gravity: SVector::from_fn(|_, _| rng.random_range(-20.0..20.0)),
    }
}

/// A 7-joint configuration: an inclined surface, its normal and one tangent under the hybrid,
/// the second tangent free, the orientation held by stiff rotational impedance.
fn config7(ik_damping: f64) -> NdofConfig<7> {
    let axes = Rotation3::from_euler_angles(0.0, 0.4, 0.0).into_inner();
    let rot = TargetImpedance::with_damping_ratio(0.05, 20.0, 0.9);
    NdofConfig {
        frame: TaskFrame::new(
            axes,
            Vector3::new(0.5, 0.05, 0.35),
            Rotation3::from_euler_angles(std::f64::consts::PI, 0.0, 0.0).into_inner(),
        ),
        axes: [
            Some(TargetImpedance::with_damping_ratio(1.0, 100.0, 0.7)),
            Some(TargetImpedance::with_damping_ratio(1.0, 400.0, 0.9)),
            None,
            Some(rot),
            Some(rot),
            Some(rot),
        ],
        servo: JointServo {
            kp: SVector::repeat(2e4),
            kv: SVector::repeat(60.0),
        },
        posture: Posture {
            rest: SVector::zeros(),
            stiffness: 25.0,
            damping: 10.0,
        },
        ik_damping,
        joint_rate_limit: f64::INFINITY,
        inertia_damping: 0.0,
        feature_axes: [Vector3::x(), Vector3::z()],
        sample_period: 1e-3,
    }
}

fn reference7(rng: &mut ChaCha8Rng, frame: &TaskFrame) -> TaskReference {
    TaskReference::along_normal(
        frame,
        rng.random_range(-0.01..0.01),
        rng.random_range(-0.1..0.1),
        rng.random_range(-1.0..1.0),
    )
}

/// Task-space inverse dynamics: the joint acceleration the impedance torque produces through the
/// robot's dynamics realises the desired task acceleration on every controlled axis, whatever
/// the posture task asks for (it acts in the null space only).
#[test]
fn the_impedance_law_realises_the_task_acceleration_on_a_redundant_arm() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..50 {
        let s = robot7(&mut rng);
        let w = Vector6::from_fn(|_, _| rng.random_range(-20.0..20.0));
        let mut task_acc = Vec::new();
        for stiffness in [1.0, 400.0] {
            let mut cfg = config7(0.0);
            cfg.posture.stiffness = stiffness;
            cfg.posture.rest = SVector::from_fn(|j, _| 0.3 * j as f64);
            let laws = NdofLaws::new(cfg).unwrap();
            let r = reference7(&mut ChaCha8Rng::seed_from_u64(3), &cfg.frame);
            let tau = laws.impedance_torque(&s, &w, &r);
            // q̈ = M⁻¹ (τ + Jᵀ w − c − g); the task acceleration J_t q̈ + J̇_t q̇.
            let qdd = s
                .mass
                .cholesky()
                .unwrap()
                .solve(&(tau + s.jacobian.transpose() * w - s.coriolis - s.gravity));
            let acc = cfg.frame.to_task(&(s.jacobian * qdd + s.jdot_qdot));
            // The desired one, per controlled axis (eq 3.12's ẍ* in task coordinates).
            let y = cfg.frame.coordinates(&s.position, &s.rotation);
            let y_dot = cfg.frame.to_task(&(s.jacobian * s.q_dot));
            let y0 = cfg.frame.coordinates(&r.position, &r.rotation);
            let v0 = cfg.frame.to_task(&Vector6::new(
                r.velocity[0],
                r.velocity[1],
                r.velocity[2],
                0.0,
                0.0,
                0.0,
            ));
            let a0 = cfg.frame.to_task(&Vector6::new(
                r.acceleration[0],
                r.acceleration[1],
                r.acceleration[2],
                0.0,
                0.0,
                0.0,
            ));
            let wt = cfg.frame.to_task(&w);
            for (k, t) in cfg.axes.iter().enumerate() {
                if let Some(t) = t {
                    let want = a0[k]
                        + (wt[k] - t.damping * (y_dot[k] - v0[k]) - t.stiffness * (y[k] - y0[k]))
                            / t.inertia;
                    assert!(
                        (acc[k] - want).abs() < 1e-8 * want.abs().max(1.0),
                        "axis {k}: {} vs {want}",
                        acc[k]
                    );
                }
            }
            task_acc.push(qdd);
        }
        // The posture gains changed the joint acceleration (the null space is not empty).
        assert!((task_acc[0] - task_acc[1]).norm() > 1e-3);
    }
}

/// The transfer is torque-continuous on the redundant arm, with damped inverse kinematics and a
/// free axis: the servo, fed the set-point of the first admittance sample, gives the impedance
/// torque of that instant.
#[test]
fn the_transfer_is_torque_continuous_on_a_redundant_arm() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for ik_damping in [0.0, 0.05] {
        let laws = NdofLaws::new(config7(ik_damping)).unwrap();
        let cfg = *laws.config();
        for _ in 0..100 {
            let s = robot7(&mut rng);
            let input = Input {
                t: 0.3,
                kin: s,
                force: Vector6::from_fn(|_, _| rng.random_range(-20.0..20.0)),
                reference: reference7(&mut rng, &cfg.frame),
            };
            let tau = laws.impedance(&input);
            let rate = SVector::<f64, 7>::from_fn(|_, _| rng.random_range(-100.0..100.0));
            let state = laws.transfer(&input, tau, rate);
            let sp = laws.setpoint(&state, &input).unwrap();
            let servo = cfg
                .servo
                .torque(&sp, &s.q, &s.q_dot, &(s.coriolis + s.gravity), 0.0);
            assert!(
                (servo - tau).norm() <= 1e-7 * tau.norm().max(1.0),
                "λ = {ik_damping}: servo {servo} vs impedance {tau}"
            );
        }
    }
}

/// At a singular configuration the damped inverse kinematics stays finite and bounded (a rank-5
/// Jacobian, λ = 0.05), while the undamped one refuses with a singular-configuration error; the
/// rate limit holds.
#[test]
fn damped_inverse_kinematics_is_bounded_at_a_singularity() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut s = robot7(&mut rng);
    // Rows 0 and 1 of the task Jacobian collinear: the normal and the tangent move together.
    let cfg = config7(0.05);
    let jt = cfg.frame.jacobian_to_task(&s.jacobian);
    let mut jt = jt;
    let row0 = jt.row(0).into_owned();
    jt.set_row(1, &row0);
    // Back to the base frame: J = diag(W, W) J_t.
    let w = *cfg.frame.axes();
    let mut j = SMatrix::<f64, 6, 7>::zeros();
    j.fixed_view_mut::<3, 7>(0, 0)
        .copy_from(&(w * jt.fixed_view::<3, 7>(0, 0)));
    j.fixed_view_mut::<3, 7>(3, 0)
        .copy_from(&(w * jt.fixed_view::<3, 7>(3, 0)));
    s.jacobian = j;
    let mut state = impadm::ndof::NdofAdmittance {
        y: cfg.frame.coordinates(&s.position, &s.rotation),
        y_dot: Vector6::zeros(),
        q_null: s.q,
        q_null_dot: SVector::zeros(),
    };
    state.y[1] += 0.01; // a tangential target the singular arm cannot reach
    state.y_dot[1] = 0.1;
    let mut limited = cfg;
    limited.joint_rate_limit = 0.5;
    let damped = NdofLaws::new(limited)
        .unwrap()
        .inverse_kinematics(&state, &s)
        .unwrap();
    let step = (damped.q - s.q).amax();
    assert!(step.is_finite() && step < 0.5, "joint step {step} rad");
    assert!(damped.q_dot.amax() <= 0.5 + 1e-15);
    let undamped = NdofLaws::new(config7(0.0))
        .unwrap()
        .inverse_kinematics(&state, &s);
    match undamped {
        Err(e) => assert_eq!(e.reason, impadm::error::FaultReason::Singular),
        Ok(sp) => panic!("undamped IK at a singularity returned {sp:?}"),
    }
}

#[test]
fn bad_parameters_are_refused_by_name() {
    type Edit = Box<dyn Fn(&mut NdofConfig<7>)>;
    let cases: Vec<(&str, Edit)> = vec![
        ("axes[0]", Box::new(|c| c.axes[0] = None)),
        (
            "axes[1].inertia",
            Box::new(|c| {
                c.axes[1] = Some(TargetImpedance {
                    inertia: -1.0,
                    damping: 1.0,
                    stiffness: 1.0,
                })
            }),
        ),
        ("servo.kp[3]", Box::new(|c| c.servo.kp[3] = 0.0)),
        (
            "posture.stiffness",
            Box::new(|c| c.posture.stiffness = f64::NAN),
        ),
        ("ik_damping", Box::new(|c| c.ik_damping = -0.1)),
        ("joint_rate_limit", Box::new(|c| c.joint_rate_limit = 0.0)),
        (
            "feature_axes[1]",
            Box::new(|c| c.feature_axes[1] = Vector3::new(0.0, 0.0, 2.0)),
        ),
        (
            "frame.axes",
            Box::new(|c| {
                c.frame = TaskFrame::new(
                    Matrix3::identity() * 2.0,
                    Vector3::zeros(),
                    Matrix3::identity(),
                )
            }),
        ),
        ("sample_period", Box::new(|c| c.sample_period = 0.0)),
    ];
    for (field, edit) in cases {
        let mut cfg = config7(0.01);
        edit(&mut cfg);
        let e = NdofLaws::new(cfg).unwrap_err();
        assert_eq!(e.field, field, "{e}");
    }
}

/// A hybrid with a fixed duty on the 7-joint laws: updates switch, transfer and run the inverse
/// kinematics without allocating.
#[test]
fn updates_do_not_allocate() {
    let laws = NdofLaws::new(config7(0.01)).unwrap();
    let mut c = Hybrid::new(laws, FixedDuty(0.6), 20);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let inputs: Vec<_> = (0..400)
        .map(|k| Input {
            t: f64::from(k) * 1e-3,
            kin: robot7(&mut rng),
            force: Vector6::from_fn(|_, _| rng.random_range(-5.0..5.0)),
            reference: TaskReference::along_normal(&laws.config().frame, 0.005, 0.0, 0.0),
        })
        .collect();
    let mut phases = [0usize; 2];
    let info = allocation_counter::measure(|| {
        for i in &inputs {
            match Controller::<NdofIo<7>>::update(&mut c, i).unwrap() {
                Command::Effort(e) => phases[0] += usize::from(e.iter().all(|v| v.is_finite())),
                Command::Setpoint(s) => phases[1] += usize::from(s.q.iter().all(|v| v.is_finite())),
                Command::Blend { .. } => unreachable!(),
            }
        }
    });
    assert_eq!(info.count_total, 0, "{info:?}");
    assert_eq!(
        phases,
        [160, 240],
        "impedance and admittance samples at n = 0.6"
    );
}

/// The safety layer runs around the task-space controller: transparent with every guard off, a
/// NaN wrench is a fault with the fallback's impedance torque, and the effort limit holds.
#[test]
fn the_safety_layer_guards_the_task_space_controller() {
    use impadm::safety::{SafetyParams, guarded};
    let laws = NdofLaws::new(config7(0.01)).unwrap();
    let spec: ControllerSpec = ControllerKind::Hybrid { duty: 0.6 }.into();
    let timing = impadm::timing::Timing::NOMINAL;
    let plain = AnyController::new(laws, &spec, &timing, impadm::arm::POLICY_INPUTS).unwrap();
    let off = guarded(
        laws,
        &spec,
        &timing,
        impadm::arm::POLICY_INPUTS,
        &SafetyParams::default(),
    )
    .unwrap();
    let on_params = SafetyParams {
        effort_limit: Some(15.0),
        ..SafetyParams::default()
    };
    let on = guarded(laws, &spec, &timing, impadm::arm::POLICY_INPUTS, &on_params).unwrap();
    let (mut plain, mut off, mut on) = (plain, off, on);
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut faulted = false;
    for k in 0..100 {
        let mut input = Input {
            t: f64::from(k) * 1e-3,
            kin: robot7(&mut rng),
            force: Vector6::from_fn(|_, _| rng.random_range(-5.0..5.0)),
            reference: TaskReference::along_normal(&laws.config().frame, 0.005, 0.0, 0.0),
        };
        let a = Controller::<NdofIo<7>>::update(&mut plain, &input).unwrap();
        let b = Controller::<NdofIo<7>>::update(&mut off, &input).unwrap();
        assert_eq!(a, b, "guards off: the commands pass through");
        if k == 50 {
            input.force[0] = f64::NAN;
        }
        match Controller::<NdofIo<7>>::update(&mut on, &input).unwrap() {
            Command::Effort(e) => assert!(e.amax() <= 15.0 && e.iter().all(|v| v.is_finite())),
            Command::Setpoint(s) => assert!(s.q.iter().all(|v| v.is_finite())),
            Command::Blend { .. } => unreachable!(),
        }
        faulted |= on.last_fault().is_some();
    }
    assert!(faulted, "the NaN wrench latched a fault");
}
