//! The C ABI's behaviour, called from Rust as C would: commands equal the core controller's,
//! the queries, the servo law, and every error path (NULL pointers, the wrong plant, non-finite
//! inputs, bad scenarios and parameters) returns its code and message without touching the
//! controller.
#![allow(unsafe_code)] // calls the C ABI
#![allow(clippy::float_cmp)] // exact equality is the claim: the same code on the same inputs

mod common;

use common::{controllers, handle, last_error, scenario};
use impadm::control::{AnyController, Controller};
use impadm::plant::{Command, Input, Plant};
use impadm_ffi::*;
use impadm_scenario::Setup;
use nalgebra::{Vector2, Vector4};
use std::ptr::{null, null_mut};

fn mass_command() -> impadm_mass_command {
    impadm_mass_command {
        kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
        effort: f64::NAN,
        setpoint: f64::NAN,
        setpoint_rate: f64::NAN,
        weight: f64::NAN,
    }
}

fn arm_command() -> impadm_arm_command {
    impadm_arm_command {
        kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
        effort: [f64::NAN; 2],
        setpoint: [f64::NAN; 2],
        setpoint_rate: [f64::NAN; 2],
        weight: f64::NAN,
    }
}

/// The handle's commands equal the core's `AnyController` built from the same scenario, for
/// every controller of both plants, on a closed loop of the core's plant, bit for bit.
#[test]
fn every_controller_matches_the_core_controller_exactly() {
    for plant in ["mass", "arm"] {
        for (label, controller) in controllers(plant) {
            let text = scenario(plant, &controller, 2.0);
            let run = impadm_scenario::load_str(&text, &[])
                .unwrap()
                .runs
                .remove(0);
            let h = handle(&text);
            match &run.setup {
                Setup::Mass(s) => {
                    let mut core =
                        AnyController::new(s.laws(), &run.controller, &s.sim.timing, "x, ẋ, F̃")
                            .unwrap();
                    let p = s.plant();
                    let mut x = p.initial_state();
                    for k in 0..2000 {
                        let t = k as f64 * 1e-3;
                        let (kin, force) = (p.kinematics(&x), p.contact_force(t, &x));
                        let mut c = mass_command();
                        // SAFETY: a live handle, valid pointers.
                        let st = unsafe {
                            impadm_mass_update(h, t, kin.x, kin.v, force, null(), &mut c)
                        };
                        assert_eq!(st, IMPADM_OK, "{label} {k}");
                        let input = Input {
                            t,
                            kin,
                            force,
                            reference: p.reference(s.command.eval(t)),
                        };
                        let u = core.update(&input).unwrap();
                        match u {
                            Command::Effort(f) => {
                                assert_eq!(c.kind, impadm_command_kind::IMPADM_COMMAND_EFFORT);
                                assert_eq!((c.effort, c.setpoint), (f, 0.0), "{label} {k}");
                            }
                            Command::Setpoint(sp) => {
                                assert_eq!(c.kind, impadm_command_kind::IMPADM_COMMAND_SETPOINT);
                                assert_eq!((c.setpoint, c.setpoint_rate), (sp.x, sp.v));
                                assert_eq!((c.effort, c.weight), (0.0, 1.0));
                            }
                            Command::Blend {
                                effort,
                                setpoint,
                                weight,
                            } => {
                                assert_eq!(c.kind, impadm_command_kind::IMPADM_COMMAND_BLEND);
                                assert_eq!(
                                    (c.effort, c.setpoint, c.setpoint_rate, c.weight),
                                    (effort, setpoint.x, setpoint.v, weight),
                                    "{label} {k}"
                                );
                            }
                        }
                        let mut duty = 0.0;
                        // SAFETY: a live handle, a valid pointer.
                        unsafe { impadm_controller_duty(h, &mut duty) };
                        assert_eq!(duty, core.duty(), "{label} {k}");
                        for s in 0..10 {
                            let ts = t + f64::from(s) * 1e-4;
                            x = impadm::integrate::rk4(|a, b| p.deriv(a, b, &u, t), ts, &x, 1e-4);
                        }
                    }
                }
                Setup::Arm(s) => {
                    let mut core = AnyController::new(
                        s.laws(),
                        &run.controller,
                        &s.sim.timing,
                        "x, ẋ, F_x, y, ẏ, F_y",
                    )
                    .unwrap();
                    let p = s.plant();
                    let mut x = p.initial_state();
                    for k in 0..2000 {
                        let t = k as f64 * 1e-3;
                        let (kin, f) = (p.kinematics(&x), p.contact_force(t, &x));
                        let mut c = arm_command();
                        let (q, qd, ff) = (
                            [kin.q[0], kin.q[1]],
                            [kin.q_dot[0], kin.q_dot[1]],
                            [f[0], f[1]],
                        );
                        // SAFETY: a live handle, arrays of two, valid pointers.
                        let st = unsafe {
                            impadm_arm_update(
                                h,
                                t,
                                q.as_ptr(),
                                qd.as_ptr(),
                                ff.as_ptr(),
                                null(),
                                &mut c,
                            )
                        };
                        assert_eq!(st, IMPADM_OK, "{label} {k}: {}", last_error());
                        let input = Input {
                            t,
                            kin,
                            force: f,
                            reference: p.reference(s.command.eval(t)),
                        };
                        let u = core.update(&input).unwrap();
                        match u {
                            Command::Effort(tau) => {
                                assert_eq!(c.kind, impadm_command_kind::IMPADM_COMMAND_EFFORT);
                                assert_eq!(c.effort, [tau[0], tau[1]], "{label} {k}");
                            }
                            Command::Setpoint(sp) => {
                                assert_eq!(c.kind, impadm_command_kind::IMPADM_COMMAND_SETPOINT);
                                assert_eq!(c.setpoint, [sp.q[0], sp.q[1]], "{label} {k}");
                                assert_eq!(c.setpoint_rate, [sp.q_dot[0], sp.q_dot[1]]);
                            }
                            Command::Blend {
                                effort,
                                setpoint,
                                weight,
                            } => {
                                assert_eq!(c.kind, impadm_command_kind::IMPADM_COMMAND_BLEND);
                                assert_eq!(c.effort, [effort[0], effort[1]], "{label} {k}");
                                assert_eq!(c.setpoint, [setpoint.q[0], setpoint.q[1]]);
                                assert_eq!(c.weight, weight);
                            }
                        }
                        for s in 0..10 {
                            let ts = t + f64::from(s) * 1e-4;
                            x = impadm::integrate::rk4(|a, b| p.deriv(a, b, &u, t), ts, &x, 1e-4);
                        }
                    }
                }
            }
            // Reset: the next update repeats the first one's command.
            // SAFETY: a live handle; freed once at the end.
            unsafe {
                assert_eq!(impadm_controller_reset(h), IMPADM_OK);
                let mut ph = impadm_phase::IMPADM_PHASE_ADMITTANCE;
                assert_eq!(impadm_controller_phase(h, &mut ph), IMPADM_OK);
                impadm_controller_free(h);
            }
        }
    }
}

#[test]
fn a_reset_handle_repeats_its_first_command() {
    // The estimated map under the supervisor: the policy with the most state to reset.
    let (_, estimated) = controllers("mass").remove(7);
    let h = handle(&scenario("mass", &estimated, 1.0));
    let run = |h| {
        let mut out = Vec::new();
        for k in 0..100 {
            let mut c = mass_command();
            let x = 0.001 * f64::from(k);
            // SAFETY: a live handle, valid pointers.
            let s = unsafe {
                impadm_mass_update(h, f64::from(k) * 1e-3, x, 0.1, -1300.0 * x, null(), &mut c)
            };
            assert_eq!(s, IMPADM_OK);
            out.push((c.kind as i32, c.effort, c.setpoint, c.setpoint_rate));
        }
        out
    };
    let first = run(h);
    // SAFETY: a live handle.
    assert_eq!(unsafe { impadm_controller_reset(h) }, IMPADM_OK);
    assert_eq!(run(h), first);
    // SAFETY: freed once.
    unsafe { impadm_controller_free(h) };
}

#[test]
fn queries_report_the_scenario_and_the_servo_law_is_the_plants() {
    let text = "plant = \"arm\"\n[timing]\nsample_period = 0.002\n\
                [environment]\nstiffness = 1000\n[command]\nkind = \"ramp\"\namplitude = 0.2\nrise = 1.0\n\
                [controller]\nkind = \"hybrid\"\nduty = 0.5\nperiod = 0.04\n";
    let h = handle(text);
    let run = impadm_scenario::load_str(text, &[]).unwrap().runs.remove(0);
    let Setup::Arm(s) = &run.setup else { panic!() };
    let (mut plant, mut t_s, mut delta) = (impadm_plant::IMPADM_PLANT_MASS, 0.0, 0.0);
    let mut r = impadm_ref1::default();
    // SAFETY (all): a live handle, valid pointers.
    unsafe {
        assert_eq!(impadm_controller_plant(h, &mut plant), IMPADM_OK);
        assert_eq!(impadm_controller_sample_period(h, &mut t_s), IMPADM_OK);
        assert_eq!(impadm_controller_switching_period(h, &mut delta), IMPADM_OK);
        assert_eq!(impadm_controller_command(h, 0.5, &mut r), IMPADM_OK);
    }
    assert_eq!(plant, impadm_plant::IMPADM_PLANT_ARM);
    assert_eq!((t_s, delta), (0.002, 0.04));
    assert_eq!((r.pos, r.vel), (0.1, 0.2));
    // The arm's servo torque equals the plant's drive at the same state and set-point.
    let (q, qd, sq, sqd) = ([1.5, -2.0], [0.1, -0.2], [1.51, -2.01], [0.3, 0.1]);
    let mut tau = [0.0; 2];
    // SAFETY: a live handle, arrays of two.
    let st = unsafe {
        impadm_arm_servo_torque(
            h,
            0.0105,
            0.01,
            q.as_ptr(),
            qd.as_ptr(),
            sq.as_ptr(),
            sqd.as_ptr(),
            tau.as_mut_ptr(),
        )
    };
    assert_eq!(st, IMPADM_OK);
    let state = Vector4::new(q[0], q[1], qd[0], qd[1]);
    let sp = impadm::arm::ArmSetpoint {
        q: Vector2::from(sq),
        q_dot: Vector2::from(sqd),
    };
    let want = s
        .plant()
        .effort(0.0105, &state, &Command::Setpoint(sp), 0.01);
    assert_eq!(tau, [want[0], want[1]]);
    // SAFETY: freed once.
    unsafe { impadm_controller_free(h) };

    // The 1-DOF servo: k_p (x_d + ẋ_d (t − t_k) − x) − k_v ẋ with the nominal gains.
    let mut p = std::mem::MaybeUninit::<impadm_mass_params>::uninit();
    let mut m = null_mut();
    let mut f = 0.0;
    // SAFETY: valid pointers; the params are written before they are read.
    unsafe {
        assert_eq!(impadm_mass_params_nominal(p.as_mut_ptr()), IMPADM_OK);
        assert_eq!(impadm_mass_impedance_new(p.as_ptr(), &mut m), IMPADM_OK);
        assert_eq!(
            impadm_mass_servo_force(m, 0.0015, 0.001, 0.01, 0.2, 0.02, 0.5, &mut f),
            IMPADM_OK
        );
        impadm_controller_free(m);
    }
    let want = 1e6 * (0.02 + 0.5 * 0.0005 - 0.01) - 1400.0 * 0.2;
    assert!((f - want).abs() < 1e-9 * want.abs(), "{f} vs {want}");
}

#[test]
fn errors_are_codes_and_messages_and_leave_the_controller_alone() {
    let mass = handle(&scenario("mass", "kind = \"hybrid\"\nduty = 0.6", 1.0));
    let arm = handle(&scenario("arm", "kind = \"impedance\"", 1.0));
    let two = [0.0; 2];
    let mut c = mass_command();
    let mut a = arm_command();
    let mut d = 0.0;
    // SAFETY (all): NULL or live handles and valid pointers, as each case says.
    unsafe {
        // NULL pointers.
        assert_eq!(
            impadm_mass_update(null_mut(), 0.0, 0.0, 0.0, 0.0, null(), &mut c),
            IMPADM_ERROR_NULL_POINTER
        );
        assert!(
            last_error().contains("controller handle is NULL"),
            "{}",
            last_error()
        );
        assert_eq!(
            impadm_mass_update(mass, 0.0, 0.0, 0.0, 0.0, null(), null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(
            impadm_arm_update(arm, 0.0, null(), two.as_ptr(), two.as_ptr(), null(), &mut a),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(last_error(), "q is NULL");
        assert_eq!(
            impadm_controller_duty(mass, null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(
            impadm_controller_reset(null_mut()),
            IMPADM_ERROR_NULL_POINTER
        );
        impadm_controller_free(null_mut()); // a no-op
        let mut out = null_mut();
        assert_eq!(
            impadm_controller_new_from_scenario(null(), null(), &mut out),
            IMPADM_ERROR_NULL_POINTER
        );
        assert_eq!(
            impadm_mass_hybrid_new(null(), 0.5, &mut out),
            IMPADM_ERROR_NULL_POINTER
        );
        assert!(out.is_null());
        // The wrong plant.
        assert_eq!(
            impadm_mass_update(arm, 0.0, 0.0, 0.0, 0.0, null(), &mut c),
            IMPADM_ERROR_WRONG_PLANT
        );
        assert_eq!(
            last_error(),
            "impadm_mass_update was given a handle that controls the arm"
        );
        assert_eq!(
            impadm_arm_update(
                mass,
                0.0,
                two.as_ptr(),
                two.as_ptr(),
                two.as_ptr(),
                null(),
                &mut a
            ),
            IMPADM_ERROR_WRONG_PLANT
        );
        assert_eq!(
            impadm_mass_servo_force(arm, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, &mut d),
            IMPADM_ERROR_WRONG_PLANT
        );
        // Non-finite inputs: refused, and the controller did not advance (its first command
        // afterwards is the same as a fresh controller's).
        for (t, x, v, f) in [
            (f64::NAN, 0.0, 0.0, 0.0),
            (0.0, f64::INFINITY, 0.0, 0.0),
            (0.0, 0.0, f64::NAN, 0.0),
            (0.0, 0.0, 0.0, f64::NEG_INFINITY),
        ] {
            assert_eq!(
                impadm_mass_update(mass, t, x, v, f, null(), &mut c),
                IMPADM_ERROR_NON_FINITE_INPUT
            );
        }
        assert_eq!(
            last_error(),
            "force = -inf is not finite; the controller was not updated"
        );
        let bad_ref = impadm_ref1 {
            pos: 0.5,
            vel: f64::NAN,
            acc: 0.0,
        };
        assert_eq!(
            impadm_mass_update(mass, 0.0, 0.0, 0.0, 0.0, &bad_ref, &mut c),
            IMPADM_ERROR_NON_FINITE_INPUT
        );
        assert_eq!(
            last_error(),
            "reference.vel = NaN is not finite; the controller was not updated"
        );
        let nan2 = [0.0, f64::NAN];
        assert_eq!(
            impadm_arm_update(
                arm,
                0.0,
                two.as_ptr(),
                two.as_ptr(),
                nan2.as_ptr(),
                null(),
                &mut a
            ),
            IMPADM_ERROR_NON_FINITE_INPUT
        );
        assert_eq!(
            last_error(),
            "force[1] = NaN is not finite; the controller was not updated"
        );
        let fresh = handle(&scenario("mass", "kind = \"hybrid\"\nduty = 0.6", 1.0));
        let mut c2 = mass_command();
        let r = impadm_ref1 {
            pos: 0.5,
            vel: 0.0,
            acc: 0.0,
        };
        assert_eq!(
            impadm_mass_update(mass, 0.0, 0.01, 0.0, -13.0, &r, &mut c),
            IMPADM_OK
        );
        assert_eq!(
            impadm_mass_update(fresh, 0.0, 0.01, 0.0, -13.0, &r, &mut c2),
            IMPADM_OK
        );
        assert_eq!(c, c2);
        // A given reference is the same as the scenario's command at t (a step to 0.5 m).
        assert_eq!(
            impadm_mass_update(fresh, 0.001, 0.01, 0.0, -13.0, null(), &mut c2),
            IMPADM_OK
        );
        assert_eq!(
            impadm_mass_update(mass, 0.001, 0.01, 0.0, -13.0, &r, &mut c),
            IMPADM_OK
        );
        assert_eq!(c, c2);
        impadm_controller_free(fresh);
        // The arm's inverse kinematics refuses a set-point at a stretched (singular) arm.
        let adm = handle(&scenario("arm", "kind = \"admittance\"", 1.0));
        let stretched = [1.0, 0.0];
        let st = impadm_arm_update(
            adm,
            0.0,
            stretched.as_ptr(),
            two.as_ptr(),
            two.as_ptr(),
            null(),
            &mut a,
        );
        assert_eq!(st, IMPADM_ERROR_SINGULAR, "{}", last_error());
        assert!(
            last_error().starts_with("singular Jacobian at the set-point"),
            "{}",
            last_error()
        );
        impadm_controller_free(adm);
        impadm_controller_free(mass);
        impadm_controller_free(arm);
    }
}

fn create(text: &str, run: Option<&str>) -> (impadm_status, String) {
    let t = std::ffi::CString::new(text).unwrap();
    let r = run.map(|r| std::ffi::CString::new(r).unwrap());
    let mut h = null_mut();
    // SAFETY: NUL-terminated strings, a valid out pointer.
    let s = unsafe {
        impadm_controller_new_from_scenario(
            t.as_ptr(),
            r.as_ref().map_or(null(), |r| r.as_ptr()),
            &mut h,
        )
    };
    // SAFETY: NULL or the new handle, freed once.
    unsafe { impadm_controller_free(h) };
    (
        s,
        if s == IMPADM_OK {
            String::new()
        } else {
            last_error()
        },
    )
}

#[test]
fn scenarios_and_parameters_are_checked() {
    let two = "plant = \"mass\"\n[environment]\nstiffness = 100\n\
               [[runs]]\nname = \"a\"\ncontroller = { kind = \"impedance\" }\n\
               [[runs]]\nname = \"b\"\ncontroller = { kind = \"admittance\" }\n";
    assert_eq!(create(two, None).0, IMPADM_OK);
    assert_eq!(create(two, Some("b")).0, IMPADM_OK);
    let (s, m) = create(two, Some("c"));
    assert_eq!(s, IMPADM_ERROR_NO_SUCH_RUN);
    assert_eq!(m, "the scenario has no run named \"c\" (runs: a, b)");
    let (s, m) = create(
        "plant = \"mass\"\n[controller]\nkind = \"hybrid\"\nduty = 1.5\n[environment]\nstiffness = 10\n",
        None,
    );
    assert_eq!(s, IMPADM_ERROR_SCENARIO);
    assert!(m.contains("controller.duty"), "{m}");
    let (s, m) = create(
        "plant = \"mass\"\n[controller]\nkind = \"hybrid\"\nmap = \"no/such.csv\"\n[environment]\nstiffness = 10\n",
        None,
    );
    assert_eq!(s, IMPADM_ERROR_SCENARIO);
    assert!(m.contains("no/such.csv"), "{m}");
    assert_eq!(create("plant = = 1", None).0, IMPADM_ERROR_SCENARIO);
    // Invalid UTF-8.
    let bad = [0x70u8, 0xff, 0];
    let mut h = null_mut();
    // SAFETY: a NUL-terminated byte string, a valid out pointer.
    let s = unsafe { impadm_controller_new_from_scenario(bad.as_ptr().cast(), null(), &mut h) };
    assert_eq!(s, IMPADM_ERROR_INVALID_UTF8);

    // Parameters.
    let mut p = std::mem::MaybeUninit::<impadm_mass_params>::uninit();
    // SAFETY: a valid pointer; written before it is read.
    let mut p = unsafe {
        impadm_mass_params_nominal(p.as_mut_ptr());
        p.assume_init()
    };
    assert_eq!(
        (
            p.model_mass,
            p.servo_kp,
            p.sample_period,
            p.switching_period
        ),
        (0.8, 1e6, 1e-3, 0.02)
    );
    let try_new = |p: &impadm_mass_params, duty: f64| {
        let mut h = null_mut();
        // SAFETY: valid pointers; the handle freed once.
        let s = unsafe { impadm_mass_hybrid_new(p, duty, &mut h) };
        unsafe { impadm_controller_free(h) };
        (
            s,
            if s == IMPADM_OK {
                String::new()
            } else {
                last_error()
            },
        )
    };
    assert_eq!(try_new(&p, 0.6).0, IMPADM_OK);
    assert_eq!(
        try_new(&p, -0.1),
        (
            IMPADM_ERROR_INVALID_PARAMETER,
            "controller.duty = -0.1: must lie in [0, 1]".into()
        )
    );
    assert_eq!(try_new(&p, f64::NAN).0, IMPADM_ERROR_INVALID_PARAMETER);
    p.switching_period = 0.0215;
    let (s, m) = try_new(&p, 0.6);
    assert_eq!(s, IMPADM_ERROR_INVALID_PARAMETER);
    assert!(
        m.starts_with("switching_period = 0.0215: must be a whole multiple"),
        "{m}"
    );
    p.switching_period = 0.02;
    p.model_mass = f64::NAN;
    assert_eq!(try_new(&p, 0.6).0, IMPADM_ERROR_INVALID_PARAMETER);
    p.model_mass = 0.8;
    p.command_step = f64::INFINITY;
    assert_eq!(try_new(&p, 0.6).0, IMPADM_ERROR_INVALID_PARAMETER);
}

#[test]
fn status_names_and_the_message_buffer() {
    // SAFETY: the returned pointers are static NUL-terminated strings.
    let name = |s: i32| {
        unsafe { std::ffi::CStr::from_ptr(impadm_status_name(s)) }
            .to_str()
            .unwrap()
    };
    assert_eq!(name(IMPADM_OK as i32), "IMPADM_OK");
    assert_eq!(name(IMPADM_ERROR_PANIC as i32), "IMPADM_ERROR_PANIC");
    assert_eq!(name(IMPADM_ERROR_SINGULAR as i32), "IMPADM_ERROR_SINGULAR");
    assert_eq!(name(99), "unknown status");
    let mut c = mass_command();
    // SAFETY: NULL handle (refused), valid out pointer.
    unsafe { impadm_mass_update(null_mut(), 0.0, 0.0, 0.0, 0.0, null(), &mut c) };
    // SAFETY: a NULL buffer with length 0 asks for the length; then a short buffer.
    let n = unsafe { impadm_last_error_message(null_mut(), 0) };
    assert_eq!(n, "the controller handle is NULL".len());
    let mut buf = [1i8; 8];
    // SAFETY: 8 writable bytes.
    let m = unsafe { impadm_last_error_message(buf.as_mut_ptr(), buf.len()) };
    assert_eq!(m, n);
    // SAFETY: NUL-terminated by the call.
    assert_eq!(
        unsafe { std::ffi::CStr::from_ptr(buf.as_ptr()) }
            .to_str()
            .unwrap(),
        "the con"
    );
    // The message is per thread.
    std::thread::spawn(|| assert_eq!(last_error(), ""))
        .join()
        .unwrap();
}

/// Every exported function runs its body inside the guard (`catch_unwind`), so no panic can
/// cross into C; the guard itself is tested in `src/error.rs`.
#[test]
fn every_entry_point_is_guarded() {
    let src = include_str!("../src/api.rs");
    let mut count = 0;
    for item in src.split("#[unsafe(no_mangle)]").skip(1) {
        let body = item.split("\n}\n").next().unwrap();
        let name = body.split("fn ").nth(1).unwrap().split('(').next().unwrap();
        count += 1;
        let guarded = body.contains("guard(") || body.contains("catch_unwind");
        // `impadm_status_name` is a match over constants: nothing in it can panic.
        assert!(
            guarded || name == "impadm_status_name",
            "{name} is not guarded"
        );
    }
    assert!(count >= 19, "{count}");
}

#[test]
fn a_scenario_file_reads_its_files_relative_to_its_folder() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        common::root().join("maps/mass_optimal.csv"),
        dir.path().join("m.csv"),
    )
    .unwrap();
    let text = "plant = \"mass\"\n[environment]\nstiffness = 700\n\
                [controller]\nkind = \"hybrid\"\npolicy = \"map\"\nmap = \"m.csv\"\n";
    let file = dir.path().join("s.toml");
    std::fs::write(&file, text).unwrap();
    let path = std::ffi::CString::new(file.to_str().unwrap()).unwrap();
    let mut h = null_mut();
    // SAFETY: NUL-terminated strings, a valid out pointer; the handle freed once.
    unsafe {
        let s = impadm_controller_new_from_scenario_file(path.as_ptr(), null(), &mut h);
        assert_eq!(s, IMPADM_OK, "{}", last_error());
        let mut c = mass_command();
        assert_eq!(
            impadm_mass_update(h, 0.0, 0.0, 0.0, 0.0, null(), &mut c),
            IMPADM_OK
        );
        let mut duty = 0.0;
        impadm_controller_duty(h, &mut duty);
        assert!(duty > 0.0 && duty < 1.0, "{duty}");
        impadm_controller_free(h);
    }
    // The same text from memory reads m.csv from the working directory: not there.
    let (s, m) = create(text, None);
    assert_eq!(s, IMPADM_ERROR_SCENARIO);
    assert!(m.contains("m.csv"), "{m}");
    let missing = std::ffi::CString::new("/no/such/scenario.toml").unwrap();
    // SAFETY: as above.
    let s = unsafe { impadm_controller_new_from_scenario_file(missing.as_ptr(), null(), &mut h) };
    assert_eq!(s, IMPADM_ERROR_SCENARIO);
}
