//! Optimisers: a genetic algorithm with MATLAB `ga`'s semantics ([`ga`]) and CMA-ES with bounds
//! and restarts ([`cmaes`]), with the two-stage schedule of thesis fig 5.9 ([`schedule`]).
//!
//! Optimisers are pure state machines: [`Optimizer::step`] runs one generation (ask, evaluate,
//! tell) and returns its statistics; logging, checkpoints and progress bars are [`Observer`]s
//! the caller plugs into [`run`]. Randomness comes from one stream per generation,
//! `ChaCha8Rng::seed_from_u64(seed)` on stream `(stage << 40) | generation` ([`stream_rng`]), so
//! the state after a generation (serialisable, with serde) determines everything that follows:
//! a run resumed from a checkpoint continues exactly as an uninterrupted one, on any thread count.

pub mod cmaes;
pub mod ga;
pub mod schedule;

use rand::SeedableRng;
use rand::rngs::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::ops::ControlFlow;

pub use cmaes::{Cmaes, CmaesSettings};
pub use ga::{Ga, GaSettings, MutationKind, StallTest};
pub use schedule::{OptimizerSettings, Plan, Refine, Stage, StageResult, Trainer};

/// A function to minimise, evaluated a batch at a time (so a batched kernel can fill its lanes).
pub trait Objective: Sync {
    /// The number of variables.
    fn dim(&self) -> usize;
    /// `f(x)` for each `x` of `xs`, in order. Must be deterministic and finite.
    fn evaluate(&self, xs: &[Vec<f64>]) -> Vec<f64>;
}

impl Objective for crate::train::BatchFitness {
    fn dim(&self) -> usize {
        self.set().plant.parameter_count()
    }
    fn evaluate(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        self.fitness(xs)
    }
}

/// An objective from a closure of one point, evaluated in parallel (for tests and benchmarks).
pub struct FnObjective<F> {
    /// The number of variables.
    pub dim: usize,
    /// `f(x)`.
    pub f: F,
}

impl<F: Fn(&[f64]) -> f64 + Sync> Objective for FnObjective<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn evaluate(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        use rayon::prelude::*;
        xs.par_iter().map(|x| (self.f)(x)).collect()
    }
}

/// The random stream of one generation: `ChaCha8Rng::seed_from_u64(seed)` on `stream`.
pub fn stream_rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// The stream of generation `generation` of stage `stage`.
pub fn generation_stream(stage: u32, generation: u64) -> u64 {
    (u64::from(stage) << 40) | generation
}

/// Lower and upper bounds per variable (`None`: unbounded), and the range unbounded variables
/// are first drawn from (MATLAB's `InitialPopulationRange`, default `[−10, 10]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// Lower bounds.
    pub lower: Vec<Option<f64>>,
    /// Upper bounds.
    pub upper: Vec<Option<f64>>,
    /// `[lo, hi]` for the initial draw of an unbounded variable.
    pub init: [f64; 2],
}

impl Bounds {
    /// MATLAB's `InitialPopulationRange` default.
    pub const INIT: [f64; 2] = [-10.0, 10.0];

    /// `dim` unbounded variables.
    pub fn unbounded(dim: usize) -> Self {
        Self {
            lower: vec![None; dim],
            upper: vec![None; dim],
            init: Self::INIT,
        }
    }

    /// Every variable in `[lo, hi]`.
    pub fn uniform(dim: usize, lo: f64, hi: f64) -> Self {
        Self {
            lower: vec![Some(lo); dim],
            upper: vec![Some(hi); dim],
            init: Self::INIT,
        }
    }

    /// The number of variables.
    pub fn dim(&self) -> usize {
        self.lower.len()
    }

    /// Whether any variable has a bound.
    pub fn any(&self) -> bool {
        self.lower.iter().chain(&self.upper).any(Option::is_some)
    }

    /// Checks lengths, finiteness and `lower <= upper`; the message names the variable.
    pub fn validate(&self) -> Result<(), String> {
        if self.lower.len() != self.upper.len() {
            return Err(format!(
                "lower has {} values, upper {}",
                self.lower.len(),
                self.upper.len()
            ));
        }
        if !(self.init[0].is_finite() && self.init[1].is_finite() && self.init[0] < self.init[1]) {
            return Err(format!(
                "init = [{}, {}] must be finite with lo < hi",
                self.init[0], self.init[1]
            ));
        }
        for (i, (l, u)) in self.lower.iter().zip(&self.upper).enumerate() {
            for (name, b) in [("lower", l), ("upper", u)] {
                if let Some(v) = b
                    && !v.is_finite()
                {
                    return Err(format!("{name}[{i}] = {v} must be finite (or unbounded)"));
                }
            }
            if let (Some(l), Some(u)) = (l, u)
                && l > u
            {
                return Err(format!("lower[{i}] = {l} exceeds upper[{i}] = {u}"));
            }
        }
        Ok(())
    }

    /// The box variable `i` is drawn from: its bounds where given, else the init range (moved to
    /// start or end at a single given bound when that lies outside it).
    pub fn sample_range(&self, i: usize) -> (f64, f64) {
        let [a, b] = self.init;
        match (self.lower[i], self.upper[i]) {
            (Some(l), Some(u)) => (l, u),
            (Some(l), None) => (l.max(a), l.max(a) + (b - a)),
            (None, Some(u)) => (u.min(b) - (b - a), u.min(b)),
            (None, None) => (a, b),
        }
    }

    /// The scale of variable `i`: the width of [`sample_range`](Self::sample_range) (never 0).
    pub fn scale(&self, i: usize) -> f64 {
        let (l, u) = self.sample_range(i);
        if u > l { u - l } else { 1.0 }
    }

    /// Whether `x` satisfies every bound.
    pub fn contains(&self, x: &[f64]) -> bool {
        x.iter().enumerate().all(|(i, v)| {
            self.lower[i].is_none_or(|l| *v >= l) && self.upper[i].is_none_or(|u| *v <= u)
        })
    }

    /// `x` with every coordinate moved into its bounds.
    pub fn clamp(&self, x: &mut [f64]) {
        for (i, v) in x.iter_mut().enumerate() {
            if let Some(l) = self.lower[i] {
                *v = v.max(l);
            }
            if let Some(u) = self.upper[i] {
                *v = v.min(u);
            }
        }
    }

    /// Bounds narrowed around `x` (thesis §5.2.4, table 5.3 from table 5.2):
    /// `x_i ± (relative |x_i| + absolute)`, kept inside the current bounds.
    pub fn around(&self, x: &[f64], relative: f64, absolute: f64) -> Self {
        let mut lower = Vec::with_capacity(x.len());
        let mut upper = Vec::with_capacity(x.len());
        for (i, v) in x.iter().enumerate() {
            let d = relative * v.abs() + absolute;
            lower.push(Some(self.lower[i].map_or(v - d, |l| (v - d).max(l))));
            upper.push(Some(self.upper[i].map_or(v + d, |u| (v + d).min(u))));
        }
        Self {
            lower,
            upper,
            init: self.init,
        }
    }
}

/// Why an optimiser stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The generation limit.
    MaxGenerations,
    /// The evaluation budget.
    MaxEvaluations,
    /// The best fitness changed too little over the stall window (MATLAB's `FunctionTolerance`).
    Stall,
    /// A fitness at or below the target was reached.
    FitnessLimit,
    /// CMA-ES used up its restarts.
    Restarts,
}

impl StopReason {
    /// A sentence for logs.
    pub fn describe(&self) -> &'static str {
        match self {
            StopReason::MaxGenerations => "reached the generation limit",
            StopReason::MaxEvaluations => "spent the evaluation budget",
            StopReason::Stall => "the best fitness stalled (average change below the tolerance)",
            StopReason::FitnessLimit => "reached the fitness limit",
            StopReason::Restarts => "used up its restarts",
        }
    }
}

/// One generation's statistics, as a log row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GenerationStats {
    /// The stage (0 for a single-stage plan).
    pub stage: u32,
    /// The generation within the stage (0: the initial population).
    pub generation: u64,
    /// Fitness evaluations so far, over all stages.
    pub evaluations: u64,
    /// The best fitness of this generation's population.
    pub best: f64,
    /// The population's mean fitness.
    pub mean: f64,
    /// The population's median fitness.
    pub median: f64,
    /// The best fitness found so far, over all stages.
    pub best_so_far: f64,
    /// The optimiser's step: the GA's mutation scale, CMA-ES's σ (in units of the bounds).
    pub step: f64,
    /// CMA-ES's restart index (0 for the GA).
    pub restart: u32,
}

/// Receives every generation (logs, checkpoints, progress bars). `Break` stops the run after
/// this generation, leaving the optimiser resumable.
pub trait Observer {
    /// Called after each generation with its statistics and the trainer's state.
    fn generation(&mut self, stats: &GenerationStats, trainer: &Trainer) -> ControlFlow<()>;
}

impl Observer for () {
    fn generation(&mut self, _: &GenerationStats, _: &Trainer) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
}

/// An observer from a closure.
pub struct FnObserver<F>(pub F);

impl<F: FnMut(&GenerationStats, &Trainer) -> ControlFlow<()>> Observer for FnObserver<F> {
    fn generation(&mut self, stats: &GenerationStats, trainer: &Trainer) -> ControlFlow<()> {
        (self.0)(stats, trainer)
    }
}

/// Runs `trainer` until it stops or the observer breaks. Returns whether it finished.
pub fn run(trainer: &mut Trainer, objective: &dyn Objective, observer: &mut dyn Observer) -> bool {
    while !trainer.finished() {
        let stats = trainer.step(objective);
        if observer.generation(&stats, trainer).is_break() {
            return trainer.finished();
        }
    }
    true
}

/// Mean and median of `v` (not empty).
pub(crate) fn mean_median(v: &[f64]) -> (f64, f64) {
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    let median = if s.len() % 2 == 1 {
        s[m]
    } else {
        0.5 * (s[m - 1] + s[m])
    };
    (mean, median)
}

/// Indices of `scores` from best to worst (ties: lower index first).
pub(crate) fn ranking(scores: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..scores.len()).collect();
    idx.sort_by(|&a, &b| scores[a].total_cmp(&scores[b]).then(a.cmp(&b)));
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_ranges_and_narrowing() {
        let b = Bounds {
            lower: vec![Some(-1500.0), None, Some(20.0), None],
            upper: vec![Some(1500.0), None, None, Some(-50.0)],
            init: Bounds::INIT,
        };
        b.validate().unwrap();
        assert_eq!(b.sample_range(0), (-1500.0, 1500.0));
        assert_eq!(b.sample_range(1), (-10.0, 10.0));
        assert_eq!(b.sample_range(2), (20.0, 40.0));
        assert_eq!(b.sample_range(3), (-70.0, -50.0));
        assert!(b.contains(&[0.0, 1e9, 20.0, -60.0]));
        assert!(!b.contains(&[0.0, 0.0, 19.0, -60.0]));
        let n = b.around(&[-1400.0, 2.0, 30.0, -60.0], 0.15, 2.0);
        assert_eq!(n.lower[0], Some(-1500.0));
        assert_eq!(n.upper[0], Some(-1400.0 + 212.0));
        assert!(
            (n.lower[1].unwrap() + 0.3).abs() < 1e-12 && (n.upper[1].unwrap() - 4.3).abs() < 1e-12
        );
        assert_eq!(n.upper[3], Some(-50.0));
        let bad = Bounds::uniform(2, 1.0, 0.0);
        assert!(bad.validate().unwrap_err().contains("lower[0] = 1"));
    }
}
