//! The training schedule: one optimiser within the starting bounds, then optionally the thesis's
//! refinement (§5.2.4, fig 5.9): bounds narrowed around the best solution (as table 5.3 narrows
//! table 5.1 around table 5.2) and a second run, typically with a smaller population, started
//! from that solution.

use super::{Bounds, Cmaes, CmaesSettings, Ga, GaSettings, GenerationStats, Objective, StopReason};
use serde::{Deserialize, Serialize};

/// Which optimiser, with its settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // one per stage
pub enum OptimizerSettings {
    /// The genetic algorithm.
    Ga(GaSettings),
    /// CMA-ES with restarts.
    Cmaes(CmaesSettings),
}

impl OptimizerSettings {
    /// `"ga"` or `"cmaes"`.
    pub fn name(&self) -> &'static str {
        match self {
            OptimizerSettings::Ga(_) => "ga",
            OptimizerSettings::Cmaes(_) => "cmaes",
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<(), String> {
        match self {
            OptimizerSettings::Ga(s) => s.validate(),
            OptimizerSettings::Cmaes(s) => s.validate(),
        }
    }
}

/// The second stage: narrowed bounds, its own optimiser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refine {
    /// The optimiser of the second stage (e.g. the GA with a smaller population).
    pub optimizer: OptimizerSettings,
    /// The narrowed bounds are `x_i ± (relative |x_i| + absolute)` around the first stage's best,
    /// inside the starting bounds.
    pub relative: f64,
    /// See `relative`.
    pub absolute: f64,
}

/// What to run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The first stage's optimiser.
    pub optimizer: OptimizerSettings,
    /// The starting bounds.
    pub bounds: Bounds,
    /// The optional second stage.
    pub refine: Option<Refine>,
}

impl Plan {
    /// Checks bounds and settings.
    pub fn validate(&self) -> Result<(), String> {
        self.bounds.validate().map_err(|e| format!("bounds: {e}"))?;
        self.optimizer
            .validate()
            .map_err(|e| format!("optimizer: {e}"))?;
        if let Some(r) = &self.refine {
            r.optimizer
                .validate()
                .map_err(|e| format!("refine.optimizer: {e}"))?;
            for (k, v) in [("relative", r.relative), ("absolute", r.absolute)] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(format!("refine.{k} = {v} must be >= 0"));
                }
            }
            if r.relative == 0.0 && r.absolute == 0.0 {
                return Err("refine: relative and absolute are both 0 (empty bounds)".into());
            }
        }
        Ok(())
    }
}

/// A running stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // one per training
pub enum Stage {
    /// The GA.
    Ga(Ga),
    /// CMA-ES.
    Cmaes(Cmaes),
}

impl Stage {
    fn start(
        settings: &OptimizerSettings,
        bounds: Bounds,
        seed: u64,
        stage: u32,
        from: Option<&[f64]>,
    ) -> Self {
        match settings {
            OptimizerSettings::Ga(s) => {
                let mut ga = Ga::new(s.clone(), bounds, seed, stage);
                ga.initial = from.map(|x| vec![x.to_vec()]).unwrap_or_default();
                Stage::Ga(ga)
            }
            OptimizerSettings::Cmaes(s) => {
                let mut c = Cmaes::new(s.clone(), bounds, seed, stage);
                c.initial_mean = from.map(<[f64]>::to_vec);
                Stage::Cmaes(c)
            }
        }
    }

    fn stop(&self) -> Option<StopReason> {
        match self {
            Stage::Ga(g) => g.stop,
            Stage::Cmaes(c) => c.stop,
        }
    }

    fn best(&self) -> Option<(Vec<f64>, f64)> {
        match self {
            Stage::Ga(g) => g.best().map(|(x, f)| (x.to_vec(), f)),
            Stage::Cmaes(c) => c.best.clone(),
        }
    }

    fn evaluations(&self) -> u64 {
        match self {
            Stage::Ga(g) => g.evaluations,
            Stage::Cmaes(c) => c.evaluations,
        }
    }

    fn bounds(&self) -> &Bounds {
        match self {
            Stage::Ga(g) => &g.bounds,
            Stage::Cmaes(c) => &c.bounds,
        }
    }

    fn generation(&self) -> u64 {
        match self {
            Stage::Ga(g) => g.generation,
            Stage::Cmaes(c) => c.generation,
        }
    }
}

/// The result of a finished stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageResult {
    /// The optimiser (`"ga"`, `"cmaes"`).
    pub optimizer: String,
    /// The stage's bounds.
    pub bounds: Bounds,
    /// Its best point and fitness.
    pub best: Vec<f64>,
    /// Its best fitness.
    pub fitness: f64,
    /// Its evaluations.
    pub evaluations: u64,
    /// Its last generation.
    pub generations: u64,
    /// Why it stopped.
    pub stop: StopReason,
}

/// A training in progress: the plan, the finished stages and the running one. Serialisable: a
/// checkpoint is this value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trainer {
    /// What to run.
    pub plan: Plan,
    /// The master seed.
    pub seed: u64,
    /// The finished stages.
    pub done: Vec<StageResult>,
    /// The running (or last) stage.
    pub current: Stage,
}

impl Trainer {
    /// A training of `plan` with `seed`, before its first generation.
    pub fn new(plan: Plan, seed: u64) -> Result<Self, String> {
        plan.validate()?;
        let current = Stage::start(&plan.optimizer, plan.bounds.clone(), seed, 0, None);
        Ok(Self {
            plan,
            seed,
            done: Vec::new(),
            current,
        })
    }

    /// Checks a trainer read back from a checkpoint against its plan: the running stage's
    /// optimiser and settings are the plan's for that stage, and every vector has the plan's
    /// dimension and the population's size. A state that passes cannot make the optimiser
    /// index out of range or overflow (a checksum guards against accidents, not against a
    /// state edited together with its checksum).
    pub fn check_state(&self) -> Result<(), String> {
        let n = self.plan.bounds.lower.len();
        let want = match (self.done.len(), &self.plan.refine) {
            (0, _) => &self.plan.optimizer,
            (1, Some(r)) => &r.optimizer,
            (k, _) => return Err(format!("{k} finished stages: the plan has fewer")),
        };
        let dims = |what: &str, v: &[f64]| {
            if v.len() == n && v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                Err(format!("{what}: {} values (finite expected: {n})", v.len()))
            }
        };
        let check_bounds = |b: &Bounds| {
            if b.lower.len() == n && b.upper.len() == n {
                Ok(())
            } else {
                Err(format!(
                    "bounds: {} and {} values, {n} expected",
                    b.lower.len(),
                    b.upper.len()
                ))
            }
        };
        match (&self.current, want) {
            (Stage::Ga(g), OptimizerSettings::Ga(s)) => {
                if &g.settings != s {
                    return Err("the GA's settings differ from the plan's".into());
                }
                check_bounds(&g.bounds)?;
                if !(g.population.is_empty() || g.population.len() == s.population) {
                    return Err(format!(
                        "population of {} individuals, {} expected",
                        g.population.len(),
                        s.population
                    ));
                }
                if g.scores.len() != g.population.len() {
                    return Err(format!(
                        "{} scores for {} individuals",
                        g.scores.len(),
                        g.population.len()
                    ));
                }
                for x in g.population.iter().chain(&g.initial) {
                    dims("an individual", x)?;
                }
                if !(g.step_size.is_finite() && g.step_size > 0.0) {
                    return Err(format!("step_size = {}", g.step_size));
                }
            }
            (Stage::Cmaes(c), OptimizerSettings::Cmaes(s)) => {
                if &c.settings != s {
                    return Err("the CMA-ES settings differ from the plan's".into());
                }
                check_bounds(&c.bounds)?;
                if c.started {
                    dims("the mean", &c.mean)?;
                    dims("the evolution path p_c", &c.pc)?;
                    dims("the evolution path p_σ", &c.ps)?;
                    if c.cov.len() != n * n || !c.cov.iter().all(|x| x.is_finite()) {
                        return Err(format!(
                            "covariance of {} values, {} expected",
                            c.cov.len(),
                            n * n
                        ));
                    }
                    if !(c.sigma.is_finite() && c.sigma > 0.0) {
                        return Err(format!("sigma = {}", c.sigma));
                    }
                }
                if let Some(m) = &c.initial_mean {
                    dims("the initial mean", m)?;
                }
            }
            _ => return Err("the running stage's optimiser is not the plan's".into()),
        }
        Ok(())
    }

    /// The running stage's index.
    pub fn stage(&self) -> u32 {
        self.done.len() as u32
    }

    /// Whether every stage has stopped.
    pub fn finished(&self) -> bool {
        self.current.stop().is_some()
    }

    /// Why the last stage stopped, once it has.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.current.stop()
    }

    /// The bounds of the running stage.
    pub fn bounds(&self) -> &Bounds {
        self.current.bounds()
    }

    /// Evaluations over all stages.
    pub fn evaluations(&self) -> u64 {
        self.done.iter().map(|s| s.evaluations).sum::<u64>() + self.current.evaluations()
    }

    /// Generations of the running stage.
    pub fn generation(&self) -> u64 {
        self.current.generation()
    }

    /// The best point and fitness over all stages.
    pub fn best(&self) -> Option<(Vec<f64>, f64)> {
        let mut best = self.current.best();
        for s in &self.done {
            if best.as_ref().is_none_or(|b| s.fitness < b.1) {
                best = Some((s.best.clone(), s.fitness));
            }
        }
        best
    }

    /// Up to `k` candidates for a final selection (e.g. on a validation set), best training
    /// fitness first, each distinct: the best of every finished stage, then the running
    /// stage's population by rank (GA), or its best and its mean (CMA-ES).
    pub fn finalists(&self, k: usize) -> Vec<(Vec<f64>, f64)> {
        let mut all: Vec<(Vec<f64>, f64)> = Vec::new();
        match &self.current {
            Stage::Ga(g) => {
                for i in super::ranking(&g.scores) {
                    all.push((g.population[i].clone(), g.scores[i]));
                }
            }
            Stage::Cmaes(c) => {
                if let Some(b) = &c.best {
                    all.push(b.clone());
                }
                all.push((c.mean.clone(), f64::INFINITY));
            }
        }
        for s in &self.done {
            all.push((s.best.clone(), s.fitness));
        }
        all.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut out: Vec<(Vec<f64>, f64)> = Vec::new();
        for c in all {
            if out.len() == k {
                break;
            }
            if !out.iter().any(|o| o.0 == c.0) {
                out.push(c);
            }
        }
        out
    }

    /// Runs one generation; when a stage stops and a refinement follows, the next call begins it.
    ///
    /// # Panics
    /// If called after the training finished.
    pub fn step(&mut self, objective: &dyn Objective) -> GenerationStats {
        assert!(!self.finished(), "the training has finished");
        let before: u64 = self.done.iter().map(|s| s.evaluations).sum();
        let mut stats = match &mut self.current {
            Stage::Ga(g) => g.step(objective),
            Stage::Cmaes(c) => c.step(objective),
        };
        stats.evaluations += before;
        if let Some((_, f)) = self.best() {
            stats.best_so_far = stats.best_so_far.min(f);
        }
        if let Some(stop) = self.current.stop()
            && let (0, Some(refine)) = (self.done.len(), self.plan.refine.clone())
        {
            let (best, fitness) = self.current.best().expect("a stopped stage has a best");
            self.done.push(StageResult {
                optimizer: self.plan.optimizer.name().into(),
                bounds: self.current.bounds().clone(),
                best: best.clone(),
                fitness,
                evaluations: self.current.evaluations(),
                generations: self.current.generation(),
                stop,
            });
            let bounds = self
                .plan
                .bounds
                .around(&best, refine.relative, refine.absolute);
            self.current = Stage::start(&refine.optimizer, bounds, self.seed, 1, Some(&best));
        }
        stats
    }
}
