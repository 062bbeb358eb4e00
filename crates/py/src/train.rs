//! `impadm.train`: a training configuration through the core's optimisers and batched fitness
//! (the CLI's `impadm train` without its folder, checkpoint and plots; the returned network is
//! chosen by `impadm_scenario::train::chosen`, as the CLI chooses it).

use crate::ScenarioError;
use crate::input;
use impadm::train::optim::{GenerationStats, Observer, Stage, Trainer, run};
use impadm::train::{BatchFitness, Candidate, PlantTemplate};
use impadm_scenario::PlantKind;
use impadm_scenario::train::check_train_str;
use impadm_scenario::train::chosen::choose;
use impadm_scenario::weights::{Bounds, Provenance, WeightsFile};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::ops::ControlFlow;

/// The log (one entry per generation) and the Python side's requests.
struct Log<'a> {
    rows: Vec<GenerationStats>,
    progress: Option<Py<PyAny>>,
    stop_after: Option<u64>,
    error: &'a mut Option<PyErr>,
}

impl Observer for Log<'_> {
    fn generation(&mut self, s: &GenerationStats, trainer: &Trainer) -> ControlFlow<()> {
        self.rows.push(*s);
        let limit = match &trainer.current {
            Stage::Ga(g) => g.settings.generation_limit(g.dim()),
            Stage::Cmaes(c) => c.settings.max_generations.unwrap_or(0),
        };
        // Between generations: the GIL for a moment, for Ctrl-C and the progress callback.
        let r = Python::attach(|py| -> PyResult<()> {
            py.check_signals()?;
            if let Some(cb) = &self.progress {
                cb.call1(py, (trainer.generation(), limit))?;
            }
            Ok(())
        });
        if let Err(e) = r {
            *self.error = Some(e);
            return ControlFlow::Break(());
        }
        if self.stop_after.is_some_and(|n| self.rows.len() as u64 >= n) {
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}

/// train(config, *, seed=None, stop_after=None, progress=None) -> dict
///
/// Trains the neural duty-cycle policy as `impadm train` does (the same optimiser, seed and
/// numbers: the same parameters and log on every CPU). `config` is a training configuration
/// (path, TOML text or dict; docs/TRAINING.md); `seed` replaces its seed; `stop_after` stops
/// after that many generations (then `finished` is False and the best so far is returned);
/// `progress(generation, limit)` is called after each generation (limit 0: none). Runs
/// without the GIL; Ctrl-C raises KeyboardInterrupt after the generation in progress.
///
/// Returns a dict: `plant`, `parameters` (ndarray), `F` and `R` (the returned network's
/// fitness on the training set), `finished`, `stop` (why the last stage stopped), `evaluations`,
/// `log` (per generation: `stage`, `generation`, `evaluations`, `best`, `mean`, `median`,
/// `best_so_far`, `step`, `restart`, as arrays), `validation` (the choice among the finalists,
/// or None) and `weights_json` (a weights file for the network, loadable as
/// `[controller] weights = …` or by `impadm.evaluate`).
#[pyfunction]
#[pyo3(signature = (config, *, seed=None, stop_after=None, progress=None))]
pub fn train<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    seed: Option<u64>,
    stop_after: Option<u64>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let text = input::text_of(config)?;
    let checked = check_train_str(&text.text)
        .map_err(|e| ScenarioError::new_err(format!("{}{e}", text.context())))?;
    let checked = match seed {
        Some(s) => checked.with_seed(s),
        None => checked,
    };
    let config = py
        .detach(|| checked.normalise())
        .map_err(|e| ScenarioError::new_err(format!("{}{e}", text.context())))?;
    let mut trainer = Trainer::new(config.plan.clone(), config.seed)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let fit = BatchFitness::new(config.set.clone())
        .map_err(|e| PyValueError::new_err(format!("training set: {e}")))?;
    let mut error = None;
    let mut log = Log {
        rows: Vec::new(),
        progress: progress.map(|p| p.clone().unbind()),
        stop_after,
        error: &mut error,
    };
    let finished = py.detach(|| run(&mut trainer, &fit, &mut log));
    let rows = std::mem::take(&mut log.rows);
    drop(log);
    if let Some(e) = error {
        return Err(e);
    }
    result(
        py,
        &config,
        &trainer,
        &fit,
        &rows,
        finished,
        "impadm.train (Python)",
    )
}

/// The dict `train` returns for `trainer` (after `rows` of log, `finished` or not) under
/// `config`: the network `choose` returns, its fitness on the training set by `fit`, the log
/// and the weights file (whose provenance's source is `source`). Shared with `TrainSession`.
#[allow(clippy::too_many_arguments)] // the training's independent parts
pub fn result<'py>(
    py: Python<'py>,
    config: &impadm_scenario::train::TrainConfig,
    trainer: &Trainer,
    fit: &BatchFitness,
    rows: &[GenerationStats],
    finished: bool,
    source: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let chosen = py
        .detach(|| choose(config, trainer))
        .map_err(PyValueError::new_err)?;
    let candidate = Candidate::neural(fit.set(), &chosen.parameters)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let eval = py
        .detach(|| fit.reference(&candidate))
        .map_err(|e| PyValueError::new_err(format!("evaluating the best: {e}")))?;
    let plant = match config.set.plant {
        PlantTemplate::Mass(_) => PlantKind::Mass,
        PlantTemplate::Arm(_) => PlantKind::Arm,
    };
    let stop = trainer.stop_reason().map_or("unknown", |r| r.describe());

    let d = PyDict::new(py);
    d.set_item(
        "plant",
        match plant {
            PlantKind::Mass => "mass",
            PlantKind::Arm => "arm",
        },
    )?;
    d.set_item("parameters", PyArray1::from_slice(py, &chosen.parameters))?;
    d.set_item("F", eval.fitness)?;
    d.set_item("R", PyList::new(py, &eval.rewards)?)?;
    d.set_item("finished", finished)?;
    d.set_item("stop", if finished { stop } else { "stopped early" })?;
    d.set_item("evaluations", trainer.evaluations())?;
    let l = PyDict::new(py);
    let col =
        |f: &dyn Fn(&GenerationStats) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    let int =
        |f: &dyn Fn(&GenerationStats) -> i64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    l.set_item("stage", int(&|s| i64::from(s.stage)))?;
    l.set_item("generation", int(&|s| s.generation as i64))?;
    l.set_item("evaluations", int(&|s| s.evaluations as i64))?;
    l.set_item("best", col(&|s| s.best))?;
    l.set_item("mean", col(&|s| s.mean))?;
    l.set_item("median", col(&|s| s.median))?;
    l.set_item("best_so_far", col(&|s| s.best_so_far))?;
    l.set_item("step", col(&|s| s.step))?;
    l.set_item("restart", int(&|s| i64::from(s.restart)))?;
    d.set_item("log", l)?;
    match &chosen.validation {
        Some(c) => {
            let v = PyDict::new(py);
            v.set_item("finalists", c.finalists)?;
            v.set_item("chosen_rank", c.chosen_rank)?;
            v.set_item("chosen_training_fitness", c.chosen_training_fitness)?;
            v.set_item("chosen_validation_fitness", c.chosen_validation_fitness)?;
            v.set_item(
                "best_training_candidate_validation_fitness",
                c.best_training_candidate_validation_fitness,
            )?;
            d.set_item("validation", v)?;
        }
        None => d.set_item("validation", py.None())?,
    }
    let provenance = Provenance {
        source: source.into(),
        seed: Some(trainer.seed),
        fitness: Some(eval.fitness),
        evaluations: Some(trainer.evaluations()),
        impadm_version: Some(env!("CARGO_PKG_VERSION").into()),
        ..Provenance::default()
    };
    let mut file = WeightsFile::new(plant, chosen.parameters.clone(), provenance);
    let b = trainer.bounds();
    file.bounds = Some(Bounds {
        lower: b.lower.clone(),
        upper: b.upper.clone(),
    });
    d.set_item("weights_json", file.to_json())?;
    Ok(d)
}
