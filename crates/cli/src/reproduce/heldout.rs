//! The out-of-sample section: the adaptive policies on noise seeds and stiffnesses no training
//! used, against every fixed duty, with medians, spreads and per-run win counts
//! (`impadm::train::heldout`).

use super::Ctx;
use super::report::{Claim, FigureRef, Section, Table};
use anyhow::{Context, Result, anyhow};
use impadm::train::{Candidate, HeldOut, HeldOutResult, TrainingSet};
use impadm_plot::{Figure, Panel, Series, save_figure};
use impadm_scenario::PlantKind;
use impadm_scenario::weights::WeightsFile;

/// The fresh noise seeds of the full report (no training or validation used them: the shipped
/// trainings use noise seed 1, their validation seed 101).
pub const SEEDS: std::ops::RangeInclusive<u64> = 1001..=1010;

/// The top of the range a plant's targets apply to (N/m): 4000 for the mass, 3200 for the arm.
pub fn top(plant: PlantKind) -> f64 {
    match plant {
        PlantKind::Mass => 4000.0,
        PlantKind::Arm => 3200.0,
    }
}

/// The stiffness a plant is also shown at beyond [`top`], outside every training range (N/m).
pub fn beyond(plant: PlantKind) -> f64 {
    match plant {
        PlantKind::Mass => 5000.0,
        PlantKind::Arm => 4000.0,
    }
}

/// The held-out stiffness grid of a plant (N/m): 10 and every odd hundred up to [`top`], none
/// of them in the recommended trainings' sets (the thesis procedure's 10 + 200 i meets it only
/// at 10), then [`beyond`] (shown, not part of the targets).
pub fn grid(plant: PlantKind, quick: bool) -> Vec<f64> {
    let top = top(plant);
    let step = if quick { 1000.0 } else { 200.0 };
    let mut k = vec![10.0];
    let mut x = 100.0;
    while x < top {
        k.push(x);
        x += step;
    }
    k.push(top);
    k.push(beyond(plant));
    k
}

/// The targets a policy must meet at every stiffness of the grid up to `top`: the fraction of
/// runs that beat both pure controllers, and the largest ratio of median J to the best fixed
/// n's.
pub fn targets(plant: PlantKind) -> (f64, f64) {
    match plant {
        PlantKind::Mass => (0.9, 1.25),
        PlantKind::Arm => (0.8, 1.35),
    }
}

fn label(plant: PlantKind) -> &'static str {
    match plant {
        PlantKind::Mass => "1-DOF",
        PlantKind::Arm => "arm",
    }
}

/// The policies compared: the recommended one and the thesis-faithful one.
fn policies(plant: PlantKind) -> [(&'static str, &'static str); 2] {
    match plant {
        PlantKind::Mass => [
            ("recommended", "weights/mass/weights.json"),
            ("thesis procedure", "weights/mass_budget/weights.json"),
        ],
        PlantKind::Arm => [
            ("thesis procedure", "weights/arm_table_5_4/weights.json"),
            (
                "recommended protocol, not shipped",
                "weights/arm_normalised/weights.json",
            ),
        ],
    }
}

fn load_network(ctx: &Ctx, rel: &str, plant: PlantKind) -> Result<Candidate> {
    let path = ctx.data(rel);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let (_, net) = WeightsFile::parse(&text, plant).map_err(|e| anyhow!("{}: {e}", rel))?;
    Ok(Candidate::Neural(net))
}

/// Evaluates one policy of `plant` on the held-out protocol.
pub fn evaluate(
    ctx: &Ctx,
    plant: PlantKind,
    rel: &str,
    seeds: Vec<u64>,
    stiffness: Vec<f64>,
) -> Result<HeldOutResult> {
    let mut set = match plant {
        PlantKind::Mass => TrainingSet::thesis_mass(),
        PlantKind::Arm => TrainingSet::thesis_arm(),
    };
    set.stiffness = stiffness;
    let candidate = load_network(ctx, rel, plant)?;
    ctx.task(&format!("held-out evaluation of {rel}"), 1);
    HeldOut::new(set, seeds)
        .evaluate(&candidate)
        .map_err(|e| anyhow!("held-out evaluation of {rel}: {e}"))
}

fn claim(statement: String, thesis: &str, measured: String, holds: bool) -> Claim {
    Claim {
        statement,
        thesis: thesis.into(),
        measured,
        holds,
    }
}

/// The rows of the per-stiffness table of one policy.
fn rows(r: &HeldOutResult) -> Vec<Vec<String>> {
    r.per_stiffness
        .iter()
        .map(|s| {
            vec![
                format!("{}", s.stiffness),
                format!("{:.3e}", s.policy.median),
                format!("{:.2e} … {:.2e}", s.policy.q1, s.policy.q3),
                format!("{:.2}", r.duties[s.best_fixed]),
                format!("{:.3e}", s.fixed[s.best_fixed].median),
                format!("{:.2}", s.ratio_to_best_fixed),
                format!("{}/{}", s.vs_both.won, s.vs_both.of),
                format!("{}/{}", s.vs_best_fixed.won, s.vs_best_fixed.of),
            ]
        })
        .collect()
}

/// The per-stiffness figure: log10 of the median J (policy with its quartiles, best fixed n,
/// impedance, admittance), the ratio to the best fixed n, and the share of runs won.
fn figure(
    plant: PlantKind,
    results: &[(&str, HeldOutResult)],
    png: &std::path::Path,
    svg: &std::path::Path,
) -> Result<()> {
    let lg = |v: f64| v.max(1e-12).log10();
    let (first_name, first) = &results[0];
    let k: Vec<f64> = first.per_stiffness.iter().map(|s| s.stiffness).collect();
    let n0 = first.duties.iter().position(|n| *n == 0.0).expect("n = 0");
    let n1 = first
        .duties
        .iter()
        .position(|n| (n - 1.0).abs() < 1e-12)
        .expect("n = 1");
    let col = |f: &dyn Fn(&impadm::train::StiffnessResult) -> f64, r: &HeldOutResult| -> Vec<f64> {
        r.per_stiffness.iter().map(f).collect()
    };
    let mut cost = vec![
        Series::new(
            "best fixed n (median)",
            k.clone(),
            col(&|s| lg(s.fixed[s.best_fixed].median), first),
        ),
        Series::new(
            "impedance (median)",
            k.clone(),
            col(&|s| lg(s.fixed[n0].median), first),
        ),
        Series::new(
            "admittance (median)",
            k.clone(),
            col(&|s| lg(s.fixed[n1].median), first),
        ),
    ];
    let (target_win, target_ratio) = targets(plant);
    let mut ratio = vec![Series {
        dashed: true,
        ..Series::new(
            format!("target {target_ratio}"),
            vec![k[0], k[k.len() - 1]],
            vec![target_ratio, target_ratio],
        )
    }];
    let mut wins = vec![Series {
        dashed: true,
        ..Series::new(
            format!("target {:.0} %", 100.0 * target_win),
            vec![k[0], k[k.len() - 1]],
            vec![100.0 * target_win; 2],
        )
    }];
    for (name, r) in results {
        cost.push(Series::new(
            format!("{name} (median)"),
            k.clone(),
            col(&|s| lg(s.policy.median), r),
        ));
        if name == first_name {
            let q1 = col(&|s| lg(s.policy.q1), r);
            let q3 = col(&|s| lg(s.policy.q3), r);
            for (q, y) in [("q1", q1), ("q3", q3)] {
                cost.push(Series {
                    dashed: true,
                    ..Series::new(format!("{name} ({q})"), k.clone(), y)
                });
            }
        }
        ratio.push(Series::new(
            (*name).to_string(),
            k.clone(),
            col(&|s| s.ratio_to_best_fixed.min(10.0), r),
        ));
        wins.push(Series::new(
            (*name).to_string(),
            k.clone(),
            col(&|s| 100.0 * s.vs_both.fraction(), r),
        ));
    }
    let fig = Figure {
        title: format!(
            "{}: out of sample ({} fresh noise seeds per stiffness, ±0.5 m steps)",
            label(plant),
            first.seeds.len()
        ),
        x_label: "k_e (N/m)".into(),
        panels: vec![
            Panel {
                y_label: "log10 J (m² s)".into(),
                series: cost,
                y_range: None,
            },
            Panel {
                y_label: "J / J(best fixed n)".into(),
                series: ratio,
                y_range: Some((0.0, 5.0)),
            },
            Panel {
                y_label: "runs beating both pure (%)".into(),
                series: wins,
                y_range: Some((0.0, 100.0)),
            },
        ],
        size: Some((900, 900)),
    };
    save_figure(&fig, png, svg).map_err(|e| anyhow!("{e}"))
}

/// The section.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "heldout";
    let dir = ctx.section_dir(id)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let mut s = Section {
        id: id.into(),
        title: "3a. Out of sample: fresh noise seeds and held-out stiffnesses".into(),
        figures_of_thesis: "§6.1 (the claims of figs 6.1–6.8, checked over many runs)".into(),
        text: format!(
            "A single run shows one noise realisation, and the thesis's figures show runs whose noise the network was trained on (its training uses one fixed noise draw per run). Here every policy runs on {n} noise seeds no training or validation used ({a} … {b}), at stiffnesses outside every training set (10 N/m and the odd hundreds up to 4000 N/m for the 1-DOF mass and 3200 N/m for the arm, where the targets apply; then 5000 and 4000 N/m, beyond every training range, shown but not part of the targets), with both ±0.5 m steps: {runs} runs per stiffness. Every controller meets the same noise in the same run (common random numbers), so a win is a difference of the controllers. The best fixed n is the duty of the 0.05 grid with the lowest median J at that stiffness, taken on the same seeds: the best a fixed duty that knew k_e could do. J is summed over the two steps per seed; wins are counted per run. \"Recommended\" is the policy trained on several noise draws per run with per-stiffness normalised costs and chosen on a validation seed (weights/mass, weights/arm; docs/TRAINING.md); \"thesis procedure\" is the thesis's single-draw training (weights/mass_budget, weights/arm_table_5_4).",
            n = seeds.len(),
            a = seeds[0],
            b = seeds[seeds.len() - 1],
            runs = 2 * seeds.len()
        ),
        ..Section::default()
    };
    for plant in [PlantKind::Mass, PlantKind::Arm] {
        let lab = label(plant);
        let stiffness = grid(plant, ctx.quick);
        let (target_win, target_ratio) = targets(plant);
        let mut results = Vec::new();
        for (name, rel) in policies(plant) {
            let r = evaluate(ctx, plant, rel, seeds.clone(), stiffness.clone())?;
            s.tables.push(Table {
                caption: format!(
                    "{lab}, {name} policy ({rel}): J summed over ±0.5 m per seed, m² s; wins per run"
                ),
                header: [
                    "k_e (N/m)",
                    "median J",
                    "q1 … q3",
                    "best fixed n",
                    "its median J",
                    "ratio",
                    "beats both pure",
                    "beats best fixed n",
                ]
                .map(String::from)
                .to_vec(),
                rows: rows(&r),
            });
            let within: Vec<&impadm::train::StiffnessResult> = r
                .per_stiffness
                .iter()
                .filter(|x| x.stiffness <= top(plant))
                .collect();
            let worst_win = within
                .iter()
                .min_by(|a, b| a.vs_both.fraction().total_cmp(&b.vs_both.fraction()))
                .expect("a stiffness");
            let worst_ratio = within
                .iter()
                .max_by(|a, b| a.ratio_to_best_fixed.total_cmp(&b.ratio_to_best_fixed))
                .expect("a stiffness");
            let short = |v: &[f64]| {
                let v: Vec<f64> = v.iter().copied().filter(|k| *k <= top(plant)).collect();
                format!(
                    "{} … {} N/m ({} stiffnesses)",
                    v[0],
                    v[v.len() - 1],
                    v.len()
                )
            };
            s.claims.push(claim(
                format!("{lab}, {name} policy: beats both pure controllers in at least {:.0} % of the fresh-seed runs at every held-out stiffness, {} (§6.1).", 100.0 * target_win, short(&stiffness)),
                "In any case it improves the performance of the pure impedance and admittance control. (We read \"in any case\" per run; the threshold below 100 % leaves room for runs where a pure controller and the policy act alike and the noise decides.)",
                format!(
                    "worst: {}/{} runs at {} N/m; {} of {} stiffnesses meet the threshold",
                    worst_win.vs_both.won,
                    worst_win.vs_both.of,
                    worst_win.stiffness,
                    within.iter().filter(|x| x.vs_both.fraction() >= target_win).count(),
                    within.len()
                ),
                worst_win.vs_both.fraction() >= target_win,
            ));
            s.claims.push(claim(
                format!("{lab}, {name} policy: its median J is within {target_ratio}× the best fixed n's at every held-out stiffness (§6.1)."),
                "An error response comparable to the one with the best fixed n, at the extremes and in the middle of the range. (\"Comparable\" is ours to quantify: we take 1.25× for the 1-DOF mass and 1.35× for the arm, about the spread of J over noise seeds at one stiffness.)",
                format!(
                    "worst: {:.2}× at {} N/m (policy {:.3e}, best fixed n = {:.2}: {:.3e}); {} of {} stiffnesses within",
                    worst_ratio.ratio_to_best_fixed,
                    worst_ratio.stiffness,
                    worst_ratio.policy.median,
                    r.duties[worst_ratio.best_fixed],
                    worst_ratio.fixed[worst_ratio.best_fixed].median,
                    within.iter().filter(|x| x.ratio_to_best_fixed <= target_ratio).count(),
                    within.len()
                ),
                worst_ratio.ratio_to_best_fixed <= target_ratio,
            ));
            results.push((name, r));
        }
        let base = dir.join(format!("heldout_{}", plant_id(plant)));
        figure(
            plant,
            &results,
            &base.with_extension("png"),
            &base.with_extension("svg"),
        )?;
        s.figures.push(FigureRef {
            svg: format!("{id}/heldout_{}.svg", plant_id(plant)),
            png: format!("{id}/heldout_{}.png", plant_id(plant)),
            caption: format!(
                "{lab}: median J (quartiles dashed) against the best fixed n and the pure controllers, the ratio to the best fixed n, and the share of runs that beat both pure controllers, per held-out stiffness"
            ),
        });
    }
    Ok(s)
}

fn plant_id(plant: PlantKind) -> &'static str {
    match plant {
        PlantKind::Mass => "mass",
        PlantKind::Arm => "arm",
    }
}
