//! The force filter: a first-order low-pass at the sample rate.

use crate::lin::Lin;

/// `y_k = y_{k−1} + α (u_k − y_{k−1})`, `α = 1 − e^{−2π f_c T}`: the sampled first-order
/// low-pass of cutoff `f_c` (the exact discretisation of `τ ẏ = u − y`, `τ = 1/(2π f_c)`, for an
/// input held over the sample). It starts at its first input (no start transient); its
/// low-frequency delay is `T (1 − α)/α ≈ τ`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass<F> {
    alpha: f64,
    state: Option<F>,
}

impl<F: Lin> LowPass<F> {
    /// The filter of cutoff `cutoff` (Hz) at sample period `sample_period` (s).
    pub fn new(cutoff: f64, sample_period: f64) -> Self {
        Self {
            alpha: 1.0 - (-2.0 * std::f64::consts::PI * cutoff * sample_period).exp(),
            state: None,
        }
    }

    /// `α`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// The low-frequency delay `T (1 − α)/α` (s) at sample period `sample_period`.
    pub fn delay(&self, sample_period: f64) -> f64 {
        sample_period * (1.0 - self.alpha) / self.alpha
    }

    /// Filters one sample.
    #[inline]
    pub fn step(&mut self, u: F) -> F {
        let y = match self.state {
            Some(y) => y + (u - y) * self.alpha,
            None => u,
        };
        self.state = Some(y);
        y
    }

    /// The output of the last sample (`None` before the first).
    pub fn state(&self) -> Option<F> {
        self.state
    }

    /// Replaces the state (for analyses that probe the loop's sample map).
    pub fn set_state(&mut self, y: F) {
        self.state = Some(y);
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.state = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_reaches_one_minus_one_over_e_after_one_time_constant() {
        let (fc, dt) = (10.0, 1e-3);
        let mut f = LowPass::<f64>::new(fc, dt);
        f.step(0.0);
        let tau = 1.0 / (2.0 * std::f64::consts::PI * fc);
        let n = (tau / dt).round() as usize;
        let mut y = 0.0;
        for _ in 0..n {
            y = f.step(1.0);
        }
        // n T ≈ τ (15.9 ms → 16 samples): 1 − e^{−nT/τ}.
        let expect = 1.0 - (-(n as f64) * dt / tau).exp();
        assert!((y - expect).abs() < 1e-12, "{y} vs {expect}");
        assert!((f.delay(dt) - tau).abs() < 0.5 * dt, "{}", f.delay(dt));
    }

    #[test]
    fn the_first_sample_passes_through() {
        let mut f = LowPass::<f64>::new(5.0, 1e-3);
        assert_eq!(f.step(3.5), 3.5);
        assert!(f.step(3.5) == 3.5);
    }
}
