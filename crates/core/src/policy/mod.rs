//! Duty-cycle policies (MODEL §12) and the quantiser (MODEL §9).
//!
//! A policy is asked once per switching period, at the period's first sample, with that sample's
//! time and feature vector (1-DOF: `x, ẋ, F̃`); the hybrid quantises and holds its answer.

mod estimated;
mod map;
mod neural;
mod supervisor;

pub use estimated::{EstimatedMapParams, EstimatedMapPolicy};
pub use map::{DutyMap, MapPolicy};
pub use neural::{HIDDEN, MAX_INPUTS, NeuralPolicy, sigmoid};
pub use supervisor::{Supervised, Supervisor, SupervisorParams};

/// Chooses the duty cycle `n ∈ [0, 1]` for the coming switching period.
pub trait DutyPolicy {
    /// The duty cycle for the period starting at `t` with measured `features`.
    fn duty(&mut self, t: f64, features: &[f64]) -> f64;
    /// Whether the policy wants every sample's features ([`DutyPolicy::observe`]); `false`
    /// spares the controller computing them between period boundaries.
    fn observes(&self) -> bool {
        false
    }
    /// Sees the features of every sample (before [`DutyPolicy::duty`] at a boundary). Only
    /// called when [`DutyPolicy::observes`] is `true`.
    fn observe(&mut self, _t: f64, _features: &[f64]) {}
    /// Forgets any internal state (before a new run).
    fn reset(&mut self) {}
}

/// A fixed duty cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedDuty(pub f64);

impl DutyPolicy for FixedDuty {
    #[inline]
    fn duty(&mut self, _t: f64, _features: &[f64]) -> f64 {
        self.0
    }
}

/// Any of the policies, chosen at run time (dispatch once per switching period).
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // the network's weights stay inline: no indirection per period
pub enum Policy {
    /// A fixed duty cycle.
    Fixed(FixedDuty),
    /// `n(k_e)` for a known stiffness.
    Map(MapPolicy),
    /// The neural network.
    Neural(NeuralPolicy),
    /// `n(k̂_e)` from an online stiffness estimate.
    Estimated(EstimatedMapPolicy),
    /// Another policy under the oscillation supervisor.
    Supervised(Box<Supervised>),
}

impl DutyPolicy for Policy {
    #[inline]
    fn duty(&mut self, t: f64, features: &[f64]) -> f64 {
        match self {
            Policy::Fixed(p) => p.duty(t, features),
            Policy::Map(p) => p.duty(t, features),
            Policy::Neural(p) => p.duty(t, features),
            Policy::Estimated(p) => p.duty(t, features),
            Policy::Supervised(p) => p.duty(t, features),
        }
    }
    #[inline]
    fn observes(&self) -> bool {
        match self {
            Policy::Fixed(_) | Policy::Map(_) | Policy::Neural(_) => false,
            Policy::Estimated(_) | Policy::Supervised(_) => true,
        }
    }
    #[inline]
    fn observe(&mut self, t: f64, features: &[f64]) {
        match self {
            Policy::Fixed(_) | Policy::Map(_) | Policy::Neural(_) => {}
            Policy::Estimated(p) => p.observe(t, features),
            Policy::Supervised(p) => p.observe(t, features),
        }
    }
    fn reset(&mut self) {
        match self {
            Policy::Fixed(p) => p.reset(),
            Policy::Map(p) => p.reset(),
            Policy::Neural(p) => p.reset(),
            Policy::Estimated(p) => p.reset(),
            Policy::Supervised(p) => p.reset(),
        }
    }
}

impl Policy {
    /// The stiffness estimate, for a policy that keeps one (also under a supervisor).
    pub fn estimate(&self) -> Option<crate::estimate::Estimate> {
        match self {
            Policy::Estimated(p) => Some(p.estimate()),
            Policy::Supervised(s) => s.inner.estimate(),
            _ => None,
        }
    }
}

/// Admittance samples per period for duty `n`: `floor(n P + 0.5)`, clamped to `[0, P]`.
/// A non-finite `n` gives 0 (impedance, the controller that stays stable in stiff contact).
#[inline]
pub fn quantize(n: f64, period_samples: u32) -> u32 {
    if !n.is_finite() {
        return 0;
    }
    let p = f64::from(period_samples);
    (n * p + 0.5).floor().clamp(0.0, p) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiser_rounds_to_multiples_of_one_over_p() {
        assert_eq!(quantize(0.0, 20), 0);
        assert_eq!(quantize(0.024, 20), 0);
        assert_eq!(quantize(0.025, 20), 1);
        assert_eq!(quantize(0.61, 20), 12);
        assert_eq!(quantize(0.975, 20), 20);
        assert_eq!(quantize(1.7, 20), 20);
        assert_eq!(quantize(-0.3, 20), 0);
        assert_eq!(quantize(f64::NAN, 20), 0);
    }
}
