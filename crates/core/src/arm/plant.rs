//! The arm with its drive and the wall.

use super::{
    ArmDynamics, ArmIo, ArmKinematics, ArmParams, ArmReference, ArmServo, JointFriction, Linkage,
    Trig, Wall,
};
use crate::contact::Contact;
use crate::plant::{Command, IoCommand, Plant, sign0};
use crate::profile::{Ref1, Stiffness};
use nalgebra::{Vector2, Vector4};

/// The arm, its drive's joint servo and the wall it touches. State `(q1, q2, q̇1, q̇2)`.
///
/// The servo's compensation `Ĉ q̇ + Ĝ` (eq 3.16) uses the controllers' model of the arm, since it
/// is computed by the drive, not by physics.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmPlant {
    params: ArmParams,
    dynamics: ArmDynamics,
    links: Linkage,
    friction: JointFriction,
    initial: Vector2<f64>,
    servo: ArmServo,
    servo_model: ArmDynamics,
    wall: Wall,
    stiffness: Stiffness,
    contact: Contact,
}

impl ArmPlant {
    /// The arm with true parameters `params` and `friction`, at rest at `initial` (rad) at
    /// `t = 0`; its drive's servo `servo` compensates with the model `servo_model`; the wall is
    /// `wall` with stiffness `k_e(t) = stiffness`.
    pub fn new(
        params: ArmParams,
        friction: JointFriction,
        initial: Vector2<f64>,
        servo: ArmServo,
        servo_model: &ArmParams,
        wall: Wall,
        stiffness: Stiffness,
    ) -> Self {
        Self {
            params,
            dynamics: ArmDynamics::new(&params),
            links: params.linkage(),
            friction,
            initial,
            servo,
            servo_model: ArmDynamics::new(servo_model),
            wall,
            stiffness,
            contact: Contact::BILATERAL,
        }
    }

    /// The same arm against a wall with contact law `contact` along `n̂` (MODEL §6a).
    #[must_use]
    pub fn with_contact(mut self, contact: Contact) -> Self {
        self.contact = contact;
        self
    }

    /// The true parameters.
    pub fn params(&self) -> &ArmParams {
        &self.params
    }

    /// The true dynamics.
    pub fn dynamics(&self) -> &ArmDynamics {
        &self.dynamics
    }

    /// The true link lengths.
    pub fn linkage(&self) -> &Linkage {
        &self.links
    }

    /// The wall.
    pub fn wall(&self) -> &Wall {
        &self.wall
    }

    /// The end-effector position of state `x` (m).
    pub fn position(&self, x: &Vector4<f64>) -> Vector2<f64> {
        self.links.position(&Vector2::new(x[0], x[1]))
    }

    /// The displacement along the wall's tangent, `t̂ · (p − p_c)` (m); since the command moves
    /// along `n̂` only, this is also the tangential tracking error `t̂ · (p − p_0)`.
    pub fn tangential_position(&self, x: &Vector4<f64>) -> f64 {
        self.wall
            .tangent()
            .dot(&(self.position(x) - self.wall.contact()))
    }

    /// `F_ext = −k_e(t) n̂ n̂ᵀ (p − p_c)` at end-effector position `p` (eq 3.20 in the base frame)
    /// for the bilateral wall; in general `n̂ F(x_e, ẋ_e)` with the contact law of MODEL §6a at
    /// the normal position `x_e = n̂ · (p − p_c)` and the normal velocity `ẋ_e = n̂ · ṗ`, which
    /// `normal_velocity` gives (evaluated only for a unilateral wall, which needs it).
    #[inline(always)]
    fn wall_force(
        &self,
        t: f64,
        p: &Vector2<f64>,
        normal_velocity: impl FnOnce() -> f64,
    ) -> Vector2<f64> {
        let n = self.wall.normal();
        let x = n.dot(&(p - self.wall.contact()));
        let v = if self.contact.is_bilateral() {
            0.0
        } else {
            normal_velocity()
        };
        n * self.contact.force(self.stiffness.at(t), x, v)
    }

    /// The drive's torque under command `u` issued at `t_k`.
    #[inline(always)]
    fn drive(
        &self,
        tr: &Trig,
        t: f64,
        q: &Vector2<f64>,
        q_dot: &Vector2<f64>,
        u: &IoCommand<ArmIo>,
        t_k: f64,
    ) -> Vector2<f64> {
        match *u {
            Command::Effort(tau) => tau,
            Command::Setpoint(sp) => self.servo_torque(tr, t, q, q_dot, &sp, t_k),
            // Averaged control (thesis §2.6.1): the two laws' torques mixed.
            Command::Blend {
                effort,
                setpoint,
                weight,
            } => {
                effort * (1.0 - weight)
                    + self.servo_torque(tr, t, q, q_dot, &setpoint, t_k) * weight
            }
        }
    }

    /// The joint PD with model compensation and first-order hold of the set-point (eq 3.16).
    #[inline(always)]
    fn servo_torque(
        &self,
        tr: &Trig,
        t: f64,
        q: &Vector2<f64>,
        q_dot: &Vector2<f64>,
        sp: &super::ArmSetpoint,
        t_k: f64,
    ) -> Vector2<f64> {
        let target = sp.q + sp.q_dot * (t - t_k);
        self.servo.kp.component_mul(&(target - q)) - self.servo.kv.component_mul(q_dot)
            + self.servo_model.coriolis_torque_at(tr, q_dot)
            + self.servo_model.gravity_at(tr)
    }
}

impl Plant for ArmPlant {
    type Io = ArmIo;
    type State = Vector4<f64>;

    fn initial_state(&self) -> Vector4<f64> {
        Vector4::new(self.initial[0], self.initial[1], 0.0, 0.0)
    }

    /// `M(q) q̈ + C(q, q̇) q̇ + G(q) = τ + Jᵀ F_ext + τ_f` (eq 3.18).
    #[inline(always)]
    fn deriv(&self, t: f64, x: &Vector4<f64>, u: &IoCommand<ArmIo>, t_k: f64) -> Vector4<f64> {
        let q = Vector2::new(x[0], x[1]);
        let q_dot = Vector2::new(x[2], x[3]);
        let tr = Trig::new(&q);
        let tau = self.drive(&tr, t, &q, &q_dot, u, t_k);
        let n = self.wall.normal();
        let f_ext = self.wall_force(t, &self.links.position_at(&tr), || {
            n.dot(&self.links.velocity_at(&tr, &q_dot))
        });
        let tau_ext = self.links.transpose_times_at(&tr, &f_ext);
        let f = &self.friction;
        let tau_f = Vector2::new(
            -f.viscous * q_dot[0] - f.coulomb * sign0(q_dot[0]),
            -f.viscous * q_dot[1] - f.coulomb * sign0(q_dot[1]),
        );
        let rhs = tau + tau_ext + tau_f
            - self.dynamics.coriolis_torque_at(&tr, &q_dot)
            - self.dynamics.gravity_at(&tr);
        let q_ddot = self.dynamics.solve_at(&tr, &rhs);
        Vector4::new(q_dot[0], q_dot[1], q_ddot[0], q_ddot[1])
    }

    #[inline(always)]
    fn contact_force(&self, t: f64, x: &Vector4<f64>) -> Vector2<f64> {
        let q = Vector2::new(x[0], x[1]);
        let tr = Trig::new(&q);
        let n = self.wall.normal();
        self.wall_force(t, &self.links.position_at(&tr), || {
            n.dot(&self.links.velocity_at(&tr, &Vector2::new(x[2], x[3])))
        })
    }

    fn effort(&self, t: f64, x: &Vector4<f64>, u: &IoCommand<ArmIo>, t_k: f64) -> Vector2<f64> {
        let q = Vector2::new(x[0], x[1]);
        let q_dot = Vector2::new(x[2], x[3]);
        self.drive(&Trig::new(&q), t, &q, &q_dot, u, t_k)
    }

    #[inline(always)]
    fn kinematics(&self, x: &Vector4<f64>) -> ArmKinematics {
        ArmKinematics {
            q: Vector2::new(x[0], x[1]),
            q_dot: Vector2::new(x[2], x[3]),
        }
    }

    /// `x_e = n̂ · (p − p_c)`.
    #[inline(always)]
    fn normal_position(&self, x: &Vector4<f64>) -> f64 {
        self.wall
            .normal()
            .dot(&(self.position(x) - self.wall.contact()))
    }

    fn stiffness(&self) -> &Stiffness {
        &self.stiffness
    }

    fn contact(&self) -> &Contact {
        &self.contact
    }

    /// `p_0 = p_c + n̂ x_0`, `ṗ_0 = n̂ ẋ_0`, `p̈_0 = n̂ ẍ_0`.
    #[inline(always)]
    fn reference(&self, r: Ref1) -> ArmReference {
        let n = self.wall.normal();
        ArmReference {
            pos: self.wall.contact() + n * r.pos,
            vel: n * r.vel,
            acc: n * r.acc,
        }
    }
}
