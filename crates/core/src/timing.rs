//! Timing of the two-rate digital loop (MODEL §2, §9).

use crate::control::{FullDuty, Mixing};
use crate::error::{ParamError, positive};

/// The clocks: outer controller period `T`, plant/servo substeps per sample, switching period
/// `δ = P·T`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// `T`, the controller's sample period (s).
    pub sample_period: f64,
    /// Plant and servo RK4 steps per controller sample; the plant step is `h = T / substeps`.
    pub substeps: u32,
    /// `P = δ / T`, outer samples per switching period.
    pub period_samples: u32,
    /// What a hybrid period with `n = 1` does at its boundary (default: continue, pure
    /// admittance; [`FullDuty::Reset`]: the thesis's reset).
    pub full_duty: FullDuty,
    /// Whether the hybrid switches (default) or averages the two laws (thesis §2.6.1).
    pub mixing: Mixing,
}

impl Timing {
    /// The thesis's clocks: `T = 1 ms`, 10 substeps (`h = 0.1 ms`), `δ = 20 ms`.
    pub const NOMINAL: Timing = Timing {
        sample_period: 1e-3,
        substeps: 10,
        period_samples: 20,
        full_duty: FullDuty::Admittance,
        mixing: Mixing::Switch,
    };

    /// Builds the clocks from `T`, the substep count and `δ`, checking that `δ` is a whole
    /// multiple of `T`.
    pub fn new(
        sample_period: f64,
        substeps: u32,
        switching_period: f64,
    ) -> Result<Self, ParamError> {
        positive("sample_period", sample_period)?;
        if substeps == 0 {
            return Err(ParamError::new("substeps", 0.0, "must be an integer >= 1"));
        }
        positive("switching_period", switching_period)?;
        let p = (switching_period / sample_period).round();
        if p < 1.0 || (p * sample_period - switching_period).abs() > 1e-9 * switching_period {
            return Err(ParamError::new(
                "switching_period",
                switching_period,
                format!("must be a whole multiple (>= 1) of the sample period {sample_period} s"),
            ));
        }
        if p > f64::from(u32::MAX) {
            return Err(ParamError::new(
                "switching_period",
                switching_period,
                "is too long",
            ));
        }
        Ok(Self {
            sample_period,
            substeps,
            period_samples: p as u32,
            full_duty: FullDuty::Admittance,
            mixing: Mixing::Switch,
        })
    }

    /// The plant step `h = T / substeps` (s).
    #[inline]
    pub fn plant_step(&self) -> f64 {
        self.sample_period / f64::from(self.substeps)
    }

    /// The switching period `δ = P·T` (s).
    #[inline]
    pub fn switching_period(&self) -> f64 {
        self.sample_period * f64::from(self.period_samples)
    }

    /// Number of outer samples in `duration` seconds, if `duration` is a whole multiple of `T`.
    pub fn samples_in(&self, duration: f64) -> Result<usize, ParamError> {
        positive("duration", duration)?;
        let n = (duration / self.sample_period).round();
        if (n * self.sample_period - duration).abs() > 1e-9 * duration.max(self.sample_period) {
            return Err(ParamError::new(
                "duration",
                duration,
                format!(
                    "must be a whole multiple of the sample period {} s",
                    self.sample_period
                ),
            ));
        }
        if n < 1.0 {
            return Err(ParamError::new(
                "duration",
                duration,
                format!(
                    "is shorter than one sample period ({} s): the run would have no samples",
                    self.sample_period
                ),
            ));
        }
        if n > 1e8 {
            return Err(ParamError::new(
                "duration",
                duration,
                "is more than 1e8 samples",
            ));
        }
        Ok(n as usize)
    }
}
