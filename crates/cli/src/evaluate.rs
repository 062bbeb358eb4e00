//! `impadm evaluate`: the fitness `F = max(R_fwd, R_bwd)` and every run's cost of a policy on a
//! training set, with the scalar simulator (the reference implementation).

use crate::output::OutputLock;
use anyhow::{Context, Result, anyhow, bail};
use impadm::RunLabel;
use impadm::train::{
    Candidate, Evaluation, HeldOut, HeldOutResult, SimdPath, Spread, TrainingSet,
    simulate_set_observed,
};
use impadm_scenario::PlantKind;
use impadm_scenario::train::check_train_str;
use impadm_scenario::weights::{WeightsFile, parse_map_csv};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::fs;
use std::path::{Path, PathBuf};

/// Arguments of `impadm evaluate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The policy: a weights file (`.json`), a duty map (`.csv` with `stiffness` and `duty`
    /// columns, read at each run's stiffness), `impedance` or `admittance`. Omit it with
    /// `--duty` or `--sweep`.
    #[arg(value_name = "POLICY")]
    pub policy: Option<String>,
    /// A training configuration whose training set to use [default: the thesis's set for the
    /// policy's plant: 17 stiffnesses 10…3210 N/m, steps ±0.5 m, 1 s, noise seed 1].
    #[arg(long, value_name = "CONFIG")]
    pub config: Option<PathBuf>,
    /// Evaluate the hybrid with this fixed duty cycle n ∈ [0, 1].
    #[arg(
        long,
        value_name = "N",
        conflicts_with_all = ["policy", "sweep"],
        allow_negative_numbers = true
    )]
    pub duty: Option<f64>,
    /// Evaluate every fixed n = 0, 0.05, …, 1: the best single n, and the per-stiffness optimal
    /// n (which knows k_e). Writes the JSON report `<stem>.json` and the map
    /// `<stem>.optimal.csv` (`stiffness,duty,cost`, usable as a map policy) beside it, `<stem>`
    /// being --out without a `.json` or `.csv` ending [default: results/evaluate/sweep].
    #[arg(long, conflicts_with = "policy")]
    pub sweep: bool,
    /// Replace the set's stiffnesses (N/m), e.g. `--stiffness 700,1500,2100,5000`.
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        allow_negative_numbers = true
    )]
    pub stiffness: Option<Vec<f64>>,
    /// Out-of-sample evaluation: run the policy and every fixed n = 0, 0.05, …, 1 on these noise
    /// seeds (common random numbers: every controller meets the same noise), and report per
    /// stiffness the median and spread of J, the best fixed n, the policy's median over the best
    /// fixed n's, and in how many runs the policy beats impedance, admittance, both and the best
    /// fixed n. A range `A..B` (inclusive) or a list; pick seeds no training used (the shipped
    /// trainings use noise seed 1, their validation seeds 101 to 110).
    #[arg(long, value_name = "SEEDS", value_parser = parse_seeds)]
    pub seeds: Option<Seeds>,
    /// The plant when neither the policy nor the configuration names one [default: mass].
    #[arg(long, value_enum)]
    pub plant: Option<PlantArg>,
    /// The JSON report [default: results/evaluate/<name>.json, <name> being the policy file's
    /// stem (its folder's name for a `weights.json`), `impedance`, `admittance` or
    /// `duty_<n>`; `<name>.heldout.json` with --seeds]. A report records what it evaluated
    /// (`policy_source`: the policy file's full path, or the policy's name), and a default-named
    /// report of another policy (another folder's `weights.json`, say) is never overwritten:
    /// give --out then. Reports are written whole (a temporary file and a rename).
    #[arg(long, short, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
    /// Run even past the limit of 1e10 plant steps (docs/SCENARIO.md, "Limits").
    #[arg(long)]
    pub allow_large: bool,
}

/// `--plant`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantArg {
    /// The 1-DOF mass.
    Mass,
    /// The 2-link arm.
    Arm,
}

impl From<PlantArg> for PlantKind {
    fn from(p: PlantArg) -> Self {
        match p {
            PlantArg::Mass => PlantKind::Mass,
            PlantArg::Arm => PlantKind::Arm,
        }
    }
}

/// The policy as named on the command line.
enum Named {
    Weights(PathBuf),
    Map(PathBuf),
    Impedance,
    Admittance,
    Duty(f64),
    Sweep,
}

pub fn run_evaluate(args: &Args) -> Result<()> {
    let named = match (&args.policy, args.duty, args.sweep) {
        (_, Some(n), _) => {
            if !(0.0..=1.0).contains(&n) {
                bail!("--duty {n}: must lie in [0, 1]");
            }
            Named::Duty(n)
        }
        (_, None, true) => Named::Sweep,
        (Some(p), None, false) => match p.as_str() {
            "impedance" => Named::Impedance,
            "admittance" => Named::Admittance,
            _ if p.ends_with(".csv") => Named::Map(p.into()),
            _ => Named::Weights(p.into()),
        },
        (None, None, false) => bail!(
            "name a policy: a weights file, a map CSV, impedance, admittance, --duty N or --sweep"
        ),
    };
    // The plant: the weights file's, else the configuration's, else --plant, else the mass.
    let weights = match &named {
        Named::Weights(p) => Some(read_weights(p)?),
        _ => None,
    };
    let config = match &args.config {
        Some(p) => {
            let text = fs::read_to_string(p)
                .with_context(|| format!("cannot read training configuration {}", p.display()))?;
            Some(check_train_str(&text).with_context(|| format!("in {}", p.display()))?)
        }
        None => None,
    };
    if args.seeds.is_some() && matches!(named, Named::Sweep) {
        bail!("--seeds compares a policy with every fixed n already; drop --sweep");
    }
    let plant = weights
        .as_ref()
        .map(|w| w.plant)
        .or(config.as_ref().map(|c| c.config().resolved.plant))
        .or(args.plant.map(PlantKind::from))
        .unwrap_or(PlantKind::Mass);
    // A normalised set's cost scales are computed last (a simulation of every fixed n), on the
    // stiffnesses evaluated, once everything else is checked.
    let normalise = config.as_ref().is_some_and(|c| c.normalises());
    let mut set = match config {
        Some(c) => {
            let c = c.config();
            if c.resolved.plant != plant {
                bail!(
                    "the policy is for the {} but the configuration's plant is the {}",
                    plant_name(plant),
                    plant_name(c.resolved.plant)
                );
            }
            c.set.clone()
        }
        None => match plant {
            PlantKind::Mass => TrainingSet::thesis_mass(),
            PlantKind::Arm => TrainingSet::thesis_arm(),
        },
    };
    if let Some(k) = &args.stiffness {
        set.stiffness = k.clone();
    }
    set.validate().map_err(|e| anyhow!("training set: {e}"))?;
    // The policy, or the 21 fixed n of --sweep; --seeds adds the pure controllers and every
    // fixed n, on every seed.
    let controllers = match (&args.seeds, args.sweep) {
        (_, true) => 21,
        (Some(s), false) => 24 * s.0.len(),
        (None, false) => 1,
    };
    // Normalising runs the 21 fixed n once more.
    let controllers = controllers + if normalise { 21 } else { 0 };
    crate::budget::check_evaluate(&set, controllers, args.allow_large)?;
    // What the report evaluates, as it records it, and as the user wrote it.
    let (source, given) = match &named {
        Named::Weights(p) | Named::Map(p) => {
            let full =
                fs::canonicalize(p).with_context(|| format!("cannot read {}", p.display()))?;
            (full.display().to_string(), p.display().to_string())
        }
        Named::Impedance => ("impedance".into(), "impedance".into()),
        Named::Admittance => ("admittance".into(), "admittance".into()),
        Named::Duty(n) => (format!("--duty {n}"), format!("--duty {n}")),
        Named::Sweep => ("--sweep".into(), "--sweep".into()),
    };
    if let (Some(out), Named::Weights(p) | Named::Map(p)) = (&args.out, &named)
        && crate::output::target_key(out) == crate::output::target_key(p)
    {
        bail!(
            "--out {}: that is the policy file itself; name another file for the report",
            out.display()
        );
    }
    let (name, candidate) = match named {
        Named::Weights(p) => {
            let w = weights.expect("read above");
            let net = w
                .check(plant)
                .map_err(|e| anyhow!("{}: {e}", p.display()))?;
            (stem(&p), Candidate::Neural(net))
        }
        Named::Map(p) => {
            let text =
                fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
            let map = parse_map_csv(&text).map_err(|e| anyhow!("{}: {e}", p.display()))?;
            (stem(&p), Candidate::Map(map))
        }
        Named::Impedance => ("impedance".into(), Candidate::Impedance),
        Named::Admittance => ("admittance".into(), Candidate::Admittance),
        Named::Duty(n) => (format!("duty_{n}"), Candidate::Fixed(n)),
        Named::Sweep => return sweep(args, set, normalise),
    };
    let what = Source {
        recorded: &source,
        given: &given,
    };
    if let Some(seeds) = &args.seeds {
        return heldout(
            args,
            &name,
            &what,
            set,
            normalise,
            seeds.0.clone(),
            &candidate,
        );
    }
    let (out, _lock) = report_target(args.out.as_deref(), &format!("{name}.json"), &what)?;
    let set = ready(set, normalise)?;
    let bar = progress(args.quiet, set.runs(), "runs");
    let outcomes =
        simulate_set_observed(&set, &candidate, &|| bar.inc(1)).map_err(|e| anyhow!("{e}"))?;
    bar.finish_and_clear();
    let costs: Vec<Option<f64>> = outcomes.iter().map(|o| o.cost).collect();
    let labels: Vec<RunLabel> = outcomes.iter().map(|o| o.label).collect();
    let eval = Evaluation::from_costs(&set, &costs);
    let mut report = report_json(&name, &set, &eval, Some(&labels));
    report["policy_source"] = json!(source);
    write(&out, &(serde_json::to_string_pretty(&report)? + "\n"))?;
    if !args.quiet {
        print_evaluation(&name, &set, &eval);
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// A progress bar over `len` `unit` on stderr (hidden with --quiet, and by indicatif when stderr
/// is not a terminal), as `simulate`, `sweep`, `stability` and `train` show.
fn progress(quiet: bool, len: usize, unit: &str) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    ProgressBar::new(len as u64).with_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} {{wide_bar}} {{pos}}/{{len}} {unit}, ETA {{eta}}"
        ))
        .expect("a valid template"),
    )
}

/// `set` as the configuration asks: with `normalise = true`, each pair's cost divided by its best
/// fixed n's (a simulation of every n of the 0.05 grid), computed once everything is checked.
fn ready(set: TrainingSet, normalise: bool) -> Result<TrainingSet> {
    if !normalise {
        return Ok(set);
    }
    impadm::train::heldout::normalised(&set).map_err(|e| anyhow!("training_set.normalise: {e}"))
}

fn plant_name(p: PlantKind) -> &'static str {
    match p {
        PlantKind::Mass => "mass",
        PlantKind::Arm => "arm",
    }
}

/// The policy's name: the file's stem, or its folder's name for a `weights.json` (so two
/// trainings' weights do not overwrite each other's results).
fn stem(p: &Path) -> String {
    let s = p
        .file_stem()
        .map_or_else(|| "policy".into(), |s| s.to_string_lossy().into_owned());
    if s == "weights"
        && let Some(dir) = p
            .parent()
            .and_then(Path::file_name)
            .map(|d| d.to_string_lossy().into_owned())
    {
        return dir;
    }
    s
}

fn read_weights(p: &Path) -> Result<WeightsFile> {
    let text = fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
    serde_json::from_str(&text).map_err(|e| anyhow!("{}: not a weights file: {e}", p.display()))
}

/// What a report evaluates: as the report records it (`policy_source`), and as the user
/// wrote it.
struct Source<'a> {
    recorded: &'a str,
    given: &'a str,
}

/// The report's path, locked for this run: --out as given, else `results/evaluate/<default>`.
/// A default-named report that records another policy (or none: an older impadm's) is not
/// overwritten.
fn report_target(
    out: Option<&Path>,
    default: &str,
    what: &Source,
) -> Result<(PathBuf, OutputLock)> {
    let explicit = out.is_some();
    let path = out.map_or_else(
        || Path::new("results/evaluate").join(default),
        Path::to_path_buf,
    );
    let lock = crate::output::lock(&path)?;
    if !explicit && path.exists() {
        let recorded = fs::read_to_string(&path)
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            .and_then(|v| v.get("policy_source")?.as_str().map(String::from));
        match recorded {
            Some(r) if r == what.recorded => {}
            Some(r) => bail!(
                "{} holds the evaluation of {r}; evaluating {} would overwrite it: give this one its own --out FILE, or remove {}",
                path.display(),
                what.given,
                path.display()
            ),
            None => bail!(
                "{} exists and does not record which policy it evaluates (an older impadm wrote it?), so evaluating {} does not overwrite it: give --out FILE, or remove it",
                path.display(),
                what.given
            ),
        }
    }
    Ok((path, lock))
}

/// `--sweep`'s report and map: `<stem>.json` and `<stem>.optimal.csv`, `<stem>` being `out`
/// without a `.json` or `.csv` ending, so neither overwrites the other.
fn sweep_paths(out: &Path) -> Result<(PathBuf, PathBuf)> {
    let base = match out.extension().and_then(|e| e.to_str()) {
        Some("json" | "csv") => out.with_extension(""),
        _ => out.to_path_buf(),
    };
    let stem = base
        .file_name()
        .filter(|_| !base.ends_with(".."))
        .ok_or_else(|| anyhow!("--out {}: name a file", out.display()))?
        .to_string_lossy()
        .into_owned();
    Ok((
        base.with_file_name(format!("{stem}.json")),
        base.with_file_name(format!("{stem}.optimal.csv")),
    ))
}

/// Writes a report whole: into a temporary file beside it, then renamed over it.
fn write(path: &Path, text: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    crate::output::write_atomic(path, text)
}

/// The JSON report of one evaluation: `F`, `R` per step (`R_fwd`/`R_bwd` for ±steps), runs
/// (with each run's label — converged, oscillating, diverging, diverged, failed — when given).
pub fn report_json(
    name: &str,
    set: &TrainingSet,
    e: &Evaluation,
    labels: Option<&[RunLabel]>,
) -> Value {
    let runs: Vec<Value> = set
        .run_specs()
        .map(|r| {
            let mut v = json!({
                "stiffness": r.stiffness,
                "step": r.step,
                "cost": e.finished[r.index].then_some(e.costs[r.index]),
                "finished": e.finished[r.index],
            });
            if let Some(l) = labels {
                v["label"] = json!(l[r.index].as_str());
            }
            v
        })
        .collect();
    let mut v = json!({
        "impadm_version": env!("CARGO_PKG_VERSION"),
        "policy": name,
        "training_set": crate::train::training_set_json(set),
        "F": e.fitness,
        "R": e.rewards,
        "failed_runs": e.failures(),
        "runs": runs,
    });
    for (i, s) in set.steps.iter().enumerate() {
        let key = if *s > 0.0 { "R_fwd" } else { "R_bwd" };
        if v.get(key).is_none() {
            v[key] = json!(e.rewards[i]);
        }
    }
    v
}

fn print_evaluation(name: &str, set: &TrainingSet, e: &Evaluation) {
    println!(
        "{name} on the {} training set ({} runs)",
        set.plant.name(),
        set.runs()
    );
    println!("  {:>10} {:>8} {:>14}", "k_e (N/m)", "step (m)", "J (m² s)");
    for r in set.run_specs() {
        let j = if e.finished[r.index] {
            format!("{:.4e}", e.costs[r.index])
        } else {
            format!("diverged ({:.0e})", e.costs[r.index])
        };
        println!("  {:>10} {:>8} {:>14}", r.stiffness, r.step, j);
    }
    let rs: Vec<String> = set
        .steps
        .iter()
        .zip(&e.rewards)
        .map(|(s, r)| format!("R({s:+}) = {r:.4e}"))
        .collect();
    println!("  {}   F = {:.6e} m² s", rs.join("  "), e.fitness);
}

/// Every fixed duty on the 0.05 grid, the best single one, and the per-stiffness optimum (the
/// duty minimising the stiffness's summed cost over its steps).
fn sweep(args: &Args, set: TrainingSet, normalise: bool) -> Result<()> {
    let what = Source {
        recorded: "--sweep",
        given: "--sweep",
    };
    let given = args.out.as_deref().map(sweep_paths).transpose()?;
    let (json_path, _lock) = report_target(
        given.as_ref().map(|(j, _)| j.as_path()),
        "sweep.json",
        &what,
    )?;
    let (out, csv_path) = sweep_paths(&json_path)?;
    let set = &ready(set, normalise)?;
    let duties = impadm_scenario::evaluate::sweep_duties();
    let bar = progress(args.quiet, duties.len() * set.runs(), "runs");
    let evals: Vec<Evaluation> = duties
        .par_iter()
        .map(|&n| {
            let outcomes = simulate_set_observed(set, &Candidate::Fixed(n), &|| bar.inc(1))?;
            let costs: Vec<Option<f64>> = outcomes.iter().map(|o| o.cost).collect();
            Ok(Evaluation::from_costs(set, &costs))
        })
        .collect::<Result<_, impadm::ParamError>>()
        .map_err(|e| anyhow!("{e}"))?;
    bar.finish_and_clear();
    let swept = impadm_scenario::evaluate::fixed_sweep(set, duties, evals);
    let (duties, evals, best_i) = (&swept.duties, &swept.evals, swept.best);
    let best = &evals[best_i];
    let (map_rows, optimal) = (&swept.map, &swept.optimal);
    let report = json!({
        "impadm_version": env!("CARGO_PKG_VERSION"),
        "policy_source": what.recorded,
        "training_set": crate::train::training_set_json(set),
        "fixed": duties.iter().zip(evals.iter()).map(|(n, e)| json!({"duty": n, "F": e.fitness, "R": e.rewards, "failed_runs": e.failures()})).collect::<Vec<_>>(),
        "best_fixed": {"duty": duties[best_i], "F": best.fitness, "R": best.rewards},
        "per_stiffness_optimal": {
            "F": optimal.fitness,
            "R": optimal.rewards,
            "map": map_rows.iter().map(|(k, n, c)| json!({"stiffness": k, "duty": n, "cost": c})).collect::<Vec<_>>(),
        },
    });
    write(&out, &(serde_json::to_string_pretty(&report)? + "\n"))?;
    let mut csv_text = String::from("stiffness,duty,cost\n");
    for (k, n, c) in map_rows {
        csv_text.push_str(&format!("{k},{n},{c:e}\n"));
    }
    write(&csv_path, &csv_text)?;
    if !args.quiet {
        println!(
            "fixed duty on the {} training set ({} runs)",
            set.plant.name(),
            set.runs()
        );
        for (n, e) in duties.iter().zip(evals.iter()) {
            let mark = if (n - duties[best_i]).abs() < 1e-12 {
                "  <- best"
            } else {
                ""
            };
            println!("  n = {n:.2}   F = {:.4e}{mark}", e.fitness);
        }
        println!(
            "per-stiffness optimal n (knows k_e): F = {:.4e}  (best single n = {:.2}: F = {:.4e})",
            optimal.fitness, duties[best_i], best.fitness
        );
        println!("wrote {} and {}", out.display(), csv_path.display());
    }
    Ok(())
}

/// The noise seeds of `--seeds`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Seeds(pub Vec<u64>);

/// `--seeds`: `A..B` (inclusive) or a comma-separated list.
pub fn parse_seeds(v: &str) -> Result<Seeds, String> {
    let num = |t: &str| {
        t.trim()
            .parse::<u64>()
            .map_err(|_| format!("--seeds {v}: {t:?} is not a seed (a whole number >= 0)"))
    };
    let seeds: Vec<u64> = if let Some((a, b)) = v.split_once("..") {
        let (a, b) = (num(a)?, num(b)?);
        if b < a {
            return Err(format!("--seeds {v}: the range ends before it starts"));
        }
        if b - a >= 1000 {
            return Err(format!("--seeds {v}: at most 1000 seeds"));
        }
        (a..=b).collect()
    } else {
        v.split(',').map(num).collect::<Result<_, _>>()?
    };
    if seeds.is_empty() {
        return Err(format!("--seeds {v}: no seed"));
    }
    Ok(Seeds(seeds))
}

/// `--seeds`: the out-of-sample protocol of `impadm::train::heldout`.
fn heldout(
    args: &Args,
    name: &str,
    what: &Source,
    set: TrainingSet,
    normalise: bool,
    seeds: Vec<u64>,
    candidate: &Candidate,
) -> Result<()> {
    let (out, _lock) = report_target(args.out.as_deref(), &format!("{name}.heldout.json"), what)?;
    let set = ready(set, normalise)?;
    let protocol = HeldOut::new(set, seeds);
    let bar = progress(args.quiet, protocol.seeds.len(), "seeds");
    let result = protocol
        .evaluate_observed(candidate, SimdPath::detect(), &|| bar.inc(1))
        .map_err(|e| anyhow!("held-out evaluation: {e}"))?;
    bar.finish_and_clear();
    let mut report = heldout_json(name, &protocol, &result);
    report["policy_source"] = json!(what.recorded);
    write(&out, &(serde_json::to_string_pretty(&report)? + "\n"))?;
    if !args.quiet {
        print!("{}", heldout_table(name, &protocol, &result));
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The held-out result as JSON: per stiffness the spreads, the best fixed n, the ratio and the
/// win counts.
pub fn heldout_json(name: &str, protocol: &HeldOut, r: &HeldOutResult) -> Value {
    let spread = |s: &Spread| json!({"min": s.min, "q1": s.q1, "median": s.median, "q3": s.q3, "max": s.max});
    let wins = |w: &impadm::train::Wins| json!({"won": w.won, "of": w.of});
    let rows: Vec<Value> = r
        .per_stiffness
        .iter()
        .map(|s| {
            let n0 = r.duties.iter().position(|n| *n == 0.0).expect("n = 0");
            let n1 = r
                .duties
                .iter()
                .position(|n| (n - 1.0).abs() < 1e-12)
                .expect("n = 1");
            json!({
                "stiffness": s.stiffness,
                "policy": spread(&s.policy),
                "policy_failed_runs": s.policy_failures,
                "best_fixed_duty": r.duties[s.best_fixed],
                "best_fixed": spread(&s.fixed[s.best_fixed]),
                "impedance": spread(&s.fixed[n0]),
                "admittance": spread(&s.fixed[n1]),
                "ratio_to_best_fixed": s.ratio_to_best_fixed,
                "wins": {
                    "vs_impedance": wins(&s.vs_impedance),
                    "vs_admittance": wins(&s.vs_admittance),
                    "vs_both_pure": wins(&s.vs_both),
                    "vs_best_fixed": wins(&s.vs_best_fixed),
                },
                "policy_runs": s.policy_runs,
            })
        })
        .collect();
    json!({
        "impadm_version": env!("CARGO_PKG_VERSION"),
        "policy": name,
        "protocol": {
            "training_set": crate::train::training_set_json(&protocol.set),
            "seeds": r.seeds,
            "duties": r.duties,
            "cost": "J summed over the steps, per seed; wins counted per run (seed x step)",
        },
        "worst_win_fraction_vs_both_pure": r.worst_win_fraction(),
        "worst_ratio_to_best_fixed": r.worst_ratio(),
        "per_stiffness": rows,
    })
}

/// The held-out result as a text table.
pub fn heldout_table(name: &str, protocol: &HeldOut, r: &HeldOutResult) -> String {
    let mut t = format!(
        "{name} on the {} plant, {} noise seeds ({}..), {} steps per seed; J summed over the steps\n",
        protocol.set.plant.name(),
        r.seeds.len(),
        r.seeds[0],
        r.steps.len()
    );
    t.push_str(&format!(
        "  {:>9} {:>10} {:>21} {:>6} {:>10} {:>6} {:>9} {:>9} {:>9}\n",
        "k_e (N/m)",
        "median J",
        "q1 .. q3",
        "best n",
        "its J",
        "ratio",
        "> imp",
        "> adm",
        "> best n"
    ));
    for s in &r.per_stiffness {
        let f = |w: &impadm::train::Wins| format!("{}/{}", w.won, w.of);
        t.push_str(&format!(
            "  {:>9} {:>10.3e} {:>10.3e}..{:<10.3e} {:>6.2} {:>10.3e} {:>6.2} {:>9} {:>9} {:>9}\n",
            s.stiffness,
            s.policy.median,
            s.policy.q1,
            s.policy.q3,
            r.duties[s.best_fixed],
            s.fixed[s.best_fixed].median,
            s.ratio_to_best_fixed,
            f(&s.vs_impedance),
            f(&s.vs_admittance),
            f(&s.vs_best_fixed),
        ));
    }
    t.push_str(&format!(
        "  worst: beats both pure controllers in {:.0} % of runs; median J {:.2}x the best fixed n\n",
        100.0 * r.worst_win_fraction(),
        r.worst_ratio()
    ));
    t
}
