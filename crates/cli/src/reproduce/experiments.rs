//! The thesis's experiments, each producing one report section.

use super::report::{Claim, FigureRef, Section, Table};
use super::{Ctx, kv_table};
use crate::simulate::{RunResult, load_scenario, run_all, write_outputs};
use anyhow::{Context, Result};
use impadm::RunLabel;
use impadm::control::ControllerSpec;
use impadm::policy::{FixedDuty, Policy};
use impadm_scenario::{ControllerDoc, ControllerKindDoc, PolicyDoc, Run, Scenario, Setup};
use rayon::prelude::*;
use std::path::Path;

/// An experiment: its name and the function that runs it.
/// An experiment: its section id (what `--only` takes), its name, and what runs it.
pub type Experiment = (&'static str, &'static str, fn(&Ctx) -> Result<Section>);

/// Every experiment, in report order.
pub fn all() -> Vec<Experiment> {
    vec![
        ("fixed", "fixed duty cycles", fixed_duty),
        (
            "reference",
            "the reference and the ideal case",
            super::reference::section,
        ),
        ("optimal", "optimal fixed duty", optimal_map),
        (
            "period",
            "the map against the switching period",
            super::period_maps::section,
        ),
        ("full_duty", "the reset at n = 1", super::full_duty::section),
        ("averaged", "averaged control", super::averaged::section),
        ("trained", "trained policy", super::trained::section),
        ("heldout", "out of sample", super::heldout::section),
        (
            "training_studies",
            "training studies",
            super::training_studies::section,
        ),
        (
            "estimation",
            "online stiffness estimation",
            super::estimation::section,
        ),
        (
            "varying",
            "time-varying stiffness",
            super::varying::time_varying,
        ),
        ("robustness", "robustness", super::robustness::robustness),
        (
            "specialised",
            "specialised training",
            super::specialised::specialised,
        ),
        (
            "profiles",
            "command profiles",
            super::profiles::command_profiles,
        ),
        (
            "stability",
            "stability maps",
            super::stability_maps::stability_maps,
        ),
        ("contact", "contact transitions", super::contact::section),
        ("safety", "the safety layer", super::safety::section),
    ]
}

/// `J` formatted, or "unstable".
pub fn fmt_j(j: Option<f64>) -> String {
    j.map_or_else(|| "unstable".into(), |v| format!("{v:.3e}"))
}

/// The cost of the run named `name`.
pub fn cost(results: &[RunResult], name: &str) -> Option<f64> {
    results
        .iter()
        .find(|r| r.name == name)
        .and_then(|r| r.outcome.cost)
}

/// The duty cycle a run's controller stands for (0 impedance, 1 admittance), if fixed.
pub(super) fn fixed_duty_of(spec: &ControllerSpec) -> Option<f64> {
    match spec {
        ControllerSpec::Impedance => Some(0.0),
        ControllerSpec::Admittance => Some(1.0),
        ControllerSpec::Hybrid(Policy::Fixed(d)) => Some(d.0),
        ControllerSpec::Hybrid(_) => None,
    }
}

/// The fixed-duty run with the lowest cost: `(n, J)`.
pub(super) fn best_fixed(results: &[RunResult]) -> (f64, f64) {
    results
        .iter()
        .filter_map(|r| Some((fixed_duty_of(&r.controller)?, r.outcome.cost?)))
        .fold(
            (f64::NAN, f64::INFINITY),
            |b, x| if x.1 < b.1 { x } else { b },
        )
}

/// The lowest cost among hybrids with `0 < n < 1`: `(n, J)`.
pub(super) fn best_interior(results: &[RunResult]) -> (f64, f64) {
    results
        .iter()
        .filter_map(|r| Some((fixed_duty_of(&r.controller)?, r.outcome.cost?)))
        .filter(|(n, _)| *n > 0.0 && *n < 1.0)
        .fold(
            (f64::NAN, f64::INFINITY),
            |b, x| if x.1 < b.1 { x } else { b },
        )
}

/// Late-time RMS of the error over its peak: near 0 for a damped response, large for a
/// sustained oscillation.
pub(super) fn persistence(r: &RunResult, from: f64) -> f64 {
    let t = r.trace.column("t");
    let e = r.trace.column("error");
    let late: Vec<f64> = t
        .iter()
        .zip(&e)
        .filter(|(t, _)| **t >= from)
        .map(|(_, e)| *e)
        .collect();
    let rms = (late.iter().map(|v| v * v).sum::<f64>() / late.len().max(1) as f64).sqrt();
    let peak = e.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if peak > 0.0 { rms / peak } else { 0.0 }
}

/// The cost of `setup` under a fixed duty `n` (`None` if unstable).
pub(super) fn fixed_cost(setup: &Setup, n: f64) -> Result<Option<f64>> {
    let spec = ControllerSpec::Hybrid(Policy::Fixed(FixedDuty(n)));
    Ok(match setup {
        Setup::Mass(m) => m.run_spec(&spec, &mut ())?.cost,
        Setup::Arm(a) => a.run_spec(&spec, &mut ())?.cost,
    })
}

/// The best fixed duty for `setup` on the 1/20 grid (1/10 in quick mode), in parallel:
/// `(n, J)`, ties to the smaller n.
pub fn search_best_duty(ctx: &Ctx, setup: &Setup) -> Result<(f64, f64)> {
    let steps: u32 = if ctx.quick { 10 } else { 20 };
    let costs = (0..=steps)
        .into_par_iter()
        .map(|i| {
            let n = f64::from(i) / f64::from(steps);
            fixed_cost(setup, n).map(|j| (n, j.unwrap_or(f64::INFINITY)))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(costs.into_iter().fold(
        (f64::NAN, f64::INFINITY),
        |b, x| if x.1 < b.1 { x } else { b },
    ))
}

/// Adds to `scenario` a run of the hybrid with the best fixed duty for its first run's setup.
pub(super) fn add_best_fixed(ctx: &Ctx, scenario: &mut Scenario) -> Result<()> {
    let Some(first) = scenario.runs.first() else {
        return Ok(());
    };
    let (n, _) = search_best_duty(ctx, &first.setup)?;
    let mut resolved = first.resolved.clone();
    let name = format!("hybrid, best fixed n = {n:.2}");
    resolved.name = Some(name.clone());
    resolved.controller = ControllerDoc {
        kind: ControllerKindDoc::Hybrid,
        policy: Some(PolicyDoc::Fixed),
        duty: Some(n),
        period: resolved.controller.period,
        ..ControllerDoc::default()
    };
    let run = Run {
        name,
        setup: first.setup.clone(),
        controller: ControllerSpec::Hybrid(Policy::Fixed(FixedDuty(n))),
        resolved,
    };
    scenario.runs.insert(2.min(scenario.runs.len()), run);
    Ok(())
}

/// Runs a shipped scenario into `<section>/<stem>/` and returns its results and figures.
pub fn run_scenario(
    ctx: &Ctx,
    section: &str,
    rel: &str,
    caption: &str,
) -> Result<(Vec<RunResult>, Vec<FigureRef>)> {
    run_scenario_with(ctx, section, rel, caption, false)
}

/// As [`run_scenario`], adding the hybrid with the best fixed duty when `best` is set.
pub fn run_scenario_with(
    ctx: &Ctx,
    section: &str,
    rel: &str,
    caption: &str,
    best: bool,
) -> Result<(Vec<RunResult>, Vec<FigureRef>)> {
    let path = ctx.data(rel);
    let mut scenario = load_scenario(&path, &[])?;
    if best {
        add_best_fixed(ctx, &mut scenario)?;
    }
    let stem = Path::new(rel)
        .file_stem()
        .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
    let dir = ctx.section_dir(section)?.join(&stem);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let samples: usize = scenario
        .runs
        .iter()
        .map(|r| match &r.setup {
            Setup::Mass(s) => s.sim.samples + 1,
            Setup::Arm(s) => s.sim.samples + 1,
        })
        .sum();
    let bar = ctx.task(&format!("samples of {rel}, run"), samples as u64);
    let trace = dir.join("trace.csv");
    let results = run_all(&scenario, ctx.traces.then_some(trace.as_path()), &bar)?;
    if ctx.traces {
        super::gzip_in_place(&trace)?;
    }
    let title = scenario.title.clone().unwrap_or_else(|| stem.clone());
    write_outputs(&dir, &path, &scenario, &results, &title)?;
    let mut figs = vec![FigureRef {
        svg: format!("{section}/{stem}/error.svg"),
        png: format!("{section}/{stem}/error.png"),
        caption: caption.to_string(),
    }];
    if dir.join("joints.svg").exists() {
        figs.push(FigureRef {
            svg: format!("{section}/{stem}/joints.svg"),
            png: format!("{section}/{stem}/joints.png"),
            caption: format!("{caption} — joint angles"),
        });
    }
    Ok((results, figs))
}

/// A table of the runs' costs and labels (converged, oscillating, diverging, diverged, failed:
/// a run inside the divergence bound is not necessarily settled).
pub fn cost_table(caption: &str, results: &[RunResult]) -> Table {
    Table {
        caption: caption.into(),
        header: vec![
            "run".into(),
            "J (m² s)".into(),
            "behaviour".into(),
            "max |x − x_r| (m)".into(),
        ],
        rows: results
            .iter()
            .map(|r| {
                vec![
                    r.name.clone(),
                    fmt_j(r.outcome.cost),
                    r.outcome.label.as_str().into(),
                    format!("{:.3e}", r.outcome.max_abs_error),
                ]
            })
            .collect(),
    }
}

pub(super) fn claim(statement: &str, thesis: &str, measured: String, holds: bool) -> Claim {
    Claim {
        statement: statement.into(),
        thesis: thesis.into(),
        measured,
        holds,
    }
}

pub(super) fn lt(a: Option<f64>, b: Option<f64>) -> bool {
    matches!((a, b), (Some(x), Some(y)) if x < y) || (a.is_some() && b.is_none())
}

/// 1. Fixed duty cycles, both plants (thesis figs 2.9–2.11, 3.2–3.4).
pub(super) fn fixed_duty(ctx: &Ctx) -> Result<Section> {
    let id = "fixed";
    let mut s = Section {
        id: id.into(),
        title: "1. Fixed duty cycles interpolate between impedance and admittance".into(),
        figures_of_thesis: "figs 2.9–2.11 (1-DOF, k_e = 10, 1300, 3200 N/m) and 3.2–3.4 (2-DOF arm, k_e = 10, 1400, 3200 N/m)".into(),
        text: "Each scenario runs pure impedance control, pure admittance control and the hybrid with fixed duty cycles n = 0.2, 0.4, 0.6, 0.8 against one constant stiffness, with the thesis's nominal uncertainty: model mass 0.8 kg (arm: 0.8/0.9/0.8 of the true masses and inertias), Coulomb and viscous friction, a 2 ms force delay and 1 N force noise. The command is a 0.5 m step from the contact point; the error is measured against the ideal impedance response x_r (eq 2.19) and J = ½∫(x − x_r)² dt over 1 s.".into(),
        ..Section::default()
    };
    let cases = [
        (
            "scenarios/fig2_9_mass_ke10.toml",
            "Fig. 2.9 — 1-DOF, k_e = 10 N/m",
        ),
        (
            "scenarios/fig2_11_mass_ke1300.toml",
            "Fig. 2.11 — 1-DOF, k_e = 1300 N/m",
        ),
        (
            "scenarios/fig2_10_mass_ke3200.toml",
            "Fig. 2.10 — 1-DOF, k_e = 3200 N/m",
        ),
        (
            "scenarios/fig3_2_arm_ke10.toml",
            "Fig. 3.2 — arm, k_e = 10 N/m",
        ),
        (
            "scenarios/fig3_3_arm_ke1400.toml",
            "Fig. 3.3 — arm, k_e = 1400 N/m",
        ),
        (
            "scenarios/fig3_4_arm_ke3200.toml",
            "Fig. 3.4 — arm, k_e = 3200 N/m",
        ),
    ];
    let mut res = Vec::new();
    for (rel, caption) in cases {
        let (r, figs) = run_scenario(ctx, id, rel, caption)?;
        s.figures.extend(figs);
        s.tables.push(cost_table(caption, &r));
        res.push(r);
    }
    let (soft, mid, stiff, arm_soft, arm_mid, arm_stiff) =
        (&res[0], &res[1], &res[2], &res[3], &res[4], &res[5]);
    let (ji, ja) = (cost(soft, "impedance"), cost(soft, "admittance"));
    s.claims.push(claim(
        "In soft contact (10 N/m) admittance control beats impedance control (§2.7).",
        "Admittance performs better; friction leaves impedance control a tracking and steady-state error.",
        format!("J_adm = {} vs J_imp = {}", fmt_j(ja), fmt_j(ji)),
        lt(ja, ji),
    ));
    let hyb: Vec<Option<f64>> = [
        "hybrid n=0.2",
        "hybrid n=0.4",
        "hybrid n=0.6",
        "hybrid n=0.8",
    ]
    .iter()
    .map(|n| cost(soft, n))
    .collect();
    s.claims.push(claim(
        "In soft contact the hybrid improves as n tends to 1 (§2.7).",
        "Performance improves as n → 1 in a soft environment.",
        format!(
            "J(n = 0.2, 0.4, 0.6, 0.8) = {}",
            hyb.iter().map(|j| fmt_j(*j)).collect::<Vec<_>>().join(", ")
        ),
        hyb.windows(2).all(|w| lt(w[1], w[0])),
    ));
    let (ji, ja) = (cost(stiff, "impedance"), cost(stiff, "admittance"));
    s.claims.push(claim(
        "In stiff contact (3200 N/m) impedance control beats admittance control (§2.7).",
        "Admittance deteriorates with large oscillations; impedance stays well damped.",
        format!("J_imp = {} vs J_adm = {}", fmt_j(ji), fmt_j(ja)),
        lt(ji, ja),
    ));
    let pers = |name: &str| {
        stiff
            .iter()
            .find(|r| r.name == name)
            .map_or(0.0, |r| persistence(r, 0.5))
    };
    let (pa, pi) = (pers("admittance"), pers("impedance"));
    let label = |name: &str| {
        stiff
            .iter()
            .find(|r| r.name == name)
            .map_or(RunLabel::Failed, |r| r.outcome.label)
    };
    let (la, li) = (label("admittance"), label("impedance"));
    s.claims.push(claim(
        "In stiff contact admittance control keeps oscillating while impedance control settles (§2.7).",
        "Large oscillations for admittance, well damped oscillations for impedance.",
        format!("RMS of the error over 0.5–1 s relative to its peak: admittance {pa:.2}, impedance {pi:.2}; labels: admittance {la}, impedance {li}"),
        pa > 0.3
            && pi < 0.15
            && matches!(la, RunLabel::Oscillating | RunLabel::Diverging)
            && li == RunLabel::Converged,
    ));
    let (ji, ja) = (cost(mid, "impedance"), cost(mid, "admittance"));
    let (nb, jb) = best_interior(mid);
    s.claims.push(claim(
        "At an intermediate stiffness (1300 N/m) some n in (0, 1) beats both pure controllers (§2.7, fig 2.11).",
        "An appropriate choice of n gives the best performance.",
        format!("best hybrid n = {nb:.1}: J = {jb:.3e}; impedance {}, admittance {}", fmt_j(ji), fmt_j(ja)),
        jb < ji.unwrap_or(f64::INFINITY).min(ja.unwrap_or(f64::INFINITY)),
    ));
    let (n1, n2, n3) = (best_fixed(soft).0, best_fixed(mid).0, best_fixed(stiff).0);
    s.claims.push(claim(
        "The best fixed n decreases as the stiffness rises (§2.7).",
        "As k_e increases the best n decreases.",
        format!(
            "best n among 0, 0.2, …, 1: {n1:.1} at 10 N/m, {n2:.1} at 1300 N/m, {n3:.1} at 3200 N/m"
        ),
        n1 > n2 && n2 > n3,
    ));
    let (j0, j1) = (cost(arm_soft, "impedance"), cost(arm_soft, "admittance"));
    s.claims.push(claim(
        "Arm, soft wall (10 N/m): n = 1 gives a better error than n = 0 (§3.3).",
        "Better error responses for n = 1 in the soft environment.",
        format!("J(n = 1) = {} vs J(n = 0) = {}", fmt_j(j1), fmt_j(j0)),
        lt(j1, j0),
    ));
    let (j0, j1) = (cost(arm_stiff, "impedance"), cost(arm_stiff, "admittance"));
    s.claims.push(claim(
        "Arm, stiff wall (3200 N/m): n = 0 gives a better error than n = 1 (§3.3).",
        "Better error responses for n = 0 in the stiff environment.",
        format!("J(n = 0) = {} vs J(n = 1) = {}", fmt_j(j0), fmt_j(j1)),
        lt(j0, j1),
    ));
    let (ji, ja) = (cost(arm_mid, "impedance"), cost(arm_mid, "admittance"));
    let (nb, jb) = best_interior(arm_mid);
    s.claims.push(claim(
        "Arm, intermediate wall (1400 N/m): the hybrid can do better than both pure controllers (§3.3).",
        "The hybrid interpolates between admittance and impedance; a proper n improves on both.",
        format!("best hybrid n = {nb:.1}: J = {jb:.3e}; impedance {}, admittance {}", fmt_j(ji), fmt_j(ja)),
        jb < ji.unwrap_or(f64::INFINITY).min(ja.unwrap_or(f64::INFINITY)),
    ));
    Ok(s)
}

/// A `(stiffness, duty, cost)` row.
pub(super) type Point3 = (f64, f64, f64);

/// `(stiffness, duty, cost)` rows of an `optimal.csv`, and the per-point costs of `points.csv`
/// keyed by (stiffness, duty).
pub(super) fn read_sweep(dir: &Path) -> Result<(Vec<Point3>, Vec<Point3>)> {
    let rows = |file: &str, cols: [&str; 3]| -> Result<Vec<Point3>> {
        let mut r = csv::Reader::from_path(dir.join(file))?;
        let h = r.headers()?.clone();
        let idx: Vec<usize> = cols
            .iter()
            .map(|c| {
                h.iter()
                    .position(|x| x == *c)
                    .ok_or_else(|| anyhow::anyhow!("{file}: no column {c}"))
            })
            .collect::<Result<_>>()?;
        let mut out = Vec::new();
        for rec in r.records() {
            let rec = rec?;
            let v = |i: usize| {
                rec.get(idx[i])
                    .unwrap_or("")
                    .parse::<f64>()
                    .unwrap_or(f64::INFINITY)
            };
            out.push((v(0), v(1), v(2)));
        }
        Ok(out)
    };
    Ok((
        rows("optimal.csv", ["stiffness", "duty", "cost"])?,
        rows(
            "points.csv",
            ["environment.stiffness", "controller.duty", "cost"],
        )?,
    ))
}

/// Sweeps one plant's ±0.5 m steps over stiffness × duty into `<section>/<name>/`.
pub(super) fn sweep_plant(ctx: &Ctx, section: &str, plant: &str) -> Result<std::path::PathBuf> {
    let dir = ctx.section_dir(section)?.join(format!("sweep_{plant}"));
    let (ke, n) = if ctx.quick {
        ("10:3210:400", "0:1:0.1")
    } else {
        ("10:3210:20", "0:1:0.05")
    };
    let bar = ctx.task(&format!("grid points of the sweep of {plant}"), 1);
    crate::sweep::run_counted(
        &crate::sweep::Args {
            scenario: ctx.data(&format!("scenarios/sweep_{plant}_steps.toml")),
            grid: vec![
                format!("environment.stiffness={ke}"),
                format!("controller.duty={n}"),
            ],
            out: Some(dir.clone()),
            set: Vec::new(),
            threads: None,
            quiet: true,
            allow_large: false,
            scalar: false,
        },
        Some(&bar),
    )?;
    Ok(dir)
}

/// 2. The optimal fixed duty per stiffness and the three-way comparisons (figs 4.7–4.10, 5.8).
pub(super) fn optimal_map(ctx: &Ctx) -> Result<Section> {
    let id = "optimal";
    let mut s = Section {
        id: id.into(),
        title: "2. The optimal fixed duty cycle per stiffness".into(),
        figures_of_thesis: "figs 4.7 and 5.8 (the map n*(k_e)), 4.8–4.10 (impedance, admittance and the optimal hybrid at 10, 1500, 3200 N/m)".into(),
        text: "`impadm sweep` runs both plants over k_e = 10 … 3210 N/m (step 20 N/m; 400 in quick mode) and n = 0 … 1 in steps of 0.05 (the quantiser's resolution at δ = 20 ms; 0.1 in quick mode), each point being the sum of J over a +0.5 m and a −0.5 m step. n = 0 and n = 1 are pure impedance and pure admittance. The optimal n per stiffness is the map a known-stiffness controller would use (shipped as maps/*_optimal.csv, on a 10 N/m grid). The comparisons at 10, 1500 and 3200 N/m use that map.".into(),
        ..Section::default()
    };
    for plant in ["mass", "arm"] {
        let label = if plant == "mass" { "1-DOF" } else { "arm" };
        let dir = sweep_plant(ctx, id, plant)?;
        for (file, caption) in [
            ("cost_map", "J over (k_e, n) with the optimal n (fig 4.7)"),
            ("optimal_duty", "optimal fixed n per stiffness (fig 5.8)"),
        ] {
            s.figures.push(FigureRef {
                svg: format!("{id}/sweep_{plant}/{file}.svg"),
                png: format!("{id}/sweep_{plant}/{file}.png"),
                caption: format!("{label}: {caption}"),
            });
        }
        let (opt, points) = read_sweep(&dir)?;
        let (first, last) = (
            opt.first().copied().unwrap_or_default(),
            opt.last().copied().unwrap_or_default(),
        );
        let rises: f64 = opt.windows(2).map(|w| w[1].1 - w[0].1).fold(0.0, f64::max);
        s.claims.push(claim(
            &format!("{label}: the optimal fixed n falls from about 1 in soft contact to about 0.4 in stiff contact (§4.3, §6.1, fig 5.8)."),
            "About 1 at 10 N/m, about 0.4 at 3200 N/m; the best n decreases as k_e increases.",
            format!("n* = {:.2} at {} N/m, {:.2} at {} N/m", first.1, first.0, last.1, last.0),
            first.1 >= 0.9 && last.1 <= 0.6,
        ));
        s.claims.push(claim(
            &format!("{label}: the optimal n never rises with k_e by more than one quantisation step (0.05)."),
            "A monotone decreasing map (fig 4.7, 5.8).",
            format!("largest rise between neighbouring stiffnesses: {rises:.2}"),
            rises <= 0.05 + 1e-9,
        ));
        let pure = |ke: f64, n: f64| {
            points
                .iter()
                .find(|p| (p.0 - ke).abs() < 1e-9 && (p.1 - n).abs() < 1e-9)
                .map_or(f64::INFINITY, |p| p.2)
        };
        let inside = opt
            .iter()
            .filter(|o| o.1 > 0.0 && o.1 < 1.0 && o.2 < pure(o.0, 0.0).min(pure(o.0, 1.0)))
            .count();
        let table_rows: Vec<Vec<String>> = opt
            .iter()
            .filter(|o| {
                [
                    10.0, 410.0, 810.0, 1210.0, 1610.0, 2010.0, 2410.0, 2810.0, 3210.0,
                ]
                .contains(&o.0)
            })
            .map(|o| {
                vec![
                    o.0.to_string(),
                    format!("{:.2}", o.1),
                    format!("{:.3e}", o.2),
                    format!("{:.3e}", pure(o.0, 0.0)),
                    format!("{:.3e}", pure(o.0, 1.0)),
                ]
            })
            .collect();
        s.tables.push(Table {
            caption: format!("{label}: optimal fixed n (J summed over ±0.5 m steps, m² s)"),
            header: ["k_e (N/m)", "n*", "J(n*)", "J impedance", "J admittance"]
                .map(String::from)
                .to_vec(),
            rows: table_rows,
        });
        s.claims.push(claim(
            &format!("{label}: with the optimal n the hybrid is strictly better than both pure controllers over most of the range (§4.3)."),
            "The hybrid combines the robustness of impedance in stiff contact with the accuracy of admittance in soft contact.",
            format!("n* strictly inside (0, 1) and better than both at {inside} of {} stiffnesses", opt.len()),
            inside * 10 >= opt.len() * 9,
        ));
        for (ke, fig) in [(10, "4_8"), (1500, "4_9"), (3200, "4_10")] {
            let rel = format!("scenarios/fig{fig}_{plant}_ke{ke}.toml");
            let caption = format!(
                "Fig. {} — {label}, k_e = {ke} N/m: impedance, admittance, optimal hybrid",
                fig.replace('_', ".")
            );
            let (r, f) = run_scenario(ctx, id, &rel, &caption)?;
            s.figures.extend(f);
            s.tables.push(cost_table(&caption, &r));
            let (h, i, a) = (
                j_of(&r, "hybrid"),
                j_of(&r, "impedance"),
                j_of(&r, "admittance"),
            );
            let at_least = |x: Option<f64>, y: Option<f64>| lt(x, y) || (x.is_some() && x == y);
            s.claims.push(claim(
                &format!("{label}, {ke} N/m: the hybrid with the optimal n is at least as good as impedance and admittance (figs 4.8–4.10)."),
                "Small overshoot, damped behaviour and short transients for the optimal hybrid.",
                format!("hybrid {}, impedance {}, admittance {}", fmt_j(h), fmt_j(i), fmt_j(a)),
                at_least(h, i) && at_least(h, a),
            ));
        }
    }
    Ok(s)
}

/// The results of the runs whose name starts with `prefix`.
pub(super) fn named<'a>(results: &'a [RunResult], prefix: &str) -> Option<&'a RunResult> {
    results.iter().find(|r| r.name.starts_with(prefix))
}

/// The mean duty of a run over its samples.
pub(super) fn mean_duty(r: &RunResult) -> f64 {
    let d = r.trace.column("duty");
    d.iter().sum::<f64>() / d.len().max(1) as f64
}

/// `J` of the run named by `prefix`.
pub(super) fn j_of(results: &[RunResult], prefix: &str) -> Option<f64> {
    named(results, prefix).and_then(|r| r.outcome.cost)
}

/// Whether the adaptive run beats both pure controllers, with the numbers.
pub(super) fn beats_both(results: &[RunResult]) -> (bool, String) {
    let (a, i, d) = (
        j_of(results, "adaptive"),
        j_of(results, "impedance"),
        j_of(results, "admittance"),
    );
    (
        lt(a, i) && lt(a, d),
        format!(
            "adaptive {}, impedance {}, admittance {}",
            fmt_j(a),
            fmt_j(i),
            fmt_j(d)
        ),
    )
}

/// Runs scenario files that compare the adaptive hybrid with the pure controllers and checks
/// that it beats both in each; returns the section's claims' evidence.
pub(super) fn compare_all(
    ctx: &Ctx,
    s: &mut Section,
    files: &[(&str, &str)],
    best: bool,
) -> Result<Vec<(String, Vec<RunResult>)>> {
    let mut out = Vec::new();
    for (rel, caption) in files {
        let (r, f) = run_scenario_with(ctx, &s.id.clone(), rel, caption, best)?;
        s.figures.extend(f);
        s.tables.push(cost_table(caption, &r));
        out.push(((*caption).to_string(), r));
    }
    Ok(out)
}

/// The nominal parameters of both plants.
pub fn parameter_tables() -> Vec<Table> {
    let m = impadm::mass::MassSetup::nominal(0.0);
    let a = impadm::arm::ArmSetup::nominal(0.0);
    vec![
        kv_table(
            "1-DOF (thesis §2.7)",
            &[
                ("m, m̂ (kg)", format!("{}, {}", m.plant.mass, m.model_mass)),
                (
                    "c_v (N s/m), F_c (N)",
                    format!("{}, {}", m.plant.viscous, m.plant.coulomb),
                ),
                (
                    "k_p (N/m), k_v (N s/m)",
                    format!("{:e}, {}", m.servo.kp, m.servo.kv),
                ),
                (
                    "M_d (kg), D_d (N s/m), K_d (N/m)",
                    format!(
                        "{}, {:.3}, {}",
                        m.target.inertia, m.target.damping, m.target.stiffness
                    ),
                ),
                (
                    "T, h, δ (s)",
                    format!(
                        "{}, {}, {}",
                        m.sim.timing.sample_period,
                        m.sim.timing.plant_step(),
                        m.sim.timing.switching_period()
                    ),
                ),
                (
                    "T_d (s), σ (N)",
                    format!("{}, {}", m.sim.sensor.delay, m.sim.sensor.noise),
                ),
            ],
        ),
        kv_table(
            "2-DOF arm (thesis §3.3)",
            &[
                (
                    "M1, M2, m1, m2 (kg)",
                    format!(
                        "{}, {}, {}, {}",
                        a.arm.point_mass_1,
                        a.arm.point_mass_2,
                        a.arm.link_mass_1,
                        a.arm.link_mass_2
                    ),
                ),
                (
                    "l1, l2 (m); J1, J2 (kg m²)",
                    format!(
                        "{}, {}; {}, {}",
                        a.arm.link_length_1,
                        a.arm.link_length_2,
                        a.arm.motor_inertia_1,
                        a.arm.motor_inertia_2
                    ),
                ),
                ("model: M̂, m̂, Ĵ", "0.8 M, 0.9 m, 0.8 J".into()),
                (
                    "joint friction c_v, τ_c",
                    format!("{}, {}", a.friction.viscous, a.friction.coulomb),
                ),
                (
                    "q(0) (deg), wall angle α (deg)",
                    format!(
                        "({:.0}, {:.0}), {:.0}",
                        a.initial[0].to_degrees(),
                        a.initial[1].to_degrees(),
                        a.wall_angle.to_degrees()
                    ),
                ),
                (
                    "k_p, k_v per joint",
                    format!("{:e}, {}", a.servo.kp[0], a.servo.kv[0]),
                ),
                (
                    "M_d, D_d, K_d",
                    format!(
                        "{}, {:.3}, {}",
                        a.target.normal.inertia, a.target.normal.damping, a.target.normal.stiffness
                    ),
                ),
            ],
        ),
    ]
}
