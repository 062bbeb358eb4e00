//! `impadm.stability`: ρ of the closed loop's period map over a grid (the CLI's `impadm
//! stability` without its files and plots; the rows are `impadm_scenario::stability::rows`).

use crate::input;
use crate::simulate::Progress;
use crate::{ScenarioError, threads};
use impadm_scenario::PlantKind;
use impadm_scenario::stability::rows::{Row, blocks, compute, extra_columns, max_stable};
use impadm_scenario::stability::{DutyGrid, load_stability_str_at};
use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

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
    for b in blocks(&config, &rows) {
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
