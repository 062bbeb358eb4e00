//! `impadm` — simulate, sweep, train and analyse the adaptive hybrid impedance/admittance
//! controller. See `impadm --help`.

mod evaluate;
mod output;
mod simulate;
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
    /// `error.svg` (the deviation from the ideal trajectory, all runs overlaid). Output is staged
    /// and moved into DIR only when complete.
    Simulate(simulate::Args),
    /// Train the neural duty-cycle policy (GA with MATLAB `ga` semantics, or CMA-ES).
    ///
    /// Writes into DIR (default `results/train/<config stem>`): `config.resolved.toml`, `log.csv`
    /// (one row per generation: best, mean and median F, evaluations, step, elapsed time),
    /// `checkpoint.json` (replaced atomically every generation), and at the end `weights.json`
    /// (with provenance), `evaluation.json` and `convergence.png`/`.svg`. Ctrl-C or a kill
    /// loses at most the generation in progress: `--resume DIR` continues to the result an
    /// uninterrupted run gives. See docs/TRAINING.md and the presets in configs/.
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
        Command::Train(args) => train::run_train(&args),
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
