//! `impadm.simulate`: a scenario's runs through the core's simulator, the traces as NumPy arrays.

use crate::input;
use impadm::arm::ArmPlant;
use impadm::control::{AnyController, Controller, Phase, SwitchedLaws};
use impadm::mass::MassPlant;
use impadm::plant::{Interface, Plant};
use impadm::safety::{GuardSignals, Guarded, Retarget, SafetyParams, guarded};
use impadm::sim::{Observer, Outcome, Sample, SimConfig, Simulation, Task};
use impadm_scenario::{Run, Setup};
use nalgebra::Vector2;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyList;

/// Samples simulated between two checks for Ctrl-C and progress reports.
pub const CHUNK: usize = 2000;

/// A force or effort as its components (1 for the mass, 2 for the arm).
pub trait Components: Copy {
    /// Appends the components to `out`.
    fn push_to(&self, out: &mut Vec<f64>);
}

impl Components for f64 {
    fn push_to(&self, out: &mut Vec<f64>) {
        out.push(*self);
    }
}

impl Components for Vector2<f64> {
    fn push_to(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(self.as_slice());
    }
}

/// A run's trace, one entry per controller sample `t_0 … t_N` (the CLI's trace.csv rows).
#[derive(Default)]
struct Recorder {
    t: Vec<f64>,
    position: Vec<f64>,
    reference: Vec<f64>,
    command: Vec<f64>,
    force: Vec<f64>,
    true_force: Vec<f64>,
    effort: Vec<f64>,
    duty: Vec<f64>,
    phase: Vec<i8>,
    /// The mass: `(x, ẋ)`; the arm: `(q1, q2, q̇1, q̇2)`.
    state: Vec<f64>,
}

impl<P> Observer<P> for Recorder
where
    P: Plant,
    P::State: AsRef<[f64]>,
    <P::Io as Interface>::Force: Components,
    <P::Io as Interface>::Effort: Components,
{
    fn sample(&mut self, s: &Sample<'_, P>) {
        self.t.push(s.t);
        self.position.push(s.position);
        self.reference.push(s.reference);
        self.command.push(s.command_position);
        s.measured.push_to(&mut self.force);
        s.force.push_to(&mut self.true_force);
        s.effort.push_to(&mut self.effort);
        self.duty.push(s.duty);
        self.phase.push(match s.phase {
            Phase::Impedance => 0,
            Phase::Admittance => 1,
        });
        self.state.extend_from_slice(s.state.as_ref());
    }
}

/// One run of `impadm.simulate`.
///
/// Attributes: `name`, `controller` (its label), `plant` ("mass" | "arm"), `cost` (J in m² s, or
/// None when the run diverged or failed), `label` (converged, oscillating, diverging, diverged,
/// failed), `status` ("finished", "diverged" or "failed"), `failure` (its message, or None),
/// `max_abs_error`, `final_error` (m), and the trace as float64 arrays, one entry per controller
/// sample t_0 … t_N (the columns of the CLI's trace.csv): `t` (s), `position` (x, the normal
/// displacement, m), `reference` (the ideal impedance response x_r, m), `command` (x_0, m),
/// `force` (the measured force F̃: shape (n,) for the mass, (n, 2) base-frame for the arm),
/// `true_force` (the true contact force, same shape), `effort` (the drive's force / joint
/// torques at t_k: (n,) or (n, 2)), `duty`, `phase` (int8: 0 impedance, 1 admittance), and
/// `state` ((n, 2): x, ẋ for the mass; (n, 4): q1, q2, q̇1, q̇2 for the arm).
#[pyclass(module = "impadm._impadm", name = "Result", frozen)]
pub struct SimResult {
    #[pyo3(get)]
    name: String,
    #[pyo3(get)]
    controller: String,
    #[pyo3(get)]
    plant: &'static str,
    #[pyo3(get)]
    cost: Option<f64>,
    #[pyo3(get)]
    label: &'static str,
    #[pyo3(get)]
    status: &'static str,
    #[pyo3(get)]
    failure: Option<String>,
    #[pyo3(get)]
    max_abs_error: f64,
    #[pyo3(get)]
    final_error: f64,
    #[pyo3(get)]
    t: Py<PyArray1<f64>>,
    #[pyo3(get)]
    position: Py<PyArray1<f64>>,
    #[pyo3(get)]
    reference: Py<PyArray1<f64>>,
    #[pyo3(get)]
    command: Py<PyArray1<f64>>,
    #[pyo3(get)]
    force: Py<PyAny>,
    #[pyo3(get)]
    true_force: Py<PyAny>,
    #[pyo3(get)]
    effort: Py<PyAny>,
    #[pyo3(get)]
    duty: Py<PyArray1<f64>>,
    #[pyo3(get)]
    phase: Py<PyArray1<i8>>,
    #[pyo3(get)]
    state: Py<PyArray2<f64>>,
}

#[pymethods]
impl SimResult {
    fn __repr__(&self) -> String {
        let cost = self
            .cost
            .map_or_else(|| "None".to_string(), |c| format!("{c:.4e}"));
        format!(
            "Result(name={:?}, cost={cost}, label={:?}, status={:?}, samples={})",
            self.name,
            self.label,
            self.status,
            Python::attach(|py| self.t.bind(py).len().unwrap_or(0))
        )
    }
}

/// An array of `n` rows of `width` (a vector for width 1).
fn columns<'py>(py: Python<'py>, v: Vec<f64>, width: usize) -> PyResult<Py<PyAny>> {
    let a = PyArray1::from_vec(py, v);
    if width == 1 {
        return Ok(a.into_any().unbind());
    }
    let n = a.len()? / width;
    Ok(a.reshape([n, width])?.into_any().unbind())
}

fn result(
    py: Python<'_>,
    run: &Run,
    outcome: Outcome,
    rec: Recorder,
    plant: &'static str,
    width: usize,
    states: usize,
) -> PyResult<SimResult> {
    let status = match outcome.fault {
        None => "finished",
        Some(impadm::Fault::Control { .. }) => "failed",
        Some(_) => "diverged",
    };
    let n = rec.t.len();
    let state = PyArray1::from_vec(py, rec.state).reshape([n, states])?;
    Ok(SimResult {
        name: run.name.clone(),
        controller: run.controller.label(),
        plant,
        cost: outcome.cost,
        label: outcome.label.as_str(),
        status,
        failure: outcome.fault.map(|f| f.to_string()),
        max_abs_error: outcome.max_abs_error,
        final_error: outcome.final_error,
        t: PyArray1::from_vec(py, rec.t).unbind(),
        position: PyArray1::from_vec(py, rec.position).unbind(),
        reference: PyArray1::from_vec(py, rec.reference).unbind(),
        command: PyArray1::from_vec(py, rec.command).unbind(),
        force: columns(py, rec.force, width)?,
        true_force: columns(py, rec.true_force, width)?,
        effort: columns(py, rec.effort, width)?,
        duty: PyArray1::from_vec(py, rec.duty).unbind(),
        phase: PyArray1::from_vec(py, rec.phase).unbind(),
        state: state.unbind(),
    })
}

/// Progress over the samples of every run, reported to `progress(done, total)` and checked for
/// Ctrl-C between chunks.
pub struct Progress<'a, 'py> {
    /// The interpreter.
    pub py: Python<'py>,
    callback: Option<&'a Bound<'py, PyAny>>,
    /// Work done.
    pub done: usize,
    /// Work in all.
    pub total: usize,
}

impl<'a, 'py> Progress<'a, 'py> {
    /// A report of `total` units to `callback`.
    pub fn new(py: Python<'py>, callback: Option<&'a Bound<'py, PyAny>>, total: usize) -> Self {
        Self {
            py,
            callback,
            done: 0,
            total,
        }
    }

    /// Adds `n` units done; raises KeyboardInterrupt on Ctrl-C and whatever the callback raises.
    pub fn advance(&mut self, n: usize) -> PyResult<()> {
        self.done += n;
        self.py.check_signals()?;
        if let Some(cb) = self.callback {
            cb.call1((self.done, self.total))?;
        }
        Ok(())
    }
}

/// Runs the simulator sample by sample with the GIL released, in chunks of [`CHUNK`] samples,
/// with the run's controller inside the safety layer when its `[safety]` turns a guard on (as
/// the CLI's `simulate` does).
#[allow(clippy::too_many_arguments)] // the pieces of one run, passed once
fn run_chunked<P, L>(
    plant: &P,
    laws: L,
    run: &Run,
    sim: &SimConfig,
    task: &Task,
    inputs: &str,
    safety: &SafetyParams,
    progress: &mut Progress<'_, '_>,
) -> PyResult<(Outcome, Recorder)>
where
    P: Plant,
    P::State: AsRef<[f64]>,
    P::Io: GuardSignals,
    <P::Io as Interface>::Force: Components,
    <P::Io as Interface>::Effort: Components,
    L: SwitchedLaws<P::Io> + Retarget + Clone,
    for<'s> Simulation<'s, P, AnyController<L, P::Io>>: Send,
    for<'s> Simulation<'s, P, Guarded<L, P::Io, AnyController<L, P::Io>>>: Send,
{
    let invalid =
        |e: impadm::ParamError| crate::ScenarioError::new_err(format!("run \"{}\": {e}", run.name));
    if safety.is_off() {
        let mut c =
            AnyController::new(laws, &run.controller, &sim.timing, inputs).map_err(invalid)?;
        step_chunked(plant, &mut c, sim, task, progress)
    } else {
        let mut c = guarded(laws, &run.controller, &sim.timing, inputs, safety).map_err(invalid)?;
        step_chunked(plant, &mut c, sim, task, progress)
    }
}

/// The simulation of `controller`, in chunks without the GIL.
fn step_chunked<P, C>(
    plant: &P,
    controller: &mut C,
    sim: &SimConfig,
    task: &Task,
    progress: &mut Progress<'_, '_>,
) -> PyResult<(Outcome, Recorder)>
where
    P: Plant,
    P::State: AsRef<[f64]>,
    <P::Io as Interface>::Force: Components,
    <P::Io as Interface>::Effort: Components,
    C: Controller<P::Io>,
    for<'s> Simulation<'s, P, C>: Send,
{
    let mut rec = Recorder::default();
    let mut simulation = Simulation::new(plant, controller, task, sim);
    while !simulation.is_done() {
        let steps = progress.py.detach(|| {
            let mut k = 0;
            while k < CHUNK && !simulation.is_done() {
                simulation.step(&mut rec);
                k += 1;
            }
            k
        });
        progress.advance(steps)?;
    }
    Ok((simulation.outcome(), rec))
}

/// Simulates one run.
pub fn simulate_run(
    py: Python<'_>,
    run: &Run,
    progress: &mut Progress<'_, '_>,
) -> PyResult<SimResult> {
    let invalid =
        |e: impadm::ParamError| crate::ScenarioError::new_err(format!("run \"{}\": {e}", run.name));
    match &run.setup {
        Setup::Mass(s) => {
            s.validate().map_err(invalid)?;
            let plant: MassPlant = s.plant();
            let (o, rec) = run_chunked::<MassPlant, _>(
                &plant,
                s.laws(),
                run,
                &s.sim,
                &s.task(),
                impadm::mass::POLICY_INPUTS,
                &s.safety,
                progress,
            )?;
            result(py, run, o, rec, "mass", 1, 2)
        }
        Setup::Arm(s) => {
            s.validate().map_err(invalid)?;
            let plant: ArmPlant = s.plant();
            let (o, rec) = run_chunked::<ArmPlant, _>(
                &plant,
                s.laws(),
                run,
                &s.sim,
                &s.task(),
                impadm::arm::POLICY_INPUTS,
                &s.safety,
                progress,
            )?;
            result(py, run, o, rec, "arm", 2, 4)
        }
    }
}

/// The samples of a run (`t_0 … t_N`).
pub fn samples_of(run: &Run) -> usize {
    match &run.setup {
        Setup::Mass(s) => s.sim.samples + 1,
        Setup::Arm(s) => s.sim.samples + 1,
    }
}

/// simulate(scenario, run=None, *, set=None, progress=None) -> list[Result] | Result
///
/// Simulates the scenario's runs as `impadm simulate` does (the same numbers as its trace.csv
/// and summary.json). With `run` (a run's name or index) only that run, returned as one Result.
///
/// `scenario` is a path, TOML text or a dict (see `resolve`); `set` a list of `"key=value"`
/// overrides; `progress` a callable `progress(done, total)` called with the samples simulated
/// so far. The simulation runs without the GIL; Ctrl-C raises KeyboardInterrupt.
#[pyfunction]
#[pyo3(signature = (scenario, run=None, *, set=None, progress=None))]
pub fn simulate<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    run: Option<&Bound<'py, PyAny>>,
    set: Option<Vec<String>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (scenario, _) = input::load(scenario, set)?;
    if let Some(r) = run {
        let i = input::run_index(&scenario, r)?;
        let run = &scenario.runs[i];
        let mut p = Progress::new(py, progress, samples_of(run));
        let r = simulate_run(py, run, &mut p)?;
        return Ok(Bound::new(py, r)?.into_any());
    }
    let total = scenario.runs.iter().map(samples_of).sum();
    let mut p = Progress::new(py, progress, total);
    let list = PyList::empty(py);
    for run in &scenario.runs {
        list.append(Bound::new(py, simulate_run(py, run, &mut p)?)?)?;
    }
    Ok(list.into_any())
}
