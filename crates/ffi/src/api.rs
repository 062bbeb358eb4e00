//! The exported functions. Each is a thin shim: check the pointers, read the arguments, call the
//! safe code of `handle.rs` (which calls the core), write the result, all inside
//! [`guard`](crate::error::guard), so no panic crosses into C.

use crate::error::{
    Failure, IMPADM_ERROR_INVALID_PARAMETER, IMPADM_ERROR_INVALID_UTF8,
    IMPADM_ERROR_NO_SAFE_COMMAND, IMPADM_ERROR_NON_FINITE_INPUT, IMPADM_ERROR_WRONG_PLANT,
    copy_last_error, guard, impadm_status,
};
use crate::handle::{ArmController, Handle, MassController};
use crate::{
    impadm_arm_command, impadm_command_kind, impadm_controller, impadm_fault_kind,
    impadm_guard_activity, impadm_mass_command, impadm_mass_params, impadm_phase, impadm_plant,
    impadm_ref1, impadm_safety_fault, impadm_safety_params,
};
use impadm::arm::{ArmKinematics, ArmSetpoint, ArmTarget};
use impadm::control::{ControllerKind, ControllerSpec, Phase};
use impadm::mass::{MassKinematics, MassSetpoint, MassSetup, ServoGains};
use impadm::plant::Command;
use impadm::profile::{CommandProfile, Ref1};
use impadm::safety::{FaultKind, SafetyFault, SafetyParams};
use impadm::target::TargetImpedance;
use impadm::timing::Timing;
use nalgebra::Vector2;
use std::ffi::{CStr, c_char};

// ---------------------------------------------------------------------------------------------
// Pointer helpers: the only places that dereference the caller's pointers.

/// The handle behind `h`.
///
/// # Safety
/// `h` is NULL or a live handle from an `impadm_*_new` call, used by no other thread now.
unsafe fn handle_mut<'a>(h: *mut impadm_controller) -> Result<&'a mut Handle, Failure> {
    // SAFETY: the caller's promise above; `as_mut` turns NULL into `None`.
    let c = unsafe { h.as_mut() }.ok_or_else(|| Failure::null("the controller handle"))?;
    Ok(&mut c.0)
}

/// The handle behind `h`, shared.
///
/// # Safety
/// As [`handle_mut`].
unsafe fn handle_ref<'a>(h: *const impadm_controller) -> Result<&'a Handle, Failure> {
    // SAFETY: the caller's promise above; `as_ref` turns NULL into `None`.
    let c = unsafe { h.as_ref() }.ok_or_else(|| Failure::null("the controller handle"))?;
    Ok(&c.0)
}

/// Reads `*p`.
///
/// # Safety
/// `p` is NULL or points to a valid, aligned `T`.
pub(crate) unsafe fn read<T: Copy>(p: *const T, what: &str) -> Result<T, Failure> {
    // SAFETY: the caller's promise above; `as_ref` turns NULL into `None`.
    unsafe { p.as_ref() }
        .copied()
        .ok_or_else(|| Failure::null(what))
}

/// Reads `p[0], p[1]`.
///
/// # Safety
/// `p` is NULL or points to two valid, aligned doubles.
unsafe fn read2(p: *const f64, what: &str) -> Result<[f64; 2], Failure> {
    // SAFETY: the caller's promise above; `[f64; 2]` has the alignment of `f64`.
    unsafe { read(p.cast::<[f64; 2]>(), what) }
}

/// Writes `*p = value`.
///
/// # Safety
/// `p` is NULL or points to writable, aligned memory for a `T` (it need not be initialised).
pub(crate) unsafe fn write<T>(p: *mut T, value: T, what: &str) -> Result<(), Failure> {
    if p.is_null() {
        return Err(Failure::null(what));
    }
    // SAFETY: not NULL, and the caller's promise above; `write` does not read the old value.
    unsafe { p.write(value) };
    Ok(())
}

/// The optional reference behind `p` (NULL: the scenario's command profile).
///
/// # Safety
/// `p` is NULL or points to a valid `impadm_ref1`.
unsafe fn reference(p: *const impadm_ref1) -> Result<Option<Ref1>, Failure> {
    // SAFETY: the caller's promise above.
    let r = unsafe { p.as_ref() };
    Ok(r.map(|r| Ref1 {
        pos: r.pos,
        vel: r.vel,
        acc: r.acc,
    }))
}

/// A NUL-terminated UTF-8 string.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string that stays valid during the call.
pub(crate) unsafe fn string<'a>(p: *const c_char, what: &str) -> Result<&'a str, Failure> {
    if p.is_null() {
        return Err(Failure::null(what));
    }
    // SAFETY: not NULL, and the caller's promise above.
    let s = unsafe { CStr::from_ptr(p) };
    s.to_str()
        .map_err(|e| Failure::new(IMPADM_ERROR_INVALID_UTF8, format!("{what}: {e}")))
}

/// Moves a new handle to the caller.
///
/// # Safety
/// As [`write`] for `out`.
unsafe fn hand_out(out: *mut *mut impadm_controller, h: Handle) -> Result<(), Failure> {
    if out.is_null() {
        return Err(Failure::null("out"));
    }
    let raw = Box::into_raw(Box::new(impadm_controller(h)));
    // SAFETY: `out` is not NULL and, by the caller's promise, writable.
    unsafe { out.write(raw) };
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Checks.

/// `Ok` if every value is finite (the error path names the first that is not).
#[inline]
pub(crate) fn finite(values: &[f64], names: &'static [&'static str]) -> Result<(), Failure> {
    if values.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    Err(non_finite(values, names))
}

#[cold]
fn non_finite(values: &[f64], names: &'static [&'static str]) -> Failure {
    let (i, v) = values
        .iter()
        .enumerate()
        .find(|(_, v)| !v.is_finite())
        .map_or((0, f64::NAN), |(i, v)| (i, *v));
    Failure::new(
        IMPADM_ERROR_NON_FINITE_INPUT,
        format!(
            "{} = {v} is not finite; the controller was not updated",
            names.get(i).copied().unwrap_or("an input")
        ),
    )
}

#[inline]
fn reference_finite(r: &Option<Ref1>) -> Result<(), Failure> {
    match r {
        None => Ok(()),
        Some(r) => finite(
            &[r.pos, r.vel, r.acc],
            &["reference.pos", "reference.vel", "reference.acc"],
        ),
    }
}

#[cold]
fn wrong_plant(call: &str, is: &str) -> Failure {
    Failure::new(
        IMPADM_ERROR_WRONG_PLANT,
        format!("{call} was given a handle that controls the {is}"),
    )
}

fn mass_of<'a>(h: &'a mut Handle, call: &str) -> Result<&'a mut MassController, Failure> {
    match h {
        Handle::Mass(c) => Ok(c),
        Handle::Arm(_) => Err(wrong_plant(call, "arm")),
    }
}

fn arm_of<'a>(h: &'a mut Handle, call: &str) -> Result<&'a mut ArmController, Failure> {
    match h {
        Handle::Arm(c) => Ok(c),
        Handle::Mass(_) => Err(wrong_plant(call, "1-DOF mass")),
    }
}

// ---------------------------------------------------------------------------------------------
// Errors.

/// Copies the message of the last failed call on this thread into `buf` (at most `len − 1`
/// bytes, then a NUL; nothing when `buf` is NULL or `len` is 0) and returns the message's full
/// length in bytes without the NUL, so a return value `>= len` means it was truncated. Calls that
/// succeed do not change the message; it is empty before the first failure. UTF-8.
///
/// # Safety
/// `buf` is NULL or points to `len` writable bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_last_error_message(buf: *mut c_char, len: usize) -> usize {
    std::panic::catch_unwind(|| {
        if buf.is_null() || len == 0 {
            return copy_last_error(None);
        }
        // SAFETY: not NULL and, by the caller's promise, `len` writable bytes.
        let out = unsafe { std::slice::from_raw_parts_mut(buf.cast::<u8>(), len) };
        copy_last_error(Some(out))
    })
    .unwrap_or(0)
}

/// The name of a status code (`"IMPADM_OK"`, …), or `"unknown status"`: a static string.
#[unsafe(no_mangle)]
pub extern "C" fn impadm_status_name(status: i32) -> *const c_char {
    let s: &'static CStr = match status {
        0 => c"IMPADM_OK",
        1 => c"IMPADM_ERROR_NULL_POINTER",
        2 => c"IMPADM_ERROR_INVALID_UTF8",
        3 => c"IMPADM_ERROR_SCENARIO",
        4 => c"IMPADM_ERROR_NO_SUCH_RUN",
        5 => c"IMPADM_ERROR_INVALID_PARAMETER",
        6 => c"IMPADM_ERROR_WRONG_PLANT",
        7 => c"IMPADM_ERROR_NON_FINITE_INPUT",
        8 => c"IMPADM_ERROR_UNREACHABLE",
        9 => c"IMPADM_ERROR_SINGULAR",
        10 => c"IMPADM_ERROR_PANIC",
        11 => c"IMPADM_ERROR_NO_SAFE_COMMAND",
        _ => c"unknown status",
    };
    s.as_ptr()
}

// ---------------------------------------------------------------------------------------------
// Creation and lifetime.

/// Creates the controller of one run of a scenario (TOML text, docs/SCENARIO.md): any
/// controller and duty policy, either plant. `run_name` picks a `[[runs]]` entry by name; NULL
/// takes the first run. Files the scenario names (`map`, `weights`) are relative to the current
/// working directory (write absolute paths to be independent of it). On success `*out` holds a
/// new handle; on failure `*out` is unchanged.
///
/// # Safety
/// `toml_text` (and `run_name` unless NULL) are NUL-terminated strings; `out` points to writable
/// memory for a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_new_from_scenario(
    toml_text: *const c_char,
    run_name: *const c_char,
    out: *mut *mut impadm_controller,
) -> impadm_status {
    guard(|| {
        // SAFETY (all three calls): the caller's promise above.
        let text = unsafe { string(toml_text, "toml_text") }?;
        let run = if run_name.is_null() {
            None
        } else {
            Some(unsafe { string(run_name, "run_name") }?)
        };
        let h = Handle::from_scenario(text, run)?;
        unsafe { hand_out(out, h) }
    })
}

/// As `impadm_controller_new_from_scenario`, from a scenario file (UTF-8 path): files it names
/// are relative to the file's folder, as `impadm simulate` reads them.
///
/// # Safety
/// `path` (and `run_name` unless NULL) are NUL-terminated strings; `out` points to writable
/// memory for a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_new_from_scenario_file(
    path: *const c_char,
    run_name: *const c_char,
    out: *mut *mut impadm_controller,
) -> impadm_status {
    guard(|| {
        // SAFETY (all three calls): the caller's promise above.
        let path = unsafe { string(path, "path") }?;
        let run = if run_name.is_null() {
            None
        } else {
            Some(unsafe { string(run_name, "run_name") }?)
        };
        let h = Handle::from_scenario_file(path, run)?;
        unsafe { hand_out(out, h) }
    })
}

/// Fills `*out` with the thesis's nominal 1-DOF parameters (MODEL §4).
///
/// # Safety
/// `out` points to writable memory for an `impadm_mass_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_mass_params_nominal(out: *mut impadm_mass_params) -> impadm_status {
    guard(|| {
        let s = MassSetup::nominal(0.0);
        let p = impadm_mass_params {
            model_mass: s.model_mass,
            target_inertia: s.target.inertia,
            target_damping: s.target.damping,
            target_stiffness: s.target.stiffness,
            servo_kp: s.servo.kp,
            servo_kv: s.servo.kv,
            sample_period: s.sim.timing.sample_period,
            switching_period: s.sim.timing.switching_period(),
            command_step: 0.5,
        };
        // SAFETY: the caller's promise above.
        unsafe { write(out, p, "out") }
    })
}

/// The 1-DOF setup `p` describes (the true plant's parameters do not enter a controller).
fn mass_setup(p: &impadm_mass_params) -> Result<MassSetup, Failure> {
    let param = |e: impadm::ParamError| Failure::new(IMPADM_ERROR_INVALID_PARAMETER, e.to_string());
    finite(&[p.command_step], &["impadm_mass_params.command_step"])
        .map_err(|f| Failure::new(IMPADM_ERROR_INVALID_PARAMETER, f.message))?;
    let mut s = MassSetup::nominal(0.0);
    s.model_mass = p.model_mass;
    s.target = TargetImpedance {
        inertia: p.target_inertia,
        damping: p.target_damping,
        stiffness: p.target_stiffness,
    };
    s.servo = ServoGains {
        kp: p.servo_kp,
        kv: p.servo_kv,
    };
    s.sim.timing = Timing::new(
        p.sample_period,
        Timing::NOMINAL.substeps,
        p.switching_period,
    )
    .map_err(param)?;
    // No sensor model: the controller reads the user's force as given.
    s.sim.sensor = impadm::sensor::SensorParams::IDEAL;
    s.command = CommandProfile::step(p.command_step);
    Ok(s)
}

/// # Safety
/// `params` points to a valid `impadm_mass_params`; `out` to writable memory for a pointer.
unsafe fn mass_new(
    params: *const impadm_mass_params,
    kind: ControllerKind,
    out: *mut *mut impadm_controller,
) -> Result<(), Failure> {
    // SAFETY: the caller's promise above.
    let p = unsafe { read(params, "params") }?;
    let setup = mass_setup(&p)?;
    let h = Handle::Mass(MassController::new(&setup, &ControllerSpec::from(kind))?);
    // SAFETY: the caller's promise above.
    unsafe { hand_out(out, h) }
}

/// Creates a 1-DOF hybrid controller with a fixed duty cycle `duty ∈ [0, 1]` (the admittance
/// share of each switching period, quantised to whole samples).
///
/// # Safety
/// `params` points to a valid `impadm_mass_params`; `out` to writable memory for a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_mass_hybrid_new(
    params: *const impadm_mass_params,
    duty: f64,
    out: *mut *mut impadm_controller,
) -> impadm_status {
    // SAFETY: the caller's promise above; the duty's range is checked by the core.
    guard(|| unsafe { mass_new(params, ControllerKind::Hybrid { duty }, out) })
}

/// Creates a 1-DOF pure impedance controller.
///
/// # Safety
/// As `impadm_mass_hybrid_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_mass_impedance_new(
    params: *const impadm_mass_params,
    out: *mut *mut impadm_controller,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe { mass_new(params, ControllerKind::Impedance, out) })
}

/// Creates a 1-DOF pure admittance controller.
///
/// # Safety
/// As `impadm_mass_hybrid_new`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_mass_admittance_new(
    params: *const impadm_mass_params,
    out: *mut *mut impadm_controller,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe { mass_new(params, ControllerKind::Admittance, out) })
}

/// Frees a handle (NULL is ignored). The handle must not be used afterwards.
///
/// # Safety
/// `h` is NULL or a live handle, freed once.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_free(h: *mut impadm_controller) {
    if h.is_null() {
        return;
    }
    // SAFETY: a live handle from `Box::into_raw` in `hand_out`, freed once (the caller's
    // promise). Dropping it cannot panic (plain data, vectors and a box); catch it anyway.
    let boxed = unsafe { Box::from_raw(h) };
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || drop(boxed)));
}

/// Returns the controller to its state before the first update (the policy's estimates too; the
/// safety layer's fault, filter, limiter and counters; a retarget in progress completes at once).
///
/// # Safety
/// `h` is a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_reset(h: *mut impadm_controller) -> impadm_status {
    guard(|| {
        // SAFETY: the caller's promise above.
        unsafe { handle_mut(h) }?.reset();
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Queries.

/// The plant the handle controls.
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_plant`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_plant(
    h: *const impadm_controller,
    out: *mut impadm_plant,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let p = match unsafe { handle_ref(h) }? {
            Handle::Mass(_) => impadm_plant::IMPADM_PLANT_MASS,
            Handle::Arm(_) => impadm_plant::IMPADM_PLANT_ARM,
        };
        unsafe { write(out, p, "out") }
    })
}

/// The duty cycle in effect at the last update (quantised; 0 for impedance, 1 for admittance).
///
/// # Safety
/// `h` is a live handle; `out` points to a writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_duty(
    h: *const impadm_controller,
    out: *mut f64,
) -> impadm_status {
    // SAFETY (both): the caller's promise above.
    guard(|| unsafe { write(out, handle_ref(h)?.duty(), "out") })
}

/// The phase of the last update (impedance before the first).
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_phase`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_phase(
    h: *const impadm_controller,
    out: *mut impadm_phase,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let p = match unsafe { handle_ref(h) }?.phase() {
            Phase::Impedance => impadm_phase::IMPADM_PHASE_IMPEDANCE,
            Phase::Admittance => impadm_phase::IMPADM_PHASE_ADMITTANCE,
        };
        unsafe { write(out, p, "out") }
    })
}

/// The sample period `T` the controller was built for (s): call `update` every `T`.
///
/// # Safety
/// `h` is a live handle; `out` points to a writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_sample_period(
    h: *const impadm_controller,
    out: *mut f64,
) -> impadm_status {
    // SAFETY (both): the caller's promise above.
    guard(|| unsafe { write(out, handle_ref(h)?.timing().sample_period, "out") })
}

/// The switching period `δ` (s), a whole multiple of `T`.
///
/// # Safety
/// `h` is a live handle; `out` points to a writable double.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_switching_period(
    h: *const impadm_controller,
    out: *mut f64,
) -> impadm_status {
    // SAFETY (both): the caller's promise above.
    guard(|| unsafe { write(out, handle_ref(h)?.timing().switching_period(), "out") })
}

/// The command a NULL reference stands for at time `t`: the scenario's `[command]` profile (or
/// the parameters' step).
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_ref1`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_command(
    h: *const impadm_controller,
    t: f64,
    out: *mut impadm_ref1,
) -> impadm_status {
    guard(|| {
        finite(&[t], &["t"])?;
        // SAFETY (both): the caller's promise above.
        let r = unsafe { handle_ref(h) }?.command_at(t);
        let r = impadm_ref1 {
            pos: r.pos,
            vel: r.vel,
            acc: r.acc,
        };
        unsafe { write(out, r, "out") }
    })
}

// ---------------------------------------------------------------------------------------------
// Update and the drive's servo.

/// One 1-DOF sample: time `t` (s), measured position `x` (m) and velocity `v` (m/s) from the
/// contact point, the measured contact force on the robot `force` (N; `−k_e x` against a
/// spring at rest at the contact point), and the command `reference` (NULL: the
/// scenario's command at `t`). Writes the command to `*out`. Call it every sample period; it does
/// not allocate, lock or make a system call on success (docs/C_API.md). With no safety guard on,
/// a non-finite input is `IMPADM_ERROR_NON_FINITE_INPUT` and the controller is unchanged; with a
/// guard on (`impadm_controller_set_safety`, a scenario's `[safety]`) a non-finite measurement or
/// reference latches a fault instead, the fallback's command is written and the status is
/// `IMPADM_OK` (`t` must still be finite). The force is taken as measured at `t`
/// (`impadm_mass_update_stamped` says when it was).
///
/// # Safety
/// `h` is a live handle; `reference` is NULL or points to an `impadm_ref1`; `out` points to
/// writable memory for an `impadm_mass_command`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_mass_update(
    h: *mut impadm_controller,
    t: f64,
    x: f64,
    v: f64,
    force: f64,
    reference: *const impadm_ref1,
    out: *mut impadm_mass_command,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe { mass_update(h, t, x, v, force, t, reference, out, "impadm_mass_update") })
}

/// As `impadm_mass_update`, with the time `force_time` (s, the clock of `t`) at which `force`
/// was measured: with `stale_after` set, a force older than that (`t − force_time >
/// stale_after`, or a NaN stamp) latches an `IMPADM_FAULT_STALE` fault and the fallback holds
/// the last good force. Without the stale guard the stamp is only checked finite (guards off).
///
/// # Safety
/// As `impadm_mass_update`.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)] // the C signature: plain doubles, no struct to fill
pub unsafe extern "C" fn impadm_mass_update_stamped(
    h: *mut impadm_controller,
    t: f64,
    x: f64,
    v: f64,
    force: f64,
    force_time: f64,
    reference: *const impadm_ref1,
    out: *mut impadm_mass_command,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe {
        mass_update(
            h,
            t,
            x,
            v,
            force,
            force_time,
            reference,
            out,
            "impadm_mass_update_stamped",
        )
    })
}

/// The body of the 1-DOF updates.
///
/// # Safety
/// As `impadm_mass_update`.
#[inline]
#[allow(clippy::too_many_arguments)]
unsafe fn mass_update(
    h: *mut impadm_controller,
    t: f64,
    x: f64,
    v: f64,
    force: f64,
    force_time: f64,
    reference: *const impadm_ref1,
    out: *mut impadm_mass_command,
    call: &str,
) -> Result<(), Failure> {
    // SAFETY (every block): the caller's promise above.
    let c = mass_of(unsafe { handle_mut(h) }?, call)?;
    let r = unsafe { self::reference(reference) }?;
    if out.is_null() {
        return Err(Failure::null("out"));
    }
    if c.safe.guards_on() {
        // The guard checks the measurements; the clock must be a number.
        finite(&[t], &["t"])?;
    } else {
        finite(
            &[t, x, v, force, force_time],
            &["t", "x", "v", "force", "force_time"],
        )?;
        reference_finite(&r)?;
    }
    let cmd = match c.update(t, MassKinematics { x, v }, force, force_time, r)? {
        Command::Effort(f) => impadm_mass_command {
            kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
            effort: f,
            setpoint: 0.0,
            setpoint_rate: 0.0,
            weight: 0.0,
        },
        Command::Setpoint(sp) => impadm_mass_command {
            kind: impadm_command_kind::IMPADM_COMMAND_SETPOINT,
            effort: 0.0,
            setpoint: sp.x,
            setpoint_rate: sp.v,
            weight: 1.0,
        },
        Command::Blend {
            effort,
            setpoint,
            weight,
        } => impadm_mass_command {
            kind: impadm_command_kind::IMPADM_COMMAND_BLEND,
            effort,
            setpoint: setpoint.x,
            setpoint_rate: setpoint.v,
            weight,
        },
    };
    if c.safe.guards_on() {
        no_safe_command(
            &[cmd.effort, cmd.setpoint, cmd.setpoint_rate, cmd.weight],
            t,
        )?;
    }
    unsafe { write(out, cmd, "out") }
}

/// With a guard on, a command that is not finite (the fallback's too) is not sent.
#[inline]
pub(crate) fn no_safe_command(values: &[f64], t: f64) -> Result<(), Failure> {
    if values.iter().all(|v| v.is_finite()) {
        return Ok(());
    }
    Err(no_safe_command_failure(t))
}

#[cold]
fn no_safe_command_failure(t: f64) -> Failure {
    Failure::new(
        IMPADM_ERROR_NO_SAFE_COMMAND,
        format!(
            "at t = {t} s neither the controller nor the safety layer's fallback gave a finite \
             command (a singular configuration?); nothing was written: stop the drive"
        ),
    )
}

/// One arm sample: time `t` (s), joint angles `q[2]` (rad), joint rates `qdot[2]` (rad/s), the
/// measured contact force on the end effector `force[2]` (N, base frame), and the command
/// `reference` along the wall's normal from the contact point (NULL: the scenario's command at
/// `t`). Writes the joint command to `*out`. As `impadm_mass_update` otherwise; with no safety
/// guard on, an admittance set-point outside the workspace or at a singularity is
/// `IMPADM_ERROR_UNREACHABLE` or `IMPADM_ERROR_SINGULAR`; with a guard on it latches an
/// `IMPADM_FAULT_CONTROL` fault and the fallback's command is written (`IMPADM_OK`).
///
/// # Safety
/// `h` is a live handle; `q`, `qdot`, `force` each point to two doubles; `reference` is NULL or
/// points to an `impadm_ref1`; `out` points to writable memory for an `impadm_arm_command`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_arm_update(
    h: *mut impadm_controller,
    t: f64,
    q: *const f64,
    qdot: *const f64,
    force: *const f64,
    reference: *const impadm_ref1,
    out: *mut impadm_arm_command,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe {
        arm_update(
            h,
            t,
            q,
            qdot,
            force,
            None,
            reference,
            out,
            "impadm_arm_update",
        )
    })
}

/// As `impadm_arm_update`, with the time `force_time` (s, the clock of `t`) at which `force` was
/// measured (see `impadm_mass_update_stamped`).
///
/// # Safety
/// As `impadm_arm_update`.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)] // the C signature
pub unsafe extern "C" fn impadm_arm_update_stamped(
    h: *mut impadm_controller,
    t: f64,
    q: *const f64,
    qdot: *const f64,
    force: *const f64,
    force_time: f64,
    reference: *const impadm_ref1,
    out: *mut impadm_arm_command,
) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe {
        arm_update(
            h,
            t,
            q,
            qdot,
            force,
            Some(force_time),
            reference,
            out,
            "impadm_arm_update_stamped",
        )
    })
}

/// The body of the arm updates (`force_time` `None`: measured at `t`).
///
/// # Safety
/// As `impadm_arm_update`.
#[inline]
#[allow(clippy::too_many_arguments)]
unsafe fn arm_update(
    h: *mut impadm_controller,
    t: f64,
    q: *const f64,
    qdot: *const f64,
    force: *const f64,
    force_time: Option<f64>,
    reference: *const impadm_ref1,
    out: *mut impadm_arm_command,
    call: &str,
) -> Result<(), Failure> {
    // SAFETY (every block): the caller's promise above.
    let c = arm_of(unsafe { handle_mut(h) }?, call)?;
    let q = unsafe { read2(q, "q") }?;
    let qd = unsafe { read2(qdot, "qdot") }?;
    let f = unsafe { read2(force, "force") }?;
    let r = unsafe { self::reference(reference) }?;
    if out.is_null() {
        return Err(Failure::null("out"));
    }
    let force_time = force_time.unwrap_or(t);
    if c.safe.guards_on() {
        finite(&[t], &["t"])?;
    } else {
        finite(
            &[t, q[0], q[1], qd[0], qd[1], f[0], f[1], force_time],
            &[
                "t",
                "q[0]",
                "q[1]",
                "qdot[0]",
                "qdot[1]",
                "force[0]",
                "force[1]",
                "force_time",
            ],
        )?;
        reference_finite(&r)?;
    }
    let kin = ArmKinematics {
        q: Vector2::from(q),
        q_dot: Vector2::from(qd),
    };
    let cmd = match c.update(t, kin, Vector2::from(f), force_time, r)? {
        Command::Effort(tau) => impadm_arm_command {
            kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
            effort: [tau[0], tau[1]],
            setpoint: [0.0; 2],
            setpoint_rate: [0.0; 2],
            weight: 0.0,
        },
        Command::Setpoint(sp) => impadm_arm_command {
            kind: impadm_command_kind::IMPADM_COMMAND_SETPOINT,
            effort: [0.0; 2],
            setpoint: [sp.q[0], sp.q[1]],
            setpoint_rate: [sp.q_dot[0], sp.q_dot[1]],
            weight: 1.0,
        },
        Command::Blend {
            effort,
            setpoint,
            weight,
        } => impadm_arm_command {
            kind: impadm_command_kind::IMPADM_COMMAND_BLEND,
            effort: [effort[0], effort[1]],
            setpoint: [setpoint.q[0], setpoint.q[1]],
            setpoint_rate: [setpoint.q_dot[0], setpoint.q_dot[1]],
            weight,
        },
    };
    if c.safe.guards_on() {
        let (e, sp, r) = (cmd.effort, cmd.setpoint, cmd.setpoint_rate);
        no_safe_command(&[e[0], e[1], sp[0], sp[1], r[0], r[1], cmd.weight], t)?;
    }
    unsafe { write(out, cmd, "out") }
}

/// The drive's position servo of the 1-DOF plant (eq 2.6), as the simulator runs it: the force
/// `k_p (x_d + ẋ_d (t − t_k) − x) − k_v ẋ` at time `t` and state `(x, v)` for the set-point
/// `(setpoint, setpoint_rate)` issued at `t_k`. For a drive without a servo of its own, to be
/// run at the drive's rate between samples.
///
/// # Safety
/// `h` is a live handle; `force_out` points to a writable double.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)] // the C signature: plain doubles, no struct to fill
pub unsafe extern "C" fn impadm_mass_servo_force(
    h: *mut impadm_controller,
    t: f64,
    t_k: f64,
    x: f64,
    v: f64,
    setpoint: f64,
    setpoint_rate: f64,
    force_out: *mut f64,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let c = mass_of(unsafe { handle_mut(h) }?, "impadm_mass_servo_force")?;
        finite(
            &[t, t_k, x, v, setpoint, setpoint_rate],
            &["t", "t_k", "x", "v", "setpoint", "setpoint_rate"],
        )?;
        let sp = MassSetpoint {
            x: setpoint,
            v: setpoint_rate,
        };
        let f = c.servo(t, t_k, MassKinematics { x, v }, sp);
        unsafe { write(force_out, f, "force_out") }
    })
}

/// The arm drive's joint servo (eq 3.16, with the model's Coriolis and gravity compensation), as
/// the simulator runs it: the torques at time `t` and joint state `(q, qdot)` for the set-point
/// `(setpoint, setpoint_rate)` issued at `t_k`, into `torque_out[2]`.
///
/// # Safety
/// `h` is a live handle; `q`, `qdot`, `setpoint`, `setpoint_rate` each point to two doubles;
/// `torque_out` to two writable doubles.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments)] // the C signature
pub unsafe extern "C" fn impadm_arm_servo_torque(
    h: *mut impadm_controller,
    t: f64,
    t_k: f64,
    q: *const f64,
    qdot: *const f64,
    setpoint: *const f64,
    setpoint_rate: *const f64,
    torque_out: *mut f64,
) -> impadm_status {
    guard(|| {
        // SAFETY (every block): the caller's promise above.
        let c = arm_of(unsafe { handle_mut(h) }?, "impadm_arm_servo_torque")?;
        let q = unsafe { read2(q, "q") }?;
        let qd = unsafe { read2(qdot, "qdot") }?;
        let sq = unsafe { read2(setpoint, "setpoint") }?;
        let sqd = unsafe { read2(setpoint_rate, "setpoint_rate") }?;
        finite(
            &[
                t, t_k, q[0], q[1], qd[0], qd[1], sq[0], sq[1], sqd[0], sqd[1],
            ],
            &[
                "t",
                "t_k",
                "q[0]",
                "q[1]",
                "qdot[0]",
                "qdot[1]",
                "setpoint[0]",
                "setpoint[1]",
                "setpoint_rate[0]",
                "setpoint_rate[1]",
            ],
        )?;
        let kin = ArmKinematics {
            q: Vector2::from(q),
            q_dot: Vector2::from(qd),
        };
        let sp = ArmSetpoint {
            q: Vector2::from(sq),
            q_dot: Vector2::from(sqd),
        };
        let tau = c.servo(t, t_k, kin, sp);
        unsafe { write(torque_out.cast::<[f64; 2]>(), tau, "torque_out") }
    })
}

// ---------------------------------------------------------------------------------------------
// The safety layer.

/// The C struct's 0 = off as the core's `None`.
fn opt(v: f64) -> Option<f64> {
    if v == 0.0 { None } else { Some(v) }
}

fn safety_from_c(p: &impadm_safety_params) -> SafetyParams {
    SafetyParams {
        effort_limit: opt(p.effort_limit),
        setpoint_velocity_limit: opt(p.setpoint_velocity_limit),
        setpoint_acceleration_limit: opt(p.setpoint_acceleration_limit),
        duty_step_limit: opt(p.duty_step_limit),
        stale_after: opt(p.stale_after),
        recover_after: opt(p.recover_after),
        force_filter: opt(p.force_filter),
        retarget_time: p.retarget_time,
    }
}

pub(crate) fn safety_to_c(p: &SafetyParams) -> impadm_safety_params {
    let z = |v: Option<f64>| v.unwrap_or(0.0);
    impadm_safety_params {
        effort_limit: z(p.effort_limit),
        setpoint_velocity_limit: z(p.setpoint_velocity_limit),
        setpoint_acceleration_limit: z(p.setpoint_acceleration_limit),
        duty_step_limit: z(p.duty_step_limit),
        stale_after: z(p.stale_after),
        recover_after: z(p.recover_after),
        force_filter: z(p.force_filter),
        retarget_time: p.retarget_time,
    }
}

/// Fills `*out` with every guard off (all limits 0) and `retarget_time` 0.1 s.
///
/// # Safety
/// `out` points to writable memory for an `impadm_safety_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_safety_params_off(out: *mut impadm_safety_params) -> impadm_status {
    // SAFETY: the caller's promise above.
    guard(|| unsafe { write(out, safety_to_c(&SafetyParams::OFF), "out") })
}

/// Replaces the handle's guards with `*params` (0 = off): the values are checked (an invalid one
/// is `IMPADM_ERROR_INVALID_PARAMETER`, the message naming `safety.<field>` and the value, and
/// the handle is unchanged), then the controller is rebuilt with them and reset (as
/// `impadm_controller_reset`: fault and counters cleared; a desired impedance set by a retarget
/// is kept). All limits 0 gives the unguarded controller's behaviour exactly. Not real-time
/// (it allocates): call it before the loop or while the robot is stopped.
///
/// # Safety
/// `h` is a live handle; `params` points to a valid `impadm_safety_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_set_safety(
    h: *mut impadm_controller,
    params: *const impadm_safety_params,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let h = unsafe { handle_mut(h) }?;
        let p = unsafe { read(params, "params") }?;
        h.set_safety(&safety_from_c(&p))
    })
}

/// The handle's guards (0 = off): a scenario's `[safety]` or the last
/// `impadm_controller_set_safety`.
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_safety_params`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_safety(
    h: *const impadm_controller,
    out: *mut impadm_safety_params,
) -> impadm_status {
    // SAFETY (both): the caller's promise above.
    guard(|| unsafe { write(out, safety_to_c(&handle_ref(h)?.safety()), "out") })
}

/// The latched fault: `active` 0 when none (then `kind` is `IMPADM_FAULT_NONE`), else what
/// tripped it and the sample time. While a fault is latched every update returns the fallback's
/// command (the impedance law on the last good measurements) with `IMPADM_OK`.
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_safety_fault`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_fault(
    h: *const impadm_controller,
    out: *mut impadm_safety_fault,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let f = unsafe { handle_ref(h) }?.fault();
        unsafe { write(out, fault_to_c(f), "out") }
    })
}

pub(crate) fn fault_to_c(f: Option<SafetyFault>) -> impadm_safety_fault {
    use impadm_fault_kind::*;
    let Some(f) = f else {
        return impadm_safety_fault {
            active: 0,
            kind: IMPADM_FAULT_NONE,
            time: 0.0,
            age: 0.0,
        };
    };
    let (kind, age) = match f.kind {
        FaultKind::Kinematics => (IMPADM_FAULT_KINEMATICS, 0.0),
        FaultKind::Force => (IMPADM_FAULT_FORCE, 0.0),
        FaultKind::Reference => (IMPADM_FAULT_REFERENCE, 0.0),
        FaultKind::Stale(age) => (IMPADM_FAULT_STALE, age),
        FaultKind::Control(_) => (IMPADM_FAULT_CONTROL, 0.0),
        FaultKind::Command => (IMPADM_FAULT_COMMAND, 0.0),
    };
    impadm_safety_fault {
        active: 1,
        kind,
        time: f.time,
        age,
    }
}

/// Clears a latched fault (nothing when none): from the next update the controller runs again,
/// reset so that it restarts from the measured state. Does not allocate.
///
/// # Safety
/// `h` is a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_clear_fault(h: *mut impadm_controller) -> impadm_status {
    guard(|| {
        // SAFETY: the caller's promise above.
        unsafe { handle_mut(h) }?.clear_fault();
        Ok(())
    })
}

/// How often each guard acted (samples saturated, rate-limited, commanded by the fallback; faults
/// latched and cleared) since the handle was created, reset or given new guards.
///
/// # Safety
/// `h` is a live handle; `out` points to writable memory for an `impadm_guard_activity`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_controller_guard_activity(
    h: *const impadm_controller,
    out: *mut impadm_guard_activity,
) -> impadm_status {
    guard(|| {
        // SAFETY (both): the caller's promise above.
        let a = unsafe { handle_ref(h) }?.activity();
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

/// Changes the 1-DOF desired impedance to `M_d = inertia` (kg), `D_d = damping` (N s/m),
/// `K_d = stiffness` (N/m) without a bump: from the next update the parameters move linearly
/// to the new ones over the guards' `retarget_time` (at once if 0), with or without guards on.
/// An invalid value (not finite and > 0) is `IMPADM_ERROR_INVALID_PARAMETER` naming
/// `target.<field>`, and nothing changes. Does not allocate on success.
///
/// # Safety
/// `h` is a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_mass_retarget(
    h: *mut impadm_controller,
    inertia: f64,
    damping: f64,
    stiffness: f64,
) -> impadm_status {
    guard(|| {
        // SAFETY: the caller's promise above.
        let c = mass_of(unsafe { handle_mut(h) }?, "impadm_mass_retarget")?;
        c.retarget(TargetImpedance {
            inertia,
            damping,
            stiffness,
        })
    })
}

/// Changes the arm's desired impedance without a bump, as `impadm_mass_retarget`: `normal[3]`
/// and `tangential[3]` are `{M_d, D_d, K_d}` along the wall's normal and its tangent. An invalid
/// value is `IMPADM_ERROR_INVALID_PARAMETER` naming `target.normal.<field>` or
/// `target.tangential.<field>`.
///
/// # Safety
/// `h` is a live handle; `normal` and `tangential` each point to three doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn impadm_arm_retarget(
    h: *mut impadm_controller,
    normal: *const f64,
    tangential: *const f64,
) -> impadm_status {
    guard(|| {
        // SAFETY (every block): the caller's promise above; `[f64; 3]` has `f64`'s alignment.
        let c = arm_of(unsafe { handle_mut(h) }?, "impadm_arm_retarget")?;
        let n = unsafe { read(normal.cast::<[f64; 3]>(), "normal") }?;
        let t = unsafe { read(tangential.cast::<[f64; 3]>(), "tangential") }?;
        let imp = |v: [f64; 3]| TargetImpedance {
            inertia: v[0],
            damping: v[1],
            stiffness: v[2],
        };
        c.retarget(ArmTarget {
            normal: imp(n),
            tangential: imp(t),
        })
    })
}
