//! Every parameter of an arm run in one value.

use super::{
    ArmIo, ArmLaws, ArmParams, ArmPlant, ArmServo, ArmTarget, JointFriction, SINGULAR_DET, Wall,
};
use crate::contact::Contact;
use crate::control::{AnyController, Controller, ControllerKind, ControllerSpec, Hybrid};
use crate::error::{ParamError, finite};
use crate::policy::DutyPolicy;
use crate::profile::{CommandProfile, Stiffness};
use crate::safety::{GuardRecord, SafetyParams, guarded};
use crate::sim::{Observer, Outcome, SimConfig, Task, simulate};
use nalgebra::Vector2;

/// A complete arm experiment: arm, model, controller gains, wall, command, clocks.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSetup {
    /// The true arm.
    pub arm: ArmParams,
    /// The true joint friction.
    pub friction: JointFriction,
    /// `q(0)`, the configuration at rest at `t = 0` (rad); the wall's contact point is `p(q(0))`.
    pub initial: Vector2<f64>,
    /// The controllers' (and the drive's) model of the arm.
    pub model: ArmParams,
    /// The desired impedance in the environment frame.
    pub target: ArmTarget,
    /// The drive's joint servo gains.
    pub servo: ArmServo,
    /// α, the wall's inclination (rad): normal `n̂ = (cos α, −sin α)`.
    pub wall_angle: f64,
    /// The wall's stiffness `k_e(t)` along `n̂`.
    pub stiffness: Stiffness,
    /// The wall's contact law and gap along `n̂` (MODEL §6a): bilateral by default.
    pub contact: Contact,
    /// The commanded virtual position along `n̂`, from the contact point.
    pub command: CommandProfile,
    /// Clocks, sensor, seed, duration.
    pub sim: SimConfig,
    /// The safety layer's guards (MODEL §17): all off by default.
    pub safety: SafetyParams,
}

impl ArmSetup {
    /// The thesis's nominal 2-DOF experiment (§3.3, MODEL §5) at constant stiffness `ke`:
    /// `q(0) = (90°, −120°)`, α = 45°, model `M̂ = 0.8 M, m̂ = 0.9 m, Ĵ = 0.8 J`, friction on,
    /// a step of 0.5 m along `n̂` at `t = 0`, 1 s, seed 0.
    pub fn nominal(ke: f64) -> Self {
        Self {
            arm: ArmParams::NOMINAL,
            friction: JointFriction::NOMINAL,
            initial: Vector2::new(90f64.to_radians(), -120f64.to_radians()),
            model: ArmParams::nominal_model(),
            target: ArmTarget::nominal(),
            servo: ArmServo::nominal(),
            wall_angle: 45f64.to_radians(),
            stiffness: Stiffness::Constant(ke),
            contact: Contact::BILATERAL,
            command: CommandProfile::step(0.5),
            sim: SimConfig::nominal(),
            safety: SafetyParams::OFF,
        }
    }

    /// The ideal case (MODEL §10, the 2-DOF analogue of thesis fig 4.6): exact model, no friction,
    /// no delay, no noise.
    pub fn ideal(ke: f64) -> Self {
        let mut s = Self::nominal(ke);
        s.model = s.arm;
        s.friction = JointFriction::NONE;
        s.sim.sensor = crate::sensor::SensorParams::IDEAL;
        s
    }

    /// Checks every parameter; field names are those of the scenario file.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.arm.validate().map_err(|e| e.within("arm"))?;
        self.friction.validate().map_err(|e| e.within("arm"))?;
        finite("arm.initial_angle_1", self.initial[0])?;
        finite("arm.initial_angle_2", self.initial[1])?;
        let links = self.arm.linkage();
        let det = links.l1 * links.l2 * self.initial[1].sin();
        if det.abs() < SINGULAR_DET {
            return Err(ParamError::new(
                "arm.initial_angle_2",
                self.initial[1],
                format!("puts the arm at a singularity (|l1 l2 sin q2| < {SINGULAR_DET} m²)"),
            ));
        }
        self.model.validate().map_err(|e| e.within("model"))?;
        self.target.validate().map_err(|e| e.within("target"))?;
        self.servo.validate().map_err(|e| e.within("servo"))?;
        finite("environment.angle", self.wall_angle)?;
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
            .normal
            .check_step(self.sim.timing.plant_step(), self.stiffness.max())
            .map_err(|e| e.within("target.normal"))?;
        self.safety
            .validate(self.sim.timing.sample_period)
            .map_err(|e| e.within("safety"))?;
        Ok(())
    }

    /// The wall: inclination α through the initial end-effector position.
    pub fn wall(&self) -> Wall {
        Wall::new(self.wall_angle, self.arm.linkage().position(&self.initial))
    }

    /// The plant (true parameters; the drive compensates with the model).
    pub fn plant(&self) -> ArmPlant {
        ArmPlant::new(
            self.arm,
            self.friction,
            self.initial,
            self.servo,
            &self.model,
            self.wall(),
            self.stiffness.clone(),
        )
        .with_contact(self.contact)
    }

    /// The control laws (model parameters).
    pub fn laws(&self) -> ArmLaws {
        ArmLaws::new(
            self.model,
            self.target,
            self.servo,
            self.wall(),
            self.sim.timing.sample_period,
        )
    }

    /// The task: the command and the normal desired impedance that defines the reference.
    pub fn task(&self) -> Task {
        Task {
            command: self.command.clone(),
            target: self.target.normal,
        }
    }

    /// Runs a fixed-duty controller after validating the setup.
    pub fn run(&self, kind: ControllerKind) -> Result<Outcome, ParamError> {
        self.run_observed(kind, &mut ())
    }

    /// Runs a fixed-duty controller with an observer, after validating the setup.
    pub fn run_observed<O: Observer<ArmPlant>>(
        &self,
        kind: ControllerKind,
        observer: &mut O,
    ) -> Result<Outcome, ParamError> {
        self.run_spec(&kind.into(), observer)
    }

    /// Runs any controller with an observer, after validating the setup and the policy, inside
    /// the safety layer when any guard is on (a duty in [0, 1]; a network with this plant's
    /// inputs: x, ẋ, F_x, y, ẏ, F_y).
    pub fn run_spec<O: Observer<ArmPlant>>(
        &self,
        spec: &ControllerSpec,
        observer: &mut O,
    ) -> Result<Outcome, ParamError> {
        Ok(self.run_spec_record(spec, observer)?.0)
    }

    /// [`run_spec`](Self::run_spec), with what the safety layer did (`None` when no guard is
    /// on).
    pub fn run_spec_record<O: Observer<ArmPlant>>(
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
    pub fn run_hybrid<D: DutyPolicy, O: Observer<ArmPlant>>(
        &self,
        policy: D,
        observer: &mut O,
    ) -> Outcome {
        let mut c = Hybrid::for_timing(self.laws(), policy, &self.sim.timing);
        self.run_with(&mut c, observer)
    }

    /// Runs any arm controller (no validation: for inner loops).
    pub fn run_with<C: Controller<ArmIo>, O: Observer<ArmPlant>>(
        &self,
        controller: &mut C,
        observer: &mut O,
    ) -> Outcome {
        simulate(&self.plant(), controller, &self.task(), &self.sim, observer)
    }
}
