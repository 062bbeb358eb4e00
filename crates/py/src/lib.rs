//! # impadm-py — impadm for Python (the native module `impadm._impadm`)
//!
//! Thin bindings over the core (`impadm`) and the scenario crate (`impadm-scenario`): no physics
//! or control is written here. The Python package `impadm` (crates/py/python/impadm) re-exports
//! this module with its docstrings; `_impadm.pyi` holds the type stubs. See docs/PYTHON.md.
//!
//! Long calls release the GIL and check for Ctrl-C between chunks of work.

// pyo3's `#[pymodule]`/`#[pyclass]`/`#[pymethods]` macros expand to `unsafe` FFI glue; the
// workspace denies `unsafe_code`, and this crate root is the one place it is allowed for the
// macros. No hand-written `unsafe` block is in this crate.
#![allow(unsafe_code)]

mod controller;
mod evaluate;
mod input;
mod session;
mod simulate;
mod stability;
mod sweep;
mod task;
mod threads;
mod train;

use pyo3::prelude::*;
use pyo3::types::PyList;

pyo3::create_exception!(
    _impadm,
    ScenarioError,
    pyo3::exceptions::PyValueError,
    "A scenario (or --set override) that does not load: the message names the run, the key and \
     the value, as the CLI's error does."
);

pyo3::create_exception!(
    _impadm,
    ControlError,
    pyo3::exceptions::PyRuntimeError,
    "A control law could not compute a command (an inverse-kinematics target out of reach, or a \
     singular Jacobian): the message names the reason, the time and the position."
);

/// resolve(scenario, set=None) -> list[dict]
///
/// The scenario's runs with every value each run uses, as `impadm simulate` writes them into
/// `scenario.resolved.toml` (each dict has the run's `name`).
///
/// `scenario` is a path (str or pathlib.Path to a .toml file), TOML text, or a dict with the
/// same keys as the TOML file; `set` is a list of overrides `"key=value"` as for
/// `impadm simulate --set` (`"runs.<name or index>.key=value"` for one run).
///
/// Raises ScenarioError (a ValueError) naming the key and the value.
#[pyfunction]
#[pyo3(signature = (scenario, set=None))]
fn resolve<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    set: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyList>> {
    let (scenario, _) = input::load(scenario, set)?;
    let list = PyList::empty(py);
    for run in &scenario.runs {
        let mut doc = run.resolved.clone();
        doc.name = Some(run.name.clone());
        let value = toml::Value::try_from(&doc)
            .map_err(|e| ScenarioError::new_err(format!("run \"{}\": {e}", run.name)))?;
        list.append(input::to_py(py, &value)?)?;
    }
    Ok(list)
}

/// The native part of the `impadm` Python package.
#[pymodule]
fn _impadm(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ControlError", py.get_type::<ControlError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(resolve, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_size, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_part, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_gather, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate_size, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate_part, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate::evaluate_gather, m)?)?;
    m.add_function(wrap_pyfunction!(stability::stability, m)?)?;
    m.add_function(wrap_pyfunction!(stability::stability_size, m)?)?;
    m.add_function(wrap_pyfunction!(stability::stability_part, m)?)?;
    m.add_function(wrap_pyfunction!(stability::stability_gather, m)?)?;
    m.add_function(wrap_pyfunction!(train::train, m)?)?;
    m.add_class::<simulate::SimResult>()?;
    m.add_class::<session::TrainSession>()?;
    m.add_class::<session::FitnessEvaluator>()?;
    m.add_class::<controller::Controller>()?;
    m.add_class::<controller::PyCommand>()?;
    m.add_class::<task::TaskController>()?;
    m.add_class::<task::TaskCommand>()?;
    Ok(())
}
