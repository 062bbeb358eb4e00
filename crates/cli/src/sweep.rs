//! `impadm sweep`: a scenario over a grid of key values, in parallel; the cost of every point and,
//! for a stiffness × duty grid, the optimal fixed duty per stiffness (thesis §4.3).

mod optimal;

use crate::output::Staging;
use anyhow::{Context, Result, anyhow, bail};
use impadm_scenario::sweep::{
    Axis, Engine, Grid, Optimum, PointRow, Summary, Timing, check_duty_axis, points_csv, run_names,
    run_points, stiffness_duty_rows,
};
use impadm_scenario::{Override, Scenario, load_str_at};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `impadm sweep`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scenario file (TOML; see docs/SCENARIO.md). Every grid point runs all its runs; the
    /// point's cost is the sum of their J.
    #[arg(value_name = "SCENARIO")]
    pub scenario: PathBuf,
    /// A grid axis: `KEY=START:STOP:STEP` (inclusive, e.g. `controller.duty=0:1:0.05` is 21
    /// values) or a list `KEY=v1,v2,…` of numbers or words (e.g.
    /// `controller.kind=impedance,admittance`). KEY is any scenario key, as for --set
    /// (`runs.<name>.KEY` for one run). Repeatable; the grid is the product of the axes, the
    /// first varying slowest.
    #[arg(long = "grid", value_name = "KEY=START:STOP:STEP", required = true)]
    pub grid: Vec<String>,
    /// Output folder [default: results/<file stem>].
    #[arg(long, short, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Override a scenario key at every point, e.g. `--set sensor.noise=0` (as for simulate; it
    /// must not name a grid key). Repeatable; applied in order, before the grid's values.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads [default: all cores, or RAYON_NUM_THREADS]. Results do not depend on it.
    #[arg(long, short = 'j', value_name = "N")]
    pub threads: Option<usize>,
    /// Print nothing but errors (no progress bar, no table).
    #[arg(long, short)]
    pub quiet: bool,
    /// Run even past the limits of 1e10 plant steps and 2 GiB of estimated memory
    /// (docs/SCENARIO.md, "Limits").
    #[arg(long)]
    pub allow_large: bool,
    /// Simulate every run on the scalar simulator, one run at a time (the reference), instead
    /// of the default: the lane kernels for every point whose runs they reproduce (a fixed
    /// duty, pure impedance or admittance, or a network, on the bilateral spring at a constant
    /// stiffness, without safety guards, sensor glitches, the averaged hybrid or the reset at
    /// n = 1), the scalar simulator for the others. The files are the same either way but for
    /// the costs' last digits (about 1e-12 relative; docs/SWEEP.md).
    #[arg(long)]
    pub scalar: bool,
}

pub fn run(args: &Args) -> Result<()> {
    run_counted(args, None)
}

/// As [`run`], counting the grid points on `counter` (`impadm reproduce`'s sub-task line)
/// instead of a bar of its own.
pub fn run_counted(args: &Args, counter: Option<&ProgressBar>) -> Result<()> {
    let started = Instant::now();
    // Everything is checked before anything runs or is written.
    let axes = args
        .grid
        .iter()
        .map(|g| Axis::parse(g))
        .collect::<Result<Vec<_>>>()?;
    let grid = Grid::new(axes)?;
    let sets = args
        .set
        .iter()
        .map(|s| Override::parse(s))
        .collect::<Result<Vec<_>, _>>()?;
    for s in &sets {
        if let Some(a) = grid.axes.iter().find(|a| a.same_key(s)) {
            bail!("--set {}: the key is swept by --grid {}", s.arg, a.arg);
        }
    }
    let threads = crate::budget::threads(args.threads)?;
    let path = &args.scenario;
    if !path.is_file() {
        bail!("cannot read scenario {}: no such file", path.display());
    }
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read scenario {}", path.display()))?;
    let base = path.parent().unwrap_or(Path::new("."));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .context("cannot start the worker threads")?;
    let threads = pool.current_num_threads();

    // Resolve every point; the first bad one (in grid order) is reported.
    let resolved: Vec<Result<Scenario, _>> = pool.install(|| {
        (0..grid.len())
            .into_par_iter()
            .map(|i| {
                let mut o = sets.clone();
                o.extend(grid.overrides(i));
                load_str_at(&text, &o, base)
            })
            .collect()
    });
    let points = resolved
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.map_err(|e| {
                anyhow!(e).context(format!(
                    "in scenario {}, at grid point {} of {} ({})",
                    path.display(),
                    i + 1,
                    grid.len(),
                    grid.describe(i)
                ))
            })
        })
        .collect::<Result<Vec<_>>>()?;
    check_duty_axis(&grid, &points[0])?;
    crate::budget::check_sweep(&points, threads, args.allow_large)
        .with_context(|| format!("in scenario {}", path.display()))?;
    // Each distinct warning once, not once per point, and at most a few.
    let mut warned: Vec<&String> = Vec::new();
    for w in points.iter().flat_map(|p| &p.warnings) {
        if !warned.contains(&w) {
            warned.push(w);
        }
    }
    for w in warned.iter().take(3) {
        eprintln!("warning: in scenario {}: {w}", path.display());
    }
    if warned.len() > 3 {
        eprintln!(
            "warning: and {} more like it at other grid points",
            warned.len() - 3
        );
    }
    let run_names = run_names(&points);
    let stem = path
        .file_stem()
        .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&stem));
    // The output folder is locked and checked before anything runs.
    let staging = Staging::new(&out, "sweep")?;

    // Simulate in parallel; each run's noise comes from its own seed, not from thread order.
    let bar = if let Some(c) = counter {
        c.set_length(points.len() as u64);
        c.clone()
    } else if args.quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(points.len() as u64).with_style(
            ProgressStyle::with_template(
                "{elapsed_precise} {wide_bar} {pos}/{len} points, ETA {eta}",
            )
            .expect("a valid template"),
        )
    };
    let sim_started = Instant::now();
    let engine = if args.scalar {
        Engine::Scalar
    } else {
        Engine::Lanes
    };
    // The bar counts points; the runs report as they finish.
    let total_runs: usize = points.iter().map(|p| p.runs.len()).sum::<usize>().max(1);
    let runs_done = std::sync::atomic::AtomicUsize::new(0);
    let done = |n: usize| {
        let r = runs_done.fetch_add(n, std::sync::atomic::Ordering::Relaxed) + n;
        bar.set_position((r * points.len() / total_runs) as u64);
    };
    let results = pool.install(|| run_points(&points, engine, &done));
    if counter.is_none() {
        bar.finish_and_clear();
    }
    let sim_time = sim_started.elapsed().as_secs_f64();
    let results = results
        .into_iter()
        .enumerate()
        .map(|(i, r)| r.with_context(|| format!("at grid point {} ({})", i + 1, grid.describe(i))))
        .collect::<Result<Vec<_>>>()?;

    let title = points[0].title.clone().unwrap_or_else(|| stem.clone());
    let rows: Vec<PointRow> = results;
    let optimum = stiffness_duty_rows(&grid, &rows);
    let summary = Summary::new(
        path.display().to_string(),
        title.clone(),
        points[0]
            .runs
            .first()
            .map(|r| r.resolved.plant)
            .unwrap_or_default(),
        &run_names,
        &grid,
        &args.set,
        &rows,
        Timing {
            threads,
            simulation_time_s: sim_time,
            wall_time_s: 0.0,
        },
    );

    staging.write("points.csv", points_csv(&grid, &run_names, &rows))?;
    if let Some((map, rows, _)) = &optimum {
        if !rows.is_empty() {
            staging.write("optimal.csv", optimal::optimal_csv(rows))?;
        }
        optimal::save_cost_map(
            &title,
            map,
            rows,
            &staging.path("cost_map.png"),
            &staging.path("cost_map.svg"),
        )?;
        optimal::save_optimal_curve(
            &title,
            rows,
            &staging.path("optimal_duty.png"),
            &staging.path("optimal_duty.svg"),
        )?;
    }
    let summary = Summary {
        wall_time_s: started.elapsed().as_secs_f64(),
        ..summary
    };
    staging.write("summary.json", summary.to_json())?;
    let done = staging.commit()?;
    if !args.quiet {
        print_report(&summary, optimum.as_ref().map(|(_, r, n)| (&r[..], &n[..])));
        done.announce();
        println!("wrote {}", done.dir.display());
    }
    Ok(())
}

fn print_report(s: &Summary, optimum: Option<(&[Optimum], &[f64])>) {
    println!("{}", s.title);
    println!(
        "  {} points × {} runs in {:.2} s on {} threads ({:.0} runs/s); unstable points: {}",
        s.points,
        s.runs.len(),
        s.simulation_time_s,
        s.threads,
        s.runs_per_second,
        s.unstable_points
    );
    let counts: Vec<String> = impadm::RunLabel::ALL
        .iter()
        .filter_map(|l| {
            let n = s.labels.get(l.as_str()).copied().unwrap_or(0);
            (n > 0).then(|| format!("{l} {n}"))
        })
        .collect();
    println!("  points by label (worst run): {}", counts.join(", "));
    let Some((rows, none)) = optimum else {
        return;
    };
    println!("  optimal fixed n per stiffness (J summed over the runs):");
    println!("  {:>12} {:>6} {:>12}", "k_e (N/m)", "n*", "J* (m^2 s)");
    // At most about 20 rows on screen; optimal.csv holds them all.
    let stride = rows.len().div_ceil(20).max(1);
    for (i, r) in rows.iter().enumerate() {
        if i % stride == 0 || i + 1 == rows.len() {
            println!("  {:>12} {:>6} {:>12.4e}", r.stiffness, r.duty, r.cost);
        }
    }
    if !none.is_empty() {
        println!("  no stable duty at k_e = {none:?} N/m (left out of optimal.csv)");
    }
}
