//! The hybrid switch (eq 2.9, MODEL §9).
//!
//! Time is cut into switching periods of `P = δ/T` samples. At a period's first sample the duty
//! policy picks `n`, quantised to `n_a = floor(nP + 0.5)` admittance samples and held. The first
//! `P − n_a` samples are impedance, the last `n_a` admittance. At every impedance → admittance
//! switch the admittance state is set by the transfer (eq 2.12–2.14) from the impedance command
//! computed at that sample and its backward difference, so the command is continuous; at
//! admittance → impedance the admittance state is dropped (eq 2.16). An admittance sample with no
//! previous sample (the run's first) starts the model at the plant state.
//!
//! What `n = 1` means is a choice ([`FullDuty`]). By default a period that is all admittance
//! continues the model from the previous sample: `n = 1` is pure admittance. With
//! [`FullDuty::Reset`] it is the thesis's `n = 1` (§2.6.2): at every period boundary the model is
//! restarted by the transfer from the impedance command at that instant, so the impedance law acts
//! for one instant per period (the state map `S_ai S_ia` of eq 2.14/2.16 in continuous time) and
//! the command itself stays the admittance set-point. For `n < 1` the two are the same schedule.

use super::{ControlError, Controller, Phase, SwitchedLaws};
use crate::lin::Lin;
use crate::plant::{Interface, IoCommand, IoInput};
use crate::policy::{DutyPolicy, quantize};

/// What a switching period with `n = 1` (all admittance samples) does at its boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FullDuty {
    /// The admittance model continues across the boundary: `n = 1` is pure admittance.
    #[default]
    Admittance,
    /// The thesis's reset (§2.6.2): at each period boundary the admittance model restarts from
    /// the transfer (eq 2.12–2.14) of the impedance command at that sample and its backward
    /// difference, as if an impedance phase of zero length preceded it.
    Reset,
}

impl FullDuty {
    /// `"admittance"` or `"reset"`, as a scenario writes it.
    pub fn name(self) -> &'static str {
        match self {
            FullDuty::Admittance => "admittance",
            FullDuty::Reset => "reset",
        }
    }
}

/// How the two laws share a switching period of duty `n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Mixing {
    /// The hybrid's switch (eq 2.9): `(1 − n)P` impedance samples, then `nP` admittance samples.
    #[default]
    Switch,
    /// Averaged control (thesis §2.6.1, MODEL §9a), the alternative the thesis argues against:
    /// at every sample both laws run and the drive applies `(1 − n) F_imp + n F_adm`, with
    /// `F_adm` the inner servo's output for the admittance model's set-point
    /// ([`crate::plant::Command::Blend`]). The model runs continuously (no transfer); `n = 0`
    /// is pure impedance and `n = 1` pure admittance, bit for bit.
    Average,
}

impl Mixing {
    /// `"switch"` or `"average"`, as a scenario writes it.
    pub fn name(self) -> &'static str {
        match self {
            Mixing::Switch => "switch",
            Mixing::Average => "average",
        }
    }
}

/// The hybrid impedance/admittance controller with duty policy `D`.
#[derive(Debug, Clone)]
pub struct Hybrid<L: SwitchedLaws<I>, I: Interface, D> {
    pub(crate) laws: L,
    policy: D,
    period: u32,
    /// What a period with `n = 1` does at its boundary.
    full_duty: FullDuty,
    /// Switching (the hybrid) or averaged control.
    mixing: Mixing,
    /// Sample index within the current period.
    slot: u32,
    /// Admittance samples in the current period.
    adm_samples: u32,
    /// Phase of the previous sample (`None` before the first).
    last: Option<Phase>,
    /// The admittance state, valid while `last == Some(Admittance)`.
    adm: Option<L::Admittance>,
    /// The impedance command computed at the previous impedance sample (with
    /// [`FullDuty::Reset`], at every sample).
    last_effort: I::Effort,
    /// Whether `last_effort` holds a command computed since the start (or was set).
    effort_valid: bool,
    /// The safety layer's bound on the change of admittance samples from one period to the
    /// next (`None`: unbounded).
    duty_step: Option<u32>,
    /// Whether a period has started since the last reset (the first period's duty is free).
    started: bool,
}

impl<I: Interface, L: SwitchedLaws<I>, D: DutyPolicy> Hybrid<L, I, D> {
    /// A hybrid of `laws` switching every `period_samples` samples, with duty policy `policy`.
    ///
    /// # Panics
    /// If `period_samples` is 0 (the scenario layer validates `δ` first).
    pub fn new(laws: L, policy: D, period_samples: u32) -> Self {
        assert!(
            period_samples > 0,
            "switching period must hold at least one sample"
        );
        Self {
            laws,
            policy,
            period: period_samples,
            full_duty: FullDuty::Admittance,
            mixing: Mixing::Switch,
            slot: 0,
            adm_samples: 0,
            last: None,
            adm: None,
            last_effort: I::Effort::zero(),
            effort_valid: false,
            duty_step: None,
            started: false,
        }
    }

    /// The same controller with the duty's change per switching period bounded by `samples`
    /// admittance samples (the safety layer's `duty_step_limit`, MODEL §17): after the first
    /// period, `n_a` moves by at most that much towards what the policy asks. `None`: unbounded.
    pub fn with_duty_step_limit(mut self, samples: Option<u32>) -> Self {
        self.duty_step = samples;
        self
    }

    /// The bound on the duty's change per period, in admittance samples.
    pub fn duty_step_limit(&self) -> Option<u32> {
        self.duty_step
    }

    /// The admittance samples of the coming period for the policy's `n`, within the duty bound.
    #[inline]
    fn schedule(&mut self, n: f64) {
        let q = quantize(n, self.period);
        self.adm_samples = match self.duty_step {
            Some(d) if self.started => q.clamp(
                self.adm_samples.saturating_sub(d),
                self.adm_samples.saturating_add(d),
            ),
            _ => q,
        };
        self.started = true;
    }

    /// The hybrid the clocks `timing` describe: switching every `timing.period_samples`
    /// samples, with `timing.full_duty` semantics at `n = 1` and `timing.mixing`.
    pub fn for_timing(laws: L, policy: D, timing: &crate::timing::Timing) -> Self {
        Self::new(laws, policy, timing.period_samples)
            .with_full_duty(timing.full_duty)
            .with_mixing(timing.mixing)
    }

    /// The same controller with `mixing` (switching, or averaged control).
    pub fn with_mixing(mut self, mixing: Mixing) -> Self {
        self.mixing = mixing;
        self
    }

    /// Switching or averaged control.
    pub fn mixing(&self) -> Mixing {
        self.mixing
    }

    /// The same hybrid with `full_duty` semantics for periods with `n = 1`.
    pub fn with_full_duty(mut self, full_duty: FullDuty) -> Self {
        self.full_duty = full_duty;
        self
    }

    /// What a period with `n = 1` does at its boundary.
    pub fn full_duty(&self) -> FullDuty {
        self.full_duty
    }

    /// The duty policy.
    pub fn policy(&self) -> &D {
        &self.policy
    }

    /// The laws.
    pub fn laws(&self) -> &L {
        &self.laws
    }

    /// The admittance state, while in the admittance phase.
    pub fn admittance_state(&self) -> Option<&L::Admittance> {
        self.adm.as_ref()
    }

    /// Resumes as if the previous sample was admittance and left the model at `state`: the next
    /// admittance sample continues from it (no transfer, no start at the plant state); an
    /// impedance sample drops it (eq 2.16). For analyses that probe the period map.
    pub fn set_admittance_state(&mut self, state: L::Admittance) {
        self.adm = Some(state);
        self.last = Some(Phase::Admittance);
    }

    /// The impedance command computed at the most recent impedance sample (zero before the
    /// first; with [`FullDuty::Reset`], at the most recent sample); the transfer's backward
    /// difference `Ḟ_i` reads it.
    pub fn last_effort(&self) -> I::Effort {
        self.last_effort
    }

    /// Replaces the remembered impedance command (for analyses that probe the period map). Every
    /// impedance sample overwrites it; only an impedance → admittance switch reads it.
    pub fn set_last_effort(&mut self, effort: I::Effort) {
        self.last_effort = effort;
        self.effort_valid = true;
    }

    /// The index of the next sample within its switching period (`0` at a period boundary).
    pub fn slot(&self) -> u32 {
        self.slot
    }

    /// One sample of averaged control at the current period's duty.
    #[inline]
    fn average(&mut self, input: &IoInput<I>) -> Result<IoCommand<I>, ControlError> {
        let f = self.laws.impedance(input);
        self.last_effort = f;
        self.effort_valid = true;
        if self.adm_samples == 0 {
            self.adm = None;
            self.last = Some(Phase::Impedance);
            return Ok(IoCommand::<I>::Effort(f));
        }
        let mut s = match self.adm {
            Some(s) => s,
            None => self.laws.admittance_from_plant(input),
        };
        let sp = self.laws.setpoint(&s, input)?;
        self.laws.advance(&mut s, input);
        self.adm = Some(s);
        self.last = Some(Phase::Admittance);
        if self.adm_samples == self.period {
            return Ok(IoCommand::<I>::Setpoint(sp));
        }
        Ok(IoCommand::<I>::Blend {
            effort: f,
            setpoint: sp,
            weight: f64::from(self.adm_samples) / f64::from(self.period),
        })
    }

    /// The admittance state continuing this sample's impedance command (`effort`, or computed
    /// here if not given) and its backward difference from the remembered one.
    #[inline]
    fn transfer(&self, input: &IoInput<I>, effort: Option<I::Effort>) -> L::Admittance {
        let f = effort.unwrap_or_else(|| self.laws.impedance(input));
        let rate = (f - self.last_effort) * (1.0 / self.laws.sample_period());
        self.laws.transfer(input, f, rate)
    }
}

impl<I: Interface, L: SwitchedLaws<I>, D: DutyPolicy> Controller<I> for Hybrid<L, I, D> {
    #[inline]
    fn update(&mut self, input: &IoInput<I>) -> Result<IoCommand<I>, ControlError> {
        let boundary = self.slot == 0;
        if self.policy.observes() {
            let features = self.laws.features(input);
            self.policy.observe(input.t, features.as_ref());
            if boundary {
                let n = self.policy.duty(input.t, features.as_ref());
                self.schedule(n);
            }
        } else if boundary {
            let n = self
                .policy
                .duty(input.t, self.laws.features(input).as_ref());
            self.schedule(n);
        }
        let admittance = self.slot >= self.period - self.adm_samples;
        self.slot += 1;
        if self.slot == self.period {
            self.slot = 0;
        }
        if self.mixing == Mixing::Average {
            return self.average(input);
        }
        if !admittance {
            let f = self.laws.impedance(input);
            self.last_effort = f;
            self.effort_valid = true;
            self.last = Some(Phase::Impedance);
            self.adm = None;
            return Ok(IoCommand::<I>::Effort(f));
        }
        let reset = self.full_duty == FullDuty::Reset;
        let restart = reset && boundary && self.adm_samples == self.period;
        // With the reset the impedance command is needed at every sample: the next reset's
        // backward difference reads it. Computed once, for that and for this sample's transfer.
        let effort = reset.then(|| self.laws.impedance(input));
        let mut s = match (self.last, self.adm) {
            (Some(Phase::Admittance), Some(s)) if !restart => s,
            (Some(Phase::Impedance), _) => self.transfer(input, effort),
            _ if restart && self.effort_valid => self.transfer(input, effort),
            _ => self.laws.admittance_from_plant(input),
        };
        if let Some(f) = effort {
            self.last_effort = f;
            self.effort_valid = true;
        }
        let sp = self.laws.setpoint(&s, input)?;
        self.laws.advance(&mut s, input);
        self.adm = Some(s);
        self.last = Some(Phase::Admittance);
        Ok(IoCommand::<I>::Setpoint(sp))
    }

    fn phase(&self) -> Phase {
        self.last.unwrap_or(Phase::Impedance)
    }

    fn duty(&self) -> f64 {
        f64::from(self.adm_samples) / f64::from(self.period)
    }

    fn reset(&mut self) {
        self.slot = 0;
        self.adm_samples = 0;
        self.last = None;
        self.adm = None;
        self.last_effort = I::Effort::zero();
        self.effort_valid = false;
        self.started = false;
        self.policy.reset();
    }
}
