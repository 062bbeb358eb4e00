//! Plants: a robot, its drive and its environment as one continuous-time system.
//!
//! A plant is a pure right-hand side `ẋ = f(t, x, u)` (the integrator lives in
//! [`integrate`](crate::integrate)); the [`sim`](crate::sim) loop steps it with the command the
//! controller holds over the sample. What the controller sees of the plant is only its
//! [`Interface`]: measured kinematics, the measured contact force and the command reference in;
//! an effort or a servo set-point out.

use crate::contact::Contact;
use crate::lin::Lin;
use crate::profile::{Ref1, Stiffness};

/// The signal types between a robot and its controller.
pub trait Interface {
    /// Measured kinematics at a sample (positions and velocities).
    type Kinematics: Copy + std::fmt::Debug;
    /// The measured contact force (N), one component per Cartesian direction.
    type Force: Lin;
    /// The commanded virtual position with its derivatives, in the controller's frame.
    type Reference: Copy + std::fmt::Debug;
    /// A force or torque command, held over the sample (zero-order hold).
    type Effort: Lin;
    /// A servo set-point with its rate, followed by the drive's inner position loop with a
    /// first-order hold over the sample.
    type Setpoint: Copy + std::fmt::Debug;
}

/// What the controller asks of the drive for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command<E, S> {
    /// Apply this force/torque until the next sample (impedance phase).
    Effort(E),
    /// Track this set-point with the inner servo until the next sample (admittance phase).
    Setpoint(S),
    /// Averaged control (thesis §2.6.1, MODEL §9a): the drive applies `(1 − w)` times the
    /// effort, held, plus `w` times the inner servo's output for the set-point, `w ∈ (0, 1)`.
    Blend {
        /// The impedance law's effort.
        effort: E,
        /// The admittance model's set-point.
        setpoint: S,
        /// The admittance share `w = n`.
        weight: f64,
    },
}

/// The command type of an interface.
pub type IoCommand<I> = Command<<I as Interface>::Effort, <I as Interface>::Setpoint>;

/// One sample's input to a controller: time, measured kinematics, measured force, command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Input<K, F, R> {
    /// Sample time `t_k` (s).
    pub t: f64,
    /// Measured kinematics.
    pub kin: K,
    /// Measured contact force `F̃` (N).
    pub force: F,
    /// Commanded virtual position `x_0` and derivatives at `t_k`.
    pub reference: R,
}

/// The input type of an interface.
pub type IoInput<I> =
    Input<<I as Interface>::Kinematics, <I as Interface>::Force, <I as Interface>::Reference>;

/// A robot with its drive and environment, as a continuous-time system.
pub trait Plant {
    /// The signals it exchanges with a controller.
    type Io: Interface;
    /// The integrated state.
    type State: Lin;

    /// The state at `t = 0` (at rest, in contact at the spring's rest point).
    fn initial_state(&self) -> Self::State;

    /// `ẋ = f(t, x, u)`, with `u` the command issued at the sample time `t_k <= t`.
    fn deriv(&self, t: f64, x: &Self::State, u: &IoCommand<Self::Io>, t_k: f64) -> Self::State;

    /// The true contact force on the robot at `(t, x)` (N).
    fn contact_force(&self, t: f64, x: &Self::State) -> <Self::Io as Interface>::Force;

    /// The drive's effort at `(t, x)` under command `u` issued at `t_k` (for traces).
    fn effort(
        &self,
        t: f64,
        x: &Self::State,
        u: &IoCommand<Self::Io>,
        t_k: f64,
    ) -> <Self::Io as Interface>::Effort;

    /// The exact kinematic measurement of the state.
    fn kinematics(&self, x: &Self::State) -> <Self::Io as Interface>::Kinematics;

    /// The displacement along the controlled (normal) direction from the contact point (m); the
    /// cost compares it with the 1-D reference.
    fn normal_position(&self, x: &Self::State) -> f64;

    /// The environment's stiffness along the controlled direction, `k_e(t)`.
    fn stiffness(&self) -> &Stiffness;

    /// The contact law along the controlled direction (MODEL §6a).
    fn contact(&self) -> &Contact;

    /// The 1-D command along the controlled direction, as the controller's reference.
    fn reference(&self, r: Ref1) -> <Self::Io as Interface>::Reference;
}

/// `sign(v)` with `sign(0) = 0`, without branches.
#[inline(always)]
pub fn sign0(v: f64) -> f64 {
    f64::from(u8::from(v > 0.0)) - f64::from(u8::from(v < 0.0))
}
