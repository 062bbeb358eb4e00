//! The desired impedance (eq 2.2): `M_d ë + D_d ė + K_d e = F_ext`, `e = x − x_0`.

use crate::error::{ParamError, positive};

/// The largest `h · rate` accepted for the reference model by [`TargetImpedance::check_step`].
/// RK4's stability region reaches 2.785 on the negative real axis and 2.828 on the imaginary
/// axis; 2.0 keeps a margin below both (and keeps the reference accurate, not just bounded).
pub const REFERENCE_STEP_LIMIT: f64 = 2.0;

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

    /// The reference's fastest rate (1/s) against an environment of stiffness up to `k_e`:
    /// `max(D_d / M_d, sqrt((K_d + k_e) / M_d))`, the damping rate or the natural frequency.
    pub fn fastest_rate(&self, k_e: f64) -> f64 {
        (self.damping / self.inertia).max(((self.stiffness + k_e) / self.inertia).sqrt())
    }

    /// Checks that the reference model (integrated by RK4 at the plant step `h`, against an
    /// environment of stiffness up to `k_e`) is resolved: `h · fastest_rate(k_e) ≤`
    /// [`REFERENCE_STEP_LIMIT`]. Names `damping` when the damping rate is the fast one and the
    /// target is overdamped (ζ > 1), `inertia` otherwise (the natural frequency is too high).
    pub fn check_step(&self, h: f64, k_e: f64) -> Result<(), ParamError> {
        let damping_rate = self.damping / self.inertia;
        let frequency = ((self.stiffness + k_e) / self.inertia).sqrt();
        let rate = damping_rate.max(frequency);
        let product = h * rate;
        if product <= REFERENCE_STEP_LIMIT {
            return Ok(());
        }
        let zeta = self.damping / (2.0 * (self.stiffness * self.inertia).sqrt());
        let limit = REFERENCE_STEP_LIMIT;
        let fix = "the reference trajectory would blow up; lower the damping or the stiffnesses, raise the inertia, or shorten the plant step (timing.substeps)";
        if damping_rate >= frequency && zeta > 1.0 {
            Err(ParamError::new(
                "damping",
                self.damping,
                format!(
                    "too fast for the plant step: D_d / M_d = {damping_rate:.4e} 1/s (inertia {} kg) times h = {h:e} s is {product:.3} > {limit}, beyond RK4's stability; {fix}",
                    self.inertia
                ),
            ))
        } else {
            Err(ParamError::new(
                "inertia",
                self.inertia,
                format!(
                    "too small for the plant step: the reference's rate max(D_d / M_d, sqrt((K_d + k_e) / M_d)) = {rate:.4e} 1/s (K_d {} N/m, largest k_e {k_e} N/m, D_d {} N s/m) times h = {h:e} s is {product:.3} > {limit}, beyond RK4's stability; {fix}",
                    self.stiffness, self.damping
                ),
            ))
        }
    }

    /// Checks that every coefficient is finite and `> 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        positive("inertia", self.inertia)?;
        positive("stiffness", self.stiffness)?;
        positive("damping", self.damping)?;
        Ok(())
    }
}
