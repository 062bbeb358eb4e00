//! `impadm.evaluate`: a policy on a training set (F, R_fwd, R_bwd and every run's J), or every
//! fixed duty (`sweep=True`), as `impadm evaluate` computes them; the runs are the core's
//! (`impadm::train::simulate_run`), in parallel, interruptible between chunks of runs.

use crate::input;
use crate::simulate::Progress;
use crate::{ScenarioError, threads};
use impadm::ParamError;
use impadm::RunLabel;
use impadm::sim::Outcome;
use impadm::train::{Candidate, Evaluation, RunSpec, TrainingSet, check_set, simulate_run};
use impadm_scenario::PlantKind;
use impadm_scenario::evaluate::{fixed_sweep, sweep_duties};
use impadm_scenario::train::check_train_str;
use impadm_scenario::weights::{WeightsFile, parse_map_csv};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use std::path::PathBuf;

fn invalid(e: ParamError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn plant_name(p: PlantKind) -> &'static str {
    match p {
        PlantKind::Mass => "mass",
        PlantKind::Arm => "arm",
    }
}

/// The policy as named: a weights file, a map file, "impedance", "admittance".
enum Named {
    Weights(PathBuf, Box<WeightsFile>),
    Map(PathBuf),
    Impedance,
    Admittance,
    Duty(f64),
    Sweep,
}

fn named(policy: Option<&Bound<'_, PyAny>>, duty: Option<f64>, sweep: bool) -> PyResult<Named> {
    let given = usize::from(policy.is_some()) + usize::from(duty.is_some()) + usize::from(sweep);
    if given != 1 {
        return Err(PyValueError::new_err(
            "evaluate: name one policy: a weights file, a map CSV, \"impedance\", \
             \"admittance\", duty=N or sweep=True",
        ));
    }
    if let Some(n) = duty {
        if !(0.0..=1.0).contains(&n) {
            return Err(PyValueError::new_err(format!(
                "duty = {n}: must lie in [0, 1]"
            )));
        }
        return Ok(Named::Duty(n));
    }
    let Some(p) = policy else {
        return Ok(Named::Sweep);
    };
    let path: PathBuf = p.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "policy: expected a weights file (.json), a map (.csv), \"impedance\" or \
             \"admittance\", got {}",
            input::type_name(p)
        ))
    })?;
    Ok(match path.to_str() {
        Some("impedance") => Named::Impedance,
        Some("admittance") => Named::Admittance,
        _ => {
            let text = std::fs::read_to_string(&path).map_err(|e| {
                PyValueError::new_err(format!("policy: cannot read {}: {e}", path.display()))
            })?;
            if path.extension().is_some_and(|e| e == "csv") {
                Named::Map(path)
            } else {
                let w: WeightsFile = serde_json::from_str(&text).map_err(|e| {
                    PyValueError::new_err(format!(
                        "policy: {}: not a weights file: {e}",
                        path.display()
                    ))
                })?;
                Named::Weights(path, Box::new(w))
            }
        }
    })
}

/// Runs `jobs` (candidate index, run) in parallel chunks, the GIL released, checking Ctrl-C and
/// reporting progress between chunks. The outcomes in job order.
fn run_jobs(
    py: Python<'_>,
    set: &TrainingSet,
    candidates: &[Candidate],
    jobs: &[(usize, RunSpec)],
    threads: Option<usize>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<Outcome>> {
    for c in candidates {
        check_set(set, c).map_err(invalid)?;
    }
    let pool = threads::pool(threads)?;
    let chunk = (pool.current_num_threads() * 4).max(8);
    let mut p = Progress::new(py, progress, jobs.len());
    let mut out = Vec::with_capacity(jobs.len());
    for part in jobs.chunks(chunk) {
        let done: Vec<Result<Outcome, ParamError>> = py.detach(|| {
            pool.install(|| {
                part.par_iter()
                    .map(|(c, r)| simulate_run(set, &candidates[*c], r))
                    .collect()
            })
        });
        for o in done {
            out.push(o.map_err(invalid)?);
        }
        p.advance(part.len())?;
    }
    Ok(out)
}

fn evaluation<'py>(
    py: Python<'py>,
    set: &TrainingSet,
    e: &Evaluation,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("F", e.fitness)?;
    d.set_item("R", PyList::new(py, &e.rewards)?)?;
    for (i, s) in set.steps.iter().enumerate() {
        let key = if *s > 0.0 { "R_fwd" } else { "R_bwd" };
        if !d.contains(key)? {
            d.set_item(key, e.rewards[i])?;
        }
    }
    d.set_item("failed_runs", e.failures())?;
    Ok(d)
}

/// evaluate(policy=None, *, duty=None, sweep=False, config=None, stiffness=None, plant=None,
///          threads=None, progress=None) -> dict
///
/// A policy on a training set, as `impadm evaluate` reports it: F = max(R_fwd, R_bwd) and every
/// run's J. `policy` is a weights file (.json), a duty map (.csv), "impedance" or
/// "admittance"; or give `duty=n` (a fixed duty) or `sweep=True` (every fixed n = 0, 0.05, …, 1,
/// the best single n and the per-stiffness optimum, as `impadm evaluate --sweep`).
///
/// `config` is a training configuration (path, TOML text or dict) whose training set to use
/// (default: the thesis's set for the policy's plant: 17 stiffnesses 10…3210 N/m, steps ±0.5 m,
/// 1 s, noise seed 1); `stiffness` replaces the set's stiffnesses; `plant` ("mass" or "arm")
/// when neither the policy nor the configuration names one. `progress(done, total)` counts runs.
///
/// Returns a dict: `policy`, `plant`, `F`, `R`, `R_fwd`, `R_bwd`, `failed_runs`, and `runs`
/// (`stiffness`, `step`, `cost` (NaN where the run did not finish), `finished` as arrays,
/// `label` as a list). With sweep=True: `fixed` (`duty`, `F`, `failed_runs` arrays and `R` of
/// shape (21, steps)), `best_fixed` (`duty`, `F`, `R`) and `per_stiffness_optimal` (`F`, `R`,
/// `map` with `stiffness`, `duty`, `cost` arrays: the CLI's `<stem>.optimal.csv`).
#[pyfunction]
#[pyo3(signature = (policy=None, *, duty=None, sweep=false, config=None, stiffness=None, plant=None, threads=None, progress=None))]
#[allow(clippy::too_many_arguments)] // a Python signature of keyword arguments
pub fn evaluate<'py>(
    py: Python<'py>,
    policy: Option<&Bound<'py, PyAny>>,
    duty: Option<f64>,
    sweep: bool,
    config: Option<&Bound<'py, PyAny>>,
    stiffness: Option<Vec<f64>>,
    plant: Option<&str>,
    threads: Option<usize>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let plan = plan(py, policy, duty, sweep, config, stiffness, plant)?;
    let outcomes = run_jobs(
        py,
        &plan.set,
        &plan.candidates,
        &plan.jobs,
        threads,
        progress,
    )?;
    let runs: Vec<(Option<f64>, RunLabel)> = outcomes.iter().map(|o| (o.cost, o.label)).collect();
    report(py, &plan, &runs)
}

/// What an evaluation runs: the training set, the candidates and the runs (jobs).
struct Plan {
    set: TrainingSet,
    plant: PlantKind,
    /// The policy's name; None for `sweep=True`.
    name: Option<String>,
    candidates: Vec<Candidate>,
    jobs: Vec<(usize, RunSpec)>,
}

/// The arguments of `evaluate`, checked, as a [`Plan`].
#[allow(clippy::too_many_arguments)] // evaluate's arguments
fn plan<'py>(
    py: Python<'py>,
    policy: Option<&Bound<'py, PyAny>>,
    duty: Option<f64>,
    sweep: bool,
    config: Option<&Bound<'py, PyAny>>,
    stiffness: Option<Vec<f64>>,
    plant: Option<&str>,
) -> PyResult<Plan> {
    let named = named(policy, duty, sweep)?;
    let config = match config {
        Some(c) => {
            let text = input::text_of(c)?;
            Some(
                check_train_str(&text.text)
                    .map_err(|e| ScenarioError::new_err(format!("{}{e}", text.context())))?,
            )
        }
        None => None,
    };
    let plant_arg = match plant {
        None => None,
        Some("mass") => Some(PlantKind::Mass),
        Some("arm") => Some(PlantKind::Arm),
        Some(p) => {
            return Err(PyValueError::new_err(format!(
                "plant = {p:?}: expected \"mass\" or \"arm\""
            )));
        }
    };
    // The plant: the weights file's, else the configuration's, else `plant`, else the mass.
    let plant = match &named {
        Named::Weights(_, w) => Some(w.plant),
        _ => None,
    }
    .or(config.as_ref().map(|c| c.config().resolved.plant))
    .or(plant_arg)
    .unwrap_or(PlantKind::Mass);
    let normalise = config.as_ref().is_some_and(|c| c.normalises());
    let mut set = match config {
        Some(c) => {
            let c = c.config();
            if c.resolved.plant != plant {
                return Err(PyValueError::new_err(format!(
                    "the policy is for the {} but the configuration's plant is the {}",
                    plant_name(plant),
                    plant_name(c.resolved.plant)
                )));
            }
            c.set.clone()
        }
        None => match plant {
            PlantKind::Mass => TrainingSet::thesis_mass(),
            PlantKind::Arm => TrainingSet::thesis_arm(),
        },
    };
    if let Some(k) = stiffness {
        set.stiffness = k;
    }
    set.validate()
        .map_err(|e| PyValueError::new_err(format!("training set: {e}")))?;
    if normalise {
        set = py
            .detach(|| impadm::train::heldout::normalised(&set))
            .map_err(|e| PyValueError::new_err(format!("training_set.normalise: {e}")))?;
    }
    let (name, candidate) = match named {
        Named::Weights(p, w) => {
            let net = w
                .check(plant)
                .map_err(|e| PyValueError::new_err(format!("policy: {}: {e}", p.display())))?;
            (stem(&p), Candidate::Neural(net))
        }
        Named::Map(p) => {
            let text = std::fs::read_to_string(&p).map_err(|e| {
                PyValueError::new_err(format!("policy: cannot read {}: {e}", p.display()))
            })?;
            let map = parse_map_csv(&text)
                .map_err(|e| PyValueError::new_err(format!("policy: {}: {e}", p.display())))?;
            (stem(&p), Candidate::Map(map))
        }
        Named::Impedance => ("impedance".into(), Candidate::Impedance),
        Named::Admittance => ("admittance".into(), Candidate::Admittance),
        Named::Duty(n) => (format!("duty_{n}"), Candidate::Fixed(n)),
        Named::Sweep => {
            let duties = sweep_duties();
            let specs: Vec<RunSpec> = set.run_specs().collect();
            let jobs = (0..duties.len())
                .flat_map(|c| specs.iter().map(move |r| (c, *r)))
                .collect();
            return Ok(Plan {
                candidates: duties.iter().map(|&n| Candidate::Fixed(n)).collect(),
                set,
                plant,
                name: None,
                jobs,
            });
        }
    };
    let jobs: Vec<(usize, RunSpec)> = set.run_specs().map(|r| (0, r)).collect();
    Ok(Plan {
        set,
        plant,
        name: Some(name),
        candidates: vec![candidate],
        jobs,
    })
}

/// The dict `evaluate` returns, from each job's cost and label (in the plan's order).
fn report<'py>(
    py: Python<'py>,
    plan: &Plan,
    outcomes: &[(Option<f64>, RunLabel)],
) -> PyResult<Bound<'py, PyDict>> {
    let (set, plant) = (&plan.set, plan.plant);
    let Some(name) = &plan.name else {
        return sweep_all(py, set, plant, outcomes);
    };
    let costs: Vec<Option<f64>> = outcomes.iter().map(|o| o.0).collect();
    let e = Evaluation::from_costs(set, &costs);
    let d = evaluation(py, set, &e)?;
    d.set_item("policy", name)?;
    d.set_item("plant", plant_name(plant))?;
    let runs = PyDict::new(py);
    let specs: Vec<RunSpec> = set.run_specs().collect();
    runs.set_item(
        "stiffness",
        PyArray1::from_vec(py, specs.iter().map(|r| r.stiffness).collect()),
    )?;
    runs.set_item(
        "step",
        PyArray1::from_vec(py, specs.iter().map(|r| r.step).collect()),
    )?;
    runs.set_item(
        "cost",
        PyArray1::from_vec(
            py,
            specs
                .iter()
                .map(|r| {
                    if e.finished[r.index] {
                        e.costs[r.index]
                    } else {
                        f64::NAN
                    }
                })
                .collect(),
        ),
    )?;
    runs.set_item("finished", PyArray1::from_vec(py, e.finished.clone()))?;
    runs.set_item(
        "label",
        PyList::new(py, outcomes.iter().map(|o| o.1.as_str()))?,
    )?;
    d.set_item("runs", runs)?;
    Ok(d)
}

/// The policy's name: the file's stem, or its folder's name for a `weights.json` (as the CLI
/// names its report).
fn stem(p: &std::path::Path) -> String {
    let s = p
        .file_stem()
        .map_or_else(|| "policy".into(), |s| s.to_string_lossy().into_owned());
    if s == "weights"
        && let Some(dir) = p.parent().and_then(|d| d.file_name())
    {
        return dir.to_string_lossy().into_owned();
    }
    s
}

/// `sweep=True`: every fixed duty of the 0.05 grid, from each run's cost.
fn sweep_all<'py>(
    py: Python<'py>,
    set: &TrainingSet,
    plant: PlantKind,
    runs: &[(Option<f64>, RunLabel)],
) -> PyResult<Bound<'py, PyDict>> {
    let duties = sweep_duties();
    let per = set.run_specs().count();
    let evals: Vec<Evaluation> = runs
        .chunks(per)
        .map(|o| Evaluation::from_costs(set, &o.iter().map(|o| o.0).collect::<Vec<_>>()))
        .collect();
    let s = fixed_sweep(set, duties, evals);
    let d = PyDict::new(py);
    d.set_item("policy", "sweep")?;
    d.set_item("plant", plant_name(plant))?;
    let fixed = PyDict::new(py);
    fixed.set_item("duty", PyArray1::from_slice(py, &s.duties))?;
    fixed.set_item(
        "F",
        PyArray1::from_vec(py, s.evals.iter().map(|e| e.fitness).collect()),
    )?;
    let r: Vec<Vec<f64>> = s.evals.iter().map(|e| e.rewards.clone()).collect();
    fixed.set_item(
        "R",
        PyArray2::from_vec2(py, &r).map_err(|e| PyValueError::new_err(e.to_string()))?,
    )?;
    fixed.set_item(
        "failed_runs",
        PyArray1::from_vec(py, s.evals.iter().map(|e| e.failures() as i64).collect()),
    )?;
    d.set_item("fixed", fixed)?;
    let best = &s.evals[s.best];
    let b = PyDict::new(py);
    b.set_item("duty", s.duties[s.best])?;
    b.set_item("F", best.fitness)?;
    b.set_item("R", PyList::new(py, &best.rewards)?)?;
    d.set_item("best_fixed", b)?;
    let o = PyDict::new(py);
    o.set_item("F", s.optimal.fitness)?;
    o.set_item("R", PyList::new(py, &s.optimal.rewards)?)?;
    let m = PyDict::new(py);
    m.set_item(
        "stiffness",
        PyArray1::from_vec(py, s.map.iter().map(|r| r.0).collect()),
    )?;
    m.set_item(
        "duty",
        PyArray1::from_vec(py, s.map.iter().map(|r| r.1).collect()),
    )?;
    m.set_item(
        "cost",
        PyArray1::from_vec(py, s.map.iter().map(|r| r.2).collect()),
    )?;
    o.set_item("map", m)?;
    d.set_item("per_stiffness_optimal", o)?;
    Ok(d)
}

/// evaluate_size(policy=None, *, duty=None, sweep=False, config=None, stiffness=None,
///               plant=None) -> int
///
/// The number of runs `evaluate` with these arguments simulates (one per training-set run, ×21
/// duties for sweep=True), after checking them: the first step of an evaluation split with
/// `evaluate_part` and `evaluate_gather`.
#[pyfunction]
#[pyo3(signature = (policy=None, *, duty=None, sweep=false, config=None, stiffness=None, plant=None))]
#[allow(clippy::too_many_arguments)] // a Python signature of keyword arguments
pub fn evaluate_size<'py>(
    py: Python<'py>,
    policy: Option<&Bound<'py, PyAny>>,
    duty: Option<f64>,
    sweep: bool,
    config: Option<&Bound<'py, PyAny>>,
    stiffness: Option<Vec<f64>>,
    plant: Option<&str>,
) -> PyResult<usize> {
    Ok(plan(py, policy, duty, sweep, config, stiffness, plant)?
        .jobs
        .len())
}

/// evaluate_part(start, stop, policy=None, *, duty=None, sweep=False, config=None,
///               stiffness=None, plant=None, threads=None) -> list
///
/// Runs `start` … `stop - 1` (0-based, `evaluate`'s order) of the runs `evaluate` with these
/// arguments simulates; per run `(cost, label)` (cost None where it did not finish). Each run
/// depends only on itself, so any split gathers (`evaluate_gather`) into `evaluate`'s result.
#[pyfunction]
#[pyo3(signature = (start, stop, policy=None, *, duty=None, sweep=false, config=None, stiffness=None, plant=None, threads=None))]
#[allow(clippy::too_many_arguments)] // a Python signature of keyword arguments
pub fn evaluate_part<'py>(
    py: Python<'py>,
    start: usize,
    stop: usize,
    policy: Option<&Bound<'py, PyAny>>,
    duty: Option<f64>,
    sweep: bool,
    config: Option<&Bound<'py, PyAny>>,
    stiffness: Option<Vec<f64>>,
    plant: Option<&str>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let plan = plan(py, policy, duty, sweep, config, stiffness, plant)?;
    let n = plan.jobs.len();
    if start >= stop || stop > n {
        return Err(PyValueError::new_err(format!(
            "start = {start}, stop = {stop}: must satisfy 0 <= start < stop <= {n} (the runs)"
        )));
    }
    let outcomes = run_jobs(
        py,
        &plan.set,
        &plan.candidates,
        &plan.jobs[start..stop],
        threads,
        None,
    )?;
    let out = PyList::empty(py);
    for o in &outcomes {
        out.append((o.cost, o.label.as_str()))?;
    }
    Ok(out)
}

/// evaluate_gather(runs, policy=None, *, duty=None, sweep=False, config=None, stiffness=None,
///                 plant=None) -> dict
///
/// Every run's `(cost, label)` (`evaluate_part`'s lists, concatenated in order) into the dict
/// `evaluate` with these arguments returns.
#[pyfunction]
#[pyo3(signature = (runs, policy=None, *, duty=None, sweep=false, config=None, stiffness=None, plant=None))]
#[allow(clippy::too_many_arguments)] // a Python signature of keyword arguments
pub fn evaluate_gather<'py>(
    py: Python<'py>,
    runs: &Bound<'py, PyAny>,
    policy: Option<&Bound<'py, PyAny>>,
    duty: Option<f64>,
    sweep: bool,
    config: Option<&Bound<'py, PyAny>>,
    stiffness: Option<Vec<f64>>,
    plant: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let plan = plan(py, policy, duty, sweep, config, stiffness, plant)?;
    let given: Vec<(Option<f64>, String)> = runs.extract().map_err(|_| {
        PyTypeError::new_err("runs: expected evaluate_part's lists of (cost, label)")
    })?;
    if given.len() != plan.jobs.len() {
        return Err(PyValueError::new_err(format!(
            "runs: {} runs given, the evaluation has {}",
            given.len(),
            plan.jobs.len()
        )));
    }
    let runs = given
        .into_iter()
        .enumerate()
        .map(|(i, (c, l))| {
            let label = impadm_scenario::sweep::parse_label(&l).ok_or_else(|| {
                PyValueError::new_err(format!("runs[{i}]: label = {l:?}: not a run label"))
            })?;
            Ok((c, label))
        })
        .collect::<PyResult<Vec<_>>>()?;
    report(py, &plan, &runs)
}
