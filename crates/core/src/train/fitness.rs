//! The fitness (thesis eq 5.4–5.8): `R_d = Σ_i J_{i,d}` per step `d`, `F = max_d R_d`, minimised.
//!
//! [`evaluate_reference`] computes it with the scalar simulator ([`crate::sim::simulate`]), the
//! reference every faster path is tested against; [`super::kernel::BatchFitness`] computes the
//! same numbers for many policies at once.

use super::set::{PlantTemplate, TrainingSet};
use crate::control::ControllerSpec;
use crate::error::ParamError;
use crate::policy::{DutyMap, FixedDuty, MapPolicy, NeuralPolicy, Policy};
use crate::profile::Stiffness;
use crate::sim::Outcome;

/// A controller to evaluate on a training set.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // the network's weights inline, as `Policy` keeps them
pub enum Candidate {
    /// Pure impedance control (the hybrid with `n = 0`, bit for bit).
    Impedance,
    /// Pure admittance control (the hybrid with `n = 1`, bit for bit).
    Admittance,
    /// The hybrid with a fixed duty cycle.
    Fixed(f64),
    /// The hybrid with `n(k_e)` read from a map at each run's (known) stiffness.
    Map(DutyMap),
    /// The hybrid with the neural policy.
    Neural(NeuralPolicy),
}

impl Candidate {
    /// The neural policy of `params` for a set's plant.
    pub fn neural(set: &TrainingSet, params: &[f64]) -> Result<Self, ParamError> {
        Ok(Candidate::Neural(NeuralPolicy::from_params(
            set.plant.inputs(),
            params,
        )?))
    }

    /// The duty this candidate holds on a run of stiffness `ke`, if it is fixed over the run.
    pub fn fixed_duty(&self, ke: f64) -> Option<f64> {
        match self {
            Candidate::Impedance => Some(0.0),
            Candidate::Admittance => Some(1.0),
            Candidate::Fixed(n) => Some(*n),
            Candidate::Map(m) => Some(m.at(ke)),
            Candidate::Neural(_) => None,
        }
    }

    /// The controller the scalar simulator runs on a run of stiffness `ke`.
    pub fn spec(&self, ke: f64) -> ControllerSpec {
        match self {
            Candidate::Impedance => ControllerSpec::Impedance,
            Candidate::Admittance => ControllerSpec::Admittance,
            Candidate::Fixed(n) => ControllerSpec::Hybrid(Policy::Fixed(FixedDuty(*n))),
            Candidate::Map(m) => ControllerSpec::Hybrid(Policy::Map(MapPolicy {
                map: m.clone(),
                stiffness: Stiffness::Constant(ke),
            })),
            Candidate::Neural(n) => ControllerSpec::Hybrid(Policy::Neural(*n)),
        }
    }
}

/// The fitness of one candidate with its parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// `F = max_d R_d` (m² s).
    pub fitness: f64,
    /// `R_d = Σ_i J_{i,d}` per step `d` (eq 5.6–5.7): `[R_fwd, R_bwd]` for the thesis's set;
    /// with several noise draws, the mean over the draws of that sum; with a cost scale, of the
    /// scaled costs.
    pub rewards: Vec<f64>,
    /// `J` of each run in run order (the penalty for runs that did not finish), unscaled.
    pub costs: Vec<f64>,
    /// Whether each run finished (did not diverge or fail).
    pub finished: Vec<bool>,
}

impl Evaluation {
    /// Reduces per-run costs (`None`: did not finish) to the fitness of `set`.
    ///
    /// # Panics
    /// If `costs.len() != set.runs()`.
    pub fn from_costs(set: &TrainingSet, costs: &[Option<f64>]) -> Self {
        assert_eq!(costs.len(), set.runs(), "one cost per run");
        let finished: Vec<bool> = costs.iter().map(Option::is_some).collect();
        let costs: Vec<f64> = costs.iter().map(|c| c.unwrap_or(set.penalty)).collect();
        let s = set.steps.len();
        let mut rewards = vec![0.0; s];
        if set.cost_scale.is_empty() {
            for (j, c) in costs.iter().enumerate() {
                rewards[j % s] += c;
            }
        } else {
            for (j, c) in costs.iter().enumerate() {
                rewards[j % s] += c * set.scale(j);
            }
        }
        if set.draws > 1 {
            let d = set.draws as f64;
            for r in &mut rewards {
                *r /= d;
            }
        }
        let fitness = rewards.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Self {
            fitness,
            rewards,
            costs,
            finished,
        }
    }

    /// Number of runs that did not finish.
    pub fn failures(&self) -> usize {
        self.finished.iter().filter(|f| !**f).count()
    }
}

/// Runs `candidate` on every run of `set` with the scalar simulator.
pub fn simulate_set(set: &TrainingSet, candidate: &Candidate) -> Result<Vec<Outcome>, ParamError> {
    simulate_set_observed(set, candidate, &|| {})
}

/// As [`simulate_set`], calling `done` after each run (a progress count).
pub fn simulate_set_observed(
    set: &TrainingSet,
    candidate: &Candidate,
    done: &dyn Fn(),
) -> Result<Vec<Outcome>, ParamError> {
    check_set(set, candidate)?;
    set.run_specs()
        .map(|r| {
            let outcome = simulate_run(set, candidate, &r);
            done();
            outcome
        })
        .collect()
}

/// Checks `set` and that `candidate` fits its plant (a network's input count): what
/// [`simulate_set`] checks before its runs.
pub fn check_set(set: &TrainingSet, candidate: &Candidate) -> Result<(), ParamError> {
    set.validate()?;
    if let Candidate::Neural(n) = candidate
        && n.inputs() != set.plant.inputs()
    {
        return Err(ParamError::new(
            "weights.inputs",
            n.inputs() as f64,
            format!(
                "the {} network has {} inputs",
                set.plant.name(),
                set.plant.inputs()
            ),
        ));
    }
    Ok(())
}

/// Runs `candidate` on run `r` of `set` with the scalar simulator, as [`simulate_set`] runs each
/// (a caller that runs them one by one, e.g. to be interrupted between runs, checks the set with
/// [`check_set`] first).
pub fn simulate_run(
    set: &TrainingSet,
    candidate: &Candidate,
    r: &super::set::RunSpec,
) -> Result<Outcome, ParamError> {
    let spec = candidate.spec(r.stiffness);
    match &set.plant {
        PlantTemplate::Mass(_) => set
            .mass_setup(r)
            .expect("mass plant")
            .run_spec(&spec, &mut ()),
        PlantTemplate::Arm(_) => set
            .arm_setup(r)
            .expect("arm plant")
            .run_spec(&spec, &mut ()),
    }
}

/// The fitness of `candidate` on `set` with the scalar simulator (the reference).
pub fn evaluate_reference(
    set: &TrainingSet,
    candidate: &Candidate,
) -> Result<Evaluation, ParamError> {
    let outcomes = simulate_set(set, candidate)?;
    let costs: Vec<Option<f64>> = outcomes.iter().map(|o| o.cost).collect();
    Ok(Evaluation::from_costs(set, &costs))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fitness_is_the_larger_reward_and_failures_pay_the_penalty() {
        let mut set = TrainingSet::thesis_mass();
        set.stiffness = vec![10.0, 210.0];
        let e = Evaluation::from_costs(&set, &[Some(1.0), Some(2.0), None, Some(4.0)]);
        assert_eq!(e.rewards, vec![1.0 + set.penalty, 6.0]);
        assert_eq!(e.fitness, 1.0 + set.penalty);
        assert_eq!(e.failures(), 1);
    }
}
