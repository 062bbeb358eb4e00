//! `impadm` — simulate, sweep, train and analyse the adaptive hybrid impedance/admittance
//! controller. See `impadm --help`.

mod budget;
#[cfg(test)]
mod capture;
mod evaluate;
mod output;
mod reproduce;
mod simulate;
mod stability;
mod sweep;
mod trace;
mod train;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// impadm: simulate, tune and analyse the hybrid impedance/admittance controller.
///
/// The controller switches every δ = 20 ms between an impedance law and an admittance law (a stiff
/// inner position servo), with duty cycle n (the admittance share of each period). impadm
/// reproduces the experiments of the source thesis (Ott, Mukherjee & Nakamura's hybrid, made
/// adaptive with a neural network) on a 1-DOF mass and a 2-link arm. Units are SI throughout.
///
/// Output folders: a command writes its folder complete beside the target and then replaces
/// the target as a whole (printing `replaced the earlier output in DIR …`), so no file of an
/// earlier run stays beside the new ones. It replaces only an empty folder or impadm's own
/// output (marked by the file `.impadm-output`, which lists what impadm wrote); a folder with
/// anything else in it is refused, naming the entry, and left as it is. While a command runs,
/// its output is locked (`.<name>.impadm-lock` beside it): a second impadm run into the same
/// folder is refused.
///
/// Limits: before a run, simulate, sweep, stability, evaluate and train estimate their plant
/// steps (RK4 steps of h = T/substeps), their output and their memory from the resolved
/// inputs, and refuse past a limit, naming the keys and values that make the estimate: 1e10
/// plant steps per command (per generation for train), 5e6 rows of trace.csv and 1000 runs per
/// simulated scenario, 2 GiB of estimated memory. `--allow-large` lifts them. A sensor delay
/// line longer than 2^26 plant steps is always refused; `--threads` takes 1 to 4 × the cores
/// (at least 16). See docs/SCENARIO.md, "Limits".
#[derive(Parser, Debug)]
#[command(name = "impadm", version, about, long_about, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario file and write its trace, summary and error plot.
    ///
    /// Writes into DIR (default `results/<scenario name>`): `scenario.resolved.toml` (every value
    /// used, loadable again), `trace.csv` (one row per run and controller sample), `summary.json`
    /// (cost J = ½∫(x − x_r)² dt per run, or null if the run diverged) and `error.png` /
    /// `error.svg` (the deviation from the ideal trajectory, all runs overlaid). DIR is replaced
    /// as a whole when the output is complete (see `impadm --help`).
    Simulate(simulate::Args),
    /// Run a scenario over a grid of key values, in parallel; find the optimal fixed n.
    ///
    /// Every grid point sets the grid keys (as --set would) and runs all the scenario's runs; its
    /// cost is the sum of their J = ½∫(x − x_r)² dt, or inf if any run diverged. Writes into DIR
    /// (default `results/<scenario stem>`): `points.csv` (one row per point: the grid values,
    /// `cost`, `stable`, `cost_<run>` per run), `summary.json` (grid, counts, threads, times,
    /// version) and, for a grid of exactly environment.stiffness × controller.duty, `optimal.csv`
    /// (`stiffness,duty,cost`: the least-cost duty per stiffness, the smaller on a tie; usable as
    /// `[controller] map = "optimal.csv"`), `cost_map.png/.svg` (J over k_e and n, thesis fig 4.7)
    /// and `optimal_duty.png/.svg` (fig 5.8). Results are identical for any thread count.
    ///
    /// Example (thesis §4.3): impadm sweep scenarios/sweep_mass_steps.toml
    /// --grid environment.stiffness=10:3210:10 --grid controller.duty=0:1:0.05
    Sweep(sweep::Args),
    /// Reproduce every experiment of the thesis into an HTML report (`DIR/index.html`).
    ///
    /// Runs the thesis's experiments (docs/MODEL.md §15) for both plants with the shipped scenario
    /// files and trained weights, and writes one section per thesis figure group: plots, cost
    /// tables, the thesis's stated outcome next to what we measured, and whether each claim holds.
    /// The page needs no network; its figures are the SVG files in the report folder, referenced
    /// relatively, so keep or copy the folder whole. `--traces` also keeps every scenario's
    /// per-sample trace (gzip-compressed).
    Reproduce(reproduce::Args),
    /// Map the spectral radius ρ of the closed loop over stiffness, duty, period and delay.
    ///
    /// With friction and noise off, a constant stiffness k_e and a fixed duty n, the closed loop
    /// over one switching period δ is a map of its complete state (plant, force-sensor delay
    /// line, admittance model); ρ < 1 is stable, and a deviation decays like ρ per period. For
    /// the mass the map is exact (built from the simulator's own step); for the arm it is
    /// linearised about its periodic steady state with the command at the contact point.
    /// Writes into DIR (default `results/<config stem>`): `rho.csv` (columns
    /// `period,delay,stiffness,duty,rho`, SI units, then extras: the thesis's eq 4.6 for the
    /// mass, the linearisation point for the arm), `summary.json` (per δ and T_d: the largest
    /// stable n per stiffness, the first unstable stiffness per n), `stability.resolved.toml`,
    /// a heat map of ρ over (k_e, n) with the ρ = 1 contour per δ and T_d
    /// (`rho_period<δ>ms_delay<T_d>ms.png/.svg`) and `max_stable_duty.png/.svg`. DIR is
    /// replaced as a whole when the output is complete (see `impadm --help`).
    Stability(stability::Args),
    /// Train the neural duty-cycle policy (GA with MATLAB `ga` semantics, or CMA-ES).
    ///
    /// Writes into DIR (default `results/train/<config stem>`): `config.resolved.toml`, `log.csv`
    /// (one row per generation: best, mean and median F, evaluations, step, elapsed time),
    /// `checkpoint.json` (replaced atomically every generation), and at the end `weights.json`
    /// (with provenance), `evaluation.json` and `convergence.png`/`.svg`. Ctrl-C or a kill
    /// loses at most the generation in progress: `--resume DIR` continues to the result an
    /// uninterrupted run gives. A new training replaces DIR as a whole at its start (see
    /// `impadm --help`; a folder holding a checkpoint is refused), and DIR stays locked until
    /// the training ends, so a second training or `--resume` into it is refused meanwhile. See
    /// docs/TRAINING.md and the presets in configs/.
    ///
    /// The fitness kernels use AVX-512 where the CPU has it, with the same results as the
    /// portable code; `IMPADM_SIMD=portable` (or `avx512`, default `auto`) forces a path.
    Train(train::Args),
    /// Evaluate a policy on a training set: F = max(R_fwd, R_bwd) and every run's cost.
    ///
    /// POLICY is a weights file, a duty map CSV (`stiffness,duty`), `impedance` or
    /// `admittance`; or use `--duty N`, or `--sweep` for every fixed n on the 0.05 grid with the
    /// per-stiffness optimum. Prints a table and writes a JSON report.
    Evaluate(evaluate::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Stability(args) => stability::run(&args),
        Command::Train(args) => train::run_cli(&args),
        Command::Evaluate(args) => evaluate::run_evaluate(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
