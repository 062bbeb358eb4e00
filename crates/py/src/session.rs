//! `TrainSession` and `FitnessEvaluator`: `impadm.train` split at the fitness, for training
//! whose fitness is computed elsewhere (`impadm.ray.train`: Ray actors that keep the training
//! set loaded). The optimiser stays in the session; `ask()` hands out a generation's points,
//! `tell()` takes their fitness back and runs the generation with it. No optimiser code is
//! here: a generation is the core's `Trainer::step`, given an objective that returns the told
//! fitness, so the steps, the log and the result are those of `impadm.train` for the same seed.

use crate::ScenarioError;
use crate::input;
use crate::threads;
use crate::train::result;
use impadm::train::BatchFitness;
use impadm::train::optim::{GenerationStats, Objective, Trainer};
use impadm_scenario::train::{TrainConfig, check_train_str};
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::{Deserialize, Serialize};
use std::sync::Mutex;

/// The checkpoint's format name and version.
const FORMAT: &str = "impadm-train-session";
const VERSION: u32 = 1;

/// `TrainSession.checkpoint()`'s JSON.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Checkpoint {
    format: String,
    version: u32,
    impadm_version: String,
    /// The resolved configuration (with its seed), as `impadm train`'s checkpoint holds it.
    config: String,
    /// The log so far.
    log: Vec<GenerationStats>,
    /// The optimiser's whole state.
    trainer: Trainer,
}

/// Loads and normalises a training configuration (path, TOML text or dict), with `seed`.
fn load_config(
    py: Python<'_>,
    config: &Bound<'_, PyAny>,
    seed: Option<u64>,
) -> PyResult<TrainConfig> {
    let text = input::text_of(config)?;
    load_config_text(py, &text.text, &text.context(), seed)
}

fn load_config_text(
    py: Python<'_>,
    text: &str,
    context: &str,
    seed: Option<u64>,
) -> PyResult<TrainConfig> {
    let checked =
        check_train_str(text).map_err(|e| ScenarioError::new_err(format!("{context}{e}")))?;
    let checked = match seed {
        Some(s) => checked.with_seed(s),
        None => checked,
    };
    py.detach(|| checked.normalise())
        .map_err(|e| ScenarioError::new_err(format!("{context}{e}")))
}

/// The objective of `ask`: records the points the generation asks for (and returns a
/// placeholder fitness to a copy of the trainer that is then dropped).
struct Capture {
    dim: usize,
    xs: Mutex<Option<Vec<Vec<f64>>>>,
}

impl Objective for Capture {
    fn dim(&self) -> usize {
        self.dim
    }
    fn evaluate(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        let mut seen = self.xs.lock().expect("not poisoned");
        if seen.is_none() {
            *seen = Some(xs.to_vec());
        }
        vec![0.0; xs.len()]
    }
}

/// The objective of `tell`: the told fitness of exactly the points `ask` handed out.
struct Told<'a> {
    dim: usize,
    xs: &'a [Vec<f64>],
    fitness: &'a [f64],
    /// Set if the generation asked for other points, or asked twice.
    mismatch: std::sync::atomic::AtomicBool,
    used: std::sync::atomic::AtomicBool,
}

impl Objective for Told<'_> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn evaluate(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        use std::sync::atomic::Ordering::SeqCst;
        if self.used.swap(true, SeqCst) || xs != self.xs {
            self.mismatch.store(true, SeqCst);
            return vec![0.0; xs.len()];
        }
        self.fitness.to_vec()
    }
}

/// TrainSession(config, *, seed=None)
///
/// A training as `impadm.train(config, seed=seed)` runs it, one generation at a time, with the
/// fitness computed by the caller (for example by `FitnessEvaluator`s on a Ray cluster):
///
/// >>> s = TrainSession(config, seed=7)
/// >>> while not s.finished:
/// ...     xs = s.ask()                      # (n, dim) float64: the points to evaluate
/// ...     s.tell(evaluator.evaluate(xs))    # their F, in order
/// >>> r = s.result()                        # the dict impadm.train returns
///
/// With `FitnessEvaluator(config).evaluate` as the fitness (any split of `xs` over any number
/// of evaluators), the parameters, the log and the result equal `impadm.train`'s bit for bit.
/// `checkpoint()` is the session's state as JSON text; `TrainSession.resume(text)` continues
/// it to the same result as an uninterrupted session.
#[pyclass(module = "impadm._impadm")]
pub struct TrainSession {
    config: TrainConfig,
    trainer: Trainer,
    fit: BatchFitness,
    rows: Vec<GenerationStats>,
    /// The points `ask` handed out and `tell` has not answered.
    pending: Option<Vec<Vec<f64>>>,
}

impl TrainSession {
    fn start(config: TrainConfig, trainer: Trainer, rows: Vec<GenerationStats>) -> PyResult<Self> {
        let fit = BatchFitness::new(config.set.clone())
            .map_err(|e| PyValueError::new_err(format!("training set: {e}")))?;
        Ok(Self {
            config,
            trainer,
            fit,
            rows,
            pending: None,
        })
    }

    fn dim_of(&self) -> usize {
        self.fit.set().plant.parameter_count()
    }
}

#[pymethods]
impl TrainSession {
    #[new]
    #[pyo3(signature = (config, *, seed=None))]
    fn new(py: Python<'_>, config: &Bound<'_, PyAny>, seed: Option<u64>) -> PyResult<Self> {
        let config = load_config(py, config, seed)?;
        let trainer = Trainer::new(config.plan.clone(), config.seed)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Self::start(config, trainer, Vec::new())
    }

    /// TrainSession.resume(checkpoint) -> TrainSession
    ///
    /// The session whose `checkpoint()` text this is, to continue after the last told
    /// generation (a generation asked but not told is asked again).
    #[staticmethod]
    fn resume(py: Python<'_>, checkpoint: &str) -> PyResult<Self> {
        let cp: Checkpoint = serde_json::from_str(checkpoint).map_err(|e| {
            PyValueError::new_err(format!("checkpoint: not a TrainSession checkpoint: {e}"))
        })?;
        if cp.format != FORMAT || cp.version != VERSION {
            return Err(PyValueError::new_err(format!(
                "checkpoint: format = {:?} version {}: this impadm reads {FORMAT:?} version {VERSION}",
                cp.format, cp.version
            )));
        }
        let config = load_config_text(py, &cp.config, "checkpoint's config: ", None)?;
        if cp.trainer.plan != config.plan || cp.trainer.seed != config.seed {
            return Err(PyValueError::new_err(
                "checkpoint: trainer: its plan or seed is not its configuration's",
            ));
        }
        cp.trainer
            .check_state()
            .map_err(|e| PyValueError::new_err(format!("checkpoint: trainer: {e}")))?;
        Self::start(config, cp.trainer, cp.log)
    }

    /// The session's state as JSON text (configuration, log and optimiser), for `resume`.
    fn checkpoint(&self) -> PyResult<String> {
        let cp = Checkpoint {
            format: FORMAT.into(),
            version: VERSION,
            impadm_version: env!("CARGO_PKG_VERSION").into(),
            config: self.config.resolved_toml(),
            log: self.rows.clone(),
            trainer: self.trainer.clone(),
        };
        serde_json::to_string(&cp)
            .map_err(|e| PyRuntimeError::new_err(format!("cannot write the checkpoint: {e}")))
    }

    /// Whether the training has stopped (its stage's stopping rule, or the last stage's).
    #[getter]
    fn finished(&self) -> bool {
        self.trainer.finished()
    }

    /// The network's number of parameters (the columns of `ask()`).
    #[getter]
    fn dim(&self) -> usize {
        self.dim_of()
    }

    /// Generations told so far (this session's log rows, over all stages).
    #[getter]
    fn generations(&self) -> usize {
        self.rows.len()
    }

    /// Fitness evaluations so far.
    #[getter]
    fn evaluations(&self) -> u64 {
        self.trainer.evaluations()
    }

    /// The training set's configuration (resolved TOML), for `FitnessEvaluator`.
    #[getter]
    fn config(&self) -> String {
        self.config.resolved_toml()
    }

    /// ask() -> ndarray of shape (n, dim)
    ///
    /// The points the next generation evaluates (the same until `tell` answers them). Raises
    /// RuntimeError when the training has finished.
    fn ask<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if self.trainer.finished() {
            return Err(PyRuntimeError::new_err(
                "ask: the training has finished (see `finished`); call result()",
            ));
        }
        if self.pending.is_none() {
            let capture = Capture {
                dim: self.dim_of(),
                xs: Mutex::new(None),
            };
            let mut probe = self.trainer.clone();
            py.detach(|| {
                probe.step(&capture);
            });
            let xs = capture
                .xs
                .into_inner()
                .expect("not poisoned")
                .ok_or_else(|| PyRuntimeError::new_err("ask: the generation evaluated nothing"))?;
            self.pending = Some(xs);
        }
        let xs = self.pending.as_ref().expect("set above");
        PyArray2::from_vec2(py, xs).map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }

    /// tell(fitness) -> dict
    ///
    /// The fitness (F, finite) of each point `ask()` returned, in order: runs the generation
    /// with it and returns its log row (`stage`, `generation`, `evaluations`, `best`, `mean`,
    /// `median`, `best_so_far`, `step`, `restart`).
    fn tell<'py>(
        &mut self,
        py: Python<'py>,
        fitness: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let Some(xs) = self.pending.as_ref() else {
            return Err(PyRuntimeError::new_err(
                "tell: no points to answer: call ask() first",
            ));
        };
        let f = fitness.as_slice()?.to_vec();
        if f.len() != xs.len() {
            return Err(PyValueError::new_err(format!(
                "fitness: {} values for the {} points ask() returned",
                f.len(),
                xs.len()
            )));
        }
        if let Some((i, v)) = f.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(PyValueError::new_err(format!(
                "fitness[{i}] = {v}: must be finite"
            )));
        }
        let told = Told {
            dim: self.dim_of(),
            xs,
            fitness: &f,
            mismatch: false.into(),
            used: false.into(),
        };
        let mut next = self.trainer.clone();
        let stats = py.detach(|| next.step(&told));
        if told.mismatch.into_inner() {
            return Err(PyRuntimeError::new_err(
                "tell: the generation asked for other points than ask() returned (a session \
                 changed between ask and tell?)",
            ));
        }
        self.trainer = next;
        self.pending = None;
        self.rows.push(stats);
        let d = PyDict::new(py);
        d.set_item("stage", stats.stage)?;
        d.set_item("generation", stats.generation)?;
        d.set_item("evaluations", stats.evaluations)?;
        d.set_item("best", stats.best)?;
        d.set_item("mean", stats.mean)?;
        d.set_item("median", stats.median)?;
        d.set_item("best_so_far", stats.best_so_far)?;
        d.set_item("step", stats.step)?;
        d.set_item("restart", stats.restart)?;
        Ok(d)
    }

    /// result() -> dict
    ///
    /// The dict `impadm.train` returns, for the training so far (`finished` False if it has
    /// not stopped): the chosen network (with a `[validation]` set, scored here), its F and R
    /// on the training set, the log and the weights file.
    fn result<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        result(
            py,
            &self.config,
            &self.trainer,
            &self.fit,
            &self.rows,
            self.trainer.finished(),
            "impadm.TrainSession (Python)",
        )
    }
}

/// FitnessEvaluator(config, *, threads=None)
///
/// The training set of a training configuration (path, TOML text or dict), loaded and
/// normalised once, to evaluate `TrainSession.ask()`'s points: `evaluate(xs)` is F of each row,
/// as `impadm.train`'s optimiser sees it (each row's F depends only on the row, so any split of
/// a generation over evaluators gives the same numbers). `threads`: the worker threads of each
/// call (default all cores).
#[pyclass(module = "impadm._impadm", frozen)]
pub struct FitnessEvaluator {
    fit: BatchFitness,
    pool: rayon::ThreadPool,
}

#[pymethods]
impl FitnessEvaluator {
    #[new]
    #[pyo3(signature = (config, *, threads=None))]
    fn new(py: Python<'_>, config: &Bound<'_, PyAny>, threads: Option<usize>) -> PyResult<Self> {
        let config = load_config(py, config, None)?;
        let fit = BatchFitness::new(config.set)
            .map_err(|e| PyValueError::new_err(format!("training set: {e}")))?;
        Ok(Self {
            fit,
            pool: threads::pool(threads)?,
        })
    }

    /// The network's number of parameters (the columns `evaluate` takes).
    #[getter]
    fn dim(&self) -> usize {
        self.fit.set().plant.parameter_count()
    }

    /// evaluate(xs) -> ndarray
    ///
    /// F of each row of `xs` (shape (n, dim), float64), the GIL released.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        xs: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let dim = self.dim();
        let a = xs.as_array();
        if a.ncols() != dim {
            return Err(PyValueError::new_err(format!(
                "xs: {} columns, the network has {dim} parameters",
                a.ncols()
            )));
        }
        let rows: Vec<Vec<f64>> = a.rows().into_iter().map(|r| r.to_vec()).collect();
        let f = py.detach(|| self.pool.install(|| self.fit.fitness(&rows)));
        Ok(PyArray1::from_vec(py, f))
    }
}
