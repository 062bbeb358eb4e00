//! Online estimation of the environment along the controlled direction (MODEL §12a).
//!
//! The contact is a spring at rest at `x_e`: the measured force is `F̃(t_k) = −k_e (x(t_k − T_d)
//! − x_e) + noise`. [`StiffnessEstimator`] fits `θ = (k_e, b)` with `b = k_e x_e` to
//! `F̃ = −k_e x_d + b` by recursive least squares with exponential forgetting, one update per
//! sample, where `x_d` is the measured position delayed by the sensor's `T_d` (so that position
//! and force describe the same instant). Forgetting acts only while the position moves (at rest
//! there is nothing new to learn, and inflating the covariance would let the estimate burst on
//! the next tiny motion). The covariance is kept bounded: whenever forgetting
//! would inflate it past its prior (no excitation, the robot at rest), it is scaled back, so a
//! long rest neither winds it up nor makes the estimate jump at the next motion. Once converged
//! the covariance is small and forgetting alone would take about a second to re-open it, so a
//! change of the environment is detected instead: a few samples in a row whose prediction error
//! is far beyond its predicted spread reset the covariance to the prior (the estimate is kept)
//! and the following samples re-identify the environment. Non-finite inputs are skipped; the
//! estimate never becomes NaN.
//!
//! [`Axis`] reads the position and the force along the controlled direction out of a duty
//! policy's feature vector: the mass's `(x, ẋ, F̃)` directly, the arm's
//! `(x, ẋ, F̃_x, y, ẏ, F̃_y)` projected on the wall normal.

use crate::error::{ParamError, positive};
use crate::policy::MAX_INPUTS;

/// The longest sensor delay the estimator aligns, in samples.
pub const MAX_DELAY_SAMPLES: usize = 63;

/// Position and force along the controlled direction, as linear combinations of a policy's
/// features.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    position: [f64; MAX_INPUTS],
    force: [f64; MAX_INPUTS],
}

impl Axis {
    /// The 1-DOF mass: features `(x, ẋ, F̃)`.
    pub const MASS: Axis = Axis {
        position: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        force: [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],
    };

    /// The arm against a wall with unit normal `normal` (base frame): features
    /// `(x, ẋ, F̃_x, y, ẏ, F̃_y)` relative to the contact point, projected on the normal.
    pub fn arm(normal: [f64; 2]) -> Axis {
        Axis {
            position: [normal[0], 0.0, 0.0, normal[1], 0.0, 0.0],
            force: [0.0, 0.0, normal[0], 0.0, 0.0, normal[1]],
        }
    }

    /// The position along the axis (m).
    #[inline]
    pub fn position(&self, features: &[f64]) -> f64 {
        dot(&self.position, features)
    }

    /// The measured force along the axis (N).
    #[inline]
    pub fn force(&self, features: &[f64]) -> f64 {
        dot(&self.force, features)
    }
}

#[inline]
fn dot(w: &[f64; MAX_INPUTS], f: &[f64]) -> f64 {
    w.iter().zip(f).map(|(a, b)| a * b).sum()
}

/// The estimator's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EstimatorParams {
    /// Forgetting factor `λ ∈ (0, 1]` per sample: the memory is about `1/(1 − λ)` samples.
    pub forgetting: f64,
    /// The stiffness assumed before any data (N/m).
    pub prior_stiffness: f64,
    /// Its standard deviation (N/m): the bound of the stiffness variance.
    pub prior_stiffness_std: f64,
    /// The standard deviation of `b = k_e x_e` before any data (N): the bound of its variance.
    pub prior_offset_std: f64,
    /// The force noise's standard deviation (N); floored at 1 mN so an ideal sensor still
    /// weighs the data finitely.
    pub noise: f64,
    /// The sensor delay `T_d` in samples (`T_d / T`, may be fractional).
    pub delay_samples: f64,
    /// A change of the environment is declared when the squared prediction error exceeds this
    /// many times its predicted variance on `reset_samples` samples in a row; the covariance
    /// then returns to the prior (the estimate is kept), so the next samples re-identify it.
    pub reset_threshold: f64,
    /// Samples in a row beyond `reset_threshold` that declare a change.
    pub reset_samples: u32,
    /// Forgetting acts only while the delayed position moves: while its standard deviation
    /// over about the last 50 samples is below this (m), the covariance is not inflated, so a
    /// robot at rest neither forgets what it learnt nor lets the estimate burst on tiny
    /// motions. 0 forgets always.
    pub excitation: f64,
    /// For a unilateral wall (MODEL §6a): samples whose measured force is below this in
    /// magnitude (N) are not regressed on — in free space or off the wall between bounces there
    /// is no spring to identify, and a line fitted through them and the contact samples is
    /// confidently wrong. 0 (the default) uses every sample.
    pub contact_threshold: f64,
}

impl EstimatorParams {
    /// The defaults for the thesis's sensor (`σ = 1 N`, `T_d = 2 ms` at `T = 1 ms`).
    pub const NOMINAL: EstimatorParams = EstimatorParams {
        forgetting: 0.99,
        prior_stiffness: 1000.0,
        prior_stiffness_std: 1e4,
        prior_offset_std: 5.0,
        noise: 1.0,
        delay_samples: 2.0,
        reset_threshold: 25.0,
        reset_samples: 3,
        excitation: 1e-4,
        contact_threshold: 0.0,
    };

    /// Checks every field; names the one at fault.
    pub fn validate(&self) -> Result<(), ParamError> {
        if !(self.forgetting > 0.0 && self.forgetting <= 1.0) {
            return Err(ParamError::new(
                "forgetting",
                self.forgetting,
                "must lie in (0, 1]",
            ));
        }
        crate::error::finite("prior_stiffness", self.prior_stiffness)?;
        positive("prior_stiffness_std", self.prior_stiffness_std)?;
        positive("prior_offset_std", self.prior_offset_std)?;
        crate::error::non_negative("noise", self.noise)?;
        crate::error::non_negative("delay_samples", self.delay_samples)?;
        positive("reset_threshold", self.reset_threshold)?;
        crate::error::non_negative("excitation", self.excitation)?;
        crate::error::non_negative("contact_threshold", self.contact_threshold)?;
        if self.reset_samples == 0 {
            return Err(ParamError::new("reset_samples", 0.0, "must be at least 1"));
        }
        if self.delay_samples > MAX_DELAY_SAMPLES as f64 {
            return Err(ParamError::new(
                "delay_samples",
                self.delay_samples,
                format!("the estimator aligns at most {MAX_DELAY_SAMPLES} samples of delay"),
            ));
        }
        Ok(())
    }
}

/// What the estimator believes now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// `k̂_e` (N/m), clamped at 0.
    pub stiffness: f64,
    /// Its standard deviation from the covariance (N/m).
    pub stiffness_std: f64,
    /// The contact's rest position `x̂_e = b̂/k̂_e` (m; 0 while `k̂_e` is about 0).
    pub rest_position: f64,
    /// Samples seen.
    pub samples: u64,
}

impl Estimate {
    /// The standard deviation relative to the estimate (`std / max(k̂, 1 N/m)`): small means
    /// confident.
    pub fn relative_std(&self) -> f64 {
        self.stiffness_std / self.stiffness.max(1.0)
    }
}

/// Recursive least squares for `(k_e, k_e x_e)` with forgetting and a bounded covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StiffnessEstimator {
    params: EstimatorParams,
    /// `θ = (k_e, b)`.
    theta: [f64; 2],
    /// Covariance of `θ` (symmetric; `p[0][1] == p[1][0]`).
    p: [[f64; 2]; 2],
    /// Past positions, newest at `head`.
    positions: [f64; MAX_DELAY_SAMPLES + 2],
    head: usize,
    filled: usize,
    samples: u64,
    /// `σ²`, floored.
    noise_var: f64,
    /// Samples in a row with a prediction error beyond `reset_threshold`.
    surprises: u32,
    /// Covariance resets so far.
    resets: u32,
    /// Exponentially weighted mean and variance of the delayed position (about 50 samples).
    motion: (f64, f64),
}

impl StiffnessEstimator {
    /// An estimator with these settings (checked).
    pub fn new(params: EstimatorParams) -> Result<Self, ParamError> {
        params.validate()?;
        let mut e = Self {
            params,
            theta: [0.0; 2],
            p: [[0.0; 2]; 2],
            positions: [0.0; MAX_DELAY_SAMPLES + 2],
            head: 0,
            filled: 0,
            samples: 0,
            noise_var: params.noise.max(1e-3).powi(2),
            surprises: 0,
            resets: 0,
            motion: (0.0, 0.0),
        };
        e.reset();
        Ok(e)
    }

    /// The settings.
    pub fn params(&self) -> &EstimatorParams {
        &self.params
    }

    /// Back to the prior.
    pub fn reset(&mut self) {
        self.theta = [self.params.prior_stiffness, 0.0];
        self.p = self.prior();
        self.positions = [0.0; MAX_DELAY_SAMPLES + 2];
        self.head = 0;
        self.filled = 0;
        self.samples = 0;
        self.surprises = 0;
        self.resets = 0;
        self.motion = (0.0, 0.0);
    }

    /// The prior covariance.
    fn prior(&self) -> [[f64; 2]; 2] {
        [
            [self.params.prior_stiffness_std.powi(2), 0.0],
            [0.0, self.params.prior_offset_std.powi(2)],
        ]
    }

    /// How many times a change was declared and the covariance reset.
    pub fn resets(&self) -> u32 {
        self.resets
    }

    /// The position `delay_samples` samples before the newest one (linear between samples; the
    /// oldest one kept before the first).
    fn delayed_position(&self) -> f64 {
        let d = self.params.delay_samples;
        let whole = d.floor() as usize;
        let frac = d - d.floor();
        let len = self.positions.len();
        let at = |lag: usize| {
            let lag = lag.min(self.filled.saturating_sub(1));
            self.positions[(self.head + len - lag) % len]
        };
        if frac == 0.0 {
            at(whole)
        } else {
            (1.0 - frac) * at(whole) + frac * at(whole + 1)
        }
    }

    /// One sample: the measured `position` (m) and force (N) along the axis at `t_k`.
    pub fn update(&mut self, position: f64, force: f64) {
        if !position.is_finite() || !force.is_finite() {
            return;
        }
        let len = self.positions.len();
        self.head = (self.head + 1) % len;
        self.positions[self.head] = position;
        self.filled = (self.filled + 1).min(len);
        self.samples += 1;

        let xd = self.delayed_position();
        let phi = [-xd, 1.0];
        const ALPHA: f64 = 0.02;
        let (mean, var) = self.motion;
        let d = xd - mean;
        let mean = if self.samples == 1 {
            xd
        } else {
            mean + ALPHA * d
        };
        let var = if self.samples == 1 {
            0.0
        } else {
            (1.0 - ALPHA) * (var + ALPHA * d * d)
        };
        self.motion = (mean, var);
        let moving = var.sqrt() >= self.params.excitation;
        if self.params.contact_threshold > 0.0 && force.abs() < self.params.contact_threshold {
            // Off the wall: nothing to identify (the positions are kept for the delay line).
            return;
        }
        // Change detection: a run of surprising samples resets the covariance to the prior.
        let predicted = phi[0] * self.theta[0] + phi[1] * self.theta[1];
        let var = self.noise_var
            + phi[0] * (self.p[0][0] * phi[0] + self.p[0][1] * phi[1])
            + phi[1] * (self.p[1][0] * phi[0] + self.p[1][1] * phi[1]);
        if (force - predicted).powi(2) > self.params.reset_threshold * var {
            self.surprises += 1;
            if self.surprises >= self.params.reset_samples {
                self.p = self.prior();
                self.surprises = 0;
                self.resets += 1;
            }
        } else {
            self.surprises = 0;
        }
        let p = &self.p;
        let pphi = [
            p[0][0] * phi[0] + p[0][1] * phi[1],
            p[1][0] * phi[0] + p[1][1] * phi[1],
        ];
        let s = self.noise_var + phi[0] * pphi[0] + phi[1] * pphi[1];
        if !(s.is_finite() && s > 0.0) {
            return;
        }
        let gain = [pphi[0] / s, pphi[1] / s];
        let err = force - (phi[0] * self.theta[0] + phi[1] * self.theta[1]);
        let theta = [self.theta[0] + gain[0] * err, self.theta[1] + gain[1] * err];
        // P ← (P − K φᵀ P) / λ, symmetrised, then scaled back within the prior's variances.
        let lambda = if moving { self.params.forgetting } else { 1.0 };
        let mut q = [[0.0; 2]; 2];
        for (i, row) in q.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (p[i][j] - gain[i] * pphi[j]) / lambda;
            }
        }
        let off = 0.5 * (q[0][1] + q[1][0]);
        q[0][1] = off;
        q[1][0] = off;
        let excess = (q[0][0] / self.params.prior_stiffness_std.powi(2))
            .max(q[1][1] / self.params.prior_offset_std.powi(2));
        if excess > 1.0 {
            for row in q.iter_mut() {
                for v in row.iter_mut() {
                    *v /= excess;
                }
            }
        }
        let finite = theta.iter().all(|v| v.is_finite())
            && q.iter().flatten().all(|v| v.is_finite())
            && q[0][0] >= 0.0
            && q[1][1] >= 0.0;
        if finite {
            self.theta = theta;
            self.p = q;
        }
    }

    /// The current estimate.
    pub fn estimate(&self) -> Estimate {
        let k = self.theta[0].max(0.0);
        let rest = if k > 1e-9 { self.theta[1] / k } else { 0.0 };
        Estimate {
            stiffness: k,
            stiffness_std: self.p[0][0].max(0.0).sqrt(),
            rest_position: rest,
            samples: self.samples,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    #[test]
    fn with_a_contact_threshold_samples_off_the_wall_teach_nothing() {
        let mut e = StiffnessEstimator::new(EstimatorParams {
            contact_threshold: 3.0,
            ..EstimatorParams::NOMINAL
        })
        .unwrap();
        let prior = e.estimate();
        // Free flight: moving, force noise below the threshold.
        for i in 0..500 {
            let x = -0.05 + 1e-4 * f64::from(i);
            e.update(x, if i % 2 == 0 { 2.9 } else { -2.9 });
        }
        let after = e.estimate();
        assert_eq!(after.stiffness, prior.stiffness);
        assert_eq!(after.stiffness_std, prior.stiffness_std);
        // Without the threshold the same samples make a confident "soft" estimate.
        let mut f = StiffnessEstimator::new(EstimatorParams::NOMINAL).unwrap();
        for i in 0..500 {
            let x = -0.05 + 1e-4 * f64::from(i);
            f.update(x, if i % 2 == 0 { 2.9 } else { -2.9 });
        }
        assert!(f.estimate().stiffness_std < 0.1 * prior.stiffness_std);
        assert!(
            EstimatorParams {
                contact_threshold: -1.0,
                ..EstimatorParams::NOMINAL
            }
            .validate()
            .is_err()
        );
    }

    fn params(delay: f64) -> EstimatorParams {
        EstimatorParams {
            delay_samples: delay,
            ..EstimatorParams::NOMINAL
        }
    }

    /// A sinusoidal motion against a spring of stiffness `k` at rest at `xe`, force read
    /// `delay` samples late with noise `sigma`.
    fn run(k: f64, xe: f64, delay: usize, sigma: f64, samples: usize) -> StiffnessEstimator {
        let mut e = StiffnessEstimator::new(EstimatorParams {
            noise: sigma,
            ..params(delay as f64)
        })
        .unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let x = |i: usize| 0.01 * (i as f64 * 0.05).sin();
        for i in 0..samples {
            let xd = if i >= delay { x(i - delay) } else { x(0) };
            let n: f64 = StandardNormal.sample(&mut rng);
            e.update(x(i), -k * (xd - xe) + sigma * n);
        }
        e
    }

    #[test]
    fn recovers_stiffness_and_rest_position_with_the_delay_aligned() {
        let e = run(3000.0, 0.002, 2, 1.0, 2000).estimate();
        assert!((e.stiffness - 3000.0).abs() < 30.0, "{e:?}");
        assert!((e.rest_position - 0.002).abs() < 1e-4, "{e:?}");
        assert!(e.relative_std() < 0.02, "{e:?}");
        // Without noise the fit is exact.
        let e = run(3000.0, 0.002, 2, 0.0, 500).estimate();
        assert!((e.stiffness - 3000.0).abs() < 1e-3, "{e:?}");
    }

    #[test]
    fn a_misaligned_delay_biases_the_estimate() {
        // The same data, but the estimator told there is no delay: the fit is visibly worse,
        // which is what the alignment is for.
        let mut e = StiffnessEstimator::new(params(0.0)).unwrap();
        let x = |i: usize| 0.01 * (i as f64 * 0.3).sin();
        for i in 0..2000 {
            let xd = if i >= 2 { x(i - 2) } else { x(0) };
            e.update(x(i), -3000.0 * xd);
        }
        let wrong = e.estimate().stiffness;
        let mut e = StiffnessEstimator::new(params(2.0)).unwrap();
        for i in 0..2000 {
            let xd = if i >= 2 { x(i - 2) } else { x(0) };
            e.update(x(i), -3000.0 * xd);
        }
        assert!((e.estimate().stiffness - 3000.0).abs() < 1e-3);
        assert!((wrong - 3000.0).abs() > 100.0, "{wrong}");
    }

    #[test]
    fn no_excitation_keeps_the_covariance_bounded_and_the_estimate_put() {
        let mut e = run(2000.0, 0.0, 2, 1.0, 1000);
        let before = e.estimate();
        // A long rest: the position constant, the force constant plus noise.
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..200_000 {
            let n: f64 = StandardNormal.sample(&mut rng);
            e.update(0.004, -2000.0 * 0.004 + n);
        }
        let after = e.estimate();
        assert!(after.stiffness_std <= EstimatorParams::NOMINAL.prior_stiffness_std + 1e-9);
        assert!(e.p.iter().flatten().all(|v| v.is_finite()));
        // Along the unexcited direction nothing was learnt; the estimate did not run away.
        assert!(
            (after.stiffness - before.stiffness).abs() < 0.05 * 2000.0,
            "{before:?} {after:?}"
        );
        // Motion resumes: it re-converges.
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for i in 0..1000 {
            let x = 0.004 + 0.01 * (i as f64 * 0.05).sin();
            let xd = 0.004 + 0.01 * ((i as f64 - 2.0) * 0.05).sin();
            let n: f64 = StandardNormal.sample(&mut rng);
            e.update(x, -2000.0 * xd + n);
        }
        assert!((e.estimate().stiffness - 2000.0).abs() < 40.0);
    }

    #[test]
    fn a_jump_at_rest_is_detected_and_tracked_quickly() {
        // Converged at 500 N/m, then at rest at x = 0.08 m the stiffness jumps to 5000 N/m.
        let mut e = run(500.0, 0.0, 2, 1.0, 2000);
        assert!((e.estimate().stiffness - 500.0).abs() < 25.0);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut within = None;
        for i in 0..300 {
            let n: f64 = StandardNormal.sample(&mut rng);
            e.update(0.08, -5000.0 * 0.08 + n);
            if within.is_none() && (e.estimate().stiffness - 5000.0).abs() < 500.0 {
                within = Some(i);
            }
        }
        assert!(e.resets() >= 1);
        assert!(within.is_some_and(|i| i < 20), "{within:?}");
        assert!(
            (e.estimate().stiffness - 5000.0).abs() < 500.0,
            "{:?}",
            e.estimate()
        );
        // Noise alone does not trip it.
        let e = run(3000.0, 0.0, 2, 1.0, 20_000);
        assert_eq!(e.resets(), 0);
    }

    #[test]
    fn non_finite_inputs_are_skipped_and_settings_are_checked() {
        let mut e = run(500.0, 0.0, 2, 1.0, 500);
        let before = e.estimate();
        e.update(f64::NAN, 1.0);
        e.update(0.0, f64::INFINITY);
        assert_eq!(e.estimate(), before);
        let bad = |p: EstimatorParams| StiffnessEstimator::new(p).unwrap_err().field;
        let n = EstimatorParams::NOMINAL;
        assert_eq!(
            bad(EstimatorParams {
                forgetting: 1.5,
                ..n
            }),
            "forgetting"
        );
        assert_eq!(
            bad(EstimatorParams {
                delay_samples: 64.0,
                ..n
            }),
            "delay_samples"
        );
        assert_eq!(
            bad(EstimatorParams {
                prior_stiffness_std: 0.0,
                ..n
            }),
            "prior_stiffness_std"
        );
    }

    #[test]
    fn the_arm_axis_projects_on_the_normal() {
        let n = [0.6, -0.8];
        let a = Axis::arm(n);
        let f = [0.1, 9.0, 3.0, -0.2, 9.0, -4.0];
        assert!((a.position(&f) - (0.06 + 0.16)).abs() < 1e-15);
        assert!((a.force(&f) - (1.8 + 3.2)).abs() < 1e-15);
        assert_eq!(Axis::MASS.position(&[0.3, 1.0, 2.0]), 0.3);
        assert_eq!(Axis::MASS.force(&[0.3, 1.0, 2.0]), 2.0);
    }
}
