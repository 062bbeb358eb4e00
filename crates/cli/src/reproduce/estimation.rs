//! 3b. Online stiffness estimation (MODEL §12a): the estimated map, with and without the
//! oscillation supervisor, against the network, the map that knows `k_e` and every fixed n, on
//! fresh noise seeds, held-out stiffnesses up to 10 000 N/m and time-varying profiles.

use super::Ctx;
use super::experiments::claim;
use super::fresh_seeds::{PENALTY, duties};
use super::report::{FigureRef, Section, Table};
use crate::simulate::load_scenario;
use anyhow::{Context, Result, anyhow};
use impadm::RunLabel;
use impadm::control::{
    AnyController, ControlError, Controller, ControllerSpec, Phase, SwitchedLaws,
};
use impadm::plant::{Interface, IoCommand, IoInput};
use impadm::policy::{FixedDuty, Policy};
use impadm::setup::Setup as _;
use impadm::train::Spread;
use impadm_plot::{Figure, Panel, Series, save_figure};
use impadm_scenario::{Run, Setup};
use rayon::prelude::*;

/// The runs of `scenarios/estimate_<plant>.toml`, in file order.
const POLICIES: [&str; 7] = [
    "impedance",
    "admittance",
    "map (knows k_e)",
    "network",
    "estimated map",
    "estimated map + supervisor",
    "admittance + supervisor",
];
const ORACLE: usize = 2;
const NETWORK: usize = 3;
const ESTIMATED: usize = 4;
const SUPERVISED: usize = 5;
const ADMITTANCE_SUPERVISED: usize = 6;
/// The estimate must stay in its band this long after contact or a change (s): until the next
/// command step of the profiles.
const SETTLE_WINDOW: f64 = 0.5;

/// A controller that records, per sample, the time, the policy's stiffness estimate (NaN
/// without one) and the duty in effect.
struct Recording<C> {
    inner: C,
    log: Vec<(f64, f64, f64)>,
}

impl<I: Interface, L: SwitchedLaws<I>> Controller<I> for Recording<AnyController<L, I>> {
    fn update(&mut self, input: &IoInput<I>) -> Result<IoCommand<I>, ControlError> {
        let out = self.inner.update(input);
        let k = match &self.inner {
            AnyController::Hybrid(h) => h.policy().estimate().map_or(f64::NAN, |e| e.stiffness),
            _ => f64::NAN,
        };
        self.log.push((input.t, k, self.inner.duty()));
        out
    }
    fn phase(&self) -> Phase {
        self.inner.phase()
    }
    fn duty(&self) -> f64 {
        self.inner.duty()
    }
    fn reset(&mut self) {
        self.inner.reset();
        self.log.clear();
    }
}

/// One run's result: cost, label, and the per-sample `(t, k̂, n)` log.
struct Result1 {
    cost: Option<f64>,
    label: RunLabel,
    log: Vec<(f64, f64, f64)>,
}

fn run_one(run: &Run, spec: &ControllerSpec, record: bool) -> Result<Result1> {
    macro_rules! go {
        ($s:expr, $names:expr) => {{
            let c = AnyController::new($s.laws(), spec, &$s.sim.timing, $names)
                .map_err(|e| anyhow!("run \"{}\": {e}", run.name))?;
            if record {
                let mut c = Recording {
                    inner: c,
                    log: Vec::new(),
                };
                let o = $s.run_with(&mut c, &mut ());
                (o, c.log)
            } else {
                let mut c = c;
                (($s.run_with(&mut c, &mut ())), Vec::new())
            }
        }};
    }
    let (o, log) = match &run.setup {
        Setup::Mass(s) => go!(s, impadm::mass::POLICY_INPUTS),
        Setup::Arm(s) => go!(s, impadm::arm::POLICY_INPUTS),
    };
    Ok(Result1 {
        cost: o.cost,
        label: o.label,
        log,
    })
}

/// The costs of one case (a stiffness or a profile) over seeds × command directions.
struct Case {
    /// `policy[p][run]` for [`POLICIES`].
    policy: Vec<Vec<Option<f64>>>,
    /// `labels[p][run]` for [`POLICIES`].
    labels: Vec<Vec<RunLabel>>,
    /// `fixed[d][run]` for [`duties`].
    fixed: Vec<Vec<Option<f64>>>,
    /// Per estimated run: the time after which `k̂` stays within 10 % of `k_e(t)` (s, measured
    /// from `since`), `inf` if it never settles.
    settle: Vec<f64>,
}

fn spread(v: &[Option<f64>]) -> Spread {
    Spread::of(&v.iter().map(|c| c.unwrap_or(PENALTY)).collect::<Vec<_>>())
}

impl Case {
    fn median(&self, p: usize) -> f64 {
        spread(&self.policy[p]).median
    }
    fn best_fixed(&self) -> usize {
        (0..self.fixed.len())
            .min_by(|&a, &b| {
                spread(&self.fixed[a])
                    .median
                    .total_cmp(&spread(&self.fixed[b]).median)
            })
            .expect("duties")
    }
    fn fixed_median(&self, d: usize) -> f64 {
        spread(&self.fixed[d]).median
    }
    /// Runs in which policy `p` costs less than both pure controllers.
    fn beats_pure(&self, p: usize) -> usize {
        let last = self.fixed.len() - 1;
        (0..self.policy[p].len())
            .filter(|&r| {
                let a = self.policy[p][r].unwrap_or(PENALTY);
                a < PENALTY
                    && a < self.fixed[0][r].unwrap_or(PENALTY)
                    && a < self.fixed[last][r].unwrap_or(PENALTY)
            })
            .count()
    }
    /// Runs in which policy `a` costs less than policy `b`.
    fn wins(&self, a: usize, b: usize) -> usize {
        self.policy[a]
            .iter()
            .zip(&self.policy[b])
            .filter(|(x, y)| x.unwrap_or(PENALTY) < y.unwrap_or(PENALTY))
            .count()
    }
    fn runs(&self) -> usize {
        self.policy[0].len()
    }
    fn settle_worst(&self) -> f64 {
        self.settle.iter().copied().fold(0.0, f64::max)
    }
    fn settle_median(&self) -> f64 {
        Spread::of(&self.settle).median
    }
}

/// How long after `since` the estimate takes to enter the band of 10 % around `k_e(t)` and stay
/// in it until `since + window` (`inf`: it is outside at the end of the window).
fn settle_time(log: &[(f64, f64, f64)], ke: impl Fn(f64) -> f64, since: f64, window: f64) -> f64 {
    let mut last_out = None;
    let mut end = since;
    for &(t, k, _) in log.iter().filter(|x| x.0 >= since && x.0 < since + window) {
        end = t;
        let truth = ke(t);
        if !(k - truth).abs().le(&(0.1 * truth)) {
            last_out = Some(t);
        }
    }
    match last_out {
        None => 0.0,
        Some(t) if t < end => t + (log.get(1).map_or(0.0, |x| x.0) - log[0].0) - since,
        Some(_) => f64::INFINITY,
    }
}

/// The `+` and `−` commands of a case.
type Commands = [String; 2];

fn steps_both_ways() -> Commands {
    [0.5, -0.5].map(|a| format!("command={{ kind = \"step\", amplitude = {a} }}"))
}

fn steps_every_second() -> Commands {
    [0.5, -0.5].map(|a| {
        format!("command={{ kind = \"steps\", times = [0, 1, 2, 3, 4], values = [{a}, 0, {a}, 0, {a}] }}")
    })
}

/// Runs the plant's scenario with `sets` on every seed, once per command of `commands`.
fn case(
    ctx: &Ctx,
    plant: &str,
    sets: &[String],
    seeds: &[u64],
    since: f64,
    commands: &Commands,
) -> Result<Case> {
    let path = ctx.data(&format!("scenarios/estimate_{plant}.toml"));
    let jobs: Vec<(u64, &String)> = seeds
        .iter()
        .flat_map(|&s| commands.iter().map(move |c| (s, c)))
        .collect();
    type Out = (Vec<Option<f64>>, Vec<RunLabel>, Vec<Option<f64>>, f64);
    let per: Vec<Out> =
        jobs.par_iter()
            .map(|&(seed, command)| -> Result<Out> {
                let mut all = sets.to_vec();
                all.push(format!("seed={seed}"));
                all.push(command.clone());
                let sc = load_scenario(&path, &all)?;
                let mut costs = Vec::new();
                let mut labels = Vec::new();
                let mut settle = f64::NAN;
                for (i, want) in POLICIES.iter().enumerate() {
                    let run =
                        sc.runs.iter().find(|r| r.name == *want).ok_or_else(|| {
                            anyhow!("{}: no run named \"{want}\"", path.display())
                        })?;
                    let r = run_one(run, &run.controller, i == ESTIMATED)?;
                    if i == ESTIMATED {
                        let stiff = match &run.setup {
                            Setup::Mass(s) => s.stiffness().clone(),
                            Setup::Arm(s) => s.stiffness().clone(),
                        };
                        settle = settle_time(&r.log, |t| stiff.at(t), since, SETTLE_WINDOW);
                    }
                    labels.push(r.label);
                    costs.push(r.cost);
                }
                let first = &sc.runs[0];
                let fixed = duties()
                    .into_iter()
                    .map(|n| {
                        run_one(
                            first,
                            &ControllerSpec::Hybrid(Policy::Fixed(FixedDuty(n))),
                            false,
                        )
                        .map(|r| r.cost)
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok((costs, labels, fixed, settle))
            })
            .collect::<Result<_>>()
            .with_context(|| format!("estimation study, {plant}, {}", sets.join(" ")))?;
    Ok(Case {
        policy: (0..POLICIES.len())
            .map(|p| per.iter().map(|o| o.0[p]).collect())
            .collect(),
        labels: (0..POLICIES.len())
            .map(|p| per.iter().map(|o| o.1[p]).collect())
            .collect(),
        fixed: (0..duties().len())
            .map(|d| per.iter().map(|o| o.2[d]).collect())
            .collect(),
        settle: per.iter().map(|o| o.3).collect(),
    })
}

fn ms(t: f64) -> String {
    if t.is_finite() {
        format!("{:.0} ms", 1e3 * t)
    } else {
        "never".into()
    }
}

fn not_settled(labels: &[RunLabel]) -> usize {
    labels
        .iter()
        .filter(|l| !matches!(l, RunLabel::Converged))
        .count()
}

/// The figure of one profile run (seed 1001, the + direction): `k̂` against `k_e(t)`, and `n(t)`.
fn profile_figure(
    ctx: &Ctx,
    plant: &str,
    sets: &[String],
    title: &str,
    png: &std::path::Path,
) -> Result<()> {
    let path = ctx.data(&format!("scenarios/estimate_{plant}.toml"));
    let mut all = sets.to_vec();
    all.push("seed=1001".into());
    all.push(steps_every_second()[0].clone());
    let sc = load_scenario(&path, &all)?;
    let mut n_series = Vec::new();
    let mut k_series = Vec::new();
    for (i, want) in POLICIES.iter().enumerate().skip(ORACLE) {
        let run = sc
            .runs
            .iter()
            .find(|r| r.name == *want)
            .ok_or_else(|| anyhow!("no run {want}"))?;
        let r = run_one(run, &run.controller, true)?;
        let step = (r.log.len() / 1500).max(1);
        let t: Vec<f64> = r.log.iter().step_by(step).map(|x| x.0).collect();
        let n: Vec<f64> = r.log.iter().step_by(step).map(|x| x.2).collect();
        n_series.push(Series {
            color: Some(i),
            ..Series::new(*want, t.clone(), n)
        });
        if i == ESTIMATED {
            let stiff = match &run.setup {
                Setup::Mass(s) => s.stiffness().clone(),
                Setup::Arm(s) => s.stiffness().clone(),
            };
            let k: Vec<f64> = r.log.iter().step_by(step).map(|x| x.1).collect();
            k_series.push(Series {
                dashed: true,
                color: Some(0),
                ..Series::new(
                    "true k_e(t)",
                    t.clone(),
                    t.iter().map(|&x| stiff.at(x)).collect(),
                )
            });
            k_series.push(Series {
                color: Some(i),
                ..Series::new("estimate k̂_e", t, k)
            });
        }
    }
    let fig = Figure {
        title: title.into(),
        x_label: "t (s)".into(),
        panels: vec![
            Panel {
                y_label: "k_e (N/m)".into(),
                series: k_series,
                y_range: Some((0.0, 7000.0)),
            },
            Panel {
                y_label: "duty n".into(),
                series: n_series,
                y_range: Some((-0.05, 1.05)),
            },
        ],
        size: Some((1000, 720)),
    };
    save_figure(&fig, png, &png.with_extension("svg")).map_err(|e| anyhow!("{e}"))
}

/// The held-out stiffnesses (none on the maps' 10 N/m or 50 N/m grids, none a training one).
fn stiffnesses(ctx: &Ctx) -> Vec<f64> {
    if ctx.quick {
        vec![155.0, 3005.0, 9995.0]
    } else {
        vec![
            15.0, 155.0, 455.0, 1005.0, 2005.0, 3005.0, 3995.0, 5005.0, 7505.0, 9995.0,
        ]
    }
}

/// The time-varying profiles: `(name, overrides, time the change starts)`.
fn profiles(ctx: &Ctx) -> Vec<(&'static str, Vec<String>, f64)> {
    let dur = if ctx.quick {
        "duration=3.0"
    } else {
        "duration=5.0"
    };
    vec![
        (
            "jump up 500 → 5000 N/m at 2.5 s (at rest)",
            vec![dur.into(), "environment.stiffness={ kind = \"piecewise\", times = [0, 2.5], values = [500, 5000] }".into()],
            2.5,
        ),
        (
            "jump down 5000 → 500 N/m at 2.5 s (at rest)",
            vec![dur.into(), "environment.stiffness={ kind = \"piecewise\", times = [0, 2.5], values = [5000, 500] }".into()],
            2.5,
        ),
        (
            "drift 200 → 6000 N/m from 0.5 to 4.5 s (crosses the admittance limit)",
            vec![dur.into(), "environment.stiffness={ kind = \"ramp\", from = 200, to = 6000, start = 0.5, end = 4.5 }".into()],
            0.0,
        ),
    ]
}

/// 3b. Online stiffness estimation.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "estimation";
    let dir = ctx.section_dir(id)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let n_seeds = seeds.len();
    let mut s = Section {
        id: id.into(),
        title: "3b. Estimating the stiffness online: the estimated map against the network".into(),
        figures_of_thesis: "§4.3 (the alternative the thesis names but does not try)".into(),
        text: format!(
            "The thesis's network must infer the environment from x, ẋ and F̃. The obvious alternative (§4.3) is to estimate k_e online and read the optimal fixed n from the map. impadm's estimator is recursive least squares on F̃ = −k_e (x(t − T_d) − x_e), with the position delayed by the sensor's 2 ms, forgetting λ = 0.99 and a bounded covariance; the estimated-map policy uses n = 0.95 until the map's answer over k̂ ± 2σ is fixed to ±0.1, then follows map(k̂) with hysteresis and a rate limit on rises (falls towards impedance are immediate); the supervisor caps n when the force rings (docs/MODEL.md §12a; scenarios/estimate_mass.toml, estimate_arm.toml). Every case runs {n_seeds} fresh noise seeds × both step directions (±0.5 m), {runs} runs, on stiffnesses that lie on neither map's grid and in no training set, up to 10 000 N/m; the maps reach 10 000 N/m (maps/*_optimal_wide.csv). 'best fixed n' is the duty with the lowest median over these runs, chosen knowing the case. The networks are weights/mass and weights/arm (trained on 10 … 3210 N/m at most).",
            runs = 2 * n_seeds
        ),
        ..Section::default()
    };
    let mut verdicts: Vec<(String, bool)> = Vec::new();
    let mut head_to_head = Table {
        caption: "The thesis's question: the network or the estimated map? (median J over the runs, m² s; 'wins' = runs in which the estimated map costs less than the network)".into(),
        header: ["plant", "k_e (N/m)", "network", "estimated map", "wins", "better"].map(String::from).to_vec(),
        rows: Vec::new(),
    };
    for (plant, label) in [("mass", "1-DOF"), ("arm", "arm")] {
        let ks = stiffnesses(ctx);
        let cases: Vec<Case> = ks
            .iter()
            .map(|k| {
                case(
                    ctx,
                    plant,
                    &[format!("environment.stiffness={k}")],
                    &seeds,
                    0.0,
                    &steps_both_ways(),
                )
            })
            .collect::<Result<_>>()?;
        let mut table = Table {
            caption: format!(
                "{label}: median J (m² s) over {} runs per stiffness; the estimate's settling time (after which it stays within 10 % of k_e for the rest of the first 0.5 s; median / worst)",
                2 * n_seeds
            ),
            header: [
                "k_e (N/m)",
                "impedance",
                "admittance",
                "best fixed n",
                "map (knows k_e)",
                "network",
                "estimated map",
                "est. / map",
                "+ supervisor",
                "sup. / map",
                "not converged (est., sup.)",
                "estimate within 10 %",
            ]
            .map(String::from)
            .to_vec(),
            rows: Vec::new(),
        };
        let mut adm = Table {
            caption: format!(
                "{label}: pure admittance, and admittance under the supervisor (n = 1 capped while the force rings): median J (m² s) and runs not converged, of {}",
                2 * n_seeds
            ),
            header: [
                "k_e (N/m)",
                "admittance",
                "not converged",
                "admittance + supervisor",
                "not converged",
                "ratio",
            ]
            .map(String::from)
            .to_vec(),
            rows: Vec::new(),
        };
        let (mut adm_bad, mut adm_sup_bad, mut adm_soft): (usize, usize, f64) = (0, 0, 0.0);
        let mut worst_ratio: f64 = 0.0;
        let mut worst_sup_soft: f64 = 0.0;
        let mut unsettled_sup = 0;
        let mut unsettled_est = 0;
        let mut settle_worst: f64 = 0.0;
        let mut target_ok = 0;
        let mut target_n = 0;
        let (share, within) = if plant == "mass" {
            (0.9, 1.25)
        } else {
            (0.8, 1.35)
        };
        let range_top = if plant == "mass" { 4000.0 } else { 3200.0 };
        for (k, c) in ks.iter().zip(&cases) {
            let b = c.best_fixed();
            let last = c.fixed.len() - 1;
            let oracle = c.median(ORACLE);
            let ratio = c.median(ESTIMATED) / oracle;
            let sratio = c.median(SUPERVISED) / oracle;
            worst_ratio = worst_ratio.max(ratio);
            if *k < 500.0 {
                worst_sup_soft = worst_sup_soft.max(sratio);
            }
            unsettled_sup += not_settled(&c.labels[SUPERVISED]);
            unsettled_est += not_settled(&c.labels[ESTIMATED]);
            if *k <= 5005.0 {
                settle_worst = settle_worst.max(c.settle_worst());
            }
            if *k <= range_top {
                target_n += 1;
                let ok = c.beats_pure(ESTIMATED) as f64 >= share * c.runs() as f64
                    && c.median(ESTIMATED) <= within * c.fixed_median(b);
                target_ok += usize::from(ok);
            }
            table.rows.push(vec![
                format!("{k}"),
                format!("{:.3e}", c.fixed_median(0)),
                format!("{:.3e}", c.fixed_median(last)),
                format!("{:.2}: {:.3e}", duties()[b], c.fixed_median(b)),
                format!("{oracle:.3e}"),
                format!("{:.3e}", c.median(NETWORK)),
                format!("{:.3e}", c.median(ESTIMATED)),
                format!("{ratio:.2}"),
                format!("{:.3e}", c.median(SUPERVISED)),
                format!("{sratio:.2}"),
                format!(
                    "{}, {}",
                    not_settled(&c.labels[ESTIMATED]),
                    not_settled(&c.labels[SUPERVISED])
                ),
                format!("{} / {}", ms(c.settle_median()), ms(c.settle_worst())),
            ]);
            let (a, a_sup) = (c.median(1), c.median(ADMITTANCE_SUPERVISED));
            adm_bad += not_settled(&c.labels[1]);
            adm_sup_bad += not_settled(&c.labels[ADMITTANCE_SUPERVISED]);
            if *k < 500.0 {
                adm_soft = adm_soft.max(a_sup / a);
            }
            adm.rows.push(vec![
                format!("{k}"),
                format!("{a:.3e}"),
                format!("{}", not_settled(&c.labels[1])),
                format!("{a_sup:.3e}"),
                format!("{}", not_settled(&c.labels[ADMITTANCE_SUPERVISED])),
                format!("{:.2}", a_sup / a),
            ]);
            let wins = c.wins(ESTIMATED, NETWORK);
            head_to_head.rows.push(vec![
                label.into(),
                format!("{k}"),
                format!("{:.3e}", c.median(NETWORK)),
                format!("{:.3e}", c.median(ESTIMATED)),
                format!("{wins}/{}", c.runs()),
                if c.median(ESTIMATED) < c.median(NETWORK) {
                    format!(
                        "estimated map, {:.2}×",
                        c.median(NETWORK) / c.median(ESTIMATED)
                    )
                } else {
                    format!("network, {:.2}×", c.median(ESTIMATED) / c.median(NETWORK))
                },
            ]);
        }
        s.tables.push(table);
        s.tables.push(adm);
        let total = 2 * n_seeds * ks.len();
        s.claims.push(claim(
            &format!("{label}: admittance under the supervisor converges in every run at every held-out stiffness up to 10 000 N/m, and below 500 N/m costs at most 1.05× pure admittance."),
            "Not in the thesis; the supervisor is this project's answer to users who want admittance control that backs off when contact makes it ring.",
            format!("{adm_sup_bad} of {total} runs not converged (pure admittance: {adm_bad}); worst soft-contact ratio {adm_soft:.2}"),
            adm_sup_bad == 0 && adm_soft <= 1.05,
        ));
        s.claims.push(claim(
            &format!("{label}: the estimate is within 10 % of k_e within 100 ms of contact at the nominal noise (1 N) and delay (2 ms), at every held-out stiffness up to 5005 N/m, in every run (threshold: worst run ≤ 100 ms)."),
            "Not in the thesis (§4.3 names the estimate as the alternative); the target is this project's.",
            format!("worst settling time over stiffnesses ≤ 5005 N/m and {} runs each: {}", 2 * n_seeds, ms(settle_worst)),
            settle_worst <= 0.1,
        ));
        verdicts.push((
            format!("{label} estimate within 100 ms"),
            settle_worst <= 0.1,
        ));
        s.claims.push(claim(
            &format!("{label}: the estimated map's median J is within 1.15× of the map that knows k_e at every held-out stiffness (10 … 10 000 N/m)."),
            "Not in the thesis; the target is this project's.",
            format!("worst ratio {worst_ratio:.2} over {} stiffnesses", ks.len()),
            worst_ratio <= 1.15,
        ));
        s.claims.push(claim(
            &format!("{label}: with the supervisor no run diverges or oscillates persistently at any held-out stiffness up to 10 000 N/m, while its soft-contact (k_e < 500 N/m) median J stays within 1.2× of the map's."),
            "Not in the thesis; the target is this project's.",
            format!("{unsettled_sup} of {total} supervised runs not converged (without the supervisor: {unsettled_est}); worst soft-contact ratio {worst_sup_soft:.2}"),
            unsettled_sup == 0 && worst_sup_soft <= 1.2,
        ));
        s.claims.push(claim(
            &format!("{label}: the estimated map meets the out-of-sample target the network is held to (section 3a): at every held-out stiffness up to {range_top} N/m it beats both pure controllers in at least {:.0} % of runs and its median J is within {within}× of the best fixed n.", 100.0 * share),
            "The adaptive system chooses an appropriate n for environments it was not trained on (ch. 6); here with an estimate instead of a network.",
            format!("{target_ok} of {target_n} stiffnesses meet both"),
            target_ok == target_n,
        ));
        // Time-varying profiles.
        let mut ptable = Table {
            caption: format!(
                "{label}, time-varying stiffness, steps of 0.5 m every second: median J (m² s) over {} runs",
                2 * n_seeds
            ),
            header: [
                "profile",
                "best single fixed n",
                "map (knows k_e)",
                "network",
                "estimated map",
                "est. / map",
                "+ supervisor",
                "not converged (est., sup.)",
                "estimate within 10 % after the change (stays for 0.5 s)",
            ]
            .map(String::from)
            .to_vec(),
            rows: Vec::new(),
        };
        let mut worst_p: f64 = 0.0;
        let mut jump_worst: f64 = 0.0;
        for (pi, (name, sets, since)) in profiles(ctx).into_iter().enumerate() {
            let c = case(ctx, plant, &sets, &seeds, since, &steps_every_second())?;
            let b = c.best_fixed();
            let ratio = c.median(ESTIMATED) / c.median(ORACLE);
            worst_p = worst_p.max(ratio);
            if since > 0.0 {
                jump_worst = jump_worst.max(c.settle_worst());
            }
            ptable.rows.push(vec![
                name.into(),
                format!("{:.2}: {:.3e}", duties()[b], c.fixed_median(b)),
                format!("{:.3e}", c.median(ORACLE)),
                format!("{:.3e}", c.median(NETWORK)),
                format!("{:.3e}", c.median(ESTIMATED)),
                format!("{ratio:.2}"),
                format!("{:.3e}", c.median(SUPERVISED)),
                format!(
                    "{}, {}, {}",
                    not_settled(&c.labels[ORACLE]),
                    not_settled(&c.labels[ESTIMATED]),
                    not_settled(&c.labels[SUPERVISED])
                ),
                if since > 0.0 {
                    format!("{} / {}", ms(c.settle_median()), ms(c.settle_worst()))
                } else {
                    "—".into()
                },
            ]);
            if pi == 0 {
                let png = dir.join(format!("{plant}_jump_up.png"));
                let title = format!("{label}: {name}, seed 1001 (+ direction)");
                profile_figure(ctx, plant, &sets, &title, &png)?;
                s.figures.push(FigureRef {
                    svg: format!("{id}/{plant}_jump_up.svg"),
                    png: format!("{id}/{plant}_jump_up.png"),
                    caption: format!("{label}: the estimate against the true k_e(t) (top) and the duty n(t) of each adaptive policy (bottom); {name}."),
                });
            }
        }
        s.tables.push(ptable);
        s.claims.push(claim(
            &format!("{label}: the estimate tracks a jump of k_e (both ways, at rest) to within 10 % within 200 ms, in every run."),
            "Not in the thesis; the target is this project's.",
            format!("worst time after the jump: {}", ms(jump_worst)),
            jump_worst <= 0.2,
        ));
        s.claims.push(claim(
            &format!("{label}: on every time-varying profile the estimated map's median J is within 1.15× of the map that knows k_e(t)."),
            "Not in the thesis; the target is this project's.",
            format!("worst ratio {worst_p:.2} over the three profiles"),
            worst_p <= 1.15,
        ));
    }
    s.tables.push(head_to_head);
    let _ = verdicts;
    Ok(s)
}
