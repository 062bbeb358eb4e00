//! The simulator: the one loop that owns time (MODEL §2–§3, §10–§11).
//!
//! At each outer sample `t_k = kT` the loop reads the exact kinematics and the delayed, noisy
//! force, asks the controller for its command, and holds that command while it integrates the
//! plant (and the drive's inner servo) with `substeps` RK4 steps of `h = T/substeps`, recording
//! the true contact force for the sensor after every plant step. The reference trajectory is
//! integrated alongside at the same step; the cost accumulates `½ (x − x_r)²` over the samples
//! `t_0 … t_N` by the trapezoid rule. A plant state or a reference that turns non-finite or
//! leaves the divergence bound ends the run as unstable (so does a non-finite cost); a controller
//! error ends it as failed. None of them produces a NaN cost. A run that finishes is labelled from
//! its error envelope over its second half ([`crate::label`]): converged, oscillating or
//! diverging.

use crate::control::{Controller, Phase};
use crate::cost::Cost;
use crate::error::{Fault, ParamError, positive};
use crate::integrate::rk4;
use crate::label::{Envelope, EnvelopeTracker, RunLabel};
use crate::lin::Lin;
use crate::plant::{Input, Interface, IoCommand, Plant};
use crate::profile::CommandProfile;
use crate::reference::Reference;
use crate::sensor::{ForceSensor, MAX_DELAY_STEPS, SensorParams, delay_line_len};
use crate::target::TargetImpedance;
use crate::timing::Timing;

/// How a run is simulated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConfig {
    /// The clocks.
    pub timing: Timing,
    /// Number of outer samples `N` (the run covers `[0, N T]`).
    pub samples: usize,
    /// The force sensor.
    pub sensor: SensorParams,
    /// Seed of the noise generator.
    pub seed: u64,
    /// Stream of the noise generator (one per run, so runs are independent of thread order).
    pub stream: u64,
    /// A run whose normal displacement, or whose reference, exceeds this bound (m) is unstable.
    pub divergence_bound: f64,
    /// A sensor fault injected into the measured force (for testing the safety layer).
    pub glitch: Option<SensorGlitch>,
}

/// What an injected sensor fault does to the measured force.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GlitchKind {
    /// Every component reads NaN.
    Nan,
    /// The reading freezes at its value at the fault's start, stamped with that time (a stale
    /// measurement).
    Freeze,
}

/// A sensor fault over `[start, start + duration)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorGlitch {
    /// What the fault does.
    pub kind: GlitchKind,
    /// When it starts (s).
    pub start: f64,
    /// How long it lasts (s).
    pub duration: f64,
}

impl SensorGlitch {
    /// Whether sample time `t` lies within the fault.
    #[inline]
    pub fn active(&self, t: f64) -> bool {
        t >= self.start && t < self.start + self.duration
    }

    /// Checks start and duration (finite, non-negative; positive duration).
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::error::non_negative("glitch.start", self.start)?;
        positive("glitch.duration", self.duration)?;
        Ok(())
    }
}

impl SimConfig {
    /// The thesis's 1 s run with nominal clocks and sensor.
    pub fn nominal() -> Self {
        Self {
            timing: Timing::NOMINAL,
            samples: 1000,
            sensor: SensorParams::NOMINAL,
            seed: 0,
            stream: 0,
            divergence_bound: 10.0,
            glitch: None,
        }
    }

    /// Checks the sensor and the bound, that the delay does not exceed the run, and that the
    /// sensor's delay line stays within [`MAX_DELAY_STEPS`] plant steps (checked before the
    /// line is allocated, so a huge delay is an error, not a failed allocation).
    pub fn validate(&self) -> Result<(), ParamError> {
        self.sensor.validate()?;
        if let Some(g) = &self.glitch {
            g.validate()?;
        }
        positive("divergence_bound", self.divergence_bound)?;
        let duration = self.samples as f64 * self.timing.sample_period;
        if self.sensor.delay > duration {
            return Err(ParamError::new(
                "delay",
                self.sensor.delay,
                format!("must not exceed the run's duration {duration} s"),
            ));
        }
        let h = self.timing.plant_step();
        let line = delay_line_len(self.sensor.delay, h);
        if line > MAX_DELAY_STEPS as f64 {
            return Err(ParamError::new(
                "delay",
                self.sensor.delay,
                format!(
                    "needs a delay line of {line:.0} plant steps (T_d/h + 2, h = {h} s); at most \
                     {MAX_DELAY_STEPS} are allowed, a delay of at most {:.6} s at this step",
                    (MAX_DELAY_STEPS - 2) as f64 * h
                ),
            ));
        }
        Ok(())
    }
}

/// What a run is asked to do: follow `command` with the desired impedance `target` (whose normal
/// components define the reference).
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// The commanded virtual position along the controlled direction.
    pub command: CommandProfile,
    /// The desired impedance along the controlled direction.
    pub target: TargetImpedance,
}

/// The result of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// `J` (m² s), or `None` if the run did not finish.
    pub cost: Option<f64>,
    /// Why the run stopped early, if it did.
    pub fault: Option<Fault>,
    /// Outer samples simulated (including `t_0`).
    pub samples: usize,
    /// Largest `|x − x_r|` over the samples simulated (m).
    pub max_abs_error: f64,
    /// `x − x_r` at the last sample simulated (m).
    pub final_error: f64,
    /// The error envelope over the second half of the samples simulated.
    pub envelope: Envelope,
    /// How the run behaved: from the fault if there was one, else from the envelope.
    pub label: RunLabel,
}

impl Outcome {
    /// Whether the run finished without diverging or failing (it may still have been growing
    /// or oscillating inside the divergence bound: see [`settled`](Self::settled)).
    pub fn stable(&self) -> bool {
        self.fault.is_none()
    }

    /// Whether the run finished and its error envelope converged ([`RunLabel::Converged`]).
    pub fn settled(&self) -> bool {
        self.label == RunLabel::Converged
    }

    /// The cost, or `penalty` if the run did not finish (for optimisers: finite, never NaN).
    pub fn cost_or(&self, penalty: f64) -> f64 {
        self.cost.unwrap_or(penalty)
    }
}

/// Everything known at one outer sample, as an observer sees it.
pub struct Sample<'a, P: Plant> {
    /// Sample index `k`.
    pub k: usize,
    /// `t_k` (s).
    pub t: f64,
    /// The true plant state.
    pub state: &'a P::State,
    /// The command issued at this sample (`None` at the final sample).
    pub command: Option<&'a IoCommand<P::Io>>,
    /// The drive's effort at `t_k` under that command (zero at the final sample).
    pub effort: <P::Io as Interface>::Effort,
    /// The true contact force at `t_k`.
    pub force: <P::Io as Interface>::Force,
    /// The measured force at `t_k`.
    pub measured: <P::Io as Interface>::Force,
    /// The commanded normal position `x_0(t_k)`.
    pub command_position: f64,
    /// The normal displacement `x(t_k)`.
    pub position: f64,
    /// The reference `x_r(t_k)`.
    pub reference: f64,
    /// The controller's phase at this sample.
    pub phase: Phase,
    /// The controller's (quantised) duty cycle at this sample.
    pub duty: f64,
}

/// Receives every outer sample of a run (traces, plots, checks).
pub trait Observer<P: Plant> {
    /// `false` lets the loop skip building samples (the no-op observer `()`).
    const ENABLED: bool = true;
    /// Called once per outer sample, after the controller's update.
    fn sample(&mut self, s: &Sample<'_, P>);
}

impl<P: Plant> Observer<P> for () {
    const ENABLED: bool = false;
    #[inline(always)]
    fn sample(&mut self, _s: &Sample<'_, P>) {}
}

/// An observer from a closure.
pub struct FnObserver<F>(pub F);

impl<P: Plant, F: FnMut(&Sample<'_, P>)> Observer<P> for FnObserver<F> {
    fn sample(&mut self, s: &Sample<'_, P>) {
        (self.0)(s);
    }
}

/// A run in progress: the loop's state between outer samples, stepped one sample at a time.
///
/// [`simulate`] is a loop over [`Simulation::step`]; analyses that need the simulator's exact
/// sample map (the stability module) drive the same `step`.
pub struct Simulation<'a, P: Plant, C> {
    plant: &'a P,
    task: &'a Task,
    cfg: SimConfig,
    controller: &'a mut C,
    x: P::State,
    sensor: ForceSensor<<P::Io as Interface>::Force>,
    reference: Reference,
    cost: Cost,
    k: usize,
    samples: usize,
    max_abs_error: f64,
    final_error: f64,
    envelope: EnvelopeTracker,
    fault: Option<Fault>,
    done: bool,
    /// An injected freeze's reading and its time.
    frozen: Option<(<P::Io as Interface>::Force, f64)>,
}

impl<'a, P, C> Simulation<'a, P, C>
where
    P: Plant,
    C: Controller<P::Io>,
{
    /// A run at `t = 0` with the plant at its initial state; resets the controller.
    pub fn new(plant: &'a P, controller: &'a mut C, task: &'a Task, cfg: &SimConfig) -> Self {
        let x = plant.initial_state();
        let h = cfg.timing.plant_step();
        let sensor = ForceSensor::new(
            cfg.sensor,
            h,
            cfg.seed,
            cfg.stream,
            plant.contact_force(0.0, &x),
        );
        controller.reset();
        Self {
            plant,
            task,
            cfg: *cfg,
            controller,
            x,
            sensor,
            reference: Reference::new(task.target),
            cost: Cost::new(),
            k: 0,
            samples: 0,
            max_abs_error: 0.0,
            final_error: 0.0,
            envelope: EnvelopeTracker::new(cfg.samples + 1),
            fault: None,
            done: false,
            frozen: None,
        }
    }

    /// Whether the run has ended (all samples done, or a fault).
    #[inline]
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The index of the next sample.
    #[inline]
    pub fn sample_index(&self) -> usize {
        self.k
    }

    /// The true plant state.
    pub fn plant_state(&self) -> &P::State {
        &self.x
    }

    /// Replaces the plant state (for analyses that probe the sample map).
    pub fn set_plant_state(&mut self, x: P::State) {
        self.x = x;
    }

    /// The force sensor.
    pub fn sensor(&self) -> &ForceSensor<<P::Io as Interface>::Force> {
        &self.sensor
    }

    /// The force sensor, mutably (for analyses that probe its delay line).
    pub fn sensor_mut(&mut self) -> &mut ForceSensor<<P::Io as Interface>::Force> {
        &mut self.sensor
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        self.controller
    }

    /// The controller, mutably.
    pub fn controller_mut(&mut self) -> &mut C {
        self.controller
    }

    /// Runs one outer sample: check, measure, control, then integrate to the next sample. At the
    /// last sample it only measures and ends the run.
    #[inline]
    pub fn step<O: Observer<P>>(&mut self, observer: &mut O) {
        if self.done {
            return;
        }
        let plant = self.plant;
        let timing = self.cfg.timing;
        let dt = timing.sample_period;
        let h = timing.plant_step();
        let k = self.k;
        let t = k as f64 * dt;
        let x = self.x;
        let pos = plant.normal_position(&x);
        if !x.all_finite() || !pos.is_finite() || pos.abs() > self.cfg.divergence_bound {
            self.fault = Some(Fault::Diverged {
                time: t,
                position: pos,
            });
            self.done = true;
            return;
        }
        let xr = self.reference.position();
        if !xr.is_finite()
            || !self.reference.velocity().is_finite()
            || xr.abs() > self.cfg.divergence_bound
        {
            self.fault = Some(Fault::Reference {
                time: t,
                position: xr,
            });
            self.done = true;
            return;
        }
        let err = pos - xr;
        self.cost.add(err);
        if !self.cost.sum_of_squares().is_finite() {
            self.fault = Some(Fault::Cost {
                time: t,
                value: self.cost.sum_of_squares(),
            });
            self.done = true;
            return;
        }
        self.samples += 1;
        self.max_abs_error = self.max_abs_error.max(err.abs());
        self.final_error = err;
        self.envelope.push(k, err);
        let mut measured = self.sensor.read();
        let mut stamp = t;
        if let Some(g) = self.cfg.glitch
            && g.active(t)
        {
            match g.kind {
                GlitchKind::Nan => {
                    for i in 0..<<P::Io as Interface>::Force as Lin>::DIM {
                        measured.set_component(i, f64::NAN);
                    }
                }
                GlitchKind::Freeze => {
                    let (f, at) = *self.frozen.get_or_insert((measured, t));
                    measured = f;
                    stamp = at;
                }
            }
        }
        let r = self.task.command.eval(t);
        let last = k == self.cfg.samples;
        let u = if last {
            None
        } else {
            let input = Input {
                t,
                kin: plant.kinematics(&x),
                force: measured,
                reference: plant.reference(r),
            };
            match self.controller.update_stamped(&input, stamp) {
                Ok(u) => Some(u),
                Err(e) => {
                    self.fault = Some(Fault::Control {
                        time: t,
                        reason: e.reason,
                        position: e.position,
                    });
                    self.done = true;
                    return;
                }
            }
        };
        if O::ENABLED {
            observer.sample(&Sample {
                k,
                t,
                state: &x,
                command: u.as_ref(),
                effort: u
                    .as_ref()
                    .map_or(Lin::zero(), |u| plant.effort(t, &x, u, t)),
                force: plant.contact_force(t, &x),
                measured,
                command_position: r.pos,
                position: pos,
                reference: self.reference.position(),
                phase: self.controller.phase(),
                duty: self.controller.duty(),
            });
        }
        let Some(u) = u else {
            self.done = true;
            return;
        };
        let stiffness = plant.stiffness();
        let contact = plant.contact();
        let mut x = x;
        for s in 0..timing.substeps {
            let ts = t + f64::from(s) * h;
            x = rk4(|tt, xx| plant.deriv(tt, xx, &u, t), ts, &x, h);
            self.sensor.push(plant.contact_force(ts + h, &x));
            self.reference
                .step(ts, h, stiffness, contact, &self.task.command);
        }
        self.x = x;
        self.k += 1;
    }

    /// The outcome so far (final once [`is_done`](Self::is_done)).
    pub fn outcome(&self) -> Outcome {
        let finished = self.fault.is_none() && self.done;
        let envelope = self.envelope.envelope(self.cfg.timing.sample_period);
        let label = match self.fault {
            None => envelope.label(),
            Some(Fault::Control { .. }) => RunLabel::Failed,
            Some(Fault::Diverged { .. } | Fault::Reference { .. } | Fault::Cost { .. }) => {
                RunLabel::Diverged
            }
        };
        Outcome {
            cost: finished.then(|| self.cost.value(self.cfg.timing.sample_period)),
            fault: self.fault,
            samples: self.samples,
            max_abs_error: self.max_abs_error,
            final_error: self.final_error,
            envelope,
            label,
        }
    }
}

/// Simulates `controller` on `plant` for `task` (see the module docs). The controller is reset
/// first. Allocates only the sensor's delay line.
pub fn simulate<P, C, O>(
    plant: &P,
    controller: &mut C,
    task: &Task,
    cfg: &SimConfig,
    observer: &mut O,
) -> Outcome
where
    P: Plant,
    C: Controller<P::Io>,
    O: Observer<P>,
{
    let mut sim = Simulation::new(plant, controller, task, cfg);
    while !sim.is_done() {
        sim.step(observer);
    }
    sim.outcome()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_delay_line_past_the_limit_is_refused_before_it_is_allocated() {
        // 1e5 s of delay in a 1e5 s run: within the run, but 1e9 plant steps (8 GB) of line.
        let mut cfg = SimConfig::nominal();
        cfg.samples = 100_000_000;
        cfg.sensor.delay = 1e5;
        let e = cfg.validate().unwrap_err();
        assert_eq!(e.field, "delay");
        assert!(e.to_string().contains("67108864"), "{e}");
        // 6 000 s is 6e7 plant steps: within the limit (and not allocated here).
        cfg.sensor.delay = 6000.0;
        cfg.validate().unwrap();
        assert!(delay_line_len(6000.0, cfg.timing.plant_step()) <= MAX_DELAY_STEPS as f64);
    }
}
