//! The real-time contract, checked with a counting global allocator (`allocation-counter`):
//! `impadm_mass_update` / `impadm_arm_update` (and the duty and phase queries) allocate nothing
//! over a long closed-loop run, for every controller and policy a scenario can name, on both
//! plants, through switches, stiffness changes and command steps. The core's own update is
//! checked the same way for the same controllers: a whole simulated run of each allocates only
//! the sensor's delay line (crates/core/tests/no_alloc.rs checks the 1-DOF fixed, estimated and
//! supervised controllers built by hand; this adds the map, the network and the arm).
#![allow(unsafe_code)] // calls the C ABI

mod common;

use common::{Seen, arm_loop, controllers, handle, mass_loop, scenario};
use impadm::control::AnyController;
use impadm_ffi::impadm_controller_free;
use impadm_scenario::Setup;

/// Samples per run through the C ABI: 20 s at 1 kHz, 1000 switching periods.
const SAMPLES: usize = 20_000;

fn check(label: &str, seen: &Seen, info: &allocation_counter::AllocationInfo, fixed_duty: bool) {
    assert_eq!(info.count_total, 0, "{label}: {info:?}");
    assert!(seen.final_position.is_finite(), "{label}: {seen:?}");
    // (Averaged control blends the laws at every sample: it never switches.)
    let hybrid = !label.ends_with("impedance")
        && !label.ends_with("admittance")
        && !label.contains("averaged");
    if hybrid && seen.duty_max < 1.0 {
        // At least one impedance → admittance switch and back per switching period.
        assert!(seen.switches >= SAMPLES / 20, "{label}: {seen:?}");
    }
    if !fixed_duty {
        assert!(
            seen.duty_max > seen.duty_min,
            "{label}: the duty never changed: {seen:?}"
        );
    }
}

#[test]
fn updates_through_the_c_abi_do_not_allocate_for_any_controller_or_policy() {
    for plant in ["mass", "arm"] {
        for (label, controller) in controllers(plant) {
            let text = scenario(plant, &controller, SAMPLES as f64 * 1e-3);
            let run = impadm_scenario::load_str(&text, &[])
                .unwrap()
                .runs
                .remove(0);
            let h = handle(&text);
            let fixed = label.contains("impedance")
                || label.contains("admittance")
                || label.contains("n=0.6")
                || label.contains("reset");
            // Everything is built before the measurement: the handle, the plant, the loop.
            let (seen, info) = match &run.setup {
                Setup::Mass(s) => {
                    let plant = s.plant();
                    let mut seen = Seen::default();
                    let info = allocation_counter::measure(|| {
                        seen = mass_loop(h, s, &plant, SAMPLES, |f| f());
                    });
                    (seen, info)
                }
                Setup::Arm(s) => {
                    let plant = s.plant();
                    let mut seen = Seen::default();
                    let info = allocation_counter::measure(|| {
                        seen = arm_loop(h, s, &plant, SAMPLES, |f| f());
                    });
                    (seen, info)
                }
            };
            // A reset (back to the state before the first update) allocates nothing either.
            // SAFETY: the live handle made above.
            let reset = allocation_counter::measure(|| {
                assert_eq!(
                    unsafe { impadm_ffi::impadm_controller_reset(h) },
                    impadm_ffi::IMPADM_OK
                );
            });
            assert_eq!(reset.count_total, 0, "{label}: reset {reset:?}");
            // SAFETY: the live handle made above, freed once.
            unsafe { impadm_controller_free(h) };
            check(&label, &seen, &info, fixed);
            eprintln!("{label}: no allocation in {SAMPLES} updates; {seen:?}");
        }
    }
}

#[test]
fn a_guarded_handle_does_not_allocate_through_a_fault_a_recovery_and_a_retarget() {
    use impadm_ffi::*;
    for plant in ["mass", "arm"] {
        for (label, controller) in controllers(plant) {
            let mut text = scenario(plant, &controller, SAMPLES as f64 * 1e-3);
            text.push_str(common::ALL_GUARDS);
            let run = impadm_scenario::load_str(&text, &[])
                .unwrap()
                .runs
                .remove(0);
            let h = handle(&text);
            // Sample 5000: a NaN force; 12 000: a NaN position (each a fault, each recovers
            // after 50 ms of good inputs); 8000: a retarget of the desired stiffness (ramped);
            // 16 000: a NaN position again, cleared by impadm_controller_clear_fault at 16 001.
            let glitch = |k: usize| k == 5000 || k == 12_000 || k == 16_000;
            let mut faults = 0;
            let mut queried = impadm_safety_fault {
                active: 0,
                kind: impadm_fault_kind::IMPADM_FAULT_NONE,
                time: 0.0,
                age: 0.0,
            };
            let mut act = impadm_guard_activity::default();
            let mut hook = |k: usize| {
                // SAFETY (all): the live handle made above, valid pointers.
                unsafe {
                    if k == 8000 {
                        let st = match plant {
                            "mass" => impadm_mass_retarget(h, 0.8, 20.0, 150.0),
                            _ => {
                                let n = [1.0, 30.0, 150.0];
                                impadm_arm_retarget(h, n.as_ptr(), n.as_ptr())
                            }
                        };
                        assert_eq!(st, IMPADM_OK);
                    }
                    if k == 16_001 {
                        assert_eq!(impadm_controller_fault(h, &mut queried), IMPADM_OK);
                        assert_eq!(queried.kind, impadm_fault_kind::IMPADM_FAULT_KINEMATICS);
                        assert_eq!(impadm_controller_clear_fault(h), IMPADM_OK);
                    }
                    assert_eq!(impadm_controller_fault(h, &mut queried), IMPADM_OK);
                    assert_eq!(impadm_controller_guard_activity(h, &mut act), IMPADM_OK);
                }
                faults += usize::from(queried.active == 1);
            };
            let (seen, info) = match &run.setup {
                Setup::Mass(s) => {
                    let plant = s.plant();
                    let mut seen = Seen::default();
                    let info = allocation_counter::measure(|| {
                        seen = common::mass_loop_with(
                            h,
                            s,
                            &plant,
                            SAMPLES,
                            |f| f(),
                            |k, g| {
                                hook(k);
                                if k == 5000 {
                                    g[2] = f64::NAN;
                                } else if glitch(k) {
                                    g[0] = f64::NAN;
                                }
                            },
                            |_| {},
                        );
                    });
                    (seen, info)
                }
                Setup::Arm(s) => {
                    let plant = s.plant();
                    let mut seen = Seen::default();
                    let info = allocation_counter::measure(|| {
                        seen = common::arm_loop_with(
                            h,
                            s,
                            &plant,
                            SAMPLES,
                            |f| f(),
                            |k, g| {
                                hook(k);
                                if k == 5000 {
                                    g[4] = f64::NAN;
                                } else if glitch(k) {
                                    g[0] = f64::NAN;
                                }
                            },
                            |_| {},
                        );
                    });
                    (seen, info)
                }
            };
            let a = {
                let mut a = impadm_guard_activity::default();
                // SAFETY: the live handle made above.
                unsafe { impadm_controller_guard_activity(h, &mut a) };
                a
            };
            // SAFETY: the live handle made above, freed once.
            unsafe { impadm_controller_free(h) };
            assert_eq!(info.count_total, 0, "{label}: {info:?}");
            assert!(seen.final_position.is_finite(), "{label}: {seen:?}");
            assert_eq!((a.faults, a.recoveries), (3, 3), "{label}: {a:?}");
            // Latched for the 50 ms of recovery after each glitch (queried before each update).
            assert!((100..=104).contains(&faults), "{label}: {faults} {a:?}");
            assert!(a.saturated + a.rate_limited > 0, "{label}: {a:?}");
            eprintln!("{label}: no allocation in {SAMPLES} guarded updates; {a:?}; {seen:?}");
        }
    }
}

#[test]
fn a_core_run_of_every_controller_allocates_only_the_delay_line() {
    for plant in ["mass", "arm"] {
        for (label, controller) in controllers(plant) {
            let text = scenario(plant, &controller, 5.0);
            let run = impadm_scenario::load_str(&text, &[])
                .unwrap()
                .runs
                .remove(0);
            let info = match &run.setup {
                Setup::Mass(s) => {
                    let mut c =
                        AnyController::new(s.laws(), &run.controller, &s.sim.timing, "x, ẋ, F̃")
                            .unwrap();
                    let (plant, task) = (s.plant(), s.task());
                    allocation_counter::measure(|| {
                        let o = impadm::sim::simulate(&plant, &mut c, &task, &s.sim, &mut ());
                        assert!(o.stable(), "{label}: {o:?}");
                    })
                }
                Setup::Arm(s) => {
                    let mut c = AnyController::new(
                        s.laws(),
                        &run.controller,
                        &s.sim.timing,
                        "x, ẋ, F_x, y, ẏ, F_y",
                    )
                    .unwrap();
                    let (plant, task) = (s.plant(), s.task());
                    allocation_counter::measure(|| {
                        let o = impadm::sim::simulate(&plant, &mut c, &task, &s.sim, &mut ());
                        assert!(o.stable(), "{label}: {o:?}");
                    })
                }
            };
            assert_eq!(info.count_total, 1, "{label}: {info:?}");
        }
    }
}

#[test]
fn an_error_path_allocates_and_the_next_success_does_not() {
    // The documented exception: a failed update writes the thread-local message (allocates);
    // a successful update afterwards neither reads nor writes it.
    let text = scenario("mass", "kind = \"hybrid\"\nduty = 0.6", 1.0);
    let h = handle(&text);
    let mut c = impadm_ffi::impadm_mass_command {
        kind: impadm_ffi::impadm_command_kind::IMPADM_COMMAND_EFFORT,
        effort: 0.0,
        setpoint: 0.0,
        setpoint_rate: 0.0,
        weight: 0.0,
    };
    let null = std::ptr::null();
    // SAFETY (all): a live handle, valid pointers.
    let bad = allocation_counter::measure(|| {
        let s = unsafe { impadm_ffi::impadm_mass_update(h, 0.0, f64::NAN, 0.0, 0.0, null, &mut c) };
        assert_eq!(s, impadm_ffi::IMPADM_ERROR_NON_FINITE_INPUT);
    });
    assert!(bad.count_total > 0, "{bad:?}");
    let good = allocation_counter::measure(|| {
        let s = unsafe { impadm_ffi::impadm_mass_update(h, 0.0, 0.0, 0.0, 0.0, null, &mut c) };
        assert_eq!(s, impadm_ffi::IMPADM_OK);
    });
    assert_eq!(good.count_total, 0, "{good:?}");
    assert!(common::last_error().contains("x = NaN"));
    // SAFETY: the live handle, freed once.
    unsafe { impadm_controller_free(h) };
}

/// The task-space controller (7 joints) through `impadm_task_update`, for every controller and
/// policy of an arm scenario, unguarded and with every guard on (a NaN wrench at sample 5000, a
/// stale one at 12 000, both recovered): no allocation in 20 000 updates, the servo, the
/// queries and a reset.
#[test]
fn task_updates_through_the_c_abi_do_not_allocate() {
    use common::task::{blank_command, example_params, state_of, synthetic_state, task};
    let params = example_params();
    for guards in [false, true] {
        for (label, controller) in controllers("arm") {
            let mut text = scenario("arm", &controller, SAMPLES as f64 * 1e-3);
            if guards {
                text.push_str(common::ALL_GUARDS);
            }
            let h = task(&text, &params);
            let mut sum = 0.0;
            let mut switches = 0;
            let mut a = impadm_ffi::impadm_guard_activity::default();
            let info = allocation_counter::measure(|| {
                let mut last = impadm_ffi::impadm_phase::IMPADM_PHASE_IMPEDANCE;
                for k in 0..SAMPLES {
                    let t = k as f64 * 1e-3;
                    let (s, w) = synthetic_state(k);
                    let state = state_of(&s);
                    let mut w: [f64; 6] = w.into();
                    let mut force_time = t;
                    if guards && k == 5000 {
                        w[0] = f64::NAN;
                    }
                    if guards && k == 12_000 {
                        force_time = t - 0.02;
                    }
                    let mut c = blank_command();
                    let (mut duty, mut phase) = (0.0, last);
                    let mut tau = [0.0; 7];
                    let bias: [f64; 7] = (s.coriolis + s.gravity).into();
                    // SAFETY: a live handle, valid pointers.
                    unsafe {
                        let st = impadm_ffi::impadm_task_update_stamped(
                            h,
                            t,
                            &state,
                            w.as_ptr(),
                            force_time,
                            std::ptr::null(),
                            &mut c,
                        );
                        assert_eq!(st, impadm_ffi::IMPADM_OK, "{label} {k}");
                        let st = impadm_ffi::impadm_task_servo_torque(
                            h,
                            &c,
                            0.0,
                            state.q.as_ptr(),
                            state.dq.as_ptr(),
                            bias.as_ptr(),
                            tau.as_mut_ptr(),
                        );
                        assert_eq!(st, impadm_ffi::IMPADM_OK, "{label} {k}");
                        impadm_ffi::impadm_task_controller_duty(h, &mut duty);
                        impadm_ffi::impadm_task_controller_phase(h, &mut phase);
                    }
                    switches += usize::from(phase != last);
                    last = phase;
                    sum += tau.iter().sum::<f64>() + duty;
                }
                // SAFETY: the live handle.
                unsafe {
                    impadm_ffi::impadm_task_controller_guard_activity(h, &mut a);
                    assert_eq!(
                        impadm_ffi::impadm_task_controller_reset(h),
                        impadm_ffi::IMPADM_OK
                    );
                }
            });
            // SAFETY: the live handle, freed once.
            unsafe { impadm_ffi::impadm_task_controller_free(h) };
            assert_eq!(info.count_total, 0, "{label}: {info:?}");
            assert!(sum.is_finite(), "{label}");
            if label.ends_with("hybrid n=0.6") {
                assert!(switches >= SAMPLES / 20, "{label}: {switches} switches");
            }
            if guards {
                assert_eq!((a.faults, a.recoveries), (2, 2), "{label}: {a:?}");
            }
            eprintln!(
                "{label} (task, 7 joints, guards {guards}): no allocation in {SAMPLES} updates"
            );
        }
    }
}
