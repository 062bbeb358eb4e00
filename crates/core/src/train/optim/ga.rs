//! A genetic algorithm with MATLAB `ga`'s default semantics (MODEL §13), every setting
//! configurable.
//!
//! Per generation, from the current population and its scores:
//! * **rank scaling** (`fitscalingrank`): the individual of rank `r` gets expectation `1/√r`,
//!   scaled so the expectations sum to the number of parents;
//! * **stochastic-uniform selection** (`selectionstochunif`): one random start, then equal steps
//!   along the expectations' cumulative line; the parents are then shuffled;
//! * **elitism**: the `elite_count` best individuals pass unchanged (default `ceil(0.05 pop)`);
//! * **scattered crossover** (`crossoverscattered`): `round(crossover_fraction · (pop − elite))`
//!   children, each variable from one of two parents by a fair coin;
//! * **mutation** for the rest: Gaussian (`mutationgaussian`, σ = scale · range, shrinking
//!   linearly to 0 at the generation limit) when unbounded; adaptive-feasible
//!   (`mutationadaptfeasible`) when bounds apply: a random direction from a random lattice basis
//!   (LTMADS), a step of `step · range`, the first feasible of the `±` basis directions, and a
//!   step that grows ×4 (to at most 1) after a generation that improved the best and shrinks ÷4
//!   (to at least √ε) after one that did not;
//! * **stall test** (`FunctionTolerance`, R2014a and later): stop when
//!   `|B_{g−W+1} − B_g| / (W · max(1, |B_g|)) ≤ tol` over the last `W = stall_generations`
//!   best values `B`, or at `max_generations` (default `100 · nvars`).
//!
//! Where MATLAB's documentation leaves a detail open (the exact lattice basis, creation inside
//! partially bounded boxes) the choice is documented in `docs/TRAINING.md`; MATLAB's own random
//! numbers cannot be reproduced, so runs match MATLAB in distribution, not in digits.

use super::{
    Bounds, GenerationStats, Objective, StopReason, generation_stream, mean_median, ranking,
    stream_rng,
};
use rand::RngExt;
use rand::rngs::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

/// How children that are not crossover children are mutated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MutationKind {
    /// MATLAB's default: adaptive-feasible when any bound is given, Gaussian otherwise.
    Auto,
    /// `mutationgaussian` (children are clamped into bounds, if any).
    Gaussian,
    /// `mutationadaptfeasible`.
    AdaptiveFeasible,
}

/// How the stall test normalises the change of the best fitness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StallTest {
    /// MATLAB's `max(1, |f|)`: an absolute test for fitness values below 1.
    Matlab,
    /// `|f|`: relative at any scale.
    Relative,
}

/// The GA's settings (MATLAB defaults in [`GaSettings::matlab`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaSettings {
    /// Individuals per generation (`PopulationSize`).
    pub population: usize,
    /// Elite individuals (`EliteCount`); `None`: `ceil(0.05 · population)`.
    pub elite_count: Option<usize>,
    /// Share of the non-elite children made by crossover (`CrossoverFraction`).
    pub crossover_fraction: f64,
    /// The mutation operator.
    pub mutation: MutationKind,
    /// Gaussian mutation's `Scale` (σ at generation 0, in units of each variable's range).
    pub gaussian_scale: f64,
    /// Gaussian mutation's `Shrink` (σ falls linearly by this share at the generation limit).
    pub gaussian_shrink: f64,
    /// Generation limit (`MaxGenerations`); `None`: `100 · nvars`.
    pub max_generations: Option<u64>,
    /// The stall window (`MaxStallGenerations`).
    pub stall_generations: u64,
    /// The stall tolerance (`FunctionTolerance`).
    pub function_tolerance: f64,
    /// The stall test's normalisation.
    pub stall_test: StallTest,
    /// Evaluation budget; `None`: none.
    pub max_evaluations: Option<u64>,
    /// Stop at a fitness at or below this (`FitnessLimit`); `None`: none.
    pub fitness_limit: Option<f64>,
}

impl GaSettings {
    /// MATLAB's defaults for `nvars` variables: population 50 up to 5 variables, else 200.
    pub fn matlab(nvars: usize) -> Self {
        Self {
            population: if nvars <= 5 { 50 } else { 200 },
            elite_count: None,
            crossover_fraction: 0.8,
            mutation: MutationKind::Auto,
            gaussian_scale: 1.0,
            gaussian_shrink: 1.0,
            max_generations: None,
            stall_generations: 50,
            function_tolerance: 1e-6,
            stall_test: StallTest::Matlab,
            max_evaluations: None,
            fitness_limit: None,
        }
    }

    /// The elite count in effect.
    pub fn elites(&self) -> usize {
        self.elite_count
            .unwrap_or((0.05 * self.population as f64).ceil() as usize)
            .min(self.population)
    }

    /// The generation limit in effect for `nvars` variables.
    pub fn generation_limit(&self, nvars: usize) -> u64 {
        self.max_generations.unwrap_or(100 * nvars as u64)
    }

    /// Checks the settings; the message names the setting.
    pub fn validate(&self) -> Result<(), String> {
        if self.population < 2 {
            return Err(format!(
                "population = {} must be at least 2",
                self.population
            ));
        }
        if self.elites() >= self.population {
            return Err(format!(
                "elite_count = {} must be below population = {}",
                self.elites(),
                self.population
            ));
        }
        if !(0.0..=1.0).contains(&self.crossover_fraction) {
            return Err(format!(
                "crossover_fraction = {} must lie in [0, 1]",
                self.crossover_fraction
            ));
        }
        if !(self.gaussian_scale.is_finite() && self.gaussian_scale >= 0.0) {
            return Err(format!(
                "gaussian_scale = {} must be >= 0",
                self.gaussian_scale
            ));
        }
        if !self.gaussian_shrink.is_finite() {
            return Err(format!(
                "gaussian_shrink = {} must be finite",
                self.gaussian_shrink
            ));
        }
        if self.stall_generations == 0 {
            return Err("stall_generations = 0 must be at least 1".into());
        }
        if !(self.function_tolerance.is_finite() && self.function_tolerance >= 0.0) {
            return Err(format!(
                "function_tolerance = {} must be >= 0",
                self.function_tolerance
            ));
        }
        Ok(())
    }
}

/// The GA's state after a generation: everything the next generation depends on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Ga {
    /// The settings.
    pub settings: GaSettings,
    /// The bounds.
    pub bounds: Bounds,
    /// The master seed.
    pub seed: u64,
    /// The stage this GA runs as (part of its random streams).
    pub stage: u32,
    /// Individuals placed first in the initial population (clamped into the bounds).
    pub initial: Vec<Vec<f64>>,
    /// Generations done (0 once the initial population is scored).
    pub generation: u64,
    /// The population, scored.
    pub population: Vec<Vec<f64>>,
    /// The population's fitness.
    pub scores: Vec<f64>,
    /// Fitness evaluations spent by this GA.
    pub evaluations: u64,
    /// The best fitness of every generation.
    pub best_history: Vec<f64>,
    /// The adaptive-feasible step (1 until the third generation).
    pub step_size: f64,
    /// Why it stopped, once it has.
    pub stop: Option<StopReason>,
}

impl Ga {
    /// A GA that has not yet created its population.
    pub fn new(settings: GaSettings, bounds: Bounds, seed: u64, stage: u32) -> Self {
        Self {
            settings,
            bounds,
            seed,
            stage,
            initial: Vec::new(),
            generation: 0,
            population: Vec::new(),
            scores: Vec::new(),
            evaluations: 0,
            best_history: Vec::new(),
            step_size: 1.0,
            stop: None,
        }
    }

    /// The number of variables.
    pub fn dim(&self) -> usize {
        self.bounds.dim()
    }

    /// The best individual and its fitness (`None` before the first generation).
    pub fn best(&self) -> Option<(&[f64], f64)> {
        let i = *ranking(&self.scores).first()?;
        Some((&self.population[i], self.scores[i]))
    }

    fn adaptive(&self) -> bool {
        match self.settings.mutation {
            MutationKind::Auto => self.bounds.any(),
            MutationKind::Gaussian => false,
            MutationKind::AdaptiveFeasible => true,
        }
    }

    /// The mutation step in effect this generation (for logs).
    fn step_now(&self) -> f64 {
        if self.adaptive() {
            self.step_size
        } else {
            let g = self.generation as f64;
            let limit = self.settings.generation_limit(self.dim()) as f64;
            self.settings.gaussian_scale * (1.0 - self.settings.gaussian_shrink * g / limit)
        }
    }

    /// Runs one generation (the first call creates and scores the initial population).
    ///
    /// # Panics
    /// If called after the GA stopped, or if `objective`'s dimension is not the bounds'.
    pub fn step(&mut self, objective: &dyn Objective) -> GenerationStats {
        assert!(self.stop.is_none(), "the GA has stopped");
        assert_eq!(
            objective.dim(),
            self.dim(),
            "objective and bounds dimensions"
        );
        if self.population.is_empty() {
            self.create(objective);
        } else {
            self.breed(objective);
        }
        let best = self.scores.iter().copied().fold(f64::INFINITY, f64::min);
        self.best_history.push(best);
        self.check_stop(best);
        let (mean, median) = mean_median(&self.scores);
        GenerationStats {
            stage: self.stage,
            generation: self.generation,
            evaluations: self.evaluations,
            best,
            mean,
            median,
            best_so_far: best,
            step: self.step_now(),
            restart: 0,
        }
    }

    fn rng(&self) -> ChaCha8Rng {
        stream_rng(self.seed, generation_stream(self.stage, self.generation))
    }

    /// Generation 0: the given individuals, then uniform draws in each variable's range.
    fn create(&mut self, objective: &dyn Objective) {
        let mut rng = self.rng();
        let n = self.settings.population;
        let mut pop: Vec<Vec<f64>> = self.initial.iter().take(n).cloned().collect();
        for x in &mut pop {
            self.bounds.clamp(x);
        }
        while pop.len() < n {
            pop.push(
                (0..self.dim())
                    .map(|i| {
                        let (l, u) = self.bounds.sample_range(i);
                        l + (u - l) * rng.random::<f64>()
                    })
                    .collect(),
            );
        }
        self.scores = evaluate_unique(objective, &pop);
        self.evaluations += pop.len() as u64;
        self.population = pop;
    }

    /// Generations 1, 2, …: elites, crossover children, mutation children.
    fn breed(&mut self, objective: &dyn Objective) {
        self.generation += 1;
        let mut rng = self.rng();
        let s = &self.settings;
        let pop = s.population;
        let n_elite = s.elites();
        let n_xover = (s.crossover_fraction * (pop - n_elite) as f64).round() as usize;
        let n_mut = pop - n_elite - n_xover;
        let n_parents = 2 * n_xover + n_mut;
        let order = ranking(&self.scores);
        // Rank scaling: expectation 1/√rank, summing to the number of parents.
        let mut expectation = vec![0.0; pop];
        for (r, &i) in order.iter().enumerate() {
            expectation[i] = 1.0 / ((r + 1) as f64).sqrt();
        }
        let total: f64 = expectation.iter().sum();
        for e in &mut expectation {
            *e *= n_parents as f64 / total;
        }
        let mut parents = stochastic_uniform(&expectation, n_parents, &mut rng);
        shuffle(&mut parents, &mut rng);
        // Adaptive-feasible step: ×4 after an improving generation, ÷4 otherwise.
        if self.adaptive() {
            let h = &self.best_history;
            self.step_size = if self.generation <= 2 {
                1.0
            } else if h[h.len() - 1] < h[h.len() - 2] {
                (self.step_size * 4.0).min(1.0)
            } else {
                (self.step_size / 4.0).max(f64::EPSILON.sqrt())
            };
        }
        let mut next: Vec<Vec<f64>> = Vec::with_capacity(pop);
        let mut next_scores: Vec<f64> = Vec::with_capacity(pop);
        for &i in &order[..n_elite] {
            next.push(self.population[i].clone());
            next_scores.push(self.scores[i]);
        }
        for k in 0..n_xover {
            let (a, b) = (
                &self.population[parents[2 * k]],
                &self.population[parents[2 * k + 1]],
            );
            next.push(
                a.iter()
                    .zip(b)
                    .map(|(x, y)| if rng.random::<f64>() > 0.5 { *x } else { *y })
                    .collect(),
            );
        }
        for &p in &parents[2 * n_xover..] {
            let child = if self.adaptive() {
                self.mutate_adaptive(&self.population[p], &mut rng)
            } else {
                self.mutate_gaussian(&self.population[p], &mut rng)
            };
            next.push(child);
        }
        let kids = &next[n_elite..];
        next_scores.extend(evaluate_unique(objective, kids));
        self.evaluations += kids.len() as u64;
        self.population = next;
        self.scores = next_scores;
    }

    fn mutate_gaussian(&self, x: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
        let sigma = self.step_now();
        let mut c: Vec<f64> = x
            .iter()
            .enumerate()
            .map(|(i, v)| {
                let z: f64 = rng.sample(StandardNormal);
                v + sigma * self.bounds.scale(i) * z
            })
            .collect();
        self.bounds.clamp(&mut c);
        c
    }

    /// A step of `step_size · range` along the first feasible direction of `±B`, `B` a random
    /// lower-triangular lattice basis (LTMADS) with rows and columns permuted; the parent itself
    /// if none is feasible.
    fn mutate_adaptive(&self, x: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
        let n = x.len();
        let b = (1.0 / self.step_size.sqrt()).round().max(1.0) as i64;
        let mut lt = vec![vec![0.0; n]; n];
        for (i, row) in lt.iter_mut().enumerate() {
            row[i] = if rng.random::<bool>() {
                b as f64
            } else {
                -(b as f64)
            };
            for v in row.iter_mut().take(i) {
                *v = rng.random_range(-(b - 1)..=(b - 1)) as f64;
            }
        }
        let mut rows: Vec<usize> = (0..n).collect();
        let mut cols: Vec<usize> = (0..n).collect();
        shuffle(&mut rows, rng);
        shuffle(&mut cols, rng);
        let mut dirs: Vec<(usize, f64)> = (0..n).flat_map(|c| [(c, 1.0), (c, -1.0)]).collect();
        shuffle(&mut dirs, rng);
        for (c, sign) in dirs {
            let d: Vec<f64> = (0..n).map(|r| lt[rows[r]][cols[c]]).collect();
            let norm = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let y: Vec<f64> = x
                .iter()
                .enumerate()
                .map(|(i, v)| v + sign * self.step_size * self.bounds.scale(i) * d[i] / norm)
                .collect();
            if self.bounds.contains(&y) {
                return y;
            }
        }
        x.to_vec()
    }

    fn check_stop(&mut self, best: f64) {
        let s = &self.settings;
        let g = self.generation;
        if s.fitness_limit.is_some_and(|l| best <= l) {
            self.stop = Some(StopReason::FitnessLimit);
        } else if g >= s.generation_limit(self.dim()) {
            self.stop = Some(StopReason::MaxGenerations);
        } else if s
            .max_evaluations
            .is_some_and(|m| self.evaluations + (s.population - s.elites()) as u64 > m)
        {
            self.stop = Some(StopReason::MaxEvaluations);
        } else if g >= s.stall_generations {
            let w = s.stall_generations as usize;
            let h = &self.best_history;
            let (old, new) = (h[h.len() - w], h[h.len() - 1]);
            let scale = match s.stall_test {
                StallTest::Matlab => new.abs().max(1.0),
                StallTest::Relative => new.abs().max(f64::MIN_POSITIVE),
            };
            if (old - new).abs() / (w as f64 * scale) <= s.function_tolerance {
                self.stop = Some(StopReason::Stall);
            }
        }
    }
}

/// Stochastic-uniform selection: `n` parents at equal steps `1/n` from one random start along
/// the cumulative expectations (which sum to `n`).
fn stochastic_uniform(expectation: &[f64], n: usize, rng: &mut ChaCha8Rng) -> Vec<usize> {
    let mut wheel = Vec::with_capacity(expectation.len());
    let mut acc = 0.0;
    for e in expectation {
        acc += e;
        wheel.push(acc / n as f64);
    }
    let step = 1.0 / n as f64;
    let mut position = rng.random::<f64>() * step;
    let mut lowest = 0;
    let mut parents = Vec::with_capacity(n);
    for _ in 0..n {
        while lowest + 1 < wheel.len() && position >= wheel[lowest] {
            lowest += 1;
        }
        parents.push(lowest);
        position += step;
    }
    parents
}

/// Fisher–Yates shuffle.
fn shuffle<T>(v: &mut [T], rng: &mut ChaCha8Rng) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

/// `objective` on `xs`, each distinct vector once (the GA repeats individuals).
fn evaluate_unique(objective: &dyn Objective, xs: &[Vec<f64>]) -> Vec<f64> {
    use std::collections::HashMap;
    let mut index: HashMap<Vec<u64>, usize> = HashMap::new();
    let mut unique: Vec<Vec<f64>> = Vec::new();
    let slot: Vec<usize> = xs
        .iter()
        .map(|x| {
            let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
            *index.entry(key).or_insert_with(|| {
                unique.push(x.clone());
                unique.len() - 1
            })
        })
        .collect();
    let f = objective.evaluate(&unique);
    slot.iter().map(|&i| f[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::optim::FnObjective;

    #[test]
    fn stochastic_uniform_follows_the_expectations() {
        let mut rng = stream_rng(1, 0);
        let e = [3.0, 0.5, 0.5, 2.0];
        let p = stochastic_uniform(&e, 6, &mut rng);
        let count = |i| p.iter().filter(|&&j| j == i).count();
        assert_eq!(p.len(), 6);
        assert_eq!(count(0), 3);
        assert_eq!(count(3), 2);
        assert_eq!(count(1) + count(2), 1);
    }

    #[test]
    fn matlab_defaults_for_19_variables() {
        let s = GaSettings::matlab(19);
        assert_eq!((s.population, s.elites()), (200, 10));
        assert_eq!(s.generation_limit(19), 1900);
        let pop = s.population;
        let n_xover = (s.crossover_fraction * (pop - s.elites()) as f64).round() as usize;
        assert_eq!((n_xover, pop - s.elites() - n_xover), (152, 38));
        assert_eq!(GaSettings::matlab(5).population, 50);
    }

    #[test]
    fn stall_test_stops_a_flat_objective() {
        let obj = FnObjective {
            dim: 3,
            f: |_: &[f64]| 1.0,
        };
        let mut s = GaSettings::matlab(3);
        s.population = 20;
        s.stall_generations = 5;
        let mut ga = Ga::new(s, Bounds::unbounded(3), 1, 0);
        while ga.stop.is_none() {
            ga.step(&obj);
        }
        assert_eq!(ga.stop, Some(StopReason::Stall));
        assert_eq!(ga.generation, 5);
    }
}
