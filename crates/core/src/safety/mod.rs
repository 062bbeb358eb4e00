//! The safety layer (MODEL §17): guards around any controller, for a robot's loop.
//!
//! [`Guarded`] wraps a [`Controller`](crate::control::Controller) and is one itself, so it runs
//! wherever a controller runs (the simulator, the Python package, the C ABI, a deployment loop).
//! Every guard is optional ([`SafetyParams`]); with all of them off the wrapper is transparent:
//! the wrapped controller's commands and errors, bit for bit (a retarget still ramps). With any
//! guard on, the measurement check and the fallback below are on too. Per sample, in this order:
//!
//! 1. **Measurement check.** Kinematics, force and reference must be finite and the force no
//!    older than `stale_after` (the caller stamps it: [`Guarded::update_stamped`]). A failing
//!    check latches a [`SafetyFault`]; so does a control error of the wrapped controller (an
//!    unreachable or singular set-point) or a non-finite command from it.
//! 2. **Force filter** (optional): a first-order low-pass ([`LowPass`]) at cutoff `f_c` on the
//!    measured force before the controller sees it. Its state is a state of the closed loop, and
//!    the stability maps carry it ([`crate::stability`]), the 1-DOF exact and the arm's linearised.
//! 3. **The controller**, or while a fault is latched the **fallback**: the impedance law of the
//!    same laws with each bad input replaced by its last good value (a held, compliant command:
//!    the robot keeps the impedance it was given instead of acting on garbage). The fault clears
//!    by [`Guarded::clear_fault`], or by itself after `recover_after` seconds of good inputs;
//!    the wrapped controller is then reset and restarts from the measured state.
//! 4. **Command limits**: each component of an effort saturated to `±effort_limit`; a servo
//!    set-point's velocity and acceleration bounded (per component, [`SetpointLimiter`]). At an
//!    impedance → admittance switch the limiter starts at the transferred set-point: limiting
//!    the transfer itself would make the force jump, which the transfer exists to prevent.
//!
//! A command the wrapper returns is always finite: a non-finite command of the wrapped
//! controller is a fault, and where the fallback itself is not finite (the arm's impedance law
//! at an exact singularity) the command is zero effort, the drive's safe torque off.
//!
//! Two guards act inside the controller rather than around it: the bound on the duty's change
//! per switching period (the hybrid's own quantised duty, [`crate::control::Hybrid`]), and the
//! bumpless change of the desired impedance ([`Guarded::retarget`]: the laws' parameters move
//! linearly to the new ones over `retarget_time`, so the command has no jump).

mod filter;
mod guard;
mod limits;
mod signals;

pub use filter::LowPass;
pub use guard::{Guarded, guarded};
pub use limits::{SetpointLimiter, saturate};
pub use signals::{GuardSignals, LawsMut, Retarget};

use crate::error::{ParamError, positive};

/// Which guards act, and their limits. `None` turns a guard off.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyParams {
    /// Each component of an effort is clamped to `±effort_limit` (N for the mass, N·m per joint
    /// for the arm).
    pub effort_limit: Option<f64>,
    /// Each component of a set-point's velocity is bounded by this (m/s for the mass, rad/s per
    /// joint for the arm).
    pub setpoint_velocity_limit: Option<f64>,
    /// Each component of a set-point's acceleration is bounded by this (m/s², rad/s²).
    pub setpoint_acceleration_limit: Option<f64>,
    /// The duty may change by at most this much from one switching period to the next (in
    /// `(0, 1]`, rounded down to whole samples of the period, at least one).
    pub duty_step_limit: Option<f64>,
    /// A force measurement older than this (s) is a fault.
    pub stale_after: Option<f64>,
    /// After this long (s) of good inputs a latched measurement fault clears by itself; `None`
    /// keeps it until [`Guarded::clear_fault`].
    pub recover_after: Option<f64>,
    /// Cutoff (Hz) of the first-order low-pass filter on the measured force.
    pub force_filter: Option<f64>,
    /// The time (s) over which [`Guarded::retarget`] moves the desired impedance.
    pub retarget_time: f64,
}

impl Default for SafetyParams {
    fn default() -> Self {
        Self::OFF
    }
}

impl SafetyParams {
    /// Every guard off (a retarget still ramps over 0.1 s).
    pub const OFF: Self = Self {
        effort_limit: None,
        setpoint_velocity_limit: None,
        setpoint_acceleration_limit: None,
        duty_step_limit: None,
        stale_after: None,
        recover_after: None,
        force_filter: None,
        retarget_time: 0.1,
    };

    /// Whether every guard is off (`retarget_time` is a setting of [`Guarded::retarget`], not a
    /// guard: it does not count).
    pub fn is_off(&self) -> bool {
        Self {
            retarget_time: Self::OFF.retarget_time,
            ..*self
        } == Self::OFF
    }

    /// Checks every limit (positive, finite; the duty bound in `(0, 1]`, the filter's cutoff
    /// below the Nyquist frequency `1/(2T)` of sample period `sample_period`). Field names are
    /// the scenario's `safety.*`.
    pub fn validate(&self, sample_period: f64) -> Result<(), ParamError> {
        let named = [
            ("effort_limit", self.effort_limit),
            ("setpoint_velocity_limit", self.setpoint_velocity_limit),
            (
                "setpoint_acceleration_limit",
                self.setpoint_acceleration_limit,
            ),
            ("duty_step_limit", self.duty_step_limit),
            ("stale_after", self.stale_after),
            ("recover_after", self.recover_after),
            ("force_filter", self.force_filter),
        ];
        for (name, v) in named {
            if let Some(v) = v {
                positive(name, v)?;
            }
        }
        if let Some(d) = self.duty_step_limit
            && d > 1.0
        {
            return Err(ParamError::new("duty_step_limit", d, "must lie in (0, 1]"));
        }
        if let Some(fc) = self.force_filter {
            let nyquist = 0.5 / sample_period;
            if fc >= nyquist {
                return Err(ParamError::new(
                    "force_filter",
                    fc,
                    format!("must be below the Nyquist frequency 1/(2T) = {nyquist} Hz"),
                ));
            }
        }
        if !(self.retarget_time.is_finite() && self.retarget_time >= 0.0) {
            return Err(ParamError::new(
                "retarget_time",
                self.retarget_time,
                "must be finite and non-negative",
            ));
        }
        Ok(())
    }

    /// The parameters with only the guards a linear analysis keeps: the force filter (the
    /// others are nonlinear and act only at large deviations).
    pub fn linear_part(&self) -> Self {
        Self {
            force_filter: self.force_filter,
            ..Self::OFF
        }
    }

    /// The duty bound in admittance samples of a period of `period` samples: `⌊d P⌋`, at
    /// least 1.
    pub fn duty_step_samples(&self, period: u32) -> Option<u32> {
        self.duty_step_limit
            .map(|d| ((d * f64::from(period)).floor() as u32).max(1))
    }
}

/// What tripped the fallback.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FaultKind {
    /// A non-finite joint position or velocity.
    Kinematics,
    /// A non-finite force component.
    Force,
    /// A non-finite reference (the commanded virtual position or a derivative).
    Reference,
    /// The force is older than `stale_after`: its age (s).
    Stale(f64),
    /// The wrapped controller could not compute a command (unreachable or singular set-point).
    Control(crate::error::FaultReason),
    /// The wrapped controller returned a non-finite command.
    Command,
}

impl FaultKind {
    /// A short name: `kinematics`, `force`, `reference`, `stale`, `control`, `command`.
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Kinematics => "kinematics",
            FaultKind::Force => "force",
            FaultKind::Reference => "reference",
            FaultKind::Stale(_) => "stale",
            FaultKind::Control(_) => "control",
            FaultKind::Command => "command",
        }
    }
}

/// A latched fault: what and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyFault {
    /// What tripped it.
    pub kind: FaultKind,
    /// The sample time at which it tripped (s).
    pub time: f64,
}

/// How often each guard acted since the last reset (samples).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GuardActivity {
    /// Samples whose effort was saturated.
    pub saturated: u64,
    /// Samples whose set-point was rate-limited.
    pub rate_limited: u64,
    /// Faults latched.
    pub faults: u64,
    /// Samples commanded by the fallback.
    pub fallback: u64,
    /// Faults that cleared (by themselves or by [`Guarded::clear_fault`]).
    pub recoveries: u64,
}

/// What the safety layer did in a run: its counters and the most recent fault.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuardRecord {
    /// How often each guard acted.
    pub activity: GuardActivity,
    /// The most recent fault latched (cleared or not).
    pub last_fault: Option<SafetyFault>,
}
