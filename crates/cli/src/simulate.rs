//! `impadm simulate`: run a scenario's runs and write trace, summary and plots.

use crate::output::Staging;
use crate::trace::{ARM_COLUMNS, ArmRecorder, MASS_COLUMNS, MassRecorder, Sink, Trace, TraceCsv};
use anyhow::{Context, Result, bail};
use impadm::control::ControllerSpec;
use impadm::policy::Policy;
use impadm::sim::Outcome;
use impadm_plot::{Figure, Panel, Series, save_figure};
use impadm_scenario::{Override, PlantKind, RunDoc, Scenario, Setup, load_file};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `impadm simulate`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario files (TOML; see docs/SCENARIO.md). With several, each writes into its own
    /// subfolder `<DIR>/<file stem>`; two files with the same stem are refused.
    #[arg(required = true, value_name = "SCENARIO")]
    pub scenarios: Vec<PathBuf>,
    /// Output folder [default: results/<file stem>, or results/ with several scenarios].
    #[arg(long, short, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a scenario key for every run, e.g. `--set controller.duty=0.6`; or for one run,
    /// `--set runs.<name or index>.sensor.delay=0.003`. Repeatable; applied in order.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Print nothing but errors (no progress bar, no table).
    #[arg(long, short)]
    pub quiet: bool,
    /// Run even past the limits on trace rows, plant steps, runs and memory (docs/SCENARIO.md,
    /// "Limits"): at most 5e6 rows of trace.csv, 1e10 plant steps and 1000 runs per scenario,
    /// 2 GiB of estimated memory.
    #[arg(long)]
    pub allow_large: bool,
}

/// One run's result.
pub struct RunResult {
    pub name: String,
    pub controller: ControllerSpec,
    pub outcome: Outcome,
    pub trace: Trace,
    /// What the safety layer did, for a run with `[safety]` guards on.
    pub safety: Option<impadm::safety::GuardRecord>,
}

/// Reads and resolves a scenario file with overrides.
pub fn load_scenario(path: &Path, sets: &[String]) -> Result<Scenario> {
    let overrides = sets
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    if !path.is_file() {
        bail!("cannot read scenario {}: no such file", path.display());
    }
    load_file(path, &overrides).with_context(|| format!("in scenario {}", path.display()))
}

/// Runs every run of `scenario`, streaming every sample to `trace_csv` (if given) and keeping
/// each run's plot copy (at most [`PLOT_ROWS`](crate::budget::PLOT_ROWS) rows); `bar` counts the
/// samples.
pub fn run_all(
    scenario: &Scenario,
    trace_csv: Option<&Path>,
    bar: &ProgressBar,
) -> Result<Vec<RunResult>> {
    if scenario.runs.is_empty() {
        bail!("the scenario has no runs")
    }
    let mut csv = trace_csv.map(TraceCsv::create).transpose()?;
    let mut results = Vec::with_capacity(scenario.runs.len());
    for run in &scenario.runs {
        let ctx = || format!("run \"{}\"", run.name);
        bar.set_message(run.name.clone());
        let (outcome, safety, trace) = match &run.setup {
            Setup::Mass(setup) => {
                let sink = Sink::new(
                    &MASS_COLUMNS,
                    setup.sim.samples,
                    &run.name,
                    csv.as_mut(),
                    bar,
                )?;
                let mut rec = MassRecorder(sink);
                let (outcome, safety) = setup
                    .run_spec_record(&run.controller, &mut rec)
                    .with_context(ctx)?;
                (outcome, safety, rec.0.finish()?)
            }
            Setup::Arm(setup) => {
                let sink = Sink::new(
                    &ARM_COLUMNS,
                    setup.sim.samples,
                    &run.name,
                    csv.as_mut(),
                    bar,
                )?;
                let mut rec = ArmRecorder::new(setup, sink);
                let (outcome, safety) = setup
                    .run_spec_record(&run.controller, &mut rec)
                    .with_context(ctx)?;
                (outcome, safety, rec.sink.finish()?)
            }
        };
        results.push(RunResult {
            name: run.name.clone(),
            controller: run.controller.clone(),
            outcome,
            trace,
            safety,
        });
    }
    if let Some(c) = csv {
        c.finish()?;
    }
    Ok(results)
}

/// A progress bar over `samples` samples on stderr (hidden with `quiet`, and by indicatif when
/// stderr is not a terminal).
pub fn progress(quiet: bool, samples: f64) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    ProgressBar::new(samples as u64).with_style(
        ProgressStyle::with_template(
            "{elapsed_precise} {wide_bar} {human_pos}/{human_len} samples, {msg}, ETA {eta}",
        )
        .expect("a valid template"),
    )
}

pub fn run(args: &Args) -> Result<()> {
    // Load every scenario first, so a bad file fails before anything is written.
    let scenarios = args
        .scenarios
        .iter()
        .map(|p| load_scenario(p, &args.set))
        .collect::<Result<Vec<_>>>()?;
    // The work and memory of each are estimated, and refused past the limits, before anything
    // is written.
    let estimates = args
        .scenarios
        .iter()
        .zip(&scenarios)
        .map(|(p, s)| {
            crate::budget::check_simulate(s, args.allow_large)
                .with_context(|| format!("in scenario {}", p.display()))
        })
        .collect::<Result<Vec<_>>>()?;
    for (path, s) in args.scenarios.iter().zip(&scenarios) {
        for w in &s.warnings {
            eprintln!("warning: in scenario {}: {w}", path.display());
        }
    }
    let outs = output_folders(&args.scenarios, args.out.as_deref())?;
    // Every output folder is locked and checked (absent, empty or impadm's) before anything
    // runs.
    let stagings = outs
        .iter()
        .map(|out| Staging::new(out, "simulate"))
        .collect::<Result<Vec<_>>>()?;
    for (((path, scenario), staging), estimate) in args
        .scenarios
        .iter()
        .zip(&scenarios)
        .zip(stagings)
        .zip(&estimates)
    {
        std::fs::create_dir_all(staging.dir())
            .with_context(|| format!("cannot create {}", staging.dir().display()))?;
        let bar = progress(args.quiet, estimate.rows);
        let results = run_all(scenario, Some(&staging.dir().join("trace.csv")), &bar)?;
        bar.finish_and_clear();
        let title = scenario.title.clone().unwrap_or_else(|| stem(path));
        write_outputs(staging.dir(), path, scenario, &results, &title)?;
        let done = staging.commit()?;
        if !args.quiet {
            print_table(&title, &results);
            done.announce();
            println!("wrote {}\n", done.dir.display());
        }
    }
    Ok(())
}

/// A scenario file's stem, which names its output folder.
fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned())
}

/// The output folder of each scenario: `out` for one, `<out>/<file stem>` for several, or
/// `results/<file stem>`. Two scenarios that would write into the same folder (`a/x.toml` and
/// `b/x.toml`) are refused, naming both, before anything runs.
fn output_folders(scenarios: &[PathBuf], out: Option<&Path>) -> Result<Vec<PathBuf>> {
    let several = scenarios.len() > 1;
    let outs: Vec<PathBuf> = scenarios
        .iter()
        .map(|path| match (out, several) {
            (Some(dir), false) => dir.to_path_buf(),
            (Some(dir), true) => dir.join(stem(path)),
            (None, _) => PathBuf::from("results").join(stem(path)),
        })
        .collect();
    let keys: Vec<PathBuf> = outs.iter().map(|o| crate::output::target_key(o)).collect();
    for (j, key) in keys.iter().enumerate() {
        if let Some(i) = keys[..j].iter().position(|k| k == key) {
            bail!(
                "scenarios {} and {} would both write into {}: give the files different names, or simulate them one at a time with --out",
                scenarios[i].display(),
                scenarios[j].display(),
                outs[j].display()
            );
        }
    }
    Ok(outs)
}

/// Writes the resolved scenario, the summary and the plots into the folder `dir` (the trace is
/// written by [`run_all`]).
pub fn write_outputs(
    dir: &Path,
    source: &Path,
    scenario: &Scenario,
    results: &[RunResult],
    title: &str,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let write = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).with_context(|| format!("cannot write {}", p.display()))
    };
    write("scenario.resolved.toml", resolved_toml(source, scenario)?)?;
    let summary = Summary::new(source, title, scenario, results);
    write(
        "summary.json",
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    let mut fig = error_figure(title, results);
    if let Some(panel) = stiffness_panel(scenario, results) {
        fig.panels.push(panel);
    }
    save_figure(&fig, &dir.join("error.png"), &dir.join("error.svg"))?;
    if scenario
        .runs
        .first()
        .is_some_and(|r| r.resolved.plant == PlantKind::Arm)
    {
        let fig = joints_figure(title, results);
        save_figure(&fig, &dir.join("joints.png"), &dir.join("joints.svg"))?;
    }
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
    policy: Option<&'static str>,
    /// The fixed duty the run holds: `controller.duty` rounded to the switching period's
    /// `1/P` grid (with `controller.period = T`, `P = 1`, so any duty above ½ runs as 1).
    duty: Option<f64>,
    /// `controller.duty` as written, where it differs from the duty the run holds.
    #[serde(skip_serializing_if = "Option::is_none")]
    requested_duty: Option<f64>,
    /// Admittance samples per switching period at that duty, of `P`.
    #[serde(skip_serializing_if = "Option::is_none")]
    duty_samples: Option<[u32; 2]>,
    /// J = ½∫(x − x_r)² dt (m² s); null if the run did not finish.
    cost: Option<f64>,
    /// Finished inside the divergence bound (it may still oscillate or grow: see `label`).
    stable: bool,
    /// converged, oscillating, diverging (from the error envelope), diverged or failed.
    label: &'static str,
    /// Half the peak-to-peak of x − x_r in the last of the envelope's windows (m).
    envelope_amplitude: f64,
    /// The envelope's fitted growth rate over the second half of the run (1/s).
    envelope_growth_rate: f64,
    failure: Option<String>,
    failure_time: Option<f64>,
    max_abs_error: f64,
    final_error: f64,
    samples: usize,
    /// What the safety layer did (runs with `[safety]` guards on only).
    #[serde(skip_serializing_if = "Option::is_none")]
    safety: Option<SafetySummary>,
}

/// The safety layer's record of a run (MODEL §17).
#[derive(serde::Serialize)]
struct SafetySummary {
    /// Faults latched.
    faults: u64,
    /// Faults cleared (by `recover_after`).
    recoveries: u64,
    /// Samples commanded by the fallback.
    fallback_samples: u64,
    /// Samples whose effort was saturated.
    saturated_samples: u64,
    /// Samples whose set-point was rate-limited.
    rate_limited_samples: u64,
    /// The most recent fault: `kind`, `time` (s) and, for a stale force, its `age` (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    last_fault: Option<FaultSummary>,
}

#[derive(serde::Serialize)]
struct FaultSummary {
    kind: &'static str,
    time: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    age: Option<f64>,
}

impl SafetySummary {
    fn of(r: &impadm::safety::GuardRecord) -> Self {
        let a = r.activity;
        Self {
            faults: a.faults,
            recoveries: a.recoveries,
            fallback_samples: a.fallback,
            saturated_samples: a.saturated,
            rate_limited_samples: a.rate_limited,
            last_fault: r.last_fault.map(|f| FaultSummary {
                kind: f.kind.name(),
                time: f.time,
                age: match f.kind {
                    impadm::safety::FaultKind::Stale(a) => Some(a),
                    _ => None,
                },
            }),
        }
    }
}

/// `(controller, policy, fixed duty)` of a spec, as the summary names them.
pub fn spec_names(spec: &ControllerSpec) -> (&'static str, Option<&'static str>, Option<f64>) {
    match spec {
        ControllerSpec::Impedance => ("impedance", None, None),
        ControllerSpec::Admittance => ("admittance", None, None),
        ControllerSpec::Hybrid(Policy::Fixed(d)) => ("hybrid", Some("fixed"), Some(d.0)),
        ControllerSpec::Hybrid(Policy::Map(_)) => ("hybrid", Some("map"), None),
        ControllerSpec::Hybrid(Policy::Neural(_)) => ("hybrid", Some("neural"), None),
        ControllerSpec::Hybrid(Policy::Estimated(_)) => ("hybrid", Some("estimated"), None),
        ControllerSpec::Hybrid(Policy::Supervised(_)) => {
            // The cap moves the duty: no fixed duty to report, whatever the inner policy.
            ("hybrid", Some("supervised"), None)
        }
    }
}

impl Summary {
    fn new(source: &Path, title: &str, scenario: &Scenario, results: &[RunResult]) -> Self {
        let runs = results
            .iter()
            .zip(&scenario.runs)
            .map(|(r, run)| {
                let (controller, policy, requested) = spec_names(&r.controller);
                let p = match &run.setup {
                    Setup::Mass(s) => s.sim.timing.period_samples,
                    Setup::Arm(s) => s.sim.timing.period_samples,
                };
                let held = requested.map(|n| impadm::policy::quantize(n, p));
                let duty = held.map(|a| f64::from(a) / f64::from(p));
                #[allow(clippy::float_cmp)] // the same number, exactly
                let requested_duty = requested.filter(|&n| Some(n) != duty);
                let o = &r.outcome;
                RunSummary {
                    name: r.name.clone(),
                    controller,
                    policy,
                    duty,
                    requested_duty,
                    duty_samples: held.map(|a| [a, p]),
                    cost: o.cost,
                    stable: o.stable(),
                    label: o.label.as_str(),
                    envelope_amplitude: o.envelope.amplitude,
                    envelope_growth_rate: o.envelope.growth_rate,
                    failure: o.fault.map(|f| f.to_string()),
                    failure_time: o.fault.map(|f| f.time()),
                    max_abs_error: o.max_abs_error,
                    final_error: o.final_error,
                    samples: o.samples,
                    safety: r.safety.as_ref().map(SafetySummary::of),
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

/// The largest |error| of the stable runs, widened: unstable runs are drawn only inside it.
fn stable_limit(results: &[RunResult]) -> f64 {
    let m = results
        .iter()
        .filter(|r| r.outcome.stable())
        .flat_map(|r| r.trace.column("error"))
        .fold(0.0f64, |m, v| m.max(v.abs()));
    if m > 0.0 { 1.15 * m } else { f64::INFINITY }
}

/// The label of a run in a legend.
fn legend(r: &RunResult) -> String {
    if r.outcome.stable() {
        r.name.clone()
    } else {
        format!("{} (unstable)", r.name)
    }
}

/// One panel with column `name` (times `scale`) of every run that has it; an unstable run is cut
/// where its error leaves `limit`.
fn per_run_panel(
    results: &[RunResult],
    name: &str,
    y_label: &str,
    scale: f64,
    limit: f64,
) -> Panel {
    let mut panel = Panel {
        y_label: y_label.into(),
        ..Panel::default()
    };
    for (index, r) in results.iter().enumerate() {
        let y = r.trace.column(name);
        if y.is_empty() {
            continue;
        }
        let e = r.trace.column("error");
        let n = if r.outcome.stable() {
            y.len()
        } else {
            e.iter().position(|v| v.abs() > limit).unwrap_or(y.len())
        };
        let t = r.trace.column("t");
        let mut series = Series::new(
            legend(r),
            t[..n].to_vec(),
            y[..n].iter().map(|v| v * scale).collect(),
        );
        series.color = Some(index);
        panel.series.push(series);
    }
    panel
}

/// The error response `x − x_r` of every run (thesis figs 2.9–2.11, 3.2–3.4), positions below, the
/// arm's tangential error and any time-varying duty.
pub fn error_figure(title: &str, results: &[RunResult]) -> Figure {
    let limit = stable_limit(results);
    let err = per_run_panel(results, "error", "x − x_r (m)", 1.0, limit);
    let mut pos = per_run_panel(results, "x", "x (m)", 1.0, limit);
    if let Some(first) = results.first() {
        let mut reference = Series::new(
            "reference x_r",
            first.trace.column("t"),
            first.trace.column("x_ref"),
        );
        reference.dashed = true;
        reference.color = Some(6); // black
        pos.series.push(reference);
    }
    let mut panels = vec![err, pos];
    let tangential = per_run_panel(results, "tangential_error", "t̂·(p − p_0) (m)", 1.0, limit);
    if !tangential.series.is_empty() {
        panels.push(tangential);
    }
    let varies = |y: &[f64]| y.windows(2).any(|w| (w[0] - w[1]).abs() > 1e-12);
    let mut duty = per_run_panel(results, "duty", "duty n", 1.0, f64::INFINITY);
    duty.series.retain(|s| varies(&s.y));
    if !duty.series.is_empty() {
        duty.y_range = Some((-0.05, 1.05));
        panels.push(duty);
    }
    Figure {
        title: title.to_string(),
        x_label: "t (s)".into(),
        panels,
        size: None,
    }
}

/// The environment's stiffness `k_e(t)` over the first run's samples, when it varies (issue 14:
/// the time-varying figures 6.10–6.15 did not show it); one curve per distinct profile.
pub fn stiffness_panel(scenario: &Scenario, results: &[RunResult]) -> Option<Panel> {
    let t = results.first()?.trace.column("t");
    let mut panel = Panel {
        y_label: "k_e (N/m)".into(),
        ..Panel::default()
    };
    let mut seen: Vec<&impadm::profile::Stiffness> = Vec::new();
    for run in &scenario.runs {
        let k = match &run.setup {
            Setup::Mass(s) => &s.stiffness,
            Setup::Arm(s) => &s.stiffness,
        };
        if k.constant().is_some() || seen.contains(&k) {
            continue;
        }
        seen.push(k);
        let label = if seen.len() == 1 {
            "k_e(t)".to_string()
        } else {
            format!("k_e(t) of {}", run.name)
        };
        let mut series = Series::new(label, t.clone(), t.iter().map(|&t| k.at(t)).collect());
        series.color = Some([6, 8, 9, 10][(seen.len() - 1).min(3)]); // black first
        panel.series.push(series);
    }
    (!panel.series.is_empty()).then_some(panel)
}

/// The arm's joint angles in degrees (thesis fig 6.9).
pub fn joints_figure(title: &str, results: &[RunResult]) -> Figure {
    let deg = 180.0 / std::f64::consts::PI;
    Figure {
        title: format!("{title} — joint angles"),
        x_label: "t (s)".into(),
        panels: vec![
            per_run_panel(results, "q1", "q1 (deg)", deg, f64::INFINITY),
            per_run_panel(results, "q2", "q2 (deg)", deg, f64::INFINITY),
        ],
        size: None,
    }
}

fn print_table(title: &str, results: &[RunResult]) {
    println!("{title}");
    println!(
        "  {:<28} {:>12} {:>8} {:>12} {:>16}",
        "run", "J (m^2 s)", "stable", "label", "max |x-x_r| (m)"
    );
    for r in results {
        let cost = r
            .outcome
            .cost
            .map_or_else(|| "—".to_string(), |c| format!("{c:.4e}"));
        let stable = if r.outcome.stable() { "yes" } else { "NO" };
        println!(
            "  {:<28} {:>12} {:>8} {:>12} {:>16.4e}",
            r.name, cost, stable, r.outcome.label, r.outcome.max_abs_error
        );
        if let Some(f) = r.outcome.fault {
            println!("  {:<28} {f}", "");
        }
        if let Some(g) = &r.safety {
            let a = g.activity;
            let last = g.last_fault.map_or(String::new(), |f| {
                format!(" (last: {} at {:.4} s)", f.kind.name(), f.time)
            });
            println!(
                "  {:<28} safety layer: {} fault(s){last}, {} recovered, {} fallback, {} saturated, {} rate-limited samples",
                "", a.faults, a.recoveries, a.fallback, a.saturated, a.rate_limited
            );
        }
    }
}
