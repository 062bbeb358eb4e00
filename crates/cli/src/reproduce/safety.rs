//! Section 10, the safety layer (issue 17, MODEL §17): a sensor fault that makes the unguarded
//! run diverge, survived with the guard; each guard made to act; the force filter's delay in
//! the exact stability map.

use super::Ctx;
use super::experiments::claim;
use super::report::{FigureRef, Section, Table};
use crate::simulate::load_scenario;
use anyhow::{Context, Result, anyhow, bail};
use impadm::RunLabel;
use impadm::control::{Controller, ControllerSpec};
use impadm::mass::{MassIo, MassPlant, MassSetup};
use impadm::plant::{Command, IoCommand};
use impadm::safety::{FaultKind, GuardActivity, GuardRecord, SafetyFault, SafetyParams, guarded};
use impadm::sim::{FnObserver, GlitchKind, Outcome, Sample, SensorGlitch};
use impadm::stability::{max_stable_duty, period_map};
use impadm::target::TargetImpedance;
use impadm::train::Spread;
use impadm_plot::{Figure, Panel, Series, save_figure};
use impadm_scenario::{Run, Setup};
use rayon::prelude::*;

const SCENARIOS: [(&str, &str); 2] = [
    ("1-DOF", "scenarios/safety_mass_glitch.toml"),
    ("arm", "scenarios/safety_arm_glitch.toml"),
];
const MASS_INPUTS: &str = impadm::mass::POLICY_INPUTS;
const ISSUE: &str = "Issue 17's requirement (the thesis has no safety layer; libfranka and ros2_control have these guards).";

/// One run's result with the guard's record (`None` for an unguarded run).
struct Guarded {
    outcome: Outcome,
    record: Option<GuardRecord>,
    /// `(t, x − x_r, n)` per sample, when asked for.
    trace: Vec<(f64, f64, f64)>,
}

/// Runs `run` as the scenario says (in the safety layer when it configures one, with the
/// guard's record), keeping the trace if `trace`.
fn run_guarded(run: &Run, trace: bool) -> Result<Guarded> {
    let mut t = Vec::new();
    let mut keep = |time: f64, err: f64, duty: f64| {
        if trace {
            t.push((time, err, duty));
        }
    };
    let (outcome, record) = match &run.setup {
        Setup::Mass(s) => s.run_spec_record(
            &run.controller,
            &mut FnObserver(|x: &Sample<'_, MassPlant>| {
                keep(x.t, x.position - x.reference, x.duty)
            }),
        )?,
        Setup::Arm(s) => s.run_spec_record(
            &run.controller,
            &mut FnObserver(|x: &Sample<'_, impadm::arm::ArmPlant>| {
                keep(x.t, x.position - x.reference, x.duty)
            }),
        )?,
    };
    Ok(Guarded {
        outcome,
        record,
        trace: t,
    })
}

fn run_named<'a>(runs: &'a [Run], prefix: &str, rel: &str) -> Result<&'a Run> {
    runs.iter()
        .find(|r| r.name.starts_with(prefix))
        .ok_or_else(|| anyhow!("{rel}: no run named \"{prefix} …\""))
}

/// The commands of a 1-DOF run under `c`.
fn commands(
    s: &MassSetup,
    c: &mut impl Controller<MassIo>,
) -> (Vec<IoCommand<MassIo>>, Vec<f64>, Outcome) {
    let mut cmds = Vec::new();
    let mut duty = Vec::new();
    let out = s.run_with(
        c,
        &mut FnObserver(|x: &Sample<'_, MassPlant>| {
            if let Some(u) = x.command {
                cmds.push(*u);
                duty.push(x.duty);
            }
        }),
    );
    (cmds, duty, out)
}

fn peak_effort(c: &[IoCommand<MassIo>]) -> f64 {
    c.iter()
        .filter_map(|u| match u {
            Command::Effort(e) => Some(e.abs()),
            _ => None,
        })
        .fold(0.0, f64::max)
}

fn peak_setpoint_speed(c: &[IoCommand<MassIo>], dt: f64) -> f64 {
    let x: Vec<f64> = c
        .iter()
        .filter_map(|u| match u {
            Command::Setpoint(sp) => Some(sp.x),
            _ => None,
        })
        .collect();
    x.windows(2)
        .fold(0.0, |m, w| m.max(((w[1] - w[0]) / dt).abs()))
}

fn cost_text(o: &Outcome) -> String {
    o.cost.map_or_else(
        || format!("— ({})", o.label.as_str()),
        |j| format!("{j:.3e}"),
    )
}

/// 10. The safety layer.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "safety";
    let dir = ctx.section_dir(id)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let mut s = Section {
        id: id.into(),
        title: "10. The safety layer: guards around any controller".into(),
        figures_of_thesis: "none (issue 17; MODEL §17)".into(),
        text: format!(
            "A controller that meets hardware needs guards: impadm's safety layer wraps any controller ([safety] in a scenario, impadm_controller_set_safety in C; docs/MODEL.md §17) and is itself a controller, so the same code runs in simulation, in Python, in C and in a deployment loop. Per sample it checks the measurements (finite, and a force no older than stale_after), filters the force if asked (a first-order low-pass), runs the controller — or, while a fault is latched, the fallback: the impedance law of the same laws on the last good measurements — and bounds the command (effort saturation, the set-point's speed and acceleration). Inside the hybrid it bounds the duty's change per switching period, and a change of the desired impedance while running ramps instead of jumping. Below: a sensor fault, a 50 ms burst of NaN in the measured force from 0.4 s, on the trained network at 2100 N/m ({n} fresh noise seeds {a} … {b}; scenarios/safety_*_glitch.toml); each guard made to act on the 1-DOF plant (seed 1001); and the force filter in the exact stability map.",
            n = seeds.len(),
            a = seeds.first().copied().unwrap_or(0),
            b = seeds.last().copied().unwrap_or(0),
        ),
        ..Section::default()
    };
    glitch(ctx, &mut s, &seeds, &dir, id)?;
    stale(&mut s, ctx, &seeds)?;
    guards_act(ctx, &mut s)?;
    filter(ctx, &mut s)?;
    Ok(s)
}

/// Part 1: the NaN burst on both plants over the seeds.
fn glitch(
    ctx: &Ctx,
    s: &mut Section,
    seeds: &[u64],
    dir: &std::path::Path,
    id: &str,
) -> Result<()> {
    let mut table = Table {
        caption: format!(
            "A 50 ms NaN burst in the force from 0.4 s, the trained network at 2100 N/m, {} fresh seeds",
            seeds.len()
        ),
        header: vec![
            "plant".into(),
            "run".into(),
            "finished".into(),
            "median J (m² s)".into(),
            "median J / fault-free".into(),
            "faults / recoveries per run".into(),
            "fallback samples (median)".into(),
        ],
        rows: Vec::new(),
    };
    let mut verdicts = Vec::new();
    for (label, rel) in SCENARIOS {
        let path = ctx.data(rel);
        let bar = ctx.task(&format!("noise seeds of {rel}"), seeds.len() as u64);
        let per_seed: Vec<[Guarded; 3]> = seeds
            .par_iter()
            .map(|&seed| -> Result<[Guarded; 3]> {
                let sc = load_scenario(&path, &[format!("seed={seed}")])?;
                let r = [
                    run_guarded(run_named(&sc.runs, "no fault", rel)?, false)?,
                    run_guarded(run_named(&sc.runs, "unguarded", rel)?, false)?,
                    run_guarded(run_named(&sc.runs, "guarded", rel)?, false)?,
                ];
                bar.inc(1);
                Ok(r)
            })
            .collect::<Result<_>>()
            .with_context(|| format!("the glitch study of {rel}"))?;
        let clean: Vec<f64> = per_seed
            .iter()
            .map(|r| r[0].outcome.cost.unwrap_or(f64::INFINITY))
            .collect();
        let mut finished = [0; 3];
        for (i, name) in ["no fault", "unguarded", "guarded"].iter().enumerate() {
            let costs: Vec<f64> = per_seed.iter().filter_map(|r| r[i].outcome.cost).collect();
            finished[i] = costs.len();
            let ratios: Vec<f64> = per_seed
                .iter()
                .zip(&clean)
                .filter_map(|(r, c)| r[i].outcome.cost.map(|j| j / c))
                .collect();
            let records: Vec<GuardActivity> = per_seed
                .iter()
                .filter_map(|r| r[i].record.map(|g| g.activity))
                .collect();
            let fr = if records.is_empty() {
                "—".to_string()
            } else {
                let f: Vec<f64> = records.iter().map(|a| a.faults as f64).collect();
                let rc: Vec<f64> = records.iter().map(|a| a.recoveries as f64).collect();
                format!(
                    "{:.0} / {:.0}",
                    Spread::of(&f).median,
                    Spread::of(&rc).median
                )
            };
            let fb = if records.is_empty() {
                "—".to_string()
            } else {
                let f: Vec<f64> = records.iter().map(|a| a.fallback as f64).collect();
                format!("{:.0}", Spread::of(&f).median)
            };
            table.rows.push(vec![
                label.into(),
                (*name).into(),
                format!("{}/{}", costs.len(), seeds.len()),
                if costs.is_empty() {
                    "—".into()
                } else {
                    format!("{:.3e}", Spread::of(&costs).median)
                },
                if ratios.is_empty() {
                    "—".into()
                } else {
                    format!("{:.3}", Spread::of(&ratios).median)
                },
                fr,
                fb,
            ]);
        }
        let ratios: Vec<f64> = per_seed
            .iter()
            .zip(&clean)
            .filter_map(|(r, c)| r[2].outcome.cost.map(|j| j / c))
            .collect();
        let worst = ratios.iter().copied().fold(0.0_f64, f64::max);
        let unguarded_diverged = per_seed
            .iter()
            .all(|r| r[1].outcome.label == RunLabel::Diverged);
        let faults_right = per_seed.iter().all(|r| {
            r[2].record
                .is_some_and(|g| g.activity.faults == 1 && g.activity.recoveries == 1)
        });
        verdicts.push((
            label,
            unguarded_diverged,
            finished[2] == seeds.len(),
            worst,
            faults_right,
        ));
        // The figure for the first seed of the 1-DOF plant.
        if label == "1-DOF" {
            let sc = load_scenario(&path, &[format!("seed={}", seeds[0])])?;
            // The unguarded run is drawn last, on top: it ends at the first NaN.
            let runs: Vec<(String, Guarded)> = ["no fault", "guarded", "unguarded"]
                .iter()
                .map(|p| -> Result<(String, Guarded)> {
                    let r = run_named(&sc.runs, p, rel)?;
                    Ok((r.name.clone(), run_guarded(r, true)?))
                })
                .collect::<Result<_>>()?;
            let series = |f: &dyn Fn(&(f64, f64, f64)) -> f64| -> Vec<Series> {
                runs.iter()
                    .enumerate()
                    .map(|(i, (name, g))| Series {
                        color: Some(i),
                        dashed: i == 0,
                        ..Series::new(
                            name.clone(),
                            g.trace.iter().map(|p| p.0).collect(),
                            g.trace.iter().map(f).collect(),
                        )
                    })
                    .collect()
            };
            let png = dir.join("glitch_mass.png");
            save_figure(
                &Figure {
                    title: format!("1-DOF, 2100 N/m, the trained network, seed {}: a NaN force burst at 0.40–0.45 s", seeds[0]),
                    x_label: "t (s)".into(),
                    panels: vec![
                        Panel {
                            y_label: "x − x_r (mm)".into(),
                            series: {
                                let mut v = series(&|p| 1e3 * p.1);
                                let (lo, hi) = runs
                                    .iter()
                                    .flat_map(|(_, g)| g.trace.iter().map(|p| 1e3 * p.1))
                                    .filter(|e| e.is_finite())
                                    .fold((0.0_f64, 0.0_f64), |(a, b), e| (a.min(e), b.max(e)));
                                for (i, t) in [0.40, 0.45].into_iter().enumerate() {
                                    v.push(Series {
                                        dashed: true,
                                        color: Some(7),
                                        ..Series::new(
                                            if i == 0 { "NaN burst" } else { "" },
                                            vec![t, t],
                                            vec![lo, hi],
                                        )
                                    });
                                }
                                v
                            },
                            y_range: None,
                        },
                        Panel {
                            y_label: "duty n".into(),
                            series: series(&|p| p.2),
                            y_range: Some((-0.05, 1.05)),
                        },
                    ],
                    size: Some((900, 700)),
                },
                &png,
                &png.with_extension("svg"),
            )
            .map_err(|e| anyhow!("{e}"))?;
            s.figures.push(FigureRef {
                svg: format!("{id}/glitch_mass.svg"),
                png: format!("{id}/glitch_mass.png"),
                caption: "x − x_r and the duty of three runs on the same noise: without a fault, with the burst and the guard, and with the burst unguarded (its trace ends at 0.401 s, diverged). The guarded run holds the impedance law (n = 0) through the burst and 0.1 s after it, then the network resumes".into(),
            });
        }
    }
    s.tables.push(table);
    let text: Vec<String> = verdicts
        .iter()
        .map(|(l, u, g, w, f)| {
            format!(
                "{l}: unguarded diverged on every seed: {}; guarded finished on every seed: {}; one fault and one recovery per guarded run: {}; worst guarded J / fault-free J {w:.3}",
                yes(*u),
                yes(*g),
                yes(*f)
            )
        })
        .collect();
    s.claims.push(claim(
        "A 50 ms NaN burst in the measured force makes the unguarded network run diverge on every seed, on both plants; with the guard every run finishes, with exactly one fault and one recovery, and J within 1.5× of the fault-free run on every seed.",
        ISSUE,
        text.join("; "),
        verdicts.iter().all(|(_, u, g, w, f)| *u && *g && *f && *w < 1.5),
    ));
    Ok(())
}

fn yes(b: bool) -> &'static str {
    if b { "yes" } else { "no" }
}

/// Part 2: a frozen force, detected as stale.
fn stale(s: &mut Section, ctx: &Ctx, seeds: &[u64]) -> Result<()> {
    let rel = SCENARIOS[0].1;
    let path = ctx.data(rel);
    let limit = 0.0055;
    let rows: Vec<(Outcome, Outcome, Option<SafetyFault>, f64)> = seeds
        .par_iter()
        .map(|&seed| -> Result<_> {
            let sc = load_scenario(&path, &[format!("seed={seed}")])?;
            let base = run_named(&sc.runs, "no fault", rel)?;
            let Setup::Mass(m) = &base.setup else {
                bail!("{rel}: not a 1-DOF scenario");
            };
            let mut frozen = m.clone();
            frozen.sim.glitch = Some(SensorGlitch {
                kind: GlitchKind::Freeze,
                start: 0.4,
                duration: 0.05,
            });
            let bare = frozen.run_spec(&base.controller, &mut ())?;
            frozen.safety = SafetyParams {
                stale_after: Some(limit),
                recover_after: Some(0.1),
                ..SafetyParams::OFF
            };
            let (out, record) = frozen.run_spec_record(&base.controller, &mut ())?;
            let tripped = record.and_then(|g| g.last_fault);
            Ok((bare, out, tripped, frozen.sim.timing.sample_period))
        })
        .collect::<Result<_>>()?;
    // Every seed trips at the first sample past 0.4 s + stale_after, on a stale force.
    let detected = rows.iter().all(|(_, _, f, dt)| {
        f.is_some_and(|f| {
            matches!(f.kind, FaultKind::Stale(_))
                && f.time > 0.4 + limit - 1e-9
                && f.time <= 0.4 + limit + dt + 1e-9
        })
    });
    let tripped = rows[0].2;
    let bare: Vec<f64> = rows.iter().filter_map(|r| r.0.cost).collect();
    let guard: Vec<f64> = rows.iter().filter_map(|r| r.1.cost).collect();
    s.tables.push(Table {
        caption: format!("The force frozen at its 0.4 s value for 50 ms (a stale sensor), 1-DOF, {} seeds; the guard with stale_after = {:.1} ms and recovery after 0.1 s", seeds.len(), limit * 1e3),
        header: vec!["run".into(), "finished".into(), "median J (m² s)".into()],
        rows: vec![
            vec!["unguarded".into(), format!("{}/{}", bare.len(), seeds.len()), if bare.is_empty() { "—".into() } else { format!("{:.3e}", Spread::of(&bare).median) }],
            vec!["guarded".into(), format!("{}/{}", guard.len(), seeds.len()), if guard.is_empty() { "—".into() } else { format!("{:.3e}", Spread::of(&guard).median) }],
        ],
    });
    s.claims.push(claim(
        &format!("A frozen force is detected as stale at the first sample past stale_after = {:.1} ms (within one sample period of 0.4 s + stale_after), on every seed.", limit * 1e3),
        ISSUE,
        match tripped {
            Some(f) => format!("on every seed: {}; the first seed tripped at {:.3} s: {} (age {:.1} ms)", yes(detected), f.time, f.kind.name(), match f.kind { FaultKind::Stale(a) => a * 1e3, _ => f64::NAN }),
            None => "nothing tripped".into(),
        },
        detected,
    ));
    Ok(())
}

/// Part 3: each guard made to act, seed 1001, 1-DOF.
fn guards_act(ctx: &Ctx, s: &mut Section) -> Result<()> {
    let mut rows = Vec::new();
    let mut holds = Vec::new();
    let mut facts = Vec::new();
    // Effort saturation: impedance at 1300 N/m, the limit half the free peak.
    let mut m = MassSetup::nominal(1300.0);
    m.sim.seed = 1001;
    let imp = ControllerSpec::Impedance;
    let off = guarded(
        m.laws(),
        &imp,
        &m.sim.timing,
        MASS_INPUTS,
        &SafetyParams::OFF,
    )?;
    let (free, _, free_out) = commands(&m, &mut off.clone());
    let limit = 0.5 * peak_effort(&free);
    let mut g = guarded(
        m.laws(),
        &imp,
        &m.sim.timing,
        MASS_INPUTS,
        &SafetyParams {
            effort_limit: Some(limit),
            ..SafetyParams::OFF
        },
    )?;
    let (lim, _, lim_out) = commands(&m, &mut g);
    holds.push(peak_effort(&lim) <= limit && g.activity().saturated > 0);
    facts.push(format!(
        "peak effort {:.2} N with the limit {limit:.2} N ({} samples saturated): {}",
        peak_effort(&lim),
        g.activity().saturated,
        yes(holds[0])
    ));
    rows.push(vec![
        "effort_limit".into(),
        "impedance, 1300 N/m".into(),
        format!("{limit:.1} N"),
        format!(
            "peak |F| {:.1} → {:.1} N",
            peak_effort(&free),
            peak_effort(&lim)
        ),
        format!("{} samples", g.activity().saturated),
        format!("{} → {}", cost_text(&free_out), cost_text(&lim_out)),
    ]);
    // Set-point limits: admittance at 10 N/m.
    let mut m = MassSetup::nominal(10.0);
    m.sim.seed = 1001;
    let dt = m.sim.timing.sample_period;
    let adm = ControllerSpec::Admittance;
    let (vmax, amax) = (0.2, 4.0);
    let (free, _, free_out) = commands(
        &m,
        &mut guarded(
            m.laws(),
            &adm,
            &m.sim.timing,
            MASS_INPUTS,
            &SafetyParams::OFF,
        )?,
    );
    let mut g = guarded(
        m.laws(),
        &adm,
        &m.sim.timing,
        MASS_INPUTS,
        &SafetyParams {
            setpoint_velocity_limit: Some(vmax),
            setpoint_acceleration_limit: Some(amax),
            ..SafetyParams::OFF
        },
    )?;
    let (lim, _, lim_out) = commands(&m, &mut g);
    holds.push(
        peak_setpoint_speed(&lim, dt) <= vmax * (1.0 + 1e-9) && g.activity().rate_limited > 0,
    );
    facts.push(format!(
        "peak set-point speed {:.3} m/s with the bound {vmax} m/s ({} samples limited): {}",
        peak_setpoint_speed(&lim, dt),
        g.activity().rate_limited,
        yes(holds[1])
    ));
    rows.push(vec![
        "setpoint_velocity_limit, setpoint_acceleration_limit".into(),
        "admittance, 10 N/m".into(),
        format!("{vmax} m/s, {amax} m/s²"),
        format!(
            "peak set-point speed {:.2} → {:.3} m/s",
            peak_setpoint_speed(&free, dt),
            peak_setpoint_speed(&lim, dt)
        ),
        format!("{} samples", g.activity().rate_limited),
        format!("{} → {}", cost_text(&free_out), cost_text(&lim_out)),
    ]);
    // The duty bound: the network of the 1-DOF glitch scenario (without the fault).
    let mut m = MassSetup::nominal(2100.0);
    m.sim.seed = 1001;
    let net = network_spec(ctx)?;
    let period = m.sim.timing.period_samples as usize;
    let step = 0.1;
    let (_, d_free, free_out) = commands(
        &m,
        &mut guarded(
            m.laws(),
            &net,
            &m.sim.timing,
            MASS_INPUTS,
            &SafetyParams::OFF,
        )?,
    );
    let mut g = guarded(
        m.laws(),
        &net,
        &m.sim.timing,
        MASS_INPUTS,
        &SafetyParams {
            duty_step_limit: Some(step),
            ..SafetyParams::OFF
        },
    )?;
    let (_, d_lim, lim_out) = commands(&m, &mut g);
    let jump = |d: &[f64]| {
        let p: Vec<f64> = d.iter().step_by(period).copied().collect();
        p.windows(2)
            .fold(0.0_f64, |a, w| a.max((w[1] - w[0]).abs()))
    };
    holds.push(jump(&d_lim) <= step + 1e-12 && jump(&d_free) > step);
    facts.push(format!(
        "largest |Δn| per period {:.2} with the bound {step} (the network alone {:.2}): {}",
        jump(&d_lim),
        jump(&d_free),
        yes(holds[2])
    ));
    rows.push(vec![
        "duty_step_limit".into(),
        "the trained network, 2100 N/m".into(),
        format!("{step}"),
        format!(
            "largest |Δn| per period {:.2} → {:.2}",
            jump(&d_free),
            jump(&d_lim)
        ),
        "—".into(),
        format!("{} → {}", cost_text(&free_out), cost_text(&lim_out)),
    ]);
    // Bumpless retarget: impedance at 1300 N/m, K_d 100 → 400 N/m at 0.5 s.
    let mut m = MassSetup::nominal(1300.0);
    m.sim.seed = 1001;
    let new = TargetImpedance::with_damping_ratio(0.8, 400.0, 0.7);
    let bump = |ramp: f64| -> Result<f64> {
        let p = SafetyParams {
            retarget_time: ramp,
            effort_limit: Some(1e9),
            ..SafetyParams::OFF
        };
        let mut g = guarded(m.laws(), &imp, &m.sim.timing, MASS_INPUTS, &p)?;
        let plant = m.plant();
        let task = m.task();
        let mut sim = impadm::sim::Simulation::new(&plant, &mut g, &task, &m.sim);
        let mut efforts = Vec::new();
        let mut k = 0;
        while !sim.is_done() {
            if k == 500 {
                sim.controller_mut().retarget(new)?;
            }
            sim.step(&mut FnObserver(|x: &Sample<'_, MassPlant>| {
                if let Some(Command::Effort(e)) = x.command {
                    efforts.push(*e);
                }
            }));
            k += 1;
        }
        Ok(efforts[495..700]
            .windows(2)
            .fold(0.0_f64, |a, w| a.max((w[1] - w[0]).abs())))
    };
    let (instant, ramped) = (bump(0.0)?, bump(0.1)?);
    holds.push(instant > 10.0 * ramped);
    facts.push(format!(
        "largest effort change per sample at the K_d change {ramped:.3} N ramped vs {instant:.2} N at once: {}",
        yes(holds[3])
    ));
    rows.push(vec![
        "retarget_time".into(),
        "impedance, 1300 N/m; K_d 100 → 400 N/m at 0.5 s".into(),
        "0.1 s".into(),
        format!(
            "largest effort change per sample {instant:.2} N (at once) → {ramped:.3} N (ramped)"
        ),
        "—".into(),
        "—".into(),
    ]);
    s.tables.push(Table {
        caption: "Each guard made to act (1-DOF, seed 1001): what it bounds, without → with it"
            .into(),
        header: vec![
            "guard".into(),
            "run".into(),
            "setting".into(),
            "bounded quantity".into(),
            "acted".into(),
            "J (m² s), without → with".into(),
        ],
        rows,
    });
    s.claims.push(claim(
        "Each guard bounds what it promises and acts: efforts stay within effort_limit, the set-point within its speed bound, the duty's change per period within duty_step_limit (the network alone jumps further), and a change of K_d while running moves the effort at least 10× less per sample than an instantaneous change.",
        ISSUE,
        facts.join("; "),
        holds.iter().all(|&h| h),
    ));
    Ok(())
}

/// The trained 1-DOF network as the glitch scenario names it.
fn network_spec(ctx: &Ctx) -> Result<ControllerSpec> {
    let rel = SCENARIOS[0].1;
    let sc = load_scenario(&ctx.data(rel), &[])?;
    Ok(run_named(&sc.runs, "no fault", rel)?.controller.clone())
}

/// Part 4: the filter's delay in the exact map.
fn filter(ctx: &Ctx, s: &mut Section) -> Result<()> {
    let ke = 3200.0;
    let mut base = MassSetup::nominal(ke);
    base.plant.coulomb = 0.0;
    base.sim.sensor.noise = 0.0;
    let cutoffs: &[Option<f64>] = if ctx.quick {
        &[None, Some(50.0), Some(10.0)]
    } else {
        &[
            None,
            Some(200.0),
            Some(100.0),
            Some(50.0),
            Some(30.0),
            Some(20.0),
            Some(10.0),
        ]
    };
    let dt = base.sim.timing.sample_period;
    let mut rows = Vec::new();
    let mut max_n = Vec::new();
    for &fc in cutoffs {
        let mut x = base.clone();
        x.safety.force_filter = fc;
        let n = max_stable_duty(&x, &[ke])?[0];
        max_n.push(n);
        let delay = fc.map(|f| impadm::safety::LowPass::<f64>::new(f, dt).delay(dt));
        rows.push(vec![
            fc.map_or("none".into(), |f| format!("{f:.0} Hz")),
            delay.map_or("0".into(), |d| format!("{:.2} ms", d * 1e3)),
            n.map_or("none".into(), |n| format!("{n:.2}")),
        ]);
    }
    s.tables.push(Table {
        caption: format!("The largest stable duty at {ke} N/m (exact period map, δ = 20 ms, T_d = 2 ms) with the force filter at each cutoff, and the filter's low-frequency delay T(1 − α)/α"),
        header: vec!["cutoff".into(), "filter delay".into(), "largest stable n".into()],
        rows,
    });
    let monotone = max_n
        .windows(2)
        .all(|w| w[1].unwrap_or(-1.0) <= w[0].unwrap_or(-1.0));
    let lower = max_n.last().copied().flatten().unwrap_or(-1.0) < max_n[0].unwrap_or(-1.0);
    // Simulation at a duty the slowest filter makes unstable.
    let mut slow = base.clone();
    slow.safety.force_filter = *cutoffs.last().expect("cutoffs");
    let pick = (0..=20).map(|i| f64::from(i) / 20.0).find(|&n| {
        period_map(&base, n).is_ok_and(|m| m.spectral_radius() < 0.99)
            && period_map(&slow, n).is_ok_and(|m| m.spectral_radius() > 1.01)
    });
    let agree = match pick {
        Some(n) => {
            let mut a = base.clone();
            a.sim.samples = 3000;
            let mut b = slow.clone();
            b.sim.samples = 3000;
            let spec: ControllerSpec = impadm::control::ControllerKind::Hybrid { duty: n }.into();
            let (oa, ob) = (a.run_spec(&spec, &mut ())?, b.run_spec(&spec, &mut ())?);
            Some((n, oa.label, ob.label))
        }
        None => None,
    };
    let sim_ok =
        agree.is_some_and(|(_, a, b)| a == RunLabel::Converged && b != RunLabel::Converged);
    s.claims.push(claim(
        "The force filter's delay costs stability in stiff contact: the largest stable duty at 3200 N/m falls, never rises, as the cutoff falls, and at a duty the slowest filter makes unstable (ρ > 1 with it, < 1 without) the simulation settles without the filter and does not with it, as the exact map that carries the filter's state says.",
        ISSUE,
        format!(
            "largest stable n: {}; simulation over 3 s: {}",
            max_n.iter().map(|n| n.map_or("none".into(), |n| format!("{n:.2}"))).collect::<Vec<_>>().join(", "),
            agree.map_or("no duty found".into(), |(n, a, b)| format!("n = {n:.2}: {} without, {} with the filter", a.as_str(), b.as_str()))
        ),
        monotone && lower && sim_ok,
    ));
    Ok(())
}
