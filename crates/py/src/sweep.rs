//! `impadm.sweep`: a scenario over a grid of key values, in parallel (the CLI's `impadm sweep`
//! without its files and plots; the grid, the points and the optimum are
//! `impadm_scenario::sweep`, shared with the CLI).

use crate::input;
use crate::simulate::Progress;
use crate::{ScenarioError, threads};
use impadm_scenario::Scenario;
use impadm_scenario::sweep::{
    Axis, Grid, PointResult, check_duty_axis, run_names, run_point, stiffness_duty,
};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use rayon::prelude::*;

/// The `grid` argument as `--grid` strings: a dict `{key: values}` (values a list or array of
/// numbers or words, or a `"start:stop:step"` string), or a list of `"KEY=SPEC"` strings.
fn grid_args(grid: &Bound<'_, PyAny>) -> PyResult<Vec<String>> {
    if let Ok(d) = grid.cast::<PyDict>() {
        let mut out = Vec::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "grid: keys must be strings, got {}",
                    input::type_name(&k)
                ))
            })?;
            let spec = if let Ok(s) = v.cast::<PyString>() {
                s.extract::<String>()?
            } else {
                let v = if v.hasattr("tolist")? {
                    v.call_method0("tolist")?
                } else {
                    v.clone()
                };
                let mut items = Vec::new();
                for item in v.try_iter().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "grid[{key:?}]: expected a list of values or a \"start:stop:step\" string, got {}",
                        input::type_name(&v)
                    ))
                })? {
                    let item = item?;
                    items.push(if let Ok(s) = item.cast::<PyString>() {
                        s.extract::<String>()?
                    } else {
                        item.repr()?.extract::<String>()?
                    });
                }
                items.join(",")
            };
            out.push(format!("{key}={spec}"));
        }
        return Ok(out);
    }
    if let Ok(l) = grid.cast::<PyList>() {
        return l.iter().map(|i| i.extract::<String>()).collect();
    }
    Err(PyTypeError::new_err(format!(
        "grid: expected a dict {{key: values}} or a list of \"KEY=START:STOP:STEP\" strings, got {}",
        input::type_name(grid)
    )))
}

fn value_error(e: anyhow::Error) -> PyErr {
    ScenarioError::new_err(format!("{e:#}"))
}

/// sweep(scenario, grid, *, set=None, threads=None, progress=None) -> dict
///
/// Runs the scenario at every point of a grid of key values, in parallel (bit-identical on any
/// number of threads), as `impadm sweep` does. `grid` is a dict `{key: values}` (a list or
/// array of numbers or words, or a "start:stop:step" string, inclusive), or a list of
/// "KEY=START:STOP:STEP" / "KEY=v1,v2" strings; the first axis varies slowest. A point's cost
/// is the sum of its runs' J, inf if any run diverged.
///
/// Returns a dict: `keys` (the grid keys), `runs` (the run names), `points` (the columns of
/// points.csv: each key's values, `cost`, `stable`, `label`, `cost_<run>`, `label_<run>`;
/// numbers as float64 arrays, words as lists), and for a grid of exactly
/// environment.stiffness × controller.duty `cost_map` (`stiffness`, `duty`, and `cost` of shape
/// (duties, stiffnesses), ascending) and `optimal` (optimal.csv's `stiffness`, `duty`, `cost`
/// arrays, plus `no_stable_duty`), else None for both. `progress(done, total)` counts points.
#[pyfunction]
#[pyo3(signature = (scenario, grid, *, set=None, threads=None, progress=None))]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    grid: &Bound<'py, PyAny>,
    set: Option<Vec<String>>,
    threads: Option<usize>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let axes = grid_args(grid)?
        .iter()
        .map(|g| Axis::parse(g))
        .collect::<anyhow::Result<Vec<_>>>()
        .map_err(value_error)?;
    let grid = Grid::new(axes).map_err(value_error)?;
    let sets = input::overrides(set)?;
    for s in &sets {
        if let Some(a) = grid.axes.iter().find(|a| a.same_key(s)) {
            return Err(PyValueError::new_err(format!(
                "set {}: the key is swept by grid {}",
                s.arg, a.arg
            )));
        }
    }
    let text = input::text_of(scenario)?;
    let pool = threads::pool(threads)?;
    let points: Vec<Result<Scenario, _>> = py.detach(|| {
        pool.install(|| {
            (0..grid.len())
                .into_par_iter()
                .map(|i| {
                    let mut o = sets.clone();
                    o.extend(grid.overrides(i));
                    impadm_scenario::load_str_at(&text.text, &o, &text.base)
                })
                .collect()
        })
    });
    let points = points
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.map_err(|e| {
                ScenarioError::new_err(format!(
                    "{}at grid point {} of {} ({}): {e}",
                    text.context(),
                    i + 1,
                    grid.len(),
                    grid.describe(i)
                ))
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    check_duty_axis(&grid, &points[0]).map_err(value_error)?;
    let names = run_names(&points);

    let mut p = Progress::new(py, progress, points.len());
    let chunk = (pool.current_num_threads() * 4).max(8);
    let mut results: Vec<PointResult> = Vec::with_capacity(points.len());
    for (c, part) in points.chunks(chunk).enumerate() {
        let done: Vec<anyhow::Result<PointResult>> =
            py.detach(|| pool.install(|| part.par_iter().map(run_point).collect()));
        for (j, r) in done.into_iter().enumerate() {
            let i = c * chunk + j;
            results.push(r.map_err(|e| {
                ScenarioError::new_err(format!(
                    "{}at grid point {} ({}): {e:#}",
                    text.context(),
                    i + 1,
                    grid.describe(i)
                ))
            })?);
        }
        p.advance(part.len())?;
    }
    table(py, &grid, &names, &results)
}

/// The result dict (see [`sweep`]).
fn table<'py>(
    py: Python<'py>,
    grid: &Grid,
    names: &[String],
    results: &[PointResult],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let cols = PyDict::new(py);
    for (a, axis) in grid.axes.iter().enumerate() {
        let idx: Vec<usize> = (0..results.len()).map(|i| grid.coords(i)[a]).collect();
        match axis.numbers() {
            Some(v) => cols.set_item(
                &axis.key,
                PyArray1::from_vec(py, idx.iter().map(|&j| v[j]).collect()),
            )?,
            None => cols.set_item(
                &axis.key,
                PyList::new(py, idx.iter().map(|&j| axis.labels[j].clone()))?,
            )?,
        }
    }
    let f = |v: Vec<f64>| PyArray1::from_vec(py, v);
    cols.set_item("cost", f(results.iter().map(PointResult::cost).collect()))?;
    cols.set_item(
        "stable",
        PyArray1::from_vec(py, results.iter().map(PointResult::stable).collect()),
    )?;
    cols.set_item(
        "label",
        PyList::new(py, results.iter().map(|r| r.label().as_str()))?,
    )?;
    for (k, n) in names.iter().enumerate() {
        let costs = results
            .iter()
            .map(|r| {
                let o = &r.outcomes[k];
                o.cost.filter(|_| o.stable()).unwrap_or(f64::INFINITY)
            })
            .collect();
        cols.set_item(format!("cost_{n}"), f(costs))?;
        cols.set_item(
            format!("label_{n}"),
            PyList::new(py, results.iter().map(|r| r.outcomes[k].label.as_str()))?,
        )?;
    }
    out.set_item("keys", PyList::new(py, grid.axes.iter().map(|a| &a.key))?)?;
    out.set_item("runs", PyList::new(py, names)?)?;
    out.set_item("points", cols)?;
    match stiffness_duty(grid, results) {
        Some((map, rows, none)) => {
            let m = PyDict::new(py);
            m.set_item("stiffness", f(map.stiffness.clone()))?;
            m.set_item("duty", f(map.duty.clone()))?;
            let cost = PyArray2::from_vec2(py, &map.cost)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            m.set_item("cost", cost)?;
            out.set_item("cost_map", m)?;
            let o = PyDict::new(py);
            o.set_item("stiffness", f(rows.iter().map(|r| r.stiffness).collect()))?;
            o.set_item("duty", f(rows.iter().map(|r| r.duty).collect()))?;
            o.set_item("cost", f(rows.iter().map(|r| r.cost).collect()))?;
            o.set_item("no_stable_duty", f(none))?;
            out.set_item("optimal", o)?;
        }
        None => {
            out.set_item("cost_map", py.None())?;
            out.set_item("optimal", py.None())?;
        }
    }
    Ok(out)
}
