//! The cost (eq 4.1): `J = ½ ∫_0^{T_sim} (x − x_r)² dt`, by the trapezoid rule over the outer
//! samples.

/// Running trapezoid sum of `½ e²` over equally spaced samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cost {
    sum: f64,
    first: f64,
    last: f64,
    samples: usize,
}

impl Cost {
    /// An empty sum.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds the error `e = x − x_r` of the next sample.
    #[inline(always)]
    pub fn add(&mut self, e: f64) {
        let e2 = e * e;
        if self.samples == 0 {
            self.first = e2;
        }
        self.last = e2;
        self.sum += e2;
        self.samples += 1;
    }

    /// The running sum of `e²` (non-finite only if an error was).
    #[inline(always)]
    pub fn sum_of_squares(&self) -> f64 {
        self.sum
    }

    /// `J` for samples spaced `dt` apart (m² s). Zero for fewer than two samples.
    pub fn value(&self, dt: f64) -> f64 {
        if self.samples < 2 {
            return 0.0;
        }
        0.5 * dt * (self.sum - 0.5 * (self.first + self.last))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_is_exact_for_a_linear_error_squared() {
        // e² = t on [0, 1] sampled at 11 points: ∫ t dt = 1/2, so J = 1/4 exactly.
        let mut c = Cost::new();
        for i in 0..=10 {
            c.add((f64::from(i) / 10.0).sqrt());
        }
        assert!((c.value(0.1) - 0.25).abs() < 1e-15);
    }
}
