//! Errors: invalid parameters (before a run) and faults (during a run).

use std::fmt;

/// A parameter that fails its requirement. `field` is the parameter's name as the core knows it
/// (e.g. `"mass"`); callers that read scenario files prefix their section (`"plant.mass"`).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamError {
    /// The parameter's name.
    pub field: String,
    /// The offending value, as text (numbers keep their full precision).
    pub value: String,
    /// What the value must satisfy, e.g. `"must be > 0"`.
    pub requirement: String,
}

impl ParamError {
    /// A numeric parameter that fails `requirement`.
    pub fn new(field: impl Into<String>, value: f64, requirement: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: format_value(value),
            requirement: requirement.into(),
        }
    }

    /// The same error with `prefix.` put before the field name.
    #[must_use]
    pub fn within(mut self, prefix: &str) -> Self {
        if !prefix.is_empty() {
            self.field = format!("{prefix}.{}", self.field);
        }
        self
    }
}

fn format_value(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v.is_infinite() {
        if v > 0.0 { "inf".into() } else { "-inf".into() }
    } else if v != 0.0 && !(1e-6..1e16).contains(&v.abs()) {
        // `1e-13`, not `0.0000000000001`: the value as a user would write it.
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.field, self.value, self.requirement)
    }
}

impl std::error::Error for ParamError {}

/// Checks that `value` is finite and `> 0`.
pub fn positive(field: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be a finite number > 0"))
    }
}

/// Checks that `value` is finite and `>= 0`.
pub fn non_negative(field: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ParamError::new(
            field,
            value,
            "must be a finite number >= 0",
        ))
    }
}

/// Checks that `value` is finite.
pub fn finite(field: &str, value: f64) -> Result<f64, ParamError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ParamError::new(field, value, "must be a finite number"))
    }
}

/// Why a run stopped early. A fault is a result, not a panic: the run is reported unstable or
/// failed, with the time and the values that caused it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fault {
    /// The plant state became non-finite or left the divergence bound.
    Diverged {
        /// Time of the first outer sample at which the divergence was seen (s).
        time: f64,
        /// Normal position at that time (m); non-finite if the state was.
        position: f64,
    },
    /// The reference trajectory `x_r` (the desired impedance's ideal response) became
    /// non-finite or left the divergence bound, while the plant had not.
    Reference {
        /// Time of the first outer sample at which it was seen (s).
        time: f64,
        /// `x_r` at that time (m).
        position: f64,
    },
    /// The accumulated cost became non-finite (a guard: with the plant and the reference
    /// inside the bound it cannot).
    Cost {
        /// Time of the sample (s).
        time: f64,
        /// The running sum at that time.
        value: f64,
    },
    /// A controller could not compute its command (e.g. a set-point outside the workspace).
    Control {
        /// Time of the sample (s).
        time: f64,
        /// What went wrong.
        reason: FaultReason,
        /// Position at which it happened (m), up to two components.
        position: [f64; 2],
    },
}

impl Fault {
    /// The time of the sample at which the run stopped (s).
    pub fn time(&self) -> f64 {
        match *self {
            Fault::Diverged { time, .. }
            | Fault::Reference { time, .. }
            | Fault::Cost { time, .. }
            | Fault::Control { time, .. } => time,
        }
    }
}

/// The reason for a [`Fault::Control`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultReason {
    /// An inverse-kinematics target outside the reachable workspace.
    Unreachable,
    /// A Jacobian whose determinant is below the singularity bound.
    Singular,
}

impl fmt::Display for Fault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Fault::Diverged { time, position } => {
                write!(f, "diverged at t = {time:.4} s (position {position:.4e} m)")
            }
            Fault::Reference { time, position } => write!(
                f,
                "reference diverged at t = {time:.4} s (x_r = {position:.4e} m): the target impedance is too fast for the plant step"
            ),
            Fault::Cost { time, value } => {
                write!(f, "cost non-finite at t = {time:.4} s (sum {value:e})")
            }
            Fault::Control {
                time,
                reason,
                position,
            } => {
                let what = match reason {
                    FaultReason::Unreachable => "set-point outside the workspace",
                    FaultReason::Singular => "singular Jacobian",
                };
                write!(
                    f,
                    "{what} at t = {time:.4} s (position ({:.4}, {:.4}) m)",
                    position[0], position[1]
                )
            }
        }
    }
}

impl std::error::Error for Fault {}
