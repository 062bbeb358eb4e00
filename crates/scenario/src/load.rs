//! Loading: parse, merge `[[runs]]` over the base, apply overrides, check, fill defaults.

use crate::doc::*;
use crate::error::ScenarioError;
use crate::overrides::Override;
use crate::resolve::{Failure, resolve_arm, resolve_mass};
use impadm::ParamError;
use impadm::arm::ArmSetup;
use impadm::control::ControllerSpec;
use impadm::mass::MassSetup;
use std::path::Path;
use toml::{Table, Value};

/// A loaded scenario: its runs, fully resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The scenario's title, if it has one.
    pub title: Option<String>,
    /// Its description, if it has one.
    pub description: Option<String>,
    /// The runs, in file order.
    pub runs: Vec<Run>,
    /// Values the document gives that no run uses (for the command to print): e.g.
    /// `controller.duty` with `controller.kind = "impedance"`. Each names the run, the key and
    /// the value as written.
    pub warnings: Vec<String>,
}

/// One run, ready to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The run's label (unique within the scenario).
    pub name: String,
    /// The plant, environment, command and clocks.
    pub setup: Setup,
    /// The controller.
    pub controller: ControllerSpec,
    /// The run's document with every default filled in.
    pub resolved: RunDoc,
}

/// A run's physical setup.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // one per run, never in a hot loop
pub enum Setup {
    /// The 1-DOF mass.
    Mass(MassSetup),
    /// The 2-link arm.
    Arm(ArmSetup),
}

/// Loads a scenario file; files it names (maps, weights) are relative to its folder.
pub fn load_file(path: &Path, overrides: &[Override]) -> Result<Scenario, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    load_str_at(&text, overrides, base)
}

/// Loads a scenario from TOML text, with command-line overrides; files it names are relative to
/// the current folder.
pub fn load_str(text: &str, overrides: &[Override]) -> Result<Scenario, ScenarioError> {
    load_str_at(text, overrides, Path::new("."))
}

/// Loads a scenario from TOML text; files it names are relative to `base`.
pub fn load_str_at(
    text: &str,
    overrides: &[Override],
    base: &Path,
) -> Result<Scenario, ScenarioError> {
    let mut doc: Table = text
        .parse()
        .map_err(|e: toml::de::Error| ScenarioError::Syntax(e.to_string()))?;
    let (run_tables, listed) = take_runs(&mut doc)?;
    check_override_targets(overrides, &run_tables)?;
    let mut runs: Vec<Run> = Vec::with_capacity(run_tables.len());
    let mut warnings = Vec::new();
    for (i, rt) in run_tables.iter().enumerate() {
        let name = rt.get("name").and_then(Value::as_str).map(str::to_string);
        let label = match (&name, listed) {
            (Some(n), _) => n.clone(),
            (None, true) => format!("runs[{i}]"),
            (None, false) => String::new(),
        };
        let mut merged = doc.clone();
        deep_merge(&mut merged, rt);
        for o in overrides
            .iter()
            .filter(|o| o.applies_to(i, name.as_deref()))
        {
            o.apply(&mut merged)?;
        }
        let run = resolve(merged, &label, base, &mut warnings)?;
        if runs.iter().any(|r| r.name == run.name) {
            return Err(ScenarioError::schema(
                &label,
                "name",
                format!("two runs are named \"{}\"", run.name),
            ));
        }
        runs.push(run);
    }
    if let Some(r) = runs
        .iter()
        .find(|r| r.resolved.plant != runs[0].resolved.plant)
    {
        return Err(ScenarioError::schema(
            &r.name,
            "plant",
            "every run of a scenario must use the same plant",
        ));
    }
    let first = runs.first().map(|r| &r.resolved);
    Ok(Scenario {
        title: first.and_then(|d| d.title.clone()),
        description: first.and_then(|d| d.description.clone()),
        runs,
        warnings,
    })
}

/// Removes `runs` from the base; one empty run if there is none (then `false`).
fn take_runs(base: &mut Table) -> Result<(Vec<Table>, bool), ScenarioError> {
    let Some(v) = base.remove("runs") else {
        return Ok((vec![Table::new()], false));
    };
    let err = || ScenarioError::schema("", "runs", "must be an array of tables ([[runs]] entries)");
    let Value::Array(items) = v else {
        return Err(err());
    };
    if items.is_empty() {
        return Ok((vec![Table::new()], false));
    }
    let tables = items.into_iter().map(|item| {
        if let Value::Table(t) = item {
            Ok(t)
        } else {
            Err(err())
        }
    });
    Ok((tables.collect::<Result<_, _>>()?, true))
}

fn check_override_targets(overrides: &[Override], runs: &[Table]) -> Result<(), ScenarioError> {
    for o in overrides {
        if o.run.is_some()
            && !runs
                .iter()
                .enumerate()
                .any(|(i, t)| o.applies_to(i, t.get("name").and_then(Value::as_str)))
        {
            return Err(ScenarioError::Override {
                arg: o.arg.clone(),
                message: format!(
                    "no run is named or numbered \"{}\"",
                    o.run.as_deref().unwrap_or("")
                ),
            });
        }
    }
    Ok(())
}

/// Merges `over` into `base`: tables merge key by key, anything else replaces.
fn deep_merge(base: &mut Table, over: &Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => deep_merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// `duty`, `map`, `weights`, `policy`, `estimator` and `supervisor` choose a hybrid controller's duty: with
/// `kind = "impedance"` or `"admittance"` they do nothing, which the user should hear.
fn pure_controller_warnings(c: &ControllerDoc, label: &str, out: &mut Vec<String>) {
    let kind = match c.kind {
        ControllerKindDoc::Impedance => "impedance",
        ControllerKindDoc::Admittance => "admittance",
        ControllerKindDoc::Hybrid | ControllerKindDoc::Averaged => return,
    };
    let given = [
        ("duty", c.duty.map(|d| d.to_string())),
        ("map", c.map.as_ref().map(|m| format!("{m:?}"))),
        ("weights", c.weights.as_ref().map(|w| format!("{w:?}"))),
        ("policy", c.policy.map(|p| p.quoted().to_string())),
        ("estimator", c.estimator.map(|_| "(a table)".to_string())),
        ("supervisor", c.supervisor.map(|_| "(a table)".to_string())),
    ];
    for (key, value) in given {
        if let Some(v) = value {
            let run = if label.is_empty() {
                String::new()
            } else {
                format!("run \"{label}\": ")
            };
            out.push(format!(
                "{run}controller.{key} = {v} is ignored: controller.kind = \"{kind}\" has no \
                 duty to choose (use kind = \"hybrid\")"
            ));
        }
    }
}

/// Deserialises, checks and completes one run's document.
fn resolve(
    mut merged: Table,
    label: &str,
    base: &Path,
    warnings: &mut Vec<String>,
) -> Result<Run, ScenarioError> {
    // `[command]` without `kind` is a step.
    if let Some(Value::Table(c)) = merged.get_mut("command") {
        c.entry("kind")
            .or_insert_with(|| Value::String("step".into()));
    }
    let doc: RunDoc = crate::error::deserialize_named(Value::Table(merged))
        .map_err(|(key, message)| ScenarioError::schema(label, key, message))?;
    let label = doc.name.clone().unwrap_or_else(|| label.to_string());
    pure_controller_warnings(&doc.controller, &label, warnings);
    let invalid = |error: ParamError| ScenarioError::Invalid {
        run: label.clone(),
        error,
    };
    let run = match doc.plant {
        PlantKind::Mass => resolve_mass(doc, base),
        PlantKind::Arm => resolve_arm(doc, base),
    };
    run.map_err(|e| match e {
        Failure::Param(p) => invalid(p),
        Failure::File { key, path, message } => ScenarioError::Schema {
            run: label.clone(),
            key,
            message: format!("{path}: {message}"),
        },
    })
}
