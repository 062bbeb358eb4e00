//! The 1-DOF system of thesis ch. 2 (MODEL §4): a mass in contact with a bilateral spring.
//!
//! * [`MassPlant`] — `m ẍ = F + F_ext + F_f` (eq 2.17), `F_ext = −k_e(t) x` (eq 2.11),
//!   `F_f = −c_v ẋ − F_c sign(ẋ)` (eq 2.18), with the drive's PD servo (eq 2.6) in admittance.
//! * [`MassLaws`] — the impedance law (eq 2.5), the admittance model and the state transfer
//!   (eq 2.12–2.13), with the model mass `m̂`.
//! * [`MassSetup`] — every parameter of a 1-DOF run in one value, with the thesis's defaults.

mod laws;
mod plant;
mod setup;

pub use crate::control::ControllerKind;
pub use laws::{MassAdmittance, MassLaws, s_matrix};
pub use plant::MassPlant;
pub use setup::MassSetup;

use crate::error::{ParamError, non_negative, positive};
use crate::plant::Interface;
use crate::profile::Ref1;

/// True physical parameters of the mass and its friction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassParams {
    /// `m` (kg).
    pub mass: f64,
    /// `c_v`, viscous friction (N s/m).
    pub viscous: f64,
    /// `F_c`, Coulomb friction (N).
    pub coulomb: f64,
}

impl MassParams {
    /// The thesis's mass: `m = 1 kg`, `c_v = 1 N s/m`, `F_c = 3 N`.
    pub const NOMINAL: MassParams = MassParams {
        mass: 1.0,
        viscous: 1.0,
        coulomb: 3.0,
    };

    /// Checks `m > 0`, `c_v >= 0`, `F_c >= 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("mass", self.mass)?;
        non_negative("viscous", self.viscous)?;
        non_negative("coulomb", self.coulomb)?;
        Ok(())
    }
}

/// Gains of the drive's inner PD position loop (eq 2.6): `F = k_p (x_d − x) − k_v ẋ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoGains {
    /// `k_p` (N/m).
    pub kp: f64,
    /// `k_v` (N s/m).
    pub kv: f64,
}

impl ServoGains {
    /// `k_p` with `k_v = 2 ζ sqrt(k_p m)`.
    pub fn with_damping_ratio(kp: f64, mass: f64, zeta: f64) -> Self {
        Self {
            kp,
            kv: 2.0 * zeta * (kp * mass).sqrt(),
        }
    }

    /// The thesis's servo: `k_p = 1e6 N/m`, `k_v = 2·0.7·sqrt(k_p · 1 kg) = 1400 N s/m`.
    pub fn nominal() -> Self {
        Self::with_damping_ratio(1e6, 1.0, 0.7)
    }

    /// Checks that both gains are finite and `> 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("kp", self.kp)?;
        positive("kv", self.kv)?;
        Ok(())
    }
}

/// Measured kinematics of the mass.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MassKinematics {
    /// `x` (m), from the contact point.
    pub x: f64,
    /// `ẋ` (m/s).
    pub v: f64,
}

/// A servo set-point: `x_d(t) = x + v (t − t_k)` over the sample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MassSetpoint {
    /// `x_d(t_k)` (m).
    pub x: f64,
    /// `ẋ_d(t_k)` (m/s).
    pub v: f64,
}

/// The features a 1-DOF duty policy sees, as error messages name them (`x, ẋ, F̃`).
pub const POLICY_INPUTS: &str = "x, ẋ, F̃";

/// The 1-DOF interface: position and velocity, a scalar force, a scalar command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MassIo;

impl Interface for MassIo {
    type Kinematics = MassKinematics;
    type Force = f64;
    type Reference = Ref1;
    type Effort = f64;
    type Setpoint = MassSetpoint;
}
