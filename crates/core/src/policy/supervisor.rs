//! The oscillation supervisor (MODEL §12a): watches the measured force along the controlled
//! direction for sustained ringing and caps the duty of the policy under it until the ringing
//! stops.
//!
//! Per switching period it forms the mean square of the force's first difference,
//! `E = mean (F̃_k − F̃_{k−1})²`. Sensor noise alone gives `2σ²`; a smooth motion adds little (a
//! 10 Hz swing of 50 N adds about 10 N² at `T = 1 ms`); the ringing of admittance control in
//! stiff contact, tens of hertz and growing, adds much more. A period is *ringing* when
//! `E > E_r = threshold · 2σ² + floor`. After `trip_periods` ringing periods in a row the cap
//! drops by `step_down` (and again after each further `trip_periods`); a period with
//! `E > severe · E_r` drops it to 0 at once (a diverging loop grows by orders of magnitude in a
//! few periods). Slow ringing near a stability limit may stay below `E_r`: `sustain_periods`
//! periods in a row above the lower level `E_s = sustain · 2σ² + floor` lower the cap too, and
//! no release happens while the energy stays above `E_s`. After `release_periods` quiet periods
//! (below `E_s`) in a row it rises by `step_up`, up to 1. The duty used is `min(inner n, cap)`: the
//! supervisor only ever moves towards impedance, the controller that stays stable in stiff
//! contact.

use super::{DutyPolicy, Policy};
use crate::error::{ParamError, non_negative, positive};
use crate::estimate::Axis;

/// The supervisor's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorParams {
    /// The force noise's standard deviation `σ` (N).
    pub noise: f64,
    /// A period rings when its difference energy exceeds this many times the noise's `2σ²`.
    pub threshold: f64,
    /// An absolute allowance added to the threshold (N²), so a noiseless sensor is not tripped
    /// by round-off or slow motion.
    pub floor: f64,
    /// Ringing periods in a row before the cap drops.
    pub trip_periods: u32,
    /// A period whose energy exceeds this many times the ringing threshold drops the cap to 0.
    pub severe: f64,
    /// A lower level, this many times the noise's `2σ²` (plus `floor`): energy above it for
    /// `sustain_periods` periods in a row is a slow, sustained ringing and lowers the cap too
    /// (and holds off the release).
    pub sustain: f64,
    /// Periods in a row above the sustained level before the cap drops.
    pub sustain_periods: u32,
    /// How far the cap drops at a trip.
    pub step_down: f64,
    /// Quiet periods in a row before the cap rises.
    pub release_periods: u32,
    /// How far the cap rises at a release.
    pub step_up: f64,
}

impl SupervisorParams {
    /// The defaults for the thesis's sensor (`σ = 1 N`): `E_r = 10 N²`, five times the noise's
    /// (a stiff step transient under impedance reaches about 11 N² for one period; sustained
    /// ringing of admittance at 3400 N/m 8–18 N², growing at 5000 N/m past 20 N² within 0.1 s).
    pub const DEFAULT: SupervisorParams = SupervisorParams {
        noise: 1.0,
        threshold: 4.0,
        floor: 2.0,
        trip_periods: 2,
        severe: 8.0,
        sustain: 2.0,
        sustain_periods: 5,
        step_down: 0.25,
        release_periods: 5,
        step_up: 0.1,
    };

    /// Checks every field; names the one at fault.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("noise", self.noise)?;
        positive("threshold", self.threshold)?;
        non_negative("floor", self.floor)?;
        if !(self.severe >= 1.0 && self.severe.is_finite()) {
            return Err(ParamError::new(
                "severe",
                self.severe,
                "must be a finite number >= 1",
            ));
        }
        positive("sustain", self.sustain)?;
        if self.sustain_periods == 0 {
            return Err(ParamError::new(
                "sustain_periods",
                0.0,
                "must be at least 1",
            ));
        }
        if self.trip_periods == 0 {
            return Err(ParamError::new("trip_periods", 0.0, "must be at least 1"));
        }
        if self.release_periods == 0 {
            return Err(ParamError::new(
                "release_periods",
                0.0,
                "must be at least 1",
            ));
        }
        for (name, v) in [("step_down", self.step_down), ("step_up", self.step_up)] {
            if !(v > 0.0 && v <= 1.0) {
                return Err(ParamError::new(name, v, "must lie in (0, 1]"));
            }
        }
        Ok(())
    }
}

/// The supervisor's state: the cap and the ringing detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    params: SupervisorParams,
    axis: Axis,
    cap: f64,
    last_force: Option<f64>,
    energy: f64,
    count: u32,
    ringing: u32,
    /// Periods in a row above the sustained level.
    elevated: u32,
    quiet: u32,
    trips: u32,
}

impl Supervisor {
    /// A supervisor reading the force along `axis`.
    pub fn new(params: SupervisorParams, axis: Axis) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self::fresh(params, axis))
    }

    /// The state before the first sample.
    fn fresh(params: SupervisorParams, axis: Axis) -> Self {
        Self {
            params,
            axis,
            cap: 1.0,
            last_force: None,
            energy: 0.0,
            count: 0,
            ringing: 0,
            elevated: 0,
            quiet: 0,
            trips: 0,
        }
    }

    /// The settings.
    pub fn params(&self) -> &SupervisorParams {
        &self.params
    }

    /// The current cap on `n`.
    pub fn cap(&self) -> f64 {
        self.cap
    }

    /// How many times the cap was lowered since the start.
    pub fn trips(&self) -> u32 {
        self.trips
    }

    /// The ringing threshold on the difference energy (N²).
    pub fn threshold(&self) -> f64 {
        self.params.threshold * 2.0 * self.params.noise * self.params.noise + self.params.floor
    }

    /// One sample's force.
    #[inline]
    pub fn observe(&mut self, features: &[f64]) {
        let f = self.axis.force(features);
        if !f.is_finite() {
            return;
        }
        if let Some(prev) = self.last_force {
            let d = f - prev;
            self.energy += d * d;
            self.count += 1;
        }
        self.last_force = Some(f);
    }

    /// At a period boundary: judges the period just ended and returns the cap for the next.
    pub fn close_period(&mut self) -> f64 {
        if self.count > 0 {
            let e = self.energy / f64::from(self.count);
            if e > self.params.severe * self.threshold() {
                self.ringing = 0;
                self.quiet = 0;
                if self.cap > 0.0 {
                    self.cap = 0.0;
                    self.trips += 1;
                }
            } else if e > self.threshold() {
                self.ringing += 1;
                self.elevated += 1;
                self.quiet = 0;
                if self.ringing >= self.params.trip_periods {
                    self.lower();
                }
            } else if e > self.sustained_level() {
                self.ringing = 0;
                self.elevated += 1;
                self.quiet = 0;
                if self.elevated >= self.params.sustain_periods {
                    self.lower();
                }
            } else {
                self.elevated = 0;
                self.quiet += 1;
                self.ringing = 0;
                if self.quiet >= self.params.release_periods {
                    self.cap = (self.cap + self.params.step_up).min(1.0);
                    self.quiet = 0;
                }
            }
        }
        self.energy = 0.0;
        self.count = 0;
        self.cap
    }

    /// Lowers the cap by one step and restarts the counts.
    fn lower(&mut self) {
        self.cap = (self.cap - self.params.step_down).max(0.0);
        self.ringing = 0;
        self.elevated = 0;
        self.trips += 1;
    }

    /// The sustained-ringing level on the difference energy (N²).
    pub fn sustained_level(&self) -> f64 {
        self.params.sustain * 2.0 * self.params.noise * self.params.noise + self.params.floor
    }

    /// Back to the start: no cap.
    pub fn reset(&mut self) {
        *self = Self::fresh(self.params, self.axis);
    }
}

/// A policy under the supervisor: `n = min(inner, cap)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Supervised {
    /// The policy supervised.
    pub inner: Policy,
    /// The supervisor.
    pub supervisor: Supervisor,
}

impl DutyPolicy for Supervised {
    fn observes(&self) -> bool {
        true
    }

    #[inline]
    fn observe(&mut self, t: f64, features: &[f64]) {
        self.supervisor.observe(features);
        if self.inner.observes() {
            self.inner.observe(t, features);
        }
    }

    fn duty(&mut self, t: f64, features: &[f64]) -> f64 {
        let cap = self.supervisor.close_period();
        self.inner.duty(t, features).min(cap)
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.supervisor.reset();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy::FixedDuty;

    fn supervised() -> Supervised {
        Supervised {
            inner: Policy::Fixed(FixedDuty(1.0)),
            supervisor: Supervisor::new(
                SupervisorParams {
                    noise: 0.0,
                    floor: 1.0,
                    ..SupervisorParams::DEFAULT
                },
                Axis::MASS,
            )
            .unwrap(),
        }
    }

    fn period(s: &mut Supervised, k0: usize, amp: f64) -> f64 {
        let n = s.duty(0.0, &[0.0; 3]);
        for k in k0..k0 + 20 {
            // 50 Hz at T = 1 ms.
            let f = amp * (k as f64 * 2.0 * std::f64::consts::PI * 0.05).sin();
            s.observe(0.0, &[0.0, 0.0, f]);
        }
        n
    }

    #[test]
    fn ringing_lowers_the_cap_and_quiet_raises_it_again() {
        let mut s = supervised();
        // Quiet: n stays 1.
        for p in 0..5 {
            assert_eq!(period(&mut s, 20 * p, 0.1), 1.0);
        }
        // 50 Hz ringing of 10 N: difference energy ≈ 0.5 (10 · 2π · 0.05)² ≈ 4.9 N² > 1.
        let mut ns = vec![];
        for p in 5..15 {
            ns.push(period(&mut s, 20 * p, 10.0));
        }
        // The first ringing period is judged at the boundary after it; two in a row trip.
        assert_eq!(&ns[..3], &[1.0, 1.0, 0.75]);
        assert_eq!(*ns.last().unwrap(), 0.0);
        assert!(s.supervisor.trips() >= 4);
        // Quiet again: +0.1 per 5 quiet periods (the first boundary still judges a ringing
        // period): 10 quiet periods give 0.2.
        let mut last = 0.0;
        for p in 15..15 + 11 {
            last = period(&mut s, 20 * p, 0.0);
        }
        assert!((last - 0.2).abs() < 1e-12, "{last}");
        s.reset();
        assert_eq!(s.duty(0.0, &[0.0; 3]), 1.0);
    }

    #[test]
    fn slow_sustained_ringing_below_the_threshold_lowers_the_cap_too() {
        let mut s = supervised();
        // With σ = 0 and floor 1: E_r = 1, E_s = 1. Use a supervisor with noise 1 N instead:
        // E_r = 4·2 + 1 = 9, E_s = 2·2 + 1 = 5.
        s.supervisor = Supervisor::new(
            SupervisorParams {
                noise: 1.0,
                floor: 1.0,
                ..SupervisorParams::DEFAULT
            },
            Axis::MASS,
        )
        .unwrap();
        // 50 Hz of 11 N: E ≈ 0.5 (11 · 2π · 0.05)² ≈ 6 N², between E_s and E_r.
        let mut ns = vec![];
        for p in 0..8 {
            ns.push(period(&mut s, 20 * p, 11.0));
        }
        // Each boundary judges the period before; the fifth elevated period in a row trips
        // (the ringing rule, two periods above E_r, never fires).
        assert_eq!(&ns[..5], &[1.0; 5], "{ns:?}");
        assert_eq!(ns[5], 0.75, "{ns:?}");
        // While elevated, no release.
        for p in 8..30 {
            ns.push(period(&mut s, 20 * p, 11.0));
        }
        assert!(ns.windows(2).all(|w| w[1] <= w[0]), "{ns:?}");
    }

    #[test]
    fn a_severe_period_drops_the_cap_at_once() {
        let mut s = supervised();
        period(&mut s, 0, 0.0);
        // 100 N at 50 Hz: ≈ 490 N² > 8 · 1.
        period(&mut s, 20, 100.0);
        assert_eq!(period(&mut s, 40, 0.0), 0.0);
        assert_eq!(s.supervisor.trips(), 1);
    }

    #[test]
    fn settings_are_checked_by_name() {
        let bad = |p: SupervisorParams| Supervisor::new(p, Axis::MASS).unwrap_err().field;
        let d = SupervisorParams::DEFAULT;
        assert_eq!(
            bad(SupervisorParams {
                trip_periods: 0,
                ..d
            }),
            "trip_periods"
        );
        assert_eq!(
            bad(SupervisorParams {
                step_down: 1.5,
                ..d
            }),
            "step_down"
        );
        assert_eq!(
            bad(SupervisorParams {
                threshold: -1.0,
                ..d
            }),
            "threshold"
        );
        assert_eq!(bad(SupervisorParams { severe: 0.5, ..d }), "severe");
        assert_eq!(
            bad(SupervisorParams {
                sustain_periods: 0,
                ..d
            }),
            "sustain_periods"
        );
    }
}
