//! Section 9, contact transitions (issue 18, MODEL §6a): approach from free space, impact and
//! loss of contact against a unilateral Hunt–Crossley wall, on the 1-DOF mass and (a smaller grid)
//! the arm along its wall's normal; an approach-speed × stiffness grid for the pure controllers,
//! the best fixed n, the network and the estimated map, on fresh noise seeds.

use super::Ctx;
use super::experiments::claim;
use super::fresh_seeds::PENALTY;
use super::report::{FigureRef, Section, Table};
use crate::simulate::load_scenario;
use anyhow::{Result, anyhow};
use impadm::arm::ArmPlant;
use impadm::contact::{ContactMetrics, SETTLE_BAND_FLOOR, SETTLE_BAND_FRACTION};
use impadm::control::ControllerSpec;
use impadm::mass::MassPlant;
use impadm::policy::{FixedDuty, Policy};
use impadm::sim::{FnObserver, Sample};
use impadm::train::Spread;
use impadm_plot::{Figure, Panel, Series, save_figure};
use impadm_scenario::Setup;
use rayon::prelude::*;

/// A plant of the section: its scenario file, its name in the report, its grid.
struct PlantGrid {
    file: &'static str,
    /// Prefix of the claims (`""` for the mass, whose claims came first).
    claim_prefix: &'static str,
    label: &'static str,
    /// Stiffnesses (N/m) and approaches (indices of [`APPROACHES`]), full and `--quick`.
    stiffnesses: (&'static [f64], &'static [f64]),
    approaches: (&'static [usize], &'static [usize]),
}

const PLANTS: [PlantGrid; 2] = [
    PlantGrid {
        file: "scenarios/contact_mass.toml",
        claim_prefix: "",
        label: "1-DOF",
        stiffnesses: (
            &[10.0, 100.0, 1000.0, 3000.0, 10_000.0],
            &[10.0, 1000.0, 10_000.0],
        ),
        approaches: (&[0, 1, 2], &[1, 2]),
    },
    PlantGrid {
        file: "scenarios/contact_arm.toml",
        claim_prefix: "arm, ",
        label: "arm",
        stiffnesses: (&[10.0, 1000.0, 10_000.0], &[10.0, 10_000.0]),
        approaches: (&[1, 2], &[1]),
    },
];
/// The Hunt–Crossley damping per unit stiffness, `λ / k_e` (s/m).
const DAMPING_PER_STIFFNESS: f64 = 0.5;
/// The runs of [`FILE`], in file order.
const POLICIES: [&str; 5] = [
    "impedance",
    "admittance",
    "network",
    "estimated map",
    "estimated map, contact-aware",
];
const IMPEDANCE: usize = 0;
const ADMITTANCE: usize = 1;
const NETWORK: usize = 2;
const ESTIMATED: usize = 3;
const CONTACT_AWARE: usize = 4;
/// The fixed duties searched for the best one: `0, 0.1, …, 1` (0 and 1 are the pure runs).
const DUTY_STEPS: u32 = 10;
/// "Comparable" accuracy: a median `J` within this factor of the other's.
const COMPARABLE: f64 = 1.15;
/// The stiffest wall, where the claim about gentleness is checked (N/m).
const STIFFEST: f64 = 10_000.0;
/// The softest wall, where the claim about accuracy is checked (N/m).
const SOFTEST: f64 = 10.0;

/// An approach: its name and the `command` override.
struct Approach {
    name: &'static str,
    command: &'static str,
}

const APPROACHES: [Approach; 3] = [
    Approach {
        name: "ramp at 0.2 m/s",
        command: "command={ kind = \"ramp\", amplitude = 0.3, rise = 1.5 }",
    },
    Approach {
        name: "ramp at 1 m/s",
        command: "command={ kind = \"ramp\", amplitude = 0.3, rise = 0.3 }",
    },
    Approach {
        name: "step to 0.3 m",
        command: "command={ kind = \"step\", amplitude = 0.3 }",
    },
];
/// The approach of the figures.
const FIGURE_APPROACH: usize = 1;

impl PlantGrid {
    fn stiffnesses(&self, ctx: &Ctx) -> &'static [f64] {
        if ctx.quick {
            self.stiffnesses.1
        } else {
            self.stiffnesses.0
        }
    }
    fn approaches(&self, ctx: &Ctx) -> &'static [usize] {
        if ctx.quick {
            self.approaches.1
        } else {
            self.approaches.0
        }
    }
}

/// One run's outcome at the wall.
#[derive(Debug, Clone, Copy)]
struct RunAtWall {
    metrics: ContactMetrics,
    cost: Option<f64>,
}

/// A trace for the figures: `(t, wall force, x, x_r)`.
type Trace = Vec<(f64, f64, f64, f64)>;

/// Runs `spec` on `setup`, recording the wall's push along the normal (`−F_ext`, arm:
/// `−n̂ · F_ext`) and the normal position; keeps the trace for a figure if `keep`.
fn run_one(setup: &Setup, spec: &ControllerSpec, keep: bool) -> Result<(RunAtWall, Trace)> {
    let mut rows: Vec<(f64, f64, f64, f64)> = Vec::new();
    let (outcome, dt) = match setup {
        Setup::Mass(m) => {
            let mut obs = FnObserver(|s: &Sample<'_, MassPlant>| {
                rows.push((s.t, -s.force, s.position, s.reference));
            });
            (m.run_spec(spec, &mut obs)?, m.sim.timing.sample_period)
        }
        Setup::Arm(a) => {
            let n = a.wall().normal();
            let mut obs = FnObserver(|s: &Sample<'_, ArmPlant>| {
                rows.push((s.t, -n.dot(&s.force), s.position, s.reference));
            });
            (a.run_spec(spec, &mut obs)?, a.sim.timing.sample_period)
        }
    };
    let w: Vec<f64> = rows.iter().map(|r| r.1).collect();
    let x: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let metrics = ContactMetrics::of(dt, &w, &x);
    let trace = if keep { rows } else { Vec::new() };
    Ok((
        RunAtWall {
            metrics,
            cost: outcome.cost,
        },
        trace,
    ))
}

/// `runs[c][seed]` for one stiffness and approach: the four policies of [`POLICIES`], then the
/// fixed duties `0.1 … 0.9`.
struct Case {
    plant: usize,
    stiffness: f64,
    approach: usize,
    runs: Vec<Vec<RunAtWall>>,
}

const FIXED0: usize = POLICIES.len();

/// The column of duty step `i` (0 … [`DUTY_STEPS`]).
fn duty_column(i: u32) -> usize {
    match i {
        0 => IMPEDANCE,
        DUTY_STEPS => ADMITTANCE,
        i => FIXED0 + i as usize - 1,
    }
}

/// Two grid stiffnesses are the same (they are written, not computed).
fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs()
}

fn median(v: &[f64]) -> f64 {
    Spread::of(v).median
}

impl Case {
    fn costs(&self, c: usize) -> Vec<f64> {
        self.runs[c]
            .iter()
            .map(|r| r.cost.unwrap_or(PENALTY))
            .collect()
    }
    fn median_cost(&self, c: usize) -> f64 {
        median(&self.costs(c))
    }
    fn median_peak(&self, c: usize) -> f64 {
        median(
            &self.runs[c]
                .iter()
                .map(|r| r.metrics.peak_force)
                .collect::<Vec<_>>(),
        )
    }
    fn median_bounces(&self, c: usize) -> f64 {
        median(
            &self.runs[c]
                .iter()
                .map(|r| r.metrics.bounces as f64)
                .collect::<Vec<_>>(),
        )
    }
    fn median_settling(&self, c: usize) -> f64 {
        median(
            &self.runs[c]
                .iter()
                .map(|r| r.metrics.settling_time.unwrap_or(f64::INFINITY))
                .collect::<Vec<_>>(),
        )
    }
    fn median_energy(&self, c: usize) -> f64 {
        median(
            &self.runs[c]
                .iter()
                .map(|r| r.metrics.energy)
                .collect::<Vec<_>>(),
        )
    }
    /// The fixed duty with the lowest median cost (ties to the smaller n), and its column.
    fn best_fixed(&self) -> (f64, usize) {
        let mut best = (0.0, IMPEDANCE, self.median_cost(IMPEDANCE));
        for i in 1..=DUTY_STEPS {
            let c = duty_column(i);
            let j = self.median_cost(c);
            if j < best.2 {
                best = (f64::from(i) / f64::from(DUTY_STEPS), c, j);
            }
        }
        (best.0, best.1)
    }
}

/// The contact's gap of `setup` (m).
fn gap_of(setup: &Setup) -> f64 {
    match setup {
        Setup::Mass(m) => m.contact.gap,
        Setup::Arm(a) => a.contact.gap,
    }
}

/// The overrides of one case and seed.
fn overrides(stiffness: f64, approach: usize, seed: u64) -> Vec<String> {
    vec![
        format!("environment.stiffness={stiffness}"),
        format!("environment.damping={}", DAMPING_PER_STIFFNESS * stiffness),
        APPROACHES[approach].command.to_string(),
        format!("seed={seed}"),
    ]
}

/// Every run of one case and seed, in column order.
fn runs_of(
    ctx: &Ctx,
    file: &str,
    stiffness: f64,
    approach: usize,
    seed: u64,
) -> Result<Vec<RunAtWall>> {
    let sc = load_scenario(&ctx.data(file), &overrides(stiffness, approach, seed))?;
    let mut out = Vec::with_capacity(FIXED0 + DUTY_STEPS as usize - 1);
    for want in POLICIES {
        let run = sc
            .runs
            .iter()
            .find(|r| r.name == want)
            .ok_or_else(|| anyhow!("{file}: no run \"{want}\""))?;
        out.push(run_one(&run.setup, &run.controller, false)?.0);
    }
    let base = &sc.runs[0].setup;
    for i in 1..DUTY_STEPS {
        let n = f64::from(i) / f64::from(DUTY_STEPS);
        let spec = ControllerSpec::Hybrid(Policy::Fixed(FixedDuty(n)));
        out.push(run_one(base, &spec, false)?.0);
    }
    Ok(out)
}

fn fmt_cost(j: f64) -> String {
    if j >= PENALTY {
        "diverged".into()
    } else {
        format!("{j:.3e}")
    }
}

fn fmt_settling(t: f64) -> String {
    if t.is_finite() {
        format!("{t:.3}")
    } else {
        "not settled".into()
    }
}

/// The columns a table shows: the pure controllers, the best fixed n, the two policies.
fn shown(case: &Case) -> Vec<(String, usize)> {
    let (n, best) = case.best_fixed();
    vec![
        ("impedance".into(), IMPEDANCE),
        ("admittance".into(), ADMITTANCE),
        (format!("best fixed n = {n:.1}"), best),
        ("network".into(), NETWORK),
        ("estimated map".into(), ESTIMATED),
        ("estimated map, contact-aware".into(), CONTACT_AWARE),
    ]
}

/// Names of the shown controllers with the least `value` (all ties).
fn least(case: &Case, value: impl Fn(usize) -> f64) -> String {
    let cols = shown(case);
    let best = cols
        .iter()
        .map(|(_, c)| value(*c))
        .fold(f64::INFINITY, f64::min);
    cols.iter()
        .filter(|(_, c)| value(*c) <= best)
        .map(|(name, _)| name.clone())
        .collect::<Vec<_>>()
        .join(", ")
}

/// The figure of one stiffness: wall force and position through impact, seed `seed`.
fn figure(
    ctx: &Ctx,
    grid: &PlantGrid,
    stiffness: f64,
    seed: u64,
    label: &str,
) -> Result<FigureRef> {
    let file = grid.file;
    let sc = load_scenario(
        &ctx.data(file),
        &overrides(stiffness, FIGURE_APPROACH, seed),
    )?;
    let base = sc.runs[0].setup.clone();
    // The best fixed n of this stiffness and approach on this one seed.
    let case = Case {
        plant: 0,
        stiffness,
        approach: FIGURE_APPROACH,
        runs: runs_of(ctx, file, stiffness, FIGURE_APPROACH, seed)?
            .into_iter()
            .map(|r| vec![r])
            .collect(),
    };
    let (n, _) = case.best_fixed();
    let mut specs: Vec<(String, ControllerSpec)> = Vec::new();
    for want in POLICIES {
        let run = sc
            .runs
            .iter()
            .find(|r| r.name == want)
            .ok_or_else(|| anyhow!("{file}: no run \"{want}\""))?;
        specs.push((want.to_string(), run.controller.clone()));
    }
    specs.insert(
        2,
        (
            format!("best fixed n = {n:.1}"),
            ControllerSpec::Hybrid(Policy::Fixed(FixedDuty(n))),
        ),
    );
    let end = 1.0;
    let (mut force, mut position) = (Vec::new(), Vec::new());
    let mut reference = None;
    for (i, (name, spec)) in specs.iter().enumerate() {
        let (_, trace) = run_one(&base, spec, true)?;
        let trace: Vec<_> = trace.into_iter().filter(|s| s.0 <= end).collect();
        let t: Vec<f64> = trace.iter().map(|s| s.0).collect();
        force.push(Series {
            color: Some(i),
            ..Series::new(name.clone(), t.clone(), trace.iter().map(|s| s.1).collect())
        });
        position.push(Series {
            color: Some(i),
            ..Series::new(name.clone(), t.clone(), trace.iter().map(|s| s.2).collect())
        });
        if reference.is_none() {
            reference = Some((t, trace.iter().map(|s| s.3).collect::<Vec<_>>()));
        }
    }
    if let Some((t, xr)) = reference {
        let gap = gap_of(&base);
        position.push(Series {
            dashed: true,
            color: Some(specs.len()),
            ..Series::new("reference x_r", t.clone(), xr)
        });
        position.push(Series {
            dashed: true,
            color: Some(specs.len() + 1),
            ..Series::new("wall surface", t.clone(), vec![gap; t.len()])
        });
    }
    let dir = ctx.section_dir("contact")?;
    let stem = format!("impact_{}_{label}", grid.label.to_lowercase());
    let png = dir.join(format!("{stem}.png"));
    let fig = Figure {
        title: format!(
            "{}, {label} contact, k_e = {stiffness} N/m: {}, seed {seed}",
            grid.label, APPROACHES[FIGURE_APPROACH].name
        ),
        x_label: "t (s)".into(),
        panels: vec![
            Panel {
                y_label: "wall force −n̂·F_ext (N)".into(),
                series: force,
                y_range: None,
            },
            Panel {
                y_label: "normal position x (m)".into(),
                series: position,
                y_range: None,
            },
        ],
        size: Some((1000, 720)),
    };
    save_figure(&fig, &png, &png.with_extension("svg")).map_err(|e| anyhow!("{e}"))?;
    Ok(FigureRef {
        svg: format!("contact/{stem}.svg"),
        png: format!("contact/{stem}.png"),
        caption: format!(
            "{}, {label} contact (k_e = {stiffness} N/m), {}: the wall's force and the position \
             through impact, first second, noise seed {seed}",
            grid.label, APPROACHES[FIGURE_APPROACH].name
        ),
    })
}

/// 9. Contact transitions.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let seeds = super::fresh_seeds::seeds(ctx);
    let mut s = Section {
        id: "contact".into(),
        title: "9. Contact transitions: approach, impact, loss of contact".into(),
        figures_of_thesis:
            "beyond the thesis (its ch. 7 names contact transitions as the open problem; issue 18)"
                .into(),
        text: format!(
            "The thesis keeps the robot in contact with a bilateral spring. Here the 1-DOF mass, and the arm's end effector along its wall's normal n̂, start at rest 5 cm outside a unilateral wall that only pushes: Hunt–Crossley, F = k_e δ + λ δ δ̇ for penetration δ > 0, clipped at zero (exponent p = 1, λ = {DAMPING_PER_STIFFNESS} s/m · k_e; MODEL §6a). The command moves at constant velocity (a ramp at 0.2 m/s or 1 m/s) or steps, to 0.3 m, 25 cm beyond the wall; runs of 2 s; every nominal parameter of the plants (model error, friction, 2 ms delay, σ = 1 N noise). The arm's grid is smaller (10, 1000 and 10 000 N/m; the 1 m/s ramp and the step) to keep the section at seconds. J is against the reference of MODEL §6a: the desired impedance against the same unilateral wall from the same gap. Metrics (MODEL §6a): peak force = the largest true wall force; bounces = losses of contact after the first contact, at the 1 ms samples; settling time = from the first contact to the first sample from which the force stays within max({:.0} % of the final force, {SETTLE_BAND_FLOOR} N) of the final force (the mean over the last 10 % of the run); energy = ∫ F dx, the work done on the wall. Every number is the median over noise seeds {} … {} (no training used them). Best fixed n: the n of the 0.1 grid with the lowest median J in that case (it knows the case; the policies do not). The networks are weights/mass and weights/arm (trained in bilateral contact only, starting in contact: they have never seen free space); the estimated map reads maps/mass_optimal_wide.csv (arm: maps/arm_optimal_wide.csv) at its online estimate, with the estimator of section 3b as shipped (it regresses every sample, free space included, and its prior on the offset k_e x_e, 5 N, assumes the spring at rest at the start) and, as \"contact-aware\", told about the wall: samples with |F̃| < 3 N (3σ) are not regressed on and the offset's prior is 1000 N. `scenarios/contact_mass.toml` and `scenarios/contact_arm.toml` are one case each; `impadm simulate` runs them.",
            100.0 * SETTLE_BAND_FRACTION,
            seeds[0],
            seeds[seeds.len() - 1]
        ),
        ..Section::default()
    };
    // Every (plant, stiffness, approach, seed) in parallel.
    let mut jobs: Vec<(usize, f64, usize, u64)> = Vec::new();
    for (p, grid) in PLANTS.iter().enumerate() {
        for &k in grid.stiffnesses(ctx) {
            for &a in grid.approaches(ctx) {
                for &sd in &seeds {
                    jobs.push((p, k, a, sd));
                }
            }
        }
    }
    let bar = ctx.task(
        "runs of the contact grids (14 controllers each)",
        jobs.len() as u64,
    );
    let results = jobs
        .par_iter()
        .map(|&(p, k, a, sd)| {
            let r = runs_of(ctx, PLANTS[p].file, k, a, sd);
            bar.inc(1);
            r
        })
        .collect::<Result<Vec<_>>>()?;
    let mut cases: Vec<Case> = Vec::new();
    for (p, grid) in PLANTS.iter().enumerate() {
        for &stiffness in grid.stiffnesses(ctx) {
            for &a in grid.approaches(ctx) {
                let per_seed: Vec<&Vec<RunAtWall>> = jobs
                    .iter()
                    .zip(&results)
                    .filter(|(j, _)| j.0 == p && same(j.1, stiffness) && j.2 == a)
                    .map(|(_, r)| r)
                    .collect();
                let columns = per_seed[0].len();
                cases.push(Case {
                    plant: p,
                    stiffness,
                    approach: a,
                    runs: (0..columns)
                        .map(|c| per_seed.iter().map(|r| r[c]).collect())
                        .collect(),
                });
            }
        }
    }
    for (p, grid) in PLANTS.iter().enumerate() {
        // Figures: soft, medium, stiff (those of the plant's grid).
        for (k, label) in [(10.0, "soft"), (1000.0, "medium"), (10_000.0, "stiff")] {
            if grid.stiffnesses(ctx).iter().any(|&x| same(x, k)) {
                s.figures.push(figure(ctx, grid, k, seeds[0], label)?);
            }
        }
        // A table per stiffness.
        for &stiffness in grid.stiffnesses(ctx) {
            let mut rows = Vec::new();
            for case in cases
                .iter()
                .filter(|c| c.plant == p && same(c.stiffness, stiffness))
            {
                for (name, c) in shown(case) {
                    rows.push(vec![
                        APPROACHES[case.approach].name.into(),
                        name,
                        format!("{:.1}", case.median_peak(c)),
                        format!("{}", case.median_bounces(c)),
                        fmt_settling(case.median_settling(c)),
                        fmt_cost(case.median_cost(c)),
                        format!("{:.3}", case.median_energy(c)),
                    ]);
                }
            }
            s.tables.push(Table {
                caption: format!(
                    "{}, k_e = {stiffness} N/m: medians over {} fresh noise seeds",
                    grid.label,
                    seeds.len()
                ),
                header: [
                    "approach",
                    "controller",
                    "peak force (N)",
                    "bounces",
                    "settling time (s)",
                    "J (m² s)",
                    "energy into the wall (J)",
                ]
                .map(String::from)
                .to_vec(),
                rows,
            });
        }
        s.tables.push(Table {
            caption: format!(
                "{}: which controller is best where (medians; ties listed)",
                grid.label
            ),
            header: [
                "k_e (N/m)",
                "approach",
                "lowest J",
                "lowest peak force",
                "fewest bounces",
            ]
            .map(String::from)
            .to_vec(),
            rows: cases
                .iter()
                .filter(|c| c.plant == p)
                .map(|c| {
                    vec![
                        format!("{}", c.stiffness),
                        APPROACHES[c.approach].name.into(),
                        least(c, |i| c.median_cost(i)),
                        least(c, |i| c.median_peak(i)),
                        least(c, |i| c.median_bounces(i)),
                    ]
                })
                .collect(),
        });
        let mine: Vec<&Case> = cases.iter().filter(|c| c.plant == p).collect();
        claims(&mut s, grid, &mine);
    }
    Ok(s)
}

fn claims(s: &mut Section, grid: &PlantGrid, cases: &[&Case]) {
    let prefix = grid.claim_prefix;
    let (at_lead, in_lead) = if prefix.is_empty() {
        ("At", "In")
    } else {
        ("Contact, arm: at", "Contact, arm: in")
    };
    let at = |k: f64| cases.iter().copied().filter(move |c| same(c.stiffness, k));
    let name = |c: &Case| APPROACHES[c.approach].name;
    let thesis = "Issue 18's expectation (the thesis names contact transitions as future work, ch. 7, and motivates the framework with servicing a target that must not be pushed away, §4.1).";
    // The two pure controllers at the ends, as the hybrid's premise.
    let stiff: Vec<&Case> = at(STIFFEST).collect();
    let soft: Vec<&Case> = at(SOFTEST).collect();
    let gentle = |c: &Case, i: usize, than: usize| {
        c.median_peak(i) <= c.median_peak(than) && c.median_bounces(i) <= c.median_bounces(than)
    };
    let peaks = |c: &Case, i: usize, than: usize| {
        format!(
            "{}: peak {:.1} vs {:.1} N, bounces {} vs {}",
            name(c),
            c.median_peak(i),
            c.median_peak(than),
            c.median_bounces(i),
            c.median_bounces(than)
        )
    };
    let costs = |c: &Case, i: usize, than: usize| {
        format!(
            "{}: J {} vs {} (ratio {:.2})",
            name(c),
            fmt_cost(c.median_cost(i)),
            fmt_cost(c.median_cost(than)),
            c.median_cost(i) / c.median_cost(than)
        )
    };
    let join = |v: Vec<String>| v.join("; ");
    s.claims.push(claim(
        &format!("{at_lead} a stiff impact ({STIFFEST} N/m) impedance control is gentler than admittance: for every approach its median peak force and its median number of bounces are no higher."),
        thesis,
        join(stiff.iter().map(|c| peaks(c, IMPEDANCE, ADMITTANCE)).collect()),
        !stiff.is_empty() && stiff.iter().all(|c| gentle(c, IMPEDANCE, ADMITTANCE)),
    ));
    s.claims.push(claim(
        &format!("{in_lead} soft contact ({SOFTEST} N/m) admittance control is more accurate than impedance after an approach: for every approach its median J is lower."),
        thesis,
        join(soft.iter().map(|c| costs(c, ADMITTANCE, IMPEDANCE)).collect()),
        !soft.is_empty() && soft.iter().all(|c| c.median_cost(ADMITTANCE) < c.median_cost(IMPEDANCE)),
    ));
    for (policy, label) in [
        (NETWORK, "network"),
        (ESTIMATED, "estimated map"),
        (CONTACT_AWARE, "contact-aware estimated map"),
    ] {
        s.claims.push(claim(
            &format!("Contact, {prefix}{label}: keeps admittance's accuracy in soft contact: at {SOFTEST} N/m its median J is within {COMPARABLE}× of admittance's for every approach."),
            thesis,
            join(soft.iter().map(|c| costs(c, policy, ADMITTANCE)).collect()),
            !soft.is_empty() && soft.iter().all(|c| c.median_cost(policy) <= COMPARABLE * c.median_cost(ADMITTANCE)),
        ));
        s.claims.push(claim(
            &format!("Contact, {prefix}{label}: keeps impedance's gentleness at a stiff impact: at {STIFFEST} N/m, for every approach, no more bounces and no higher peak force than pure impedance (medians)."),
            thesis,
            join(stiff.iter().map(|c| peaks(c, policy, IMPEDANCE)).collect()),
            !stiff.is_empty() && stiff.iter().all(|c| gentle(c, policy, IMPEDANCE)),
        ));
        let all_close: Vec<String> = cases
            .iter()
            .filter(|c| c.median_cost(policy) > COMPARABLE * c.median_cost(c.best_fixed().1))
            .map(|c| {
                format!(
                    "{} N/m, {}: {} vs best fixed n = {:.1}: {}",
                    c.stiffness,
                    name(c),
                    fmt_cost(c.median_cost(policy)),
                    c.best_fixed().0,
                    fmt_cost(c.median_cost(c.best_fixed().1))
                )
            })
            .collect();
        s.claims.push(claim(
            &format!("Contact, {prefix}{label}: its median J is within {COMPARABLE}× of the best fixed n's in every case of the grid."),
            thesis,
            if all_close.is_empty() {
                format!("all {} cases within", cases.len())
            } else {
                format!(
                    "{} of {} cases within; outside: {}",
                    cases.len() - all_close.len(),
                    cases.len(),
                    all_close.join("; ")
                )
            },
            all_close.is_empty(),
        ));
    }
}
