//! Training configurations (`impadm train`, `impadm evaluate --config`): the training set, the
//! bounds, the optimiser and the optional refinement stage, as strict TOML.
//!
//! ```toml
//! title = "1-DOF, thesis table 5.1"
//! plant = "mass"
//! seed = 1
//! [training_set]            # defaults: 17 stiffnesses 10…3210 N/m, steps ±0.5 m, 1 s
//! stiffness = { from = 10, to = 3210, step = 200 }
//! [bounds]                  # per input of every hidden neuron; blank (absent) = unbounded
//! hidden_lower = [-1500, -100, -10]
//! hidden_upper = [1500, 100, 10]
//! [optimizer]               # defaults: MATLAB ga
//! kind = "ga"
//! ```
//!
//! Every key is documented in `docs/TRAINING.md`. Unknown keys, wrong types and invalid values
//! are errors naming the key and the value.

pub mod chosen;

use crate::doc::PlantKind;
use crate::error::ScenarioError;
use impadm::arm::ArmSetup;
use impadm::mass::MassSetup;
use impadm::policy::HIDDEN;
use impadm::train::optim::{
    Bounds, CmaesSettings, GaSettings, MutationKind, OptimizerSettings, Plan, Refine, StallTest,
};
use impadm::train::{PlantTemplate, TrainingSet};
use serde::{Deserialize, Serialize};

/// A training configuration file.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TrainDoc {
    /// Title (logs, plots).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// Free text.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// `"mass"` (19 parameters) or `"arm"` (31).
    #[serde(default)]
    pub plant: PlantKind,
    /// The optimiser's master seed (`--seed` overrides it). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The runs the fitness sums over.
    #[serde(default)]
    pub training_set: TrainingSetDoc,
    /// The parameters' bounds.
    #[serde(default)]
    pub bounds: BoundsDoc,
    /// The first stage's optimiser.
    #[serde(default)]
    pub optimizer: OptimizerDoc,
    /// The thesis's second stage (fig 5.9), if wanted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub refine: Option<RefineDoc>,
    /// Selection of the returned network on fresh noise (and, if given, other stiffnesses).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation: Option<ValidationDoc>,
}

/// `[validation]`: at the end of the training, the best distinct networks of the final
/// population (and each stage's best) are scored on this set, and the one with the lowest `F`
/// there is returned.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ValidationDoc {
    /// The validation runs' noise seed; must differ from `training_set.noise_seed`. Default 101.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_seed: Option<u64>,
    /// Noise draws per (stiffness, step). Default 4.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub draws: Option<usize>,
    /// Stiffnesses (N/m). Default: the training set's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<StiffnessListDoc>,
    /// How many of the final population's best distinct networks are scored. Default 20.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub finalists: Option<usize>,
}

/// The resolved `[validation]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// The validation set (the training set's plant and steps, its own seed, draws and
    /// stiffnesses, normalised like the training set).
    pub set: TrainingSet,
    /// Networks scored.
    pub finalists: usize,
}

/// `[training_set]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingSetDoc {
    /// Stiffnesses (N/m): a list, or `{ from, to, step }`. Default 10 to 3210 by 200.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<StiffnessListDoc>,
    /// Step heights (m). Default `[0.5, -0.5]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub steps: Option<Vec<f64>>,
    /// Simulated time per run (s). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// A second step in every run, `{ at = s, to = m }`: the command moves from the run's step
    /// to `to` at `at` (thesis fig 5.4's double step). Default none (one step per run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub second_step: Option<SecondStepDoc>,
    /// Seed of the runs' force noise (run `j` uses stream `j`). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_seed: Option<u64>,
    /// Independent noise draws per (stiffness, step); each reward is their mean. Default 1 (the
    /// thesis's single fixed draw).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub draws: Option<usize>,
    /// Divide each (stiffness, step) pair's cost by its best fixed duty's (0.05 grid, averaged
    /// over the draws), so `F` sums ratios to the per-stiffness optimum. Default false (the
    /// thesis's plain sum).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normalise: Option<bool>,
    /// Cost of a run that diverges (m² s). Default 100.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub penalty: Option<f64>,
    /// Force-sensor delay (s). Default 0.002.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub delay: Option<f64>,
    /// Force noise σ (N). Default 1.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<f64>,
    /// Normal displacement beyond which a run diverged (m). Default 10.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub divergence_bound: Option<f64>,
}

/// `[training_set] second_step`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SecondStepDoc {
    /// When (s).
    pub at: f64,
    /// To which level (m).
    pub to: f64,
}

/// Stiffnesses as a list or a range.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(
    untagged,
    expecting = "a list of stiffnesses (N/m) or a table { from = …, to = …, step = … }"
)]
pub enum StiffnessListDoc {
    /// The values.
    List(Vec<f64>),
    /// `from, from + step, …` up to `to` (inclusive, to rounding).
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Increment (> 0).
        step: f64,
    },
}

/// `[bounds]`: either full vectors (`lower`, `upper`, one value per parameter in the network's
/// order, `-inf`/`inf` for none) or per-input bounds of every hidden neuron's weights
/// (`hidden_lower`, `hidden_upper`, as thesis tables 5.1 and 5.4 give them), the rest unbounded.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BoundsDoc {
    /// Lower bound per parameter (`-inf`: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lower: Option<Vec<f64>>,
    /// Upper bound per parameter (`inf`: none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upper: Option<Vec<f64>>,
    /// Lower bound per input, for the input weights of every hidden neuron.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hidden_lower: Option<Vec<f64>>,
    /// Upper bound per input, for the input weights of every hidden neuron.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hidden_upper: Option<Vec<f64>>,
    /// Range of the initial draw of unbounded parameters. Default `[-10, 10]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub init: Option<[f64; 2]>,
}

/// Which optimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OptimizerKind {
    /// The genetic algorithm (MATLAB `ga` semantics).
    #[default]
    Ga,
    /// CMA-ES with restarts.
    Cmaes,
}

/// `[optimizer]` (and `[refine.optimizer]`): the GA's or CMA-ES's settings; keys of the other
/// optimiser are errors.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OptimizerDoc {
    /// `"ga"` or `"cmaes"`. Default `"ga"`.
    #[serde(default)]
    pub kind: OptimizerKind,
    /// GA: `PopulationSize` (default 200, 50 up to 5 variables); CMA-ES: λ of the first run
    /// (default `4 + ⌊3 ln n⌋`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub population: Option<usize>,
    /// Evaluation budget.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_evaluations: Option<u64>,
    /// Generation limit (GA default `100 · nvars`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_generations: Option<u64>,
    /// Stop at a fitness at or below this.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fitness_limit: Option<f64>,
    /// GA: `EliteCount` (default `ceil(0.05 · population)`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub elite_count: Option<usize>,
    /// GA: `CrossoverFraction` (default 0.8).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crossover_fraction: Option<f64>,
    /// GA: `"auto"` (default), `"gaussian"`, `"adaptive_feasible"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mutation: Option<MutationKind>,
    /// GA: Gaussian mutation's scale (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gaussian_scale: Option<f64>,
    /// GA: Gaussian mutation's shrink (default 1).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gaussian_shrink: Option<f64>,
    /// GA: `MaxStallGenerations` (default 50).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stall_generations: Option<u64>,
    /// GA: `FunctionTolerance` (default 1e-6).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub function_tolerance: Option<f64>,
    /// GA: `"matlab"` (default, divides by `max(1, |f|)`) or `"relative"`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stall_test: Option<StallTest>,
    /// CMA-ES: initial step in units of each parameter's range (default 0.3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma0: Option<f64>,
    /// CMA-ES: restarts after the first run (default 9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_restarts: Option<u32>,
    /// CMA-ES: λ factor per restart (default 2, IPOP).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub population_growth: Option<f64>,
    /// CMA-ES: relative flatness that triggers a restart (default 1e-12).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tol_fun: Option<f64>,
    /// CMA-ES: step collapse that triggers a restart (default 1e-12).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tol_x: Option<f64>,
}

/// `[refine]`: the second stage.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RefineDoc {
    /// Bounds `x ± (relative |x| + absolute)` around the first stage's best. Default 0.15.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relative: Option<f64>,
    /// See `relative`. Default 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub absolute: Option<f64>,
    /// The second stage's optimiser (default: the GA with population 100).
    #[serde(default)]
    pub optimizer: OptimizerDoc,
}

/// A loaded training configuration, every default resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainConfig {
    /// The title.
    pub title: Option<String>,
    /// The training set.
    pub set: TrainingSet,
    /// The stages.
    pub plan: Plan,
    /// The master seed.
    pub seed: u64,
    /// The validation set, if any.
    pub validation: Option<Validation>,
    /// The document with every value filled in (what `config.resolved.toml` holds).
    pub resolved: TrainDoc,
}

impl TrainConfig {
    /// The resolved document as TOML, loadable again.
    pub fn resolved_toml(&self) -> String {
        toml::to_string(&self.resolved).expect("a resolved training document serialises")
    }

    /// The same configuration with another seed.
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self.resolved.seed = Some(seed);
        self
    }
}

fn bad(key: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError::schema("", key, message)
}

/// Loads a training configuration from TOML text: [`check_train_str`], then
/// [`CheckedTrain::normalise`] (which, with `normalise = true`, runs every fixed n).
pub fn load_train_str(text: &str) -> Result<TrainConfig, ScenarioError> {
    check_train_str(text)?.normalise()
}

/// A training configuration parsed and checked in full, whose cost scales are not computed yet:
/// with `normalise = true` they take a simulation of every fixed n on every run of the training
/// and validation sets, so a caller checks the configuration and its own limits first and then
/// calls [`Self::normalise`].
#[derive(Debug, Clone, PartialEq)]
pub struct CheckedTrain {
    config: TrainConfig,
    normalise: bool,
}

impl CheckedTrain {
    /// The configuration; its sets carry no cost scales yet.
    pub fn config(&self) -> &TrainConfig {
        &self.config
    }

    /// Whether [`Self::normalise`] runs simulations (`training_set.normalise = true`).
    pub fn normalises(&self) -> bool {
        self.normalise
    }

    /// The same configuration with another seed.
    #[must_use]
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.config = self.config.with_seed(seed);
        self
    }

    /// The configuration ready to train: with `normalise = true`, the training and validation
    /// sets' costs divided by their best fixed n's (a simulation of every n of the 0.05 grid
    /// on every run); otherwise as checked.
    pub fn normalise(self) -> Result<TrainConfig, ScenarioError> {
        let mut c = self.config;
        if self.normalise {
            if let Some(v) = &mut c.validation {
                v.set = normalise(v.set.clone(), "validation")?;
            }
            c.set = normalise(c.set, "training_set.normalise")?;
        }
        Ok(c)
    }
}

/// Parses and checks a training configuration from TOML text, every key and value, without
/// running a simulation (see [`CheckedTrain`]).
pub fn check_train_str(text: &str) -> Result<CheckedTrain, ScenarioError> {
    let value: toml::Value = text
        .parse::<toml::Table>()
        .map(toml::Value::Table)
        .map_err(|e| ScenarioError::Syntax(e.to_string()))?;
    let doc: TrainDoc =
        crate::error::deserialize_named(value).map_err(|(key, message)| bad(&key, message))?;
    let normalise = doc.training_set.normalise == Some(true);
    Ok(CheckedTrain {
        config: resolve(doc)?,
        normalise,
    })
}

fn resolve(doc: TrainDoc) -> Result<TrainConfig, ScenarioError> {
    let set = training_set(&doc)?;
    let n = set.plant.parameter_count();
    let inputs = set.plant.inputs();
    let bounds = bounds(&doc.bounds, n, inputs)?;
    let optimizer = optimizer_or(&doc.optimizer, n, "optimizer", None)?;
    let refine = match &doc.refine {
        None => None,
        Some(r) => Some(Refine {
            optimizer: optimizer_or(&r.optimizer, n, "refine.optimizer", Some(100))?,
            relative: r.relative.unwrap_or(0.15),
            absolute: r.absolute.unwrap_or(2.0),
        }),
    };
    let plan = Plan {
        optimizer,
        bounds,
        refine,
    };
    plan.validate().map_err(|e| {
        let (key, msg) = e.split_once(": ").unwrap_or(("", &e));
        bad(key, msg.to_string())
    })?;
    let seed = doc.seed.unwrap_or(1);
    let validation = match &doc.validation {
        None => None,
        Some(v) => Some(validation(v, &set)?),
    };
    let mut resolved = resolved_doc(&doc, &set, &plan, seed);
    resolved.validation = validation.as_ref().map(|v| ValidationDoc {
        noise_seed: Some(v.set.noise_seed),
        draws: Some(v.set.draws),
        stiffness: Some(StiffnessListDoc::List(v.set.stiffness.clone())),
        finalists: Some(v.finalists),
    });
    Ok(TrainConfig {
        title: doc.title.clone(),
        set,
        plan,
        seed,
        validation,
        resolved,
    })
}

fn normalise(set: TrainingSet, key: &str) -> Result<TrainingSet, ScenarioError> {
    impadm::train::heldout::normalised(&set).map_err(|e| bad(key, e.to_string()))
}

fn validation(v: &ValidationDoc, set: &TrainingSet) -> Result<Validation, ScenarioError> {
    let mut s = set.clone();
    s.noise_seed = v.noise_seed.unwrap_or(101);
    if s.noise_seed == set.noise_seed {
        return Err(bad(
            "validation.noise_seed",
            format!(
                "{} is the training set's noise seed: validation needs noise the training never saw",
                s.noise_seed
            ),
        ));
    }
    s.draws = v.draws.unwrap_or(4);
    if let Some(k) = &v.stiffness {
        s.stiffness = stiffness_list(k, "validation.stiffness")?;
    }
    s.validate().map_err(|e| {
        bad(
            &format!("validation.{}", e.field),
            format!("{} {}", e.value, e.requirement),
        )
    })?;
    let finalists = v.finalists.unwrap_or(20);
    if finalists == 0 || finalists > 1000 {
        return Err(bad(
            "validation.finalists",
            format!("{finalists}: must be 1 to 1000"),
        ));
    }
    Ok(Validation { set: s, finalists })
}

fn stiffness_list(k: &StiffnessListDoc, key: &str) -> Result<Vec<f64>, ScenarioError> {
    Ok(match k {
        StiffnessListDoc::List(v) => v.clone(),
        StiffnessListDoc::Range { from, to, step } => {
            if !(step.is_finite() && *step > 0.0) {
                return Err(bad(
                    &format!("{key}.step"),
                    format!("{step} must be a number > 0"),
                ));
            }
            if !(from.is_finite() && to.is_finite() && to >= from) {
                return Err(bad(
                    key,
                    format!("from = {from}, to = {to}: need finite values with to >= from"),
                ));
            }
            let count = ((to - from) / step + 1e-9).floor() as usize + 1;
            if count > 10_000 {
                return Err(bad(key, format!("{count} values: at most 10000")));
            }
            (0..count).map(|i| from + step * i as f64).collect()
        }
    })
}

fn training_set(doc: &TrainDoc) -> Result<TrainingSet, ScenarioError> {
    let t = &doc.training_set;
    let stiffness = match &t.stiffness {
        None => TrainingSet::thesis_stiffnesses(),
        Some(k) => stiffness_list(k, "training_set.stiffness")?,
    };
    let mut plant = match doc.plant {
        PlantKind::Mass => PlantTemplate::Mass(MassSetup::nominal(10.0)),
        PlantKind::Arm => PlantTemplate::Arm(ArmSetup::nominal(10.0)),
    };
    let sim = match &mut plant {
        PlantTemplate::Mass(s) => &mut s.sim,
        PlantTemplate::Arm(s) => &mut s.sim,
    };
    if let Some(d) = t.duration {
        sim.samples = sim
            .timing
            .samples_in(d)
            .map_err(|e| ScenarioError::Invalid {
                run: String::new(),
                error: impadm::ParamError {
                    field: "training_set.duration".into(),
                    ..e
                },
            })?;
    }
    if let Some(d) = t.delay {
        sim.sensor.delay = d;
    }
    if let Some(s) = t.noise {
        sim.sensor.noise = s;
    }
    if let Some(b) = t.divergence_bound {
        sim.divergence_bound = b;
    }
    let set = TrainingSet {
        plant,
        stiffness,
        steps: t.steps.clone().unwrap_or_else(|| vec![0.5, -0.5]),
        second_step: t
            .second_step
            .map(|s| impadm::train::SecondStep { at: s.at, to: s.to }),
        noise_seed: t.noise_seed.unwrap_or(TrainingSet::NOISE_SEED),
        draws: t.draws.unwrap_or(1),
        cost_scale: Vec::new(),
        penalty: t.penalty.unwrap_or(TrainingSet::PENALTY),
    };
    set.validate().map_err(|e| {
        let field = match e.field.as_str() {
            "sensor.delay" => "training_set.delay".to_string(),
            "sensor.noise" => "training_set.noise".to_string(),
            f if f.contains("stiffness")
                || f.starts_with("steps")
                || f.starts_with("second_step")
                || f == "penalty"
                || f == "draws" =>
            {
                format!("training_set.{f}")
            }
            f => format!("training_set ({f})"),
        };
        ScenarioError::Invalid {
            run: String::new(),
            error: impadm::ParamError { field, ..e },
        }
    })?;
    Ok(set)
}

fn bounds(doc: &BoundsDoc, n: usize, inputs: usize) -> Result<Bounds, ScenarioError> {
    let mut b = Bounds::unbounded(n);
    if let Some(init) = doc.init {
        b.init = init;
    }
    let opt = |v: f64| if v.is_infinite() { None } else { Some(v) };
    let full = doc.lower.is_some() || doc.upper.is_some();
    let hidden = doc.hidden_lower.is_some() || doc.hidden_upper.is_some();
    if full && hidden {
        return Err(bad(
            "bounds",
            "give either lower/upper (every parameter) or hidden_lower/hidden_upper (per input), not both",
        ));
    }
    for (key, v, is_lower) in [("lower", &doc.lower, true), ("upper", &doc.upper, false)] {
        if let Some(v) = v {
            if v.len() != n {
                return Err(bad(
                    &format!("bounds.{key}"),
                    format!("has {} values; the network has {n} parameters", v.len()),
                ));
            }
            for (i, x) in v.iter().enumerate() {
                if x.is_nan() {
                    return Err(bad(&format!("bounds.{key}[{i}]"), "nan is not a bound"));
                }
                let slot = if is_lower {
                    &mut b.lower[i]
                } else {
                    &mut b.upper[i]
                };
                *slot = opt(*x);
            }
        }
    }
    for (key, v, is_lower) in [
        ("hidden_lower", &doc.hidden_lower, true),
        ("hidden_upper", &doc.hidden_upper, false),
    ] {
        if let Some(v) = v {
            if v.len() != inputs {
                return Err(bad(
                    &format!("bounds.{key}"),
                    format!("has {} values; the network has {inputs} inputs", v.len()),
                ));
            }
            for k in 0..HIDDEN {
                for (i, x) in v.iter().enumerate() {
                    let slot = if is_lower {
                        &mut b.lower[k * inputs + i]
                    } else {
                        &mut b.upper[k * inputs + i]
                    };
                    *slot = opt(*x);
                }
            }
        }
    }
    b.validate().map_err(|e| bad("bounds", e))?;
    Ok(b)
}

/// The settings of `[section]`; `population` overrides the default population.
fn optimizer_or(
    doc: &OptimizerDoc,
    n: usize,
    section: &str,
    population: Option<usize>,
) -> Result<OptimizerSettings, ScenarioError> {
    let only = |key: &str, given: bool, kind: &str| {
        if given {
            Err(bad(
                &format!("{section}.{key}"),
                format!("applies only to kind = \"{kind}\""),
            ))
        } else {
            Ok(())
        }
    };
    if let Some(l) = doc.fitness_limit
        && !l.is_finite()
    {
        return Err(bad(
            &format!("{section}.fitness_limit"),
            format!(
                "{}: must be a finite number (the F at which the stage stops)",
                if l.is_nan() {
                    "nan".into()
                } else {
                    l.to_string()
                }
            ),
        ));
    }
    if doc.max_generations == Some(0) {
        return Err(bad(
            &format!("{section}.max_generations"),
            "0: must be at least 1 (a stage of no generation trains nothing)",
        ));
    }
    let s = match doc.kind {
        OptimizerKind::Ga => {
            only("sigma0", doc.sigma0.is_some(), "cmaes")?;
            only("max_restarts", doc.max_restarts.is_some(), "cmaes")?;
            only(
                "population_growth",
                doc.population_growth.is_some(),
                "cmaes",
            )?;
            only("tol_fun", doc.tol_fun.is_some(), "cmaes")?;
            only("tol_x", doc.tol_x.is_some(), "cmaes")?;
            let d = GaSettings::matlab(n);
            let mut s = GaSettings {
                population: doc.population.or(population).unwrap_or(d.population),
                elite_count: doc.elite_count,
                crossover_fraction: doc.crossover_fraction.unwrap_or(d.crossover_fraction),
                mutation: doc.mutation.unwrap_or(d.mutation),
                gaussian_scale: doc.gaussian_scale.unwrap_or(d.gaussian_scale),
                gaussian_shrink: doc.gaussian_shrink.unwrap_or(d.gaussian_shrink),
                max_generations: doc.max_generations,
                stall_generations: doc.stall_generations.unwrap_or(d.stall_generations),
                function_tolerance: doc.function_tolerance.unwrap_or(d.function_tolerance),
                stall_test: doc.stall_test.unwrap_or(d.stall_test),
                max_evaluations: doc.max_evaluations,
                fitness_limit: doc.fitness_limit,
            };
            // Resolve the derived defaults so the resolved file shows them.
            s.elite_count = Some(s.elites());
            s.max_generations = Some(s.generation_limit(n));
            OptimizerSettings::Ga(s)
        }
        OptimizerKind::Cmaes => {
            for (key, given) in [
                ("elite_count", doc.elite_count.is_some()),
                ("crossover_fraction", doc.crossover_fraction.is_some()),
                ("mutation", doc.mutation.is_some()),
                ("gaussian_scale", doc.gaussian_scale.is_some()),
                ("gaussian_shrink", doc.gaussian_shrink.is_some()),
                ("stall_generations", doc.stall_generations.is_some()),
                ("function_tolerance", doc.function_tolerance.is_some()),
                ("stall_test", doc.stall_test.is_some()),
            ] {
                only(key, given, "ga")?;
            }
            let d = CmaesSettings::default();
            let mut s = CmaesSettings {
                population: doc.population.or(population),
                sigma0: doc.sigma0.unwrap_or(d.sigma0),
                max_restarts: doc.max_restarts.unwrap_or(d.max_restarts),
                population_growth: doc.population_growth.unwrap_or(d.population_growth),
                tol_fun: doc.tol_fun.unwrap_or(d.tol_fun),
                tol_x: doc.tol_x.unwrap_or(d.tol_x),
                max_evaluations: doc.max_evaluations,
                max_generations: doc.max_generations,
                fitness_limit: doc.fitness_limit,
            };
            s.population = Some(s.lambda(n, 0));
            OptimizerSettings::Cmaes(s)
        }
    };
    s.validate().map_err(|e| {
        let (key, msg) = e
            .split_once(" = ")
            .map_or((String::new(), e.clone()), |(k, m)| {
                (k.to_string(), format!("{k} = {m}"))
            });
        bad(&format!("{section}.{key}"), msg)
    })?;
    Ok(s)
}

fn optimizer_doc(s: &OptimizerSettings) -> OptimizerDoc {
    match s {
        OptimizerSettings::Ga(g) => OptimizerDoc {
            kind: OptimizerKind::Ga,
            population: Some(g.population),
            max_evaluations: g.max_evaluations,
            max_generations: g.max_generations,
            fitness_limit: g.fitness_limit,
            elite_count: g.elite_count,
            crossover_fraction: Some(g.crossover_fraction),
            mutation: Some(g.mutation),
            gaussian_scale: Some(g.gaussian_scale),
            gaussian_shrink: Some(g.gaussian_shrink),
            stall_generations: Some(g.stall_generations),
            function_tolerance: Some(g.function_tolerance),
            stall_test: Some(g.stall_test),
            ..OptimizerDoc::default()
        },
        OptimizerSettings::Cmaes(c) => OptimizerDoc {
            kind: OptimizerKind::Cmaes,
            population: c.population,
            max_evaluations: c.max_evaluations,
            max_generations: c.max_generations,
            fitness_limit: c.fitness_limit,
            sigma0: Some(c.sigma0),
            max_restarts: Some(c.max_restarts),
            population_growth: Some(c.population_growth),
            tol_fun: Some(c.tol_fun),
            tol_x: Some(c.tol_x),
            ..OptimizerDoc::default()
        },
    }
}

fn resolved_doc(doc: &TrainDoc, set: &TrainingSet, plan: &Plan, seed: u64) -> TrainDoc {
    let sim = set.plant.sim();
    let inf = |b: &[Option<f64>], sign: f64| -> Vec<f64> {
        b.iter()
            .map(|v| v.unwrap_or(sign * f64::INFINITY))
            .collect()
    };
    TrainDoc {
        title: doc.title.clone(),
        description: doc.description.clone(),
        plant: doc.plant,
        seed: Some(seed),
        training_set: TrainingSetDoc {
            stiffness: Some(StiffnessListDoc::List(set.stiffness.clone())),
            steps: Some(set.steps.clone()),
            duration: Some(sim.samples as f64 * sim.timing.sample_period),
            second_step: set
                .second_step
                .map(|s| SecondStepDoc { at: s.at, to: s.to }),
            noise_seed: Some(set.noise_seed),
            draws: (set.draws > 1).then_some(set.draws),
            normalise: doc.training_set.normalise.filter(|n| *n),
            penalty: Some(set.penalty),
            delay: Some(sim.sensor.delay),
            noise: Some(sim.sensor.noise),
            divergence_bound: Some(sim.divergence_bound),
        },
        bounds: BoundsDoc {
            lower: Some(inf(&plan.bounds.lower, -1.0)),
            upper: Some(inf(&plan.bounds.upper, 1.0)),
            hidden_lower: None,
            hidden_upper: None,
            init: Some(plan.bounds.init),
        },
        optimizer: optimizer_doc(&plan.optimizer),
        refine: plan.refine.as_ref().map(|r| RefineDoc {
            relative: Some(r.relative),
            absolute: Some(r.absolute),
            optimizer: optimizer_doc(&r.optimizer),
        }),
        validation: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE_5_1: &str = r#"
plant = "mass"
[bounds]
hidden_lower = [-1500, -100, -10]
hidden_upper = [1500, 100, 10]
"#;

    #[test]
    fn table_5_1_loads_with_matlab_defaults_and_round_trips() {
        let c = load_train_str(TABLE_5_1).unwrap();
        assert_eq!(c.set.runs(), 34);
        assert_eq!(c.plan.bounds.lower[3], Some(-1500.0));
        assert_eq!(c.plan.bounds.upper[11], Some(10.0));
        assert_eq!(c.plan.bounds.lower[12], None);
        let OptimizerSettings::Ga(g) = &c.plan.optimizer else {
            panic!("GA expected")
        };
        assert_eq!(
            (g.population, g.elites(), g.generation_limit(19)),
            (200, 10, 1900)
        );
        let again = load_train_str(&c.resolved_toml()).unwrap();
        assert_eq!(again.plan, c.plan);
        assert_eq!(again.set, c.set);
        assert_eq!(again.seed, c.seed);
    }

    #[test]
    fn every_preset_loads() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            // configs/ also holds the stability configs (`impadm stability`).
            let stability = p
                .file_name()
                .is_some_and(|f| f.to_string_lossy().starts_with("stability_"));
            if p.extension().is_some_and(|e| e == "toml") && !stability {
                let text = std::fs::read_to_string(&p).unwrap();
                let c = load_train_str(&text).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                assert!(c.title.is_some(), "{} has no title", p.display());
                n += 1;
            }
        }
        assert!(n >= 6, "{n} presets");
    }

    fn fails(text: &str, needles: &[&str]) {
        let e = load_train_str(text).expect_err("accepted").to_string();
        for n in needles {
            assert!(e.contains(n), "{e:?} does not mention {n:?}");
        }
    }

    #[test]
    fn bad_keys_and_values_are_named() {
        fails("[optimizer]\npopulaton = 3\n", &["optimizer", "populaton"]);
        fails(
            "[optimizer]\npopulation = 1\n",
            &["optimizer.population", "1"],
        );
        fails(
            "[optimizer]\nkind = \"ga\"\nsigma0 = 0.2\n",
            &["optimizer.sigma0", "cmaes"],
        );
        fails("[optimizer]\nkind = \"pso\"\n", &["optimizer.kind", "pso"]);
        fails(
            "[bounds]\nlower = [1, 2]\n",
            &["bounds.lower", "2 values", "19"],
        );
        fails(
            "[bounds]\nhidden_lower = [1, 0, 0]\nhidden_upper = [0, 1, 1]\n",
            &["bounds", "lower[0] = 1", "upper[0] = 0"],
        );
        fails(
            "[training_set]\nstiffness = [10, -5]\n",
            &["training_set.stiffness[1]", "-5"],
        );
        fails(
            "[training_set]\nstiffness = \"soft\"\n",
            &["training_set.stiffness"],
        );
        fails(
            "[training_set]\nduration = 0.0005\n",
            &["training_set.duration"],
        );
        fails("[refine]\nrelative = -1\n", &["refine.relative", "-1"]);
    }
}
