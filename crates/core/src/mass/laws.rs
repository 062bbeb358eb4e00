//! The 1-DOF control laws and their state transfer.

use super::{MassIo, MassSetpoint, ServoGains};
use crate::control::{ControlError, SwitchedLaws};
use crate::integrate::Zoh2;
use crate::plant::IoInput;
use crate::target::TargetImpedance;
use nalgebra::Matrix2;

/// The admittance model's state, the desired trajectory `(x_d, ẋ_d)`.
///
/// The model `M_d(ẍ_d − ẍ_0) + D_d(ẋ_d − ẋ_0) + K_d(x_d − x_0) = F̃` is driven by the measured force
/// (held over the sample) and by the command, which enters as `M_d ẍ_0 + D_d ẋ_0 + K_d x_0` — an
/// input affine in time over the sample for piecewise-linear commands, discretised exactly. `x_d`
/// and `ẋ_d` stay continuous when the command steps or bends, as the reference's `x_r` does
/// (MODEL §6: commands carry no Dirac impulses).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MassAdmittance {
    /// `x_d` (m).
    pub x: f64,
    /// `ẋ_d` (m/s).
    pub v: f64,
}

/// Impedance law, admittance model and transfer of the 1-DOF controller, with model mass `m̂`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassLaws {
    /// `m̂`, the mass the controllers believe (kg).
    pub model_mass: f64,
    /// The desired impedance.
    pub target: TargetImpedance,
    /// The drive's servo gains (the transfer inverts the servo).
    pub servo: ServoGains,
    sample_period: f64,
    zoh: Zoh2,
}

impl MassLaws {
    /// The laws for sample period `sample_period` (the admittance model is discretised for it).
    pub fn new(
        model_mass: f64,
        target: TargetImpedance,
        servo: ServoGains,
        sample_period: f64,
    ) -> Self {
        let zoh = Zoh2::new(
            target.inertia,
            target.damping,
            target.stiffness,
            sample_period,
        );
        Self {
            model_mass,
            target,
            servo,
            sample_period,
            zoh,
        }
    }

    /// Impedance law (eq 2.5 with the model mass):
    /// `F = (m̂/M_d − 1) F̃ + m̂ ẍ_0 − (m̂/M_d)(D_d ė + K_d e)`, `e = x − x_0`.
    #[inline(always)]
    pub fn impedance_force(&self, x: f64, v: f64, force: f64, x0: f64, v0: f64, a0: f64) -> f64 {
        let g = &self.target;
        let r = self.model_mass / g.inertia;
        (r - 1.0) * force + self.model_mass * a0
            - r * (g.damping * (v - v0) + g.stiffness * (x - x0))
    }

    /// State transfer impedance → admittance (eq 2.12–2.13, measured form):
    /// `x_d = x + (F_i + k_v ẋ)/k_p`, `ẋ_d = ẋ + (Ḟ_i + (k_v/m̂)(F_i + F̃))/k_p`.
    /// Returns `(x_d, ẋ_d)`.
    #[inline(always)]
    pub fn transfer_state(
        &self,
        x: f64,
        v: f64,
        force: f64,
        effort: f64,
        effort_rate: f64,
    ) -> (f64, f64) {
        let ServoGains { kp, kv } = self.servo;
        let xd = x + (effort + kv * v) / kp;
        let vd = v + (effort_rate + kv / self.model_mass * (effort + force)) / kp;
        (xd, vd)
    }
}

impl SwitchedLaws<MassIo> for MassLaws {
    type Admittance = MassAdmittance;
    type Features = [f64; 3];

    fn sample_period(&self) -> f64 {
        self.sample_period
    }

    #[inline(always)]
    fn impedance(&self, i: &IoInput<MassIo>) -> f64 {
        let r = i.reference;
        self.impedance_force(i.kin.x, i.kin.v, i.force, r.pos, r.vel, r.acc)
    }

    #[inline(always)]
    fn admittance_from_plant(&self, i: &IoInput<MassIo>) -> MassAdmittance {
        MassAdmittance {
            x: i.kin.x,
            v: i.kin.v,
        }
    }

    #[inline(always)]
    fn transfer(&self, i: &IoInput<MassIo>, effort: f64, effort_rate: f64) -> MassAdmittance {
        let (x, v) = self.transfer_state(i.kin.x, i.kin.v, i.force, effort, effort_rate);
        MassAdmittance { x, v }
    }

    #[inline(always)]
    fn setpoint(
        &self,
        s: &MassAdmittance,
        _input: &IoInput<MassIo>,
    ) -> Result<MassSetpoint, ControlError> {
        Ok(MassSetpoint { x: s.x, v: s.v })
    }

    #[inline(always)]
    fn advance(&self, s: &mut MassAdmittance, i: &IoInput<MassIo>) {
        let g = &self.target;
        let r = &i.reference;
        // u(t) = F̃ + M_d ẍ_0 + D_d ẋ_0 + K_d x_0, affine over the sample (F̃ held, ẍ_0 constant).
        let u0 = i.force + g.inertia * r.acc + g.damping * r.vel + g.stiffness * r.pos;
        let u1 = g.damping * r.acc + g.stiffness * r.vel;
        let (x, v) = self.zoh.step_ramp(s.x, s.v, u0, u1);
        *s = MassAdmittance { x, v };
    }

    #[inline(always)]
    fn features(&self, i: &IoInput<MassIo>) -> [f64; 3] {
        [i.kin.x, i.kin.v, i.force]
    }
}

/// The thesis's `S` matrix (eq 2.15): `(x_d, ẋ_d) = S (x, ẋ)` at an impedance → admittance switch
/// for a linear spring `k_e`, `x_0 = 0`, known mass `m`, and the impedance dynamics' exact `Ḟ`.
/// A test oracle for [`MassLaws::transfer_state`], not used by the controller.
pub fn s_matrix(m: f64, target: &TargetImpedance, servo: &ServoGains, ke: f64) -> Matrix2<f64> {
    let TargetImpedance {
        inertia: md,
        damping: dd,
        stiffness: kd,
    } = *target;
    let ServoGains { kp, kv } = *servo;
    let r = m / md;
    let s11 = 1.0 - ke / kp * (r - 1.0) - kd / kp * r;
    let s12 = kv / kp - dd / kp * r;
    let s21 = -r * (kd + ke) / kp * (kv / m - dd / md);
    let s22 = 1.0 - ke / kp * (r - 1.0) - dd / md * (kv / kp - dd / kp * r) - kd / kp * r;
    Matrix2::new(s11, s12, s21, s22)
}
