//! The estimated-map policy (MODEL §12a): the optimal-n map read at an online estimate of the
//! stiffness instead of the true one. The policy sees every sample (the estimator updates once
//! per sample) and chooses `n` once per period:
//!
//! * while the estimate is not confident (the map's answer over `k̂ ± 2σ` spans more than
//!   `confidence` either way of `map(k̂)`), the default `default_duty`;
//! * then `n* = map(k̂_e)`, followed with a dead band (`hysteresis`: `n` changes only when `n*`
//!   differs from it by more) and a rate limit on rises (`max_change` per period; a fall towards
//!   impedance, the side that stays stable in stiff contact, is immediate), so that a noisy
//!   estimate does not make `n` chatter. Once `n*` has left the band, `n` walks all the way to
//!   it.

use super::{DutyMap, DutyPolicy};
use crate::error::ParamError;
use crate::estimate::{Axis, Estimate, StiffnessEstimator};

/// How the estimated-map policy turns an estimate into a duty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatedMapParams {
    /// `n` while the estimate is not yet confident.
    pub default_duty: f64,
    /// The estimate is used once the map's answer over `k̂ ± 2σ` moves by at most this much.
    pub confidence: f64,
    /// `n` follows `map(k̂)` only when it moves by more than this.
    pub hysteresis: f64,
    /// The largest rise of `n` from one period to the next (a fall is not limited).
    pub max_change: f64,
}

impl EstimatedMapParams {
    /// The defaults: start at `n = 0.95`, trust the estimate once it fixes `n` to ±0.1, a dead
    /// band of one and a half quanta at `δ/T = 20` and at most 0.25 per period.
    pub const DEFAULT: EstimatedMapParams = EstimatedMapParams {
        default_duty: 0.95,
        confidence: 0.1,
        hysteresis: 0.075,
        max_change: 0.25,
    };

    /// Checks every field; names the one at fault.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(0.0..=1.0).contains(&self.default_duty) {
            return Err(ParamError::new(
                "default_duty",
                self.default_duty,
                "must lie in [0, 1]",
            ));
        }
        crate::error::positive("confidence", self.confidence)?;
        if !(0.0..1.0).contains(&self.hysteresis) {
            return Err(ParamError::new(
                "hysteresis",
                self.hysteresis,
                "must lie in [0, 1)",
            ));
        }
        if !(self.max_change > 0.0 && self.max_change <= 1.0) {
            return Err(ParamError::new(
                "max_change",
                self.max_change,
                "must lie in (0, 1]",
            ));
        }
        Ok(())
    }
}

/// `n = map(k̂_e)` with a stiffness estimator, a confidence gate, a dead band and a rate limit.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatedMapPolicy {
    map: DutyMap,
    estimator: StiffnessEstimator,
    axis: Axis,
    params: EstimatedMapParams,
    /// The duty of the current period (`None` before the first).
    current: Option<f64>,
    /// Whether `n` is walking towards the target (it left the dead band).
    moving: bool,
    /// Whether the map has been read at a confident estimate yet.
    from_map: bool,
}

impl EstimatedMapPolicy {
    /// The policy reading `map` at the estimate of `estimator`, from features along `axis`.
    pub fn new(
        map: DutyMap,
        estimator: StiffnessEstimator,
        axis: Axis,
        params: EstimatedMapParams,
    ) -> Result<Self, ParamError> {
        params.validate()?;
        Ok(Self {
            map,
            estimator,
            axis,
            params,
            current: None,
            moving: false,
            from_map: false,
        })
    }

    /// The current estimate.
    pub fn estimate(&self) -> Estimate {
        self.estimator.estimate()
    }

    /// The map.
    pub fn map(&self) -> &DutyMap {
        &self.map
    }

    /// The settings.
    pub fn params(&self) -> &EstimatedMapParams {
        &self.params
    }

    /// The estimator.
    pub fn estimator(&self) -> &StiffnessEstimator {
        &self.estimator
    }

    /// How far the map's answer may be off for the estimate's uncertainty: the largest
    /// `|map(k̂ ± 2σ) − map(k̂)|`. Where the map is flat a loose estimate is enough.
    pub fn duty_uncertainty(&self) -> f64 {
        let e = self.estimator.estimate();
        let at = self.map.at(e.stiffness);
        let lo = self.map.at((e.stiffness - 2.0 * e.stiffness_std).max(0.0));
        let hi = self.map.at(e.stiffness + 2.0 * e.stiffness_std);
        (lo - at).abs().max((hi - at).abs())
    }

    /// The duty the map asks for now: `map(k̂)` once the estimate is confident (its
    /// [duty uncertainty](Self::duty_uncertainty) at most `confidence`), else the default.
    pub fn target(&self) -> f64 {
        if self.duty_uncertainty() <= self.params.confidence {
            self.map.at(self.estimator.estimate().stiffness)
        } else {
            self.params.default_duty
        }
    }
}

impl DutyPolicy for EstimatedMapPolicy {
    fn observes(&self) -> bool {
        true
    }

    #[inline]
    fn observe(&mut self, _t: f64, features: &[f64]) {
        self.estimator
            .update(self.axis.position(features), self.axis.force(features));
    }

    fn duty(&mut self, _t: f64, _features: &[f64]) -> f64 {
        let target = self.target();
        let prev = self.current.unwrap_or(self.params.default_duty);
        let step = target - prev;
        // Hysteresis: a walk starts only when the target leaves the dead band around n, and
        // then goes all the way to the target at the rate limit.
        // The first confident answer is taken whatever its distance from the default.
        let confident = self.duty_uncertainty() <= self.params.confidence;
        if step.abs() > self.params.hysteresis || (confident && !self.from_map) {
            self.moving = true;
        }
        self.from_map |= confident;
        let n = if self.moving {
            // Towards impedance at once (the side that stays stable in stiff contact); towards
            // admittance at most `max_change` per period.
            let n = prev + step.min(self.params.max_change);
            if (target - n).abs() < 1e-12 {
                self.moving = false;
            }
            n
        } else {
            prev
        };
        let n = n.clamp(0.0, 1.0);
        self.current = Some(n);
        n
    }

    fn reset(&mut self) {
        self.estimator.reset();
        self.current = None;
        self.moving = false;
        self.from_map = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::EstimatorParams;

    fn policy() -> EstimatedMapPolicy {
        let map = DutyMap::new(vec![10.0, 1000.0, 3000.0], vec![1.0, 0.6, 0.2]).unwrap();
        let est = StiffnessEstimator::new(EstimatorParams {
            noise: 0.0,
            delay_samples: 0.0,
            ..EstimatorParams::NOMINAL
        })
        .unwrap();
        EstimatedMapPolicy::new(map, est, Axis::MASS, EstimatedMapParams::DEFAULT).unwrap()
    }

    #[test]
    fn starts_at_the_default_then_walks_to_the_map_at_the_rate_limit() {
        let mut p = policy();
        assert_eq!(p.duty(0.0, &[0.0, 0.0, 0.0]), 0.95);
        // Exact data from a 3000 N/m spring: the map asks for 0.2; n falls there at once.
        for i in 0..200 {
            let x = 0.01 * (f64::from(i) * 0.1).sin();
            p.observe(0.0, &[x, 0.0, -3000.0 * x]);
        }
        assert!((p.estimate().stiffness - 3000.0).abs() < 1e-3);
        assert!(p.duty_uncertainty() < 1e-3);
        assert!((p.target() - 0.2).abs() < 1e-6);
        let walk: Vec<f64> = (1..5)
            .map(|k| p.duty(0.02 * f64::from(k), &[0.0; 3]))
            .collect();
        for (got, want) in walk.iter().zip([0.2, 0.2, 0.2, 0.2]) {
            assert!((got - want).abs() < 1e-9, "{walk:?}");
        }
        // Back to soft: n rises by at most 0.25 per period.
        for i in 0..400 {
            let x = 0.01 * (f64::from(i) * 0.1).sin();
            p.observe(0.0, &[x, 0.0, -10.0 * x]);
        }
        let rise: Vec<f64> = (5..9)
            .map(|k| p.duty(0.02 * f64::from(k), &[0.0; 3]))
            .collect();
        for (got, want) in rise.iter().zip([0.45, 0.7, 0.95, 1.0]) {
            assert!((got - want).abs() < 1e-9, "{rise:?}");
        }
        p.reset();
        assert_eq!(p.duty(0.0, &[0.0; 3]), 0.95);
    }

    #[test]
    fn the_first_confident_answer_is_taken_even_inside_the_dead_band() {
        // Soft contact: the map asks for 1.0, 0.05 from the default 0.95, inside the band.
        let mut p = policy();
        assert_eq!(p.duty(0.0, &[0.0; 3]), 0.95);
        for i in 0..400 {
            let x = 0.01 * (f64::from(i) * 0.1).sin();
            p.observe(0.0, &[x, 0.0, -5.0 * x]);
        }
        assert!((p.target() - 1.0).abs() < 1e-12, "{}", p.target());
        assert!((p.duty(0.02, &[0.0; 3]) - 1.0).abs() < 1e-12);
        assert!((p.duty(0.04, &[0.0; 3]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn an_unconfident_estimate_keeps_the_default() {
        let map = DutyMap::new(vec![10.0, 1000.0, 3000.0], vec![1.0, 0.6, 0.2]).unwrap();
        let est = StiffnessEstimator::new(EstimatorParams {
            delay_samples: 0.0,
            ..EstimatorParams::NOMINAL
        })
        .unwrap();
        let mut p =
            EstimatedMapPolicy::new(map, est, Axis::MASS, EstimatedMapParams::DEFAULT).unwrap();
        // Two samples with 1 N of noise cannot pin the stiffness down: the map's answer over
        // ±2σ is wide.
        p.observe(0.0, &[0.001, 0.0, -3.0]);
        p.observe(0.0, &[0.002, 0.0, -6.0]);
        assert!(p.duty_uncertainty() > 0.1, "{}", p.duty_uncertainty());
        assert_eq!(p.duty(0.0, &[0.0; 3]), 0.95);
    }

    #[test]
    fn a_change_inside_the_dead_band_does_not_move_n() {
        let mut p = policy();
        for i in 0..200 {
            let x = 0.01 * (f64::from(i) * 0.1).sin();
            p.observe(0.0, &[x, 0.0, -3000.0 * x]);
        }
        let mut n = 0.0;
        for k in 0..5 {
            n = p.duty(0.02 * f64::from(k), &[0.0; 3]);
        }
        assert!((n - 0.2).abs() < 1e-9);
        // Now a stiffness whose map value differs by 0.04 < 0.075: n stays.
        for i in 0..400 {
            let x = 0.01 * (f64::from(i) * 0.1).sin();
            p.observe(0.0, &[x, 0.0, -2800.0 * x]);
        }
        assert!((p.target() - 0.24).abs() < 1e-3, "{}", p.target());
        assert_eq!(p.duty(0.06, &[0.0; 3]), n);
    }

    #[test]
    fn settings_are_checked_by_name() {
        let bad = |q: EstimatedMapParams| {
            let p = policy();
            EstimatedMapPolicy::new(p.map.clone(), p.estimator, Axis::MASS, q)
                .unwrap_err()
                .field
        };
        let d = EstimatedMapParams::DEFAULT;
        assert_eq!(
            bad(EstimatedMapParams {
                default_duty: 1.2,
                ..d
            }),
            "default_duty"
        );
        assert_eq!(
            bad(EstimatedMapParams {
                max_change: 0.0,
                ..d
            }),
            "max_change"
        );
        assert_eq!(
            bad(EstimatedMapParams {
                confidence: f64::NAN,
                ..d
            }),
            "confidence"
        );
    }
}
