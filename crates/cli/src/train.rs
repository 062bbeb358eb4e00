//! `impadm train`: run a training configuration with a progress bar, a per-generation log and
//! checkpoint, and write the weights file and the convergence plot.
//!
//! The output folder holds `config.resolved.toml`, `log.csv` (one row per generation, flushed
//! as it is written), `checkpoint.json` (the optimiser's whole state, replaced atomically after
//! every generation), and at the end `weights.json`, `evaluation.json` and
//! `convergence.png`/`.svg`. A kill loses at most the generation in progress; `--resume DIR`
//! continues from the checkpoint to the result an uninterrupted run gives.

use crate::output::{self, OutputLock, Staging, write_atomic};
use anyhow::{Context, Result, anyhow, bail};
use impadm::train::optim::{GenerationStats, Observer, OptimizerSettings, Trainer, run};
use impadm::train::{BatchFitness, Candidate, PlantTemplate, SimdPath, TrainingSet};
use impadm_plot::{Figure, Panel, Series, save_figure};
use impadm_scenario::PlantKind;
use impadm_scenario::train::{CheckedTrain, TrainConfig, check_train_str};
use impadm_scenario::weights::{Bounds as WeightBounds, Provenance, WeightsFile};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::fs;
use std::io::Write;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Arguments of `impadm train`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Training configuration (TOML; see docs/TRAINING.md and configs/). Optional with
    /// `--resume`, which reads the configuration stored in the checkpoint.
    #[arg(value_name = "CONFIG")]
    pub config: Option<PathBuf>,
    /// Output folder [default: results/train/<config file stem>].
    #[arg(long, short, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The optimiser's seed (overrides the configuration's `seed`).
    #[arg(long, value_name = "S", allow_negative_numbers = true)]
    pub seed: Option<u64>,
    /// Continue the training whose checkpoint is in DIR (and write there).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// Worker threads for the fitness [default: all cores]. The result does not depend on it.
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Print nothing but errors (no progress bar).
    #[arg(long, short)]
    pub quiet: bool,
    /// Start even if one generation passes the limit of 1e10 plant steps or the training set
    /// needs more than 2 GiB (docs/SCENARIO.md, "Limits"; checked when a training starts, not
    /// on --resume).
    #[arg(long)]
    pub allow_large: bool,
    /// Stop after this many generations of this invocation, leaving a resumable checkpoint
    /// (for tests and time-sliced runs).
    #[arg(long, value_name = "N", hide = true)]
    pub stop_after: Option<u64>,
}

/// The checkpoint file's format name and version.
const FORMAT: &str = "impadm-train-checkpoint";
/// Version 2: the checksum covers the whole checkpoint, not only the trainer's state.
const VERSION: u32 = 2;

/// `checkpoint.json`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Checkpoint {
    format: String,
    version: u32,
    impadm_version: String,
    /// The resolved configuration the training runs (with its seed).
    config: String,
    /// The file it came from.
    source: String,
    /// Rows of `log.csv` that belong to this state.
    log_rows: u64,
    /// Wall time spent so far, over all invocations (s).
    wall_time_s: f64,
    /// FNV-1a 64 of `log_rows`, `config`, `source` and the trainer's JSON (see [`checksum`]),
    /// so a damaged or edited checkpoint is refused.
    checksum: String,
    trainer: Trainer,
}

/// The checksum of a checkpoint: of its `log_rows`, configuration and source as well as the
/// trainer's state (issue 11 item 7: `log_rows` was not covered, so an edited count resumed
/// with the log cut to the wrong length). The wall time, a statistic, is not covered.
fn checksum(log_rows: u64, config: &str, source: &str, state: &str) -> String {
    fnv1a(&format!("{log_rows}\n{config:?}\n{source:?}\n{state}"))
}

fn fnv1a(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The kernels' CPU path from `IMPADM_SIMD` (see [`parse_simd`]).
pub fn simd_from_env() -> Result<SimdPath> {
    parse_simd(&std::env::var("IMPADM_SIMD").unwrap_or_default())
}

/// `IMPADM_SIMD`'s value: empty or `auto` the fastest path this CPU supports, `portable` the
/// portable one, `avx512` AVX-512 (an error where the CPU lacks it). All give the same results.
pub fn parse_simd(v: &str) -> Result<SimdPath> {
    match v.trim() {
        "" | "auto" => Ok(SimdPath::detect()),
        "portable" => Ok(SimdPath::Portable),
        "avx512" if SimdPath::Avx512.supported() == SimdPath::Avx512 => Ok(SimdPath::Avx512),
        "avx512" => bail!("IMPADM_SIMD=avx512, but this CPU does not support AVX-512"),
        other => bail!("IMPADM_SIMD={other:?}: expected auto, portable or avx512"),
    }
}

const LOG_HEADER: &str =
    "stage,generation,evaluations,best,mean,median,best_so_far,step,restart,elapsed_s";

/// `impadm train` from the command line: as [`run_train`], and Ctrl-C says how to resume.
pub fn run_cli(args: &Args) -> Result<()> {
    INTERACTIVE.store(true, Ordering::SeqCst);
    run_train(args)
}

/// Set by [`run_cli`]: the process is `impadm train` itself (not `reproduce --retrain`), so
/// Ctrl-C may print the resume command and end it.
static INTERACTIVE: AtomicBool = AtomicBool::new(false);
/// The trainer's generation in the last checkpoint written, and whether one exists.
static CHECKPOINT_GENERATION: AtomicU64 = AtomicU64::new(0);
static HAS_CHECKPOINT: AtomicBool = AtomicBool::new(false);

/// `path` as one shell word (quoted when it holds anything but `[A-Za-z0-9_./+=:,-]`).
fn shell_word(path: &Path) -> String {
    let s = path.display().to_string();
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_./-+=:,".contains(c))
    {
        s
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// What Ctrl-C prints (issue 14: it printed nothing): whether there is a checkpoint and the
/// exact command that continues from it.
fn interrupt_message(out: &Path, checkpoint: Option<u64>, config: Option<&Path>) -> String {
    match (checkpoint, config) {
        (Some(g), _) => format!(
            "interrupted: the checkpoint in {dir} holds the training up to generation {g} (a generation in progress is lost); continue it with\n  impadm train --resume {dir}",
            dir = shell_word(out)
        ),
        (None, Some(c)) => format!(
            "interrupted before the first generation finished: nothing to resume; start again with\n  impadm train {} --out {}",
            shell_word(c),
            shell_word(out)
        ),
        (None, None) => format!(
            "interrupted before the first generation finished: nothing to resume in {}",
            shell_word(out)
        ),
    }
}

/// On Ctrl-C (SIGINT) print [`interrupt_message`] and end with status 130. The checkpoint is
/// always whole (written to a temporary file and renamed), so ending at any point is safe;
/// `--resume` removes a temporary file left behind.
fn install_interrupt(out: &Path, config: Option<&Path>, bar: &ProgressBar) {
    let (out, config, bar) = (
        out.to_path_buf(),
        config.map(Path::to_path_buf),
        bar.clone(),
    );
    let handler = move || {
        bar.abandon();
        let checkpoint = HAS_CHECKPOINT
            .load(Ordering::SeqCst)
            .then(|| CHECKPOINT_GENERATION.load(Ordering::SeqCst));
        eprintln!(
            "\n{}",
            interrupt_message(&out, checkpoint, config.as_deref())
        );
        std::process::exit(130);
    };
    if let Err(e) = ctrlc::set_handler(handler) {
        eprintln!("warning: cannot catch Ctrl-C ({e}); a kill still leaves a resumable checkpoint");
    }
}

pub fn run_train(args: &Args) -> Result<()> {
    if args.threads == Some(0) {
        bail!("--threads 0: must be at least 1");
    }
    if let Some(n) = args.threads {
        let n = crate::budget::threads(Some(n))?;
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("cannot set the thread count")?;
    }
    let simd = simd_from_env()?;
    let started = Instant::now();
    // `_lock` keeps the output folder locked until the training ends.
    let (out, config, source, mut trainer, log_rows, wall_before, _lock) = match &args.resume {
        Some(dir) => resume(dir, args)?,
        None => fresh(args)?,
    };
    let fit = BatchFitness::with_simd(config.set.clone(), simd)
        .map_err(|e| anyhow!("training set: {e}"))?;
    let log_path = out.join("log.csv");
    let mut log = fs::OpenOptions::new()
        .append(true)
        .open(&log_path)
        .with_context(|| format!("cannot open {}", log_path.display()))?;
    let bar = progress(args.quiet, &trainer, ProgressDrawTarget::stderr());
    if log_rows > 0 {
        CHECKPOINT_GENERATION.store(trainer.generation(), Ordering::SeqCst);
        HAS_CHECKPOINT.store(true, Ordering::SeqCst);
    }
    if INTERACTIVE.load(Ordering::SeqCst) {
        install_interrupt(&out, args.config.as_deref(), &bar);
    }
    let mut obs = TrainObserver {
        out: out.clone(),
        config: config.resolved_toml(),
        source: source.clone(),
        log: &mut log,
        log_rows,
        wall_before,
        started,
        bar: &bar,
        generations: 0,
        stop_after: args.stop_after,
        error: None,
    };
    let finished = if trainer.finished() {
        true
    } else {
        run(&mut trainer, &fit, &mut obs)
    };
    if let Some(e) = obs.error.take() {
        return Err(e);
    }
    let wall = wall_before + started.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if !finished {
        if !args.quiet {
            println!(
                "stopped after {} generations (generation {} of stage {}); continue with\n  impadm train --resume {}",
                obs.generations,
                trainer.generation(),
                trainer.stage(),
                out.display()
            );
        }
        return Ok(());
    }
    finish(&out, &config, &source, &trainer, &fit, wall, args.quiet)
}

type Start = (PathBuf, TrainConfig, String, Trainer, u64, f64, OutputLock);

/// The files a training writes into its folder.
const TRAIN_FILES: [&str; 7] = [
    "config.resolved.toml",
    "log.csv",
    "checkpoint.json",
    "weights.json",
    "evaluation.json",
    "convergence.png",
    "convergence.svg",
];

/// A new training: load, lock the folder, refuse one that already holds a training (or is not
/// impadm's), and replace it with the resolved configuration and the log header.
fn fresh(args: &Args) -> Result<Start> {
    let path = args
        .config
        .as_ref()
        .ok_or_else(|| anyhow!("give a training configuration (CONFIG) or --resume DIR"))?;
    // Everything is checked before the cost scales of a normalised set are computed (a
    // simulation of every fixed n): the configuration, the limits, the output folder.
    let checked = load_config(path, args.seed)?;
    let c = checked.config();
    crate::budget::check_train(&c.set, &c.plan.optimizer, args.allow_large)
        .and_then(|()| {
            crate::budget::check_train_extras(
                &c.set,
                c.validation.as_ref().map(|v| (&v.set, v.finalists)),
                checked.normalises(),
                args.allow_large,
            )
        })
        .with_context(|| format!("in {}", path.display()))?;
    let stem = path
        .file_stem()
        .map_or_else(|| "train".into(), |s| s.to_string_lossy().into_owned());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results/train").join(&stem));
    let mut staging = Staging::new(&out, "train")?;
    if out.join("checkpoint.json").exists() {
        bail!(
            "{} already holds a training checkpoint: continue it with `impadm train --resume {}`, or choose another --out",
            out.display(),
            out.display()
        );
    }
    let config = checked
        .normalise()
        .with_context(|| format!("in {}", path.display()))?;
    staging.write("config.resolved.toml", resolved_header(&config, path))?;
    staging.write("log.csv", format!("{LOG_HEADER}\n"))?;
    staging.expect(&TRAIN_FILES);
    let trainer = Trainer::new(config.plan.clone(), config.seed).map_err(|e| anyhow!(e))?;
    let done = staging.commit()?;
    if !args.quiet {
        done.announce();
    }
    Ok((
        out,
        config,
        path.display().to_string(),
        trainer,
        0,
        0.0,
        done.lock,
    ))
}

fn resolved_header(config: &TrainConfig, path: &Path) -> String {
    format!(
        "# Resolved by impadm {} from {}: every value the training uses.\n# Train again with `impadm train config.resolved.toml`.\n\n{}",
        env!("CARGO_PKG_VERSION"),
        path.display(),
        config.resolved_toml()
    )
}

/// Reads and checks a training configuration (its cost scales not computed yet).
fn load_config(path: &Path, seed: Option<u64>) -> Result<CheckedTrain> {
    let text = fs::read_to_string(path)
        .with_context(|| format!("cannot read training configuration {}", path.display()))?;
    let c = check_train_str(&text).with_context(|| format!("in {}", path.display()))?;
    Ok(match seed {
        Some(s) => c.with_seed(s),
        None => c,
    })
}

/// Reads and checks the checkpoint in `dir`; truncates the log to the rows it covers.
fn resume(dir: &Path, args: &Args) -> Result<Start> {
    let path = dir.join("checkpoint.json");
    if !dir.is_dir() {
        bail!(
            "no checkpoint to resume in {}: no such folder",
            dir.display()
        );
    }
    // Locked before the checkpoint is read: another run into the folder is refused.
    let lock = output::lock(dir)?;
    output::remove_temporaries(dir);
    let bytes = fs::read(&path).with_context(|| {
        format!(
            "no checkpoint to resume in {} (cannot read {})",
            dir.display(),
            path.display()
        )
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{} is corrupt (not UTF-8 text: invalid byte at offset {}); delete the folder's \
             checkpoint.json to start over",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })?;
    let cp: Checkpoint = serde_json::from_str(&text).map_err(|e| {
        anyhow!(
            "{} is corrupt ({e}); delete the folder's checkpoint.json to start over",
            path.display()
        )
    })?;
    // The wall time is outside the checksum (a statistic), but it is added to and reported:
    // a negative or huge one would end in a negative or non-finite `wall_time_s`.
    if !(cp.wall_time_s.is_finite() && (0.0..1e12).contains(&cp.wall_time_s)) {
        bail!(
            "{} is corrupt (wall_time_s = {}: not a time in seconds); delete the folder's checkpoint.json to start over",
            path.display(),
            cp.wall_time_s
        );
    }
    if cp.format != FORMAT || cp.version != VERSION {
        bail!(
            "{} is a {} version {} file; this impadm reads {FORMAT} version {VERSION}",
            path.display(),
            cp.format,
            cp.version
        );
    }
    let state = serde_json::to_string(&cp.trainer)?;
    if checksum(cp.log_rows, &cp.config, &cp.source, &state) != cp.checksum {
        bail!(
            "{} is corrupt (its checksum does not match its state); delete it to start over",
            path.display()
        );
    }
    let stored = check_train_str(&cp.config)
        .map_err(|e| anyhow!("{}: its configuration does not load: {e}", path.display()))?;
    let seed = stored.config().seed;
    if let Some(s) = args.seed
        && s != seed
    {
        bail!("--seed {s} does not match the checkpoint's seed {seed}: resume with the same seed");
    }
    if let Some(cfg_path) = &args.config {
        let given = load_config(cfg_path, Some(args.seed.unwrap_or(seed)))?;
        let (a, b) = (
            given.config().resolved_toml(),
            stored.config().resolved_toml(),
        );
        if a != b {
            let diff = a.lines().zip(b.lines()).find(|(x, y)| x != y).map_or_else(
                || "(one has more lines)".to_string(),
                |(x, y)| format!("`{x}` here, `{y}` in the checkpoint"),
            );
            bail!(
                "{} does not match the configuration of the checkpoint in {}: {diff}",
                cfg_path.display(),
                dir.display()
            );
        }
    }
    if let Err(e) = cp.trainer.check_state() {
        bail!(
            "{} is inconsistent ({e}); delete the folder's checkpoint.json to start over",
            path.display()
        );
    }
    if cp.trainer.plan != stored.config().plan || cp.trainer.seed != seed {
        bail!(
            "{} is inconsistent: its state was not made by its configuration",
            path.display()
        );
    }
    // The log keeps the header and the rows the checkpoint covers.
    let log_path = dir.join("log.csv");
    let log = fs::read_to_string(&log_path)
        .with_context(|| format!("cannot read {}", log_path.display()))?;
    let mut lines: Vec<&str> = log.lines().collect();
    if lines.first() != Some(&LOG_HEADER) || ((lines.len() - 1) as u64) < cp.log_rows {
        bail!(
            "{} does not match the checkpoint ({} rows, the checkpoint covers {})",
            log_path.display(),
            lines.len().saturating_sub(1),
            cp.log_rows
        );
    }
    // Checked in full: now the cost scales of a normalised set (the slow part).
    let stored = stored
        .normalise()
        .map_err(|e| anyhow!("{}: its configuration does not load: {e}", path.display()))?;
    lines.truncate(1 + cp.log_rows as usize);
    write_atomic(&log_path, lines.join("\n") + "\n")?;
    Ok((
        dir.to_path_buf(),
        stored,
        cp.source,
        cp.trainer,
        cp.log_rows,
        cp.wall_time_s,
        lock,
    ))
}

/// The training's progress line: the generation, the stage's limit, the elapsed time (ticking)
/// and the best fitness. No ETA and no bar: a training usually stops on stall long before its
/// generation limit (issue 14: "ETA 11 min" for a run that stopped after 13 s).
fn progress(quiet: bool, trainer: &Trainer, target: ProgressDrawTarget) -> ProgressBar {
    let len = match &trainer.plan.optimizer {
        OptimizerSettings::Ga(g) => g.max_generations.unwrap_or(0),
        OptimizerSettings::Cmaes(c) => c.max_generations.unwrap_or(0),
    };
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::with_draw_target(Some(len), target)
    };
    bar.set_style(
        ProgressStyle::with_template("{spinner} {elapsed_precise} generation {pos}{limit}  {msg}")
            .expect("a valid template")
            .with_key(
                "limit",
                |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    if let Some(len) = s.len().filter(|l| *l > 0) {
                        let _ = write!(w, " (stops on stall, at most {len})");
                    }
                },
            ),
    );
    bar.set_position(trainer.generation());
    if !quiet {
        bar.enable_steady_tick(Duration::from_millis(500));
    }
    bar
}

struct TrainObserver<'a> {
    out: PathBuf,
    config: String,
    source: String,
    log: &'a mut fs::File,
    log_rows: u64,
    wall_before: f64,
    started: Instant,
    bar: &'a ProgressBar,
    generations: u64,
    stop_after: Option<u64>,
    error: Option<anyhow::Error>,
}

impl TrainObserver<'_> {
    fn record(&mut self, s: &GenerationStats, trainer: &Trainer) -> Result<()> {
        let elapsed = self.wall_before + self.started.elapsed().as_secs_f64();
        writeln!(
            self.log,
            "{},{},{},{:e},{:e},{:e},{:e},{:e},{},{:.3}",
            s.stage,
            s.generation,
            s.evaluations,
            s.best,
            s.mean,
            s.median,
            s.best_so_far,
            s.step,
            s.restart,
            elapsed
        )?;
        self.log.flush()?;
        self.log_rows += 1;
        let state = serde_json::to_string(trainer)?;
        let cp = Checkpoint {
            format: FORMAT.into(),
            version: VERSION,
            impadm_version: env!("CARGO_PKG_VERSION").into(),
            config: self.config.clone(),
            source: self.source.clone(),
            log_rows: self.log_rows,
            wall_time_s: elapsed,
            checksum: checksum(self.log_rows, &self.config, &self.source, &state),
            trainer: trainer.clone(),
        };
        write_atomic(
            &self.out.join("checkpoint.json"),
            serde_json::to_string(&cp)?,
        )?;
        CHECKPOINT_GENERATION.store(trainer.generation(), Ordering::SeqCst);
        HAS_CHECKPOINT.store(true, Ordering::SeqCst);
        Ok(())
    }
}

impl Observer for TrainObserver<'_> {
    fn generation(&mut self, s: &GenerationStats, trainer: &Trainer) -> ControlFlow<()> {
        if let Err(e) = self.record(s, trainer) {
            self.error = Some(e);
            return ControlFlow::Break(());
        }
        self.generations += 1;
        let rate = s.evaluations as f64
            / (self.wall_before + self.started.elapsed().as_secs_f64()).max(1e-9);
        if self.bar.length() != Some(0) {
            let limit = match &trainer.current {
                impadm::train::optim::Stage::Ga(g) => g.settings.generation_limit(g.dim()),
                impadm::train::optim::Stage::Cmaes(c) => c.settings.max_generations.unwrap_or(0),
            };
            if limit > 0 {
                self.bar.set_length(limit);
            }
        }
        self.bar.set_position(trainer.generation());
        self.bar.set_message(format!(
            "stage {} evals {}  best {:.4e}  mean {:.4e}  {:.0} evals/s",
            s.stage, s.evaluations, s.best_so_far, s.mean, rate
        ));
        if self.stop_after.is_some_and(|n| self.generations >= n) {
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}

/// The weights file, the evaluation of the best, the convergence plot and a summary.
fn finish(
    out: &Path,
    config: &TrainConfig,
    source: &str,
    trainer: &Trainer,
    fit: &BatchFitness,
    wall: f64,
    quiet: bool,
) -> Result<()> {
    let chosen = impadm_scenario::train::chosen::choose(config, trainer).map_err(|e| anyhow!(e))?;
    let best = chosen.parameters;
    let validation_json = match (&config.validation, &chosen.validation) {
        (Some(v), Some(c)) => {
            if !quiet {
                println!(
                    "validation (noise seed {}, {} draws, {} stiffnesses): chose finalist {} of {} (F_val = {:.4e}; the training best's F_val = {:.4e})",
                    v.set.noise_seed,
                    v.set.draws,
                    v.set.stiffness.len(),
                    c.chosen_rank + 1,
                    c.finalists,
                    c.chosen_validation_fitness,
                    c.best_training_candidate_validation_fitness
                );
            }
            Some(serde_json::json!({
                "set": training_set_json(&v.set),
                "normalised": !v.set.cost_scale.is_empty(),
                "finalists": c.finalists,
                "chosen_rank": c.chosen_rank,
                "chosen_training_fitness": c.chosen_training_fitness,
                "chosen_validation_fitness": c.chosen_validation_fitness,
                "best_training_candidate_validation_fitness": c.best_training_candidate_validation_fitness,
            }))
        }
        _ => None,
    };
    let candidate = Candidate::neural(fit.set(), &best).map_err(|e| anyhow!("{e}"))?;
    let eval = fit
        .reference(&candidate)
        .map_err(|e| anyhow!("evaluating the best: {e}"))?;
    let plant = match config.set.plant {
        PlantTemplate::Mass(_) => PlantKind::Mass,
        PlantTemplate::Arm(_) => PlantKind::Arm,
    };
    let stop = trainer.stop_reason().map_or("unknown", |r| r.describe());
    let stages: Vec<String> = trainer
        .done
        .iter()
        .enumerate()
        .map(|(i, s)| {
            format!(
                "stage {i} ({}): F = {:.6e} after {} generations, {} evaluations, {}",
                s.optimizer,
                s.fitness,
                s.generations,
                s.evaluations,
                s.stop.describe()
            )
        })
        .collect();
    let provenance = Provenance {
        source: format!("impadm train {source}"),
        optimizer: Some(serde_json::to_value(&trainer.plan)?),
        seed: Some(trainer.seed),
        training_set: Some(training_set_json(&config.set)),
        fitness: Some(eval.fitness),
        evaluations: Some(trainer.evaluations()),
        wall_time_s: Some((wall * 1000.0).round() / 1000.0),
        date: Some(utc_date()),
        impadm_version: Some(env!("CARGO_PKG_VERSION").into()),
        validation: validation_json,
        notes: Some(format!(
            "R per step {:?}; the last stage stopped: {stop}; {}{}",
            eval.rewards,
            if stages.is_empty() { "" } else { "earlier: " },
            stages.join("; ")
        )),
    };
    let mut file = WeightsFile::new(plant, best.clone(), provenance);
    let b = trainer.bounds();
    file.bounds = Some(WeightBounds {
        lower: b.lower.clone(),
        upper: b.upper.clone(),
    });
    write_atomic(&out.join("weights.json"), file.to_json())?;
    write_atomic(
        &out.join("evaluation.json"),
        serde_json::to_string_pretty(&crate::evaluate::report_json(
            "trained network",
            &config.set,
            &eval,
            None,
        ))? + "\n",
    )?;
    let rows = read_log(&out.join("log.csv"))?;
    let title = config
        .title
        .clone()
        .unwrap_or_else(|| format!("impadm train {source}"));
    save_figure(
        &convergence_figure(&title, &rows),
        &out.join("convergence.png"),
        &out.join("convergence.svg"),
    )?;
    if !quiet {
        println!(
            "F = {:.6e} m² s (R = {}), {} evaluations in {:.1} s; {stop}",
            eval.fitness,
            eval.rewards
                .iter()
                .map(|r| format!("{r:.4e}"))
                .collect::<Vec<_>>()
                .join(", "),
            trainer.evaluations(),
            wall
        );
        println!("wrote {}", out.display());
    }
    Ok(())
}

/// The training set as the weights file's provenance records it.
pub fn training_set_json(set: &TrainingSet) -> serde_json::Value {
    let sim = set.plant.sim();
    let mut v = serde_json::json!({
        "plant": set.plant.name(),
        "stiffness": set.stiffness,
        "steps": set.steps,
        "duration": sim.samples as f64 * sim.timing.sample_period,
        "noise_seed": set.noise_seed,
        "penalty": set.penalty,
        "delay": sim.sensor.delay,
        "noise": sim.sensor.noise,
        "divergence_bound": sim.divergence_bound,
    });
    // Only where they differ from the thesis's procedure, so older files read the same.
    if set.draws > 1 {
        v["draws"] = serde_json::json!(set.draws);
    }
    if !set.cost_scale.is_empty() {
        v["normalised"] = serde_json::json!(true);
    }
    v
}

/// `(stage, generation, best, mean)` per log row.
fn read_log(path: &Path) -> Result<Vec<(u32, u64, f64, f64)>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec?;
        let num = |i: usize| rec.get(i).unwrap_or("").parse::<f64>();
        rows.push((num(0)? as u32, num(1)? as u64, num(3)?, num(4)?));
    }
    Ok(rows)
}

/// log10 of the best and the population-mean F per generation (stages one after the other);
/// the thesis's mark of convergence is the mean meeting the best.
fn convergence_figure(title: &str, rows: &[(u32, u64, f64, f64)]) -> Figure {
    let x: Vec<f64> = (0..rows.len()).map(|i| i as f64).collect();
    let lg = |v: f64| if v > 0.0 { v.log10() } else { f64::NAN };
    let best: Vec<f64> = rows.iter().map(|r| lg(r.2)).collect();
    let mean: Vec<f64> = rows.iter().map(|r| lg(r.3)).collect();
    let mut panel = Panel {
        y_label: "log10 F (m² s)".into(),
        series: vec![
            Series::new("best", x.clone(), best.clone()),
            Series::new("population mean", x.clone(), mean.clone()),
        ],
        y_range: None,
    };
    let (lo, hi) = best
        .iter()
        .chain(&mean)
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    if let Some(i) = rows.iter().position(|r| r.0 > 0) {
        let mut s = Series::new("stage 2 begins", vec![i as f64, i as f64], vec![lo, hi]);
        s.dashed = true;
        panel.series.push(s);
    }
    // Convergence: the first generation whose mean is within 5 % of its best.
    if let Some(i) = rows.iter().position(|r| r.3 <= 1.05 * r.2) {
        let mut s = Series::new(
            "mean within 5 % of best",
            vec![i as f64, i as f64],
            vec![lo, hi],
        );
        s.dashed = true;
        panel.series.push(s);
    }
    Figure {
        title: title.to_string(),
        x_label: "generation".into(),
        panels: vec![panel],
        size: None,
    }
}

/// Today's date (UTC) as `YYYY-MM-DD`, from the system clock.
fn utc_date() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let days = (secs / 86_400) as i64;
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use impadm::train::optim::{Bounds, GaSettings, Plan};

    /// Issue 14: the ETA counted against the maximum number of generations ("ETA 11 min" for a
    /// run that stopped on stall after 13 s). The line shows the generation, the limit as a
    /// limit, and no ETA.
    #[test]
    fn the_progress_line_has_no_eta_against_the_generation_limit() {
        let ga = GaSettings {
            max_generations: Some(500),
            ..GaSettings::matlab(3)
        };
        let plan = Plan {
            optimizer: OptimizerSettings::Ga(ga),
            bounds: Bounds::uniform(3, -1.0, 1.0),
            refine: None,
        };
        let trainer = Trainer::new(plan, 1).unwrap();
        let cap = crate::capture::Capture::default();
        let bar = progress(false, &trainer, cap.target());
        bar.set_position(13);
        bar.abandon(); // a finished bar is always drawn
        let text = cap.text();
        assert!(
            text.contains("generation 13 (stops on stall, at most 500)"),
            "{text}"
        );
        assert!(!text.contains("ETA") && !text.contains("eta"), "{text}");
    }

    /// Issue 14: Ctrl-C printed nothing. It names the checkpoint and the exact command.
    #[test]
    fn the_interrupt_message_gives_the_resume_command() {
        let m = interrupt_message(Path::new("results/train/mass"), Some(7), None);
        assert!(m.contains("generation 7"), "{m}");
        assert!(
            m.ends_with("\n  impadm train --resume results/train/mass"),
            "{m}"
        );
        let m = interrupt_message(Path::new("my runs/it's"), Some(1), None);
        assert!(
            m.ends_with("impadm train --resume 'my runs/it'\\''s'"),
            "{m}"
        );
        let m = interrupt_message(Path::new("out"), None, Some(Path::new("configs/mass.toml")));
        assert!(
            m.contains("nothing to resume")
                && m.ends_with("impadm train configs/mass.toml --out out"),
            "{m}"
        );
    }
}
