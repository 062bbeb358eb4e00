//! Section 3c: the thesis's training studies, evaluated on the shipped networks only (no
//! training runs here): the training command (§5.2.1, figs 5.4–5.7: forward step only, steps
//! both ways, the double step) and the second stage (§5.2.4, table 5.3, fig 5.10; the arm's
//! narrowing stage of §5.4), all on noise seeds no training used and on stiffnesses off every
//! training grid.
//!
//! One pass of the batched kernels per fresh seed scores every network and every fixed duty of
//! the 0.05 grid on the same noise (common random numbers), so the section adds seconds.

use super::Ctx;
use super::report::{Claim, FigureRef, Section, Table};
use anyhow::{Context, Result, anyhow};
use impadm::control::ControllerSpec;
use impadm::policy::Policy;
use impadm::sim::FnObserver;
use impadm::train::{
    BatchFitness, Candidate, PlantTemplate, SecondStep, Spread, TrainingSet, heldout::duty_grid,
};
use impadm_plot::{Figure, Panel, Series, save_figure};
use impadm_scenario::PlantKind;
use impadm_scenario::weights::WeightsFile;

/// The GA seeds every command variant was trained with (`--seed`).
pub const GA_SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

/// The training commands of the study: label, folder prefix under `weights/command_study/`,
/// and the configuration that trains it.
pub const COMMANDS: [(&str, &str, &str); 3] = [
    (
        "forward step only",
        "forward",
        "configs/mass_command_forward.toml",
    ),
    (
        "steps both ways (the default)",
        "both",
        "configs/mass_budget.toml",
    ),
    ("double step", "double", "configs/mass_command_double.toml"),
];

/// The double step of the study: +0.5 m at t = 0, back to the contact point at 1 s, in a 2 s run.
pub const DOUBLE: SecondStep = SecondStep { at: 1.0, to: 0.0 };

/// The stiffness of the fig 5.7 analogue (error traces of the double-step networks), N/m.
const TRACE_KE: f64 = 610.0;

/// The weights file of command `prefix`, GA seed `seed`.
pub fn study_weights(prefix: &str, seed: u64) -> String {
    format!("weights/command_study/{prefix}_seed{seed}/weights.json")
}

/// A shipped network and its recorded training fitness.
pub struct Net {
    /// The network.
    pub candidate: Candidate,
    /// `provenance.fitness` (on its own training set and noise), if recorded.
    pub trained_f: Option<f64>,
    /// `provenance.evaluations`.
    pub evaluations: Option<u64>,
}

/// Loads a weights file of `plant`.
pub fn load(ctx: &Ctx, rel: &str, plant: PlantKind) -> Result<Net> {
    let path = ctx.data(rel);
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let (file, net) = WeightsFile::parse(&text, plant).map_err(|e| anyhow!("{rel}: {e}"))?;
    Ok(Net {
        candidate: Candidate::Neural(net),
        trained_f: file.provenance.fitness,
        evaluations: file.provenance.evaluations,
    })
}

/// The costs of some policies and of every fixed duty of the 0.05 grid on fresh seeds.
pub struct Fresh {
    /// The set (stiffnesses, steps); its noise seed is replaced by each of `seeds`.
    pub set: TrainingSet,
    /// The noise seeds.
    pub seeds: Vec<u64>,
    /// How many of the candidates are policies (the rest are the duties).
    pub policies: usize,
    /// The duties.
    pub duties: Vec<f64>,
    /// `costs[seed][candidate][run]`, a run that did not finish at the set's penalty.
    pub costs: Vec<Vec<Vec<f64>>>,
}

impl Fresh {
    /// Scores `policies` and the duty grid on `set` once per seed.
    pub fn new(set: TrainingSet, seeds: &[u64], policies: &[Candidate]) -> Result<Self> {
        let duties = duty_grid(20);
        let mut cands = policies.to_vec();
        cands.extend(duties.iter().map(|&n| Candidate::Fixed(n)));
        let mut costs = Vec::new();
        for &seed in seeds {
            let mut s = set.clone();
            s.noise_seed = seed;
            let fit = BatchFitness::new(s).map_err(|e| anyhow!("fresh seed {seed}: {e}"))?;
            costs.push(
                fit.costs(&cands)
                    .into_iter()
                    .map(|c| c.into_iter().map(|c| c.unwrap_or(set.penalty)).collect())
                    .collect(),
            );
        }
        Ok(Self {
            set,
            seeds: seeds.to_vec(),
            policies: policies.len(),
            duties,
            costs,
        })
    }

    fn steps(&self) -> usize {
        self.set.steps.len()
    }

    /// Candidate `c`'s `J` per seed at stiffness `i`, step `d` (`None`: summed over the steps).
    pub fn per_seed(&self, c: usize, i: usize, d: Option<usize>) -> Vec<f64> {
        let s = self.steps();
        self.costs
            .iter()
            .map(|per| match d {
                Some(d) => per[c][i * s + d],
                None => per[c][i * s..(i + 1) * s].iter().sum(),
            })
            .collect()
    }

    /// The median over the seeds.
    pub fn median(&self, c: usize, i: usize, d: Option<usize>) -> f64 {
        Spread::of(&self.per_seed(c, i, d)).median
    }

    /// The candidate index of the best fixed duty (lowest median) at `i`, `d`.
    pub fn best_fixed(&self, i: usize, d: Option<usize>) -> usize {
        (self.policies..self.policies + self.duties.len())
            .min_by(|a, b| self.median(*a, i, d).total_cmp(&self.median(*b, i, d)))
            .expect("duties")
    }

    /// Policy `p`'s median over the best fixed duty's.
    pub fn ratio(&self, p: usize, i: usize, d: Option<usize>) -> f64 {
        self.median(p, i, d) / self.median(self.best_fixed(i, d), i, d)
    }

    /// Seeds in which policy `p` beats both pure controllers at `i`, `d`.
    pub fn beats_both(&self, p: usize, i: usize, d: Option<usize>) -> usize {
        let (imp, adm) = (self.policies, self.policies + self.duties.len() - 1);
        let (a, x, y) = (
            self.per_seed(p, i, d),
            self.per_seed(imp, i, d),
            self.per_seed(adm, i, d),
        );
        (0..a.len()).filter(|&j| a[j] < x[j] && a[j] < y[j]).count()
    }

    /// The fresh-seed reward of policy `p` for step `d` (`None`: all steps): the mean over the
    /// seeds of `J` summed over the stiffnesses `<= top`, eq 5.6–5.7 on fresh noise.
    pub fn reward(&self, p: usize, d: Option<usize>, top: f64) -> f64 {
        let mut total = 0.0;
        for (i, k) in self.set.stiffness.iter().enumerate() {
            if *k <= top {
                total += self.per_seed(p, i, d).iter().sum::<f64>();
            }
        }
        total / self.seeds.len() as f64
    }

    /// Policy `p`'s summary over the stiffnesses `<= top` for step `d`.
    pub fn summary(&self, p: usize, d: Option<usize>, top: f64) -> Summary {
        let within: Vec<usize> = (0..self.set.stiffness.len())
            .filter(|&i| self.set.stiffness[i] <= top)
            .collect();
        let ratios: Vec<f64> = within.iter().map(|&i| self.ratio(p, i, d)).collect();
        let (wi, worst) = ratios
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(j, r)| (within[j], *r))
            .expect("a stiffness");
        let won: usize = within.iter().map(|&i| self.beats_both(p, i, d)).sum();
        let runs_per = self.seeds.len() * if d.is_some() { 1 } else { self.steps() };
        let won = if d.is_some() {
            won
        } else {
            // Summed over the steps, a seed is one comparison; count per run instead.
            (0..self.steps())
                .map(|d| {
                    within
                        .iter()
                        .map(|&i| self.beats_both(p, i, Some(d)))
                        .sum::<usize>()
                })
                .sum()
        };
        Summary {
            median_ratio: Spread::of(&ratios).median,
            worst_ratio: worst,
            worst_at: self.set.stiffness[wi],
            beats_both: won as f64 / (within.len() * runs_per) as f64,
            reward: self.reward(p, d, top),
        }
    }
}

/// A policy over the held-out stiffnesses of one direction (or both).
#[derive(Debug, Clone, Copy)]
pub struct Summary {
    /// The median over the stiffnesses of the ratio of median J to the best fixed n's.
    pub median_ratio: f64,
    /// The largest such ratio …
    pub worst_ratio: f64,
    /// … and where (N/m).
    pub worst_at: f64,
    /// The share of runs that beat both pure controllers.
    pub beats_both: f64,
    /// The fresh-seed reward (m² s): mean over seeds of J summed over the stiffnesses.
    pub reward: f64,
}

/// The held-out 1-DOF set: the report's held-out stiffnesses, ±0.5 m.
pub fn mass_set(quick: bool) -> TrainingSet {
    let mut set = TrainingSet::thesis_mass();
    set.stiffness = super::heldout::grid(PlantKind::Mass, quick);
    set
}

/// The double-step set on `stiffness`: each run +0.5 m at 0, back to 0 at 1 s, 2 s long; with
/// `first_only`, the same runs cut at 1 s (the first step alone, on the same noise).
pub fn double_set(stiffness: Vec<f64>, first_only: bool) -> TrainingSet {
    let mut set = TrainingSet::thesis_mass();
    set.stiffness = stiffness;
    set.steps = vec![0.5];
    if !first_only {
        set.second_step = Some(DOUBLE);
        if let PlantTemplate::Mass(m) = &mut set.plant {
            m.sim.samples = m.sim.timing.samples_in(2.0).expect("2 s");
        }
    }
    set
}

/// `x − x_r` over a run of `set`'s stiffness `i`, step `d` on noise seed `seed` (scalar simulator).
fn error_trace(
    set: &TrainingSet,
    i: usize,
    d: usize,
    seed: u64,
    c: &Candidate,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let mut s = set.clone();
    s.noise_seed = seed;
    let r = s
        .run_specs()
        .find(|r| r.stiffness_index == i && r.step_index == d)
        .expect("a run");
    let setup = s.mass_setup(&r).expect("mass");
    let spec = match c {
        Candidate::Neural(n) => ControllerSpec::Hybrid(Policy::Neural(*n)),
        Candidate::Fixed(n) => ControllerSpec::Hybrid(Policy::Fixed(impadm::policy::FixedDuty(*n))),
        _ => return Err(anyhow!("a network or a fixed duty")),
    };
    let (mut t, mut e) = (Vec::new(), Vec::new());
    setup
        .run_spec(
            &spec,
            &mut FnObserver(|x: &impadm::sim::Sample<'_, impadm::mass::MassPlant>| {
                t.push(x.t);
                e.push(1e3 * (x.position - x.reference));
            }),
        )
        .map_err(|e| anyhow!("{e}"))?;
    Ok((t, e))
}

fn claim(statement: String, thesis: &str, measured: String, holds: bool) -> Claim {
    Claim {
        statement,
        thesis: thesis.into(),
        measured,
        holds,
    }
}

fn f3(v: f64) -> String {
    format!("{v:.3e}")
}

fn opt_f(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |v| format!("{v:.4e}"))
}

/// The median of `v`.
fn med(v: &[f64]) -> f64 {
    Spread::of(v).median
}

fn save(fig: &Figure, dir: &std::path::Path, name: &str) -> Result<()> {
    save_figure(
        fig,
        &dir.join(format!("{name}.png")),
        &dir.join(format!("{name}.svg")),
    )
    .map_err(|e| anyhow!("{e}"))
}

fn fig_ref(id: &str, name: &str, caption: String) -> FigureRef {
    FigureRef {
        svg: format!("{id}/{name}.svg"),
        png: format!("{id}/{name}.png"),
        caption,
    }
}

/// The section.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "training_studies";
    let dir = ctx.section_dir(id)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let top = super::heldout::top(PlantKind::Mass);
    let mut s = Section {
        id: id.into(),
        title: "3c. Training studies: the training command and the second stage".into(),
        figures_of_thesis: "§5.2.1 (figs 5.4–5.7), §5.2.4 (tables 5.2, 5.3, fig 5.10), §5.4".into(),
        text: format!(
            "Every network here was trained offline and is shipped (weights/command_study/, weights/mass_table_5_1, weights/mass_two_stage, weights/arm_two_stage; docs/TRAINING.md, \"Training studies\"); this section only evaluates them, on {n} noise seeds no training used ({a} … {b}) and at the held-out stiffnesses of section 3a (10 N/m and the odd hundreds up to 4000 N/m, then 5000 N/m beyond every training range, which is shown but not summarised). Every network and every fixed n of the 0.05 grid meet the same noise per seed; the best fixed n is taken per stiffness and, for the command study, per step direction.\n\nThe command study trains the thesis's 1-DOF network (table 5.1 bounds, MATLAB ga defaults with the stall test off, at most 50 000 evaluations: configs/mass_budget.toml's settings) with GA seeds 1 … 5 on three commands over the thesis's 17 stiffnesses: a forward step of +0.5 m only (the thesis's first idea used 0 → 1 m; we keep the evaluation's height so that only the direction changes), the default two separate runs of +0.5 m and −0.5 m (GA seed 2 is weights/mass_budget itself), and the double step of fig 5.4, read as one 2 s trajectory that steps to +0.5 m at t = 0 and back to the contact point at t = 1 s (docs/DECISIONS.md 36: the figure's curve is not in the text we have). The ratio is a network's median J over the best fixed n's at that stiffness and direction.\n\nThe second stage narrows the bounds around the first stage's best, x ± (0.15 |x| + 2), and continues with a population of 100 (fig 5.9). weights/mass_table_5_1 is the first stage alone (configs/mass_table_5_1.toml, seed 1: bit for bit stage 0 of weights/mass_two_stage, F = 1.7799e-5); the thesis's own intermediate solution, table 5.2, is shown in our simulator. For the arm the first stage is weights/arm_table_5_4 and the second weights/arm_two_stage (configs/arm_two_stage.toml); table 5.4's column headings are read as grouped by quantity, docs/DECISIONS.md 29.",
            n = seeds.len(),
            a = seeds[0],
            b = seeds[seeds.len() - 1]
        ),
        ..Section::default()
    };

    // ---- The command study -------------------------------------------------------------
    let mut nets = Vec::new(); // (command index, GA seed, net)
    for (ci, (_, prefix, _)) in COMMANDS.iter().enumerate() {
        for seed in GA_SEEDS {
            nets.push((
                ci,
                seed,
                load(ctx, &study_weights(prefix, seed), PlantKind::Mass)?,
            ));
        }
    }
    let stage_rels = [
        (
            "thesis table 5.2 (intermediate)",
            "weights/thesis_table_5_2.json",
        ),
        (
            "first stage (weights/mass_table_5_1)",
            "weights/mass_table_5_1/weights.json",
        ),
        (
            "second stage (weights/mass_two_stage)",
            "weights/mass_two_stage/weights.json",
        ),
    ];
    let stages: Vec<Net> = stage_rels
        .iter()
        .map(|(_, rel)| load(ctx, rel, PlantKind::Mass))
        .collect::<Result<_>>()?;
    let mut cands: Vec<Candidate> = nets.iter().map(|(_, _, n)| n.candidate.clone()).collect();
    cands.extend(stages.iter().map(|n| n.candidate.clone()));
    ctx.task("command study and second stage on fresh seeds", 1);
    let fresh = Fresh::new(mass_set(ctx.quick), &seeds, &cands)?;

    let dirs = [(0usize, "forward +0.5 m"), (1usize, "backward −0.5 m")];
    let mut rows = Vec::new();
    // per command, per direction: the GA seeds' summaries
    let mut by_cmd: Vec<[Vec<Summary>; 2]> =
        (0..COMMANDS.len()).map(|_| [vec![], vec![]]).collect();
    for (p, (ci, seed, net)) in nets.iter().enumerate() {
        let sum = [
            fresh.summary(p, Some(0), top),
            fresh.summary(p, Some(1), top),
        ];
        let mut row = vec![
            COMMANDS[*ci].0.to_string(),
            seed.to_string(),
            opt_f(net.trained_f),
        ];
        for d in 0..2 {
            row.push(f3(sum[d].reward));
            row.push(format!("{:.2}", sum[d].median_ratio));
            row.push(format!("{:.2} at {}", sum[d].worst_ratio, sum[d].worst_at));
            row.push(format!("{:.0} %", 100.0 * sum[d].beats_both));
            by_cmd[*ci][d].push(sum[d]);
        }
        rows.push(row);
    }
    let mut header: Vec<String> = ["command", "GA seed", "F trained (own set, m² s)"]
        .map(String::from)
        .to_vec();
    for (_, dl) in dirs {
        for h in ["R fresh", "median ratio", "worst ratio", "beats both"] {
            header.push(format!("{dl}: {h}"));
        }
    }
    s.tables.push(Table {
        caption: format!(
            "The command study, network by network: on {} fresh seeds at the held-out stiffnesses 10 … {top} N/m. R fresh = mean over the seeds of J summed over the stiffnesses (eq 5.6/5.7 on fresh noise, m² s); ratio = median J over the best fixed n's for that step; beats both = share of runs below both pure controllers. F trained is on each network's own training set (not comparable across commands: one step, two steps, a 2 s run).",
            seeds.len()
        ),
        header,
        rows,
    });
    // The per-command medians over the GA seeds.
    let agg = |ci: usize, d: usize, f: &dyn Fn(&Summary) -> f64| -> f64 {
        med(&by_cmd[ci][d].iter().map(f).collect::<Vec<_>>())
    };
    let mut crow = Vec::new();
    for (ci, (label, _, _)) in COMMANDS.iter().enumerate() {
        let mut r = vec![label.to_string()];
        for d in 0..2 {
            r.push(f3(agg(ci, d, &|x| x.reward)));
            r.push(format!("{:.2}", agg(ci, d, &|x| x.median_ratio)));
            r.push(format!("{:.0} %", 100.0 * agg(ci, d, &|x| x.beats_both)));
        }
        crow.push(r);
    }
    let mut ch = vec!["command".to_string()];
    for (_, dl) in dirs {
        for h in ["R fresh", "median ratio", "beats both"] {
            ch.push(format!("{dl}: {h} (median of 5 GA seeds)"));
        }
    }
    s.tables.insert(
        0,
        Table {
            caption: "The command study: how each training command generalises (medians over GA seeds 1 … 5 of the table below)".into(),
            header: ch,
            rows: crow,
        },
    );

    // Figure: per stiffness and direction, the median over the GA seeds of the ratio.
    let within: Vec<usize> = (0..fresh.set.stiffness.len()).collect();
    let k: Vec<f64> = within.iter().map(|&i| fresh.set.stiffness[i]).collect();
    let mut panels = Vec::new();
    for (d, dl) in dirs {
        let mut series = vec![Series {
            dashed: true,
            ..Series::new("best fixed n", vec![k[0], k[k.len() - 1]], vec![1.0, 1.0])
        }];
        for (ci, (label, _, _)) in COMMANDS.iter().enumerate() {
            let ps: Vec<usize> = (0..nets.len()).filter(|&p| nets[p].0 == ci).collect();
            let y: Vec<f64> = within
                .iter()
                .map(|&i| {
                    med(&ps
                        .iter()
                        .map(|&p| fresh.ratio(p, i, Some(d)))
                        .collect::<Vec<_>>())
                    .min(20.0)
                })
                .collect();
            series.push(Series {
                color: Some(ci + 1),
                ..Series::new(format!("{label} (median of 5 GA seeds)"), k.clone(), y)
            });
        }
        panels.push(Panel {
            y_label: format!("{dl}: J / J(best fixed n)"),
            series,
            y_range: Some((0.0, 6.0)),
        });
    }
    save(
        &Figure {
            title: format!(
                "Training command study: 1-DOF, {} fresh noise seeds per stiffness",
                seeds.len()
            ),
            x_label: "k_e (N/m)".into(),
            panels,
            size: Some((900, 720)),
        },
        &dir,
        "command_ratio",
    )?;
    s.figures.push(fig_ref(
        id,
        "command_ratio",
        "The command study: per held-out stiffness and step direction, the median over the GA seeds of each network's median J over the best fixed n's (capped at 20; 1 is the best fixed n that knows k_e)".into(),
    ));

    // The double step on fresh seeds: the cost of each step of the trajectory.
    let dk = fresh.set.stiffness.clone();
    let dk: Vec<f64> = dk.into_iter().filter(|k| *k <= top).collect();
    let net_cands: Vec<Candidate> = nets.iter().map(|(_, _, n)| n.candidate.clone()).collect();
    let whole = Fresh::new(double_set(dk.clone(), false), &seeds, &net_cands)?;
    let first = Fresh::new(double_set(dk.clone(), true), &seeds, &net_cands)?;
    // Per candidate, stiffness: the median over seeds of J of the first and the second step.
    let halves = |c: usize, i: usize| -> (f64, f64) {
        let w = whole.per_seed(c, i, Some(0));
        let f = first.per_seed(c, i, Some(0));
        let second: Vec<f64> = w.iter().zip(&f).map(|(w, f)| (w - f).max(0.0)).collect();
        (med(&f), med(&second))
    };
    let best_half = |i: usize, h: usize| -> f64 {
        (whole.policies..whole.policies + whole.duties.len())
            .map(|c| {
                if h == 0 {
                    halves(c, i).0
                } else {
                    halves(c, i).1
                }
            })
            .fold(f64::INFINITY, f64::min)
    };
    let half_ratio = |c: usize, h: usize| -> f64 {
        med(&(0..dk.len())
            .map(|i| {
                let (a, b) = halves(c, i);
                (if h == 0 { a } else { b }) / best_half(i, h)
            })
            .collect::<Vec<_>>())
    };
    let mut drows = Vec::new();
    let mut double_classes = Vec::new(); // (seed, trained F, r1, r2)
    for (p, (ci, seed, net)) in nets.iter().enumerate() {
        let (r1, r2) = (half_ratio(p, 0), half_ratio(p, 1));
        if COMMANDS[*ci].1 == "double" {
            double_classes.push((*seed, net.trained_f.unwrap_or(f64::NAN), r1, r2));
        }
        let class = if r1 > 1.25 * r2 {
            "worse on the first step"
        } else if r2 > 1.25 * r1 {
            "worse on the second step"
        } else {
            "between"
        };
        drows.push(vec![
            COMMANDS[*ci].0.to_string(),
            seed.to_string(),
            format!("{r1:.2}"),
            format!("{r2:.2}"),
            class.to_string(),
        ]);
    }
    s.tables.push(Table {
        caption: format!(
            "Every study network on the double-step trajectory (+0.5 m at 0, back to contact at 1 s), {} fresh seeds, stiffnesses 10 … {top} N/m: the median over stiffnesses of the ratio of its J on each step to the best fixed n's on that step (J of the first step from the same runs cut at 1 s). A ratio 25 % above the other step's names the class.",
            seeds.len()
        ),
        header: ["command", "GA seed", "first step: ratio", "second step: ratio", "class"]
            .map(String::from)
            .to_vec(),
        rows: drows,
    });
    // Fig 5.7 analogue: the double-step networks' error on one double-step run.
    let tset = double_set(vec![TRACE_KE], false);
    let mut series = Vec::new();
    for (p, (ci, seed, _)) in nets.iter().enumerate() {
        if COMMANDS[*ci].1 != "double" {
            continue;
        }
        let (t, e) = error_trace(&tset, 0, 0, seeds[0], &cands[p])?;
        series.push(Series::new(format!("double step, GA seed {seed}"), t, e));
    }
    save(
        &Figure {
            title: format!(
                "Double-step networks (fig 5.7): x − x_r at k_e = {TRACE_KE} N/m, noise seed {}",
                seeds[0]
            ),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                y_label: "x − x_r (mm)".into(),
                series,
                y_range: None,
            }],
            size: Some((900, 420)),
        },
        &dir,
        "double_step_error",
    )?;
    s.figures.push(fig_ref(
        id,
        "double_step_error",
        format!("The five double-step networks on one double-step run at {TRACE_KE} N/m (not a training stiffness): the error from the reference through the forward step and the return at 1 s (the thesis's fig 5.7 shows two classes, each underdamped on one of the two steps)"),
    ));

    // Claims of the command study.
    let (fwd, both, dbl) = (0usize, 1usize, 2usize);
    let bw = |ci| agg(ci, 1, &|x| x.reward);
    let fw = |ci| agg(ci, 0, &|x| x.reward);
    let bw_ratio = |ci| agg(ci, 1, &|x| x.median_ratio);
    s.claims.push(claim(
        "Training on the forward step only gives poor performance when the command moves backward (§5.2.1): on fresh seeds, the forward-only networks' backward-step reward is at least 1.25× that of the networks trained on both steps (medians over 5 GA seeds).".into(),
        "The first idea, a single forward step, leads to poor performance when the command position moves backward; the network has to learn both evolutions of states and force.",
        format!(
            "backward R fresh: forward only {} (median ratio {:.2}), both ways {} ({:.2}), i.e. {:.2}×; forward R fresh: forward only {}, both ways {}",
            f3(bw(fwd)), bw_ratio(fwd), f3(bw(both)), bw_ratio(both), bw(fwd) / bw(both), f3(fw(fwd)), f3(fw(both))
        ),
        bw(fwd) >= 1.25 * bw(both),
    ));
    let fs: Vec<f64> = double_classes.iter().map(|c| c.1).collect();
    let (fmin, fmax) = (
        fs.iter().copied().fold(f64::INFINITY, f64::min),
        fs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let first_weak = double_classes.iter().filter(|c| c.2 > 1.25 * c.3).count();
    let second_weak = double_classes.iter().filter(|c| c.3 > 1.25 * c.2).count();
    s.claims.push(claim(
        "With the double step, the GA finds different classes of solutions with comparable fitness, one worse on the first step and one on the second (§5.2.1, fig 5.7): among the 5 GA seeds, training F within 1.5× of each other and at least one network of each class.".into(),
        "With two consecutive steps the GA fails to converge to a good solution: three classes of weights with comparable fitness, two of them underdamped on the first or on the second step respectively, the third in between.",
        format!(
            "training F of the 5 double-step networks {} … {} ({:.2}×); per GA seed (first-step ratio, second-step ratio): {}; {first_weak} worse on the first step, {second_weak} on the second",
            f3(fmin),
            f3(fmax),
            fmax / fmin,
            double_classes
                .iter()
                .map(|c| format!("{}: {:.2}, {:.2}", c.0, c.2, c.3))
                .collect::<Vec<_>>()
                .join("; ")
        ),
        fmax <= 1.5 * fmin && first_weak >= 1 && second_weak >= 1,
    ));
    let worst_dir = |ci| fw(ci).max(bw(ci));
    s.claims.push(claim(
        "Two separate steps are the most suitable training command (§5.2.1): on fresh seeds, the networks trained on both steps have the lowest worse-direction reward, max(R_forward, R_backward), of the three commands (medians over 5 GA seeds).".into(),
        "Hence the most suitable strategy is training the network on two separate steps, one positive and one negative.",
        format!(
            "max(R fwd, R bwd) on fresh seeds: forward only {}, both ways {}, double step {}",
            f3(worst_dir(fwd)),
            f3(worst_dir(both)),
            f3(worst_dir(dbl))
        ),
        worst_dir(both) < worst_dir(fwd) && worst_dir(both) < worst_dir(dbl),
    ));

    // ---- The second stage --------------------------------------------------------------
    let base = nets.len();
    let k10 = fresh
        .set
        .stiffness
        .iter()
        .position(|k| (*k - 10.0).abs() < 1e-9)
        .expect("10 N/m");
    // In-sample F of table 5.2 (its provenance has none): the thesis's set, noise seed 1.
    let t52_f = BatchFitness::new(TrainingSet::thesis_mass())
        .map_err(|e| anyhow!("{e}"))?
        .evaluate(&[stages[0].candidate.clone()])
        .remove(0)
        .fitness;
    let mut srows = Vec::new();
    let mut stage_sum = Vec::new();
    for (j, (label, _)) in stage_rels.iter().enumerate() {
        let p = base + j;
        let all = fresh.summary(p, None, top);
        let f_fresh = fresh
            .reward(p, Some(0), top)
            .max(fresh.reward(p, Some(1), top));
        let best10 = fresh.best_fixed(k10, None) - fresh.policies;
        srows.push(vec![
            label.to_string(),
            opt_f(if j == 0 {
                Some(t52_f)
            } else {
                stages[j].trained_f
            }),
            stages[j].evaluations.map_or("—".into(), |e| e.to_string()),
            f3(fresh.median(p, k10, None)),
            format!(
                "{:.2} (n = {:.2})",
                fresh.ratio(p, k10, None),
                fresh.duties[best10]
            ),
            format!("{}/{}", fresh.beats_both(p, k10, None), seeds.len()),
            f3(f_fresh),
            format!("{:.2}", all.median_ratio),
            format!("{:.2} at {}", all.worst_ratio, all.worst_at),
            format!("{:.0} %", 100.0 * all.beats_both),
        ]);
        stage_sum.push((fresh.median(p, k10, None), f_fresh, all));
    }
    let stage_header: Vec<String> = [
        "policy",
        "F, training set (noise seed 1)",
        "evaluations",
        "10 N/m: median J",
        "10 N/m: ratio (best fixed n)",
        "10 N/m: seeds beating both",
        "F fresh = max(R fwd, R bwd)",
        "set: median ratio",
        "set: worst ratio",
        "set: runs beating both",
    ]
    .map(String::from)
    .to_vec();
    s.tables.push(Table {
        caption: format!(
            "1-DOF, first stage against second stage (table 5.3, fig 5.10) and the thesis's table 5.2 weights: J summed over ±0.5 m per seed, {} fresh seeds; \"set\" = the held-out stiffnesses 10 … {top} N/m",
            seeds.len()
        ),
        header: stage_header.clone(),
        rows: srows,
    });
    let (t52, st1, st2) = (&stage_sum[0], &stage_sum[1], &stage_sum[2]);
    s.claims.push(claim(
        "The second stage, within bounds narrowed around the first stage's solution, improves on it at 10 N/m (fig 5.10; 1-DOF, our two stages): lower median J on fresh seeds.".into(),
        "Restricting the bounds around the intermediate solution (table 5.3) improves the accuracy; fig 5.10 shows the improvement of the final coefficients over table 5.2's at 10 N/m.",
        format!(
            "median J at 10 N/m: first stage {}, second stage {} ({:.2}×); training F 1.7799e-5 → {}",
            f3(st1.0),
            f3(st2.0),
            st2.0 / st1.0,
            opt_f(stages[2].trained_f)
        ),
        st2.0 < st1.0,
    ));
    s.claims.push(claim(
        "The second stage improves on the first over the stiffness set (§5.2.4; 1-DOF): lower fresh-seed F and a lower median ratio to the best fixed n.".into(),
        "Once a good candidate is found the bounds are restricted around it in order to increase the accuracy of the solution.",
        format!(
            "F fresh: first stage {}, second stage {}; median ratio {:.2} → {:.2}; runs beating both {:.0} % → {:.0} %",
            f3(st1.1),
            f3(st2.1),
            st1.2.median_ratio,
            st2.2.median_ratio,
            100.0 * st1.2.beats_both,
            100.0 * st2.2.beats_both
        ),
        st2.1 < st1.1 && st2.2.median_ratio < st1.2.median_ratio,
    ));
    s.claims.push(claim(
        "The final network improves on the thesis's intermediate weights of table 5.2 at 10 N/m (fig 5.10; our second stage against table 5.2 in our simulator, since the thesis's final weights are only in fig 5.11).".into(),
        "Fig 5.10 shows the improvement of the final set of coefficients over table 5.2's, at an environment stiffness of 10 N/m.",
        format!(
            "median J at 10 N/m: table 5.2 {}, our second stage {} ({:.2}×); F fresh {} vs {}",
            f3(t52.0),
            f3(st2.0),
            st2.0 / t52.0,
            f3(t52.1),
            f3(st2.1)
        ),
        st2.0 < t52.0,
    ));
    // Fig 5.10 analogue: the error at 10 N/m, +0.5 m, first fresh seed.
    let mut series = Vec::new();
    for (j, (label, _)) in stage_rels.iter().enumerate() {
        let (t, e) = error_trace(&fresh.set, k10, 0, seeds[0], &stages[j].candidate)?;
        series.push(Series::new(label.to_string(), t, e));
    }
    save(
        &Figure {
            title: format!(
                "Fig 5.10: 1-DOF at k_e = 10 N/m, +0.5 m step, noise seed {}",
                seeds[0]
            ),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                y_label: "x − x_r (mm)".into(),
                series,
                y_range: None,
            }],
            size: Some((900, 420)),
        },
        &dir,
        "second_stage_10",
    )?;
    s.figures.push(fig_ref(
        id,
        "second_stage_10",
        "The error from the reference at 10 N/m on a fresh seed: the thesis's table 5.2 weights, our first stage and our second stage (fig 5.10 compares table 5.2 with the thesis's final weights)".into(),
    ));

    // ---- The arm's narrowing stage ----------------------------------------------------
    let arm_rels = [
        (
            "first stage (weights/arm_table_5_4)",
            "weights/arm_table_5_4/weights.json",
        ),
        (
            "second stage (weights/arm_two_stage)",
            "weights/arm_two_stage/weights.json",
        ),
    ];
    let arm_nets: Vec<Net> = arm_rels
        .iter()
        .map(|(_, rel)| load(ctx, rel, PlantKind::Arm))
        .collect::<Result<_>>()?;
    let mut aset = TrainingSet::thesis_arm();
    aset.stiffness = super::heldout::grid(PlantKind::Arm, ctx.quick);
    let atop = super::heldout::top(PlantKind::Arm);
    ctx.task("arm stages on fresh seeds", 1);
    let afresh = Fresh::new(
        aset,
        &seeds,
        &arm_nets
            .iter()
            .map(|n| n.candidate.clone())
            .collect::<Vec<_>>(),
    )?;
    let a10 = afresh
        .set
        .stiffness
        .iter()
        .position(|k| (*k - 10.0).abs() < 1e-9)
        .expect("10 N/m");
    let mut arows = Vec::new();
    let mut arm_sum = Vec::new();
    for (p, (label, _)) in arm_rels.iter().enumerate() {
        let all = afresh.summary(p, None, atop);
        let f_fresh = afresh
            .reward(p, Some(0), atop)
            .max(afresh.reward(p, Some(1), atop));
        let best10 = afresh.best_fixed(a10, None) - afresh.policies;
        arows.push(vec![
            label.to_string(),
            opt_f(arm_nets[p].trained_f),
            arm_nets[p]
                .evaluations
                .map_or("—".into(), |e| e.to_string()),
            f3(afresh.median(p, a10, None)),
            format!(
                "{:.2} (n = {:.2})",
                afresh.ratio(p, a10, None),
                afresh.duties[best10]
            ),
            format!("{}/{}", afresh.beats_both(p, a10, None), seeds.len()),
            f3(f_fresh),
            format!("{:.2}", all.median_ratio),
            format!("{:.2} at {}", all.worst_ratio, all.worst_at),
            format!("{:.0} %", 100.0 * all.beats_both),
        ]);
        arm_sum.push((afresh.median(p, a10, None), f_fresh, all));
    }
    s.tables.push(Table {
        caption: format!(
            "Arm, first stage (table 5.4 bounds, read as in docs/DECISIONS.md 29) against the narrowing stage of §5.4: {} fresh seeds; \"set\" = the held-out stiffnesses 10 … {atop} N/m",
            seeds.len()
        ),
        header: stage_header,
        rows: arows,
    });
    let (a1, a2) = (&arm_sum[0], &arm_sum[1]);
    s.claims.push(claim(
        "Arm: narrowing the bounds around the first solution improves it (§5.4), at 10 N/m and over the set: lower median J at 10 N/m and lower fresh-seed F (table 5.4's columns read as in docs/DECISIONS.md 29).".into(),
        "Once a solution was found the bounds of table 5.4 were narrowed around it, as in the single d.o.f. case, to improve the quality of the result.",
        format!(
            "median J at 10 N/m: first stage {}, second {} ({:.2}×); F fresh {} → {}; median ratio over the set {:.2} → {:.2}; training F {} → {}",
            f3(a1.0),
            f3(a2.0),
            a2.0 / a1.0,
            f3(a1.1),
            f3(a2.1),
            a1.2.median_ratio,
            a2.2.median_ratio,
            opt_f(arm_nets[0].trained_f),
            opt_f(arm_nets[1].trained_f)
        ),
        a2.0 < a1.0 && a2.1 < a1.1,
    ));
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use impadm_scenario::train::load_train_str;
    use std::path::Path;

    fn repo(rel: &str) -> std::path::PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(rel)
    }

    fn config(rel: &str) -> impadm_scenario::train::TrainConfig {
        load_train_str(&std::fs::read_to_string(repo(rel)).unwrap()).unwrap()
    }

    /// §5.2.1, fig 5.4: the double step is one trajectory per stiffness of §5.2.2 with a
    /// forward step and a backward step, the second starting from the first's end state; the
    /// forward-only set is the forward half of the default's separate steps.
    #[test]
    fn the_study_sets_are_the_commands_the_thesis_describes() {
        let double = config("configs/mass_command_double.toml").set;
        assert_eq!(double.stiffness, TrainingSet::thesis_stiffnesses());
        assert_eq!(double.steps, vec![0.5]);
        assert_eq!(double.second_step, Some(DOUBLE));
        assert_eq!(double.runs(), 17, "one trajectory per stiffness");
        let sim = double.plant.sim();
        assert!((sim.samples as f64 * sim.timing.sample_period - 2.0).abs() < 1e-9);
        let c = double.mass_setup(&double.run(0)).unwrap().command;
        // Forward from the contact point at 0, backward to it at 1 s: 1 s per step, as the
        // separate steps have.
        let at = |t: f64| c.eval(t).pos;
        assert!((at(0.0), at(0.99), at(1.0)) == (0.5, 0.5, 0.0));
        assert_eq!(double, double_set(TrainingSet::thesis_stiffnesses(), false));
        let forward = config("configs/mass_command_forward.toml").set;
        assert_eq!(forward.steps, vec![0.5]);
        assert_eq!(forward.second_step, None);
        let both = config("configs/mass_budget.toml").set;
        assert_eq!(both.steps, vec![0.5, -0.5]);
        assert_eq!(
            (forward.stiffness, both.stiffness),
            (double.stiffness.clone(), double.stiffness)
        );
    }

    /// The study's "both ways" network of GA seed 2 is the shipped weights/mass_budget (the
    /// same configuration and seed), and the first stage alone is bit for bit stage 0 of
    /// weights/mass_two_stage (F = 1.7799e-5, its log's note).
    #[test]
    fn the_shipped_study_networks_are_the_trainings_they_claim_to_be() {
        let read = |rel: &str| std::fs::read_to_string(repo(rel)).unwrap();
        let w = |rel: &str| {
            let v: serde_json::Value = serde_json::from_str(&read(rel)).unwrap();
            (
                v["parameters"].clone(),
                v["provenance"]["fitness"].as_f64().unwrap(),
            )
        };
        assert_eq!(
            w(&study_weights("both", 2)),
            w("weights/mass_budget/weights.json")
        );
        let (_, f1) = w("weights/mass_table_5_1/weights.json");
        let notes =
            serde_json::from_str::<serde_json::Value>(&read("weights/mass_two_stage/weights.json"))
                .unwrap()["provenance"]["notes"]
                .as_str()
                .unwrap()
                .to_string();
        assert!(
            notes.contains(&format!("stage 0 (ga): F = {f1:.6e}")),
            "{notes}"
        );
    }
}
