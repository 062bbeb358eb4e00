//! Every parameter of a 1-DOF run in one value.

use super::{MassIo, MassLaws, MassParams, MassPlant, ServoGains};
use crate::contact::Contact;
use crate::control::{AnyController, Controller, ControllerKind, ControllerSpec, Hybrid};
use crate::error::{ParamError, positive};
use crate::policy::DutyPolicy;
use crate::profile::{CommandProfile, Stiffness};
use crate::safety::{GuardRecord, SafetyParams, guarded};
use crate::sim::{Observer, Outcome, SimConfig, Task, simulate};
use crate::target::TargetImpedance;

/// A complete 1-DOF experiment: plant, model, controller gains, environment, command, clocks.
#[derive(Debug, Clone, PartialEq)]
pub struct MassSetup {
    /// The true mass and friction.
    pub plant: MassParams,
    /// `m̂`, the controllers' model mass (kg).
    pub model_mass: f64,
    /// The desired impedance.
    pub target: TargetImpedance,
    /// The drive's servo gains.
    pub servo: ServoGains,
    /// The environment `k_e(t)`.
    pub stiffness: Stiffness,
    /// The contact law and gap (MODEL §6a): the thesis's bilateral spring by default.
    pub contact: Contact,
    /// The commanded virtual position.
    pub command: CommandProfile,
    /// Clocks, sensor, seed, duration.
    pub sim: SimConfig,
    /// The safety layer's guards (MODEL §17): all off by default.
    pub safety: SafetyParams,
}

impl MassSetup {
    /// The thesis's nominal 1-DOF experiment (§2.7, MODEL §4) at constant stiffness `ke`, a step
    /// of 0.5 m at `t = 0`, 1 s, seed 0.
    pub fn nominal(ke: f64) -> Self {
        Self {
            plant: MassParams::NOMINAL,
            model_mass: 0.8,
            target: TargetImpedance::nominal_mass(),
            servo: ServoGains::nominal(),
            stiffness: Stiffness::Constant(ke),
            contact: Contact::BILATERAL,
            command: CommandProfile::step(0.5),
            sim: SimConfig::nominal(),
            safety: SafetyParams::OFF,
        }
    }

    /// The ideal case (MODEL §10, thesis fig 4.6): `m̂ = m`, no friction, no delay, no noise.
    pub fn ideal(ke: f64) -> Self {
        let mut s = Self::nominal(ke);
        s.model_mass = s.plant.mass;
        s.plant.viscous = 0.0;
        s.plant.coulomb = 0.0;
        s.sim.sensor = crate::sensor::SensorParams::IDEAL;
        s
    }

    /// Checks every parameter; field names are those of the scenario file.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.plant.validate().map_err(|e| e.within("mass"))?;
        positive("mass.model_mass", self.model_mass)?;
        self.target.validate().map_err(|e| e.within("target"))?;
        self.servo.validate().map_err(|e| e.within("servo"))?;
        self.stiffness
            .validate()
            .map_err(|e| e.within("environment"))?;
        self.contact
            .validate()
            .map_err(|e| e.within("environment"))?;
        self.command.validate().map_err(|e| e.within("command"))?;
        self.sim.validate().map_err(|e| match e.field.as_str() {
            "divergence_bound" => e,
            _ => e.within("sensor"),
        })?;
        self.target
            .check_step(self.sim.timing.plant_step(), self.stiffness.max())
            .map_err(|e| e.within("target"))?;
        self.safety
            .validate(self.sim.timing.sample_period)
            .map_err(|e| e.within("safety"))?;
        Ok(())
    }

    /// The plant (true parameters).
    pub fn plant(&self) -> MassPlant {
        MassPlant {
            params: self.plant,
            servo: self.servo,
            stiffness: self.stiffness.clone(),
            contact: self.contact,
        }
    }

    /// The control laws (model parameters).
    pub fn laws(&self) -> MassLaws {
        MassLaws::new(
            self.model_mass,
            self.target,
            self.servo,
            self.sim.timing.sample_period,
        )
    }

    /// The task: the command and the desired impedance that defines the reference.
    pub fn task(&self) -> Task {
        Task {
            command: self.command.clone(),
            target: self.target,
        }
    }

    /// Runs a fixed-duty controller after validating the setup.
    pub fn run(&self, kind: ControllerKind) -> Result<Outcome, ParamError> {
        self.run_observed(kind, &mut ())
    }

    /// Runs a fixed-duty controller with an observer, after validating the setup.
    pub fn run_observed<O: Observer<MassPlant>>(
        &self,
        kind: ControllerKind,
        observer: &mut O,
    ) -> Result<Outcome, ParamError> {
        self.run_spec(&kind.into(), observer)
    }

    /// Runs any controller with an observer, after validating the setup and the policy, inside
    /// the safety layer when any guard is on (a duty in [0, 1]; a network with this plant's
    /// inputs: x, ẋ, F̃).
    pub fn run_spec<O: Observer<MassPlant>>(
        &self,
        spec: &ControllerSpec,
        observer: &mut O,
    ) -> Result<Outcome, ParamError> {
        Ok(self.run_spec_record(spec, observer)?.0)
    }

    /// [`run_spec`](Self::run_spec), with what the safety layer did (`None` when no guard is
    /// on).
    pub fn run_spec_record<O: Observer<MassPlant>>(
        &self,
        spec: &ControllerSpec,
        observer: &mut O,
    ) -> Result<(Outcome, Option<GuardRecord>), ParamError> {
        self.validate()?;
        if self.safety.is_off() {
            let mut c =
                AnyController::new(self.laws(), spec, &self.sim.timing, super::POLICY_INPUTS)?;
            return Ok((self.run_with(&mut c, observer), None));
        }
        let mut c = guarded(
            self.laws(),
            spec,
            &self.sim.timing,
            super::POLICY_INPUTS,
            &self.safety,
        )?;
        let out = self.run_with(&mut c, observer);
        Ok((out, Some(c.record())))
    }

    /// Runs the hybrid with duty policy `policy` (no validation: for inner loops).
    pub fn run_hybrid<D: DutyPolicy, O: Observer<MassPlant>>(
        &self,
        policy: D,
        observer: &mut O,
    ) -> Outcome {
        let mut c = Hybrid::for_timing(self.laws(), policy, &self.sim.timing);
        self.run_with(&mut c, observer)
    }

    /// Runs any 1-DOF controller (no validation: for inner loops).
    pub fn run_with<C: Controller<MassIo>, O: Observer<MassPlant>>(
        &self,
        controller: &mut C,
        observer: &mut O,
    ) -> Outcome {
        simulate(&self.plant(), controller, &self.task(), &self.sim, observer)
    }
}
