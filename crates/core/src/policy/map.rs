//! The per-stiffness map policy (thesis §4.3): the optimal fixed `n` as a function of a known
//! environment stiffness `k_e(t)`, linearly interpolated between the map's points and held at its
//! ends.

use super::DutyPolicy;
use crate::error::{ParamError, non_negative};
use crate::profile::Stiffness;

/// `n(k_e)` at increasing stiffnesses.
#[derive(Debug, Clone, PartialEq)]
pub struct DutyMap {
    stiffness: Vec<f64>,
    duty: Vec<f64>,
}

impl DutyMap {
    /// A map from points `(k_e, n)`; stiffnesses strictly increasing, duties in `[0, 1]`.
    pub fn new(stiffness: Vec<f64>, duty: Vec<f64>) -> Result<Self, ParamError> {
        if stiffness.is_empty() || stiffness.len() != duty.len() {
            return Err(ParamError::new(
                "duty",
                duty.len() as f64,
                format!(
                    "need one duty per stiffness ({} stiffnesses, at least one)",
                    stiffness.len()
                ),
            ));
        }
        for (i, (&k, &n)) in stiffness.iter().zip(&duty).enumerate() {
            non_negative(&format!("stiffness[{i}]"), k)?;
            if i > 0 && k <= stiffness[i - 1] {
                return Err(ParamError::new(
                    format!("stiffness[{i}]"),
                    k,
                    "must be strictly increasing",
                ));
            }
            if !(0.0..=1.0).contains(&n) {
                return Err(ParamError::new(
                    format!("duty[{i}]"),
                    n,
                    "must lie in [0, 1]",
                ));
            }
        }
        Ok(Self { stiffness, duty })
    }

    /// The points `(k_e, n)`.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.stiffness
            .iter()
            .copied()
            .zip(self.duty.iter().copied())
    }

    /// `n(k_e)`: linear between points, constant beyond the ends.
    pub fn at(&self, ke: f64) -> f64 {
        let s = &self.stiffness;
        let i = s.partition_point(|&k| k <= ke);
        if i == 0 {
            return self.duty[0];
        }
        if i == s.len() {
            return self.duty[s.len() - 1];
        }
        let w = (ke - s[i - 1]) / (s[i] - s[i - 1]);
        self.duty[i - 1] + w * (self.duty[i] - self.duty[i - 1])
    }
}

/// The map policy for an environment whose stiffness profile is known.
#[derive(Debug, Clone, PartialEq)]
pub struct MapPolicy {
    /// The map.
    pub map: DutyMap,
    /// The known stiffness `k_e(t)`.
    pub stiffness: Stiffness,
}

impl DutyPolicy for MapPolicy {
    fn duty(&mut self, t: f64, _features: &[f64]) -> f64 {
        self.map.at(self.stiffness.at(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds_the_ends() {
        let m = DutyMap::new(vec![10.0, 210.0, 410.0], vec![1.0, 0.8, 0.6]).unwrap();
        assert!((m.at(0.0) - 1.0).abs() < 1e-15);
        assert!((m.at(110.0) - 0.9).abs() < 1e-12);
        assert!((m.at(210.0) - 0.8).abs() < 1e-15);
        assert!((m.at(5000.0) - 0.6).abs() < 1e-15);
        assert!(DutyMap::new(vec![10.0, 10.0], vec![1.0, 1.0]).is_err());
        assert_eq!(
            DutyMap::new(vec![10.0], vec![1.5]).unwrap_err().field,
            "duty[0]"
        );
    }
}
