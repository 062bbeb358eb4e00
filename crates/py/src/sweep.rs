//! `impadm.sweep`: a scenario over a grid of key values, in parallel (the CLI's `impadm sweep`
//! without its files and plots; the grid, the points, the optimum and the files' writers are
//! `impadm_scenario::sweep`, shared with the CLI). `sweep_part` and `sweep_gather` are the same
//! sweep split in two, for `impadm.ray.sweep`: a range of grid points run anywhere, and the
//! rows of every point gathered into the same result and files.

use crate::input;
use crate::simulate::Progress;
use crate::{ScenarioError, threads};
use impadm_scenario::sweep::{
    Axis, Engine, Grid, PointRow, RunRow, Summary, Timing, check_duty_axis, parse_label,
    points_csv, run_names, stiffness_duty_rows,
};
use impadm_scenario::{Override, Scenario};
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};
use rayon::prelude::*;
use std::ops::Range;
use std::path::PathBuf;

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
    let (grid, sets) = prepare(grid, set)?;
    let text = input::text_of(scenario)?;
    let pool = threads::pool(threads)?;
    let points = resolve_points(py, &text, &grid, &sets, 0..grid.len(), &pool)?;
    check_duty_axis(&grid, &points[0]).map_err(value_error)?;
    let names = run_names(&points);
    let rows = run_points(py, &text, &grid, 0, &points, &pool, progress)?;
    table(py, &grid, &names, &rows)
}

/// The grid and the `set` overrides, checked (no override may name a grid key).
fn prepare(grid: &Bound<'_, PyAny>, set: Option<Vec<String>>) -> PyResult<(Grid, Vec<Override>)> {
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
    Ok((grid, sets))
}

/// The scenario at the grid points `range`, in parallel; the first bad point (in grid order)
/// raises ScenarioError naming it.
fn resolve_points(
    py: Python<'_>,
    text: &input::Text,
    grid: &Grid,
    sets: &[Override],
    range: Range<usize>,
    pool: &rayon::ThreadPool,
) -> PyResult<Vec<Scenario>> {
    let start = range.start;
    let points: Vec<Result<Scenario, _>> = py.detach(|| {
        pool.install(|| {
            range
                .into_par_iter()
                .map(|i| {
                    let mut o = sets.to_vec();
                    o.extend(grid.overrides(i));
                    impadm_scenario::load_str_at(&text.text, &o, &text.base)
                })
                .collect()
        })
    });
    points
        .into_iter()
        .enumerate()
        .map(|(j, r)| {
            let i = start + j;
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
        .collect()
}

/// Runs `points` (grid points `offset`…) in parallel chunks, the GIL released, checking Ctrl-C
/// and reporting progress between chunks.
fn run_points(
    py: Python<'_>,
    text: &input::Text,
    grid: &Grid,
    offset: usize,
    points: &[Scenario],
    pool: &rayon::ThreadPool,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vec<PointRow>> {
    let mut p = Progress::new(py, progress, points.len());
    // Chunks large enough for the lane kernels to fill their blocks (the points a kernel does
    // not reproduce run one at a time, as the CLI's sweep does), small enough for Ctrl-C.
    let chunk = (pool.current_num_threads() * 64).max(256);
    let mut rows: Vec<PointRow> = Vec::with_capacity(points.len());
    for (c, part) in points.chunks(chunk).enumerate() {
        let done: Vec<anyhow::Result<PointRow>> = py.detach(|| {
            pool.install(|| impadm_scenario::sweep::run_points(part, Engine::Lanes, &|_| {}))
        });
        for (j, r) in done.into_iter().enumerate() {
            let i = offset + c * chunk + j;
            rows.push(r.map_err(|e| {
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
    Ok(rows)
}

/// sweep_size(scenario, grid, *, set=None) -> int
///
/// The number of points of the sweep `sweep(scenario, grid, set=set)` would run, after checking
/// everything it checks before running (every point resolves, the duty axis reaches every run):
/// the first step of a sweep split with `sweep_part` and `sweep_gather`.
#[pyfunction]
#[pyo3(signature = (scenario, grid, *, set=None, threads=None))]
pub fn sweep_size<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    grid: &Bound<'py, PyAny>,
    set: Option<Vec<String>>,
    threads: Option<usize>,
) -> PyResult<usize> {
    let (grid, sets) = prepare(grid, set)?;
    let text = input::text_of(scenario)?;
    let pool = threads::pool(threads)?;
    let points = resolve_points(py, &text, &grid, &sets, 0..grid.len(), &pool)?;
    check_duty_axis(&grid, &points[0]).map_err(value_error)?;
    Ok(grid.len())
}

/// The range `start..stop` of `len` points, checked.
fn point_range(start: usize, stop: usize, len: usize) -> PyResult<Range<usize>> {
    if start >= stop || stop > len {
        return Err(PyValueError::new_err(format!(
            "start = {start}, stop = {stop}: must satisfy 0 <= start < stop <= {len} (the grid's points)"
        )));
    }
    Ok(start..stop)
}

/// sweep_part(scenario, grid, start, stop, *, set=None, threads=None) -> list
///
/// Runs the grid points `start` … `stop - 1` (0-based, grid order) of `sweep(scenario, grid,
/// set=set)`, in parallel on this machine's cores, and returns one row per point: a list of
/// `(cost, stable, label)` per run (`cost` a float or None if the run did not finish, `stable`
/// whether it finished without a fault, `label` its label). Each point's result depends only on
/// the point, so any split of the grid gathers (`sweep_gather`) into the same result as `sweep`.
#[pyfunction]
#[pyo3(signature = (scenario, grid, start, stop, *, set=None, threads=None))]
#[allow(clippy::too_many_arguments)] // a Python signature
pub fn sweep_part<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    grid: &Bound<'py, PyAny>,
    start: usize,
    stop: usize,
    set: Option<Vec<String>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let (grid, sets) = prepare(grid, set)?;
    let range = point_range(start, stop, grid.len())?;
    let text = input::text_of(scenario)?;
    let pool = threads::pool(threads)?;
    let points = resolve_points(py, &text, &grid, &sets, range, &pool)?;
    check_duty_axis(&grid, &points[0]).map_err(value_error)?;
    let rows = run_points(py, &text, &grid, start, &points, &pool, None)?;
    let out = PyList::empty(py);
    for r in &rows {
        let runs = PyList::empty(py);
        for o in &r.runs {
            runs.append(PyTuple::new(
                py,
                [
                    o.cost.into_pyobject(py)?.into_any(),
                    pyo3::types::PyBool::new(py, o.stable).to_owned().into_any(),
                    PyString::new(py, o.label.as_str()).into_any(),
                ],
            )?)?;
        }
        out.append(runs)?;
    }
    Ok(out)
}

/// The rows `sweep_part` returned, checked against the grid and the runs.
fn rows_of(rows: &Bound<'_, PyAny>, points: usize, runs: usize) -> PyResult<Vec<PointRow>> {
    let rows: Vec<Vec<(Option<f64>, bool, String)>> = rows.extract().map_err(|_| {
        PyTypeError::new_err(
            "rows: expected a list of sweep_part's rows (per point a list of (cost, stable, label))",
        )
    })?;
    if rows.len() != points {
        return Err(PyValueError::new_err(format!(
            "rows: {} rows for a grid of {points} points",
            rows.len()
        )));
    }
    rows.into_iter()
        .enumerate()
        .map(|(i, r)| {
            if r.len() != runs {
                return Err(PyValueError::new_err(format!(
                    "rows[{i}]: {} runs, the scenario has {runs}",
                    r.len()
                )));
            }
            let runs = r
                .into_iter()
                .enumerate()
                .map(|(k, (cost, stable, label))| {
                    let label = parse_label(&label).ok_or_else(|| {
                        PyValueError::new_err(format!(
                            "rows[{i}][{k}]: label = {label:?}: not a run label"
                        ))
                    })?;
                    Ok(RunRow {
                        cost,
                        stable,
                        label,
                    })
                })
                .collect::<PyResult<_>>()?;
            Ok(PointRow { runs })
        })
        .collect()
}

/// sweep_gather(scenario, grid, rows, *, set=None, out=None, threads=1, simulation_time_s=0.0,
///              wall_time_s=0.0) -> dict
///
/// Gathers the rows of every grid point (`sweep_part`'s lists, concatenated in grid order) into
/// the dict `sweep` returns and, with `out` (a folder, created if missing), the files
/// `impadm sweep` writes there with the same writer: `points.csv`, `optimal.csv` (for a
/// stiffness × duty grid with a stable duty) and `summary.json` (its `threads`,
/// `simulation_time_s`, `wall_time_s` and `runs_per_second` from the arguments; the plots are
/// not drawn). The dict's `files` lists the paths written.
#[pyfunction]
#[pyo3(signature = (scenario, grid, rows, *, set=None, out=None, threads=1, simulation_time_s=0.0, wall_time_s=0.0))]
#[allow(clippy::too_many_arguments)] // a Python signature
pub fn sweep_gather<'py>(
    py: Python<'py>,
    scenario: &Bound<'py, PyAny>,
    grid: &Bound<'py, PyAny>,
    rows: &Bound<'py, PyAny>,
    set: Option<Vec<String>>,
    out: Option<PathBuf>,
    threads: usize,
    simulation_time_s: f64,
    wall_time_s: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let set_args = set.clone().unwrap_or_default();
    let (grid, sets) = prepare(grid, set)?;
    let text = input::text_of(scenario)?;
    let pool = threads::pool(None)?;
    let points = resolve_points(py, &text, &grid, &sets, 0..grid.len(), &pool)?;
    check_duty_axis(&grid, &points[0]).map_err(value_error)?;
    let names = run_names(&points);
    let rows = rows_of(rows, grid.len(), names.len())?;
    let d = table(py, &grid, &names, &rows)?;
    let files = PyList::empty(py);
    if let Some(dir) = out {
        let (shown, stem) = match &text.source {
            input::Source::File(p) => (
                p.display().to_string(),
                p.file_stem()
                    .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned()),
            ),
            input::Source::Text => ("(text)".to_string(), "sweep".to_string()),
        };
        let title = points[0].title.clone().unwrap_or(stem);
        let plant = points[0]
            .runs
            .first()
            .map(|r| r.resolved.plant)
            .unwrap_or_default();
        let summary = Summary::new(
            shown,
            title,
            plant,
            &names,
            &grid,
            &set_args,
            &rows,
            Timing {
                threads,
                simulation_time_s,
                wall_time_s,
            },
        );
        std::fs::create_dir_all(&dir).map_err(|e| {
            PyValueError::new_err(format!(
                "out = {}: cannot create the folder: {e}",
                dir.display()
            ))
        })?;
        let write = |name: &str, bytes: &[u8]| -> PyResult<()> {
            let p = dir.join(name);
            std::fs::write(&p, bytes).map_err(|e| {
                PyValueError::new_err(format!("out = {}: cannot write {name}: {e}", dir.display()))
            })?;
            files.append(p)?;
            Ok(())
        };
        write("points.csv", &points_csv(&grid, &names, &rows))?;
        if let Some((_, opt, _)) = stiffness_duty_rows(&grid, &rows)
            && !opt.is_empty()
        {
            write(
                "optimal.csv",
                impadm_scenario::sweep::optimal_csv(&opt).as_bytes(),
            )?;
        }
        write("summary.json", summary.to_json().as_bytes())?;
    }
    d.set_item("files", files)?;
    Ok(d)
}

/// The result dict (see [`sweep`]).
fn table<'py>(
    py: Python<'py>,
    grid: &Grid,
    names: &[String],
    rows: &[PointRow],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    let cols = PyDict::new(py);
    for (a, axis) in grid.axes.iter().enumerate() {
        let idx: Vec<usize> = (0..rows.len()).map(|i| grid.coords(i)[a]).collect();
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
    cols.set_item("cost", f(rows.iter().map(PointRow::cost).collect()))?;
    cols.set_item(
        "stable",
        PyArray1::from_vec(py, rows.iter().map(PointRow::stable).collect()),
    )?;
    cols.set_item(
        "label",
        PyList::new(py, rows.iter().map(|r| r.label().as_str()))?,
    )?;
    for (k, n) in names.iter().enumerate() {
        let costs = rows.iter().map(|r| r.run_cost(k)).collect();
        cols.set_item(format!("cost_{n}"), f(costs))?;
        cols.set_item(
            format!("label_{n}"),
            PyList::new(py, rows.iter().map(|r| r.runs[k].label.as_str()))?,
        )?;
    }
    out.set_item("keys", PyList::new(py, grid.axes.iter().map(|a| &a.key))?)?;
    out.set_item("runs", PyList::new(py, names)?)?;
    out.set_item("points", cols)?;
    match stiffness_duty_rows(grid, rows) {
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
