//! Loading: parse, merge `[[runs]]` over the base, apply overrides, check, fill defaults.

use crate::doc::*;
use crate::error::ScenarioError;
use crate::overrides::Override;
use impadm::control::ControllerKind;
use impadm::mass::{MassParams, MassSetup, ServoGains};
use impadm::profile::{CommandProfile, Stiffness};
use impadm::sensor::SensorParams;
use impadm::sim::SimConfig;
use impadm::target::TargetImpedance;
use impadm::{ParamError, Timing};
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
}

/// One run, ready to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The run's label (unique within the scenario).
    pub name: String,
    /// The plant, environment, command and clocks.
    pub setup: Setup,
    /// The controller.
    pub controller: ControllerKind,
    /// The run's document with every default filled in.
    pub resolved: RunDoc,
}

/// A run's physical setup.
#[derive(Debug, Clone, PartialEq)]
pub enum Setup {
    /// The 1-DOF mass.
    Mass(MassSetup),
}

/// Loads a scenario from TOML text, with command-line overrides.
pub fn load_str(text: &str, overrides: &[Override]) -> Result<Scenario, ScenarioError> {
    let mut base: Table = text
        .parse()
        .map_err(|e: toml::de::Error| ScenarioError::Syntax(e.to_string()))?;
    let (run_tables, listed) = take_runs(&mut base)?;
    check_override_targets(overrides, &run_tables)?;
    let mut runs: Vec<Run> = Vec::with_capacity(run_tables.len());
    for (i, rt) in run_tables.iter().enumerate() {
        let name = rt.get("name").and_then(Value::as_str).map(str::to_string);
        let label = match (&name, listed) {
            (Some(n), _) => n.clone(),
            (None, true) => format!("runs[{i}]"),
            (None, false) => String::new(),
        };
        let mut merged = base.clone();
        deep_merge(&mut merged, rt);
        for o in overrides
            .iter()
            .filter(|o| o.applies_to(i, name.as_deref()))
        {
            o.apply(&mut merged)?;
        }
        let run = resolve(merged, &label)?;
        if runs.iter().any(|r| r.name == run.name) {
            return Err(ScenarioError::schema(
                &label,
                "name",
                format!("two runs are named \"{}\"", run.name),
            ));
        }
        runs.push(run);
    }
    let first = runs.first().map(|r| &r.resolved);
    Ok(Scenario {
        title: first.and_then(|d| d.title.clone()),
        description: first.and_then(|d| d.description.clone()),
        runs,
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

/// Deserialises, checks and completes one run's document.
fn resolve(mut merged: Table, label: &str) -> Result<Run, ScenarioError> {
    // `[command]` without `kind` is a step.
    if let Some(Value::Table(c)) = merged.get_mut("command") {
        c.entry("kind")
            .or_insert_with(|| Value::String("step".into()));
    }
    let doc: RunDoc = serde_path_to_error::deserialize(Value::Table(merged)).map_err(|e| {
        let key = e.path().to_string();
        let key = if key == "." { String::new() } else { key };
        ScenarioError::schema(label, key, e.into_inner().message().to_string())
    })?;
    let label = doc.name.clone().unwrap_or_else(|| label.to_string());
    let invalid = |error: ParamError| ScenarioError::Invalid {
        run: label.clone(),
        error,
    };
    match doc.plant {
        PlantKind::Mass => resolve_mass(doc).map_err(invalid),
        PlantKind::Arm => Err(ScenarioError::schema(
            &label,
            "plant",
            "\"arm\" is not available in this build",
        )),
    }
}

fn missing(field: &str, requirement: &str) -> ParamError {
    ParamError {
        field: field.into(),
        value: "(not given)".into(),
        requirement: requirement.into(),
    }
}

/// The controller named by `[controller]`.
fn controller_kind(c: &ControllerDoc) -> Result<ControllerKind, ParamError> {
    Ok(match c.kind {
        ControllerKindDoc::Impedance => ControllerKind::Impedance,
        ControllerKindDoc::Admittance => ControllerKind::Admittance,
        ControllerKindDoc::Hybrid => {
            let duty = c.duty.ok_or_else(|| {
                missing(
                    "controller.duty",
                    "is required when controller.kind = \"hybrid\"",
                )
            })?;
            if !(0.0..=1.0).contains(&duty) {
                return Err(ParamError::new(
                    "controller.duty",
                    duty,
                    "must lie in [0, 1]",
                ));
            }
            ControllerKind::Hybrid { duty }
        }
    })
}

/// The clocks and sensor shared by every plant.
fn sim_config(doc: &RunDoc) -> Result<SimConfig, ParamError> {
    let sample_period = doc.timing.sample_period.unwrap_or(1e-3);
    let substeps = doc.timing.substeps.unwrap_or(10);
    let period = doc.controller.period.unwrap_or(0.02);
    let timing = Timing::new(sample_period, substeps, period).map_err(|e| {
        let section = if e.field == "switching_period" {
            "controller.period"
        } else {
            ""
        };
        if section.is_empty() {
            e.within("timing")
        } else {
            ParamError {
                field: section.into(),
                ..e
            }
        }
    })?;
    let duration = doc.duration.unwrap_or(1.0);
    let samples = timing.samples_in(duration)?;
    let cfg = SimConfig {
        timing,
        samples,
        sensor: SensorParams {
            delay: doc.sensor.delay.unwrap_or(SensorParams::NOMINAL.delay),
            noise: doc.sensor.noise.unwrap_or(SensorParams::NOMINAL.noise),
        },
        seed: doc.seed.unwrap_or(0),
        stream: 0,
        divergence_bound: doc.divergence_bound.unwrap_or(10.0),
    };
    Ok(cfg)
}

fn stiffness(doc: &EnvironmentDoc) -> Result<Stiffness, ParamError> {
    let s = doc.stiffness.as_ref().ok_or_else(|| {
        missing(
            "environment.stiffness",
            "is required: a number (N/m) or a profile table",
        )
    })?;
    let k = match s {
        StiffnessDoc::Constant(k) => Stiffness::Constant(*k),
        StiffnessDoc::Profile(p) => match p.clone() {
            StiffnessProfileDoc::Constant { value } => Stiffness::Constant(value),
            StiffnessProfileDoc::Piecewise { times, values } => {
                Stiffness::Piecewise { times, values }
            }
            StiffnessProfileDoc::Exponential {
                from,
                to,
                start,
                tau,
            } => Stiffness::Exponential {
                from,
                to,
                start,
                tau,
            },
            StiffnessProfileDoc::Ramp {
                from,
                to,
                start,
                end,
            } => Stiffness::Ramp {
                from,
                to,
                start,
                end,
            },
        },
    };
    k.validate().map_err(|e| {
        if e.field == "stiffness" {
            e.within("environment")
        } else {
            e.within("environment.stiffness")
        }
    })?;
    Ok(k)
}

fn command(doc: &CommandDoc) -> CommandProfile {
    match doc.clone() {
        CommandDoc::Step { amplitude, start } => CommandProfile::Step {
            amplitude: amplitude.unwrap_or(0.5),
            start: start.unwrap_or(0.0),
        },
        CommandDoc::Ramp {
            amplitude,
            start,
            rise,
        } => CommandProfile::Ramp {
            amplitude,
            start,
            rise,
        },
        CommandDoc::Triangle {
            amplitude,
            start,
            rise,
            fall,
        } => CommandProfile::Triangle {
            amplitude,
            start,
            rise,
            fall: fall.unwrap_or(rise),
        },
        CommandDoc::Trapezoid {
            amplitude,
            start,
            rise,
            hold,
            fall,
        } => CommandProfile::Trapezoid {
            amplitude,
            start,
            rise,
            hold,
            fall: fall.unwrap_or(rise),
        },
        CommandDoc::Steps { times, values } => CommandProfile::Steps { times, values },
    }
}

fn command_doc(c: &CommandProfile) -> CommandDoc {
    match c.clone() {
        CommandProfile::Step { amplitude, start } => CommandDoc::Step {
            amplitude: Some(amplitude),
            start: Some(start),
        },
        CommandProfile::Ramp {
            amplitude,
            start,
            rise,
        } => CommandDoc::Ramp {
            amplitude,
            start,
            rise,
        },
        CommandProfile::Triangle {
            amplitude,
            start,
            rise,
            fall,
        } => CommandDoc::Triangle {
            amplitude,
            start,
            rise,
            fall: Some(fall),
        },
        CommandProfile::Trapezoid {
            amplitude,
            start,
            rise,
            hold,
            fall,
        } => CommandDoc::Trapezoid {
            amplitude,
            start,
            rise,
            hold,
            fall: Some(fall),
        },
        CommandProfile::Steps { times, values } => CommandDoc::Steps { times, values },
    }
}

fn resolve_mass(doc: RunDoc) -> Result<Run, ParamError> {
    let controller = controller_kind(&doc.controller)?;
    let sim = sim_config(&doc)?;
    let m = doc.mass.clone().unwrap_or_default();
    let plant = MassParams {
        mass: m.mass.unwrap_or(MassParams::NOMINAL.mass),
        viscous: m.viscous.unwrap_or(MassParams::NOMINAL.viscous),
        coulomb: m.coulomb.unwrap_or(MassParams::NOMINAL.coulomb),
    };
    let inertia = doc.target.inertia.unwrap_or(0.8);
    let kd = doc.target.stiffness.unwrap_or(100.0);
    let target = TargetImpedance {
        inertia,
        stiffness: kd,
        damping: doc
            .target
            .damping
            .unwrap_or_else(|| TargetImpedance::with_damping_ratio(inertia, kd, 0.7).damping),
    };
    let kp = doc.servo.kp.unwrap_or(1e6);
    let servo = ServoGains {
        kp,
        kv: doc
            .servo
            .kv
            .unwrap_or_else(|| ServoGains::with_damping_ratio(kp, plant.mass, 0.7).kv),
    };
    let setup = MassSetup {
        plant,
        model_mass: m.model_mass.unwrap_or(0.8),
        target,
        servo,
        stiffness: stiffness(&doc.environment)?,
        command: command(&doc.command),
        sim,
    };
    setup.validate()?;
    let resolved = RunDoc {
        title: doc.title.clone(),
        description: doc.description.clone(),
        name: None,
        plant: PlantKind::Mass,
        duration: Some(sim.samples as f64 * sim.timing.sample_period),
        seed: Some(sim.seed),
        divergence_bound: Some(sim.divergence_bound),
        timing: TimingDoc {
            sample_period: Some(sim.timing.sample_period),
            substeps: Some(sim.timing.substeps),
        },
        mass: Some(MassDoc {
            mass: Some(plant.mass),
            model_mass: Some(setup.model_mass),
            viscous: Some(plant.viscous),
            coulomb: Some(plant.coulomb),
        }),
        target: TargetDoc {
            inertia: Some(target.inertia),
            stiffness: Some(target.stiffness),
            damping: Some(target.damping),
        },
        servo: ServoDoc {
            kp: Some(servo.kp),
            kv: Some(servo.kv),
        },
        controller: ControllerDoc {
            kind: doc.controller.kind,
            duty: match controller {
                ControllerKind::Hybrid { duty } => Some(duty),
                _ => None,
            },
            period: Some(sim.timing.switching_period()),
        },
        environment: doc.environment.clone(),
        command: command_doc(&setup.command),
        sensor: SensorDoc {
            delay: Some(sim.sensor.delay),
            noise: Some(sim.sensor.noise),
        },
    };
    let name = doc.name.clone().unwrap_or_else(|| controller.label());
    let resolved = RunDoc {
        name: Some(name.clone()),
        ..resolved
    };
    Ok(Run {
        name,
        setup: Setup::Mass(setup),
        controller,
        resolved,
    })
}
