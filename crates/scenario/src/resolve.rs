//! From a run's document to the core's setups: defaults per plant, checks, and the resolved
//! document that names every value used.

use crate::adaptive;
use crate::doc::*;
use crate::weights::{WeightsFile, parse_map_csv};
use impadm::ParamError;
use impadm::Timing;
use impadm::arm::{ArmParams, ArmServo, ArmSetup, ArmTarget, JointFriction};
use impadm::contact::Contact;
use impadm::control::{ControllerSpec, FullDuty, Mixing};
use impadm::error::finite;
use impadm::estimate::Axis;
use impadm::mass::{MassParams, MassSetup, ServoGains};
use impadm::policy::{FixedDuty, MapPolicy, Policy};
use impadm::profile::{CommandProfile, Stiffness};
use impadm::safety::SafetyParams;
use impadm::sensor::SensorParams;
use impadm::sim::{GlitchKind, SensorGlitch, SimConfig};
use impadm::target::TargetImpedance;
use nalgebra::Vector2;
use std::path::Path;

use crate::load::{Run, Setup};

/// Why a run's document could not be resolved.
pub(crate) enum Failure {
    /// A value fails its requirement.
    Param(ParamError),
    /// A file the document names could not be used.
    File {
        key: String,
        path: String,
        message: String,
    },
}

impl From<ParamError> for Failure {
    fn from(e: ParamError) -> Self {
        Failure::Param(e)
    }
}

fn missing(field: &str, requirement: &str) -> ParamError {
    ParamError {
        field: field.into(),
        value: "(not given)".into(),
        requirement: requirement.into(),
    }
}

fn not_for(section: &str, plant: &str, hint: &str) -> ParamError {
    ParamError {
        field: section.into(),
        value: "(given)".into(),
        requirement: format!("does not apply to plant = \"{plant}\"{hint}"),
    }
}

/// The clocks and sensor shared by every plant.
fn sim_config(doc: &RunDoc, default_bound: f64) -> Result<SimConfig, ParamError> {
    let sample_period = doc.timing.sample_period.unwrap_or(1e-3);
    let substeps = doc.timing.substeps.unwrap_or(10);
    let period = doc.controller.period.unwrap_or(0.02);
    let timing = Timing::new(sample_period, substeps, period).map_err(|e| {
        if e.field == "switching_period" {
            ParamError {
                field: "controller.period".into(),
                ..e
            }
        } else {
            e.within("timing")
        }
    })?;
    let timing = Timing {
        full_duty: match doc.controller.full_duty {
            None | Some(FullDutyDoc::Admittance) => FullDuty::Admittance,
            Some(FullDutyDoc::Reset) => FullDuty::Reset,
        },
        mixing: match doc.controller.kind {
            ControllerKindDoc::Averaged => Mixing::Average,
            _ => Mixing::Switch,
        },
        ..timing
    };
    let duration = doc.duration.unwrap_or(1.0);
    let samples = timing.samples_in(duration)?;
    Ok(SimConfig {
        timing,
        samples,
        sensor: SensorParams {
            delay: doc.sensor.delay.unwrap_or(SensorParams::NOMINAL.delay),
            noise: doc.sensor.noise.unwrap_or(SensorParams::NOMINAL.noise),
        },
        seed: doc.seed.unwrap_or(0),
        stream: 0,
        divergence_bound: doc.divergence_bound.unwrap_or(default_bound),
        glitch: doc.sensor.glitch.as_ref().map(|g| SensorGlitch {
            kind: match g.kind {
                GlitchKindDoc::Nan => GlitchKind::Nan,
                GlitchKindDoc::Freeze => GlitchKind::Freeze,
            },
            start: g.start,
            duration: g.duration,
        }),
    })
}

/// The `[safety]` table as the core's parameters (checked with the setup).
fn safety(doc: &RunDoc) -> SafetyParams {
    let Some(d) = &doc.safety else {
        return SafetyParams::OFF;
    };
    SafetyParams {
        effort_limit: d.effort_limit,
        setpoint_velocity_limit: d.setpoint_velocity_limit,
        setpoint_acceleration_limit: d.setpoint_acceleration_limit,
        duty_step_limit: d.duty_step_limit,
        stale_after: d.stale_after,
        recover_after: d.recover_after,
        force_filter: d.force_filter,
        retarget_time: d.retarget_time.unwrap_or(SafetyParams::OFF.retarget_time),
    }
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
            StiffnessProfileDoc::Exponentials {
                initial,
                times,
                values,
                tau,
            } => Stiffness::Exponentials(impadm::profile::Exponentials::new(
                initial, times, values, tau,
            )),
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

/// The contact law of `[environment]` (MODEL §6a); the core checks the values, this the keys
/// that apply only to some laws.
fn contact(doc: &EnvironmentDoc) -> Result<Contact, ParamError> {
    let kind = doc.contact.unwrap_or(ContactDoc::Bilateral);
    let only = |key: &str, value: Option<f64>, laws: &str| -> Result<(), ParamError> {
        match value {
            Some(v) => Err(ParamError::new(
                format!("environment.{key}"),
                v,
                format!("applies only to environment.contact = {laws}"),
            )),
            None => Ok(()),
        }
    };
    let damping = doc.damping.unwrap_or(0.0);
    let gap = doc.gap.unwrap_or(0.0);
    let c = match kind {
        ContactDoc::Bilateral => {
            let unilateral = "\"spring_damper\" or \"hunt_crossley\" (a unilateral wall)";
            only("damping", doc.damping, unilateral)?;
            only("gap", doc.gap, unilateral)?;
            only("exponent", doc.exponent, "\"hunt_crossley\"")?;
            Contact::BILATERAL
        }
        ContactDoc::SpringDamper => {
            only("exponent", doc.exponent, "\"hunt_crossley\"")?;
            Contact::spring_damper(damping, gap)
        }
        ContactDoc::HuntCrossley => {
            Contact::hunt_crossley(damping, doc.exponent.unwrap_or(1.0), gap)
        }
    };
    c.validate().map_err(|e| e.within("environment"))?;
    Ok(c)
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

fn target(doc: &TargetDoc, default_inertia: f64) -> TargetImpedance {
    let inertia = doc.inertia.unwrap_or(default_inertia);
    let kd = doc.stiffness.unwrap_or(100.0);
    TargetImpedance {
        inertia,
        stiffness: kd,
        damping: doc
            .damping
            .unwrap_or_else(|| TargetImpedance::with_damping_ratio(inertia, kd, 0.7).damping),
    }
}

fn target_doc(t: &TargetImpedance) -> TargetDoc {
    TargetDoc {
        inertia: Some(t.inertia),
        stiffness: Some(t.stiffness),
        damping: Some(t.damping),
    }
}

fn read_file(key: &str, name: &str, base: &Path) -> Result<(String, String), Failure> {
    let path = base.join(name);
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(&path).map_err(|e| Failure::File {
        key: key.into(),
        path: shown.clone(),
        message: format!("cannot read: {e}"),
    })?;
    let abs = std::fs::canonicalize(&path).map_or(shown, |p| p.display().to_string());
    Ok((text, abs))
}

/// The map file `controller.map` names (`requirement` if it is missing); its absolute path goes
/// into the resolved document.
fn map_file(
    c: &ControllerDoc,
    base: &Path,
    requirement: &str,
    out: &mut ControllerDoc,
) -> Result<impadm::policy::DutyMap, Failure> {
    let name = c
        .map
        .as_deref()
        .ok_or_else(|| missing("controller.map", requirement))?;
    let (text, abs) = read_file("controller.map", name, base)?;
    let map = parse_map_csv(&text).map_err(|m| Failure::File {
        key: "controller.map".into(),
        path: abs.clone(),
        message: m,
    })?;
    out.map = Some(abs);
    Ok(map)
}

/// The controller named by `[controller]`, and its resolved document.
fn controller(
    c: &ControllerDoc,
    plant: PlantKind,
    base: &Path,
    known: &Stiffness,
    ctx: &adaptive::Context,
) -> Result<(ControllerSpec, ControllerDoc), Failure> {
    let mut out = ControllerDoc {
        kind: c.kind,
        period: c.period,
        ..ControllerDoc::default()
    };
    let spec = match c.kind {
        ControllerKindDoc::Impedance => ControllerSpec::Impedance,
        ControllerKindDoc::Admittance => ControllerSpec::Admittance,
        ControllerKindDoc::Hybrid | ControllerKindDoc::Averaged => {
            let policy = match c.policy {
                Some(p) => p,
                None => match (c.duty.is_some(), c.map.is_some(), c.weights.is_some()) {
                    (_, false, true) if c.duty.is_none() => PolicyDoc::Neural,
                    (false, true, false) if c.estimator.is_some() => PolicyDoc::Estimated,
                    (false, true, false) => PolicyDoc::Map,
                    (true, false, false) => PolicyDoc::Fixed,
                    (false, false, false) => {
                        return Err(missing(
                            "controller.duty",
                            "is required when controller.kind = \"hybrid\" or \"averaged\" (or give controller.map or controller.weights)",
                        )
                        .into());
                    }
                    _ => {
                        return Err(ParamError {
                            field: "controller".into(),
                            value: "(several of duty, map, weights)".into(),
                            requirement: "give one of them, or choose with controller.policy"
                                .into(),
                        }
                        .into());
                    }
                },
            };
            out.policy = Some(policy);
            if c.estimator.is_some() && policy != PolicyDoc::Estimated {
                return Err(ParamError {
                    field: "controller.estimator".into(),
                    value: "(given)".into(),
                    requirement: format!(
                        "applies only to controller.policy = \"estimated\" (the policy here is {})",
                        policy.quoted()
                    ),
                }
                .into());
            }
            let spec = match policy {
                PolicyDoc::Fixed => {
                    let duty = c.duty.ok_or_else(|| {
                        missing(
                            "controller.duty",
                            "is required when controller.policy = \"fixed\"",
                        )
                    })?;
                    if !(0.0..=1.0).contains(&duty) {
                        return Err(
                            ParamError::new("controller.duty", duty, "must lie in [0, 1]").into(),
                        );
                    }
                    out.duty = Some(duty);
                    ControllerSpec::Hybrid(Policy::Fixed(FixedDuty(duty)))
                }
                PolicyDoc::Map => {
                    let map = map_file(
                        c,
                        base,
                        "is required when controller.policy = \"map\"",
                        &mut out,
                    )?;
                    ControllerSpec::Hybrid(Policy::Map(MapPolicy {
                        map,
                        stiffness: known.clone(),
                    }))
                }
                PolicyDoc::Neural => {
                    let name = c.weights.as_deref().ok_or_else(|| {
                        missing(
                            "controller.weights",
                            "is required when controller.policy = \"neural\"",
                        )
                    })?;
                    let (text, abs) = read_file("controller.weights", name, base)?;
                    let (_, net) = WeightsFile::parse(&text, plant).map_err(|m| Failure::File {
                        key: "controller.weights".into(),
                        path: abs.clone(),
                        message: m,
                    })?;
                    out.weights = Some(abs);
                    ControllerSpec::Hybrid(Policy::Neural(net))
                }
                PolicyDoc::Estimated => {
                    let map = map_file(
                        c,
                        base,
                        "is required when controller.policy = \"estimated\" (the map the estimate is read in)",
                        &mut out,
                    )?;
                    let (p, doc) = adaptive::estimated(&c.estimator.unwrap_or_default(), map, ctx)?;
                    out.estimator = Some(doc);
                    ControllerSpec::Hybrid(p)
                }
            };
            match (&c.supervisor, spec) {
                (Some(sd), ControllerSpec::Hybrid(p)) => {
                    let (p, doc) = adaptive::supervised(sd, p, ctx)?;
                    out.supervisor = Some(doc);
                    ControllerSpec::Hybrid(p)
                }
                (_, spec) => spec,
            }
        }
    };
    if c.kind == ControllerKindDoc::Averaged && c.full_duty == Some(FullDutyDoc::Reset) {
        return Err(ParamError {
            field: "controller.full_duty".into(),
            value: "\"reset\"".into(),
            requirement: "applies only to controller.kind = \"hybrid\" (averaged control has no switch to reset)".into(),
        }
        .into());
    }
    if c.supervisor.is_some()
        && !matches!(
            c.kind,
            ControllerKindDoc::Hybrid | ControllerKindDoc::Averaged
        )
    {
        return Err(ParamError {
            field: "controller.supervisor".into(),
            value: "(given)".into(),
            requirement: "applies only to controller.kind = \"hybrid\" (for admittance that backs off, use kind = \"hybrid\" with duty = 1)".into(),
        }
        .into());
    }
    Ok((spec, out))
}

/// Fields common to both plants' resolved documents.
fn resolved_common(
    doc: &RunDoc,
    sim: &SimConfig,
    controller: ControllerDoc,
    setup_command: &CommandProfile,
) -> RunDoc {
    RunDoc {
        title: doc.title.clone(),
        description: doc.description.clone(),
        name: None,
        plant: doc.plant,
        duration: Some(sim.samples as f64 * sim.timing.sample_period),
        seed: Some(sim.seed),
        divergence_bound: Some(sim.divergence_bound),
        timing: TimingDoc {
            sample_period: Some(sim.timing.sample_period),
            substeps: Some(sim.timing.substeps),
        },
        mass: None,
        arm: None,
        model: None,
        target: TargetDoc::default(),
        servo: ServoDoc::default(),
        controller: ControllerDoc {
            period: Some(sim.timing.switching_period()),
            full_duty: match sim.timing.full_duty {
                FullDuty::Admittance => None,
                FullDuty::Reset => Some(FullDutyDoc::Reset),
            },
            ..controller
        },
        environment: doc.environment.clone(),
        command: command_doc(setup_command),
        sensor: SensorDoc {
            delay: Some(sim.sensor.delay),
            noise: Some(sim.sensor.noise),
            glitch: doc.sensor.glitch.clone(),
        },
        safety: doc.safety.as_ref().map(|d| SafetyDoc {
            retarget_time: Some(d.retarget_time.unwrap_or(SafetyParams::OFF.retarget_time)),
            ..d.clone()
        }),
    }
}

fn finish(doc: &RunDoc, setup: Setup, controller: ControllerSpec, resolved: RunDoc) -> Run {
    let name = doc.name.clone().unwrap_or_else(|| {
        let label = controller.label();
        match doc.controller.kind {
            ControllerKindDoc::Averaged => label.replacen("hybrid", "averaged", 1),
            _ => label,
        }
    });
    Run {
        name: name.clone(),
        setup,
        controller,
        resolved: RunDoc {
            name: Some(name),
            ..resolved
        },
    }
}

pub(crate) fn resolve_mass(doc: RunDoc, base: &Path) -> Result<Run, Failure> {
    if doc.arm.is_some() {
        return Err(not_for("arm", "mass", "").into());
    }
    if doc.model.is_some() {
        return Err(not_for(
            "model",
            "mass",
            "; the mass's model mass is mass.model_mass",
        )
        .into());
    }
    if doc.environment.angle_deg.is_some() {
        return Err(not_for("environment.angle_deg", "mass", "").into());
    }
    let sim = sim_config(&doc, 10.0)?;
    let m = doc.mass.clone().unwrap_or_default();
    let plant = MassParams {
        mass: m.mass.unwrap_or(MassParams::NOMINAL.mass),
        viscous: m.viscous.unwrap_or(MassParams::NOMINAL.viscous),
        coulomb: m.coulomb.unwrap_or(MassParams::NOMINAL.coulomb),
    };
    let target = target(&doc.target, 0.8);
    let kp = doc.servo.kp.unwrap_or(1e6);
    let servo = ServoGains {
        kp,
        kv: doc
            .servo
            .kv
            .unwrap_or_else(|| ServoGains::with_damping_ratio(kp, plant.mass, 0.7).kv),
    };
    let stiffness = stiffness(&doc.environment)?;
    let ctx = adaptive::Context {
        axis: Axis::MASS,
        sensor: sim.sensor,
        sample_period: sim.timing.sample_period,
    };
    let (spec, controller_doc) =
        controller(&doc.controller, PlantKind::Mass, base, &stiffness, &ctx)?;
    let setup = MassSetup {
        plant,
        model_mass: m.model_mass.unwrap_or(0.8),
        target,
        servo,
        stiffness,
        contact: contact(&doc.environment)?,
        command: command(&doc.command),
        sim,
        safety: safety(&doc),
    };
    setup.validate()?;
    let resolved = RunDoc {
        mass: Some(MassDoc {
            mass: Some(plant.mass),
            model_mass: Some(setup.model_mass),
            viscous: Some(plant.viscous),
            coulomb: Some(plant.coulomb),
        }),
        target: target_doc(&target),
        servo: ServoDoc {
            kp: Some(servo.kp),
            kv: Some(servo.kv),
        },
        ..resolved_common(&doc, &sim, controller_doc, &setup.command)
    };
    Ok(finish(&doc, Setup::Mass(setup), spec, resolved))
}

/// Core field names of the arm in radians → the scenario's degree keys.
/// The core's field names for the arm as the scenario file spells them; `scales` are the
/// `[model]` scales the model's masses came from (`model.point_mass_1` is
/// `point_mass_scale × arm.point_mass_1`, so the error names the scale and its value).
fn arm_field(e: ParamError, scales: (f64, f64, f64)) -> ParamError {
    let deg = |e: ParamError, field: &str| {
        let value = e
            .value
            .parse::<f64>()
            .map_or(e.value.clone(), |v| format!("{}", v.to_degrees()));
        ParamError {
            field: field.into(),
            value,
            ..e
        }
    };
    match e.field.as_str() {
        "arm.initial_angle_1" => deg(e, "arm.initial_angle_1_deg"),
        "arm.initial_angle_2" => deg(e, "arm.initial_angle_2_deg"),
        "environment.angle" => deg(e, "environment.angle_deg"),
        f if f.starts_with("model.") => {
            let (key, scale) = match f {
                "model.point_mass_1" | "model.point_mass_2" => ("point_mass_scale", scales.0),
                "model.link_mass_1" | "model.link_mass_2" => ("link_mass_scale", scales.1),
                "model.motor_inertia_1" | "model.motor_inertia_2" => {
                    ("motor_inertia_scale", scales.2)
                }
                _ => return e,
            };
            let arm = f.trim_start_matches("model.");
            ParamError {
                field: format!("model.{key}"),
                value: format!("{scale}"),
                requirement: format!(
                    "{} (it scales arm.{arm} into the model's {arm})",
                    e.requirement
                ),
            }
        }
        // One gain for both joints in the scenario.
        "servo.kp_1" | "servo.kp_2" => ParamError {
            field: "servo.kp".into(),
            ..e
        },
        "servo.kv_1" | "servo.kv_2" => ParamError {
            field: "servo.kv".into(),
            ..e
        },
        // The scenario's [target] is isotropic: both directions come from the same fields.
        f if f.starts_with("target.normal.") || f.starts_with("target.tangential.") => {
            let name = f.rsplit('.').next().unwrap_or(f);
            ParamError {
                field: format!("target.{name}"),
                ..e
            }
        }
        _ => e,
    }
}

pub(crate) fn resolve_arm(doc: RunDoc, base: &Path) -> Result<Run, Failure> {
    if doc.mass.is_some() {
        return Err(not_for(
            "mass",
            "arm",
            "; the arm's parameters are in [arm] and [model]",
        )
        .into());
    }
    let sim = sim_config(&doc, 1.0)?;
    let a = doc.arm.clone().unwrap_or_default();
    let n = ArmParams::NOMINAL;
    let arm = ArmParams {
        point_mass_1: a.point_mass_1.unwrap_or(n.point_mass_1),
        point_mass_2: a.point_mass_2.unwrap_or(n.point_mass_2),
        link_mass_1: a.link_mass_1.unwrap_or(n.link_mass_1),
        link_mass_2: a.link_mass_2.unwrap_or(n.link_mass_2),
        link_length_1: a.link_length_1.unwrap_or(n.link_length_1),
        link_length_2: a.link_length_2.unwrap_or(n.link_length_2),
        motor_inertia_1: a.motor_inertia_1.unwrap_or(n.motor_inertia_1),
        motor_inertia_2: a.motor_inertia_2.unwrap_or(n.motor_inertia_2),
        gravity: a.gravity.unwrap_or(n.gravity),
    };
    let friction = JointFriction {
        viscous: a.viscous.unwrap_or(JointFriction::NOMINAL.viscous),
        coulomb: a.coulomb.unwrap_or(JointFriction::NOMINAL.coulomb),
    };
    let q1 = finite(
        "arm.initial_angle_1_deg",
        a.initial_angle_1_deg.unwrap_or(90.0),
    )?;
    let q2 = finite(
        "arm.initial_angle_2_deg",
        a.initial_angle_2_deg.unwrap_or(-120.0),
    )?;
    let angle = finite(
        "environment.angle_deg",
        doc.environment.angle_deg.unwrap_or(45.0),
    )?;
    let md = doc.model.clone().unwrap_or_default();
    let scales = (
        finite("model.point_mass_scale", md.point_mass_scale.unwrap_or(0.8))?,
        finite("model.link_mass_scale", md.link_mass_scale.unwrap_or(0.9))?,
        finite(
            "model.motor_inertia_scale",
            md.motor_inertia_scale.unwrap_or(0.8),
        )?,
    );
    let target = target(&doc.target, 1.0);
    let kp = doc.servo.kp.unwrap_or(1e6);
    let kv = doc.servo.kv.unwrap_or(500.0);
    let stiffness = stiffness(&doc.environment)?;
    let ctx = adaptive::Context {
        // The wall's normal n̂ = (cos α, −sin α) (MODEL §5).
        axis: Axis::arm([angle.to_radians().cos(), -angle.to_radians().sin()]),
        sensor: sim.sensor,
        sample_period: sim.timing.sample_period,
    };
    let (spec, controller_doc) =
        controller(&doc.controller, PlantKind::Arm, base, &stiffness, &ctx)?;
    let setup = ArmSetup {
        arm,
        friction,
        initial: Vector2::new(q1.to_radians(), q2.to_radians()),
        model: arm.scaled(scales.0, scales.1, scales.2),
        target: ArmTarget::isotropic(target),
        servo: ArmServo {
            kp: Vector2::new(kp, kp),
            kv: Vector2::new(kv, kv),
        },
        wall_angle: angle.to_radians(),
        stiffness,
        contact: contact(&doc.environment)?,
        command: command(&doc.command),
        sim,
        safety: safety(&doc),
    };
    setup.validate().map_err(|e| arm_field(e, scales))?;
    let resolved = RunDoc {
        arm: Some(ArmDoc {
            point_mass_1: Some(arm.point_mass_1),
            point_mass_2: Some(arm.point_mass_2),
            link_mass_1: Some(arm.link_mass_1),
            link_mass_2: Some(arm.link_mass_2),
            link_length_1: Some(arm.link_length_1),
            link_length_2: Some(arm.link_length_2),
            motor_inertia_1: Some(arm.motor_inertia_1),
            motor_inertia_2: Some(arm.motor_inertia_2),
            gravity: Some(arm.gravity),
            viscous: Some(friction.viscous),
            coulomb: Some(friction.coulomb),
            initial_angle_1_deg: Some(q1),
            initial_angle_2_deg: Some(q2),
        }),
        model: Some(ArmModelDoc {
            point_mass_scale: Some(scales.0),
            link_mass_scale: Some(scales.1),
            motor_inertia_scale: Some(scales.2),
        }),
        target: target_doc(&target),
        servo: ServoDoc {
            kp: Some(kp),
            kv: Some(kv),
        },
        environment: EnvironmentDoc {
            angle_deg: Some(angle),
            ..doc.environment.clone()
        },
        ..resolved_common(&doc, &sim, controller_doc, &setup.command)
    };
    Ok(finish(&doc, Setup::Arm(setup), spec, resolved))
}
