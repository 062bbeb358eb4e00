//! The Rust side of a handle: a controller of either plant with what it needs to answer the C
//! calls (the plant for the drive's servo law and the reference mapping, the command profile for
//! a NULL reference). Safe code only; `api.rs` holds the `extern "C"` shims.

use crate::error::{Failure, IMPADM_ERROR_INVALID_PARAMETER, IMPADM_ERROR_NO_SUCH_RUN};
use crate::error::{IMPADM_ERROR_SCENARIO, IMPADM_ERROR_SINGULAR, IMPADM_ERROR_UNREACHABLE};
use impadm::arm::{ArmIo, ArmKinematics, ArmLaws, ArmPlant, ArmSetpoint, ArmSetup, ArmTarget};
use impadm::control::{
    AnyController, ControlError, Controller, ControllerSpec, Phase, SwitchedLaws,
};
use impadm::error::FaultReason;
use impadm::mass::{MassIo, MassKinematics, MassLaws, MassPlant, MassSetpoint, MassSetup};
use impadm::plant::IoInput;
use impadm::plant::{Command, Input, IoCommand, Plant};
use impadm::profile::{CommandProfile, Ref1};
use impadm::safety::{
    GuardActivity, GuardSignals, Guarded, Retarget, SafetyFault, SafetyParams, guarded,
};
use impadm::target::TargetImpedance;
use impadm::timing::Timing;
use impadm_scenario::Setup;
use nalgebra::{Vector2, Vector4};

/// The feature names the networks of each plant take (as `MassSetup::run_spec` and
/// `ArmSetup::run_spec` name them).
const MASS_INPUTS: &str = impadm::mass::POLICY_INPUTS;
const ARM_INPUTS: &str = impadm::arm::POLICY_INPUTS;

/// A controller inside the safety layer, with what it takes to rebuild it (`set_safety`).
///
/// With no guard on the core's [`Guarded`] is transparent (the wrapped controller's commands
/// and errors, exactly; the shims check the inputs finite); with a guard on, every measurement
/// goes to the guard: a non-finite or stale one, or a control error, latches a fault and the
/// fallback's command is returned.
pub(crate) struct Safe<L: SwitchedLaws<I> + Retarget, I: GuardSignals> {
    pub(crate) controller: Guarded<L, I, AnyController<L, I>>,
    /// The laws with the latest requested desired impedance (to rebuild).
    laws: L,
    spec: ControllerSpec,
    timing: Timing,
    inputs: &'static str,
}

impl<L, I> Safe<L, I>
where
    I: GuardSignals,
    L: SwitchedLaws<I> + Retarget + Clone,
{
    fn new(
        laws: L,
        spec: &ControllerSpec,
        timing: &Timing,
        inputs: &'static str,
        params: &SafetyParams,
    ) -> Result<Self, Failure> {
        let controller = guarded(laws.clone(), spec, timing, inputs, params).map_err(param)?;
        Ok(Self {
            controller,
            laws,
            spec: spec.clone(),
            timing: *timing,
            inputs,
        })
    }

    /// One sample whose force was measured at `force_time`.
    #[inline]
    fn update(&mut self, input: &IoInput<I>, force_time: f64) -> Result<IoCommand<I>, Failure> {
        self.controller
            .update_stamped(input, force_time)
            .map_err(control)
    }

    /// Replaces the guards (the controller is rebuilt and reset; a retarget already requested
    /// is kept, complete). On an error the controller is unchanged.
    fn set_safety(&mut self, params: &SafetyParams) -> Result<(), Failure> {
        let rebuilt = Self::new(
            self.laws.clone(),
            &self.spec,
            &self.timing,
            self.inputs,
            params,
        )?;
        *self = rebuilt;
        Ok(())
    }

    /// Starts a bumpless change of the desired impedance.
    fn retarget(&mut self, target: L::Target) -> Result<(), Failure> {
        self.controller.retarget(target).map_err(param)?;
        self.laws.set_target(target);
        Ok(())
    }
}

impl<L, I> Safe<L, I>
where
    I: GuardSignals,
    L: SwitchedLaws<I> + Retarget,
{
    /// Whether any guard is on (then the guard, not the shim, judges the measurements).
    pub(crate) fn guards_on(&self) -> bool {
        !self.controller.params().is_off()
    }

    fn duty(&self) -> f64 {
        self.controller.duty()
    }

    fn phase(&self) -> Phase {
        self.controller.phase()
    }

    /// Back to the state before the first update (the fault and the counters too; a retarget
    /// in progress completes at once).
    fn reset(&mut self) {
        self.controller.reset();
    }
}

/// A 1-DOF controller with its plant's drive and its command.
pub(crate) struct MassController {
    pub(crate) safe: Safe<MassLaws, MassIo>,
    pub(crate) plant: MassPlant,
    pub(crate) command: CommandProfile,
    pub(crate) timing: Timing,
}

/// An arm controller with its plant's drive and wall, and its command.
pub(crate) struct ArmController {
    pub(crate) safe: Safe<ArmLaws, ArmIo>,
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
    /// The controller `spec` names for `setup` (with its `safety`), after validating both.
    pub(crate) fn new(setup: &MassSetup, spec: &ControllerSpec) -> Result<Self, Failure> {
        setup.validate().map_err(param)?;
        let safe = Safe::new(
            setup.laws(),
            spec,
            &setup.sim.timing,
            MASS_INPUTS,
            &setup.safety,
        )?;
        Ok(Self {
            safe,
            plant: setup.plant(),
            command: setup.command.clone(),
            timing: setup.sim.timing,
        })
    }

    /// One sample: the command for `(t, x, v, force)` with `reference` (or the command profile
    /// at `t`), the force measured at `force_time`. With no guard on, the inputs are checked
    /// finite by the caller.
    #[inline]
    pub(crate) fn update(
        &mut self,
        t: f64,
        kin: MassKinematics,
        force: f64,
        force_time: f64,
        reference: Option<Ref1>,
    ) -> Result<IoCommand<MassIo>, Failure> {
        let r = reference.unwrap_or_else(|| self.command.eval(t));
        let input = Input {
            t,
            kin,
            force,
            reference: self.plant.reference(r),
        };
        self.safe.update(&input, force_time)
    }

    /// The drive's force (eq 2.6) at `(t, x, v)` tracking `setpoint` issued at `t_k`: the
    /// plant's own servo law.
    pub(crate) fn servo(&self, t: f64, t_k: f64, kin: MassKinematics, sp: MassSetpoint) -> f64 {
        let state = nalgebra::Vector2::new(kin.x, kin.v);
        self.plant.effort(t, &state, &Command::Setpoint(sp), t_k)
    }

    /// Starts a bumpless change of `M_d, D_d, K_d`.
    pub(crate) fn retarget(&mut self, target: TargetImpedance) -> Result<(), Failure> {
        self.safe.retarget(target)
    }
}

impl ArmController {
    /// The controller `spec` names for `setup` (with its `safety`), after validating both.
    pub(crate) fn new(setup: &ArmSetup, spec: &ControllerSpec) -> Result<Self, Failure> {
        setup.validate().map_err(param)?;
        let safe = Safe::new(
            setup.laws(),
            spec,
            &setup.sim.timing,
            ARM_INPUTS,
            &setup.safety,
        )?;
        Ok(Self {
            safe,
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
        force_time: f64,
        reference: Option<Ref1>,
    ) -> Result<IoCommand<ArmIo>, Failure> {
        let r = reference.unwrap_or_else(|| self.command.eval(t));
        let input = Input {
            t,
            kin,
            force,
            reference: self.plant.reference(r),
        };
        self.safe.update(&input, force_time)
    }

    /// The drive's joint torques (eq 3.16, with the model's `Ĉ q̇ + Ĝ`) at `(t, q, q̇)` tracking
    /// `setpoint` issued at `t_k`: the plant's own servo law.
    pub(crate) fn servo(&self, t: f64, t_k: f64, kin: ArmKinematics, sp: ArmSetpoint) -> [f64; 2] {
        let state = Vector4::new(kin.q[0], kin.q[1], kin.q_dot[0], kin.q_dot[1]);
        let tau = self.plant.effort(t, &state, &Command::Setpoint(sp), t_k);
        [tau[0], tau[1]]
    }

    /// Starts a bumpless change of the desired impedance along the normal and the tangent.
    pub(crate) fn retarget(&mut self, target: ArmTarget) -> Result<(), Failure> {
        self.safe.retarget(target)
    }
}

/// A control error as a status (an error path: the message allocates).
#[cold]
fn control(e: ControlError) -> Failure {
    let (status, what) = match e.reason {
        FaultReason::Unreachable => (IMPADM_ERROR_UNREACHABLE, "set-point outside the workspace"),
        FaultReason::Singular => (IMPADM_ERROR_SINGULAR, "singular Jacobian at the set-point"),
    };
    let at = if e.position.iter().all(|p| p.is_finite()) {
        format!(" (position ({:.4}, {:.4}) m)", e.position[0], e.position[1])
    } else {
        String::new()
    };
    Failure::new(
        status,
        format!("{what}{at}; the controller's state is undefined until impadm_controller_reset"),
    )
}

/// Run `run` (or the first run) of a loaded scenario.
pub(crate) fn choose_run<'a>(
    scenario: &'a impadm_scenario::Scenario,
    run: Option<&str>,
) -> Result<&'a impadm_scenario::Run, Failure> {
    let chosen = match run {
        None => scenario.runs.first(),
        Some(name) => scenario.runs.iter().find(|r| r.name == name),
    };
    let Some(chosen) = chosen else {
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
    Ok(chosen)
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
        let run = choose_run(scenario, run)?;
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
            Handle::Mass(c) => c.safe.duty(),
            Handle::Arm(c) => c.safe.duty(),
        }
    }

    pub(crate) fn phase(&self) -> Phase {
        match self {
            Handle::Mass(c) => c.safe.phase(),
            Handle::Arm(c) => c.safe.phase(),
        }
    }

    pub(crate) fn reset(&mut self) {
        match self {
            Handle::Mass(c) => c.safe.reset(),
            Handle::Arm(c) => c.safe.reset(),
        }
    }

    /// Replaces the guards: the controller is rebuilt with `params` and reset.
    pub(crate) fn set_safety(&mut self, params: &SafetyParams) -> Result<(), Failure> {
        match self {
            Handle::Mass(c) => c.safe.set_safety(params),
            Handle::Arm(c) => c.safe.set_safety(params),
        }
    }

    /// The guards in use.
    pub(crate) fn safety(&self) -> SafetyParams {
        match self {
            Handle::Mass(c) => *c.safe.controller.params(),
            Handle::Arm(c) => *c.safe.controller.params(),
        }
    }

    /// The latched fault.
    pub(crate) fn fault(&self) -> Option<SafetyFault> {
        match self {
            Handle::Mass(c) => c.safe.controller.fault(),
            Handle::Arm(c) => c.safe.controller.fault(),
        }
    }

    /// Clears the latched fault (the wrapped controller restarts, reset).
    pub(crate) fn clear_fault(&mut self) -> Option<SafetyFault> {
        match self {
            Handle::Mass(c) => c.safe.controller.clear_fault(),
            Handle::Arm(c) => c.safe.controller.clear_fault(),
        }
    }

    /// How often each guard acted since creation or the last reset.
    pub(crate) fn activity(&self) -> GuardActivity {
        match self {
            Handle::Mass(c) => c.safe.controller.activity(),
            Handle::Arm(c) => c.safe.controller.activity(),
        }
    }

    pub(crate) fn command_at(&self, t: f64) -> Ref1 {
        match self {
            Handle::Mass(c) => c.command.eval(t),
            Handle::Arm(c) => c.command.eval(t),
        }
    }
}
