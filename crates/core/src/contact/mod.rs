//! The contact law along the controlled direction (MODEL §5, §6a): the thesis's bilateral spring
//! or a unilateral wall that only pushes, with an initial gap.
//!
//! This is the one implementation of the contact force: the plants' dynamics, the force the
//! sensor measures and the reference model ([`crate::reference`]) all call
//! [`Contact::force`].
//!
//! Coordinates: `x` is the normal displacement from the robot's start (the contact point of
//! MODEL §1 when the gap is 0), positive towards the wall. The wall's surface is at `x = gap`;
//! the penetration is `δ = x − gap`, its rate `δ̇ = ẋ`. The force on the robot is `−f`, with
//!
//! | model | `f` (the wall's push, N) |
//! |---|---|
//! | bilateral (default) | `k_e x` (pulls too; the gap must be 0) |
//! | spring-damper | `max(0, k_e δ + c_e δ̇)` for `δ > 0`, else 0 |
//! | Hunt–Crossley | `max(0, k_e δ^p + λ δ^p δ̇)` for `δ > 0`, else 0 |
//!
//! Hunt–Crossley: K. H. Hunt and F. R. E. Crossley, "Coefficient of restitution interpreted as
//! damping in vibroimpact", J. Applied Mechanics 42(2), 1975; in the form used for robot contact
//! by D. W. Marhefka and D. E. Orin, "A compliant contact model with nonlinear damping for
//! simulation of robotic systems", IEEE Trans. SMC-A 29(6), 1999. Its damping grows with the
//! penetration, so the force is continuous (zero) at first contact; the linear spring-damper's
//! force jumps to `c_e δ̇` at first contact.

mod metrics;

pub use metrics::{ContactMetrics, SETTLE_BAND_FLOOR, SETTLE_BAND_FRACTION};

use crate::error::{ParamError, non_negative, positive};

/// How the wall pushes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum ContactModel {
    /// The thesis's bilateral spring `F_ext = −k_e x` (eq 2.11, 3.20): it pulls too.
    #[default]
    Bilateral,
    /// A unilateral linear spring-damper, clipped at zero so it never pulls.
    SpringDamper {
        /// `c_e` (N s/m).
        damping: f64,
    },
    /// Hunt–Crossley, `k_e δ^p + λ δ^p δ̇`, clipped at zero.
    HuntCrossley {
        /// `λ` (N s/m^(p+1)).
        damping: f64,
        /// `p` (dimensionless, > 0); 1 by default.
        exponent: f64,
    },
}

/// The contact law and the gap between the robot's start and the wall.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Contact {
    /// The force law.
    pub model: ContactModel,
    /// The wall's surface, `gap` metres from the robot's start along the normal (m, ≥ 0).
    pub gap: f64,
}

impl Contact {
    /// The thesis's bilateral spring, in contact at the start.
    pub const BILATERAL: Contact = Contact {
        model: ContactModel::Bilateral,
        gap: 0.0,
    };

    /// A unilateral spring-damper `c_e` with the wall `gap` metres away.
    pub fn spring_damper(damping: f64, gap: f64) -> Self {
        Self {
            model: ContactModel::SpringDamper { damping },
            gap,
        }
    }

    /// A Hunt–Crossley contact `(λ, p)` with the wall `gap` metres away.
    pub fn hunt_crossley(damping: f64, exponent: f64, gap: f64) -> Self {
        Self {
            model: ContactModel::HuntCrossley { damping, exponent },
            gap,
        }
    }

    /// Whether this is the thesis's bilateral spring.
    #[inline(always)]
    pub fn is_bilateral(&self) -> bool {
        matches!(self.model, ContactModel::Bilateral)
    }

    /// Checks `gap ≥ 0` (and 0 for the bilateral spring), damping `≥ 0`, exponent `> 0`.
    /// Field names are the scenario's (`gap`, `damping`, `exponent`).
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("gap", self.gap)?;
        match self.model {
            ContactModel::Bilateral => {
                if self.gap != 0.0 {
                    return Err(ParamError::new(
                        "gap",
                        self.gap,
                        "needs a unilateral contact (contact = \"spring_damper\" or \
                         \"hunt_crossley\"): the bilateral spring is in contact at the start",
                    ));
                }
            }
            ContactModel::SpringDamper { damping } => {
                non_negative("damping", damping)?;
            }
            ContactModel::HuntCrossley { damping, exponent } => {
                non_negative("damping", damping)?;
                positive("exponent", exponent)?;
            }
        }
        Ok(())
    }

    /// The contact force on the robot along the normal (N), `−f` of the module table, at
    /// stiffness `k`, normal position `x` (from the start) and velocity `v`. Never positive for
    /// a unilateral contact; exactly `−k x` for the bilateral spring.
    #[inline(always)]
    pub fn force(&self, k: f64, x: f64, v: f64) -> f64 {
        match self.model {
            ContactModel::Bilateral => -k * x,
            ContactModel::SpringDamper { damping } => {
                let d = x - self.gap;
                if d > 0.0 {
                    -(k * d + damping * v).max(0.0)
                } else {
                    0.0
                }
            }
            ContactModel::HuntCrossley { damping, exponent } => {
                let d = x - self.gap;
                if d > 0.0 {
                    // p = 1 exactly (the default) skips the power.
                    #[allow(clippy::float_cmp)]
                    let dp = if exponent == 1.0 { d } else { d.powf(exponent) };
                    -(dp * (k + damping * v)).max(0.0)
                } else {
                    0.0
                }
            }
        }
    }

    /// Whether the wall touches the robot at `x`: penetrating for a unilateral wall (`x > gap`),
    /// always for the bilateral spring.
    #[inline]
    pub fn penetrating(&self, x: f64) -> bool {
        self.is_bilateral() || x > self.gap
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bilateral_spring_is_the_thesis_law_bit_for_bit() {
        let c = Contact::BILATERAL;
        for (k, x, v) in [(1300.0, 0.013, 2.0), (10.0, -0.2, -1.0), (3e3, 0.0, 5.0)] {
            assert_eq!(c.force(k, x, v).to_bits(), (-k * x).to_bits());
        }
    }

    #[test]
    fn a_unilateral_wall_pushes_only_while_penetrating_and_never_pulls() {
        for c in [
            Contact::spring_damper(20.0, 0.05),
            Contact::hunt_crossley(500.0, 1.5, 0.05),
        ] {
            // Outside the wall, at any speed: no force.
            for (x, v) in [(0.0, 1.0), (0.05, 1.0), (-1.0, -3.0), (0.049_999, 10.0)] {
                assert_eq!(c.force(1e4, x, v), 0.0, "{c:?} at x {x}");
            }
            // Penetrating and leaving fast: clipped at zero, never a pull.
            assert_eq!(c.force(1e4, 0.051, -1e3), 0.0);
            // Penetrating at rest: the spring alone.
            assert!(c.force(1e4, 0.06, 0.0) < 0.0);
        }
    }

    #[test]
    fn at_rest_the_force_is_the_spring_k_delta_to_the_p() {
        let k = 1e3;
        let sd = Contact::spring_damper(20.0, 0.1);
        assert!((sd.force(k, 0.13, 0.0) + k * 0.03).abs() < 1e-12);
        // Moving in adds c_e δ̇.
        assert!((sd.force(k, 0.13, 0.5) + k * 0.03 + 20.0 * 0.5).abs() < 1e-12);
        let hc = Contact::hunt_crossley(300.0, 1.5, 0.1);
        let d: f64 = 0.03;
        assert!((hc.force(k, 0.13, 0.0) + k * d.powf(1.5)).abs() < 1e-12);
        assert!((hc.force(k, 0.13, 0.5) + (k + 300.0 * 0.5) * d.powf(1.5)).abs() < 1e-12);
        // p = 1 is the spring-damper with damping λ δ (zero force at first contact).
        let hc1 = Contact::hunt_crossley(300.0, 1.0, 0.1);
        assert!((hc1.force(k, 0.13, 0.5) + (k + 150.0) * 0.03).abs() < 1e-12);
        assert!(hc1.force(k, 0.1 + 1e-12, 5.0).abs() < 1e-8);
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = Contact {
            model: ContactModel::Bilateral,
            gap: 0.1,
        }
        .validate()
        .unwrap_err();
        assert_eq!(e.field, "gap");
        assert_eq!(
            Contact::spring_damper(-1.0, 0.0)
                .validate()
                .unwrap_err()
                .field,
            "damping"
        );
        assert_eq!(
            Contact::hunt_crossley(1.0, 0.0, 0.0)
                .validate()
                .unwrap_err()
                .field,
            "exponent"
        );
        assert_eq!(
            Contact::spring_damper(1.0, f64::NAN)
                .validate()
                .unwrap_err()
                .field,
            "gap"
        );
    }
}
