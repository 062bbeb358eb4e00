//! The Rust side of a task-space handle (`impadm_task_controller`): the core's `NdofLaws<N>`
//! under the scenario's controller and duty policy inside the safety layer, for `N` = 1 to 7
//! joints, with the drive's servo, the task frame and the command a NULL reference stands for.
//! The semantics are those of the Python binding's `impadm.TaskController` (crates/py/src/task.rs):
//! the controller kind, policy, timing, command and `[safety]` from one run of an arm scenario,
//! the task from the caller's parameters. Safe code only; `task_api.rs` holds the shims.

use crate::api::{finite, no_safe_command};
use crate::error::{
    Failure, IMPADM_ERROR_INVALID_PARAMETER, IMPADM_ERROR_NON_FINITE_INPUT, IMPADM_ERROR_SCENARIO,
    IMPADM_ERROR_SINGULAR, IMPADM_ERROR_UNREACHABLE, IMPADM_ERROR_WRONG_PLANT,
};
use crate::handle::choose_run;
use crate::{
    IMPADM_MAX_JOINTS, impadm_command_kind, impadm_robot_state, impadm_task_command,
    impadm_task_params,
};
use impadm::ParamError;
use impadm::control::{AnyController, ControlError, Controller, Phase};
use impadm::error::FaultReason;
use impadm::ndof::{
    JointServo, JointSetpoint, NdofConfig, NdofIo, NdofLaws, Posture, RobotState, TaskFrame,
    TaskReference,
};
use impadm::plant::{Command, Input};
use impadm::profile::CommandProfile;
use impadm::safety::{GuardActivity, Guarded, SafetyFault, guarded};
use impadm::target::TargetImpedance;
use impadm::timing::Timing;
use impadm_scenario::Setup;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

/// The controller of `N` joints with what the C calls need besides.
pub(crate) struct TaskOf<const N: usize> {
    controller: Guarded<NdofLaws<N>, NdofIo<N>, AnyController<NdofLaws<N>, NdofIo<N>>>,
    servo: JointServo<N>,
    frame: TaskFrame,
    command: CommandProfile,
    timing: Timing,
}

/// What an `impadm_task_controller *` points to: one variant per number of joints (the sizes
/// are compile-time constants in the core, so no update allocates).
#[allow(clippy::large_enum_variant)] // one per handle, boxed once
pub(crate) enum TaskHandle {
    J1(TaskOf<1>),
    J2(TaskOf<2>),
    J3(TaskOf<3>),
    J4(TaskOf<4>),
    J5(TaskOf<5>),
    J6(TaskOf<6>),
    J7(TaskOf<7>),
}

/// Runs `$body` with `$t` bound to the handle's `TaskOf<N>`, whatever `N`.
macro_rules! for_joints {
    ($inner:expr, $t:ident => $body:expr) => {
        match $inner {
            TaskHandle::J1($t) => $body,
            TaskHandle::J2($t) => $body,
            TaskHandle::J3($t) => $body,
            TaskHandle::J4($t) => $body,
            TaskHandle::J5($t) => $body,
            TaskHandle::J6($t) => $body,
            TaskHandle::J7($t) => $body,
        }
    };
}

// ---------------------------------------------------------------------------------------------
// Parameters.

/// The defaults of `impadm_task_params_default` (documented on the struct's fields).
pub(crate) fn default_params(joints: i32) -> Result<impadm_task_params, Failure> {
    let n = joint_count(joints)?;
    let identity = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let linear = TargetImpedance::with_damping_ratio(1.0, 100.0, 0.7);
    let angular = TargetImpedance::with_damping_ratio(0.05, 50.0, 0.9);
    let mut p = impadm_task_params {
        joints,
        frame: identity,
        contact: [0.0; 3],
        contact_rotation: identity,
        axis_free: [0; 6],
        axis_inertia: [0.0; 6],
        axis_damping: [0.0; 6],
        axis_stiffness: [0.0; 6],
        kp: [0.0; IMPADM_MAX_JOINTS],
        kv: [0.0; IMPADM_MAX_JOINTS],
        posture_rest: [0.0; IMPADM_MAX_JOINTS],
        posture_stiffness: 25.0,
        posture_damping: 10.0,
        ik_damping: 0.01,
        joint_rate_limit: f64::INFINITY,
        inertia_damping: 0.0,
        feature_axes: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
    };
    for k in 0..6 {
        let t = if k < 3 { linear } else { angular };
        p.axis_free[k] = i32::from(k >= n.min(6));
        p.axis_inertia[k] = t.inertia;
        p.axis_damping[k] = t.damping;
        p.axis_stiffness[k] = t.stiffness;
    }
    let servo = impadm::arm::ArmServo::nominal();
    for j in 0..n {
        p.kp[j] = servo.kp[0];
        p.kv[j] = servo.kv[0];
    }
    Ok(p)
}

/// `joints` as a count, 1 to 7.
fn joint_count(joints: i32) -> Result<usize, Failure> {
    match usize::try_from(joints) {
        Ok(n) if (1..=IMPADM_MAX_JOINTS).contains(&n) => Ok(n),
        _ => Err(Failure::new(
            IMPADM_ERROR_INVALID_PARAMETER,
            format!(
                "impadm_task_params.joints = {joints}: must be 1 to {IMPADM_MAX_JOINTS} \
                 (IMPADM_MAX_JOINTS)"
            ),
        )),
    }
}

/// A 3×3 row-major array as a matrix.
fn matrix3(m: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(m)
}

/// The core's configuration of `p` for `N` joints (unchecked: `NdofLaws::new` validates it).
fn config<const N: usize>(p: &impadm_task_params, sample_period: f64) -> NdofConfig<N> {
    let mut axes = [None; 6];
    for (k, a) in axes.iter_mut().enumerate() {
        if p.axis_free[k] == 0 {
            *a = Some(TargetImpedance {
                inertia: p.axis_inertia[k],
                damping: p.axis_damping[k],
                stiffness: p.axis_stiffness[k],
            });
        }
    }
    let f = &p.feature_axes;
    NdofConfig {
        frame: TaskFrame::new(
            matrix3(&p.frame),
            Vector3::from(p.contact),
            matrix3(&p.contact_rotation),
        ),
        axes,
        servo: JointServo {
            kp: SVector::from_fn(|j, _| p.kp[j]),
            kv: SVector::from_fn(|j, _| p.kv[j]),
        },
        posture: Posture {
            rest: SVector::from_fn(|j, _| p.posture_rest[j]),
            stiffness: p.posture_stiffness,
            damping: p.posture_damping,
        },
        ik_damping: p.ik_damping,
        joint_rate_limit: p.joint_rate_limit,
        inertia_damping: p.inertia_damping,
        feature_axes: [
            Vector3::new(f[0], f[1], f[2]),
            Vector3::new(f[3], f[4], f[5]),
        ],
        sample_period,
    }
}

/// The core's field name of a configuration error as the C struct's.
fn c_field(core: &str) -> String {
    if let Some(rest) = core.strip_prefix("servo.") {
        return rest.to_string(); // kp[j], kv[j]
    }
    if let Some(rest) = core.strip_prefix("axes[")
        && let Some((k, what)) = rest.split_once(']')
    {
        return match what.strip_prefix('.') {
            Some(m) => format!("axis_{m}[{k}]"), // axis_inertia[k], axis_damping[k], …
            None => format!("axis_free[{k}]"),   // the interaction axis left free
        };
    }
    match core {
        "frame.axes" => "frame".into(),
        "frame.contact_rotation" => "contact_rotation".into(),
        "frame.contact" => "contact".into(),
        "posture.rest" => "posture_rest".into(),
        "posture.stiffness" => "posture_stiffness".into(),
        "posture.damping" => "posture_damping".into(),
        "feature_axes[0]" => "feature_axes[0..3]".into(),
        "feature_axes[1]" => "feature_axes[3..6]".into(),
        other => other.into(),
    }
}

fn params_error(mut e: ParamError) -> Failure {
    e.field = format!("impadm_task_params.{}", c_field(&e.field));
    Failure::new(IMPADM_ERROR_INVALID_PARAMETER, e.to_string())
}

// ---------------------------------------------------------------------------------------------
// Creation.

impl TaskHandle {
    /// The handle of run `run` (or the first) of a scenario text with the task `params`.
    pub(crate) fn from_scenario(
        text: &str,
        run: Option<&str>,
        params: &impadm_task_params,
    ) -> Result<Self, Failure> {
        joint_count(params.joints)?;
        let scenario = impadm_scenario::load_str(text, &[])
            .map_err(|e| Failure::new(IMPADM_ERROR_SCENARIO, e.to_string()))?;
        Self::from_loaded(&scenario, run, params)
    }

    /// As [`TaskHandle::from_scenario`] from a file (the files it names relative to its folder).
    pub(crate) fn from_scenario_file(
        path: &str,
        run: Option<&str>,
        params: &impadm_task_params,
    ) -> Result<Self, Failure> {
        joint_count(params.joints)?;
        let scenario = impadm_scenario::load_file(std::path::Path::new(path), &[])
            .map_err(|e| Failure::new(IMPADM_ERROR_SCENARIO, e.to_string()))?;
        Self::from_loaded(&scenario, run, params)
    }

    fn from_loaded(
        scenario: &impadm_scenario::Scenario,
        run: Option<&str>,
        params: &impadm_task_params,
    ) -> Result<Self, Failure> {
        let n = joint_count(params.joints)?;
        let run = choose_run(scenario, run)?;
        let Setup::Arm(s) = &run.setup else {
            return Err(Failure::new(
                IMPADM_ERROR_WRONG_PLANT,
                format!(
                    "run \"{}\" is a mass scenario's: the task-space controller takes its \
                     controller, timing and command from an arm scenario (plant = \"arm\")",
                    run.name
                ),
            ));
        };
        let b = Build {
            params,
            spec: &run.controller,
            timing: &s.sim.timing,
            safety: &s.safety,
            command: &s.command,
        };
        Ok(match n {
            1 => TaskHandle::J1(b.build()?),
            2 => TaskHandle::J2(b.build()?),
            3 => TaskHandle::J3(b.build()?),
            4 => TaskHandle::J4(b.build()?),
            5 => TaskHandle::J5(b.build()?),
            6 => TaskHandle::J6(b.build()?),
            _ => TaskHandle::J7(b.build()?),
        })
    }
}

/// What every `TaskOf<N>` is built from.
struct Build<'a> {
    params: &'a impadm_task_params,
    spec: &'a impadm::control::ControllerSpec,
    timing: &'a Timing,
    safety: &'a impadm::safety::SafetyParams,
    command: &'a CommandProfile,
}

impl Build<'_> {
    fn build<const N: usize>(&self) -> Result<TaskOf<N>, Failure> {
        let cfg = config::<N>(self.params, self.timing.sample_period);
        let laws = NdofLaws::new(cfg).map_err(params_error)?;
        let controller = guarded(
            laws,
            self.spec,
            self.timing,
            impadm::arm::POLICY_INPUTS,
            self.safety,
        )
        .map_err(|e| Failure::new(IMPADM_ERROR_INVALID_PARAMETER, e.to_string()))?;
        Ok(TaskOf {
            controller,
            servo: cfg.servo,
            frame: cfg.frame,
            command: self.command.clone(),
            timing: *self.timing,
        })
    }
}

// ---------------------------------------------------------------------------------------------
// The update.

/// The C state's first `N` joints as the core's.
#[inline]
fn robot_state<const N: usize>(s: &impadm_robot_state) -> RobotState<N> {
    RobotState {
        q: SVector::from_fn(|j, _| s.q[j]),
        q_dot: SVector::from_fn(|j, _| s.dq[j]),
        position: Vector3::from(s.position),
        rotation: matrix3(&s.rotation),
        jacobian: SMatrix::from_fn(|r, c| s.jacobian[r * N + c]),
        jdot_qdot: Vector6::from(s.jdot_qdot),
        mass: SMatrix::from_fn(|i, j| s.mass_matrix[i * N + j]),
        coriolis: SVector::from_fn(|j, _| s.coriolis[j]),
        gravity: SVector::from_fn(|j, _| s.gravity[j]),
    }
}

/// The parts of the C state a controller of `N` joints reads, each with its name.
#[inline]
fn state_parts<const N: usize>(s: &impadm_robot_state) -> [(&'static str, &[f64]); 9] {
    [
        ("state.q", &s.q[..N]),
        ("state.dq", &s.dq[..N]),
        ("state.position", &s.position),
        ("state.rotation", &s.rotation),
        ("state.jacobian", &s.jacobian[..6 * N]),
        ("state.jdot_qdot", &s.jdot_qdot),
        ("state.mass_matrix", &s.mass_matrix[..N * N]),
        ("state.coriolis", &s.coriolis[..N]),
        ("state.gravity", &s.gravity[..N]),
    ]
}

/// `Ok` when every entry of `parts` is finite; else the first that is not, by name and index.
#[inline]
fn parts_finite(parts: &[(&'static str, &[f64])]) -> Result<(), Failure> {
    if parts.iter().all(|(_, v)| v.iter().all(|x| x.is_finite())) {
        return Ok(());
    }
    Err(parts_non_finite(parts, "the controller was not updated"))
}

/// [`parts_finite`] for the servo (which changes nothing).
#[inline]
fn servo_finite(parts: &[(&'static str, &[f64])]) -> Result<(), Failure> {
    if parts.iter().all(|(_, v)| v.iter().all(|x| x.is_finite())) {
        return Ok(());
    }
    Err(parts_non_finite(parts, "no torque was written"))
}

#[cold]
fn parts_non_finite(parts: &[(&'static str, &[f64])], after: &str) -> Failure {
    for (name, v) in parts {
        if let Some((i, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Failure::new(
                IMPADM_ERROR_NON_FINITE_INPUT,
                format!("{name}[{i}] = {x} is not finite; {after}"),
            );
        }
    }
    Failure::new(IMPADM_ERROR_NON_FINITE_INPUT, "an input is not finite")
}

/// A control error (the admittance set-point's inverse kinematics at a singular Jacobian) as a
/// status.
#[cold]
fn control(e: ControlError) -> Failure {
    let status = match e.reason {
        FaultReason::Singular => IMPADM_ERROR_SINGULAR,
        FaultReason::Unreachable => IMPADM_ERROR_UNREACHABLE,
    };
    Failure::new(
        status,
        format!(
            "the inverse kinematics failed at a singular configuration (tool at ({:.4}, {:.4}, …) \
             m): set impadm_task_params.ik_damping > 0; the controller's state is undefined \
             until impadm_task_controller_reset",
            e.position[0], e.position[1]
        ),
    )
}

/// The core's command as the C struct (entries past `N` zero).
#[inline]
fn command_to_c<const N: usize>(
    c: &Command<SVector<f64, N>, JointSetpoint<N>>,
) -> impadm_task_command {
    let mut out = impadm_task_command {
        kind: impadm_command_kind::IMPADM_COMMAND_EFFORT,
        weight: 0.0,
        effort: [0.0; IMPADM_MAX_JOINTS],
        q: [0.0; IMPADM_MAX_JOINTS],
        q_dot: [0.0; IMPADM_MAX_JOINTS],
    };
    let copy = |to: &mut [f64; IMPADM_MAX_JOINTS], v: &SVector<f64, N>| {
        to[..N].copy_from_slice(v.as_slice());
    };
    match c {
        Command::Effort(e) => copy(&mut out.effort, e),
        Command::Setpoint(s) => {
            out.kind = impadm_command_kind::IMPADM_COMMAND_SETPOINT;
            out.weight = 1.0;
            copy(&mut out.q, &s.q);
            copy(&mut out.q_dot, &s.q_dot);
        }
        Command::Blend {
            effort,
            setpoint,
            weight,
        } => {
            out.kind = impadm_command_kind::IMPADM_COMMAND_BLEND;
            out.weight = *weight;
            copy(&mut out.effort, effort);
            copy(&mut out.q, &setpoint.q);
            copy(&mut out.q_dot, &setpoint.q_dot);
        }
    }
    out
}

/// A command read back from C for the servo: the kind's discriminant as read (an invalid one is
/// refused, not transmuted), then the fields.
pub(crate) struct RawCommand {
    pub(crate) kind: i32,
    pub(crate) weight: f64,
    pub(crate) effort: [f64; IMPADM_MAX_JOINTS],
    pub(crate) q: [f64; IMPADM_MAX_JOINTS],
    pub(crate) q_dot: [f64; IMPADM_MAX_JOINTS],
}

impl<const N: usize> TaskOf<N> {
    fn guards_on(&self) -> bool {
        !self.controller.params().is_off()
    }

    /// One sample (the shim checked the pointers). With no guard on, every input is checked
    /// finite first (the controller is unchanged on an error); with a guard on, only `t`, and
    /// the guard judges the rest.
    #[inline]
    fn update(
        &mut self,
        t: f64,
        s: &impadm_robot_state,
        wrench: &[f64; 6],
        force_time: f64,
        reference: Option<[f64; 3]>,
    ) -> Result<impadm_task_command, Failure> {
        let guards = self.guards_on();
        if guards {
            finite(&[t], &["t"])?;
        } else {
            finite(&[t, force_time], &["t", "force_time"])?;
            parts_finite(&state_parts::<N>(s))?;
            let r = reference.unwrap_or([0.0; 3]);
            parts_finite(&[("wrench", &wrench[..]), ("reference", &r[..])])?;
        }
        let [x, v, a] = reference.unwrap_or_else(|| {
            let c = self.command.eval(t);
            [c.pos, c.vel, c.acc]
        });
        let input = Input {
            t,
            kin: robot_state::<N>(s),
            force: Vector6::from(*wrench),
            reference: TaskReference::along_normal(&self.frame, x, v, a),
        };
        let cmd = self
            .controller
            .update_stamped(&input, force_time)
            .map_err(control)?;
        let out = command_to_c(&cmd);
        if guards {
            let (e, q, r) = (&out.effort[..N], &out.q[..N], &out.q_dot[..N]);
            let mut all = e.iter().chain(q).chain(r).chain([&out.weight]);
            if !all.all(|v| v.is_finite()) {
                no_safe_command(&[f64::NAN], t)?;
            }
        }
        Ok(out)
    }

    /// The drive's torque for `c` at `elapsed = t − t_k`, joint state `(q, dq)` and the robot's
    /// `c + g` (`bias`), into `out[..N]`.
    fn servo(
        &self,
        c: &RawCommand,
        elapsed: f64,
        q: &[f64],
        dq: &[f64],
        bias: &[f64],
    ) -> Result<[f64; IMPADM_MAX_JOINTS], Failure> {
        let kind = match c.kind {
            0 => impadm_command_kind::IMPADM_COMMAND_EFFORT,
            1 => impadm_command_kind::IMPADM_COMMAND_SETPOINT,
            2 => impadm_command_kind::IMPADM_COMMAND_BLEND,
            k => {
                return Err(Failure::new(
                    IMPADM_ERROR_INVALID_PARAMETER,
                    format!("cmd.kind = {k}: not an impadm_command_kind (0, 1 or 2)"),
                ));
            }
        };
        let vec = |v: &[f64]| SVector::<f64, N>::from_fn(|j, _| v[j]);
        let effort = vec(&c.effort);
        let sp = JointSetpoint {
            q: vec(&c.q),
            q_dot: vec(&c.q_dot),
        };
        if !elapsed.is_finite() {
            return Err(Failure::new(
                IMPADM_ERROR_NON_FINITE_INPUT,
                format!("elapsed = {elapsed} is not finite; no torque was written"),
            ));
        }
        let parts = [
            ("q", &q[..N]),
            ("dq", &dq[..N]),
            ("bias", &bias[..N]),
            ("cmd.effort", &c.effort[..N]),
            ("cmd.q", &c.q[..N]),
            ("cmd.q_dot", &c.q_dot[..N]),
        ];
        let weight = [c.weight];
        let tau = match kind {
            impadm_command_kind::IMPADM_COMMAND_EFFORT => {
                servo_finite(&parts[3..4])?;
                effort
            }
            impadm_command_kind::IMPADM_COMMAND_SETPOINT => {
                servo_finite(&parts[..3])?;
                servo_finite(&parts[4..])?;
                self.servo
                    .torque(&sp, &vec(q), &vec(dq), &vec(bias), elapsed)
            }
            impadm_command_kind::IMPADM_COMMAND_BLEND => {
                servo_finite(&parts)?;
                servo_finite(&[("cmd.weight", &weight[..])])?;
                effort * (1.0 - c.weight)
                    + self
                        .servo
                        .torque(&sp, &vec(q), &vec(dq), &vec(bias), elapsed)
                        * c.weight
            }
        };
        let mut out = [0.0; IMPADM_MAX_JOINTS];
        out[..N].copy_from_slice(tau.as_slice());
        Ok(out)
    }
}

impl TaskHandle {
    /// The number of joints.
    pub(crate) fn joints(&self) -> usize {
        match self {
            TaskHandle::J1(_) => 1,
            TaskHandle::J2(_) => 2,
            TaskHandle::J3(_) => 3,
            TaskHandle::J4(_) => 4,
            TaskHandle::J5(_) => 5,
            TaskHandle::J6(_) => 6,
            TaskHandle::J7(_) => 7,
        }
    }

    #[inline]
    pub(crate) fn update(
        &mut self,
        t: f64,
        s: &impadm_robot_state,
        wrench: &[f64; 6],
        force_time: f64,
        reference: Option<[f64; 3]>,
    ) -> Result<impadm_task_command, Failure> {
        for_joints!(self, c => c.update(t, s, wrench, force_time, reference))
    }

    pub(crate) fn servo(
        &self,
        c: &RawCommand,
        elapsed: f64,
        q: &[f64],
        dq: &[f64],
        bias: &[f64],
    ) -> Result<[f64; IMPADM_MAX_JOINTS], Failure> {
        for_joints!(self, x => x.servo(c, elapsed, q, dq, bias))
    }

    pub(crate) fn reset(&mut self) {
        for_joints!(self, c => c.controller.reset());
    }

    pub(crate) fn duty(&self) -> f64 {
        for_joints!(self, c => c.controller.duty())
    }

    pub(crate) fn phase(&self) -> Phase {
        for_joints!(self, c => c.controller.phase())
    }

    pub(crate) fn timing(&self) -> &Timing {
        for_joints!(self, c => &c.timing)
    }

    pub(crate) fn fault(&self) -> Option<SafetyFault> {
        for_joints!(self, c => c.controller.fault())
    }

    pub(crate) fn clear_fault(&mut self) {
        for_joints!(self, c => {
            c.controller.clear_fault();
        });
    }

    pub(crate) fn activity(&self) -> GuardActivity {
        for_joints!(self, c => c.controller.activity())
    }

    pub(crate) fn safety(&self) -> impadm::safety::SafetyParams {
        for_joints!(self, c => *c.controller.params())
    }
}
