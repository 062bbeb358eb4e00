//! [`Guarded`]: the safety layer around a controller (see the module docs).

use super::{
    FaultKind, GuardActivity, GuardRecord, GuardSignals, LawsMut, LowPass, Retarget, SafetyFault,
    SafetyParams, SetpointLimiter, saturate,
};
use crate::control::{
    AnyController, ControlError, Controller, ControllerSpec, Phase, SwitchedLaws,
};
use crate::lin::Lin;
use crate::plant::{Command, Input, IoCommand, IoInput};
use crate::timing::Timing;

/// A desired-impedance change in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ramp<T> {
    from: T,
    to: T,
    /// The sample time of the first ramped sample (set at the first update after the request).
    start: Option<f64>,
}

/// The safety layer around controller `C` over laws `L` (MODEL §17).
#[derive(Debug, Clone)]
pub struct Guarded<L: SwitchedLaws<I> + Retarget, I: GuardSignals, C> {
    inner: C,
    laws: L,
    params: SafetyParams,
    sample_period: f64,
    filter: Option<LowPass<I::Force>>,
    limiter: Option<SetpointLimiter<I::Coord>>,
    good_kinematics: Option<I::Kinematics>,
    good_force: Option<I::Force>,
    good_reference: Option<I::Reference>,
    fault: Option<SafetyFault>,
    /// Since when every input has been good (for `recover_after`).
    good_since: Option<f64>,
    ramp: Option<Ramp<L::Target>>,
    activity: GuardActivity,
    /// The most recent fault latched (kept after it clears).
    last_fault: Option<SafetyFault>,
    /// Whether the last command came from the fallback.
    in_fallback: bool,
    /// Every guard off: the wrapper is transparent.
    off: bool,
}

/// The controller `spec` names over `laws` (as [`AnyController::new`]), with the duty bound of
/// `safety` set in the hybrid and the other guards around it. Checks `safety` (field names
/// `safety.*`).
pub fn guarded<L, I>(
    laws: L,
    spec: &ControllerSpec,
    timing: &Timing,
    input_names: &str,
    safety: &SafetyParams,
) -> Result<Guarded<L, I, AnyController<L, I>>, crate::ParamError>
where
    I: GuardSignals,
    L: SwitchedLaws<I> + Retarget + Clone,
{
    safety
        .validate(timing.sample_period)
        .map_err(|e| e.within("safety"))?;
    let mut c = AnyController::new(laws.clone(), spec, timing, input_names)?;
    if let AnyController::Hybrid(h) = c {
        c = AnyController::Hybrid(
            h.with_duty_step_limit(safety.duty_step_samples(timing.period_samples)),
        );
    }
    Ok(Guarded::new(laws, c, *safety))
}

impl<L, I, C> Guarded<L, I, C>
where
    I: GuardSignals,
    L: SwitchedLaws<I> + Retarget,
    C: Controller<I> + LawsMut<L>,
{
    /// Guards `inner` with `params`; `laws` are the laws `inner` runs (the fallback's impedance
    /// law). With every guard off ([`SafetyParams::is_off`]) the wrapper is transparent: the
    /// inner controller's commands and errors as they are, no check, no fallback (only a
    /// [`retarget`](Self::retarget) still ramps). The duty bound is the hybrid's own ([`crate::control::Hybrid::with_duty_step_limit`],
    /// set by [`guarded`]). `params` must be valid ([`SafetyParams::validate`]).
    pub fn new(laws: L, inner: C, params: SafetyParams) -> Self {
        let dt = laws.sample_period();
        let limiter = match (
            params.setpoint_velocity_limit,
            params.setpoint_acceleration_limit,
        ) {
            (None, None) => None,
            (v, a) => Some(SetpointLimiter::new(
                v.unwrap_or(f64::INFINITY),
                a.unwrap_or(f64::INFINITY),
                dt,
            )),
        };
        Self {
            inner,
            filter: params.force_filter.map(|fc| LowPass::new(fc, dt)),
            limiter,
            laws,
            params,
            sample_period: dt,
            good_kinematics: None,
            good_force: None,
            good_reference: None,
            fault: None,
            good_since: None,
            ramp: None,
            activity: GuardActivity::default(),
            last_fault: None,
            in_fallback: false,
            off: params.is_off(),
        }
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The wrapped controller, mutably.
    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }

    /// The guards' settings.
    pub fn params(&self) -> &SafetyParams {
        &self.params
    }

    /// The latched fault, if any.
    pub fn fault(&self) -> Option<SafetyFault> {
        self.fault
    }

    /// How often each guard has acted.
    pub fn activity(&self) -> GuardActivity {
        self.activity
    }

    /// The most recent fault latched since the last reset, kept after it clears.
    pub fn last_fault(&self) -> Option<SafetyFault> {
        self.last_fault
    }

    /// The activity and the most recent fault, as a run reports them.
    pub fn record(&self) -> GuardRecord {
        GuardRecord {
            activity: self.activity,
            last_fault: self.last_fault,
        }
    }

    /// Whether the last command came from the fallback.
    pub fn in_fallback(&self) -> bool {
        self.in_fallback
    }

    /// The force filter (for analyses that probe its state).
    pub fn filter(&self) -> Option<&LowPass<I::Force>> {
        self.filter.as_ref()
    }

    /// The force filter, mutably.
    pub fn filter_mut(&mut self) -> Option<&mut LowPass<I::Force>> {
        self.filter.as_mut()
    }

    /// Clears a latched fault: the next sample runs the wrapped controller again, reset so that
    /// it restarts from the measured state. Returns the fault that was latched.
    pub fn clear_fault(&mut self) -> Option<SafetyFault> {
        let f = self.fault.take();
        if f.is_some() {
            self.inner.reset();
            if let Some(l) = &mut self.limiter {
                l.release();
            }
            self.activity.recoveries += 1;
        }
        f
    }

    /// The desired impedance in use (during a change: the blend reached so far).
    pub fn target(&self) -> L::Target {
        self.laws.target()
    }

    /// Changes the desired impedance to `target` without a bump: from the next sample its
    /// parameters move linearly from the present ones to `target` over `retarget_time` (at once
    /// if that is 0). Checks `target` first (field names `target.*`).
    pub fn retarget(&mut self, target: L::Target) -> Result<(), crate::ParamError> {
        L::check(&target)?;
        self.ramp = Some(Ramp {
            from: self.laws.target(),
            to: target,
            start: None,
        });
        Ok(())
    }

    fn set_target(&mut self, t: L::Target) {
        self.laws.set_target(t);
        self.inner.laws_mut().set_target(t);
    }

    /// Advances a desired-impedance change to sample time `t` (every update does this first).
    #[inline]
    fn advance_retarget(&mut self, t: f64) {
        let Some(mut r) = self.ramp else { return };
        let start = *r.start.get_or_insert(t);
        let d = self.params.retarget_time;
        let s = if d > 0.0 {
            ((t - start + self.sample_period) / d).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let now = if s >= 1.0 {
            r.to
        } else {
            L::blend(&r.from, &r.to, s)
        };
        self.set_target(now);
        self.ramp = if s >= 1.0 { None } else { Some(r) };
    }

    /// The age of a force measured at `force_time`, if it is stale at `t` (a NaN stamp counts
    /// as stale: nothing says when the force was measured).
    #[inline]
    fn stale(&self, t: f64, force_time: f64) -> Option<f64> {
        let limit = self.params.stale_after?;
        let age = t - force_time;
        (age > limit || age.is_nan()).then_some(age)
    }

    #[cold]
    fn trip(&mut self, kind: FaultKind, t: f64) {
        if self.fault.is_none() {
            let f = SafetyFault { kind, time: t };
            self.fault = Some(f);
            self.last_fault = Some(f);
            self.activity.faults += 1;
        }
    }

    /// One sample whose force was measured at `force_time` (see [`Controller::update_stamped`]).
    #[inline]
    fn guard(&mut self, input: &IoInput<I>, force_time: f64) -> IoCommand<I> {
        let t = input.t;
        self.advance_retarget(t);
        // Each input that passes its own check is remembered as the last good one; the first
        // failing check, in this order, is the fault.
        let kin_ok = I::kinematics_finite(&input.kin);
        let force_finite = input.force.all_finite();
        let ref_ok = I::reference_finite(&input.reference);
        let stale = self.stale(t, force_time);
        let bad = if !kin_ok {
            Some(FaultKind::Kinematics)
        } else if !force_finite {
            Some(FaultKind::Force)
        } else if !ref_ok {
            Some(FaultKind::Reference)
        } else {
            stale.map(FaultKind::Stale)
        };
        if kin_ok {
            self.good_kinematics = Some(input.kin);
        }
        if force_finite && stale.is_none() {
            self.good_force = Some(input.force);
        }
        if ref_ok {
            self.good_reference = Some(input.reference);
        }
        match bad {
            Some(kind) => {
                self.trip(kind, t);
                self.good_since = None;
            }
            None => {
                let since = *self.good_since.get_or_insert(t);
                if let (Some(_), Some(after)) = (self.fault, self.params.recover_after)
                    && t - since >= after
                {
                    self.clear_fault();
                }
            }
        }
        let (Some(kin), Some(force), Some(reference)) =
            (self.good_kinematics, self.good_force, self.good_reference)
        else {
            // Nothing good measured yet: no effort at all.
            self.in_fallback = true;
            self.activity.fallback += 1;
            if let Some(l) = &mut self.limiter {
                l.release();
            }
            return Command::Effort(I::Effort::zero());
        };
        let force = match &mut self.filter {
            Some(f) => f.step(force),
            None => force,
        };
        let clean = Input {
            t,
            kin,
            force,
            reference,
        };
        let mut cmd = None;
        if self.fault.is_none() {
            match self.inner.update(&clean) {
                Ok(c) if finite::<I>(&c) => cmd = Some(c),
                Ok(_) => self.trip(FaultKind::Command, t),
                Err(e) => self.trip(FaultKind::Control(e.reason), t),
            }
        }
        self.in_fallback = cmd.is_none();
        let cmd = cmd.unwrap_or_else(|| {
            self.activity.fallback += 1;
            let f = self.laws.impedance(&clean);
            // No finite fallback (the arm's impedance law at an exact singularity): no effort at
            // all, the drive's safe torque off.
            Command::Effort(if f.all_finite() { f } else { I::Effort::zero() })
        });
        self.limit(cmd)
    }

    /// Saturates efforts and rate-limits set-points.
    #[inline]
    fn limit(&mut self, cmd: IoCommand<I>) -> IoCommand<I> {
        let mut saturated = false;
        let mut limited = false;
        let cmd = match cmd {
            Command::Effort(mut e) => {
                if let Some(l) = self.params.effort_limit {
                    saturated = saturate(&mut e, l);
                }
                if let Some(l) = &mut self.limiter {
                    l.release();
                }
                Command::Effort(e)
            }
            Command::Setpoint(sp) => Command::Setpoint(self.limit_setpoint(sp, &mut limited)),
            Command::Blend {
                mut effort,
                setpoint,
                weight,
            } => {
                if let Some(l) = self.params.effort_limit {
                    saturated = saturate(&mut effort, l);
                }
                Command::Blend {
                    effort,
                    setpoint: self.limit_setpoint(setpoint, &mut limited),
                    weight,
                }
            }
        };
        self.activity.saturated += u64::from(saturated);
        self.activity.rate_limited += u64::from(limited);
        cmd
    }

    #[inline]
    fn limit_setpoint(&mut self, sp: I::Setpoint, limited: &mut bool) -> I::Setpoint {
        let Some(l) = &mut self.limiter else {
            return sp;
        };
        let (p, v) = I::split(&sp);
        let (p, v, hit) = l.limit(p, v);
        *limited = hit;
        I::join(p, v)
    }
}

/// Whether every number in a command is finite.
#[inline]
fn finite<I: GuardSignals>(c: &IoCommand<I>) -> bool {
    let sp = |s: &I::Setpoint| {
        let (p, v) = I::split(s);
        p.all_finite() && v.all_finite()
    };
    match c {
        Command::Effort(e) => e.all_finite(),
        Command::Setpoint(s) => sp(s),
        Command::Blend {
            effort, setpoint, ..
        } => effort.all_finite() && sp(setpoint),
    }
}

impl<L, I, C> Controller<I> for Guarded<L, I, C>
where
    I: GuardSignals,
    L: SwitchedLaws<I> + Retarget,
    C: Controller<I> + LawsMut<L>,
{
    /// [`Controller::update_stamped`] with the force measured at `input.t`.
    #[inline]
    fn update(&mut self, input: &IoInput<I>) -> Result<IoCommand<I>, ControlError> {
        self.update_stamped(input, input.t)
    }

    /// One guarded sample whose force was measured at `force_time` (a force older than
    /// `stale_after` is a fault). With a guard on never an error: a controller error becomes a
    /// fault and the fallback's command. With every guard off the wrapper is transparent: the
    /// wrapped controller's command or error, as it is (a retarget still ramps).
    #[inline]
    fn update_stamped(
        &mut self,
        input: &IoInput<I>,
        force_time: f64,
    ) -> Result<IoCommand<I>, ControlError> {
        if self.off {
            self.advance_retarget(input.t);
            return self.inner.update(input);
        }
        Ok(self.guard(input, force_time))
    }

    fn phase(&self) -> Phase {
        if self.in_fallback {
            Phase::Impedance
        } else {
            self.inner.phase()
        }
    }

    fn duty(&self) -> f64 {
        if self.in_fallback {
            0.0
        } else {
            self.inner.duty()
        }
    }

    /// Resets the wrapped controller, the filter, the limiter, the fault and the counters; a
    /// desired impedance already reached stays, a change in progress completes at once.
    fn reset(&mut self) {
        if let Some(r) = self.ramp.take() {
            self.set_target(r.to);
        }
        self.inner.reset();
        if let Some(f) = &mut self.filter {
            f.reset();
        }
        if let Some(l) = &mut self.limiter {
            l.release();
        }
        self.good_kinematics = None;
        self.good_force = None;
        self.good_reference = None;
        self.fault = None;
        self.good_since = None;
        self.activity = GuardActivity::default();
        self.last_fault = None;
        self.in_fallback = false;
    }
}
