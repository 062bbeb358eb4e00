//! The safety layer through the C ABI: each guard acts (effort saturation, the set-point speed
//! limit, the fallback on a NaN and on a stale force, the fault report and its clearing, the
//! bumpless retarget), bad values are refused naming the field, and with every guard off the
//! commands are bit for bit those of an unguarded handle.
#![allow(unsafe_code)] // calls the C ABI
#![allow(clippy::float_cmp)] // exact equality is the claim where it is used

mod common;

use common::{controllers, handle, last_error, scenario};
use impadm::integrate::rk4;
use impadm::mass::{MassSetpoint, MassSetup};
use impadm::plant::{Command, Plant};
use impadm_ffi::*;
use std::ptr::null;

const T: f64 = 1e-3;

fn nominal() -> impadm_mass_params {
    let mut p = std::mem::MaybeUninit::uninit();
    // SAFETY: a valid out pointer; filled on success.
    assert_eq!(
        unsafe { impadm_mass_params_nominal(p.as_mut_ptr()) },
        IMPADM_OK
    );
    // SAFETY: written above.
    unsafe { p.assume_init() }
}

fn off() -> impadm_safety_params {
    let mut p = std::mem::MaybeUninit::uninit();
    // SAFETY: a valid out pointer; filled on success.
    assert_eq!(
        unsafe { impadm_safety_params_off(p.as_mut_ptr()) },
        IMPADM_OK
    );
    // SAFETY: written above.
    unsafe { p.assume_init() }
}

/// A 1-DOF handle: `kind` 0 impedance, 1 admittance, else the hybrid with that duty − 2.
fn mass(kind: u8, duty: f64) -> *mut impadm_controller {
    let p = nominal();
    let mut h = std::ptr::null_mut();
    // SAFETY: valid pointers.
    let s = unsafe {
        match kind {
            0 => impadm_mass_impedance_new(&p, &mut h),
            1 => impadm_mass_admittance_new(&p, &mut h),
            _ => impadm_mass_hybrid_new(&p, duty, &mut h),
        }
    };
    assert_eq!(s, IMPADM_OK, "{}", last_error());
    h
}

fn set_safety(h: *mut impadm_controller, p: &impadm_safety_params) -> impadm_status {
    // SAFETY: a live handle, a valid pointer.
    unsafe { impadm_controller_set_safety(h, p) }
}

fn cmd0() -> impadm_mass_command {
    impadm_mass_command {
        kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
        effort: f64::NAN,
        setpoint: f64::NAN,
        setpoint_rate: f64::NAN,
        weight: f64::NAN,
    }
}

fn update(h: *mut impadm_controller, t: f64, x: f64, v: f64, f: f64) -> impadm_mass_command {
    let mut c = cmd0();
    // SAFETY: a live handle, NULL reference, a valid out pointer.
    let s = unsafe { impadm_mass_update(h, t, x, v, f, null(), &mut c) };
    assert_eq!(s, IMPADM_OK, "t = {t}: {}", last_error());
    c
}

fn fault(h: *mut impadm_controller) -> impadm_safety_fault {
    let mut f = impadm_safety_fault {
        active: -1,
        kind: impadm_fault_kind::IMPADM_FAULT_COMMAND,
        time: f64::NAN,
        age: f64::NAN,
    };
    // SAFETY: a live handle, a valid out pointer.
    assert_eq!(unsafe { impadm_controller_fault(h, &mut f) }, IMPADM_OK);
    f
}

fn activity(h: *mut impadm_controller) -> impadm_guard_activity {
    let mut a = impadm_guard_activity::default();
    // SAFETY: a live handle, a valid out pointer.
    assert_eq!(
        unsafe { impadm_controller_guard_activity(h, &mut a) },
        IMPADM_OK
    );
    a
}

fn free(h: *mut impadm_controller) {
    // SAFETY: a live handle, freed once.
    unsafe { impadm_controller_free(h) };
}

/// A closed loop of the nominal 1-DOF plant (k_e = 1300 N/m) over `samples` samples with the
/// handle's commands; `before(k, h)` runs before sample `k`'s update. Returns the commands.
fn closed_loop(
    h: *mut impadm_controller,
    samples: usize,
    mut before: impl FnMut(usize, *mut impadm_controller),
) -> Vec<impadm_mass_command> {
    let setup = MassSetup::nominal(1300.0);
    let plant = setup.plant();
    let timing = setup.sim.timing;
    let step = timing.plant_step();
    let mut x = plant.initial_state();
    let mut out = Vec::with_capacity(samples);
    for k in 0..samples {
        let t = k as f64 * T;
        before(k, h);
        let kin = plant.kinematics(&x);
        let c = update(h, t, kin.x, kin.v, plant.contact_force(t, &x));
        let u = match c.kind {
            impadm_command_kind::IMPADM_COMMAND_EFFORT => Command::Effort(c.effort),
            impadm_command_kind::IMPADM_COMMAND_SETPOINT => Command::Setpoint(MassSetpoint {
                x: c.setpoint,
                v: c.setpoint_rate,
            }),
            impadm_command_kind::IMPADM_COMMAND_BLEND => Command::Blend {
                effort: c.effort,
                setpoint: MassSetpoint {
                    x: c.setpoint,
                    v: c.setpoint_rate,
                },
                weight: c.weight,
            },
        };
        for s in 0..timing.substeps {
            let ts = t + f64::from(s) * step;
            x = rk4(|tt, xx| plant.deriv(tt, xx, &u, t), ts, &x, step);
        }
        out.push(c);
    }
    out
}

#[test]
fn effort_saturation_bounds_the_written_effort() {
    let (free_h, guarded) = (mass(0, 0.0), mass(0, 0.0));
    let p = impadm_safety_params {
        effort_limit: 5.0,
        ..off()
    };
    assert_eq!(set_safety(guarded, &p), IMPADM_OK, "{}", last_error());
    // The same inputs to both: the robot held at the contact point, the step to 0.5 m.
    let mut over = 0;
    for k in 0..200 {
        let t = k as f64 * T;
        let x = 1e-4 * k as f64;
        let (a, b) = (
            update(free_h, t, x, 0.1, -1300.0 * x),
            update(guarded, t, x, 0.1, -1300.0 * x),
        );
        assert!(b.effort.abs() <= 5.0, "sample {k}: {}", b.effort);
        if a.effort.abs() > 5.0 {
            over += 1;
            assert_eq!(b.effort, 5.0 * a.effort.signum(), "sample {k}");
        } else {
            assert_eq!(b.effort, a.effort, "sample {k}");
        }
    }
    // The unguarded law asks for ~50 N: every sample was clamped, and counted.
    assert_eq!(over, 200);
    assert_eq!(activity(guarded).saturated, 200);
    assert_eq!(fault(guarded).active, 0);
    free(free_h);
    free(guarded);
}

#[test]
fn the_setpoint_speed_limit_bounds_the_admittance_setpoint() {
    let (free_h, guarded) = (mass(1, 0.0), mass(1, 0.0));
    let vmax = 0.2;
    let p = impadm_safety_params {
        setpoint_velocity_limit: vmax,
        ..off()
    };
    assert_eq!(set_safety(guarded, &p), IMPADM_OK, "{}", last_error());
    let a = closed_loop(free_h, 1000, |_, _| {});
    let b = closed_loop(guarded, 1000, |_, _| {});
    let fastest = |c: &[impadm_mass_command]| {
        c.windows(2)
            .map(|w| (w[1].setpoint - w[0].setpoint).abs() / T)
            .fold(0.0, f64::max)
    };
    let rate =
        |c: &[impadm_mass_command]| c.iter().map(|c| c.setpoint_rate.abs()).fold(0.0, f64::max);
    assert!(
        b.iter()
            .all(|c| c.kind == impadm_command_kind::IMPADM_COMMAND_SETPOINT)
    );
    // Unguarded, the set-point runs faster than the limit; guarded, never (per sample and its
    // own rate).
    assert!(fastest(&a) > 2.0 * vmax, "{}", fastest(&a));
    assert!(fastest(&b) <= vmax * (1.0 + 1e-9), "{}", fastest(&b));
    assert!(rate(&b) <= vmax * (1.0 + 1e-12), "{}", rate(&b));
    // (Not claimed: that the limited loop settles. Against this 1300 N/m wall it does not: the
    // admittance model runs on unaware of the limit and the set-point ends in a ±25 mm limit
    // cycle at ±vmax, period ~1.1 s, where the unguarded loop settles at 35.8 mm. A finding
    // about the core's limiter, reported with this change.)
    assert!(
        activity(guarded).rate_limited > 10,
        "{:?}",
        activity(guarded)
    );
    free(free_h);
    free(guarded);
}

#[test]
fn a_nan_force_holds_the_impedance_fallback_and_reports_a_force_fault() {
    let (free_h, guarded) = (mass(0, 0.0), mass(0, 0.0));
    let p = impadm_safety_params {
        effort_limit: 1e6, // on, but never reached: the fallback's command unclamped
        ..off()
    };
    assert_eq!(set_safety(guarded, &p), IMPADM_OK, "{}", last_error());
    let input = |k: usize| {
        let x = 1e-3 * k as f64;
        (k as f64 * T, x, 0.05, -1300.0 * x)
    };
    for k in 0..10 {
        let (t, x, v, f) = input(k);
        assert_eq!(
            update(guarded, t, x, v, f).effort,
            update(free_h, t, x, v, f).effort
        );
    }
    // Sample 10: the force is NaN. Unguarded: an error; guarded: OK and the impedance law on
    // the last good force (sample 9's).
    let (t, x, v, _) = input(10);
    let mut c = cmd0();
    // SAFETY: live handles, valid pointers.
    let s = unsafe { impadm_mass_update(free_h, t, x, v, f64::NAN, null(), &mut c) };
    assert_eq!(s, IMPADM_ERROR_NON_FINITE_INPUT);
    let held = update(guarded, t, x, v, f64::NAN);
    assert!(held.effort.is_finite());
    assert_eq!(held.kind, impadm_command_kind::IMPADM_COMMAND_EFFORT);
    assert_eq!(held.effort, update(free_h, t, x, v, input(9).3).effort);
    let f = fault(guarded);
    assert_eq!(f.active, 1);
    assert_eq!(f.kind, impadm_fault_kind::IMPADM_FAULT_FORCE);
    assert_eq!((f.time, f.age), (t, 0.0));
    // Latched: good inputs keep the fallback (no recover_after) on the last good force.
    let (t, x, v, f11) = input(11);
    assert_eq!(
        update(guarded, t, x, v, f11).effort,
        update(free_h, t, x, v, f11).effort
    );
    assert_eq!(fault(guarded).active, 1);
    let a = activity(guarded);
    assert_eq!((a.faults, a.fallback, a.recoveries), (1, 2, 0), "{a:?}");
    // Cleared: no fault, one recovery, and the controller runs again.
    // SAFETY: a live handle.
    assert_eq!(unsafe { impadm_controller_clear_fault(guarded) }, IMPADM_OK);
    let f = fault(guarded);
    assert_eq!(
        (f.active, f.kind),
        (0, impadm_fault_kind::IMPADM_FAULT_NONE)
    );
    let (t, x, v, f12) = input(12);
    assert_eq!(
        update(guarded, t, x, v, f12).effort,
        update(free_h, t, x, v, f12).effort
    );
    let a = activity(guarded);
    assert_eq!((a.faults, a.fallback, a.recoveries), (1, 2, 1), "{a:?}");
    free(free_h);
    free(guarded);
}

#[test]
fn recover_after_clears_the_fault_by_itself() {
    let h = mass(2, 0.6);
    let p = impadm_safety_params {
        recover_after: 0.01,
        ..off()
    };
    assert_eq!(set_safety(h, &p), IMPADM_OK, "{}", last_error());
    let mut faulted = Vec::new();
    closed_loop(h, 100, |k, h| {
        if k == 40 {
            // A NaN position at sample 40 (the shim's own call: the loop's is good).
            let mut c = cmd0();
            // SAFETY: a live handle, valid pointers.
            let s = unsafe { impadm_mass_update(h, 0.0395, f64::NAN, 0.0, 0.0, null(), &mut c) };
            assert_eq!(s, IMPADM_OK);
            assert_eq!(fault(h).kind, impadm_fault_kind::IMPADM_FAULT_KINEMATICS);
        }
        faulted.push(fault(h).active);
    });
    // `faulted[k]`: latched before sample k's update. From the NaN until 10 ms of good inputs
    // have passed: sample 40's (t = 0.040) is the first good one, so it clears during sample
    // 50's update (or 51's, as 0.050 − 0.040 rounds).
    let first = faulted.iter().position(|&a| a == 1).unwrap();
    let last = faulted.iter().rposition(|&a| a == 1).unwrap();
    assert_eq!(first, 40, "{faulted:?}");
    assert!((50..=51).contains(&last), "{faulted:?}");
    let a = activity(h);
    assert_eq!((a.faults, a.recoveries), (1, 1), "{a:?}");
    free(h);
}

#[test]
fn a_stale_force_is_a_fault_with_its_age() {
    let h = mass(0, 0.0);
    let p = impadm_safety_params {
        stale_after: 0.005,
        ..off()
    };
    assert_eq!(set_safety(h, &p), IMPADM_OK, "{}", last_error());
    let stamped = |t: f64, ft: f64| {
        let mut c = cmd0();
        // SAFETY: a live handle, valid pointers.
        let s = unsafe { impadm_mass_update_stamped(h, t, 0.0, 0.0, 0.0, ft, null(), &mut c) };
        assert_eq!(s, IMPADM_OK, "{}", last_error());
        c
    };
    // 4 ms old: fine.
    stamped(0.010, 0.006);
    assert_eq!(fault(h).active, 0);
    // 12.5 ms old: stale, with its age.
    let (t, ft) = (0.011, 0.011 - 0.0125);
    let c = stamped(t, ft);
    assert!(c.effort.is_finite());
    let f = fault(h);
    assert_eq!(
        (f.active, f.kind),
        (1, impadm_fault_kind::IMPADM_FAULT_STALE)
    );
    assert_eq!((f.time, f.age), (t, t - ft));
    assert!((f.age - 0.0125).abs() < 1e-12);
    // The plain update means "measured now": it does not trip, and the fault stays latched.
    update(h, 0.012, 0.0, 0.0, 0.0);
    assert_eq!(fault(h).kind, impadm_fault_kind::IMPADM_FAULT_STALE);
    free(h);
}

/// The largest per-sample effort change over samples `k0..k0 + 50` of a closed loop in which
/// `K_d` changes 100 → 400 N/m just before sample `k0`, with `retarget_time = rt` and (or not)
/// a guard on.
fn retarget_jump(rt: f64, guard_on: bool) -> f64 {
    let h = mass(0, 0.0);
    let p = impadm_safety_params {
        retarget_time: rt,
        effort_limit: if guard_on { 1e6 } else { 0.0 },
        ..off()
    };
    assert_eq!(set_safety(h, &p), IMPADM_OK, "{}", last_error());
    let k0 = 1500;
    let c = closed_loop(h, k0 + 200, |k, h| {
        if k == k0 {
            // SAFETY: a live handle.
            let s =
                unsafe { impadm_mass_retarget(h, 0.8, 2.0 * 0.7 * (400.0f64 * 0.8).sqrt(), 400.0) };
            assert_eq!(s, IMPADM_OK, "{}", last_error());
        }
    });
    // The new stiffness is reached: the robot settles at K_d x_0 / (K_d + k_e).
    free(h);
    c[k0 - 1..k0 + 50]
        .windows(2)
        .map(|w| (w[1].effort - w[0].effort).abs())
        .fold(0.0, f64::max)
}

#[test]
fn a_retarget_ramps_the_effort_instead_of_jumping() {
    for guard_on in [false, true] {
        let jump = retarget_jump(0.0, guard_on);
        let ramp = retarget_jump(0.1, guard_on);
        // At once: K_d's 300 N/m times the ~0.46 m error, ~140 N in one sample.
        assert!(jump > 100.0, "guard {guard_on}: {jump}");
        assert!(
            ramp * 10.0 <= jump,
            "guard {guard_on}: ramp {ramp} N vs jump {jump} N"
        );
        eprintln!("guard {guard_on}: largest step {jump:.3} N at once, {ramp:.3} N ramped");
    }
}

#[test]
fn bad_safety_values_and_targets_are_refused_naming_the_field() {
    let h = mass(2, 0.6);
    let good = impadm_safety_params {
        effort_limit: 50.0,
        ..off()
    };
    assert_eq!(set_safety(h, &good), IMPADM_OK);
    let cases: [(impadm_safety_params, &str); 7] = [
        (
            impadm_safety_params {
                effort_limit: -1.0,
                ..off()
            },
            "safety.effort_limit = -1",
        ),
        (
            impadm_safety_params {
                setpoint_velocity_limit: f64::NAN,
                ..off()
            },
            "safety.setpoint_velocity_limit = nan",
        ),
        (
            impadm_safety_params {
                setpoint_acceleration_limit: f64::INFINITY,
                ..off()
            },
            "safety.setpoint_acceleration_limit = inf",
        ),
        (
            impadm_safety_params {
                duty_step_limit: 1.5,
                ..off()
            },
            "safety.duty_step_limit = 1.5",
        ),
        (
            impadm_safety_params {
                stale_after: -0.001,
                ..off()
            },
            "safety.stale_after = -0.001",
        ),
        (
            impadm_safety_params {
                force_filter: 600.0,
                ..off()
            },
            "safety.force_filter = 600",
        ),
        (
            impadm_safety_params {
                retarget_time: -0.1,
                ..off()
            },
            "safety.retarget_time = -0.1",
        ),
    ];
    for (p, field) in cases {
        assert_eq!(set_safety(h, &p), IMPADM_ERROR_INVALID_PARAMETER, "{field}");
        let m = last_error();
        assert!(m.contains(field), "{field}: {m}");
        // The handle is unchanged.
        let mut now = off();
        // SAFETY: a live handle, a valid out pointer.
        assert_eq!(unsafe { impadm_controller_safety(h, &mut now) }, IMPADM_OK);
        assert_eq!(now, good);
    }
    // A NULL struct.
    // SAFETY: NULL is checked.
    assert_eq!(
        unsafe { impadm_controller_set_safety(h, null()) },
        IMPADM_ERROR_NULL_POINTER
    );
    // Retargets: each field named, nothing changes.
    // SAFETY (all): a live handle.
    for (args, field) in [
        ((0.0, 12.0, 100.0), "target.inertia = 0"),
        ((0.8, f64::NAN, 100.0), "target.damping = nan"),
        ((0.8, 12.0, -5.0), "target.stiffness = -5"),
    ] {
        let s = unsafe { impadm_mass_retarget(h, args.0, args.1, args.2) };
        assert_eq!(s, IMPADM_ERROR_INVALID_PARAMETER, "{field}");
        assert!(last_error().contains(field), "{field}: {}", last_error());
    }
    let arm = handle(&scenario("arm", "kind = \"impedance\"", 1.0));
    let good3 = [1.0, 20.0, 100.0];
    let bad3 = [1.0, 20.0, -100.0];
    // SAFETY (all): live handles, arrays of three.
    unsafe {
        assert_eq!(
            impadm_arm_retarget(arm, good3.as_ptr(), bad3.as_ptr()),
            IMPADM_ERROR_INVALID_PARAMETER
        );
        assert!(
            last_error().contains("target.tangential.stiffness = -100"),
            "{}",
            last_error()
        );
        assert_eq!(
            impadm_arm_retarget(arm, bad3.as_ptr(), good3.as_ptr()),
            IMPADM_ERROR_INVALID_PARAMETER
        );
        assert!(
            last_error().contains("target.normal.stiffness = -100"),
            "{}",
            last_error()
        );
        assert_eq!(
            impadm_arm_retarget(arm, good3.as_ptr(), good3.as_ptr()),
            IMPADM_OK
        );
        assert_eq!(
            impadm_mass_retarget(arm, 1.0, 1.0, 1.0),
            IMPADM_ERROR_WRONG_PLANT
        );
        assert_eq!(
            impadm_arm_retarget(h, good3.as_ptr(), good3.as_ptr()),
            IMPADM_ERROR_WRONG_PLANT
        );
        assert_eq!(
            impadm_arm_retarget(arm, null(), good3.as_ptr()),
            IMPADM_ERROR_NULL_POINTER
        );
    }
    free(arm);
    free(h);
}

#[test]
fn with_every_guard_off_the_commands_are_the_unguarded_handles_bit_for_bit() {
    for plant in ["mass", "arm"] {
        for (label, controller) in controllers(plant) {
            let text = scenario(plant, &controller, 2.0);
            let run = impadm_scenario::load_str(&text, &[])
                .unwrap()
                .runs
                .remove(0);
            let plain = handle(&text);
            // Guards on, then off again; and a handle whose only setting is retarget_time.
            let toggled = handle(&text);
            let on = impadm_safety_params {
                effort_limit: 1.0,
                stale_after: 0.01,
                force_filter: 50.0,
                ..off()
            };
            assert_eq!(set_safety(toggled, &on), IMPADM_OK, "{label}");
            assert_eq!(set_safety(toggled, &off()), IMPADM_OK, "{label}");
            let timed = handle(&text);
            let rt = impadm_safety_params {
                retarget_time: 0.0,
                ..off()
            };
            assert_eq!(set_safety(timed, &rt), IMPADM_OK, "{label}");
            let mut seen = [Vec::new(), Vec::new(), Vec::new()];
            for (i, h) in [plain, toggled, timed].into_iter().enumerate() {
                let out = &mut seen[i];
                match &run.setup {
                    impadm_scenario::Setup::Mass(s) => {
                        common::mass_loop_with(
                            h,
                            s,
                            &s.plant(),
                            2000,
                            |f| f(),
                            |_, _| {},
                            |c| {
                                out.push([c.effort, c.setpoint, c.setpoint_rate, c.weight]);
                            },
                        );
                    }
                    impadm_scenario::Setup::Arm(s) => {
                        common::arm_loop_with(
                            h,
                            s,
                            &s.plant(),
                            2000,
                            |f| f(),
                            |_, _| {},
                            |c| {
                                out.push([c.effort[0], c.effort[1], c.setpoint[0], c.setpoint[1]]);
                            },
                        );
                    }
                }
            }
            let bits =
                |v: &Vec<[f64; 4]>| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&seen[0]), bits(&seen[1]), "{label}: toggled");
            assert_eq!(
                bits(&seen[0]),
                bits(&seen[2]),
                "{label}: retarget_time only"
            );
            // And the unguarded error model: a NaN is refused.
            for h in [toggled, timed] {
                let mut c = cmd0();
                let mut ac = impadm_arm_command {
                    kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
                    effort: [0.0; 2],
                    setpoint: [0.0; 2],
                    setpoint_rate: [0.0; 2],
                    weight: 0.0,
                };
                let z = [0.0; 2];
                let nan = [f64::NAN, 0.0];
                // SAFETY: live handles, valid pointers.
                let s = unsafe {
                    if plant == "mass" {
                        impadm_mass_update(h, 2.0, 0.0, 0.0, f64::NAN, null(), &mut c)
                    } else {
                        impadm_arm_update(
                            h,
                            2.0,
                            z.as_ptr(),
                            z.as_ptr(),
                            nan.as_ptr(),
                            null(),
                            &mut ac,
                        )
                    }
                };
                assert_eq!(s, IMPADM_ERROR_NON_FINITE_INPUT, "{label}");
                assert_eq!(fault(h).active, 0);
            }
            for h in [plain, toggled, timed] {
                free(h);
            }
        }
    }
}

#[test]
fn a_scenario_safety_table_configures_the_handle() {
    let mut text = scenario("arm", "kind = \"hybrid\"\nduty = 0.6", 1.0);
    text.push_str(
        "[safety]\neffort_limit = 40.0\nsetpoint_velocity_limit = 0.5\nstale_after = 0.004\n\
         recover_after = 0.05\nforce_filter = 100.0\nduty_step_limit = 0.25\nretarget_time = 0.2\n",
    );
    let h = handle(&text);
    let mut p = off();
    // SAFETY: a live handle, a valid out pointer.
    assert_eq!(unsafe { impadm_controller_safety(h, &mut p) }, IMPADM_OK);
    assert_eq!(
        p,
        impadm_safety_params {
            effort_limit: 40.0,
            setpoint_velocity_limit: 0.5,
            setpoint_acceleration_limit: 0.0,
            duty_step_limit: 0.25,
            stale_after: 0.004,
            recover_after: 0.05,
            force_filter: 100.0,
            retarget_time: 0.2,
        }
    );
    // Guards on: a NaN joint angle is a fault, not an error, and the fallback is finite and
    // saturated. The arm near its nominal configuration, pressing on the wall.
    let q = [
        std::f64::consts::FRAC_PI_2,
        -2.0 * std::f64::consts::FRAC_PI_3,
    ];
    let qd = [0.0; 2];
    let f = [-5.0, 5.0];
    let mut c = impadm_arm_command {
        kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
        effort: [f64::NAN; 2],
        setpoint: [f64::NAN; 2],
        setpoint_rate: [f64::NAN; 2],
        weight: f64::NAN,
    };
    // SAFETY (all): a live handle, arrays of two, a valid out pointer.
    unsafe {
        for k in 0..5 {
            let t = k as f64 * T;
            assert_eq!(
                impadm_arm_update(h, t, q.as_ptr(), qd.as_ptr(), f.as_ptr(), null(), &mut c),
                IMPADM_OK
            );
        }
        let bad = [f64::NAN, q[1]];
        let s = impadm_arm_update(
            h,
            0.005,
            bad.as_ptr(),
            qd.as_ptr(),
            f.as_ptr(),
            null(),
            &mut c,
        );
        assert_eq!(s, IMPADM_OK, "{}", last_error());
        assert_eq!(c.kind, impadm_command_kind::IMPADM_COMMAND_EFFORT);
        assert!(
            c.effort.iter().all(|e| e.is_finite() && e.abs() <= 40.0),
            "{c:?}"
        );
        let fl = fault(h);
        assert_eq!(
            (fl.active, fl.kind, fl.time),
            (1, impadm_fault_kind::IMPADM_FAULT_KINEMATICS, 0.005)
        );
        // A stale stamp on the arm.
        assert_eq!(impadm_controller_clear_fault(h), IMPADM_OK);
        let s = impadm_arm_update_stamped(
            h,
            0.006,
            q.as_ptr(),
            qd.as_ptr(),
            f.as_ptr(),
            0.0,
            null(),
            &mut c,
        );
        assert_eq!(s, IMPADM_OK);
        let fl = fault(h);
        assert_eq!(
            (fl.kind, fl.age),
            (impadm_fault_kind::IMPADM_FAULT_STALE, 0.006)
        );
        // A reset clears the fault and the counters.
        assert_eq!(impadm_controller_reset(h), IMPADM_OK);
    }
    assert_eq!(fault(h).active, 0);
    assert_eq!(activity(h), impadm_guard_activity::default());
    free(h);
}

#[test]
fn a_control_error_of_the_arm_is_a_control_fault_with_guards_on() {
    // As tests/api.rs: the stretched arm's set-point is singular. Unguarded: the error, and the
    // same with guards off during a retarget's ramp; guarded: a control fault.
    let text = scenario("arm", "kind = \"admittance\"", 1.0);
    let (plain, guarded, ramping) = (handle(&text), handle(&text), handle(&text));
    let p = impadm_safety_params {
        effort_limit: 1e6,
        ..off()
    };
    assert_eq!(set_safety(guarded, &p), IMPADM_OK);
    let good3 = [1.0, 30.0, 150.0];
    let stretched = [1.0, 0.0];
    let two = [0.0, 0.0];
    let mut a = impadm_arm_command {
        kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
        effort: [f64::NAN; 2],
        setpoint: [f64::NAN; 2],
        setpoint_rate: [f64::NAN; 2],
        weight: f64::NAN,
    };
    // SAFETY (all): live handles, arrays of two or three, a valid out pointer.
    unsafe {
        assert_eq!(
            impadm_arm_retarget(ramping, good3.as_ptr(), good3.as_ptr()),
            IMPADM_OK
        );
        let up = |h, a: &mut impadm_arm_command| {
            impadm_arm_update(
                h,
                0.0,
                stretched.as_ptr(),
                two.as_ptr(),
                two.as_ptr(),
                null(),
                a,
            )
        };
        assert_eq!(up(plain, &mut a), IMPADM_ERROR_SINGULAR);
        assert_eq!(
            up(ramping, &mut a),
            IMPADM_ERROR_SINGULAR,
            "{}",
            last_error()
        );
        assert!(last_error().contains("singular"), "{}", last_error());
        assert_eq!(fault(ramping).active, 0);
        // At exactly the stretched arm the fallback (the impedance law, which solves with the
        // Jacobian) is not finite either: the layer sends zero effort (safe torque off).
        let st = up(guarded, &mut a);
        assert_eq!(st, IMPADM_OK, "{}", last_error());
        assert_eq!(a.kind, impadm_command_kind::IMPADM_COMMAND_EFFORT);
        assert_eq!(a.effort, [0.0, 0.0], "{a:?}");
    }
    let f = fault(guarded);
    assert_eq!(
        (f.active, f.kind, f.time),
        (1, impadm_fault_kind::IMPADM_FAULT_CONTROL, 0.0)
    );
    for h in [plain, guarded, ramping] {
        free(h);
    }
}

#[test]
fn an_unreachable_setpoint_is_a_control_fault_with_a_finite_fallback() {
    // Pure admittance with the command 5 m along the normal, beyond the arm's reach: the
    // admittance set-point leaves the workspace after a while. Unguarded: IMPADM_ERROR_UNREACHABLE
    // at that sample; guarded: IMPADM_OK there, a control fault at that time, and the fallback's
    // (the impedance law's) finite, saturated effort.
    let text = scenario("arm", "kind = \"admittance\"", 10.0);
    let (plain, guarded) = (handle(&text), handle(&text));
    let p = impadm_safety_params {
        effort_limit: 50.0,
        ..off()
    };
    assert_eq!(set_safety(guarded, &p), IMPADM_OK);
    let q = [
        std::f64::consts::FRAC_PI_2,
        -2.0 * std::f64::consts::FRAC_PI_3,
    ];
    let zero = [0.0; 2];
    let far = impadm_ref1 {
        pos: 5.0,
        vel: 0.0,
        acc: 0.0,
    };
    let mut a = impadm_arm_command {
        kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
        effort: [f64::NAN; 2],
        setpoint: [f64::NAN; 2],
        setpoint_rate: [f64::NAN; 2],
        weight: f64::NAN,
    };
    let mut failed_at = None;
    for k in 0..10_000 {
        let t = k as f64 * T;
        // SAFETY (both): live handles, arrays of two, valid pointers.
        let s = unsafe {
            impadm_arm_update(
                plain,
                t,
                q.as_ptr(),
                zero.as_ptr(),
                zero.as_ptr(),
                &far,
                &mut a,
            )
        };
        let g = unsafe {
            impadm_arm_update(
                guarded,
                t,
                q.as_ptr(),
                zero.as_ptr(),
                zero.as_ptr(),
                &far,
                &mut a,
            )
        };
        assert_eq!(g, IMPADM_OK, "sample {k}: {}", last_error());
        if s != IMPADM_OK {
            assert_eq!(s, IMPADM_ERROR_UNREACHABLE, "sample {k}");
            failed_at = Some((k, t));
            // The guarded handle's command of this sample: the fallback's effort.
            assert_eq!(a.kind, impadm_command_kind::IMPADM_COMMAND_EFFORT);
            assert!(
                a.effort.iter().all(|e| e.is_finite() && e.abs() <= 50.0),
                "{a:?}"
            );
            break;
        }
        assert_eq!(fault(guarded).active, 0, "sample {k}");
    }
    let (k, t) = failed_at.expect("the set-point never left the workspace");
    let f = fault(guarded);
    assert_eq!(
        (f.active, f.kind, f.time),
        (1, impadm_fault_kind::IMPADM_FAULT_CONTROL, t)
    );
    eprintln!("unreachable at sample {k}");
    free(plain);
    free(guarded);
}
