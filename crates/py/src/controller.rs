//! `impadm.Controller`: a scenario's controller for a user's own loop (measurements in, command
//! out), and `impadm.Command`, what it returns. The objects are the core's: the same
//! `AnyController` the simulator runs, and the plant's effort function for `drive`.

use crate::input::{self, type_name};
use crate::{ControlError, ScenarioError};
use impadm::arm::{ArmIo, ArmKinematics, ArmLaws, ArmPlant, ArmSetpoint, ArmTarget, Wall};
use impadm::control::{AnyController, ControlError as CoreControlError, Controller as _, Phase};
use impadm::error::FaultReason;
use impadm::mass::{MassIo, MassKinematics, MassLaws, MassPlant, MassSetpoint};
use impadm::plant::{Command, Input, IoCommand, Plant};
use impadm::policy::Policy;
use impadm::profile::{CommandProfile, Ref1};
use impadm::safety::{FaultKind, Guarded, SafetyFault, guarded};
use impadm::target::TargetImpedance;
use impadm_scenario::Setup;
use nalgebra::{Vector2, Vector4};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

#[allow(clippy::large_enum_variant)] // one per Python object
enum Inner {
    Mass {
        controller: Guarded<MassLaws, MassIo, AnyController<MassLaws, MassIo>>,
        plant: MassPlant,
        command: CommandProfile,
    },
    Arm {
        controller: Guarded<ArmLaws, ArmIo, AnyController<ArmLaws, ArmIo>>,
        plant: ArmPlant,
        command: CommandProfile,
        wall: Wall,
    },
}

/// Controller(scenario, run=None, *, set=None)
///
/// The controller of one run of a scenario (any kind and policy: impedance, admittance, hybrid
/// with a fixed duty, a map, a network or an estimated map, under the supervisor or not) for the
/// scenario's plant, to call once per sample T in your own loop. `run` is a run's name or index
/// (default: the first run).
///
/// Per sample, call `update(t, position, velocity, force, reference=None)` with the measured
/// kinematics and the MEASURED force (apply your sensor's delay and noise yourself); it returns
/// a Command, which the drive applies over the sample: `drive(cmd, t, t_k, position, velocity)`
/// gives the drive's force/torque at any time t inside it (the core's effort function).
///
/// With the scenario's `[safety]` (docs/MODEL.md §17) the controller runs inside the safety
/// layer: `update` then takes NaN or infinite measurements (a fault, not an exception), and
/// `force_time` for a stale-force check; `fault`, `clear_fault()` and `activity` report on it.
/// `retarget(...)` changes the desired impedance without a bump, guarded or not.
#[pyclass(module = "impadm._impadm")]
pub struct Controller {
    inner: Inner,
    #[pyo3(get)]
    name: String,
    #[pyo3(get)]
    sample_period: f64,
}

/// What a controller asks of the drive for one sample.
///
/// `kind` is "effort" (impedance: `effort` is the force in N for the mass, the joint torques in
/// N m as ndarray(2) for the arm, held over the sample) or "setpoint" (admittance: `position`,
/// `velocity` are the set-point at t_k, x_d and ẋ_d for the mass, q_d and q̇_d as ndarray(2) for
/// the arm, followed by the drive's servo with a first-order hold) or "blend" (averaged control,
/// `kind = "averaged"`: all of them, and the drive applies `(1 − weight) · effort + weight · servo`).
/// The other fields are None. `weight` is the admittance share: 0, 1 or the blend's n.
#[pyclass(module = "impadm._impadm", name = "Command", frozen)]
pub struct PyCommand {
    cmd: Cmd,
}

#[derive(Clone, Copy)]
enum Cmd {
    Mass(IoCommand<MassIo>),
    Arm(IoCommand<ArmIo>),
}

fn vec2<'py>(py: Python<'py>, v: Vector2<f64>) -> Bound<'py, PyAny> {
    PyArray1::from_slice(py, v.as_slice()).into_any()
}

#[pymethods]
impl PyCommand {
    /// "effort", "setpoint" or "blend".
    #[getter]
    fn kind(&self) -> &'static str {
        match self.cmd {
            Cmd::Mass(Command::Effort(_)) | Cmd::Arm(Command::Effort(_)) => "effort",
            Cmd::Mass(Command::Blend { .. }) | Cmd::Arm(Command::Blend { .. }) => "blend",
            _ => "setpoint",
        }
    }

    /// The admittance share of the command: 0 for an effort, 1 for a set-point, n for a blend.
    #[getter]
    fn weight(&self) -> f64 {
        match self.cmd {
            Cmd::Mass(Command::Effort(_)) | Cmd::Arm(Command::Effort(_)) => 0.0,
            Cmd::Mass(Command::Blend { weight, .. }) | Cmd::Arm(Command::Blend { weight, .. }) => {
                weight
            }
            _ => 1.0,
        }
    }

    /// The force (N, mass) or joint torques (N m, ndarray(2), arm); None for a set-point.
    #[getter]
    fn effort<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Ok(match self.cmd {
            Cmd::Mass(Command::Effort(f) | Command::Blend { effort: f, .. }) => {
                Some(f.into_pyobject(py)?.into_any())
            }
            Cmd::Arm(Command::Effort(tau) | Command::Blend { effort: tau, .. }) => {
                Some(vec2(py, tau))
            }
            _ => None,
        })
    }

    /// The set-point at t_k: x_d (m, mass) or q_d (rad, ndarray(2), arm); None for an effort.
    #[getter]
    fn position<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Ok(match self.cmd {
            Cmd::Mass(Command::Setpoint(sp) | Command::Blend { setpoint: sp, .. }) => {
                Some(sp.x.into_pyobject(py)?.into_any())
            }
            Cmd::Arm(Command::Setpoint(sp) | Command::Blend { setpoint: sp, .. }) => {
                Some(vec2(py, sp.q))
            }
            _ => None,
        })
    }

    /// The set-point's rate at t_k: ẋ_d (m/s, mass) or q̇_d (rad/s, ndarray(2), arm); None for
    /// an effort.
    #[getter]
    fn velocity<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        Ok(match self.cmd {
            Cmd::Mass(Command::Setpoint(sp) | Command::Blend { setpoint: sp, .. }) => {
                Some(sp.v.into_pyobject(py)?.into_any())
            }
            Cmd::Arm(Command::Setpoint(sp) | Command::Blend { setpoint: sp, .. }) => {
                Some(vec2(py, sp.q_dot))
            }
            _ => None,
        })
    }

    fn __repr__(&self) -> String {
        match self.cmd {
            Cmd::Mass(Command::Effort(f)) => format!("Command(kind='effort', effort={f})"),
            Cmd::Mass(Command::Setpoint(MassSetpoint { x, v })) => {
                format!("Command(kind='setpoint', position={x}, velocity={v})")
            }
            Cmd::Arm(Command::Effort(t)) => {
                format!("Command(kind='effort', effort=[{}, {}])", t[0], t[1])
            }
            Cmd::Arm(Command::Setpoint(ArmSetpoint { q, q_dot })) => format!(
                "Command(kind='setpoint', position=[{}, {}], velocity=[{}, {}])",
                q[0], q[1], q_dot[0], q_dot[1]
            ),
            Cmd::Mass(Command::Blend {
                effort,
                setpoint: MassSetpoint { x, v },
                weight,
            }) => format!(
                "Command(kind='blend', effort={effort}, position={x}, velocity={v}, weight={weight})"
            ),
            Cmd::Arm(Command::Blend {
                effort,
                setpoint: ArmSetpoint { q, q_dot },
                weight,
            }) => format!(
                "Command(kind='blend', effort=[{}, {}], position=[{}, {}], velocity=[{}, {}], weight={weight})",
                effort[0], effort[1], q[0], q[1], q_dot[0], q_dot[1]
            ),
        }
    }
}

/// A finite float argument `name` of `method`.
fn scalar(v: &Bound<'_, PyAny>, method: &str, name: &str, plant: &str) -> PyResult<f64> {
    finite(scalar_any(v, method, name, plant)?, method, name)
}

/// A float argument `name` of `method`, finite or not (for the safety layer to judge).
fn scalar_any(v: &Bound<'_, PyAny>, method: &str, name: &str, plant: &str) -> PyResult<f64> {
    let x: f64 = v.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "{method}: {name} must be a float for the {plant} plant, got {} {}",
            type_name(v),
            v.repr().map_or_else(|_| "?".into(), |r| r.to_string())
        ))
    })?;
    Ok(x)
}

fn finite(x: f64, method: &str, name: &str) -> PyResult<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(PyValueError::new_err(format!(
            "{method}: {name} = {x} is not finite"
        )))
    }
}

/// A 2-vector argument `name`: any sequence or ndarray of two finite floats.
fn pair(v: &Bound<'_, PyAny>, method: &str, name: &str, what: &str) -> PyResult<Vector2<f64>> {
    let p = pair_any(v, method, name, what)?;
    Ok(Vector2::new(
        finite(p[0], method, &format!("{name}[0]"))?,
        finite(p[1], method, &format!("{name}[1]"))?,
    ))
}

/// A 2-vector argument `name`, finite or not (for the safety layer to judge).
fn pair_any(v: &Bound<'_, PyAny>, method: &str, name: &str, what: &str) -> PyResult<Vector2<f64>> {
    // An ndarray's elements are read by copy (no borrow bookkeeping, no allocation).
    let got = if let Ok(a) = v.cast::<PyArray1<f64>>() {
        let n = PyUntypedArrayMethods::len(a);
        match (n, a.get_owned([0]), a.get_owned([1])) {
            (2, Some(x), Some(y)) => Ok([x, y]),
            _ => Err(format!("an array of shape ({n},)")),
        }
    } else if let Ok(a) = v.extract::<[f64; 2]>() {
        Ok(a)
    } else {
        let shape = v
            .getattr("shape")
            .ok()
            .and_then(|s| s.repr().ok())
            .map(|s| format!("{} of shape {s}", type_name(v)));
        Err(shape.unwrap_or_else(|| {
            format!(
                "{} {}",
                type_name(v),
                v.repr().map_or_else(|_| "?".into(), |r| r.to_string())
            )
        }))
    };
    match got {
        Ok([a, b]) => Ok(Vector2::new(a, b)),
        Err(g) => Err(PyValueError::new_err(format!(
            "{method}: {name} must be {what} (2 floats, a sequence or ndarray of shape (2,)) for \
             the arm plant, got {g}"
        ))),
    }
}

fn control_error(e: CoreControlError, t: f64) -> PyErr {
    let reason = match e.reason {
        FaultReason::Unreachable => "the set-point is outside the arm's reachable workspace",
        FaultReason::Singular => "the set-point is at a singular configuration",
    };
    ControlError::new_err(format!(
        "update at t = {t}: {reason} (position [{}, {}] m)",
        e.position[0], e.position[1]
    ))
}

/// The reference `(x0, v0, a0)` given to `update`, or the scenario's command at `t`.
fn reference(
    r: Option<&Bound<'_, PyAny>>,
    command: &CommandProfile,
    t: f64,
    allow_nan: bool,
) -> PyResult<Ref1> {
    let Some(r) = r.filter(|r| !r.is_none()) else {
        return Ok(command.eval(t));
    };
    let (pos, vel, acc): (f64, f64, f64) = r.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "update: reference must be None or a tuple (x0, v0, a0) of floats (m, m/s, m/s² \
             along the wall normal), got {} {}",
            type_name(r),
            r.repr().map_or_else(|_| "?".into(), |s| s.to_string())
        ))
    })?;
    if allow_nan {
        return Ok(Ref1 { pos, vel, acc });
    }
    Ok(Ref1 {
        pos: finite(pos, "update", "reference[0]")?,
        vel: finite(vel, "update", "reference[1]")?,
        acc: finite(acc, "update", "reference[2]")?,
    })
}

fn fault_dict<'py>(py: Python<'py>, f: &SafetyFault) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kind", f.kind.name())?;
    d.set_item("time", f.time)?;
    d.set_item(
        "age",
        match f.kind {
            FaultKind::Stale(a) => a,
            _ => 0.0,
        },
    )?;
    Ok(d)
}

fn policy_of<L, I>(c: &AnyController<L, I>) -> Option<&Policy>
where
    I: impadm::plant::Interface,
    L: impadm::control::SwitchedLaws<I>,
{
    match c {
        AnyController::Hybrid(h) => Some(h.policy()),
        _ => None,
    }
}

#[pymethods]
impl Controller {
    #[new]
    #[pyo3(signature = (scenario, run=None, *, set=None))]
    fn new(
        scenario: &Bound<'_, PyAny>,
        run: Option<&Bound<'_, PyAny>>,
        set: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let (scenario, _) = input::load(scenario, set)?;
        let i = match run {
            Some(r) => input::run_index(&scenario, r)?,
            None => 0,
        };
        let run = &scenario.runs[i];
        let invalid =
            |e: impadm::ParamError| ScenarioError::new_err(format!("run \"{}\": {e}", run.name));
        let (inner, sample_period) = match &run.setup {
            Setup::Mass(s) => {
                s.validate().map_err(invalid)?;
                let controller = guarded(
                    s.laws(),
                    &run.controller,
                    &s.sim.timing,
                    impadm::mass::POLICY_INPUTS,
                    &s.safety,
                )
                .map_err(invalid)?;
                let inner = Inner::Mass {
                    controller,
                    plant: s.plant(),
                    command: s.command.clone(),
                };
                (inner, s.sim.timing.sample_period)
            }
            Setup::Arm(s) => {
                s.validate().map_err(invalid)?;
                let controller = guarded(
                    s.laws(),
                    &run.controller,
                    &s.sim.timing,
                    impadm::arm::POLICY_INPUTS,
                    &s.safety,
                )
                .map_err(invalid)?;
                let inner = Inner::Arm {
                    controller,
                    plant: s.plant(),
                    command: s.command.clone(),
                    wall: s.wall(),
                };
                (inner, s.sim.timing.sample_period)
            }
        };
        Ok(Self {
            inner,
            name: run.name.clone(),
            sample_period,
        })
    }

    /// "mass" or "arm".
    #[getter]
    fn plant(&self) -> &'static str {
        match self.inner {
            Inner::Mass { .. } => "mass",
            Inner::Arm { .. } => "arm",
        }
    }

    /// Returns to the state before the first update (as at the start of a run).
    fn reset(&mut self) {
        match &mut self.inner {
            Inner::Mass { controller, .. } => controller.reset(),
            Inner::Arm { controller, .. } => controller.reset(),
        }
    }

    /// update(t, position, velocity, force, reference=None, *, force_time=None) -> Command
    ///
    /// One sample: the measured kinematics and the MEASURED contact force at t (the caller
    /// applies the sensor's delay and noise). Mass: position x (m), velocity ẋ (m/s), force F̃
    /// (N) as floats. Arm: position q (rad), velocity q̇ (rad/s), force (F_x, F_y) (N, base
    /// frame), each any sequence or ndarray of 2 floats. `reference` is None (the scenario's
    /// command x_0, ẋ_0, ẍ_0 at t) or a tuple (x0, v0, a0) along the wall normal.
    ///
    /// Without a `[safety]` guard a non-finite input is a ValueError and a control error (the
    /// arm's set-point unreachable or singular) a ControlError. With one, both are faults of the
    /// safety layer: the command is then the fallback's, and `fault` says what happened;
    /// `force_time` (default t) is when the force was measured, for `stale_after`.
    #[pyo3(signature = (t, position, velocity, force, reference=None, *, force_time=None))]
    fn update(
        &mut self,
        t: f64,
        position: &Bound<'_, PyAny>,
        velocity: &Bound<'_, PyAny>,
        force: &Bound<'_, PyAny>,
        reference: Option<&Bound<'_, PyAny>>,
        force_time: Option<f64>,
    ) -> PyResult<PyCommand> {
        let t = finite(t, "update", "t")?;
        // With a guard on the safety layer judges the measurements; without, a bad one is a
        // ValueError here (the layer is then transparent).
        let g = self.guarded();
        let stamp = force_time.unwrap_or(t);
        let cmd = match &mut self.inner {
            Inner::Mass {
                controller,
                command,
                ..
            } => {
                let read = if g { scalar_any } else { scalar };
                let input = Input {
                    t,
                    kin: MassKinematics {
                        x: read(position, "update", "position", "mass")?,
                        v: read(velocity, "update", "velocity", "mass")?,
                    },
                    force: read(force, "update", "force", "mass")?,
                    reference: self::reference(reference, command, t, g)?,
                };
                Cmd::Mass(
                    controller
                        .update_stamped(&input, stamp)
                        .map_err(|e| control_error(e, t))?,
                )
            }
            Inner::Arm {
                controller,
                plant,
                command,
                ..
            } => {
                let read = if g { pair_any } else { pair };
                let input = Input {
                    t,
                    kin: ArmKinematics {
                        q: read(position, "update", "position", "q")?,
                        q_dot: read(velocity, "update", "velocity", "q̇")?,
                    },
                    force: read(force, "update", "force", "(F_x, F_y)")?,
                    reference: plant.reference(self::reference(reference, command, t, g)?),
                };
                Cmd::Arm(
                    controller
                        .update_stamped(&input, stamp)
                        .map_err(|e| control_error(e, t))?,
                )
            }
        };
        Ok(PyCommand { cmd })
    }

    /// The safety layer's latched fault as a dict (`kind`: "kinematics", "force", "reference",
    /// "stale", "control" or "command"; `time` (s); `age` (s, for "stale", else 0.0)), or None.
    #[getter]
    fn fault<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let f = match &self.inner {
            Inner::Mass { controller, .. } => controller.fault(),
            Inner::Arm { controller, .. } => controller.fault(),
        };
        f.map(|f| fault_dict(py, &f)).transpose()
    }

    /// clear_fault() -> dict | None
    ///
    /// Clears a latched fault (the controller restarts, reset, from the next measurements) and
    /// returns it; None if there was none.
    fn clear_fault<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let f = match &mut self.inner {
            Inner::Mass { controller, .. } => controller.clear_fault(),
            Inner::Arm { controller, .. } => controller.clear_fault(),
        };
        f.map(|f| fault_dict(py, &f)).transpose()
    }

    /// How often each guard acted since the last reset: a dict of `saturated`, `rate_limited`,
    /// `faults`, `fallback` (samples commanded by the fallback) and `recoveries`.
    #[getter]
    fn activity<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let a = match &self.inner {
            Inner::Mass { controller, .. } => controller.activity(),
            Inner::Arm { controller, .. } => controller.activity(),
        };
        let d = PyDict::new(py);
        d.set_item("saturated", a.saturated)?;
        d.set_item("rate_limited", a.rate_limited)?;
        d.set_item("faults", a.faults)?;
        d.set_item("fallback", a.fallback)?;
        d.set_item("recoveries", a.recoveries)?;
        Ok(d)
    }

    /// Whether the scenario's `[safety]` turns a guard on.
    #[getter]
    fn guarded(&self) -> bool {
        match &self.inner {
            Inner::Mass { controller, .. } => !controller.params().is_off(),
            Inner::Arm { controller, .. } => !controller.params().is_off(),
        }
    }

    /// retarget(inertia, damping, stiffness, *, tangential=None)
    ///
    /// Changes the desired impedance M_d (kg), D_d (N s/m), K_d (N/m) without a bump: from the
    /// next update the parameters move linearly to these over the scenario's
    /// `safety.retarget_time` (0.1 s by default). For the arm they are the normal axis's;
    /// `tangential` is an optional (M_d, D_d, K_d) for the tangent (default: unchanged). A
    /// parameter that is not positive and finite is a ValueError naming it.
    #[pyo3(signature = (inertia, damping, stiffness, *, tangential=None))]
    fn retarget(
        &mut self,
        inertia: f64,
        damping: f64,
        stiffness: f64,
        tangential: Option<(f64, f64, f64)>,
    ) -> PyResult<()> {
        let t = TargetImpedance {
            inertia,
            damping,
            stiffness,
        };
        let bad = |e: impadm::ParamError| PyValueError::new_err(format!("retarget: {e}"));
        match &mut self.inner {
            Inner::Mass { controller, .. } => {
                if tangential.is_some() {
                    return Err(PyValueError::new_err(
                        "retarget: tangential is for the arm plant; the mass has one axis",
                    ));
                }
                controller.retarget(t).map_err(bad)
            }
            Inner::Arm { controller, .. } => {
                let now = controller.target();
                let tangential = tangential.map_or(now.tangential, |(m, d, k)| TargetImpedance {
                    inertia: m,
                    damping: d,
                    stiffness: k,
                });
                controller
                    .retarget(ArmTarget {
                        normal: t,
                        tangential,
                    })
                    .map_err(bad)
            }
        }
    }

    /// drive(cmd, t, t_k, position, velocity) -> float | ndarray
    ///
    /// The drive's force (mass, N) or joint torques (arm, ndarray(2), N m) at time t within the
    /// sample that started at t_k, under `cmd` (a Command from `update`), at the plant's state:
    /// the effort held, or the servo k_p (x_d + ẋ_d (t − t_k) − x) − k_v ẋ (the arm's joint
    /// servo adds the model compensation Ĉ q̇ + Ĝ). This is the core's effort function, the one
    /// the simulator evaluates at every RK4 stage.
    fn drive<'py>(
        &self,
        py: Python<'py>,
        cmd: &Bound<'py, PyAny>,
        t: f64,
        t_k: f64,
        position: &Bound<'py, PyAny>,
        velocity: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let c = cmd.cast::<PyCommand>().map_err(|_| {
            PyTypeError::new_err(format!(
                "drive: cmd must be an impadm.Command returned by update, got {}",
                type_name(cmd)
            ))
        })?;
        match (&self.inner, c.get().cmd) {
            (Inner::Mass { plant, .. }, Cmd::Mass(u)) => {
                let x = scalar(position, "drive", "position", "mass")?;
                let v = scalar(velocity, "drive", "velocity", "mass")?;
                let f = plant.effort(t, &Vector2::new(x, v), &u, t_k);
                Ok(f.into_pyobject(py)?.into_any())
            }
            (Inner::Arm { plant, .. }, Cmd::Arm(u)) => {
                let q = pair(position, "drive", "position", "q")?;
                let q_dot = pair(velocity, "drive", "velocity", "q̇")?;
                let state = Vector4::new(q[0], q[1], q_dot[0], q_dot[1]);
                Ok(vec2(py, plant.effort(t, &state, &u, t_k)))
            }
            _ => Err(PyValueError::new_err(format!(
                "drive: cmd is a command of another plant than this {} controller's",
                self.plant()
            ))),
        }
    }

    /// The duty cycle in effect at the last update (quantised): 0 for impedance, 1 for
    /// admittance.
    #[getter]
    fn duty(&self) -> f64 {
        match &self.inner {
            Inner::Mass { controller, .. } => controller.duty(),
            Inner::Arm { controller, .. } => controller.duty(),
        }
    }

    /// The phase of the last update: "impedance" or "admittance".
    #[getter]
    fn phase(&self) -> &'static str {
        let p = match &self.inner {
            Inner::Mass { controller, .. } => controller.phase(),
            Inner::Arm { controller, .. } => controller.phase(),
        };
        match p {
            Phase::Impedance => "impedance",
            Phase::Admittance => "admittance",
        }
    }

    /// The online stiffness estimate of an estimated-map policy (also under the supervisor), as
    /// a dict with `stiffness` (N/m), `stiffness_std` (N/m), `rest_position` (m) and `samples`;
    /// None for other controllers.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let policy = match &self.inner {
            Inner::Mass { controller, .. } => policy_of(controller.inner()),
            Inner::Arm { controller, .. } => policy_of(controller.inner()),
        };
        let Some(e) = policy.and_then(Policy::estimate) else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("stiffness", e.stiffness)?;
        d.set_item("stiffness_std", e.stiffness_std)?;
        d.set_item("rest_position", e.rest_position)?;
        d.set_item("samples", e.samples)?;
        Ok(Some(d))
    }

    /// The contact point p_c (m, ndarray(2), base frame) for the arm; 0.0 for the mass.
    #[getter]
    fn contact_point<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.inner {
            Inner::Mass { .. } => Ok(0.0f64.into_pyobject(py)?.into_any()),
            Inner::Arm { wall, .. } => Ok(vec2(py, wall.contact())),
        }
    }

    /// The wall normal n̂ (ndarray(2), base frame) for the arm; 1.0 for the mass.
    #[getter]
    fn normal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.inner {
            Inner::Mass { .. } => Ok(1.0f64.into_pyobject(py)?.into_any()),
            Inner::Arm { wall, .. } => Ok(vec2(py, wall.normal())),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Controller(name={:?}, plant={:?}, sample_period={})",
            self.name,
            self.plant(),
            self.sample_period
        )
    }
}
