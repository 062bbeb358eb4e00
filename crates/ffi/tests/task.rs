//! The task-space controller through the C ABI (`impadm_task_*`): its commands are the core's
//! `AnyController<NdofLaws<7>>` (and, with guards, `Guarded`) bit for bit on random 7-joint
//! states for every controller and policy; on impadm's planar arm its impedance torque is the
//! arm handle's; the servo is `JointServo::torque`; bad parameters, NULL pointers and
//! non-finite inputs are refused by name.
#![allow(unsafe_code)] // calls the C ABI
#![allow(clippy::float_cmp)] // exact equality is the claim: the same code on the same inputs

mod common;

use common::task::{blank_command, params_of, state_of, task, try_task};
use common::{controllers, last_error, scenario};
use impadm::control::{AnyController, Controller};
use impadm::ndof::{
    JointServo, NdofConfig, NdofIo, NdofLaws, PlanarArmModel, Posture, RobotState, TaskFrame,
    TaskReference, planar_config,
};
use impadm::plant::{Command, Input};
use impadm::safety::guarded;
use impadm::target::TargetImpedance;
use impadm_ffi::*;
use impadm_scenario::Setup;
use nalgebra::{Rotation3, SMatrix, SVector, Vector3, Vector6};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use std::ptr::{null, null_mut};

/// A random 7-joint robot state (as crates/core/tests/ndof.rs): `M` symmetric positive
/// definite, a full-rank Jacobian, the tool near the contact pose.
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

/// A 7-joint task: an inclined surface, its normal and one tangent, the second tangent free,
/// the orientation held by rotational impedance; per-joint servo gains; a rate limit.
fn config7() -> NdofConfig<7> {
    let rot = TargetImpedance::with_damping_ratio(0.05, 20.0, 0.9);
    NdofConfig {
        frame: TaskFrame::new(
            Rotation3::from_euler_angles(0.0, 0.4, 0.0).into_inner(),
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
            kp: SVector::from_fn(|j, _| 1e4 * (1.0 + j as f64)),
            kv: SVector::from_fn(|j, _| 100.0 + 10.0 * j as f64),
        },
        posture: Posture {
            rest: SVector::from_fn(|j, _| 0.1 * j as f64 - 0.3),
            stiffness: 25.0,
            damping: 10.0,
        },
        ik_damping: 0.01,
        joint_rate_limit: 2.0,
        inertia_damping: 0.001,
        feature_axes: [Vector3::x(), Vector3::z()],
        sample_period: 1e-3,
    }
}

/// `c`'s command equals the core's `u` bit for bit (entries past 7: none; fields not of the
/// kind 0).
fn same(c: &impadm_task_command, u: &Command<SVector<f64, 7>, impadm::ndof::JointSetpoint<7>>) {
    let v = |x: &SVector<f64, 7>| <[f64; 7]>::try_from(x.as_slice()).unwrap();
    let z = [0.0; 7];
    let want = match u {
        Command::Effort(e) => (impadm_command_kind::IMPADM_COMMAND_EFFORT, 0.0, v(e), z, z),
        Command::Setpoint(s) => (
            impadm_command_kind::IMPADM_COMMAND_SETPOINT,
            1.0,
            z,
            v(&s.q),
            v(&s.q_dot),
        ),
        Command::Blend {
            effort,
            setpoint,
            weight,
        } => (
            impadm_command_kind::IMPADM_COMMAND_BLEND,
            *weight,
            v(effort),
            v(&setpoint.q),
            v(&setpoint.q_dot),
        ),
    };
    assert_eq!((c.kind, c.weight, c.effort, c.q, c.q_dot), want);
}

fn reference_at(
    cfg: &NdofConfig<7>,
    command: &impadm::profile::CommandProfile,
    t: f64,
) -> TaskReference {
    let c = command.eval(t);
    TaskReference::along_normal(&cfg.frame, c.pos, c.vel, c.acc)
}

/// For every controller and policy an arm scenario can name, with and without every guard, the
/// C handle's commands (and duty and phase) equal the core's on 1500 random 7-joint states, bit
/// for bit. The guarded runs get a NaN wrench at sample 400 and a NaN Jacobian entry at 900
/// (faults, recovered by `recover_after`), and a wrench 20 ms old at 1200 (stale).
#[test]
fn the_c_task_controller_is_the_core_controller_bit_for_bit_on_random_7_joint_states() {
    let cfg = config7();
    let params = params_of(&cfg);
    for guards in [false, true] {
        for (label, controller) in controllers("arm") {
            let mut text = scenario("arm", &controller, 2.0);
            if guards {
                text.push_str(common::ALL_GUARDS);
            }
            let run = impadm_scenario::load_str(&text, &[])
                .unwrap()
                .runs
                .remove(0);
            let Setup::Arm(s) = &run.setup else { panic!() };
            let laws = NdofLaws::new(cfg).unwrap();
            let inputs = impadm::arm::POLICY_INPUTS;
            let mut plain: AnyController<NdofLaws<7>, NdofIo<7>> =
                AnyController::new(laws, &run.controller, &s.sim.timing, inputs).unwrap();
            let mut safe =
                guarded(laws, &run.controller, &s.sim.timing, inputs, &s.safety).unwrap();
            let h = task(&text, &params);
            let mut rng = ChaCha8Rng::seed_from_u64(19);
            let mut faults = 0;
            for k in 0..1500 {
                let t = k as f64 * 1e-3;
                let mut state = robot7(&mut rng);
                let mut wrench = Vector6::from_fn(|_, _| rng.random_range(-10.0..10.0));
                let mut force_time = t;
                if guards {
                    match k {
                        400 => wrench[2] = f64::NAN,
                        900 => state.jacobian[(4, 6)] = f64::NAN,
                        1200 => force_time = t - 0.02,
                        _ => {}
                    }
                }
                let cs = state_of(&state);
                let w: [f64; 6] = wrench.into();
                let mut c = blank_command();
                // SAFETY: a live handle, valid pointers.
                let st = unsafe {
                    impadm_task_update_stamped(h, t, &cs, w.as_ptr(), force_time, null(), &mut c)
                };
                assert_eq!(st, IMPADM_OK, "{label} {k}: {}", last_error());
                let input = Input {
                    t,
                    kin: state,
                    force: wrench,
                    reference: reference_at(&cfg, &s.command, t),
                };
                let u = if guards {
                    safe.update_stamped(&input, force_time).unwrap()
                } else {
                    plain.update(&input).unwrap()
                };
                same(&c, &u);
                let (mut duty, mut phase) = (f64::NAN, impadm_phase::IMPADM_PHASE_IMPEDANCE);
                let mut fault = impadm_ffi::impadm_safety_fault {
                    active: 0,
                    kind: impadm_fault_kind::IMPADM_FAULT_NONE,
                    time: 0.0,
                    age: 0.0,
                };
                // SAFETY: a live handle, valid pointers.
                unsafe {
                    assert_eq!(impadm_task_controller_duty(h, &mut duty), IMPADM_OK);
                    assert_eq!(impadm_task_controller_phase(h, &mut phase), IMPADM_OK);
                    assert_eq!(impadm_task_controller_fault(h, &mut fault), IMPADM_OK);
                }
                let (d, p) = if guards {
                    (safe.duty(), safe.phase())
                } else {
                    (plain.duty(), plain.phase())
                };
                assert_eq!(duty, d, "{label} {k}");
                let p = match p {
                    impadm::control::Phase::Impedance => impadm_phase::IMPADM_PHASE_IMPEDANCE,
                    impadm::control::Phase::Admittance => impadm_phase::IMPADM_PHASE_ADMITTANCE,
                };
                assert_eq!(phase, p, "{label} {k}");
                assert_eq!(
                    fault.active == 1,
                    guards && safe.fault().is_some(),
                    "{label} {k}"
                );
                faults += usize::from(fault.active == 1 && [400, 900, 1200].contains(&k));
            }
            if guards {
                assert_eq!(faults, 3, "{label}");
                let mut a = impadm_guard_activity::default();
                // SAFETY: a live handle, a valid pointer.
                unsafe { impadm_task_controller_guard_activity(h, &mut a) };
                assert_eq!((a.faults, a.recoveries), (3, 3), "{label}: {a:?}");
            }
            // A reset handle repeats the first command.
            let mut rng = ChaCha8Rng::seed_from_u64(19);
            let state = state_of(&robot7(&mut rng));
            let w = [0.0; 6];
            let (mut a, mut b) = (blank_command(), blank_command());
            // SAFETY: a live handle, valid pointers; freed once at the end.
            unsafe {
                assert_eq!(impadm_task_controller_reset(h), IMPADM_OK);
                impadm_task_update(h, 0.0, &state, w.as_ptr(), null(), &mut a);
                impadm_task_controller_reset(h);
                impadm_task_update(h, 0.0, &state, w.as_ptr(), null(), &mut b);
                impadm_task_controller_free(h);
            }
            assert_eq!(a, b, "{label}");
            eprintln!(
                "{label}{}: 1500 samples bit for bit",
                if guards { " + guards" } else { "" }
            );
        }
    }
}

/// On impadm's planar arm (its own model handed over as the robot's, `PlanarArmModel`), the
/// task handle with `planar_config`'s parameters gives the arm handle's impedance torque, over a
/// closed-loop run of the arm against the wall (contact, a stiffness and a command that step).
#[test]
fn on_the_planar_arm_the_task_handle_is_the_arm_handle() {
    let text = scenario("arm", "kind = \"impedance\"", 2.0);
    let run = impadm_scenario::load_str(&text, &[])
        .unwrap()
        .runs
        .remove(0);
    let Setup::Arm(s) = &run.setup else { panic!() };
    let params = params_of(&planar_config(s, 0.0));
    let task_h = task(&text, &params);
    let model = PlanarArmModel::new(&s.model);
    let arm_h = common::handle(&text);
    let mut worst = 0.0f64;
    let mut checked = 0;
    let current = std::cell::Cell::new([0.0; 2]);
    common::arm_loop_with(
        arm_h,
        s,
        &s.plant(),
        2000,
        |f| f(),
        |k, g| {
            let t = k as f64 * 1e-3;
            let q = nalgebra::Vector2::new(g[0], g[1]);
            let qd = nalgebra::Vector2::new(g[2], g[3]);
            let state = state_of(&model.state(&q, &qd));
            let w = [g[4], g[5], 0.0, 0.0, 0.0, 0.0];
            let mut c = blank_command();
            // SAFETY: a live handle, valid pointers.
            let st = unsafe { impadm_task_update(task_h, t, &state, w.as_ptr(), null(), &mut c) };
            assert_eq!(st, IMPADM_OK, "{k}: {}", last_error());
            assert_eq!(c.kind, impadm_command_kind::IMPADM_COMMAND_EFFORT);
            assert_eq!(&c.effort[2..], &[0.0; 5]);
            current.set([c.effort[0], c.effort[1]]);
        },
        |a| {
            let tau = current.get();
            #[allow(clippy::needless_range_loop)] // two arrays, one index
            for j in 0..2 {
                let err = (a.effort[j] - tau[j]).abs() / a.effort[j].abs().max(1.0);
                worst = worst.max(err);
                assert!(
                    err <= 1e-9,
                    "joint {j}: arm {} vs task {}",
                    a.effort[j],
                    tau[j]
                );
            }
            checked += 1;
        },
    );
    assert_eq!(checked, 2000);
    eprintln!("planar arm, impedance: 2000 samples, worst relative torque difference {worst:e}");
    // SAFETY: live handles, freed once.
    unsafe {
        impadm_task_controller_free(task_h);
        impadm_controller_free(arm_h);
    }
}

/// The servo is the core's `JointServo::torque` (and the blend's mix), for 3 joints.
#[test]
fn the_servo_is_the_joint_servo_and_refuses_bad_commands() {
    let mut p = std::mem::MaybeUninit::<impadm_task_params>::uninit();
    // SAFETY: a valid out pointer, filled by the call.
    let mut p = unsafe {
        assert_eq!(impadm_task_params_default(3, p.as_mut_ptr()), IMPADM_OK);
        p.assume_init()
    };
    p.kp[..3].copy_from_slice(&[1e4, 2e4, 3e4]);
    p.kv[..3].copy_from_slice(&[50.0, 60.0, 70.0]);
    let h = task(&scenario("arm", "kind = \"hybrid\"\nduty = 0.6", 1.0), &p);
    let servo = JointServo::<3> {
        kp: SVector::from([1e4, 2e4, 3e4]),
        kv: SVector::from([50.0, 60.0, 70.0]),
    };
    let (q, dq, bias) = ([0.1, -0.2, 0.3], [0.5, 0.0, -0.5], [1.0, 2.0, 3.0]);
    let mut cmd = blank_command();
    cmd.kind = impadm_command_kind::IMPADM_COMMAND_BLEND;
    cmd.weight = 0.25;
    cmd.effort[..3].copy_from_slice(&[10.0, -20.0, 30.0]);
    cmd.q[..3].copy_from_slice(&[0.11, -0.19, 0.31]);
    cmd.q_dot[..3].copy_from_slice(&[0.2, 0.1, 0.0]);
    let sp = impadm::ndof::JointSetpoint {
        q: SVector::from([0.11, -0.19, 0.31]),
        q_dot: SVector::from([0.2, 0.1, 0.0]),
    };
    let servo_tau = servo.torque(&sp, &q.into(), &dq.into(), &bias.into(), 4e-4);
    let want = SVector::from([10.0, -20.0, 30.0]) * 0.75 + servo_tau * 0.25;
    let mut out = [f64::NAN; 3];
    let call = |cmd: &impadm_task_command, out: &mut [f64; 3]| {
        // SAFETY: a live handle, arrays of three.
        unsafe {
            impadm_task_servo_torque(
                h,
                cmd,
                4e-4,
                q.as_ptr(),
                dq.as_ptr(),
                bias.as_ptr(),
                out.as_mut_ptr(),
            )
        }
    };
    assert_eq!(call(&cmd, &mut out), IMPADM_OK);
    assert_eq!(out, <[f64; 3]>::from(want));
    cmd.kind = impadm_command_kind::IMPADM_COMMAND_SETPOINT;
    assert_eq!(call(&cmd, &mut out), IMPADM_OK);
    assert_eq!(out, <[f64; 3]>::from(servo_tau));
    // An effort is held: NaN set-point fields are not read.
    cmd.kind = impadm_command_kind::IMPADM_COMMAND_EFFORT;
    cmd.q[0] = f64::NAN;
    assert_eq!(call(&cmd, &mut out), IMPADM_OK);
    assert_eq!(out, [10.0, -20.0, 30.0]);
    cmd.kind = impadm_command_kind::IMPADM_COMMAND_SETPOINT;
    assert_eq!(call(&cmd, &mut out), IMPADM_ERROR_NON_FINITE_INPUT);
    assert!(
        last_error().starts_with("cmd.q[0] = NaN is not finite"),
        "{}",
        last_error()
    );
    // A kind that is not one: refused, not undefined behaviour.
    let mut raw = blank_command();
    // SAFETY: `kind` is a C int at the start of the struct; 7 is written as C could.
    unsafe { std::ptr::addr_of_mut!(raw.kind).cast::<i32>().write(7) };
    assert_eq!(call(&raw, &mut out), IMPADM_ERROR_INVALID_PARAMETER);
    assert!(last_error().contains("cmd.kind = 7"), "{}", last_error());
    // SAFETY: NULL pointers are refused; the handle is freed once.
    unsafe {
        let st = impadm_task_servo_torque(
            h,
            &cmd,
            0.0,
            null(),
            dq.as_ptr(),
            bias.as_ptr(),
            out.as_mut_ptr(),
        );
        assert_eq!(st, IMPADM_ERROR_NULL_POINTER);
        assert_eq!(last_error(), "q is NULL");
        let st = impadm_task_servo_torque(
            h,
            &cmd,
            0.0,
            q.as_ptr(),
            dq.as_ptr(),
            bias.as_ptr(),
            null_mut(),
        );
        assert_eq!(st, IMPADM_ERROR_NULL_POINTER);
        let st = impadm_task_servo_torque(
            null(),
            &cmd,
            0.0,
            q.as_ptr(),
            dq.as_ptr(),
            bias.as_ptr(),
            out.as_mut_ptr(),
        );
        assert_eq!(st, IMPADM_ERROR_NULL_POINTER);
        impadm_task_controller_free(h);
    }
}

/// Bad parameters are refused naming the C field and the value; `*out` is left alone.
#[test]
fn bad_parameters_are_refused_by_name() {
    let text = scenario("arm", "kind = \"hybrid\"\nduty = 0.6", 1.0);
    let good = params_of(&config7());
    type Change = Box<dyn Fn(&mut impadm_task_params)>;
    let cases: Vec<(Change, &str)> = vec![
        (
            Box::new(|p| p.joints = 9),
            "impadm_task_params.joints = 9: must be 1 to 7",
        ),
        (
            Box::new(|p| p.joints = 0),
            "impadm_task_params.joints = 0: must be 1 to 7",
        ),
        (
            Box::new(|p| p.joints = -1),
            "impadm_task_params.joints = -1: must be 1 to 7",
        ),
        (
            Box::new(|p| p.frame[0] = 1.1),
            "impadm_task_params.frame = ",
        ),
        (
            Box::new(|p| p.frame = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0]),
            "impadm_task_params.frame = -1: must be a rotation, not a reflection",
        ),
        (
            Box::new(|p| p.contact_rotation[4] = 0.5),
            "impadm_task_params.contact_rotation = ",
        ),
        (
            Box::new(|p| p.contact[1] = f64::NAN),
            "impadm_task_params.contact = nan: must be finite",
        ),
        (
            Box::new(|p| p.kp[3] = 0.0),
            "impadm_task_params.kp[3] = 0: must be a finite number > 0",
        ),
        (
            Box::new(|p| p.kv[6] = -1.0),
            "impadm_task_params.kv[6] = -1: must be a finite number > 0",
        ),
        (
            Box::new(|p| p.axis_free[0] = 1),
            "impadm_task_params.axis_free[0] = nan: the interaction axis",
        ),
        (
            Box::new(|p| p.axis_inertia[3] = f64::NAN),
            "impadm_task_params.axis_inertia[3] = nan: must be a finite number > 0",
        ),
        (
            Box::new(|p| p.axis_stiffness[1] = -5.0),
            "impadm_task_params.axis_stiffness[1] = -5: must be a finite number > 0",
        ),
        (
            Box::new(|p| p.posture_rest[2] = f64::INFINITY),
            "impadm_task_params.posture_rest = inf: joint 2: must be finite",
        ),
        (
            Box::new(|p| p.posture_stiffness = 0.0),
            "impadm_task_params.posture_stiffness = 0: must be a finite number > 0",
        ),
        (
            Box::new(|p| p.ik_damping = -0.1),
            "impadm_task_params.ik_damping = -0.1: must be a finite number >= 0",
        ),
        (
            Box::new(|p| p.joint_rate_limit = 0.0),
            "impadm_task_params.joint_rate_limit = 0: must be > 0 (inf for none)",
        ),
        (
            Box::new(|p| p.inertia_damping = f64::NAN),
            "impadm_task_params.inertia_damping = nan",
        ),
        (
            Box::new(|p| p.feature_axes[4] = 2.0),
            "impadm_task_params.feature_axes[3..6] = ",
        ),
    ];
    for (change, want) in cases {
        let mut p = good;
        change(&mut p);
        let (s, m) = try_task(&text, None, &p).map(|_| ()).unwrap_err();
        assert_eq!(s, IMPADM_ERROR_INVALID_PARAMETER, "{m}");
        assert!(m.starts_with(want), "{m:?} should start with {want:?}");
    }
    // An axis past the joints' reach is fine as long as the values are: a free axis's values
    // are not read.
    let mut p = good;
    p.axis_free[2] = 1;
    p.axis_inertia[2] = f64::NAN;
    let h = try_task(&text, None, &p).unwrap();
    // SAFETY: a live handle, freed once.
    unsafe { impadm_task_controller_free(h) };
    // Entries past `joints` are not read.
    let mut p = good;
    p.joints = 2;
    p.kp[2..].fill(f64::NAN);
    p.axis_free = [0, 0, 1, 1, 1, 1];
    let h = try_task(&text, None, &p).unwrap();
    let mut j = 0;
    // SAFETY: a live handle, freed once.
    unsafe {
        assert_eq!(impadm_task_controller_joints(h, &mut j), IMPADM_OK);
        impadm_task_controller_free(h);
    }
    assert_eq!(j, 2);
    // The scenario: a mass run, no such run, a bad text, a bad controller.
    let mass = scenario("mass", "kind = \"impedance\"", 1.0);
    let (s, m) = try_task(&mass, None, &good).map(|_| ()).unwrap_err();
    assert_eq!(s, IMPADM_ERROR_WRONG_PLANT, "{m}");
    assert!(m.contains("mass scenario"), "{m}");
    let (s, m) = try_task(&text, Some("nope"), &good)
        .map(|_| ())
        .unwrap_err();
    assert_eq!(s, IMPADM_ERROR_NO_SUCH_RUN, "{m}");
    let (s, _) = try_task("plant = ", None, &good).map(|_| ()).unwrap_err();
    assert_eq!(s, IMPADM_ERROR_SCENARIO);
    let bad = scenario("arm", "kind = \"hybrid\"\nduty = 1.5", 1.0);
    let (s, _) = try_task(&bad, None, &good).map(|_| ()).unwrap_err();
    assert!(
        s == IMPADM_ERROR_SCENARIO || s == IMPADM_ERROR_INVALID_PARAMETER,
        "{s:?}"
    );
}

/// The defaults: documented values, and they make a working controller for every joint count.
#[test]
fn the_defaults_build_a_controller_for_1_to_7_joints() {
    let text = scenario("arm", "kind = \"hybrid\"\nduty = 0.6", 1.0);
    for n in 1..=7i32 {
        let mut p = std::mem::MaybeUninit::<impadm_task_params>::uninit();
        // SAFETY: a valid out pointer, filled by the call.
        let p = unsafe {
            assert_eq!(impadm_task_params_default(n, p.as_mut_ptr()), IMPADM_OK);
            p.assume_init()
        };
        let controlled = (n as usize).min(6);
        for k in 0..6 {
            assert_eq!(p.axis_free[k], i32::from(k >= controlled), "{n} {k}");
        }
        assert_eq!((p.axis_inertia[0], p.axis_stiffness[0]), (1.0, 100.0));
        assert_eq!((p.axis_inertia[5], p.axis_stiffness[5]), (0.05, 50.0));
        assert_eq!((p.kp[0], p.kv[0]), (1e6, 500.0));
        assert_eq!(p.kp[n as usize..].iter().sum::<f64>(), 0.0);
        assert_eq!(
            (p.posture_stiffness, p.posture_damping, p.ik_damping),
            (25.0, 10.0, 0.01)
        );
        assert!(p.joint_rate_limit.is_infinite());
        let h = try_task(&text, None, &p).unwrap_or_else(|(s, m)| panic!("{n}: {s:?} {m}"));
        let (mut j, mut period) = (0, 0.0);
        // SAFETY: a live handle, valid pointers; freed once.
        unsafe {
            impadm_task_controller_joints(h, &mut j);
            impadm_task_controller_sample_period(h, &mut period);
            impadm_task_controller_free(h);
        }
        assert_eq!((j, period), (n, 1e-3));
    }
    let mut p = std::mem::MaybeUninit::<impadm_task_params>::uninit();
    // SAFETY: a valid out pointer; NULL is refused.
    unsafe {
        assert_eq!(
            impadm_task_params_default(8, p.as_mut_ptr()),
            IMPADM_ERROR_INVALID_PARAMETER
        );
        assert!(last_error().starts_with("impadm_task_params.joints = 8"));
        assert_eq!(
            impadm_task_params_default(7, null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
    }
}

/// NULL pointers and non-finite inputs: a code, a message naming the argument, and (unguarded)
/// the controller unchanged: the next good update gives what a fresh handle gives.
#[test]
fn null_pointers_and_non_finite_inputs_are_refused_and_leave_the_controller_alone() {
    let text = scenario("arm", "kind = \"hybrid\"\nduty = 0.6", 1.0);
    let params = params_of(&config7());
    let h = task(&text, &params);
    let fresh = task(&text, &params);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let state = state_of(&robot7(&mut rng));
    let w = [1.0, 0.0, -2.0, 0.0, 0.1, 0.0];
    let r = [0.01, 0.0, 0.0];
    let mut c = blank_command();
    // SAFETY (all): `h` and `fresh` are live handles; the pointers are valid or NULL on purpose.
    unsafe {
        let expect = |s: impadm_status, m: &str| {
            assert_eq!(s, IMPADM_ERROR_NULL_POINTER);
            assert_eq!(last_error(), m);
        };
        let st = impadm_task_update(null_mut(), 0.0, &state, w.as_ptr(), null(), &mut c);
        expect(st, "the task controller handle is NULL");
        let st = impadm_task_update(h, 0.0, null(), w.as_ptr(), null(), &mut c);
        expect(st, "state is NULL");
        let st = impadm_task_update(h, 0.0, &state, null(), null(), &mut c);
        expect(st, "wrench is NULL");
        let st = impadm_task_update(h, 0.0, &state, w.as_ptr(), null(), null_mut());
        expect(st, "out is NULL");
        let mut bad = state;
        bad.jacobian[9] = f64::NAN;
        let s = impadm_task_update(h, 0.0, &bad, w.as_ptr(), r.as_ptr(), &mut c);
        assert_eq!(s, IMPADM_ERROR_NON_FINITE_INPUT);
        assert_eq!(
            last_error(),
            "state.jacobian[9] = NaN is not finite; the controller was not updated"
        );
        // Past the joints' entries anything goes: state_of fills them with NaN already.
        let mut bad = state;
        bad.mass_matrix[48] = f64::INFINITY;
        bad.mass_matrix[20] = f64::NEG_INFINITY;
        assert_eq!(
            impadm_task_update(h, 0.0, &bad, w.as_ptr(), r.as_ptr(), &mut c),
            IMPADM_ERROR_NON_FINITE_INPUT
        );
        assert!(
            last_error().starts_with("state.mass_matrix[20] = -inf"),
            "{}",
            last_error()
        );
        let nan_w = [0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0];
        assert_eq!(
            impadm_task_update(h, 0.0, &state, nan_w.as_ptr(), r.as_ptr(), &mut c),
            IMPADM_ERROR_NON_FINITE_INPUT
        );
        assert!(
            last_error().starts_with("wrench[3] = NaN"),
            "{}",
            last_error()
        );
        let nan_r = [0.0, f64::INFINITY, 0.0];
        assert_eq!(
            impadm_task_update(h, 0.0, &state, w.as_ptr(), nan_r.as_ptr(), &mut c),
            IMPADM_ERROR_NON_FINITE_INPUT
        );
        assert!(
            last_error().starts_with("reference[1] = inf"),
            "{}",
            last_error()
        );
        assert_eq!(
            impadm_task_update(h, f64::NAN, &state, w.as_ptr(), r.as_ptr(), &mut c),
            IMPADM_ERROR_NON_FINITE_INPUT
        );
        assert!(last_error().starts_with("t = NaN"), "{}", last_error());
        let s =
            impadm_task_update_stamped(h, 0.0, &state, w.as_ptr(), f64::NAN, r.as_ptr(), &mut c);
        assert_eq!(s, IMPADM_ERROR_NON_FINITE_INPUT);
        assert!(
            last_error().starts_with("force_time = NaN"),
            "{}",
            last_error()
        );
        // Unchanged: 50 samples (2.5 switching periods) equal to the fresh handle's.
        for k in 0..50 {
            let t = k as f64 * 1e-3;
            let (mut a, mut b) = (blank_command(), blank_command());
            assert_eq!(
                impadm_task_update(h, t, &state, w.as_ptr(), r.as_ptr(), &mut a),
                IMPADM_OK
            );
            assert_eq!(
                impadm_task_update(fresh, t, &state, w.as_ptr(), r.as_ptr(), &mut b),
                IMPADM_OK
            );
            assert_eq!(a, b, "{k}");
        }
        // The queries refuse NULL too.
        let mut d = 0.0;
        assert_eq!(
            impadm_task_controller_duty(null(), &mut d),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(
            impadm_task_controller_duty(h, null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(
            impadm_task_controller_reset(null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(
            impadm_task_controller_clear_fault(null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(
            impadm_task_controller_fault(h, null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
        let mut out = null_mut();
        assert_eq!(
            impadm_task_controller_new_from_scenario(null(), null(), &params, &mut out),
            IMPADM_ERROR_NULL_POINTER
        );
        let t = std::ffi::CString::new(text.clone()).unwrap();
        assert_eq!(
            impadm_task_controller_new_from_scenario(t.as_ptr(), null(), null(), &mut out),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(last_error(), "params is NULL");
        assert_eq!(
            impadm_task_controller_new_from_scenario(t.as_ptr(), null(), &params, null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
        assert!(out.is_null());
        impadm_task_controller_free(null_mut());
        impadm_task_controller_free(h);
        impadm_task_controller_free(fresh);
    }
}

/// With ik_damping 0 at a singular Jacobian, the admittance set-point is a control error:
/// `IMPADM_ERROR_SINGULAR` unguarded, a control fault with a finite fallback guarded.
#[test]
fn a_singular_inverse_kinematics_is_an_error_or_a_fault() {
    let mut cfg = config7();
    cfg.ik_damping = 0.0;
    cfg.inertia_damping = 0.01;
    let params = params_of(&cfg);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut s = robot7(&mut rng);
    s.jacobian.fill(0.0);
    let state = state_of(&s);
    let w = [0.0; 6];
    for guards in [false, true] {
        let mut text = scenario("arm", "kind = \"admittance\"", 1.0);
        if guards {
            text.push_str(common::ALL_GUARDS);
        }
        let h = task(&text, &params);
        let mut c = blank_command();
        // SAFETY: a live handle, valid pointers; freed once.
        let st = unsafe { impadm_task_update(h, 0.0, &state, w.as_ptr(), null(), &mut c) };
        let mut f = impadm_ffi::impadm_safety_fault {
            active: 0,
            kind: impadm_fault_kind::IMPADM_FAULT_NONE,
            time: 0.0,
            age: 0.0,
        };
        unsafe {
            impadm_task_controller_fault(h, &mut f);
            impadm_task_controller_free(h);
        }
        if guards {
            assert_eq!(st, IMPADM_OK, "{}", last_error());
            assert_eq!(
                (f.active, f.kind),
                (1, impadm_fault_kind::IMPADM_FAULT_CONTROL)
            );
            assert!(c.effort.iter().all(|v| v.is_finite()), "{c:?}");
        } else {
            assert_eq!(st, IMPADM_ERROR_SINGULAR);
            assert!(last_error().contains("ik_damping > 0"), "{}", last_error());
        }
    }
}

/// A scenario file: the same controller as from its text.
#[test]
fn a_scenario_file_gives_the_same_controller() {
    let text = scenario("arm", "kind = \"hybrid\"\nduty = 0.6", 1.0);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("s.toml");
    std::fs::write(&file, &text).unwrap();
    let params = params_of(&config7());
    let a = task(&text, &params);
    let path = std::ffi::CString::new(file.display().to_string()).unwrap();
    let mut b = null_mut();
    // SAFETY: valid strings and pointers; both handles freed once.
    unsafe {
        assert_eq!(
            impadm_task_controller_new_from_scenario_file(path.as_ptr(), null(), &params, &mut b),
            IMPADM_OK
        );
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for k in 0..60 {
            let state = state_of(&robot7(&mut rng));
            let w = [0.0, 0.0, -3.0, 0.0, 0.0, 0.0];
            let (mut x, mut y) = (blank_command(), blank_command());
            let t = k as f64 * 1e-3;
            impadm_task_update(a, t, &state, w.as_ptr(), null(), &mut x);
            impadm_task_update(b, t, &state, w.as_ptr(), null(), &mut y);
            assert_eq!(x, y);
        }
        impadm_task_controller_free(a);
        impadm_task_controller_free(b);
    }
}
