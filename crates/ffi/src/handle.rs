//! The Rust side of a handle: a controller of either plant with what it needs to answer the C
//! calls (the plant for the drive's servo law and the reference mapping, the command profile for
//! a NULL reference). Safe code only; `api.rs` holds the `extern "C"` shims.

use crate::error::{Failure, IMPADM_ERROR_INVALID_PARAMETER, IMPADM_ERROR_NO_SUCH_RUN};
use crate::error::{IMPADM_ERROR_SCENARIO, IMPADM_ERROR_SINGULAR, IMPADM_ERROR_UNREACHABLE};
use impadm::arm::{ArmIo, ArmKinematics, ArmLaws, ArmPlant, ArmSetpoint, ArmSetup};
use impadm::control::{AnyController, ControlError, Controller, ControllerSpec, Phase};
use impadm::error::FaultReason;
use impadm::mass::{MassIo, MassKinematics, MassLaws, MassPlant, MassSetpoint, MassSetup};
use impadm::plant::{Command, Input, IoCommand, Plant};
use impadm::profile::{CommandProfile, Ref1};
use impadm::timing::Timing;
use impadm_scenario::Setup;
use nalgebra::{Vector2, Vector4};

/// The feature names the networks of each plant take (as `MassSetup::run_spec` and
/// `ArmSetup::run_spec` name them).
const MASS_INPUTS: &str = "x, ẋ, F̃";
const ARM_INPUTS: &str = "x, ẋ, F_x, y, ẏ, F_y";

/// A 1-DOF controller with its plant's drive and its command.
pub(crate) struct MassController {
    pub(crate) controller: AnyController<MassLaws, MassIo>,
    pub(crate) plant: MassPlant,
    pub(crate) command: CommandProfile,
    pub(crate) timing: Timing,
}

/// An arm controller with its plant's drive and wall, and its command.
pub(crate) struct ArmController {
    pub(crate) controller: AnyController<ArmLaws, ArmIo>,
    pub(crate) plant: ArmPlant,
    pub(crate) command: CommandProfile,
    pub(crate) timing: Timing,
}

/// What an `impadm_controller *` points to.
#[allow(clippy::large_enum_variant)] // one per handle, boxed once
pub(crate) enum Handle {
    Mass(MassController),
    Arm(ArmController),
}

fn param(e: impadm::ParamError) -> Failure {
    Failure::new(IMPADM_ERROR_INVALID_PARAMETER, e.to_string())
}

impl MassController {
    /// The controller `spec` names for `setup`, after validating both.
    pub(crate) fn new(setup: &MassSetup, spec: &ControllerSpec) -> Result<Self, Failure> {
        setup.validate().map_err(param)?;
        let controller = AnyController::new(setup.laws(), spec, &setup.sim.timing, MASS_INPUTS)
            .map_err(param)?;
        Ok(Self {
            controller,
            plant: setup.plant(),
            command: setup.command.clone(),
            timing: setup.sim.timing,
        })
    }

    /// One sample: the command for `(t, x, v, force)` with `reference` (or the command profile
    /// at `t`). Inputs are checked finite by the caller.
    #[inline]
    pub(crate) fn update(
        &mut self,
        t: f64,
        kin: MassKinematics,
        force: f64,
        reference: Option<Ref1>,
    ) -> Result<IoCommand<MassIo>, Failure> {
        let r = reference.unwrap_or_else(|| self.command.eval(t));
        let input = Input {
            t,
            kin,
            force,
            reference: self.plant.reference(r),
        };
        self.controller.update(&input).map_err(control)
    }

    /// The drive's force (eq 2.6) at `(t, x, v)` tracking `setpoint` issued at `t_k`: the
    /// plant's own servo law.
    pub(crate) fn servo(&self, t: f64, t_k: f64, kin: MassKinematics, sp: MassSetpoint) -> f64 {
        let state = nalgebra::Vector2::new(kin.x, kin.v);
        self.plant.effort(t, &state, &Command::Setpoint(sp), t_k)
    }
}

impl ArmController {
    /// The controller `spec` names for `setup`, after validating both.
    pub(crate) fn new(setup: &ArmSetup, spec: &ControllerSpec) -> Result<Self, Failure> {
        setup.validate().map_err(param)?;
        let controller =
            AnyController::new(setup.laws(), spec, &setup.sim.timing, ARM_INPUTS).map_err(param)?;
        Ok(Self {
            controller,
            plant: setup.plant(),
            command: setup.command.clone(),
            timing: setup.sim.timing,
        })
    }

    /// One sample, as [`MassController::update`]; the 1-D reference is along the wall's normal
    /// from the contact point (mapped by the plant, as the simulator does).
    #[inline]
    pub(crate) fn update(
        &mut self,
        t: f64,
        kin: ArmKinematics,
        force: Vector2<f64>,
        reference: Option<Ref1>,
    ) -> Result<IoCommand<ArmIo>, Failure> {
        let r = reference.unwrap_or_else(|| self.command.eval(t));
        let input = Input {
            t,
            kin,
            force,
            reference: self.plant.reference(r),
        };
        self.controller.update(&input).map_err(control)
    }

    /// The drive's joint torques (eq 3.16, with the model's `Ĉ q̇ + Ĝ`) at `(t, q, q̇)` tracking
    /// `setpoint` issued at `t_k`: the plant's own servo law.
    pub(crate) fn servo(&self, t: f64, t_k: f64, kin: ArmKinematics, sp: ArmSetpoint) -> [f64; 2] {
        let state = Vector4::new(kin.q[0], kin.q[1], kin.q_dot[0], kin.q_dot[1]);
        let tau = self.plant.effort(t, &state, &Command::Setpoint(sp), t_k);
        [tau[0], tau[1]]
    }
}

/// A control error as a status (an error path: the message allocates).
#[cold]
fn control(e: ControlError) -> Failure {
    let (status, what) = match e.reason {
        FaultReason::Unreachable => (IMPADM_ERROR_UNREACHABLE, "set-point outside the workspace"),
        FaultReason::Singular => (IMPADM_ERROR_SINGULAR, "singular Jacobian at the set-point"),
    };
    Failure::new(
        status,
        format!(
            "{what} (position ({:.4}, {:.4}) m); the controller's state is undefined until \
             impadm_controller_reset",
            e.position[0], e.position[1]
        ),
    )
}

impl Handle {
    /// The handle of run `run` (or the first run) of a scenario text; files it names are
    /// relative to the current folder.
    pub(crate) fn from_scenario(text: &str, run: Option<&str>) -> Result<Self, Failure> {
        let scenario = impadm_scenario::load_str(text, &[])
            .map_err(|e| Failure::new(IMPADM_ERROR_SCENARIO, e.to_string()))?;
        Self::from_loaded(&scenario, run)
    }

    /// The handle of run `run` (or the first run) of a scenario file; files it names are
    /// relative to its folder.
    pub(crate) fn from_scenario_file(path: &str, run: Option<&str>) -> Result<Self, Failure> {
        let scenario = impadm_scenario::load_file(std::path::Path::new(path), &[])
            .map_err(|e| Failure::new(IMPADM_ERROR_SCENARIO, e.to_string()))?;
        Self::from_loaded(&scenario, run)
    }

    fn from_loaded(
        scenario: &impadm_scenario::Scenario,
        run: Option<&str>,
    ) -> Result<Self, Failure> {
        let chosen = match run {
            None => scenario.runs.first(),
            Some(name) => scenario.runs.iter().find(|r| r.name == name),
        };
        let Some(run) = chosen else {
            let names: Vec<&str> = scenario.runs.iter().map(|r| r.name.as_str()).collect();
            return Err(Failure::new(
                IMPADM_ERROR_NO_SUCH_RUN,
                format!(
                    "the scenario has no run named \"{}\" (runs: {})",
                    run.unwrap_or(""),
                    names.join(", ")
                ),
            ));
        };
        Ok(match &run.setup {
            Setup::Mass(s) => Handle::Mass(MassController::new(s, &run.controller)?),
            Setup::Arm(s) => Handle::Arm(ArmController::new(s, &run.controller)?),
        })
    }

    pub(crate) fn timing(&self) -> &Timing {
        match self {
            Handle::Mass(c) => &c.timing,
            Handle::Arm(c) => &c.timing,
        }
    }

    pub(crate) fn duty(&self) -> f64 {
        match self {
            Handle::Mass(c) => c.controller.duty(),
            Handle::Arm(c) => c.controller.duty(),
        }
    }

    pub(crate) fn phase(&self) -> Phase {
        match self {
            Handle::Mass(c) => c.controller.phase(),
            Handle::Arm(c) => c.controller.phase(),
        }
    }

    pub(crate) fn reset(&mut self) {
        match self {
            Handle::Mass(c) => c.controller.reset(),
            Handle::Arm(c) => c.controller.reset(),
        }
    }

    pub(crate) fn command_at(&self, t: f64) -> Ref1 {
        match self {
            Handle::Mass(c) => c.command.eval(t),
            Handle::Arm(c) => c.command.eval(t),
        }
    }
}
