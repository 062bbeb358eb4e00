//! Up-front estimates of a command's work and memory from its resolved inputs, and the
//! documented limits (docs/SCENARIO.md, "Limits") past which it is refused unless
//! `--allow-large` is given. Every refusal names the keys and values that make the estimate.

use anyhow::{Result, bail};
use impadm::sensor::delay_line_len;
use impadm::sim::SimConfig;
use impadm::train::TrainingSet;
use impadm::train::optim::OptimizerSettings;
use impadm_scenario::stability::{DutyGrid, StabilityConfig};
use impadm_scenario::{Run, Scenario, Setup};

/// Plant steps (RK4 steps of `h = T/substeps`, all runs together) one command may take: one to
/// a few hours of one core for the mass (measured: 3e6 plant steps/s on one loaded core, sweep
/// of the 1-DOF steps), more for the arm. The largest shipped input, the arm's stability map,
/// is estimated at 1.5e9.
pub const MAX_STEPS: f64 = 1e10;
/// Rows of `trace.csv` one scenario of `simulate` may write (about 0.9 GB for the mass, 1.7 GB
/// for the arm, at ~17 bytes a value): 5 000 s of simulated time at the nominal 1 kHz.
pub const MAX_TRACE_ROWS: f64 = 5e6;
/// Runs in one scenario of `simulate` (each is a series in every plot).
pub const MAX_RUNS: usize = 1000;
/// Memory a command may estimate for itself (bytes): 2 GiB.
pub const MAX_MEMORY: f64 = 2.0 * 1024.0 * 1024.0 * 1024.0;
/// Rows of a run's trace that `simulate` keeps in memory for its plots; a longer run is
/// decimated for the plots (trace.csv always holds every sample).
pub const PLOT_ROWS: usize = 20_000;

/// Bytes of one in-memory trace row of `columns` values (the row's own allocation included).
fn row_bytes(columns: usize) -> f64 {
    (columns * 8 + 48) as f64
}

/// The ending of every refusal.
const HINT: &str =
    "pass --allow-large to run it anyway (the limits are in docs/SCENARIO.md, \"Limits\")";

/// `n` with a unit prefix, e.g. `2.5e10`, for estimates.
fn num(n: f64) -> String {
    if n < 1e6 {
        format!("{n:.0}")
    } else {
        format!("{n:.2e}")
    }
}

/// Bytes in MiB or GiB.
fn bytes(b: f64) -> String {
    if b >= 1024.0 * 1024.0 * 1024.0 {
        format!("{:.1} GiB", b / (1024.0 * 1024.0 * 1024.0))
    } else {
        format!("{:.0} MiB", (b / (1024.0 * 1024.0)).ceil())
    }
}

/// A run's simulation settings.
fn sim_of(setup: &Setup) -> &SimConfig {
    match setup {
        Setup::Mass(s) => &s.sim,
        Setup::Arm(s) => &s.sim,
    }
}

/// Components of the contact force (1 for the mass, 2 for the arm).
fn force_dim(setup: &Setup) -> usize {
    match setup {
        Setup::Mass(_) => 1,
        Setup::Arm(_) => 2,
    }
}

/// Outer samples of a run, `t_0 … t_N`.
fn rows(sim: &SimConfig) -> f64 {
    sim.samples as f64 + 1.0
}

/// Plant steps of a run.
fn steps(sim: &SimConfig) -> f64 {
    sim.samples as f64 * f64::from(sim.timing.substeps)
}

/// Bytes of a run's force-sensor delay line.
fn delay_bytes(sim: &SimConfig, force_dim: usize) -> f64 {
    delay_line_len(sim.sensor.delay, sim.timing.plant_step()) * (8 * force_dim) as f64
}

/// The keys that set a run's length, as the user wrote them (or their defaults).
fn length_keys(sim: &SimConfig) -> String {
    let t = sim.timing.sample_period;
    format!(
        "duration = {}, timing.sample_period = {t}, timing.substeps = {}: {} samples × {} substeps",
        sim.samples as f64 * t,
        sim.timing.substeps,
        sim.samples,
        sim.timing.substeps
    )
}

/// The run of `runs` with the largest `key`.
fn largest(runs: &[Run], key: impl Fn(&Run) -> f64) -> &Run {
    runs.iter()
        .max_by(|a, b| key(a).total_cmp(&key(b)))
        .expect("a scenario has at least one run")
}

/// What `simulate` of `scenario` would take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulateEstimate {
    /// Rows of trace.csv.
    pub rows: f64,
    /// Plant steps.
    pub steps: f64,
    /// Peak memory (bytes): one run's delay line and every run's plot copy.
    pub memory: f64,
}

/// Columns of a run's trace.
fn trace_columns(setup: &Setup) -> usize {
    match setup {
        Setup::Mass(_) => crate::trace::MASS_COLUMNS.len(),
        Setup::Arm(_) => crate::trace::ARM_COLUMNS.len(),
    }
}

/// Estimates `simulate` of `scenario`.
pub fn simulate_estimate(scenario: &Scenario) -> SimulateEstimate {
    let runs = &scenario.runs;
    let delay = runs
        .iter()
        .map(|r| delay_bytes(sim_of(&r.setup), force_dim(&r.setup)))
        .fold(0.0, f64::max);
    let plots: f64 = runs
        .iter()
        .map(|r| rows(sim_of(&r.setup)).min(PLOT_ROWS as f64) * row_bytes(trace_columns(&r.setup)))
        .sum();
    SimulateEstimate {
        rows: runs.iter().map(|r| rows(sim_of(&r.setup))).sum(),
        steps: runs.iter().map(|r| steps(sim_of(&r.setup))).sum(),
        memory: delay + plots,
    }
}

/// Refuses `simulate` of `scenario` past a limit (unless `allow`); returns the estimate.
pub fn check_simulate(scenario: &Scenario, allow: bool) -> Result<SimulateEstimate> {
    let e = simulate_estimate(scenario);
    if allow {
        return Ok(e);
    }
    let runs = &scenario.runs;
    if runs.len() > MAX_RUNS {
        bail!(
            "the scenario has {} runs ([[runs]]); simulate takes at most {MAX_RUNS} (each is a series in every plot and a block of trace.csv); use sweep for many variations, or {HINT}",
            runs.len()
        );
    }
    if e.rows > MAX_TRACE_ROWS {
        let r = largest(runs, |r| rows(sim_of(&r.setup)));
        bail!(
            "trace.csv would hold {} rows (about {}), more than the {} allowed: run \"{}\" has {}; shorten duration or lengthen timing.sample_period, or {HINT}",
            num(e.rows),
            bytes(e.rows * (trace_columns(&r.setup) + 1) as f64 * 17.0),
            num(MAX_TRACE_ROWS),
            r.name,
            length_keys(sim_of(&r.setup))
        );
    }
    if e.steps > MAX_STEPS {
        let r = largest(runs, |r| steps(sim_of(&r.setup)));
        bail!(
            "the runs would take {} plant steps, more than the {} allowed: run \"{}\" has {}; {HINT}",
            num(e.steps),
            num(MAX_STEPS),
            r.name,
            length_keys(sim_of(&r.setup))
        );
    }
    if e.memory > MAX_MEMORY {
        let r = largest(runs, |r| delay_bytes(sim_of(&r.setup), force_dim(&r.setup)));
        let sim = sim_of(&r.setup);
        bail!(
            "simulate would need about {} of memory, more than the {} allowed: the largest sensor delay line is run \"{}\"'s, sensor.delay = {} at a plant step of {} s ({}), and the plots keep up to {PLOT_ROWS} samples of each of the {} runs; {HINT}",
            bytes(e.memory),
            bytes(MAX_MEMORY),
            r.name,
            sim.sensor.delay,
            sim.timing.plant_step(),
            bytes(delay_bytes(sim, force_dim(&r.setup))),
            runs.len()
        );
    }
    Ok(e)
}

/// Refuses a sweep over `points` (each a resolved scenario) on `threads` threads past a limit
/// (unless `allow`).
pub fn check_sweep(points: &[Scenario], threads: usize, allow: bool) -> Result<()> {
    if allow {
        return Ok(());
    }
    let total: f64 = points
        .iter()
        .flat_map(|p| &p.runs)
        .map(|r| steps(sim_of(&r.setup)))
        .sum();
    let runs: usize = points.iter().map(|p| p.runs.len()).sum();
    // The worst point names the keys.
    let worst = points
        .iter()
        .flat_map(|p| &p.runs)
        .max_by(|a, b| steps(sim_of(&a.setup)).total_cmp(&steps(sim_of(&b.setup))));
    let Some(worst) = worst else { return Ok(()) };
    if total > MAX_STEPS {
        bail!(
            "the sweep would take {} plant steps, more than the {} allowed: {} points × {} runs, the longest run (\"{}\") with {}; use a coarser grid or shorter runs, or {HINT}",
            num(total),
            num(MAX_STEPS),
            points.len(),
            runs as f64 / points.len() as f64,
            worst.name,
            length_keys(sim_of(&worst.setup))
        );
    }
    let delay = points
        .iter()
        .flat_map(|p| &p.runs)
        .map(|r| delay_bytes(sim_of(&r.setup), force_dim(&r.setup)))
        .fold(0.0, f64::max);
    let memory = delay * threads as f64 + runs as f64 * (std::mem::size_of::<Run>() + 2048) as f64;
    if memory > MAX_MEMORY {
        bail!(
            "the sweep would need about {} of memory, more than the {} allowed: {runs} resolved runs, and a sensor delay line of up to {} on each of {threads} threads; {HINT}",
            bytes(memory),
            bytes(MAX_MEMORY),
            bytes(delay)
        );
    }
    Ok(())
}

/// The work of one stability map: state dimension, plant steps and step-equivalents of the
/// eigenvalue solve.
fn map_work(config: &StabilityConfig, period: f64, delay: f64) -> (f64, f64) {
    let sim = sim_of(&config.setup);
    let (plant, force) = match config.setup {
        Setup::Mass(_) => (2.0, 1.0),
        Setup::Arm(_) => (4.0, 2.0),
    };
    let n = plant + force * (delay_line_len(delay, sim.timing.plant_step()) + 2.0);
    let period_steps = config.period_samples(period) as f64 * f64::from(sim.timing.substeps);
    // One period from each unit vector; the arm's fixed-point iteration repeats it a few
    // times. The eigenvalue solve (a Schur decomposition, ~25 n³ flops) counts as n³/4 plant
    // steps (~100 flops each).
    let repeats = match config.setup {
        Setup::Mass(_) => 1.0,
        Setup::Arm(_) => 4.0,
    };
    (n, repeats * n * period_steps + n.powi(3) / 4.0)
}

/// Refuses a stability grid past a limit (unless `allow`).
pub fn check_stability(config: &StabilityConfig, threads: usize, allow: bool) -> Result<()> {
    if allow {
        return Ok(());
    }
    let sim = sim_of(&config.setup);
    let mut total = 0.0;
    let mut largest = (0.0, 0.0, 0.0, 0.0); // (work, n, period, delay)
    for &p in &config.periods {
        let duties = match &config.duty {
            DutyGrid::Grid => f64::from(config.period_samples(p)) + 1.0,
            DutyGrid::List(l) => l.len() as f64,
        };
        for &d in &config.delays {
            let (n, w) = map_work(config, p, d);
            total += w * duties * config.stiffness.len() as f64;
            if w > largest.0 {
                largest = (w, n, p, d);
            }
        }
    }
    let (w, n, p, d) = largest;
    let keys = format!(
        "the largest map (grid.periods value {p} s, grid.delays value {d} s, timing.substeps = {}, timing.sample_period = {} s) has {n:.0} states and takes {} plant steps",
        sim.timing.substeps,
        sim.timing.sample_period,
        num(w)
    );
    if total > MAX_STEPS {
        bail!(
            "the stability grid would take about {} plant steps, more than the {} allowed, over {} maps: {keys}; {HINT}",
            num(total),
            num(MAX_STEPS),
            config.points()
        );
    }
    let memory = 4.0 * n * n * 8.0 * threads as f64;
    if memory > MAX_MEMORY {
        bail!(
            "the stability grid would need about {} of memory (four {n:.0} × {n:.0} matrices on each of {threads} threads), more than the {} allowed: {keys}; {HINT}",
            bytes(memory),
            bytes(MAX_MEMORY)
        );
    }
    Ok(())
}

/// The training set's length keys, as a training configuration names them.
fn set_keys(set: &TrainingSet) -> String {
    set_keys_in(set, "training_set")
}

/// As [`set_keys`], the stiffnesses and draws being `table`'s (`validation` shares the training
/// set's duration and timing).
fn set_keys_in(set: &TrainingSet, table: &str) -> String {
    let sim = set.plant.sim();
    let t = sim.timing.sample_period;
    format!(
        "{} runs ({table}: {} stiffnesses × {} steps × {} draws) of training_set.duration = {} s at the plant's timing.sample_period = {t} s and timing.substeps = {} ({} samples × {} substeps each)",
        set.runs(),
        set.stiffness.len(),
        set.steps.len(),
        set.draws,
        sim.samples as f64 * t,
        sim.timing.substeps,
        sim.samples,
        sim.timing.substeps
    )
}

/// Plant steps and memory of one evaluation of `set` (every run once).
fn set_work(set: &TrainingSet) -> (f64, f64) {
    let sim = set.plant.sim();
    (
        set.runs() as f64 * steps(sim),
        set.runs() as f64 * rows(sim),
    )
}

/// Refuses an `evaluate` of `set` with `candidates` policies per run past a limit (unless
/// `allow`).
pub fn check_evaluate(set: &TrainingSet, candidates: usize, allow: bool) -> Result<()> {
    if allow {
        return Ok(());
    }
    let (w, _) = set_work(set);
    let total = w * candidates as f64;
    if total > MAX_STEPS {
        bail!(
            "the evaluation would take {} plant steps, more than the {} allowed: {candidates} controller(s) on {}; {HINT}",
            num(total),
            num(MAX_STEPS),
            set_keys(set)
        );
    }
    Ok(())
}

/// The first stage's population (candidates per generation).
fn population(opt: &OptimizerSettings, parameters: usize) -> usize {
    match opt {
        OptimizerSettings::Ga(s) => s.population,
        OptimizerSettings::Cmaes(s) => s.lambda(parameters, 0),
    }
}

/// Refuses a training whose one generation (the unit of a checkpoint) or whose precomputed
/// training set would pass a limit (unless `allow`).
pub fn check_train(set: &TrainingSet, opt: &OptimizerSettings, allow: bool) -> Result<()> {
    if allow {
        return Ok(());
    }
    let (w, samples) = set_work(set);
    let pop = population(opt, set.plant.parameter_count());
    let generation = w * pop as f64;
    if generation > MAX_STEPS {
        bail!(
            "one generation would take {} plant steps, more than the {} allowed (a generation is the unit of a checkpoint): a population of {pop} on {}; {HINT}",
            num(generation),
            num(MAX_STEPS),
            set_keys(set)
        );
    }
    // The batched kernels keep each run's reference and command (about 40 bytes a sample).
    let memory = samples * 40.0;
    if memory > MAX_MEMORY {
        bail!(
            "the training set would need about {} of memory, more than the {} allowed: {}; {HINT}",
            bytes(memory),
            bytes(MAX_MEMORY),
            set_keys(set)
        );
    }
    Ok(())
}

/// Duties of the 0.05 grid a normalised set's cost scales are computed from.
const NORMALISING_DUTIES: f64 = 21.0;

/// Refuses the parts of a training other than its generations past a limit (unless `allow`):
/// the validation (each of `finalists` networks on every run of the validation set, once at
/// the end; its kernels' memory) and, with `normalise`, the cost scales (every fixed n of the
/// 0.05 grid on every run of the training and validation sets, before the first generation).
pub fn check_train_extras(
    set: &TrainingSet,
    validation: Option<(&TrainingSet, usize)>,
    normalise: bool,
    allow: bool,
) -> Result<()> {
    if allow {
        return Ok(());
    }
    let scales = if normalise { NORMALISING_DUTIES } else { 0.0 };
    let (w, _) = set_work(set);
    if scales * w > MAX_STEPS {
        bail!(
            "the cost scales of training_set.normalise = true would take {} plant steps, more than the {} allowed: the 21 fixed n of the 0.05 grid on {}; {HINT}",
            num(scales * w),
            num(MAX_STEPS),
            set_keys(set)
        );
    }
    if let Some((v, finalists)) = validation {
        let (wv, samples) = set_work(v);
        let total = (finalists as f64 + scales) * wv;
        if total > MAX_STEPS {
            let normalised = if normalise {
                " and the 21 fixed n of its cost scales"
            } else {
                ""
            };
            bail!(
                "the validation would take {} plant steps, more than the {} allowed: validation.finalists = {finalists} networks{normalised} on {}; {HINT}",
                num(total),
                num(MAX_STEPS),
                set_keys_in(v, "validation")
            );
        }
        let memory = samples * 40.0;
        if memory > MAX_MEMORY {
            bail!(
                "the validation set would need about {} of memory, more than the {} allowed: {}; {HINT}",
                bytes(memory),
                bytes(MAX_MEMORY),
                set_keys_in(v, "validation")
            );
        }
    }
    Ok(())
}

/// The worker threads for `--threads N`: at least 1 and at most [`max_threads`]; `None` is
/// rayon's default (one per core, or RAYON_NUM_THREADS).
pub fn threads(requested: Option<usize>) -> Result<usize> {
    match requested {
        None => Ok(0),
        Some(0) => bail!("--threads must be at least 1"),
        Some(n) if n > max_threads() => bail!(
            "--threads {n}: at most {} are allowed (4 × the {} cores this machine has, at least 16)",
            max_threads(),
            cores()
        ),
        Some(n) => Ok(n),
    }
}

/// The cores rayon would use by default.
fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
}

/// The most worker threads `--threads` accepts: 4 × the cores, at least 16.
pub fn max_threads() -> usize {
    (4 * cores()).max(16)
}
