//! The thesis's two nominal plants, for the sections that compare one setting of the hybrid
//! (what `n = 1` means, section 2a; switching or averaging, section 2b) on both.

use anyhow::Result;
use impadm::Timing;
use impadm::arm::ArmSetup;
use impadm::control::ControllerKind;
use impadm::mass::MassSetup;
use impadm::profile::CommandProfile;
use impadm::stability::{arm_period_map, period_map};

/// One of the thesis's two nominal plants.
#[derive(Clone, Copy, PartialEq)]
pub(super) enum Plant {
    Mass,
    Arm,
}

impl Plant {
    pub(super) fn label(self) -> &'static str {
        match self {
            Plant::Mass => "1-DOF",
            Plant::Arm => "arm",
        }
    }

    /// `J` of the hybrid at `duty` against `ke` for a step of `step` m on noise seed `seed`,
    /// with the clocks changed by `tune` (infinite if the run did not finish).
    pub(super) fn cost(
        self,
        ke: f64,
        duty: f64,
        tune: impl Fn(&mut Timing),
        seed: u64,
        step: f64,
    ) -> Result<f64> {
        let kind = ControllerKind::Hybrid { duty };
        let outcome = match self {
            Plant::Mass => {
                let mut s = MassSetup::nominal(ke);
                s.sim.seed = seed;
                tune(&mut s.sim.timing);
                s.command = CommandProfile::step(step);
                s.run(kind)?
            }
            Plant::Arm => {
                let mut s = ArmSetup::nominal(ke);
                s.sim.seed = seed;
                tune(&mut s.sim.timing);
                s.command = CommandProfile::step(step);
                s.run(kind)?
            }
        };
        Ok(outcome.cost.unwrap_or(f64::INFINITY))
    }

    /// `ρ` of the period map at `duty` (exact for the mass, linearised for the arm), with the
    /// thesis's 2 ms delay and δ = 20 ms, Coulomb friction and noise off, the clocks changed by
    /// `tune`.
    pub(super) fn rho(self, ke: f64, duty: f64, tune: impl Fn(&mut Timing)) -> Result<f64> {
        Ok(match self {
            Plant::Mass => {
                let mut s = MassSetup::nominal(ke);
                tune(&mut s.sim.timing);
                period_map(&s, duty)?.spectral_radius()
            }
            Plant::Arm => {
                let mut s = ArmSetup::nominal(ke);
                tune(&mut s.sim.timing);
                arm_period_map(&s, duty)?.map.spectral_radius()
            }
        })
    }
}
