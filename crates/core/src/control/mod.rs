//! Clocked controllers: `update(&mut self, input) -> command`, once per sample `T`.
//!
//! A controller knows the robot only through its [`Interface`]: it never sees the plant, the
//! integrator or the simulator's clock, so the same object runs in a deployment loop. Updates do
//! not allocate.
//!
//! The two control laws of one robot, and the map between their states, form a
//! [`SwitchedLaws`]; from it come the three controllers: [`ImpedanceControl`],
//! [`AdmittanceControl`] and the [`Hybrid`] switch (eq 2.9).

mod hybrid;

pub use hybrid::{FullDuty, Hybrid, Mixing};

use crate::error::FaultReason;
use crate::plant::{Interface, IoCommand, IoInput};

/// Which law produced a sample's command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Impedance control: an effort, held (zero-order hold).
    Impedance,
    /// Admittance control: a servo set-point with first-order hold.
    Admittance,
}

/// A controller could not compute a command (the run stops and is reported as failed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlError {
    /// What went wrong.
    pub reason: FaultReason,
    /// The offending position (m), up to two components.
    pub position: [f64; 2],
}

/// A discrete controller clocked at the sample period.
pub trait Controller<I: Interface> {
    /// Computes the command for the sample described by `input`.
    fn update(&mut self, input: &IoInput<I>) -> Result<IoCommand<I>, ControlError>;
    /// [`Controller::update`] for a force measured at `force_time` (the same clock as
    /// `input.t`). Only the safety layer reads the stamp (to detect a stale force,
    /// [`crate::safety::Guarded`]); every other controller ignores it.
    #[inline]
    fn update_stamped(
        &mut self,
        input: &IoInput<I>,
        force_time: f64,
    ) -> Result<IoCommand<I>, ControlError> {
        let _ = force_time;
        self.update(input)
    }
    /// The phase of the last update.
    fn phase(&self) -> Phase;
    /// The duty cycle in effect at the last update (quantised), `0` for impedance, `1` for
    /// admittance.
    fn duty(&self) -> f64;
    /// Returns to the state before the first update.
    fn reset(&mut self);
}

/// A robot's impedance law, admittance law and the transfer between their states.
pub trait SwitchedLaws<I: Interface> {
    /// The admittance model's state (the desired trajectory `x_d, ẋ_d`).
    type Admittance: Copy;
    /// The measured feature vector a duty policy sees.
    type Features: Copy + AsRef<[f64]>;

    /// The sample period `T` the laws were built for (s).
    fn sample_period(&self) -> f64;
    /// The impedance effort for this sample.
    fn impedance(&self, input: &IoInput<I>) -> I::Effort;
    /// The admittance state when it has no history: at the measured plant state.
    fn admittance_from_plant(&self, input: &IoInput<I>) -> Self::Admittance;
    /// The admittance state that continues the impedance command `effort` and its rate
    /// `effort_rate` (eq 2.12–2.14).
    fn transfer(
        &self,
        input: &IoInput<I>,
        effort: I::Effort,
        effort_rate: I::Effort,
    ) -> Self::Admittance;
    /// The servo set-point at this sample from the admittance state.
    fn setpoint(
        &self,
        state: &Self::Admittance,
        input: &IoInput<I>,
    ) -> Result<I::Setpoint, ControlError>;
    /// Advances the admittance state to the next sample with the measured force held.
    fn advance(&self, state: &mut Self::Admittance, input: &IoInput<I>);
    /// The duty policy's inputs at this sample.
    fn features(&self, input: &IoInput<I>) -> Self::Features;
}

/// Pure impedance control: the impedance law at every sample.
#[derive(Debug, Clone)]
pub struct ImpedanceControl<L> {
    pub(crate) laws: L,
}

impl<L> ImpedanceControl<L> {
    /// Impedance control with these laws.
    pub fn new(laws: L) -> Self {
        Self { laws }
    }
}

impl<I: Interface, L: SwitchedLaws<I>> Controller<I> for ImpedanceControl<L> {
    #[inline]
    fn update(&mut self, input: &IoInput<I>) -> Result<IoCommand<I>, ControlError> {
        Ok(IoCommand::<I>::Effort(self.laws.impedance(input)))
    }
    fn phase(&self) -> Phase {
        Phase::Impedance
    }
    fn duty(&self) -> f64 {
        0.0
    }
    fn reset(&mut self) {}
}

/// Pure admittance control: the admittance model, started at the plant state, drives the servo.
#[derive(Debug, Clone)]
pub struct AdmittanceControl<L: SwitchedLaws<I>, I: Interface> {
    pub(crate) laws: L,
    state: Option<L::Admittance>,
}

impl<L: SwitchedLaws<I>, I: Interface> AdmittanceControl<L, I> {
    /// Admittance control with these laws.
    pub fn new(laws: L) -> Self {
        Self { laws, state: None }
    }
}

impl<I: Interface, L: SwitchedLaws<I>> Controller<I> for AdmittanceControl<L, I> {
    #[inline]
    fn update(&mut self, input: &IoInput<I>) -> Result<IoCommand<I>, ControlError> {
        let mut s = match self.state {
            Some(s) => s,
            None => self.laws.admittance_from_plant(input),
        };
        let sp = self.laws.setpoint(&s, input)?;
        self.laws.advance(&mut s, input);
        self.state = Some(s);
        Ok(IoCommand::<I>::Setpoint(sp))
    }
    fn phase(&self) -> Phase {
        Phase::Admittance
    }
    fn duty(&self) -> f64 {
        1.0
    }
    fn reset(&mut self) {
        self.state = None;
    }
}

/// The three controllers with a fixed duty cycle, as a scenario names them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControllerKind {
    /// Pure impedance control.
    Impedance,
    /// Pure admittance control.
    Admittance,
    /// The hybrid with a fixed duty cycle `n ∈ [0, 1]`.
    Hybrid {
        /// The duty cycle `n` (quantised to multiples of `T/δ`).
        duty: f64,
    },
}

impl ControllerKind {
    /// A short label: `impedance`, `admittance` or `hybrid n=0.60`.
    pub fn label(&self) -> String {
        match self {
            ControllerKind::Impedance => "impedance".into(),
            ControllerKind::Admittance => "admittance".into(),
            ControllerKind::Hybrid { duty } => format!("hybrid n={duty:.2}"),
        }
    }
}

/// A controller with any duty policy: what a scenario's `[controller]` resolves to.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // built once per run; the network's weights stay inline
pub enum ControllerSpec {
    /// Pure impedance control.
    Impedance,
    /// Pure admittance control.
    Admittance,
    /// The hybrid with a duty policy.
    Hybrid(crate::policy::Policy),
}

impl From<ControllerKind> for ControllerSpec {
    fn from(k: ControllerKind) -> Self {
        match k {
            ControllerKind::Impedance => ControllerSpec::Impedance,
            ControllerKind::Admittance => ControllerSpec::Admittance,
            ControllerKind::Hybrid { duty } => {
                ControllerSpec::Hybrid(crate::policy::Policy::Fixed(crate::policy::FixedDuty(duty)))
            }
        }
    }
}

impl ControllerSpec {
    /// A short label: `impedance`, `admittance`, `hybrid n=0.60`, `hybrid (map)`, `hybrid (neural)`,
    /// `hybrid (estimated map)`, each with ` + supervisor` when supervised.
    pub fn label(&self) -> String {
        use crate::policy::Policy;
        match self {
            ControllerSpec::Impedance => "impedance".into(),
            ControllerSpec::Admittance => "admittance".into(),
            ControllerSpec::Hybrid(Policy::Fixed(d)) => {
                ControllerKind::Hybrid { duty: d.0 }.label()
            }
            ControllerSpec::Hybrid(Policy::Map(_)) => "hybrid (map)".into(),
            ControllerSpec::Hybrid(Policy::Neural(_)) => "hybrid (neural)".into(),
            ControllerSpec::Hybrid(Policy::Estimated(_)) => "hybrid (estimated map)".into(),
            ControllerSpec::Hybrid(Policy::Supervised(s)) => {
                let inner = ControllerSpec::Hybrid(s.inner.clone()).label();
                format!("{inner} + supervisor")
            }
        }
    }
}

/// Any of the three controllers over the same laws, built from a [`ControllerSpec`]: one
/// branch per sample on the variant, so a scenario's controller is chosen at run time without
/// dynamic dispatch.
#[derive(Clone)]
#[allow(clippy::large_enum_variant)] // one per run
pub enum AnyController<L: SwitchedLaws<I>, I: Interface> {
    /// Pure impedance.
    Impedance(ImpedanceControl<L>),
    /// Pure admittance.
    Admittance(AdmittanceControl<L, I>),
    /// The hybrid with any policy.
    Hybrid(Hybrid<L, I, crate::policy::Policy>),
}

impl<I: Interface, L: SwitchedLaws<I>> AnyController<L, I> {
    /// The controller `spec` names, over `laws`, switching as `timing` says (every
    /// `timing.period_samples` samples, `timing.full_duty` at `n = 1`).
    /// Checks the policy: a fixed duty in [0, 1]; a network whose input count is the laws'
    /// feature count (`inputs`, named `input_names` in the message).
    pub fn new(
        laws: L,
        spec: &ControllerSpec,
        timing: &crate::timing::Timing,
        input_names: &str,
    ) -> Result<Self, crate::ParamError> {
        use crate::policy::Policy;
        let inputs = input_names.split(',').count();
        match spec {
            ControllerSpec::Hybrid(Policy::Fixed(d)) if !(0.0..=1.0).contains(&d.0) => {
                return Err(crate::ParamError::new(
                    "controller.duty",
                    d.0,
                    "must lie in [0, 1]",
                ));
            }
            ControllerSpec::Hybrid(Policy::Neural(net)) if net.inputs() != inputs => {
                return Err(crate::ParamError::new(
                    "controller.weights",
                    net.inputs() as f64,
                    format!("inputs: this plant's network has {inputs} inputs ({input_names})"),
                ));
            }
            _ => {}
        }
        Ok(match spec {
            ControllerSpec::Impedance => AnyController::Impedance(ImpedanceControl::new(laws)),
            ControllerSpec::Admittance => AnyController::Admittance(AdmittanceControl::new(laws)),
            ControllerSpec::Hybrid(p) => {
                AnyController::Hybrid(Hybrid::for_timing(laws, p.clone(), timing))
            }
        })
    }
}

impl<I: Interface, L: SwitchedLaws<I>> Controller<I> for AnyController<L, I> {
    #[inline]
    fn update(&mut self, input: &IoInput<I>) -> Result<IoCommand<I>, ControlError> {
        match self {
            AnyController::Impedance(c) => c.update(input),
            AnyController::Admittance(c) => c.update(input),
            AnyController::Hybrid(c) => c.update(input),
        }
    }
    fn phase(&self) -> Phase {
        match self {
            AnyController::Impedance(c) => c.phase(),
            AnyController::Admittance(c) => c.phase(),
            AnyController::Hybrid(c) => c.phase(),
        }
    }
    fn duty(&self) -> f64 {
        match self {
            AnyController::Impedance(c) => c.duty(),
            AnyController::Admittance(c) => c.duty(),
            AnyController::Hybrid(c) => c.duty(),
        }
    }
    fn reset(&mut self) {
        match self {
            AnyController::Impedance(c) => c.reset(),
            AnyController::Admittance(c) => c.reset(),
            AnyController::Hybrid(c) => c.reset(),
        }
    }
}
