//! What the two plants' experiment setups ([`MassSetup`], [`ArmSetup`]) have in common, so
//! code that only changes the environment, the command or the clocks is written once.

use crate::arm::ArmSetup;
use crate::contact::Contact;
use crate::error::ParamError;
use crate::mass::MassSetup;
use crate::profile::{CommandProfile, Stiffness};
use crate::sim::SimConfig;

/// A complete experiment on one plant: plant and model parameters, gains, environment,
/// command and simulation settings.
pub trait Setup: Clone + PartialEq {
    /// The environment's stiffness `k_e(t)`.
    fn stiffness(&self) -> &Stiffness;
    /// The environment's stiffness, to change.
    fn stiffness_mut(&mut self) -> &mut Stiffness;
    /// The contact law and gap (MODEL §6a).
    fn contact(&self) -> &Contact;
    /// The command `x_0(t)`.
    fn command(&self) -> &CommandProfile;
    /// The command, to change.
    fn command_mut(&mut self) -> &mut CommandProfile;
    /// Clocks, sensor, seed, duration.
    fn sim(&self) -> &SimConfig;
    /// Clocks, sensor, seed, duration, to change.
    fn sim_mut(&mut self) -> &mut SimConfig;
    /// Removes the plant's Coulomb friction (its one non-linearity besides the controller's
    /// switching).
    fn remove_coulomb_friction(&mut self);
    /// Checks every parameter.
    fn validate(&self) -> Result<(), ParamError>;
}

macro_rules! impl_setup {
    ($t:ty, |$s:ident| $coulomb:expr) => {
        impl Setup for $t {
            fn stiffness(&self) -> &Stiffness {
                &self.stiffness
            }
            fn stiffness_mut(&mut self) -> &mut Stiffness {
                &mut self.stiffness
            }
            fn contact(&self) -> &Contact {
                &self.contact
            }
            fn command(&self) -> &CommandProfile {
                &self.command
            }
            fn command_mut(&mut self) -> &mut CommandProfile {
                &mut self.command
            }
            fn sim(&self) -> &SimConfig {
                &self.sim
            }
            fn sim_mut(&mut self) -> &mut SimConfig {
                &mut self.sim
            }
            fn remove_coulomb_friction(&mut self) {
                let $s = self;
                $coulomb = 0.0;
            }
            fn validate(&self) -> Result<(), ParamError> {
                <$t>::validate(self)
            }
        }
    };
}

impl_setup!(MassSetup, |s| s.plant.coulomb);
impl_setup!(ArmSetup, |s| s.friction.coulomb);

/// Whether `s` equals `first` in everything but the stiffness, the command and the noise
/// stream (seed and stream index): what the runs of one training batch may differ in.
pub fn differs_only_in_environment<S: Setup>(s: &S, first: &S) -> bool {
    let mut shared = s.clone();
    *shared.stiffness_mut() = first.stiffness().clone();
    *shared.command_mut() = first.command().clone();
    shared.sim_mut().seed = first.sim().seed;
    shared.sim_mut().stream = first.sim().stream;
    &shared == first
}
