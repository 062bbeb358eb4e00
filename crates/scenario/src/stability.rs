//! Stability configs: the plant of a scenario and a grid of stiffnesses, duty cycles,
//! switching periods and force delays (`impadm stability`, docs/stability.md).
//!
//! ```toml
//! title = "1-DOF mass, friction and noise off"
//! scenario = "../scenarios/fig2_10_mass_ke3200.toml"   # optional: its plant, model, gains
//! [setup]                  # scenario keys for the plant, over the scenario file's (optional)
//! plant = "mass"
//! mass = { viscous = 0.0 }
//! [grid]
//! stiffness = { from = 250, to = 25000, step = 250, include = [10, 1300, 3200] }  # N/m
//!                                                      # or a list [10, 1300, 3200]
//! duty = "grid"                                        # or a list [0, 0.2, …]
//! periods = [0.005, 0.01, 0.02, 0.04]                  # δ (s)
//! delays = [0.0, 0.002, 0.003]                         # T_d (s)
//! ```
//!
//! The plant is resolved by the scenario layer (the same keys, defaults and checks as a
//! scenario file), so a config names the same parameters a simulation does. What the grid
//! decides — the stiffness, the switching period, the delay — and what the analysis removes —
//! the controller, the command, the noise — may not be set in `[setup]`; a scenario file named
//! by `scenario` may have them (they are ignored, with its `[[runs]]`).

pub mod rows;

use crate::doc::PlantKind;
use crate::error::ScenarioError;
use crate::load::{Setup, load_str_at};
use impadm::ParamError;
use impadm::Timing;
use impadm::error::{finite, non_negative};
use impadm::policy::quantize;
use impadm::stability::LinearisationOptions;
use serde::{Deserialize, Serialize};
use std::path::Path;
use toml::{Table, Value};

/// The longest force delay a grid may hold (s): the state vector holds `T_d/h` force samples,
/// and each grid point builds and decomposes a matrix of that size.
pub const MAX_DELAY: f64 = 0.05;

/// The most points a grid may hold.
pub const MAX_POINTS: usize = 2_000_000;

/// A stability config document.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct StabilityDoc {
    /// Title of the maps.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub title: Option<String>,
    /// Free text.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// A scenario file (relative to the config) whose base document gives the plant.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scenario: Option<String>,
    /// Scenario keys for the plant, merged over the scenario file's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub setup: Option<Table>,
    /// The grid.
    pub grid: GridDoc,
    /// The arm's linearisation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linearisation: Option<LinearisationDoc>,
}

/// `[grid]`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GridDoc {
    /// `k_e` (N/m): a list, strictly increasing, or a range.
    pub stiffness: ValuesDoc,
    /// `"grid"` (every multiple of `1/P`, the default) or a list in `[0, 1]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duty: Option<DutyDoc>,
    /// `δ` (s), each a whole multiple of the sample period. Default 5, 10, 20, 40 ms.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periods: Option<ValuesDoc>,
    /// `T_d` (s). Default 0, 2, 3 ms.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delays: Option<ValuesDoc>,
}

/// Values of a grid axis: one number, a list, or an evenly spaced range.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ValuesDoc {
    /// `a`.
    One(f64),
    /// `[a, b, c]`.
    List(Vec<f64>),
    /// `{ from = a, to = b, step = s }`: `a, a + s, …` up to `b` (inclusive, to rounding).
    Range(RangeDoc),
}

/// A TOML number as `f64` (integers too).
fn number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl<'de> Deserialize<'de> for ValuesDoc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error as _;
        let v = Value::deserialize(d)?;
        if let Some(x) = number(&v) {
            return Ok(ValuesDoc::One(x));
        }
        match v {
            Value::Array(items) => items
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    number(x).ok_or_else(|| {
                        D::Error::custom(format!(
                            "item {i} is a {}, expected a number",
                            x.type_str()
                        ))
                    })
                })
                .collect::<Result<_, _>>()
                .map(ValuesDoc::List),
            Value::Table(_) => RangeDoc::deserialize(v)
                .map(ValuesDoc::Range)
                .map_err(|e| D::Error::custom(e.message())),
            other => Err(D::Error::custom(format!(
                "expected a number, a list of numbers or {{ from = …, to = …, step = … }}, found {}",
                other.type_str()
            ))),
        }
    }
}

/// `{ from, to, step }`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RangeDoc {
    /// The first value.
    pub from: f64,
    /// The last value (included if `from + k step` reaches it).
    pub to: f64,
    /// The spacing, `> 0`.
    pub step: f64,
    /// Extra values merged in (e.g. the thesis's stiffnesses off the range's spacing).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub include: Vec<f64>,
}

/// The duty axis: `"grid"` or values in `[0, 1]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum DutyDoc {
    /// `"grid"`.
    Name(String),
    /// Duties.
    Values(ValuesDoc),
}

impl<'de> Deserialize<'de> for DutyDoc {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error as _;
        let v = Value::deserialize(d)?;
        match v {
            Value::String(s) => Ok(DutyDoc::Name(s)),
            other => ValuesDoc::deserialize(other)
                .map(DutyDoc::Values)
                .map_err(|e| {
                    D::Error::custom(format!("expected \"grid\" or duties: {}", e.message()))
                }),
        }
    }
}

/// `[linearisation]` (arm only).
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LinearisationDoc {
    /// `η`, the relative difference step. Default 1e-5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rel_step: Option<f64>,
    /// The fixed point's scaled residual tolerance. Default 1e-12.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// At most this many Newton steps. Default 60.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_iterations: Option<u32>,
}

/// Which duty cycles the grid visits.
#[derive(Debug, Clone, PartialEq)]
pub enum DutyGrid {
    /// Every multiple of `1/P` at each period.
    Grid,
    /// These duties (each quantised to the period's `1/P`).
    List(Vec<f64>),
}

/// A loaded stability config.
#[derive(Debug, Clone, PartialEq)]
pub struct StabilityConfig {
    /// Title.
    pub title: Option<String>,
    /// Description.
    pub description: Option<String>,
    /// The plant, as resolved by the scenario layer (its stiffness, period, delay, controller
    /// and command are placeholders the grid replaces).
    pub setup: Setup,
    /// `"mass"` or `"arm"`.
    pub plant: PlantKind,
    /// `k_e` (N/m), strictly increasing.
    pub stiffness: Vec<f64>,
    /// The duty axis.
    pub duty: DutyGrid,
    /// `δ` (s), strictly increasing.
    pub periods: Vec<f64>,
    /// `T_d` (s), strictly increasing.
    pub delays: Vec<f64>,
    /// The arm's linearisation options.
    pub linearisation: LinearisationOptions,
    /// The resolved config as TOML: every value used, loadable again.
    pub resolved: String,
}

impl StabilityConfig {
    /// The number of grid points.
    pub fn points(&self) -> usize {
        let per_period: usize = self
            .periods
            .iter()
            .map(|&p| match &self.duty {
                DutyGrid::Grid => self.period_samples(p) as usize + 1,
                DutyGrid::List(l) => l.len(),
            })
            .sum();
        per_period * self.delays.len() * self.stiffness.len()
    }

    /// `P = δ/T` for a period of the grid.
    pub fn period_samples(&self, period: f64) -> u32 {
        (period / self.sample_period()).round() as u32
    }

    /// The controller's sample period `T` (s).
    pub fn sample_period(&self) -> f64 {
        match &self.setup {
            Setup::Mass(s) => s.sim.timing.sample_period,
            Setup::Arm(s) => s.sim.timing.sample_period,
        }
    }
}

fn invalid(error: ParamError) -> ScenarioError {
    ScenarioError::Invalid {
        run: String::new(),
        error,
    }
}

fn schema(key: &str, message: impl Into<String>) -> ScenarioError {
    ScenarioError::schema("", key, message)
}

/// Loads a stability config file; a `scenario` it names is relative to its folder.
pub fn load_stability_file(path: &Path) -> Result<StabilityConfig, ScenarioError> {
    let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    load_stability_str_at(&text, path.parent().unwrap_or(Path::new(".")))
}

/// Loads a stability config from TOML text; a `scenario` it names is relative to `base`.
pub fn load_stability_str_at(text: &str, base: &Path) -> Result<StabilityConfig, ScenarioError> {
    let value: Value = text
        .parse::<Table>()
        .map(Value::Table)
        .map_err(|e| ScenarioError::Syntax(e.to_string()))?;
    let doc: StabilityDoc =
        crate::error::deserialize_named(value).map_err(|(key, message)| schema(&key, message))?;
    let stiffness = values(&doc.grid.stiffness, "grid.stiffness", "N/m")?;
    for (i, &k) in stiffness.iter().enumerate() {
        non_negative(&format!("grid.stiffness[{i}]"), k).map_err(invalid)?;
    }
    let periods = match &doc.grid.periods {
        Some(v) => values(v, "grid.periods", "s")?,
        None => vec![0.005, 0.01, 0.02, 0.04],
    };
    let delays = match &doc.grid.delays {
        Some(v) => values(v, "grid.delays", "s")?,
        None => vec![0.0, 0.002, 0.003],
    };
    for (i, &d) in delays.iter().enumerate() {
        let key = format!("grid.delays[{i}]");
        non_negative(&key, d).map_err(invalid)?;
        if d > MAX_DELAY {
            return Err(invalid(ParamError::new(
                key,
                d,
                format!("must be at most {MAX_DELAY} s"),
            )));
        }
    }
    let duty = duties(doc.grid.duty.as_ref())?;
    let (table, source) = plant_table(&doc, base)?;
    let setup = resolve_plant(table, stiffness[0], base)?;
    let (plant, timing) = match &setup.0 {
        Setup::Mass(s) => (PlantKind::Mass, s.sim.timing),
        Setup::Arm(s) => (PlantKind::Arm, s.sim.timing),
    };
    for (i, &p) in periods.iter().enumerate() {
        Timing::new(timing.sample_period, timing.substeps, p).map_err(|e| {
            invalid(ParamError {
                field: format!("grid.periods[{i}]"),
                ..e
            })
        })?;
    }
    // Each listed duty runs as `quantize(n, P)/P`: two that round to one duty would give two
    // rows for one point (issue 11 item 7).
    if let DutyGrid::List(l) = &duty {
        for (k, &p) in periods.iter().enumerate() {
            let samples = (p / timing.sample_period).round() as u32;
            let q: Vec<u32> = l.iter().map(|&n| quantize(n, samples)).collect();
            for j in 1..q.len() {
                if let Some(i) = q[..j].iter().position(|&a| a == q[j]) {
                    return Err(invalid(ParamError::new(
                        format!("grid.duty[{j}]"),
                        l[j],
                        format!(
                            "runs as the same duty {}/{samples} as grid.duty[{i}] = {} at \
                             grid.periods[{k}] = {p} s ({samples} samples a period); give \
                             duties that differ by at least 1/{samples}",
                            q[j], l[i]
                        ),
                    )));
                }
            }
        }
    }
    let linearisation = linearisation(doc.linearisation.as_ref(), plant)?;
    let mut config = StabilityConfig {
        title: doc.title.clone(),
        description: doc.description.clone(),
        setup: setup.0,
        plant,
        stiffness,
        duty,
        periods,
        delays,
        linearisation,
        resolved: String::new(),
    };
    let points = config.points();
    if points > MAX_POINTS {
        return Err(schema(
            "grid",
            format!("has {points} points, more than {MAX_POINTS}"),
        ));
    }
    config.resolved = resolved_toml(&config, setup.1, source.as_deref())?;
    Ok(config)
}

/// An axis's values: finite, non-empty, strictly increasing.
fn values(v: &ValuesDoc, key: &str, unit: &str) -> Result<Vec<f64>, ScenarioError> {
    let out = match v {
        ValuesDoc::One(x) => vec![*x],
        ValuesDoc::List(l) => l.clone(),
        ValuesDoc::Range(r) => {
            finite(&format!("{key}.from"), r.from).map_err(invalid)?;
            finite(&format!("{key}.to"), r.to).map_err(invalid)?;
            impadm::error::positive(&format!("{key}.step"), r.step).map_err(invalid)?;
            if r.to < r.from {
                return Err(invalid(ParamError::new(
                    format!("{key}.to"),
                    r.to,
                    format!("must be >= {key}.from = {}", r.from),
                )));
            }
            let n = ((r.to - r.from) / r.step * (1.0 + 1e-12)).floor();
            if n >= MAX_POINTS as f64 {
                return Err(invalid(ParamError::new(
                    format!("{key}.step"),
                    r.step,
                    format!("gives more than {MAX_POINTS} values"),
                )));
            }
            let mut v: Vec<f64> = (0..=n as usize)
                .map(|i| r.from + i as f64 * r.step)
                .collect();
            for (i, &x) in r.include.iter().enumerate() {
                finite(&format!("{key}.include[{i}]"), x).map_err(invalid)?;
                if !v.iter().any(|y| y.to_bits() == x.to_bits()) {
                    v.push(x);
                }
            }
            v.sort_by(f64::total_cmp);
            v
        }
    };
    if out.is_empty() {
        return Err(schema(
            key,
            format!("must hold at least one value ({unit})"),
        ));
    }
    for (i, &x) in out.iter().enumerate() {
        finite(&format!("{key}[{i}]"), x).map_err(invalid)?;
        if i > 0 && x <= out[i - 1] {
            return Err(invalid(ParamError::new(
                format!("{key}[{i}]"),
                x,
                format!("must be greater than the value before it ({})", out[i - 1]),
            )));
        }
    }
    Ok(out)
}

fn duties(d: Option<&DutyDoc>) -> Result<DutyGrid, ScenarioError> {
    match d {
        None => Ok(DutyGrid::Grid),
        Some(DutyDoc::Name(n)) if n == "grid" => Ok(DutyGrid::Grid),
        Some(DutyDoc::Name(n)) => Err(schema(
            "grid.duty",
            format!("\"{n}\": expected \"grid\" or a list of duties in [0, 1]"),
        )),
        Some(DutyDoc::Values(v)) => {
            let l = values(v, "grid.duty", "")?;
            for (i, &n) in l.iter().enumerate() {
                if !(0.0..=1.0).contains(&n) {
                    return Err(invalid(ParamError::new(
                        format!("grid.duty[{i}]"),
                        n,
                        "must lie in [0, 1]",
                    )));
                }
            }
            Ok(DutyGrid::List(l))
        }
    }
}

fn linearisation(
    d: Option<&LinearisationDoc>,
    plant: PlantKind,
) -> Result<LinearisationOptions, ScenarioError> {
    let def = LinearisationOptions::DEFAULT;
    let Some(d) = d else { return Ok(def) };
    if plant == PlantKind::Mass {
        return Err(invalid(ParamError {
            field: "linearisation".into(),
            value: "(given)".into(),
            requirement: "applies to plant = \"arm\" only (the mass's period map is exact)".into(),
        }));
    }
    let rel_step = d.rel_step.unwrap_or(def.rel_step);
    let tolerance = d.tolerance.unwrap_or(def.tolerance);
    for (k, v) in [
        ("linearisation.rel_step", rel_step),
        ("linearisation.tolerance", tolerance),
    ] {
        if !(v.is_finite() && v > 0.0 && v < 1.0) {
            return Err(invalid(ParamError::new(k, v, "must lie in (0, 1)")));
        }
    }
    Ok(LinearisationOptions {
        rel_step,
        tolerance,
        max_iterations: d.max_iterations.unwrap_or(def.max_iterations),
    })
}

/// Keys of a scenario document the stability grid or the analysis decides, with why.
const OWNED: [(&str, &str); 9] = [
    (
        "controller",
        "the analysis runs the hybrid at each duty and period of [grid]",
    ),
    (
        "command",
        "the analysis holds the command at the contact point (x_0 = 0)",
    ),
    (
        "sensor",
        "the delay is [grid] delays; the analysis has no noise",
    ),
    (
        "duration",
        "the analysis runs one switching period at a time",
    ),
    ("seed", "the analysis has no noise"),
    ("divergence_bound", "the analysis does not simulate runs"),
    ("runs", "a stability config analyses one plant"),
    ("name", "give the config a title instead"),
    ("title", "give the config's title at its top level"),
];

/// The plant's scenario document: the scenario file's base document without what the grid
/// decides, with `[setup]` merged over it. Returns it and the scenario file's path.
fn plant_table(doc: &StabilityDoc, base: &Path) -> Result<(Table, Option<String>), ScenarioError> {
    let mut table = Table::new();
    let mut source = None;
    if let Some(name) = &doc.scenario {
        let path = base.join(name);
        let text = std::fs::read_to_string(&path).map_err(|e| ScenarioError::Schema {
            run: String::new(),
            key: "scenario".into(),
            message: format!("{}: cannot read: {e}", path.display()),
        })?;
        table = text.parse::<Table>().map_err(|e| ScenarioError::Schema {
            run: String::new(),
            key: "scenario".into(),
            message: format!("{}: invalid TOML: {e}", path.display()),
        })?;
        for (k, _) in OWNED {
            table.remove(k);
        }
        table.remove("description");
        if let Some(Value::Table(env)) = table.get_mut("environment") {
            env.remove("stiffness");
        }
        source = Some(
            std::fs::canonicalize(&path)
                .map_or_else(|_| path.display().to_string(), |p| p.display().to_string()),
        );
    }
    if let Some(setup) = &doc.setup {
        for (k, why) in OWNED {
            if setup.contains_key(k) {
                return Err(schema(
                    &format!("setup.{k}"),
                    format!("may not be set in a stability config: {why}"),
                ));
            }
        }
        if setup.contains_key("description") {
            return Err(schema(
                "setup.description",
                "give the config's description at its top level",
            ));
        }
        if let Some(Value::Table(env)) = setup.get("environment")
            && env.contains_key("stiffness")
        {
            return Err(schema(
                "setup.environment.stiffness",
                "may not be set in a stability config: the stiffness is [grid] stiffness",
            ));
        }
        merge(&mut table, setup);
    }
    Ok((table, source))
}

fn merge(base: &mut Table, over: &Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => merge(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The plant resolved by the scenario layer, with placeholders for what the grid decides
/// (an impedance controller with `δ = T`, no delay, no noise, the first stiffness), and its
/// resolved document without them.
fn resolve_plant(mut table: Table, ke: f64, base: &Path) -> Result<(Setup, Table), ScenarioError> {
    let t = table
        .get("timing")
        .and_then(|v| v.get("sample_period"))
        .and_then(number)
        .unwrap_or(1e-3);
    let mut controller = Table::new();
    controller.insert("kind".into(), Value::String("impedance".into()));
    controller.insert("period".into(), Value::Float(t));
    table.insert("controller".into(), Value::Table(controller));
    let mut sensor = Table::new();
    sensor.insert("delay".into(), Value::Float(0.0));
    sensor.insert("noise".into(), Value::Float(0.0));
    table.insert("sensor".into(), Value::Table(sensor));
    let env = table
        .entry("environment")
        .or_insert_with(|| Value::Table(Table::new()));
    let Value::Table(env) = env else {
        return Err(schema(
            "setup.environment",
            "must be a table (e.g. environment = { angle_deg = 45 })",
        ));
    };
    env.insert("stiffness".into(), Value::Float(ke));
    let text = toml::to_string(&table).map_err(|e| schema("setup", e.to_string()))?;
    let scenario = load_str_at(&text, &[], base).map_err(|e| match e {
        ScenarioError::Schema { key, message, .. } => ScenarioError::Schema {
            run: String::new(),
            key: format!("setup.{key}"),
            message,
        },
        ScenarioError::Invalid { error, .. } => invalid(error.within("setup")),
        other => other,
    })?;
    let run = scenario
        .runs
        .into_iter()
        .next()
        .ok_or_else(|| schema("setup", "resolves to no run"))?;
    let mut resolved = match Value::try_from(&run.resolved) {
        Ok(Value::Table(t)) => t,
        _ => return Err(schema("setup", "cannot be written back as TOML")),
    };
    for (k, _) in OWNED {
        resolved.remove(k);
    }
    resolved.remove("description");
    if let Some(Value::Table(env)) = resolved.get_mut("environment") {
        env.remove("stiffness");
        if env.is_empty() {
            resolved.remove("environment");
        }
    }
    Ok((run.setup, resolved))
}

fn floats(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| Value::Float(x)).collect())
}

/// The config with every value explicit: lists for the axes, the resolved plant document.
fn resolved_toml(
    c: &StabilityConfig,
    setup: Table,
    source: Option<&str>,
) -> Result<String, ScenarioError> {
    let mut t = Table::new();
    if let Some(s) = &c.title {
        t.insert("title".into(), Value::String(s.clone()));
    }
    if let Some(s) = &c.description {
        t.insert("description".into(), Value::String(s.clone()));
    }
    t.insert("setup".into(), Value::Table(setup));
    let mut g = Table::new();
    g.insert("stiffness".into(), floats(&c.stiffness));
    g.insert(
        "duty".into(),
        match &c.duty {
            DutyGrid::Grid => Value::String("grid".into()),
            DutyGrid::List(l) => floats(l),
        },
    );
    g.insert("periods".into(), floats(&c.periods));
    g.insert("delays".into(), floats(&c.delays));
    t.insert("grid".into(), Value::Table(g));
    if c.plant == PlantKind::Arm {
        let o = &c.linearisation;
        let mut l = Table::new();
        l.insert("rel_step".into(), Value::Float(o.rel_step));
        l.insert("tolerance".into(), Value::Float(o.tolerance));
        l.insert(
            "max_iterations".into(),
            Value::Integer(i64::from(o.max_iterations)),
        );
        t.insert("linearisation".into(), Value::Table(l));
    }
    let body = toml::to_string(&t).map_err(|e| schema("", e.to_string()))?;
    let from = source.map_or(String::new(), |s| {
        format!("# The plant was taken from the scenario {s}.\n")
    });
    Ok(format!(
        "# Resolved by impadm {}: every value the stability analysis used.\n{from}# Load it again with `impadm stability` to repeat the analysis.\n\n{body}",
        env!("CARGO_PKG_VERSION"),
    ))
}
