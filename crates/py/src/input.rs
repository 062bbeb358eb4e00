//! The `scenario` argument of every function: a path (str or `os.PathLike` naming a `.toml` file),
//! TOML text, or a dict with the same keys; and the optional `set` overrides (`"key=value"`, as
//! `impadm simulate --set`).

use crate::ScenarioError;
use impadm_scenario::{Override, Scenario, load_str_at};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// Where a scenario came from, for messages (`in scenario …`).
pub enum Source {
    /// A file.
    File(PathBuf),
    /// TOML text or a dict.
    Text,
}

/// Loads `scenario` with `set` overrides. Scenario errors raise `impadm.ScenarioError` with the
/// message the CLI prints (for a file: `in scenario PATH: …`).
pub fn load(scenario: &Bound<'_, PyAny>, set: Option<Vec<String>>) -> PyResult<(Scenario, Source)> {
    let overrides = overrides(set)?;
    let text = text_of(scenario)?;
    let loaded = load_text(&text, &overrides)?;
    if loaded.runs.is_empty() {
        return Err(ScenarioError::new_err("the scenario has no runs"));
    }
    warn(scenario.py(), &text, &loaded.warnings)?;
    Ok((loaded, text.source))
}

/// The scenario's warnings (values no run uses), as the CLI prints them, as Python
/// `UserWarning`s.
fn warn(py: Python<'_>, text: &Text, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyUserWarning>();
    for w in warnings {
        let message = format!("{}{w}", text.context()).replace('\0', " ");
        let message = std::ffi::CString::new(message).unwrap_or_default();
        PyErr::warn(py, category.as_any(), &message, 2)?;
    }
    Ok(())
}

/// `set` as overrides (`"key=value"`, as `--set`).
pub fn overrides(set: Option<Vec<String>>) -> PyResult<Vec<Override>> {
    set.unwrap_or_default()
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| ScenarioError::new_err(e.to_string()))
}

/// Loads a scenario's text with overrides (the CLI's `load_file` for a file).
pub fn load_text(text: &Text, overrides: &[Override]) -> PyResult<Scenario> {
    load_str_at(&text.text, overrides, &text.base)
        .map_err(|e| ScenarioError::new_err(format!("{}{e}", text.context())))
}

/// A scenario's TOML text, the folder its file names are relative to, and where it came from.
pub struct Text {
    /// The TOML.
    pub text: String,
    /// The folder of relative file names.
    pub base: PathBuf,
    /// Where it came from.
    pub source: Source,
}

impl Text {
    /// `in scenario PATH: ` for a file, as the CLI's messages begin; empty otherwise.
    pub fn context(&self) -> String {
        match &self.source {
            Source::File(p) => format!("in scenario {}: ", p.display()),
            Source::Text => String::new(),
        }
    }
}

/// The scenario's TOML text (a file's is read), its base folder and its source.
pub fn text_of(scenario: &Bound<'_, PyAny>) -> PyResult<Text> {
    let cwd = PathBuf::from(".");
    if let Ok(d) = scenario.cast::<PyDict>() {
        let table = table_of(d, "")?;
        let text = toml::to_string(&table)
            .map_err(|e| ScenarioError::new_err(format!("cannot write the dict as TOML: {e}")))?;
        return Ok(Text {
            text,
            base: cwd,
            source: Source::Text,
        });
    }
    if let Ok(s) = scenario.cast::<PyString>() {
        let s: String = s.extract()?;
        // A one-line string naming a file (or ending in .toml) is a path; anything else is TOML.
        if !s.contains('\n') && (Path::new(&s).is_file() || s.trim_end().ends_with(".toml")) {
            return file(PathBuf::from(s));
        }
        return Ok(Text {
            text: s,
            base: cwd,
            source: Source::Text,
        });
    }
    // os.PathLike (pathlib.Path)
    if scenario.hasattr("__fspath__")? {
        let p: PathBuf = scenario.extract()?;
        return file(p);
    }
    Err(PyTypeError::new_err(format!(
        "scenario: expected a path (str or pathlib.Path to a .toml file), TOML text or a dict, got {}",
        type_name(scenario)
    )))
}

fn file(path: PathBuf) -> PyResult<Text> {
    if !path.is_file() {
        return Err(ScenarioError::new_err(format!(
            "cannot read scenario {}: no such file",
            path.display()
        )));
    }
    let text = std::fs::read_to_string(&path)
        .map_err(|e| ScenarioError::new_err(format!("cannot read {}: {e}", path.display())))?;
    let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    Ok(Text {
        text,
        base,
        source: Source::File(path),
    })
}

/// The Python type's name of `v`, for messages.
pub fn type_name(v: &Bound<'_, PyAny>) -> String {
    v.get_type()
        .name()
        .map_or_else(|_| "?".into(), |n| n.to_string())
}

fn dotted(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// A dict as a TOML table; `prefix` is the dotted key of the dict, for messages.
fn table_of(d: &Bound<'_, PyDict>, prefix: &str) -> PyResult<Table> {
    let mut t = Table::new();
    for (k, v) in d.iter() {
        let Ok(key) = k.extract::<String>() else {
            return Err(ScenarioError::new_err(format!(
                "{}: keys must be strings, got {} {}",
                if prefix.is_empty() {
                    "scenario"
                } else {
                    prefix
                },
                type_name(&k),
                k.repr()?
            )));
        };
        let path = dotted(prefix, &key);
        t.insert(key, value_of(&v, &path)?);
    }
    Ok(t)
}

/// A Python value as a TOML value: bool, int, float, str, os.PathLike, list/tuple, dict, and
/// NumPy scalars and arrays (by `tolist()`).
fn value_of(v: &Bound<'_, PyAny>, key: &str) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(Value::Integer(i)),
            Err(_) => Err(ScenarioError::new_err(format!(
                "{key}: {} does not fit a 64-bit integer",
                v.repr()?
            ))),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::Float(v.extract()?));
    }
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(Value::String(s.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(Value::Table(table_of(d, key)?));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in v.try_iter()?.enumerate() {
            items.push(value_of(&item?, &format!("{key}[{i}]"))?);
        }
        return Ok(Value::Array(items));
    }
    if v.hasattr("__fspath__")? {
        let p: PathBuf = v.extract()?;
        return Ok(Value::String(p.display().to_string()));
    }
    // NumPy scalars and arrays.
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return value_of(&plain, key);
        }
    }
    let what = if v.is_none() {
        "None has no TOML value (leave the key out for its default)".to_string()
    } else {
        format!("a {} ({}) has no TOML value", type_name(v), v.repr()?)
    };
    Err(ScenarioError::new_err(format!("{key}: {what}")))
}

/// `run` (a name or an index) as an index into `scenario.runs`.
pub fn run_index(scenario: &Scenario, run: &Bound<'_, PyAny>) -> PyResult<usize> {
    let names = || {
        scenario
            .runs
            .iter()
            .map(|r| format!("\"{}\"", r.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Ok(s) = run.extract::<String>() {
        return scenario
            .runs
            .iter()
            .position(|r| r.name == s)
            .ok_or_else(|| {
                PyValueError::new_err(format!(
                    "run: no run is named \"{s}\" (the runs: {})",
                    names()
                ))
            });
    }
    if !run.is_instance_of::<PyBool>()
        && let Ok(i) = run.extract::<i64>()
    {
        let n = scenario.runs.len() as i64;
        let j = if i < 0 { i + n } else { i };
        if (0..n).contains(&j) {
            return Ok(j as usize);
        }
        return Err(PyValueError::new_err(format!(
            "run: index {i} is out of range for the scenario's {n} runs ({})",
            names()
        )));
    }
    Err(PyTypeError::new_err(format!(
        "run: expected a run's name (str) or index (int), got {} {}",
        type_name(run),
        run.repr()?
    )))
}

/// A TOML value as a Python object (tables as dicts).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(f) => f.into_pyobject(py)?.into_any(),
        Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let list = PyList::empty(py);
            for item in a {
                list.append(to_py(py, item)?)?;
            }
            list.into_any()
        }
        Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, item) in t {
                d.set_item(k, to_py(py, item)?)?;
            }
            d.into_any()
        }
    })
}
