//! `impadm simulate`: run a scenario's runs and write trace, summary and plots.

use crate::output::Staging;
use crate::trace::{MassRecorder, Trace};
use anyhow::{Context, Result, bail};
use impadm::control::ControllerKind;
use impadm::sim::Outcome;
use impadm_plot::{Figure, Panel, Series, save_figure};
use impadm_scenario::{Override, RunDoc, Scenario, Setup, load_str};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `impadm simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario files (TOML; see docs/SCENARIO.md). With several, each writes into its own
    /// subfolder `<DIR>/<file stem>`.
    #[arg(required = true, value_name = "SCENARIO")]
    pub scenarios: Vec<PathBuf>,
    /// Output folder [default: results/<file stem>, or results/ with several scenarios].
    #[arg(long, short, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a scenario key for every run, e.g. `--set controller.duty=0.6`; or for one run,
    /// `--set runs.<name or index>.sensor.delay=0.003`. Repeatable; applied in order.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print nothing but errors.
    #[arg(long, short)]
    pub quiet: bool,
}

/// One run's result.
pub struct RunResult {
    pub name: String,
    pub controller: ControllerKind,
    pub outcome: Outcome,
    pub trace: Trace,
}

/// Reads and resolves a scenario file with overrides.
pub fn load_scenario(path: &Path, sets: &[String]) -> Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario {}", path.display()))?;
    let overrides = sets
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    load_str(&text, &overrides).with_context(|| format!("in scenario {}", path.display()))
}

/// Runs every run of `scenario`, recording traces.
pub fn run_all(scenario: &Scenario) -> Result<Vec<RunResult>> {
    scenario
        .runs
        .iter()
        .map(|run| {
            let Setup::Mass(setup) = &run.setup;
            let mut rec = MassRecorder::new(setup.sim.samples);
            let outcome = setup
                .run_observed(run.controller, &mut rec)
                .with_context(|| format!("run \"{}\"", run.name))?;
            Ok(RunResult {
                name: run.name.clone(),
                controller: run.controller,
                outcome,
                trace: rec.0,
            })
        })
        .collect()
}

pub fn run(args: &Args) -> Result<()> {
    // Load every scenario first, so a bad file fails before anything is written.
    let scenarios = args
        .scenarios
        .iter()
        .map(|p| load_scenario(p, &args.set))
        .collect::<Result<Vec<_>>>()?;
    let several = args.scenarios.len() > 1;
    for (path, scenario) in args.scenarios.iter().zip(&scenarios) {
        let stem = path
            .file_stem()
            .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
        let out = match (&args.out, several) {
            (Some(dir), false) => dir.clone(),
            (Some(dir), true) => dir.join(&stem),
            (None, _) => PathBuf::from("results").join(&stem),
        };
        let results = run_all(scenario)?;
        let title = scenario.title.clone().unwrap_or(stem);
        let staging = Staging::new(&out)?;
        write_outputs(&staging, path, scenario, &results, &title)?;
        let dir = staging.commit()?;
        if !args.quiet {
            print_table(&title, &results);
            println!("wrote {}\n", dir.display());
        }
    }
    Ok(())
}

/// Writes the resolved scenario, the trace, the summary and the error plot into `staging`.
pub fn write_outputs(
    staging: &Staging,
    source: &Path,
    scenario: &Scenario,
    results: &[RunResult],
    title: &str,
) -> Result<()> {
    staging.write("scenario.resolved.toml", resolved_toml(source, scenario)?)?;
    write_trace_csv(&staging.path("trace.csv"), results)?;
    let summary = Summary::new(source, title, results);
    staging.write(
        "summary.json",
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    let fig = error_figure(title, results);
    save_figure(&fig, &staging.path("error.png"), &staging.path("error.svg"))?;
    Ok(())
}

#[derive(Serialize)]
struct Resolved<'a> {
    runs: Vec<&'a RunDoc>,
}

fn resolved_toml(source: &Path, scenario: &Scenario) -> Result<String> {
    let body = toml::to_string(&Resolved {
        runs: scenario.runs.iter().map(|r| &r.resolved).collect(),
    })?;
    Ok(format!(
        "# Resolved by impadm {} from {}: every value each run used.\n# Load it again with `impadm simulate` to repeat the runs.\n\n{body}",
        env!("CARGO_PKG_VERSION"),
        source.display()
    ))
}

fn write_trace_csv(path: &Path, results: &[RunResult]) -> Result<()> {
    let mut w =
        csv::Writer::from_path(path).with_context(|| format!("cannot write {}", path.display()))?;
    let Some(first) = results.first() else {
        bail!("the scenario has no runs")
    };
    let mut header = vec!["run"];
    header.extend(first.trace.names.iter().copied());
    w.write_record(&header)?;
    for r in results {
        for row in &r.trace.rows {
            let mut rec = vec![r.name.clone()];
            rec.extend(row.iter().map(|v| format!("{v:e}")));
            w.write_record(&rec)?;
        }
    }
    w.flush()?;
    Ok(())
}

#[derive(Serialize)]
struct Summary {
    impadm_version: &'static str,
    scenario: String,
    title: String,
    runs: Vec<RunSummary>,
}

#[derive(Serialize)]
struct RunSummary {
    name: String,
    controller: &'static str,
    duty: Option<f64>,
    /// J = ½∫(x − x_r)² dt (m² s); null if the run did not finish.
    cost: Option<f64>,
    stable: bool,
    failure: Option<String>,
    failure_time: Option<f64>,
    max_abs_error: f64,
    final_error: f64,
    samples: usize,
}

impl Summary {
    fn new(source: &Path, title: &str, results: &[RunResult]) -> Self {
        let runs = results
            .iter()
            .map(|r| {
                let (controller, duty) = match r.controller {
                    ControllerKind::Impedance => ("impedance", None),
                    ControllerKind::Admittance => ("admittance", None),
                    ControllerKind::Hybrid { duty } => ("hybrid", Some(duty)),
                };
                let o = &r.outcome;
                RunSummary {
                    name: r.name.clone(),
                    controller,
                    duty,
                    cost: o.cost,
                    stable: o.stable(),
                    failure: o.fault.map(|f| f.to_string()),
                    failure_time: o.fault.map(|f| match f {
                        impadm::Fault::Diverged { time, .. }
                        | impadm::Fault::Control { time, .. } => time,
                    }),
                    max_abs_error: o.max_abs_error,
                    final_error: o.final_error,
                    samples: o.samples,
                }
            })
            .collect();
        Self {
            impadm_version: env!("CARGO_PKG_VERSION"),
            scenario: source.display().to_string(),
            title: title.to_string(),
            runs,
        }
    }
}

/// The error response `x − x_r` of every run (thesis figs 2.9–2.11), with positions below.
pub fn error_figure(title: &str, results: &[RunResult]) -> Figure {
    let stable_max = results
        .iter()
        .filter(|r| r.outcome.stable())
        .flat_map(|r| r.trace.column("error"))
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let limit = if stable_max > 0.0 {
        1.15 * stable_max
    } else {
        f64::INFINITY
    };
    let mut err = Panel {
        y_label: "x − x_r (m)".into(),
        ..Panel::default()
    };
    let mut pos = Panel {
        y_label: "x (m)".into(),
        ..Panel::default()
    };
    for r in results {
        let t = r.trace.column("t");
        let e = r.trace.column("error");
        // An unstable run is drawn until it leaves the stable runs' range.
        let n = if r.outcome.stable() {
            e.len()
        } else {
            e.iter().position(|v| v.abs() > limit).unwrap_or(e.len())
        };
        let label = match r.outcome.stable() {
            true => r.name.clone(),
            false => format!("{} (unstable)", r.name),
        };
        err.series
            .push(Series::new(label.clone(), t[..n].to_vec(), e[..n].to_vec()));
        pos.series.push(Series::new(
            label,
            t[..n].to_vec(),
            r.trace.column("x")[..n].to_vec(),
        ));
    }
    if let Some(first) = results.first() {
        let mut reference = Series::new(
            "reference x_r",
            first.trace.column("t"),
            first.trace.column("x_ref"),
        );
        reference.dashed = true;
        pos.series.push(reference);
    }
    Figure {
        title: title.to_string(),
        x_label: "t (s)".into(),
        panels: vec![err, pos],
        size: None,
    }
}

fn print_table(title: &str, results: &[RunResult]) {
    println!("{title}");
    println!(
        "  {:<28} {:>14} {:>8} {:>14}",
        "run", "J (m² s)", "stable", "max |x−x_r| (m)"
    );
    for r in results {
        let cost = r
            .outcome
            .cost
            .map_or_else(|| "—".to_string(), |c| format!("{c:.4e}"));
        let stable = if r.outcome.stable() { "yes" } else { "NO" };
        println!(
            "  {:<28} {:>14} {:>8} {:>14.4e}",
            r.name, cost, stable, r.outcome.max_abs_error
        );
        if let Some(f) = r.outcome.fault {
            println!("  {:<28} {f}", "");
        }
    }
}
