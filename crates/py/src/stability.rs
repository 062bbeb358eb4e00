//! `impadm.stability`: ρ of the closed loop's period map over a grid (the CLI's `impadm
//! stability` without its files and plots; the rows are `impadm_scenario::stability::rows`).
//! `stability_size`, `stability_part` and `stability_gather` are the same computation split
//! into units of one (period, delay, stiffness) each, for `impadm.ray.stability`.

use crate::input;
use crate::simulate::Progress;
use crate::{ScenarioError, threads};
use impadm_scenario::PlantKind;
use impadm_scenario::stability::rows::{Row, blocks, compute, extra_columns, max_stable};
use impadm_scenario::stability::{DutyGrid, load_stability_str_at};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

/// stability(config, *, threads=None, progress=None) -> dict
///
/// The spectral radius ρ of the closed loop over one switching period at every point of the
/// config's grid (stiffness × duty × period × delay), as `impadm stability` computes it: exact
/// for the mass, linearised about the periodic steady state for the arm. `config` is a
/// stability config (path, TOML text or dict; docs/stability.md). `progress(done, total)` counts
/// grid points; Ctrl-C stops between stiffnesses.
///
/// Returns a dict: `plant`, `columns` (rho.csv's columns as arrays: `period`, `delay`,
/// `stiffness`, `duty`, `rho`, and `rho_eq46` for the mass, or `normal_offset`,
/// `tangential_offset`, `fixed_point_residual`, `converged` for the arm), `maps` (per period
/// and delay: `period`, `delay`, `stiffness`, and `max_stable_duty`, the largest duty with
/// every duty up to it stable, NaN where even n = 0 is not) and `resolved` (the config with
/// every value used, as TOML).
#[pyfunction]
#[pyo3(signature = (config, *, threads=None, progress=None))]
pub fn stability<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    threads: Option<usize>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let text = input::text_of(config)?;
    let context = match &text.source {
        input::Source::File(p) => format!("in config {}: ", p.display()),
        input::Source::Text => String::new(),
    };
    let config = load_stability_str_at(&text.text, &text.base)
        .map_err(|e| ScenarioError::new_err(format!("{context}{e}")))?;
    let pool = threads::pool(threads)?;
    let mut p = Progress::new(py, progress, config.points());
    let mut rows: Vec<Row> = Vec::with_capacity(config.points());
    for &period in &config.periods {
        let per_ke = match &config.duty {
            DutyGrid::Grid => config.period_samples(period) as usize + 1,
            DutyGrid::List(l) => l.len(),
        };
        for &delay in &config.delays {
            for &ke in &config.stiffness {
                let chunk = py.detach(|| {
                    pool.install(|| compute(&config, &[ke], &[period], &[delay], &|| {}))
                });
                rows.extend(chunk.map_err(|e| PyValueError::new_err(format!("{context}{e:#}")))?);
                p.advance(per_ke)?;
            }
        }
    }
    table(py, &config, &rows)
}

/// The dict `stability` returns for `rows` (every grid point, in the config's order).
fn table<'py>(
    py: Python<'py>,
    config: &impadm_scenario::stability::StabilityConfig,
    rows: &[Row],
) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item(
        "plant",
        match config.plant {
            PlantKind::Mass => "mass",
            PlantKind::Arm => "arm",
        },
    )?;
    let cols = PyDict::new(py);
    let col = |f: &dyn Fn(&Row) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect());
    cols.set_item("period", col(&|r| r.period))?;
    cols.set_item("delay", col(&|r| r.delay))?;
    cols.set_item("stiffness", col(&|r| r.stiffness))?;
    cols.set_item("duty", col(&|r| r.duty))?;
    cols.set_item("rho", col(&|r| r.rho))?;
    let names = extra_columns(config.plant);
    for (i, name) in names.iter().enumerate() {
        if *name == "converged" {
            let c: Vec<bool> = rows.iter().map(|r| r.converged).collect();
            cols.set_item(*name, PyArray1::from_vec(py, c))?;
        } else {
            cols.set_item(*name, col(&|r| r.extra[i]))?;
        }
    }
    out.set_item("columns", cols)?;
    let maps = PyList::empty(py);
    for b in blocks(config, rows) {
        let m = PyDict::new(py);
        m.set_item("period", b.period)?;
        m.set_item("delay", b.delay)?;
        m.set_item("stiffness", PyArray1::from_slice(py, &config.stiffness))?;
        let n: Vec<f64> = max_stable(&b, config.stiffness.len())
            .into_iter()
            .map(|d| d.unwrap_or(f64::NAN))
            .collect();
        m.set_item("max_stable_duty", PyArray1::from_vec(py, n))?;
        maps.append(m)?;
    }
    out.set_item("maps", maps)?;
    out.set_item("resolved", &config.resolved)?;
    Ok(out)
}

/// The config, loaded (errors name the file, as `stability`'s).
fn load<'py>(
    config: &Bound<'py, PyAny>,
) -> PyResult<(impadm_scenario::stability::StabilityConfig, String)> {
    let text = input::text_of(config)?;
    let context = match &text.source {
        input::Source::File(p) => format!("in config {}: ", p.display()),
        input::Source::Text => String::new(),
    };
    let config = load_stability_str_at(&text.text, &text.base)
        .map_err(|e| ScenarioError::new_err(format!("{context}{e}")))?;
    Ok((config, context))
}

/// The (period, delay, stiffness) of unit `u`, in `stability`'s order.
fn unit(config: &impadm_scenario::stability::StabilityConfig, u: usize) -> (f64, f64, f64) {
    let (nd, nk) = (config.delays.len(), config.stiffness.len());
    (
        config.periods[u / (nd * nk)],
        config.delays[(u / nk) % nd],
        config.stiffness[u % nk],
    )
}

fn units(config: &impadm_scenario::stability::StabilityConfig) -> usize {
    config.periods.len() * config.delays.len() * config.stiffness.len()
}

/// stability_size(config) -> int
///
/// The number of units (one period, delay and stiffness each, every duty) of
/// `stability(config)`, in its order: period slowest, then delay, then stiffness.
#[pyfunction]
pub fn stability_size(config: &Bound<'_, PyAny>) -> PyResult<usize> {
    Ok(units(&load(config)?.0))
}

/// stability_part(config, start, stop, *, threads=None) -> list
///
/// The rows of units `start` … `stop - 1` of `stability(config)` (see `stability_size`), each
/// `(period, delay, stiffness, duty, rho, extra, converged)` with `extra` the plant's extra
/// columns (as `columns` names them). Each unit depends only on itself.
#[pyfunction]
#[pyo3(signature = (config, start, stop, *, threads=None))]
pub fn stability_part<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    start: usize,
    stop: usize,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let (config, context) = load(config)?;
    let n = units(&config);
    if start >= stop || stop > n {
        return Err(PyValueError::new_err(format!(
            "start = {start}, stop = {stop}: must satisfy 0 <= start < stop <= {n} (the config's units)"
        )));
    }
    let pool = threads::pool(threads)?;
    let out = PyList::empty(py);
    for u in start..stop {
        let (period, delay, ke) = unit(&config, u);
        let rows = py
            .detach(|| pool.install(|| compute(&config, &[ke], &[period], &[delay], &|| {})))
            .map_err(|e| PyValueError::new_err(format!("{context}{e:#}")))?;
        py.check_signals()?;
        for r in rows {
            out.append(PyTuple::new(
                py,
                [
                    r.period.into_pyobject(py)?.into_any(),
                    r.delay.into_pyobject(py)?.into_any(),
                    r.stiffness.into_pyobject(py)?.into_any(),
                    r.duty.into_pyobject(py)?.into_any(),
                    r.rho.into_pyobject(py)?.into_any(),
                    PyList::new(py, &r.extra)?.into_any(),
                    pyo3::types::PyBool::new(py, r.converged)
                        .to_owned()
                        .into_any(),
                ],
            )?)?;
        }
    }
    Ok(out)
}

/// stability_gather(config, rows) -> dict
///
/// Every unit's rows (`stability_part`'s lists, concatenated in order) into the dict
/// `stability(config)` returns.
#[pyfunction]
pub fn stability_gather<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyAny>,
    rows: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let (config, _) = load(config)?;
    type Tuple = (f64, f64, f64, f64, f64, Vec<f64>, bool);
    let rows: Vec<Tuple> = rows.extract().map_err(|_| {
        pyo3::exceptions::PyTypeError::new_err(
            "rows: expected stability_part's rows (period, delay, stiffness, duty, rho, extra, converged)",
        )
    })?;
    if rows.len() != config.points() {
        return Err(PyValueError::new_err(format!(
            "rows: {} rows for a grid of {} points",
            rows.len(),
            config.points()
        )));
    }
    let extra = extra_columns(config.plant).len();
    let rows = rows
        .into_iter()
        .enumerate()
        .map(|(i, (period, delay, stiffness, duty, rho, e, converged))| {
            if e.len() != extra {
                return Err(PyValueError::new_err(format!(
                    "rows[{i}]: {} extra columns, the {} has {extra}",
                    e.len(),
                    match config.plant {
                        PlantKind::Mass => "mass",
                        PlantKind::Arm => "arm",
                    }
                )));
            }
            Ok(Row {
                period,
                delay,
                stiffness,
                duty,
                rho,
                extra: e,
                converged,
            })
        })
        .collect::<PyResult<Vec<_>>>()?;
    table(py, &config, &rows)
}
