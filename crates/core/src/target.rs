//! The desired impedance (eq 2.2): `M_d ë + D_d ė + K_d e = F_ext`, `e = x − x_0`.

use crate::error::{ParamError, positive};

/// Desired inertia, damping and stiffness along the controlled direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetImpedance {
    /// `M_d` (kg).
    pub inertia: f64,
    /// `D_d` (N s/m).
    pub damping: f64,
    /// `K_d` (N/m).
    pub stiffness: f64,
}

impl TargetImpedance {
    /// `M_d`, `K_d` with the damping of ratio `ζ`: `D_d = 2 ζ sqrt(K_d M_d)`.
    pub fn with_damping_ratio(inertia: f64, stiffness: f64, zeta: f64) -> Self {
        Self {
            inertia,
            stiffness,
            damping: 2.0 * zeta * (stiffness * inertia).sqrt(),
        }
    }

    /// The thesis's 1-DOF target: `M_d = 0.8 kg`, `K_d = 100 N/m`, `ζ = 0.7`.
    pub fn nominal_mass() -> Self {
        Self::with_damping_ratio(0.8, 100.0, 0.7)
    }

    /// Checks that every coefficient is finite and `> 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("inertia", self.inertia)?;
        positive("stiffness", self.stiffness)?;
        positive("damping", self.damping)?;
        Ok(())
    }
}
