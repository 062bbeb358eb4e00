//! The 1-DOF plant with its drive and environment.

use super::{MassIo, MassKinematics, MassParams, ServoGains};
use crate::contact::Contact;
use crate::plant::{Command, IoCommand, Plant, sign0};
use crate::profile::{Ref1, Stiffness};
use nalgebra::Vector2;

/// The mass, its drive's servo and the spring it touches. State `(x, ẋ)`.
#[derive(Debug, Clone, PartialEq)]
pub struct MassPlant {
    /// True mass and friction.
    pub params: MassParams,
    /// The drive's servo gains (used in the admittance phase).
    pub servo: ServoGains,
    /// The environment, `k_e(t)`.
    pub stiffness: Stiffness,
    /// The contact law and gap (MODEL §6a; bilateral by default).
    pub contact: Contact,
}

impl MassPlant {
    /// The drive's force under command `u` issued at `t_k`, at `(t, x, ẋ)`.
    #[inline(always)]
    fn drive(&self, t: f64, x: f64, v: f64, u: &IoCommand<MassIo>, t_k: f64) -> f64 {
        match *u {
            Command::Effort(f) => f,
            Command::Setpoint(sp) => self.servo_force(t, x, v, &sp, t_k),
            // Averaged control (thesis §2.6.1): the two laws' forces mixed.
            Command::Blend {
                effort,
                setpoint,
                weight,
            } => (1.0 - weight) * effort + weight * self.servo_force(t, x, v, &setpoint, t_k),
        }
    }

    /// The inner PD servo with first-order hold of the set-point (eq 2.6).
    #[inline(always)]
    fn servo_force(&self, t: f64, x: f64, v: f64, sp: &super::MassSetpoint, t_k: f64) -> f64 {
        self.servo.kp * (sp.x + sp.v * (t - t_k) - x) - self.servo.kv * v
    }
}

impl Plant for MassPlant {
    type Io = MassIo;
    type State = Vector2<f64>;

    fn initial_state(&self) -> Vector2<f64> {
        Vector2::zeros()
    }

    /// `m ẍ = F + F_ext + F_f` (eq 2.17).
    #[inline(always)]
    fn deriv(&self, t: f64, s: &Vector2<f64>, u: &IoCommand<MassIo>, t_k: f64) -> Vector2<f64> {
        let (x, v) = (s[0], s[1]);
        let p = &self.params;
        let f = self.drive(t, x, v, u, t_k);
        let f_ext = self.contact.force(self.stiffness.at(t), x, v);
        let f_fric = -p.viscous * v - p.coulomb * sign0(v);
        // Multiplying by 1/m keeps the division off the RK4 stages' dependency chain.
        Vector2::new(v, (f + f_ext + f_fric) * (1.0 / p.mass))
    }

    #[inline(always)]
    fn contact_force(&self, t: f64, s: &Vector2<f64>) -> f64 {
        self.contact.force(self.stiffness.at(t), s[0], s[1])
    }

    fn effort(&self, t: f64, s: &Vector2<f64>, u: &IoCommand<MassIo>, t_k: f64) -> f64 {
        self.drive(t, s[0], s[1], u, t_k)
    }

    #[inline(always)]
    fn kinematics(&self, s: &Vector2<f64>) -> MassKinematics {
        MassKinematics { x: s[0], v: s[1] }
    }

    #[inline(always)]
    fn normal_position(&self, s: &Vector2<f64>) -> f64 {
        s[0]
    }

    fn stiffness(&self) -> &Stiffness {
        &self.stiffness
    }

    fn contact(&self) -> &Contact {
        &self.contact
    }

    #[inline(always)]
    fn reference(&self, r: Ref1) -> Ref1 {
        r
    }
}
