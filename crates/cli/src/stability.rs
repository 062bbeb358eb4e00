//! `impadm stability`: spectral-radius maps of the switched closed loop over stiffness, duty
//! cycle, switching period and force delay (thesis §2.6.2, §4.2; docs/stability.md).

use crate::output::Staging;
use anyhow::{Context, Result, bail};
use impadm_plot::{Figure, Heatmap, Panel, Series, save_figure, save_heatmap};
use impadm_scenario::PlantKind;
use impadm_scenario::stability::rows::{Block, Row, blocks, compute, extra_columns, max_stable};
use impadm_scenario::stability::{StabilityConfig, load_stability_file};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;
use std::fmt::Write as _;
use std::num::NonZeroUsize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `impadm stability`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Stability config (TOML): the plant (a scenario file and/or `[setup]` with scenario keys)
    /// and the `[grid]` of stiffnesses, duties, periods and delays. See docs/stability.md.
    #[arg(value_name = "CONFIG")]
    pub config: PathBuf,
    /// Output folder [default: results/<config file stem>].
    #[arg(long, short, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads for the grid [default: one per core]. The output does not depend on it.
    #[arg(long, short = 'j', value_name = "N")]
    pub threads: Option<NonZeroUsize>,
    /// Print nothing but errors (no progress bar, no table).
    #[arg(long, short)]
    pub quiet: bool,
    /// Run even past the limits of 1e10 plant steps and 2 GiB of estimated memory
    /// (docs/SCENARIO.md, "Limits").
    #[arg(long)]
    pub allow_large: bool,
}

pub fn run(args: &Args) -> Result<()> {
    run_counted(args, None)
}

/// As [`run`], counting the grid points on `counter` (`impadm reproduce`'s sub-task line)
/// instead of a bar of its own.
pub fn run_counted(args: &Args, counter: Option<&ProgressBar>) -> Result<()> {
    let path = &args.config;
    if !path.is_file() {
        bail!(
            "cannot read stability config {}: no such file",
            path.display()
        );
    }
    let config =
        load_stability_file(path).with_context(|| format!("in config {}", path.display()))?;
    let stem = path
        .file_stem()
        .map_or_else(|| "stability".into(), |s| s.to_string_lossy().into_owned());
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&stem));
    let title = config.title.clone().unwrap_or_else(|| stem.clone());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(crate::budget::threads(args.threads.map(NonZeroUsize::get))?)
        .build()
        .context("cannot start the worker threads")?;
    let points = config.points();
    crate::budget::check_stability(&config, pool.current_num_threads(), args.allow_large)
        .with_context(|| format!("in config {}", path.display()))?;
    // The output folder is locked and checked before the grid runs.
    let staging = Staging::new(&out, "stability")?;
    let bar = if let Some(c) = counter {
        c.set_length(points as u64);
        c.clone()
    } else if args.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::new(points as u64).with_style(bar_style());
        b.enable_steady_tick(std::time::Duration::from_millis(250));
        b
    };
    let start = Instant::now();
    let (k, p, d) = (&config.stiffness, &config.periods, &config.delays);
    let rows = pool.install(|| compute(&config, k, p, d, &|| bar.inc(1)))?;
    if counter.is_none() {
        bar.finish_and_clear();
    }
    let seconds = start.elapsed().as_secs_f64();
    write_outputs(&staging, path, &config, &title, &rows)?;
    let done = staging.commit()?;
    if !args.quiet {
        print!("{}", table(&title, &config, &rows));
        println!(
            "{points} maps in {seconds:.2} s ({:.0} maps/s, {} threads)",
            points as f64 / seconds,
            pool.current_num_threads()
        );
        done.announce();
        println!("wrote {}", done.dir.display());
    }
    Ok(())
}

/// The bar of `impadm stability`: grid points, their mean rate over the run so far and the time
/// left at that rate (issue 14: indicatif's smoothed `{eta}` showed "eta 5s" at 16, 28 and 39 s
/// of a 45 s run, and `{per_sec}` "886.6539/s").
fn bar_style() -> ProgressStyle {
    ProgressStyle::with_template("{bar:40} {pos}/{len} grid points, {rate}, {elapsed}{left}")
        .expect("a valid progress template")
        .with_key(
            "rate",
            |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = w.write_str(&rate_text(s.pos(), s.elapsed().as_secs_f64()));
            },
        )
        .with_key(
            "left",
            |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let left = s
                    .len()
                    .and_then(|len| time_left(s.pos(), len, s.elapsed().as_secs_f64()));
                if let Some(left) = left {
                    let _ = write!(w, ", about {} left", duration_text(left));
                }
            },
        )
}

/// `"887 points/s"`: the mean rate since the start, whole numbers (one decimal below 10).
fn rate_text(pos: u64, elapsed_s: f64) -> String {
    if pos == 0 || elapsed_s <= 0.0 {
        return "… points/s".into();
    }
    let r = pos as f64 / elapsed_s;
    if r < 10.0 {
        format!("{r:.1} points/s")
    } else {
        format!("{r:.0} points/s")
    }
}

/// The seconds left at the mean rate so far, once there is something to go on (a second and
/// 1 % of the points done); `None` before, and when done.
fn time_left(pos: u64, len: u64, elapsed_s: f64) -> Option<f64> {
    if pos >= len || elapsed_s < 1.0 || pos * 100 < len {
        return None;
    }
    Some(elapsed_s * (len - pos) as f64 / pos as f64)
}

/// `"45 s"`, `"3 min 20 s"`.
fn duration_text(s: f64) -> String {
    if s < 0.5 {
        return "under 1 s".into();
    }
    let s = s.round() as u64;
    if s < 60 {
        format!("{s} s")
    } else {
        format!("{} min {:02} s", s / 60, s % 60)
    }
}

/// Every grid point's `ρ`, in the grid's order; `tick` after each.
/// `x` s in ms, to the microsecond: `20`, `2.5`.
fn ms(x: f64) -> String {
    format!("{}", (x * 1e6).round() / 1e3)
}

fn write_outputs(
    staging: &Staging,
    source: &Path,
    config: &StabilityConfig,
    title: &str,
    rows: &[Row],
) -> Result<()> {
    staging.write("stability.resolved.toml", &config.resolved)?;
    staging.write("rho.csv", csv_text(config.plant, rows))?;
    let summary = Summary::new(source, config, title, rows);
    staging.write(
        "summary.json",
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    let bl = blocks(config, rows);
    for b in &bl {
        let map = heatmap(config, title, b);
        let name = format!("rho_period{}ms_delay{}ms", ms(b.period), ms(b.delay));
        save_heatmap(
            &map,
            &staging.path(&format!("{name}.png")),
            &staging.path(&format!("{name}.svg")),
        )?;
    }
    let fig = max_stable_figure(config, title, &bl);
    save_figure(
        &fig,
        &staging.path("max_stable_duty.png"),
        &staging.path("max_stable_duty.svg"),
    )?;
    Ok(())
}

/// `rho.csv`: `period,delay,stiffness,duty,rho` then the plant's extra columns, SI units, every
/// number in its shortest exact decimal form (it parses back to the same `f64`).
fn csv_text(plant: PlantKind, rows: &[Row]) -> String {
    let mut s = String::from("period,delay,stiffness,duty,rho");
    for c in extra_columns(plant) {
        s.push(',');
        s.push_str(c);
    }
    s.push('\n');
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{}",
            r.period, r.delay, r.stiffness, r.duty, r.rho
        );
        for v in &r.extra {
            let _ = write!(s, ",{v}");
        }
        if plant == PlantKind::Arm {
            s.push_str(if r.converged { ",1" } else { ",0" });
        }
        s.push('\n');
    }
    s
}

fn heatmap(config: &StabilityConfig, title: &str, b: &Block<'_>) -> Heatmap {
    let duties = b.duties();
    let n_ke = config.stiffness.len();
    let z: Vec<Vec<f64>> = duties
        .iter()
        .map(|&(j, _)| (0..n_ke).map(|i| b.at(i)[j].rho).collect())
        .collect();
    let finite = z.iter().flatten().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, c), v| {
        (a.min(v), c.max(v))
    });
    // Colours span the finite values, clipped at 1.5 so strongly unstable points do not wash
    // out the stable region.
    let hi_clip = hi.min(1.5).max(lo + 1e-6);
    let clipped = hi > 1.5;
    let limit: Vec<f64> = max_stable(b, n_ke)
        .iter()
        .map(|n| n.unwrap_or(f64::NAN))
        .collect();
    let label = match config.plant {
        PlantKind::Mass => "exact period map",
        PlantKind::Arm => "linearised about the steady state",
    };
    Heatmap {
        title: format!(
            "{title}: ρ, δ = {} ms, T_d = {} ms ({label})",
            ms(b.period),
            ms(b.delay)
        ),
        x_label: "k_e (N/m)".into(),
        y_label: "duty n".into(),
        z_label: if clipped {
            "ρ per period (colours clipped at 1.5)".into()
        } else {
            "ρ per period".into()
        },
        x: config.stiffness.clone(),
        y: duties.iter().map(|&(_, d)| d).collect(),
        z,
        log_scale: false,
        z_range: lo.is_finite().then_some((lo, hi_clip)),
        contour: Some(1.0),
        contour_label: "ρ = 1".into(),
        overlays: vec![Series::new(
            "largest n with 0…n stable",
            config.stiffness.clone(),
            limit,
        )],
        missing_label: "ρ not finite".into(),
        size: None,
    }
}

fn max_stable_figure(config: &StabilityConfig, title: &str, bl: &[Block<'_>]) -> Figure {
    let n_ke = config.stiffness.len();
    let panels = config
        .periods
        .iter()
        .map(|&period| Panel {
            y_label: format!("largest stable n, δ = {} ms", ms(period)),
            series: bl
                .iter()
                .filter(|b| b.period.to_bits() == period.to_bits())
                .map(|b| {
                    let y = max_stable(b, n_ke)
                        .iter()
                        .map(|n| n.unwrap_or(f64::NAN))
                        .collect();
                    Series::new(
                        format!("T_d = {} ms", ms(b.delay)),
                        config.stiffness.clone(),
                        y,
                    )
                })
                .collect(),
            y_range: Some((-0.05, 1.05)),
        })
        .collect();
    Figure {
        title: format!("{title}: largest n such that every n' ≤ n is stable"),
        x_label: "k_e (N/m)".into(),
        panels,
        size: None,
    }
}

#[derive(Serialize)]
struct Summary {
    impadm_version: &'static str,
    config: String,
    title: String,
    plant: &'static str,
    /// What ρ is the spectral radius of.
    model: &'static str,
    columns: Vec<&'static str>,
    points: usize,
    stable_points: usize,
    maps: Vec<MapSummary>,
    #[serde(skip_serializing_if = "Option::is_none")]
    linearisation: Option<LinearisationSummary>,
}

#[derive(Serialize)]
struct MapSummary {
    period: f64,
    delay: f64,
    points: usize,
    stable_points: usize,
    rho_min: f64,
    rho_max: Option<f64>,
    /// Per stiffness: the largest duty with every duty up to it stable (null: n = 0 unstable).
    max_stable_duty: Vec<StiffnessDuty>,
    /// Per duty: the smallest stiffness of the grid with ρ ≥ 1 (null: none).
    first_unstable_stiffness: Vec<DutyStiffness>,
}

#[derive(Serialize)]
struct StiffnessDuty {
    stiffness: f64,
    duty: Option<f64>,
}

#[derive(Serialize)]
struct DutyStiffness {
    duty: f64,
    stiffness: Option<f64>,
}

#[derive(Serialize)]
struct LinearisationSummary {
    rel_step: f64,
    tolerance: f64,
    max_iterations: u32,
    /// The largest |normal offset| of a linearisation point from the contact point (m).
    max_abs_normal_offset: f64,
    /// The largest |tangential offset| (m).
    max_abs_tangential_offset: f64,
    /// The largest fixed-point residual (scaled).
    max_fixed_point_residual: f64,
    /// Points whose fixed-point iteration did not reach the tolerance.
    not_converged: usize,
}

/// `None` for a non-finite value (JSON has no infinity).
fn finite_or_none(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

impl Summary {
    fn new(source: &Path, config: &StabilityConfig, title: &str, rows: &[Row]) -> Self {
        let n_ke = config.stiffness.len();
        let maps = blocks(config, rows)
            .iter()
            .map(|b| {
                let duties = b.duties();
                MapSummary {
                    period: b.period,
                    delay: b.delay,
                    points: b.rows.len(),
                    stable_points: b.rows.iter().filter(|r| r.stable()).count(),
                    rho_min: b.rows.iter().map(|r| r.rho).fold(f64::INFINITY, f64::min),
                    rho_max: finite_or_none(b.rows.iter().map(|r| r.rho).fold(0.0, f64::max)),
                    max_stable_duty: config
                        .stiffness
                        .iter()
                        .zip(max_stable(b, n_ke))
                        .map(|(&stiffness, duty)| StiffnessDuty { stiffness, duty })
                        .collect(),
                    first_unstable_stiffness: duties
                        .iter()
                        .map(|&(j, duty)| DutyStiffness {
                            duty,
                            stiffness: (0..n_ke)
                                .find(|&i| !b.at(i)[j].stable())
                                .map(|i| config.stiffness[i]),
                        })
                        .collect(),
                }
            })
            .collect();
        let linearisation = (config.plant == PlantKind::Arm).then(|| {
            let o = &config.linearisation;
            let max = |k: usize| rows.iter().map(|r| r.extra[k].abs()).fold(0.0, f64::max);
            LinearisationSummary {
                rel_step: o.rel_step,
                tolerance: o.tolerance,
                max_iterations: o.max_iterations,
                max_abs_normal_offset: max(0),
                max_abs_tangential_offset: max(1),
                max_fixed_point_residual: max(2),
                not_converged: rows.iter().filter(|r| !r.converged).count(),
            }
        });
        let mut columns = vec!["period", "delay", "stiffness", "duty", "rho"];
        columns.extend(extra_columns(config.plant));
        Self {
            impadm_version: env!("CARGO_PKG_VERSION"),
            config: source.display().to_string(),
            title: title.to_string(),
            plant: match config.plant {
                PlantKind::Mass => "mass",
                PlantKind::Arm => "arm",
            },
            model: match config.plant {
                PlantKind::Mass => "exact period map of the simulator (linear closed loop)",
                PlantKind::Arm => {
                    "period map linearised about its fixed point (the periodic steady state \
                     with the command at the contact point)"
                }
            },
            columns,
            points: rows.len(),
            stable_points: rows.iter().filter(|r| r.stable()).count(),
            maps,
            linearisation,
        }
    }
}

/// The table printed after a run: per map, the stable share and the range of ρ.
fn table(title: &str, config: &StabilityConfig, rows: &[Row]) -> String {
    let mut s = format!("{title}\n");
    let _ = writeln!(
        s,
        "  {:>8} {:>8} {:>16} {:>10} {:>10}",
        "δ (ms)", "T_d (ms)", "stable points", "min ρ", "max ρ"
    );
    for b in blocks(config, rows) {
        let stable = b.rows.iter().filter(|r| r.stable()).count();
        let (lo, hi) = b.rows.iter().fold((f64::INFINITY, 0.0f64), |(a, c), r| {
            (a.min(r.rho), c.max(r.rho))
        });
        let _ = writeln!(
            s,
            "  {:>8} {:>8} {:>16} {:>10.4} {:>10.4}",
            ms(b.period),
            ms(b.delay),
            format!("{stable}/{}", b.rows.len()),
            lo,
            hi
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use impadm_scenario::stability::rows::refuse_non_finite;

    /// Issue 14: the bar showed "eta 5s" that stayed and a rate "886.6539/s". The rate is a
    /// whole number of points per second; the time left is the mean rate's, shown once there
    /// is something to go on, and falls as the run goes on.
    #[test]
    fn the_bar_shows_a_sane_rate_and_a_falling_time_left() {
        assert_eq!(rate_text(8866, 10.0), "887 points/s");
        assert_eq!(rate_text(55, 10.0), "5.5 points/s");
        assert_eq!(rate_text(0, 0.0), "… points/s");
        assert_eq!(time_left(1000, 4000, 16.0), Some(48.0));
        assert_eq!(time_left(2000, 4000, 28.0), Some(28.0));
        assert_eq!(time_left(3500, 4000, 39.0).map(f64::round), Some(6.0));
        assert_eq!(time_left(10, 4000, 5.0), None, "too early to tell");
        assert_eq!(time_left(4000, 4000, 45.0), None);
        assert_eq!(duration_text(48.4), "48 s");
        assert_eq!(duration_text(0.3), "under 1 s");
        assert_eq!(duration_text(200.0), "3 min 20 s");
        let cap = crate::capture::Capture::default();
        let bar = ProgressBar::with_draw_target(Some(4000), cap.target()).with_style(bar_style());
        bar.set_position(1000);
        bar.abandon(); // a finished bar is always drawn
        let text = cap.text();
        assert!(text.contains("1000/4000 grid points"), "{text}");
        assert!(text.contains("points/s") && !text.contains("eta"), "{text}");
        let rate = text
            .split(", ")
            .find(|p| p.ends_with("points/s"))
            .unwrap_or_default();
        assert!(!rate.contains('.') || rate.starts_with('…'), "{rate}");
    }

    fn row(rho: f64, extra: Vec<f64>, converged: bool) -> Row {
        Row {
            period: 0.02,
            delay: 0.002,
            stiffness: 1400.0,
            duty: 0.5,
            rho,
            extra,
            converged,
        }
    }

    /// Issue 11 item 7: a point with `ρ = inf` or NaN offsets was written as a result; it is
    /// refused, naming the point and the value.
    #[test]
    fn non_finite_points_are_refused_naming_them() {
        let ok = row(0.5, vec![0.0, 0.01, 1e-12], true);
        assert!(refuse_non_finite(PlantKind::Arm, std::slice::from_ref(&ok)).is_ok());
        let e = refuse_non_finite(
            PlantKind::Mass,
            &[ok.clone(), row(f64::INFINITY, vec![0.9], true)],
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("rho = inf") && e.contains("stiffness = 1400"),
            "{e}"
        );
        let e = refuse_non_finite(PlantKind::Arm, &[row(0.5, vec![f64::NAN, 0.0, 0.0], true)])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("normal_offset = NaN") && e.contains("duty = 0.5"),
            "{e}"
        );
    }

    /// Issue 11 item 7: an unconverged point with `ρ < 1` was counted stable.
    #[test]
    fn an_unconverged_point_is_not_stable() {
        assert!(row(0.5, vec![], true).stable());
        assert!(!row(0.5, vec![], false).stable());
        assert!(!row(f64::NAN, vec![], true).stable());
    }
}
