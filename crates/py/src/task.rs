//! `impadm.TaskController`: the task-space hybrid controller for an arm of 1 to 7 joints fed
//! with the robot's own model each sample (the core's `ndof`, MODEL §18), and
//! `impadm.TaskCommand`, what it returns. The controller object is the core's `AnyController`
//! over `NdofLaws`, the one the Rust tests run on impadm's planar arm.

use crate::input::{self, type_name};
use crate::{ControlError, ScenarioError};
use impadm::control::{AnyController, Controller as _, Phase};
use impadm::ndof::{
    JointServo, JointSetpoint, NdofConfig, NdofIo, NdofLaws, Posture, RobotState, TaskFrame,
    TaskReference,
};
use impadm::plant::{Command, Input};
use impadm::profile::CommandProfile;
use impadm::safety::{Guarded, SafetyParams, guarded};
use impadm::target::TargetImpedance;
use impadm_scenario::Setup;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The largest number of joints the bindings instantiate.
pub const MAX_JOINTS: usize = 7;

/// Reads `v` as a finite `R × C` array (a vector when `C == 1`: shape `(R,)`).
fn array<const R: usize, const C: usize>(
    v: &Bound<'_, PyAny>,
    method: &str,
    name: &str,
) -> PyResult<SMatrix<f64, R, C>> {
    array_checked(v, method, name, true)
}

/// [`array`], finite or not when `finite` is false (for the safety layer to judge).
fn array_checked<const R: usize, const C: usize>(
    v: &Bound<'_, PyAny>,
    method: &str,
    name: &str,
    finite: bool,
) -> PyResult<SMatrix<f64, R, C>> {
    let np = v.py().import("numpy")?;
    let a = np.call_method1("asarray", (v, "float64")).map_err(|_| {
        PyTypeError::new_err(format!(
            "{method}: {name} must be an array of floats, got {}",
            type_name(v)
        ))
    })?;
    let a = a.cast::<PyArrayDyn<f64>>().map_err(|_| {
        PyTypeError::new_err(format!("{method}: {name} must be an array of floats"))
    })?;
    let shape = a.shape().to_vec();
    let want: Vec<usize> = if C == 1 { vec![R] } else { vec![R, C] };
    if shape != want {
        let w = if C == 1 {
            format!("({R},)")
        } else {
            format!("({R}, {C})")
        };
        return Err(PyValueError::new_err(format!(
            "{method}: {name} must have shape {w}, got {shape:?}"
        )));
    }
    let mut m = SMatrix::<f64, R, C>::zeros();
    let ro = a.readonly();
    let view = ro.as_array();
    for i in 0..R {
        for j in 0..C {
            let x = if C == 1 { view[[i]] } else { view[[i, j]] };
            if finite && !x.is_finite() {
                let at = if C == 1 {
                    format!("[{i}]")
                } else {
                    format!("[{i}, {j}]")
                };
                return Err(PyValueError::new_err(format!(
                    "{method}: {name}{at} = {x} is not finite"
                )));
            }
            m[(i, j)] = x;
        }
    }
    Ok(m)
}

/// `state[key]` of the robot-state dict.
fn item<'py>(state: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    state.get_item(key)?.ok_or_else(|| {
        PyValueError::new_err(format!(
            "update: state has no \"{key}\" (it needs q, dq, position, rotation, jacobian, \
             mass_matrix, coriolis, gravity, and optionally jdot_qdot)"
        ))
    })
}

fn robot_state<const N: usize>(state: &Bound<'_, PyAny>, finite: bool) -> PyResult<RobotState<N>> {
    let d = state.cast::<PyDict>().map_err(|_| {
        PyTypeError::new_err(format!(
            "update: state must be a dict of arrays (q, dq, position, rotation, jacobian, \
             jdot_qdot, mass_matrix, coriolis, gravity), got {}",
            type_name(state)
        ))
    })?;
    let m = "update";
    let f = finite;
    Ok(RobotState {
        q: array_checked::<N, 1>(&item(d, "q")?, m, "state[\"q\"]", f)?,
        q_dot: array_checked::<N, 1>(&item(d, "dq")?, m, "state[\"dq\"]", f)?,
        position: array_checked::<3, 1>(&item(d, "position")?, m, "state[\"position\"]", f)?,
        rotation: array_checked::<3, 3>(&item(d, "rotation")?, m, "state[\"rotation\"]", f)?,
        jacobian: array_checked::<6, N>(&item(d, "jacobian")?, m, "state[\"jacobian\"]", f)?,
        jdot_qdot: match d.get_item("jdot_qdot")? {
            Some(v) if !v.is_none() => array_checked::<6, 1>(&v, m, "state[\"jdot_qdot\"]", f)?,
            _ => Vector6::zeros(),
        },
        mass: array_checked::<N, N>(&item(d, "mass_matrix")?, m, "state[\"mass_matrix\"]", f)?,
        coriolis: array_checked::<N, 1>(&item(d, "coriolis")?, m, "state[\"coriolis\"]", f)?,
        gravity: array_checked::<N, 1>(&item(d, "gravity")?, m, "state[\"gravity\"]", f)?,
    })
}

/// A per-joint gain: a float (every joint) or `N` floats.
fn per_joint<const N: usize>(v: &Bound<'_, PyAny>, name: &str) -> PyResult<SVector<f64, N>> {
    if let Ok(x) = v.extract::<f64>() {
        return Ok(SVector::repeat(x));
    }
    array::<N, 1>(v, "TaskController", name)
}

/// One task axis: None (free), a dict `{inertia, stiffness, damping | damping_ratio}` or a
/// tuple `(M_d, D_d, K_d)`.
fn axis(v: &Bound<'_, PyAny>, k: usize) -> PyResult<Option<TargetImpedance>> {
    if v.is_none() {
        return Ok(None);
    }
    let bad = || {
        PyTypeError::new_err(format!(
            "TaskController: axes[{k}] must be None (free), a tuple (inertia, damping, \
             stiffness) or a dict with inertia, stiffness and damping or damping_ratio, got {}",
            type_name(v)
        ))
    };
    if let Ok((m, d, s)) = v.extract::<(f64, f64, f64)>() {
        return Ok(Some(TargetImpedance {
            inertia: m,
            damping: d,
            stiffness: s,
        }));
    }
    let d = v.cast::<PyDict>().map_err(|_| bad())?;
    let get = |key: &str| -> PyResult<Option<f64>> {
        d.get_item(key)?.map(|x| x.extract::<f64>()).transpose()
    };
    let (Some(m), Some(s)) = (get("inertia")?, get("stiffness")?) else {
        return Err(bad());
    };
    Ok(Some(match (get("damping")?, get("damping_ratio")?) {
        (Some(dd), None) => TargetImpedance {
            inertia: m,
            damping: dd,
            stiffness: s,
        },
        (None, Some(z)) => TargetImpedance::with_damping_ratio(m, s, z),
        _ => return Err(bad()),
    }))
}

/// The controller of `N` joints with the scenario's command along the frame's normal.
struct TaskOf<const N: usize> {
    controller: Guarded<NdofLaws<N>, NdofIo<N>, AnyController<NdofLaws<N>, NdofIo<N>>>,
    guarded: bool,
    laws: NdofLaws<N>,
    servo: JointServo<N>,
    frame: TaskFrame,
    command: CommandProfile,
}

macro_rules! for_joints {
    ($inner:expr, $t:ident => $body:expr) => {
        match $inner {
            Inner::J1($t) => $body,
            Inner::J2($t) => $body,
            Inner::J3($t) => $body,
            Inner::J4($t) => $body,
            Inner::J5($t) => $body,
            Inner::J6($t) => $body,
            Inner::J7($t) => $body,
        }
    };
}

enum Inner {
    J1(Box<TaskOf<1>>),
    J2(Box<TaskOf<2>>),
    J3(Box<TaskOf<3>>),
    J4(Box<TaskOf<4>>),
    J5(Box<TaskOf<5>>),
    J6(Box<TaskOf<6>>),
    J7(Box<TaskOf<7>>),
}

/// What the arm's drive applies over one sample: joint torques, a joint set-point for the
/// servo, or (averaged control) both with the admittance share `weight`.
#[pyclass(module = "impadm._impadm", name = "TaskCommand", frozen)]
pub struct TaskCommand {
    /// "effort", "setpoint" or "blend".
    #[pyo3(get)]
    kind: &'static str,
    /// The admittance share: 0 for an effort, 1 for a set-point, n for a blend.
    #[pyo3(get)]
    weight: f64,
    effort: Option<Vec<f64>>,
    position: Option<Vec<f64>>,
    velocity: Option<Vec<f64>>,
}

fn nd<'py>(py: Python<'py>, v: &Option<Vec<f64>>) -> Option<Bound<'py, PyAny>> {
    v.as_ref().map(|v| PyArray1::from_slice(py, v).into_any())
}

#[pymethods]
impl TaskCommand {
    /// The joint torques (N m, ndarray(joints)) of an effort or a blend, else None.
    #[getter]
    fn effort<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        nd(py, &self.effort)
    }
    /// The set-point `q_d` (rad, ndarray(joints)) of a set-point or a blend, else None.
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        nd(py, &self.position)
    }
    /// The set-point rate `q̇_d` (rad/s) of a set-point or a blend, else None.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        nd(py, &self.velocity)
    }
    fn __repr__(&self) -> String {
        format!("TaskCommand(kind={:?}, weight={})", self.kind, self.weight)
    }
}

fn to_py<const N: usize>(c: &Command<SVector<f64, N>, JointSetpoint<N>>) -> TaskCommand {
    let v = |x: &SVector<f64, N>| Some(x.as_slice().to_vec());
    match c {
        Command::Effort(e) => TaskCommand {
            kind: "effort",
            weight: 0.0,
            effort: v(e),
            position: None,
            velocity: None,
        },
        Command::Setpoint(s) => TaskCommand {
            kind: "setpoint",
            weight: 1.0,
            effort: None,
            position: v(&s.q),
            velocity: v(&s.q_dot),
        },
        Command::Blend {
            effort,
            setpoint,
            weight,
        } => TaskCommand {
            kind: "blend",
            weight: *weight,
            effort: v(effort),
            position: v(&setpoint.q),
            velocity: v(&setpoint.q_dot),
        },
    }
}

fn from_py<const N: usize>(
    c: &TaskCommand,
) -> PyResult<Command<SVector<f64, N>, JointSetpoint<N>>> {
    let vec = |v: &Option<Vec<f64>>| -> PyResult<SVector<f64, N>> {
        match v {
            Some(v) if v.len() == N => Ok(SVector::from_column_slice(v)),
            _ => Err(PyValueError::new_err(format!(
                "drive: cmd is a command of a controller with another number of joints than {N}"
            ))),
        }
    };
    let sp = || -> PyResult<JointSetpoint<N>> {
        Ok(JointSetpoint {
            q: vec(&c.position)?,
            q_dot: vec(&c.velocity)?,
        })
    };
    Ok(match c.kind {
        "effort" => Command::Effort(vec(&c.effort)?),
        "setpoint" => Command::Setpoint(sp()?),
        _ => Command::Blend {
            effort: vec(&c.effort)?,
            setpoint: sp()?,
            weight: c.weight,
        },
    })
}

/// TaskController(scenario, joints, *, frame, contact, posture_rest, run=None, set=None,
///                contact_rotation=None, axes=None, kp=None, kv=None, posture_stiffness=25.0,
///                posture_damping=10.0, ik_damping=0.01, joint_rate_limit=inf,
///                inertia_damping=0.0, feature_axes=((1, 0, 0), (0, 1, 0)))
///
/// The hybrid impedance/admittance controller in task space for an arm of `joints` (1 to 7)
/// joints, fed each sample with what the robot provides (docs/MODEL.md §18): impedance by
/// task-space inverse dynamics, admittance by the desired-trajectory model and the drive's
/// joint servo through damped-least-squares inverse kinematics, the transfer between them.
///
/// The controller kind and duty policy, the sample period, the switching period and the
/// command come from one run of an ARM scenario (`scenario`, `run`, `set` as for
/// `impadm.Controller`): its `[controller]` table (impedance, admittance, a fixed duty, a map,
/// a network, the estimated map), `timing.sample_period`, `controller.period` and `[command]`
/// (applied along the frame's first axis from the contact point). The task:
///
/// * `frame` (3×3): the task axes as columns (a rotation), the first the interaction direction:
///   for a surface, its normal pointing INTO it, so that a positive command presses (MODEL
///   §18.1); `contact` (3): p_c; `contact_rotation` (3×3, default the identity): R_c, the
///   orientation the angular coordinates are measured from.
/// * `axes`: 6 entries (linear along the frame's axes, then angular about them), each None
///   (free), (M_d, D_d, K_d) or a dict {inertia, stiffness, damping | damping_ratio}; default:
///   the scenario's normal and tangential target on the first two, the rest free.
/// * `kp`, `kv`: the drive's joint servo gains (a float or one per joint; default the
///   scenario's servo gains); the transfer inverts this servo, so `drive` must be what runs.
/// * `posture_rest` (joints), `posture_stiffness` (1/s²), `posture_damping` (1/s): the
///   null-space posture task.
/// * `ik_damping` (λ, m), `joint_rate_limit` (rad/s), `inertia_damping` (μ, 1/kg): see MODEL
///   §18.3.
/// * `feature_axes`: the two base-frame unit vectors the duty policy's features are taken
///   along (the planar arm's x and y).
///
/// The scenario's `[safety]` (docs/MODEL.md §17) guards it as it guards `impadm.Controller`:
/// with a guard on, `update` takes non-finite measurements as faults (the fallback: the impedance
/// law on the last good inputs), `force_time=` for the stale-force check; `fault`,
/// `clear_fault()`.
#[pyclass(module = "impadm._impadm")]
pub struct TaskController {
    inner: Inner,
    #[pyo3(get)]
    name: String,
    #[pyo3(get)]
    sample_period: f64,
    #[pyo3(get)]
    joints: usize,
}

struct Parts<'a, 'py> {
    frame: TaskFrame,
    axes: [Option<TargetImpedance>; 6],
    kp: Option<&'a Bound<'py, PyAny>>,
    kv: Option<&'a Bound<'py, PyAny>>,
    default_kp: f64,
    default_kv: f64,
    rest: &'a Bound<'py, PyAny>,
    posture: (f64, f64),
    ik_damping: f64,
    joint_rate_limit: f64,
    inertia_damping: f64,
    feature_axes: [Vector3<f64>; 2],
    sample_period: f64,
    spec: impadm::control::ControllerSpec,
    timing: impadm::timing::Timing,
    safety: SafetyParams,
    command: CommandProfile,
    run: String,
}

fn build<const N: usize>(p: &Parts<'_, '_>) -> PyResult<Box<TaskOf<N>>> {
    let kp = match p.kp {
        Some(v) => per_joint::<N>(v, "kp")?,
        None => SVector::repeat(p.default_kp),
    };
    let kv = match p.kv {
        Some(v) => per_joint::<N>(v, "kv")?,
        None => SVector::repeat(p.default_kv),
    };
    let servo = JointServo { kp, kv };
    let cfg = NdofConfig {
        frame: p.frame,
        axes: p.axes,
        servo,
        posture: Posture {
            rest: array::<N, 1>(p.rest, "TaskController", "posture_rest")?,
            stiffness: p.posture.0,
            damping: p.posture.1,
        },
        ik_damping: p.ik_damping,
        joint_rate_limit: p.joint_rate_limit,
        inertia_damping: p.inertia_damping,
        feature_axes: p.feature_axes,
        sample_period: p.sample_period,
    };
    let invalid = |e: impadm::ParamError| {
        ScenarioError::new_err(format!("TaskController (run \"{}\"): {e}", p.run))
    };
    let laws = NdofLaws::new(cfg).map_err(invalid)?;
    let controller = guarded(
        laws,
        &p.spec,
        &p.timing,
        impadm::arm::POLICY_INPUTS,
        &p.safety,
    )
    .map_err(invalid)?;
    Ok(Box::new(TaskOf {
        controller,
        guarded: !p.safety.is_off(),
        laws,
        servo,
        frame: p.frame,
        command: p.command.clone(),
    }))
}

impl<const N: usize> TaskOf<N> {
    fn reference(&self, r: Option<&Bound<'_, PyAny>>, t: f64) -> PyResult<TaskReference> {
        let Some(r) = r.filter(|r| !r.is_none()) else {
            let c = self.command.eval(t);
            return Ok(TaskReference::along_normal(
                &self.frame,
                c.pos,
                c.vel,
                c.acc,
            ));
        };
        if let Ok((x, v, a)) = r.extract::<(f64, f64, f64)>() {
            for (k, x) in [x, v, a].iter().enumerate() {
                if !x.is_finite() {
                    return Err(PyValueError::new_err(format!(
                        "update: reference[{k}] = {x} is not finite"
                    )));
                }
            }
            return Ok(TaskReference::along_normal(&self.frame, x, v, a));
        }
        let d = r.cast::<PyDict>().map_err(|_| {
            PyTypeError::new_err(format!(
                "update: reference must be None, a tuple (x0, v0, a0) along the frame's first \
                 axis, or a dict with position and rotation (and optionally velocity, \
                 acceleration, angular_velocity, angular_acceleration), got {}",
                type_name(r)
            ))
        })?;
        let opt = |key: &str| -> PyResult<Vector3<f64>> {
            match d.get_item(key)? {
                Some(v) if !v.is_none() => {
                    array::<3, 1>(&v, "update", &format!("reference[\"{key}\"]"))
                }
                _ => Ok(Vector3::zeros()),
            }
        };
        let need = |key: &str| -> PyResult<Bound<'_, PyAny>> {
            d.get_item(key)?
                .ok_or_else(|| PyValueError::new_err(format!("update: reference has no \"{key}\"")))
        };
        Ok(TaskReference {
            position: array::<3, 1>(&need("position")?, "update", "reference[\"position\"]")?,
            rotation: array::<3, 3>(&need("rotation")?, "update", "reference[\"rotation\"]")?,
            velocity: opt("velocity")?,
            acceleration: opt("acceleration")?,
            angular_velocity: opt("angular_velocity")?,
            angular_acceleration: opt("angular_acceleration")?,
        })
    }

    fn update(
        &mut self,
        t: f64,
        state: &Bound<'_, PyAny>,
        wrench: &Bound<'_, PyAny>,
        reference: Option<&Bound<'_, PyAny>>,
        force_time: Option<f64>,
    ) -> PyResult<TaskCommand> {
        // With a guard on the safety layer judges non-finite measurements.
        let finite = !self.guarded;
        let input = Input {
            t,
            kin: robot_state::<N>(state, finite)?,
            force: array_checked::<6, 1>(wrench, "update", "wrench", finite)?,
            reference: self.reference(reference, t)?,
        };
        let cmd = self
            .controller
            .update_stamped(&input, force_time.unwrap_or(t))
            .map_err(|e| {
                ControlError::new_err(format!(
                    "update at t = {t}: the inverse kinematics failed at a singular configuration \
                 (tool at [{}, {}, …] m); set ik_damping > 0",
                    e.position[0], e.position[1]
                ))
            })?;
        Ok(to_py(&cmd))
    }

    fn drive(
        &self,
        c: &TaskCommand,
        t: f64,
        t_k: f64,
        state: &Bound<'_, PyAny>,
    ) -> PyResult<Vec<f64>> {
        let d = state.cast::<PyDict>().map_err(|_| {
            PyTypeError::new_err(
                "drive: state must be the robot-state dict (q, dq, coriolis, gravity)",
            )
        })?;
        let q = array::<N, 1>(&item(d, "q")?, "drive", "state[\"q\"]")?;
        let q_dot = array::<N, 1>(&item(d, "dq")?, "drive", "state[\"dq\"]")?;
        let bias = array::<N, 1>(&item(d, "coriolis")?, "drive", "state[\"coriolis\"]")?
            + array::<N, 1>(&item(d, "gravity")?, "drive", "state[\"gravity\"]")?;
        let tau = match from_py::<N>(c)? {
            Command::Effort(e) => e,
            Command::Setpoint(s) => self.servo.torque(&s, &q, &q_dot, &bias, t - t_k),
            Command::Blend {
                effort,
                setpoint,
                weight,
            } => {
                effort * (1.0 - weight)
                    + self.servo.torque(&setpoint, &q, &q_dot, &bias, t - t_k) * weight
            }
        };
        Ok(tau.as_slice().to_vec())
    }
}

#[pymethods]
impl TaskController {
    #[new]
    #[pyo3(signature = (scenario, joints, *, frame, contact, posture_rest, run=None, set=None,
        contact_rotation=None, axes=None, kp=None, kv=None, posture_stiffness=25.0,
        posture_damping=10.0, ik_damping=0.01, joint_rate_limit=f64::INFINITY,
        inertia_damping=0.0, feature_axes=None))]
    #[allow(clippy::too_many_arguments)] // one keyword argument per parameter, as Python sees it
    fn new(
        scenario: &Bound<'_, PyAny>,
        joints: usize,
        frame: &Bound<'_, PyAny>,
        contact: &Bound<'_, PyAny>,
        posture_rest: &Bound<'_, PyAny>,
        run: Option<&Bound<'_, PyAny>>,
        set: Option<Vec<String>>,
        contact_rotation: Option<&Bound<'_, PyAny>>,
        axes: Option<Vec<Bound<'_, PyAny>>>,
        kp: Option<&Bound<'_, PyAny>>,
        kv: Option<&Bound<'_, PyAny>>,
        posture_stiffness: f64,
        posture_damping: f64,
        ik_damping: f64,
        joint_rate_limit: f64,
        inertia_damping: f64,
        feature_axes: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        if !(1..=MAX_JOINTS).contains(&joints) {
            return Err(PyValueError::new_err(format!(
                "TaskController: joints = {joints}: must be 1 to {MAX_JOINTS}"
            )));
        }
        let (scenario, _) = input::load(scenario, set)?;
        let i = match run {
            Some(r) => input::run_index(&scenario, r)?,
            None => 0,
        };
        let run = &scenario.runs[i];
        let Setup::Arm(s) = &run.setup else {
            return Err(ScenarioError::new_err(format!(
                "TaskController: run \"{}\" is a mass scenario's; the task-space controller takes \
                 its controller, timing and command from an arm scenario (plant = \"arm\")",
                run.name
            )));
        };
        let m = "TaskController";
        let frame = TaskFrame::new(
            array::<3, 3>(frame, m, "frame")?,
            array::<3, 1>(contact, m, "contact")?,
            match contact_rotation {
                Some(r) if !r.is_none() => array::<3, 3>(r, m, "contact_rotation")?,
                _ => Matrix3::identity(),
            },
        );
        let axes = match axes {
            None => [
                Some(s.target.normal),
                Some(s.target.tangential),
                None,
                None,
                None,
                None,
            ],
            Some(list) => {
                if list.len() != 6 {
                    return Err(PyValueError::new_err(format!(
                        "TaskController: axes must have 6 entries (3 linear, 3 angular), got {}",
                        list.len()
                    )));
                }
                let mut out = [None; 6];
                for (k, v) in list.iter().enumerate() {
                    out[k] = axis(v, k)?;
                }
                out
            }
        };
        let feature_axes = match feature_axes {
            Some(f) if !f.is_none() => {
                let a = array::<2, 3>(f, m, "feature_axes")?;
                [a.row(0).transpose(), a.row(1).transpose()]
            }
            _ => [Vector3::x(), Vector3::y()],
        };
        let parts = Parts {
            frame,
            axes,
            kp,
            kv,
            default_kp: s.servo.kp[0],
            default_kv: s.servo.kv[0],
            rest: posture_rest,
            posture: (posture_stiffness, posture_damping),
            ik_damping,
            joint_rate_limit,
            inertia_damping,
            feature_axes,
            sample_period: s.sim.timing.sample_period,
            spec: run.controller.clone(),
            timing: s.sim.timing,
            safety: s.safety,
            command: s.command.clone(),
            run: run.name.clone(),
        };
        let inner = match joints {
            1 => Inner::J1(build::<1>(&parts)?),
            2 => Inner::J2(build::<2>(&parts)?),
            3 => Inner::J3(build::<3>(&parts)?),
            4 => Inner::J4(build::<4>(&parts)?),
            5 => Inner::J5(build::<5>(&parts)?),
            6 => Inner::J6(build::<6>(&parts)?),
            _ => Inner::J7(build::<7>(&parts)?),
        };
        Ok(Self {
            inner,
            name: run.name.clone(),
            sample_period: s.sim.timing.sample_period,
            joints,
        })
    }

    /// update(t, state, wrench, reference=None, *, force_time=None) -> TaskCommand
    ///
    /// One sample. `state` is a dict of what the robot provides, in the base frame: q, dq
    /// (joints), position (3, the tool point), rotation (3×3), jacobian (6×joints: linear rows
    /// then angular), jdot_qdot (6, optional: zero if absent), mass_matrix (joints×joints),
    /// coriolis and gravity (joints; M q̈ + coriolis + gravity = τ + Jᵀ wrench). `wrench` (6) is
    /// the MEASURED wrench on the tool at the tool point, base frame (force, then torque).
    /// `reference` is None (the scenario's command at t along the frame's first axis), a tuple
    /// (x0, v0, a0) along it, or a dict (position, rotation, velocity, acceleration,
    /// angular_velocity, angular_acceleration). Unguarded, a singular inverse kinematics
    /// (ik_damping = 0) raises ControlError and a non-finite input ValueError; guarded, both are
    /// faults (see `fault`), and `force_time` (default t) is when the wrench was measured.
    #[pyo3(signature = (t, state, wrench, reference=None, *, force_time=None))]
    fn update(
        &mut self,
        t: f64,
        state: &Bound<'_, PyAny>,
        wrench: &Bound<'_, PyAny>,
        reference: Option<&Bound<'_, PyAny>>,
        force_time: Option<f64>,
    ) -> PyResult<TaskCommand> {
        if !t.is_finite() {
            return Err(PyValueError::new_err(format!(
                "update: t = {t} is not finite"
            )));
        }
        for_joints!(&mut self.inner, c => c.update(t, state, wrench, reference, force_time))
    }

    /// Whether the scenario's `[safety]` has a guard on (then non-finite or stale
    /// measurements are faults of the safety layer, not exceptions; MODEL §17).
    #[getter]
    fn guarded(&self) -> bool {
        for_joints!(&self.inner, c => c.guarded)
    }

    /// The safety layer's latched fault as a dict (`kind`, `time`), or None.
    #[getter]
    fn fault<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        match for_joints!(&self.inner, c => c.controller.fault()) {
            None => Ok(None),
            Some(f) => {
                let d = PyDict::new(py);
                d.set_item("kind", f.kind.name())?;
                d.set_item("time", f.time)?;
                Ok(Some(d))
            }
        }
    }

    /// Clears a latched fault; the controller restarts from the next measurement.
    fn clear_fault(&mut self) {
        for_joints!(&mut self.inner, c => {
            c.controller.clear_fault();
        })
    }

    /// drive(cmd, t, t_k, state) -> ndarray(joints)
    ///
    /// The drive's joint torque at time t inside the sample that began at t_k: the held torque
    /// of an effort; the joint servo `K_p (q_d + q̇_d (t − t_k) − q) − K_v q̇ + coriolis +
    /// gravity` of a set-point (state: the robot-state dict at t, its q, dq, coriolis and
    /// gravity); their blend.
    fn drive<'py>(
        &self,
        py: Python<'py>,
        cmd: &Bound<'py, PyAny>,
        t: f64,
        t_k: f64,
        state: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = cmd.cast::<TaskCommand>().map_err(|_| {
            PyTypeError::new_err(format!(
                "drive: cmd must be an impadm.TaskCommand returned by update, got {}",
                type_name(cmd)
            ))
        })?;
        let tau = for_joints!(&self.inner, x => x.drive(c.get(), t, t_k, state))?;
        Ok(PyArray1::from_slice(py, &tau).into_any())
    }

    /// Returns to the state before the first update.
    fn reset(&mut self) {
        for_joints!(&mut self.inner, c => c.controller.reset());
    }

    /// The duty cycle in effect at the last update (quantised).
    #[getter]
    fn duty(&self) -> f64 {
        for_joints!(&self.inner, c => c.controller.duty())
    }

    /// "impedance" or "admittance": the law of the last update.
    #[getter]
    fn phase(&self) -> &'static str {
        match for_joints!(&self.inner, c => c.controller.phase()) {
            Phase::Impedance => "impedance",
            Phase::Admittance => "admittance",
        }
    }

    /// The duty policy's six features at a sample (for logging): `(a·(p − p_c), a·ṗ, a·F̃,
    /// b·(p − p_c), b·ṗ, b·F̃)` along the feature axes.
    fn features(&self, state: &Bound<'_, PyAny>, wrench: &Bound<'_, PyAny>) -> PyResult<[f64; 6]> {
        use impadm::control::SwitchedLaws;
        for_joints!(&self.inner, c => {
            let input = Input {
                t: 0.0,
                kin: robot_state(state, true)?,
                force: array::<6, 1>(wrench, "features", "wrench")?,
                reference: TaskReference::at_rest(c.frame.contact(), c.frame.contact_rotation()),
            };
            Ok(c.laws.features(&input))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "TaskController(run={:?}, joints={}, phase={:?}, duty={})",
            self.name,
            self.joints,
            self.phase(),
            self.duty()
        )
    }
}
