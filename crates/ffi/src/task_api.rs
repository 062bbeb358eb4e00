//! The exported functions of the task-space controller (`impadm_task_*`): thin shims as in
//! `api.rs` (check the pointers, read the arguments, call `task.rs`, write the result), each
//! inside [`guard`], so no panic crosses into C.

use crate::api::{fault_to_c, read, string, write};
use crate::error::{Failure, guard, impadm_status};
use crate::task::{RawCommand, TaskHandle, default_params};
use crate::{
    IMPADM_MAX_JOINTS, impadm_command_kind, impadm_guard_activity, impadm_phase,
    impadm_robot_state, impadm_safety_fault, impadm_safety_params, impadm_task_command,
    impadm_task_controller, impadm_task_params,
};
use impadm::control::Phase;
use std::ffi::c_char;

// The servo reads a command's `kind` as the C `int` it is (an invalid value is refused).
const _: () = assert!(std::mem::size_of::<impadm_command_kind>() == 4);

/// The handle behind `h`.
///
/// # Safety
/// `h` is NULL or a live handle from `impadm_task_controller_new_*`, used by no other thread.
unsafe fn task_mut<'a>(h: *mut impadm_task_controller) -> Result<&'a mut TaskHandle, Failure> {
    // SAFETY: the caller's promise above; `as_mut` turns NULL into `None`.
    let c = unsafe { h.as_mut() }.ok_or_else(|| Failure::null("the task controller handle"))?;
    Ok(&mut c.0)
}

/// The handle behind `h`, shared.
///
/// # Safety
/// As [`task_mut`].
unsafe fn task_ref<'a>(h: *const impadm_task_controller) -> Result<&'a TaskHandle, Failure> {
    // SAFETY: the caller's promise above; `as_ref` turns NULL into `None`.
    let c = unsafe { h.as_ref() }.ok_or_else(|| Failure::null("the task controller handle"))?;
    Ok(&c.0)
}

/// `p[0..n]`.
///
/// # Safety
/// `p` is NULL or points to `n` valid, aligned doubles that stay valid during the call.
unsafe fn doubles<'a>(p: *const f64, n: usize, what: &str) -> Result<&'a [f64], Failure> {
    if p.is_null() {
        return Err(Failure::null(what));
    }
    // SAFETY: not NULL, and the caller's promise above.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// Moves a new handle to the caller.
///
/// # Safety
/// `out` is NULL or points to writable memory for a pointer.
unsafe fn hand_out(out: *mut *mut impadm_task_controller, h: TaskHandle) -> Result<(), Failure> {
    if out.is_null() {
        return Err(Failure::null("out"));
    }
    let raw = Box::into_raw(Box::new(impadm_task_controller(h)));
    // SAFETY: `out` is not NULL and, by the caller's promise, writable.
    unsafe { out.write(raw) };
    Ok(())
}

/// Fills `*out` with the defaults for an arm of `joints` joints (1 to `IMPADM_MAX_JOINTS`),
/// documented on each field of `impadm_task_params`: the identity frame at the origin, the first
/// `min(joints, 6)` task axes controlled (linear: `M_d` 1 kg, `K_d` 100 N/m, damping ratio 0.7;
/// angular: 0.05 kg m², 50 N m/rad, 0.9), the planar arm's servo (`K_p` 1e6, `K_v` 500 per
/// joint), posture at `q = 0` with `K_n` 25, `D_n` 10, `λ` 0.01, no rate limit, `μ` 0, features
/// along `x` and `y`. Entries past `joints` are 0. Set at least the frame, the contact point
/// and orientation, the posture's rest and the servo gains of your arm.
///
/// # Safety
/// `out` points to writable memory for an `impadm_task_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_params_default(
    joints: i32,
    out: *mut impadm_task_params,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe { write(out, default_params(joints)?, "out") })
}

/// Creates the task-space controller for an arm of `params->joints` joints from one run of an
/// **arm** scenario (TOML text): the run's controller kind and duty policy, its timing, its
/// `[command]` (the 1-D command a NULL reference stands for, along the frame's first axis from
/// the contact point) and its `[safety]`; the task (frame, axes, servo, posture, inverse
/// kinematics) from `*params`, checked (an invalid field is `IMPADM_ERROR_INVALID_PARAMETER`
/// naming `impadm_task_params.<field>` and the value). `run_name` NULL takes the first run; a
/// mass scenario's run is `IMPADM_ERROR_WRONG_PLANT`. On failure `*out` is unchanged.
///
/// # Safety
/// `toml_text` (and `run_name` unless NULL) are NUL-terminated strings; `params` points to a
/// valid `impadm_task_params`; `out` points to writable memory for a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_new_from_scenario(
    toml_text: *const c_char,
    run_name: *const c_char,
    params: *const impadm_task_params,
    out: *mut *mut impadm_task_controller,
) -> impadm_status {
    guard(|| {
        // SAFETY (every call): the caller's promise above.
        let text = unsafe { string(toml_text, "toml_text") }?;
        let run = if run_name.is_null() {
            None
        } else {
            Some(unsafe { string(run_name, "run_name") }?)
        };
        let p = unsafe { read(params, "params") }?;
        if out.is_null() {
            return Err(Failure::null("out"));
        }
        let h = TaskHandle::from_scenario(text, run, &p)?;
        unsafe { hand_out(out, h) }
    })
}

/// As `impadm_task_controller_new_from_scenario`, from a scenario file (UTF-8 path): files it
/// names are relative to the file's folder.
///
/// # Safety
/// `path` (and `run_name` unless NULL) are NUL-terminated strings; `params` points to a valid
/// `impadm_task_params`; `out` points to writable memory for a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_new_from_scenario_file(
    path: *const c_char,
    run_name: *const c_char,
    params: *const impadm_task_params,
    out: *mut *mut impadm_task_controller,
) -> impadm_status {
    guard(|| {
        // SAFETY (every call): the caller's promise above.
        let path = unsafe { string(path, "path") }?;
        let run = if run_name.is_null() {
            None
        } else {
            Some(unsafe { string(run_name, "run_name") }?)
        };
        let p = unsafe { read(params, "params") }?;
        if out.is_null() {
            return Err(Failure::null("out"));
        }
        let h = TaskHandle::from_scenario_file(path, run, &p)?;
        unsafe { hand_out(out, h) }
    })
}

/// Frees a task-space handle (NULL is ignored). The handle must not be used afterwards.
///
/// # Safety
/// `h` is NULL or a live handle, freed once.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_free(h: *mut impadm_task_controller) {
    if h.is_null() {
        return;
    }
    // SAFETY: a live handle from `Box::into_raw` in `hand_out`, freed once (the caller's
    // promise). Dropping it cannot panic; catch it anyway.
    let boxed = unsafe { Box::from_raw(h) };
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || drop(boxed)));
}

/// Returns the controller to its state before the first update (the policy's estimates, the
/// safety layer's fault, filter, limiter and counters too). Real-time: no allocation.
///
/// # Safety
/// `h` is a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_reset(
    h: *mut impadm_task_controller,
) -> impadm_status {
    guard(|| {
        // SAFETY: the caller's promise above.
        unsafe { task_mut(h) }?.reset();
        Ok(())
    })
}

/// The number of joints the handle was made for.
///
/// # Safety
/// `h` is a live handle; `out` points to a writable `int32_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_joints(
    h: *const impadm_task_controller,
    out: *mut i32,
) -> impadm_status {
    // SAFETY (both): the caller's promise above; at most 7 fits.
    guard(|| unsafe { write(out, task_ref(h)?.joints() as i32, "out") })
}

/// The duty cycle in effect at the last update (quantised; 0 for impedance, 1 for admittance).
///
/// # Safety
/// `h` is a live handle; `out` points to a writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_duty(
    h: *const impadm_task_controller,
    out: *mut f64,
) -> impadm_status {
    // SAFETY (both): the caller's promise above.
    guard(|| unsafe { write(out, task_ref(h)?.duty(), "out") })
}

/// The phase of the last update (impedance before the first).
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_phase`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_phase(
    h: *const impadm_task_controller,
    out: *mut impadm_phase,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let p = match unsafe { task_ref(h) }?.phase() {
            Phase::Impedance => impadm_phase::IMPADM_PHASE_IMPEDANCE,
            Phase::Admittance => impadm_phase::IMPADM_PHASE_ADMITTANCE,
        };
        unsafe { write(out, p, "out") }
    })
}

/// The sample period `T` (s) of the scenario's run: call the update every `T`.
///
/// # Safety
/// `h` is a live handle; `out` points to a writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_sample_period(
    h: *const impadm_task_controller,
    out: *mut f64,
) -> impadm_status {
    // SAFETY (both): the caller's promise above.
    guard(|| unsafe { write(out, task_ref(h)?.timing().sample_period, "out") })
}

/// The switching period `δ` (s), a whole multiple of `T`.
///
/// # Safety
/// `h` is a live handle; `out` points to a writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_switching_period(
    h: *const impadm_task_controller,
    out: *mut f64,
) -> impadm_status {
    // SAFETY (both): the caller's promise above.
    guard(|| unsafe { write(out, task_ref(h)?.timing().switching_period(), "out") })
}

/// One sample of the task-space controller: time `t` (s), what the robot provides
/// (`*state`, base frame, see `impadm_robot_state`), the measured wrench on the tool at the tool
/// point `wrench[6]` (base frame: force N, then torque N m; `M q̈ + c + g = τ + Jᵀ wrench`), and
/// the command `reference[3] = {x_0, ẋ_0, ẍ_0}` along the frame's first axis from the contact
/// point (NULL: the scenario's command at `t`). Writes the joint command to `*out`. Real-time
/// on success: no allocation, lock or system call. With no safety guard on, a non-finite input
/// is `IMPADM_ERROR_NON_FINITE_INPUT` naming it (`state.jacobian[9]`), the controller
/// unchanged, and a singular inverse kinematics (`ik_damping` 0) `IMPADM_ERROR_SINGULAR`; with a
/// guard on (the scenario's `[safety]`) both latch a fault instead, the fallback's command is
/// written and the status is `IMPADM_OK` (`t` must still be finite).
///
/// # Safety
/// `h` is a live handle; `state` points to an `impadm_robot_state`; `wrench` to six doubles;
/// `reference` is NULL or points to three doubles; `out` to writable memory for an
/// `impadm_task_command`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_update(
    h: *mut impadm_task_controller,
    t: f64,
    state: *const impadm_robot_state,
    wrench: *const f64,
    reference: *const f64,
    out: *mut impadm_task_command,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe { task_update(h, t, state, wrench, None, reference, out) })
}

/// As `impadm_task_update`, with the time `force_time` (s, the clock of `t`) at which the wrench
/// was measured: with `stale_after` set, an older one latches an `IMPADM_FAULT_STALE` fault.
///
/// # Safety
/// As `impadm_task_update`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_update_stamped(
    h: *mut impadm_task_controller,
    t: f64,
    state: *const impadm_robot_state,
    wrench: *const f64,
    force_time: f64,
    reference: *const f64,
    out: *mut impadm_task_command,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe { task_update(h, t, state, wrench, Some(force_time), reference, out) })
}

/// The body of the updates (`force_time` `None`: measured at `t`).
///
/// # Safety
/// As `impadm_task_update`.
#[inline]
unsafe fn task_update(
    h: *mut impadm_task_controller,
    t: f64,
    state: *const impadm_robot_state,
    wrench: *const f64,
    force_time: Option<f64>,
    reference: *const f64,
    out: *mut impadm_task_command,
) -> Result<(), Failure> {
    // SAFETY (every block): the caller's promise above; `[f64; N]` has `f64`'s alignment.
    let c = unsafe { task_mut(h) }?;
    let s = unsafe { state.as_ref() }.ok_or_else(|| Failure::null("state"))?;
    let w = unsafe { read(wrench.cast::<[f64; 6]>(), "wrench") }?;
    let r = if reference.is_null() {
        None
    } else {
        Some(unsafe { read(reference.cast::<[f64; 3]>(), "reference") }?)
    };
    if out.is_null() {
        return Err(Failure::null("out"));
    }
    let cmd = c.update(t, s, &w, force_time.unwrap_or(t), r)?;
    unsafe { write(out, cmd, "out") }
}

/// The drive's torque for the command `*cmd` (of this handle, `impadm_task_update`'s) at
/// `elapsed = t − t_k` seconds into the sample, for the measured `q[joints]`, `dq[joints]` and the
/// robot's `bias[joints] = c + g` (N m), into `torque_out[joints]`: the held `effort` of
/// `IMPADM_COMMAND_EFFORT`; the joint servo `K_p (q_d + q̇_d elapsed − q) − K_v q̇ + bias` of a
/// set-point (`impadm_task_params.kp`, `kv`: the servo the transfer inverts); for a blend
/// `(1 − weight) effort + weight servo`. For a drive that takes torques only, at its own rate
/// between samples. The inputs a kind uses must be finite (`IMPADM_ERROR_NON_FINITE_INPUT`);
/// an invalid `kind` is `IMPADM_ERROR_INVALID_PARAMETER`. Real-time.
///
/// # Safety
/// `h` is a live handle; `cmd` points to an `impadm_task_command`; `q`, `dq`, `bias` each to
/// `joints` doubles; `torque_out` to `joints` writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_servo_torque(
    h: *const impadm_task_controller,
    cmd: *const impadm_task_command,
    elapsed: f64,
    q: *const f64,
    dq: *const f64,
    bias: *const f64,
    torque_out: *mut f64,
) -> impadm_status {
    guard(|| {
        // SAFETY (every block): the caller's promise above. The command's fields are read one
        // by one through raw places, its `kind` as the `int` it is, so that an invalid
        // discriminant is an error and not undefined behaviour.
        let c = unsafe { task_ref(h) }?;
        if cmd.is_null() {
            return Err(Failure::null("cmd"));
        }
        let raw = unsafe {
            RawCommand {
                kind: std::ptr::addr_of!((*cmd).kind).cast::<i32>().read(),
                weight: std::ptr::addr_of!((*cmd).weight).read(),
                effort: std::ptr::addr_of!((*cmd).effort).read(),
                q: std::ptr::addr_of!((*cmd).q).read(),
                q_dot: std::ptr::addr_of!((*cmd).q_dot).read(),
            }
        };
        let n = c.joints();
        let q = unsafe { doubles(q, n, "q") }?;
        let dq = unsafe { doubles(dq, n, "dq") }?;
        let bias = unsafe { doubles(bias, n, "bias") }?;
        if torque_out.is_null() {
            return Err(Failure::null("torque_out"));
        }
        let tau: [f64; IMPADM_MAX_JOINTS] = c.servo(&raw, elapsed, q, dq, bias)?;
        // SAFETY: not NULL, and `joints` writable doubles by the caller's promise.
        let out = unsafe { std::slice::from_raw_parts_mut(torque_out, n) };
        out.copy_from_slice(&tau[..n]);
        Ok(())
    })
}

/// The safety layer's latched fault (as `impadm_controller_fault`): `active` 0 when none.
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_safety_fault`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_fault(
    h: *const impadm_task_controller,
    out: *mut impadm_safety_fault,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let f = unsafe { task_ref(h) }?.fault();
        unsafe { write(out, fault_to_c(f), "out") }
    })
}

/// Clears a latched fault (nothing when none): the controller restarts, reset, from the next
/// update. Does not allocate.
///
/// # Safety
/// `h` is a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_clear_fault(
    h: *mut impadm_task_controller,
) -> impadm_status {
    guard(|| {
        // SAFETY: the caller's promise above.
        unsafe { task_mut(h) }?.clear_fault();
        Ok(())
    })
}

/// How often each guard acted since creation or the last reset (as
/// `impadm_controller_guard_activity`).
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_guard_activity`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_guard_activity(
    h: *const impadm_task_controller,
    out: *mut impadm_guard_activity,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let a = unsafe { task_ref(h) }?.activity();
        let a = impadm_guard_activity {
            saturated: a.saturated,
            rate_limited: a.rate_limited,
            faults: a.faults,
            fallback: a.fallback,
            recoveries: a.recoveries,
        };
        unsafe { write(out, a, "out") }
    })
}

/// The guards in use: the scenario's `[safety]` (0 = off). Read-only for a task handle.
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_safety_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_task_controller_safety(
    h: *const impadm_task_controller,
    out: *mut impadm_safety_params,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let p = unsafe { task_ref(h) }?.safety();
        unsafe { write(out, crate::api::safety_to_c(&p), "out") }
    })
}
