//! The force sensor (MODEL §3): the true contact force is kept at the plant-step resolution `h`
//! and read `T_d` late (linear interpolation between plant steps when `T_d/h` is not whole; zero
//! before `t = 0`), plus seeded Gaussian noise of standard deviation `σ` per component, drawn
//! once per outer sample.

use crate::error::{ParamError, non_negative};
use crate::lin::Lin;
use rand::RngExt;
use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Sensor parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorParams {
    /// `T_d`, force measurement delay (s).
    pub delay: f64,
    /// `σ`, standard deviation of the force noise per component (N).
    pub noise: f64,
}

impl SensorParams {
    /// The thesis's sensor: `T_d = 2 ms`, `σ = 1 N`.
    pub const NOMINAL: SensorParams = SensorParams {
        delay: 2e-3,
        noise: 1.0,
    };
    /// An ideal sensor: no delay, no noise.
    pub const IDEAL: SensorParams = SensorParams {
        delay: 0.0,
        noise: 0.0,
    };

    /// Checks `delay >= 0` and `noise >= 0`.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative("delay", self.delay)?;
        non_negative("noise", self.noise)?;
        Ok(())
    }
}

/// The longest delay line a sensor may keep, in plant-step force samples (2^26: 512 MiB of
/// forces for the mass, 1 GiB for the arm). [`SimConfig::validate`](crate::sim::SimConfig::validate)
/// refuses a delay that needs more.
pub const MAX_DELAY_STEPS: usize = 1 << 26;

/// The length of the delay line for delay `delay` at plant step `h`: `⌊T_d/h⌋ + 2` (as a float,
/// so that any delay can be checked against [`MAX_DELAY_STEPS`] without overflow).
pub fn delay_line_len(delay: f64, h: f64) -> f64 {
    let steps = delay / h;
    let rounded = steps.round();
    let whole = if (steps - rounded).abs() < 1e-9 {
        rounded
    } else {
        steps.floor()
    };
    whole + 2.0
}

/// A delayed, noisy force sensor over a fixed ring buffer (allocated once, at construction).
#[derive(Debug)]
pub struct ForceSensor<F: Lin> {
    buf: Vec<F>,
    /// Index of the newest sample in `buf`.
    head: usize,
    /// Number of samples pushed so far (saturating at `buf.len()`).
    filled: usize,
    /// Whole plant steps of delay.
    whole: usize,
    /// Fractional plant step of delay, in [0, 1).
    frac: f64,
    noise: f64,
    rng: ChaCha8Rng,
}

impl<F: Lin> ForceSensor<F> {
    /// A sensor with delay `params.delay` at plant step `h`, whose noise stream is
    /// `ChaCha8Rng::seed_from_u64(seed)` on stream `stream`. The force at `t = 0` is `initial`.
    pub fn new(params: SensorParams, h: f64, seed: u64, stream: u64, initial: F) -> Self {
        let steps = params.delay / h;
        // Delays that are whole multiples of h up to rounding are treated as whole.
        let rounded = steps.round();
        let (whole, frac) = if (steps - rounded).abs() < 1e-9 {
            (rounded as usize, 0.0)
        } else {
            (steps.floor() as usize, steps - steps.floor())
        };
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        let mut buf = vec![F::zero(); whole + 2];
        buf[0] = initial;
        Self {
            buf,
            head: 0,
            filled: 1,
            whole,
            frac,
            noise: params.noise,
            rng,
        }
    }

    /// Records the true force at the end of a plant step.
    #[inline(always)]
    pub fn push(&mut self, f: F) {
        self.head += 1;
        if self.head == self.buf.len() {
            self.head = 0;
        }
        self.buf[self.head] = f;
        if self.filled < self.buf.len() {
            self.filled += 1;
        }
    }

    /// The true force `back` plant steps before the newest sample (zero before `t = 0`).
    #[inline(always)]
    fn back(&self, back: usize) -> F {
        if back >= self.filled {
            return F::zero();
        }
        let n = self.buf.len();
        self.buf[(self.head + n - back) % n]
    }

    /// The delayed true force at the newest plant-step time, without noise.
    #[inline(always)]
    pub fn delayed(&self) -> F {
        let a = self.back(self.whole);
        if self.frac == 0.0 {
            a
        } else {
            a * (1.0 - self.frac) + self.back(self.whole + 1) * self.frac
        }
    }

    /// Length of the delay line: the number of plant-step force samples it keeps
    /// (`⌊T_d/h⌋ + 2`), i.e. the sensor's memory in [`history_into`](Self::history_into).
    #[inline]
    pub fn history_len(&self) -> usize {
        self.buf.len()
    }

    /// Copies the delay line into `out` in chronological order: `out[0]` is the oldest sample,
    /// `out[len − 1]` the newest (the force at the last plant step). Samples from before
    /// `t = 0` read as zero, as [`delayed`](Self::delayed) sees them. For the stability analysis,
    /// which treats the line as part of the closed loop's state.
    ///
    /// # Panics
    /// If `out.len() != self.history_len()`.
    pub fn history_into(&self, out: &mut [F]) {
        let n = self.buf.len();
        assert_eq!(out.len(), n, "history buffer length");
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.back(n - 1 - i);
        }
    }

    /// Overwrites the delay line with `hist` in chronological order (oldest first, newest last),
    /// as if those samples had been pushed; the inverse of
    /// [`history_into`](Self::history_into). The noise stream is left as it is.
    ///
    /// # Panics
    /// If `hist.len() != self.history_len()`.
    pub fn set_history(&mut self, hist: &[F]) {
        let n = self.buf.len();
        assert_eq!(hist.len(), n, "history buffer length");
        self.buf.copy_from_slice(hist);
        self.head = n - 1;
        self.filled = n;
    }

    /// The measurement at an outer sample: delayed force plus one fresh noise draw per component.
    #[inline]
    pub fn read(&mut self) -> F {
        let mut f = self.delayed();
        if self.noise > 0.0 {
            for i in 0..F::DIM {
                let z: f64 = self.rng.sample(StandardNormal);
                f.set_component(i, f.component(i) + self.noise * z);
            }
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_delay_returns_the_force_that_many_steps_back() {
        let mut s = ForceSensor::<f64>::new(
            SensorParams {
                delay: 2e-3,
                noise: 0.0,
            },
            1e-4,
            1,
            0,
            0.0,
        );
        for j in 1..=100 {
            s.push(f64::from(j));
        }
        assert_eq!(s.read(), 80.0);
    }

    #[test]
    fn fractional_delay_interpolates_and_early_reads_are_zero() {
        let mut s = ForceSensor::<f64>::new(
            SensorParams {
                delay: 2.5e-4,
                noise: 0.0,
            },
            1e-4,
            1,
            0,
            0.0,
        );
        s.push(10.0);
        // 2.5 steps before t = 1 step is before t = 0.
        assert_eq!(s.read(), 0.0);
        for j in 2..=10 {
            s.push(10.0 * f64::from(j));
        }
        // newest is 100 at step 10; 2.5 steps back = step 7.5 -> 75.
        assert!((s.read() - 75.0).abs() < 1e-12);
    }

    #[test]
    fn history_round_trips_in_chronological_order() {
        let p = SensorParams {
            delay: 3e-4,
            noise: 0.0,
        };
        let mut s = ForceSensor::<f64>::new(p, 1e-4, 1, 0, 1.0);
        assert_eq!(s.history_len(), 5);
        let mut h = [9.0; 5];
        s.push(2.0);
        // Two samples so far: the three older slots are before t = 0.
        s.history_into(&mut h);
        assert_eq!(h, [0.0, 0.0, 0.0, 1.0, 2.0]);
        for j in 3..=7 {
            s.push(f64::from(j));
        }
        s.history_into(&mut h);
        assert_eq!(h, [3.0, 4.0, 5.0, 6.0, 7.0]);
        // Writing a history and pushing on gives what pushing that history would.
        let mut t = ForceSensor::<f64>::new(p, 1e-4, 1, 0, 0.0);
        t.set_history(&h);
        t.push(8.0);
        s.push(8.0);
        assert_eq!(t.read(), s.read());
        t.history_into(&mut h);
        assert_eq!(h, [4.0, 5.0, 6.0, 7.0, 8.0]);
    }

    #[test]
    fn noise_is_seeded_and_streams_differ() {
        let p = SensorParams {
            delay: 0.0,
            noise: 1.0,
        };
        let draw = |seed, stream| {
            let mut s = ForceSensor::<f64>::new(p, 1e-4, seed, stream, 0.0);
            (0..200).map(|_| s.read()).collect::<Vec<_>>()
        };
        assert_eq!(draw(7, 0), draw(7, 0));
        assert_ne!(draw(7, 0), draw(7, 1));
        assert_ne!(draw(7, 0), draw(8, 0));
        let v = draw(3, 0);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
        assert!(
            mean.abs() < 0.25 && (var - 1.0).abs() < 0.3,
            "mean {mean}, var {var}"
        );
    }
}
