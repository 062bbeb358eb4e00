//! impadm's planar 2-link arm as a robot that hands the task-space controller its own model
//! (MODEL §18.6): the check that the `N`-joint controller, reduced to the planar case, is the
//! arm's controller.

use super::{JointServo, NdofConfig, NdofIo, Posture, RobotState, TaskFrame, TaskReference};
use crate::arm::{ArmDynamics, ArmIo, ArmParams, ArmSetpoint, ArmSetup, Linkage, Trig};
use crate::control::{ControlError, Controller, Phase};
use crate::plant::{Command, Input, IoCommand, IoInput};
use nalgebra::{Matrix3, SMatrix, Vector2, Vector3, Vector6};

/// The planar arm's model as a robot provides it: `p`, `R`, the 6 × 2 Jacobian, `J̇ q̇`, `M`,
/// `c`, `g` from impadm's closed forms (MODEL §5) with the model parameters `M̂, m̂, Ĵ`. The arm
/// moves in the base `x-y` plane; its joints turn about `z`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarArmModel {
    dynamics: ArmDynamics,
    links: Linkage,
}

impl PlanarArmModel {
    /// The model with parameters `model`.
    pub fn new(model: &ArmParams) -> Self {
        Self {
            dynamics: ArmDynamics::new(model),
            links: model.linkage(),
        }
    }

    /// What the robot hands its controller at `(q, q̇)`.
    pub fn state(&self, q: &Vector2<f64>, q_dot: &Vector2<f64>) -> RobotState<2> {
        let tr = Trig::new(q);
        let p = self.links.position_at(&tr);
        let j = self.links.jacobian_at(&tr);
        let a = self.links.jdot_qdot_at(&tr, q_dot);
        let mut jacobian = SMatrix::<f64, 6, 2>::zeros();
        jacobian.fixed_view_mut::<2, 2>(0, 0).copy_from(&j);
        jacobian[(5, 0)] = 1.0; // ω_z = q̇1 + q̇2
        jacobian[(5, 1)] = 1.0;
        let rotation = Matrix3::new(tr.c12, -tr.s12, 0.0, tr.s12, tr.c12, 0.0, 0.0, 0.0, 1.0);
        RobotState {
            q: *q,
            q_dot: *q_dot,
            position: Vector3::new(p[0], p[1], 0.0),
            rotation,
            jacobian,
            jdot_qdot: Vector6::new(a[0], a[1], 0.0, 0.0, 0.0, 0.0),
            mass: self.dynamics.inertia_at(&tr),
            coriolis: self.dynamics.coriolis_torque_at(&tr, q_dot),
            gravity: self.dynamics.gravity_at(&tr),
        }
    }
}

/// The task-space configuration that is the planar arm's controller of `setup`: task axes
/// `(n̂, t̂, ẑ)` with the wall's normal and tangential desired impedance on the first two and
/// every other axis free; the setup's servo; features along the base `x` and `y` axes (the
/// arm's `x, ẋ, F_x, y, ẏ, F_y`); exact inverses (`λ = μ = 0`) unless `ik_damping` says
/// otherwise.
pub fn planar_config(setup: &ArmSetup, ik_damping: f64) -> NdofConfig<2> {
    let wall = setup.wall();
    let (n, t) = (wall.normal(), wall.tangent());
    let axes = Matrix3::new(n[0], t[0], 0.0, n[1], t[1], 0.0, 0.0, 0.0, 1.0);
    let c = wall.contact();
    NdofConfig {
        frame: TaskFrame::new(axes, Vector3::new(c[0], c[1], 0.0), Matrix3::identity()),
        axes: [
            Some(setup.target.normal),
            Some(setup.target.tangential),
            None,
            None,
            None,
            None,
        ],
        servo: JointServo {
            kp: setup.servo.kp,
            kv: setup.servo.kv,
        },
        // The planar arm has no null space on (n̂, t̂): the posture task is inert.
        posture: Posture {
            rest: setup.initial,
            stiffness: 1.0,
            damping: 2.0,
        },
        ik_damping,
        joint_rate_limit: f64::INFINITY,
        inertia_damping: 0.0,
        feature_axes: [Vector3::x(), Vector3::y()],
        sample_period: setup.sim.timing.sample_period,
    }
}

/// A task-space controller driving impadm's planar arm: each sample it hands the controller
/// [`PlanarArmModel::state`], the force as a planar wrench and the command as a task
/// reference, and passes its commands back (joint torques and set-points are the same on both
/// sides).
#[derive(Debug, Clone)]
pub struct OnPlanarArm<C> {
    /// The task-space controller.
    pub controller: C,
    model: PlanarArmModel,
}

impl<C> OnPlanarArm<C> {
    /// `controller` fed with the model `model`.
    pub fn new(controller: C, model: &ArmParams) -> Self {
        Self {
            controller,
            model: PlanarArmModel::new(model),
        }
    }
}

impl<C: Controller<NdofIo<2>>> Controller<ArmIo> for OnPlanarArm<C> {
    fn update(&mut self, i: &IoInput<ArmIo>) -> Result<IoCommand<ArmIo>, ControlError> {
        let r = &i.reference;
        let lift = |v: &Vector2<f64>| Vector3::new(v[0], v[1], 0.0);
        let input = Input {
            t: i.t,
            kin: self.model.state(&i.kin.q, &i.kin.q_dot),
            force: Vector6::new(i.force[0], i.force[1], 0.0, 0.0, 0.0, 0.0),
            reference: TaskReference {
                position: lift(&r.pos),
                velocity: lift(&r.vel),
                acceleration: lift(&r.acc),
                ..TaskReference::at_rest(Vector3::zeros(), Matrix3::identity())
            },
        };
        let sp = |s: &super::JointSetpoint<2>| ArmSetpoint {
            q: s.q,
            q_dot: s.q_dot,
        };
        Ok(match self.controller.update(&input)? {
            Command::Effort(e) => Command::Effort(e),
            Command::Setpoint(s) => Command::Setpoint(sp(&s)),
            Command::Blend {
                effort,
                setpoint,
                weight,
            } => Command::Blend {
                effort,
                setpoint: sp(&setpoint),
                weight,
            },
        })
    }
    fn phase(&self) -> Phase {
        self.controller.phase()
    }
    fn duty(&self) -> f64 {
        self.controller.duty()
    }
    fn reset(&mut self) {
        self.controller.reset();
    }
}
