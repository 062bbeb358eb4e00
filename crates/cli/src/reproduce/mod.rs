//! `impadm reproduce`: every experiment of the thesis in one command, into an HTML
//! report with the thesis's stated outcome next to what we measure.

mod averaged;
mod contact;
mod estimation;
mod experiments;
mod fresh_seeds;
mod full_duty;
mod heldout;
mod nominal;
mod period_maps;
mod profiles;
mod reference;
mod report;
mod robustness;
mod safety;
mod specialised;
mod stability_maps;
mod trained;
mod training_studies;
mod varying;

use crate::output::Staging;
use anyhow::{Context, Result, bail};
use impadm_scenario::PlantKind;
use impadm_scenario::weights::WeightsFile;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use report::{Report, Section, Table};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Arguments of `impadm reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Output folder for the report (`index.html` and one folder per section).
    #[arg(long, short, value_name = "DIR", default_value = "report")]
    pub out: PathBuf,
    /// Coarse grids and short runs: every section, in well under a minute (what the tests run).
    #[arg(long)]
    pub quick: bool,
    /// Retrain the policies the experiments use (`weights/mass` from `configs/mass.toml`, the
    /// thesis-procedure networks and the specialised 1600 N/m one, from `configs/<name>.toml`)
    /// instead of loading the shipped weights, and run every experiment with the new ones. Adds
    /// about 10 minutes on 2 cores (most of it `configs/mass.toml`: 47 stiffnesses × 4 noise
    /// draws); with `--quick`, each training is cut to 2 generations of
    /// 10 (a check of the pipeline, not a usable policy). The new weights, logs and the copies
    /// of the scenarios that use them are kept in `DIR/retrained/`.
    #[arg(long)]
    pub retrain: bool,
    /// Run only these sections (comma-separated ids: fixed, reference, optimal, period, full_duty, averaged, trained, heldout, training_studies, estimation, varying,
    /// robustness, specialised, profiles, stability, contact, safety).
    #[arg(long, value_name = "IDS", value_delimiter = ',')]
    pub only: Vec<String>,
    /// The folder holding `scenarios/`, `weights/`, `maps/` and `configs/` [default: found from the current
    /// folder upwards, else the source tree impadm was built from].
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Also keep every scenario's per-sample trace, gzip-compressed, as
    /// `<section>/<scenario>/trace.csv.gz` (for the full report 98 MB of CSV, 36 MB compressed, so
    /// off by default; `impadm simulate` writes any one scenario's `trace.csv`).
    #[arg(long)]
    pub traces: bool,
    /// Print nothing but errors (no progress bar).
    #[arg(long, short)]
    pub quiet: bool,
}

/// What every experiment sees.
pub struct Ctx {
    /// The data folder (scenarios, weights, maps).
    pub data: PathBuf,
    /// The staging folder the report is written into.
    pub root: PathBuf,
    /// Coarse mode.
    pub quick: bool,
    /// Whether scenario runs keep their trace (`--traces`).
    pub traces: bool,
    /// The second progress line: the current section's sub-task (hidden with `--quiet`).
    pub progress: ProgressBar,
}

impl Ctx {
    /// A path inside the data folder.
    pub fn data(&self, rel: &str) -> PathBuf {
        self.data.join(rel)
    }

    /// Starts a sub-task of the current section on the second progress line: `what` (a file,
    /// a grid) with `len` units of work (samples, grid points, seeds), which the caller counts
    /// on the returned bar.
    pub fn task(&self, what: &str, len: u64) -> ProgressBar {
        let b = &self.progress;
        b.reset();
        b.set_length(len.max(1));
        b.set_prefix(what.to_string());
        b.set_message("");
        b.clone()
    }

    /// A section's output folder (created).
    pub fn section_dir(&self, id: &str) -> Result<PathBuf> {
        let d = self.root.join(id);
        std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
        Ok(d)
    }
}

fn find_data(explicit: Option<&Path>) -> Result<PathBuf> {
    let ok = |p: &Path| p.join("scenarios").is_dir() && p.join("weights").is_dir();
    if let Some(p) = explicit {
        if ok(p) {
            return Ok(std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf()));
        }
        bail!(
            "--data {}: no scenarios/ and weights/ folders there",
            p.display()
        );
    }
    let mut dir = std::env::current_dir().ok();
    while let Some(d) = dir {
        if ok(&d) {
            return Ok(d);
        }
        dir = d.parent().map(Path::to_path_buf);
    }
    // Shown in the report: `…/crates/cli/../..` read as the source tree's own path.
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    if ok(&built) {
        return Ok(std::fs::canonicalize(&built).unwrap_or(built));
    }
    bail!(
        "cannot find the scenarios/ and weights/ folders; run from the impadm source tree or pass --data DIR"
    )
}

/// `YYYY-MM-DD HH:MM UTC` of now.
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02} UTC",
        rem / 3600,
        (rem % 3600) / 60
    )
}

/// The shipped weights folders the experiments' scenarios load, and the `configs/<name>.toml`
/// that trains each (`weights/arm` is, for now, the thesis procedure's network: docs/TRAINING.md).
const TRAINED: [(&str, &str, PlantKind); 5] = [
    ("mass", "mass", PlantKind::Mass),
    ("arm", "arm_table_5_4", PlantKind::Arm),
    ("mass_budget", "mass_budget", PlantKind::Mass),
    (
        "mass_specialised_1600",
        "mass_specialised_1600",
        PlantKind::Mass,
    ),
    ("arm_table_5_4", "arm_table_5_4", PlantKind::Arm),
];

/// Copies the folder `from` into `to` (created), recursively.
fn copy_dir(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("cannot create {}", to.display()))?;
    for entry in
        std::fs::read_dir(from).with_context(|| format!("cannot read {}", from.display()))?
    {
        let entry = entry?;
        let dest = to.join(entry.file_name());
        if entry.file_type()?.is_dir() {
            copy_dir(&entry.path(), &dest)?;
        } else {
            std::fs::copy(entry.path(), &dest)
                .with_context(|| format!("cannot copy to {}", dest.display()))?;
        }
    }
    Ok(())
}

/// `--retrain`: a copy of the data folder in `root/retrained` whose `weights/<name>` folders
/// are trained anew; the scenarios load weights relative to themselves, so running the
/// experiments from the copy runs them with the new weights. Returns the copy and one line per
/// training for the report.
fn retrain(data: &Path, root: &Path, quick: bool, quiet: bool) -> Result<(PathBuf, String)> {
    let view = root.join("retrained");
    for sub in ["scenarios", "maps", "configs", "weights"] {
        copy_dir(&data.join(sub), &view.join(sub))?;
    }
    let mut lines = Vec::new();
    for (name, config_name, plant) in TRAINED {
        let mut config = data.join("configs").join(format!("{config_name}.toml"));
        if quick {
            let text = std::fs::read_to_string(&config)
                .with_context(|| format!("cannot read {}", config.display()))?;
            let mut doc: toml::Table = toml::from_str(&text)
                .with_context(|| format!("{}: not valid TOML", config.display()))?;
            let opt = doc
                .entry("optimizer")
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            if let toml::Value::Table(t) = opt {
                t.insert("population".into(), toml::Value::Integer(10));
                t.insert("max_generations".into(), toml::Value::Integer(2));
                t.remove("max_evaluations");
            }
            config = view.join("configs").join(format!("{name}.quick.toml"));
            std::fs::write(&config, toml::to_string(&doc)?)
                .with_context(|| format!("cannot write {}", config.display()))?;
        }
        let out = view.join("weights").join(name);
        std::fs::remove_dir_all(&out).ok();
        if !quiet {
            println!("retraining weights/{name} from {}", config.display());
        }
        crate::train::run_train(&crate::train::Args {
            config: Some(config.clone()),
            out: Some(out.clone()),
            seed: None,
            resume: None,
            threads: None,
            quiet,
            allow_large: false,
            stop_after: None,
        })
        .with_context(|| format!("retraining {name}"))?;
        let path = out.join("weights.json");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let (file, _) = WeightsFile::parse(&text, plant)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let p = &file.provenance;
        lines.push(format!(
            "{name}: F = {} m² s after {} evaluations, {:.0} s",
            p.fitness.map_or("?".into(), |f| format!("{f:.4e}")),
            p.evaluations.unwrap_or(0),
            p.wall_time_s.unwrap_or(0.0)
        ));
    }
    Ok((view, lines.join("; ")))
}

pub fn run(args: &Args) -> Result<()> {
    let mut list = experiments::all();
    if !args.only.is_empty() {
        let ids: Vec<&str> = list.iter().map(|e| e.0).collect();
        for id in &args.only {
            if !ids.contains(&id.as_str()) {
                bail!(
                    "--only: no section \"{id}\"; the sections are {}",
                    ids.join(", ")
                );
            }
        }
        list.retain(|e| args.only.iter().any(|id| id == e.0));
    }
    let shipped = find_data(args.data.as_deref())?;
    let staging = Staging::new(&args.out, "reproduce")?;
    let started = Instant::now();
    let (data, policies) = if args.retrain {
        let (view, lines) = retrain(&shipped, staging.dir(), args.quick, args.quiet)?;
        (
            view,
            format!("retrained in this run (kept in retrained/weights/): {lines}"),
        )
    } else {
        (
            shipped.clone(),
            "shipped weights: weights/mass (recommended: several noise draws per run, normalised costs, chosen on a validation seed; configs/mass.toml) and weights/arm (for now a copy of the thesis-procedure network weights/arm_table_5_4: the recommended protocol did worse on the arm, docs/TRAINING.md) for the figure-6 scenarios; weights/mass_budget (thesis procedure, one noise draw per run, the best of 5 GA seeds on its training noise: F = 1.325e-5, median seed 1.56e-5) and weights/arm_table_5_4 (thesis procedure, one seed) for comparison in section 3a; weights/mass_specialised_1600 for fig 6.21. Every figure and claim of sections 3–7 is on noise seeds 1001 … 1010, which no training or validation used".to_string(),
        )
    };
    let (bar, sub) = bars(args.quiet, list.len() as u64, ProgressDrawTarget::stderr());
    let ctx = Ctx {
        data: data.clone(),
        root: staging.dir().to_path_buf(),
        quick: args.quick,
        traces: args.traces,
        progress: sub.clone(),
    };
    let mut sections: Vec<Section> = Vec::new();
    for (_, name, f) in &list {
        bar.set_message(*name);
        let s = f(&ctx).with_context(|| format!("experiment \"{name}\""))?;
        sections.push(s);
        bar.inc(1);
    }
    sub.finish_and_clear();
    bar.finish_and_clear();
    let report = Report {
        title: "impadm — reproduction of the adaptive hybrid impedance/admittance thesis".into(),
        provenance: vec![
            ("impadm version".into(), env!("CARGO_PKG_VERSION").into()),
            ("generated".into(), utc_now()),
            ("command".into(), std::env::args().collect::<Vec<_>>().join(" ")),
            ("mode".into(), if args.quick { "quick (coarse grids)".into() } else { "full".into() }),
            (
                "sections".into(),
                if args.only.is_empty() {
                    "all".into()
                } else {
                    args.only.join(", ")
                },
            ),
            ("policies".into(), policies),
            ("seeds".into(), "each scenario file states its seed; noise streams are ChaCha8 seeded per run (docs/DECISIONS.md)".into()),
            ("data".into(), shipped.display().to_string()),
            ("wall time".into(), format!("{:.1} s", started.elapsed().as_secs_f64())),
        ],
        parameters: experiments::parameter_tables(),
        sections,
    };
    std::fs::write(ctx.root.join("index.html"), report::render(&report))
        .context("cannot write index.html")?;
    std::fs::write(
        ctx.root.join("report.json"),
        serde_json::to_string_pretty(&report)? + "\n",
    )
    .context("cannot write report.json")?;
    let done = staging.commit()?;
    let dir = done.dir.clone();
    if !args.quiet {
        done.announce();
        let total: usize = report.sections.iter().map(|s| s.claims.len()).sum();
        let held = report
            .sections
            .iter()
            .flat_map(|s| &s.claims)
            .filter(|c| c.holds)
            .count();
        println!(
            "{held} of {total} claims hold; report: {}",
            dir.join("index.html").display()
        );
    }
    Ok(())
}

/// The report's two progress lines: the sections (with a clock that ticks while a section
/// runs: issue 14, it sat 43 s at "7/8 stability maps" frozen) and, below, the current
/// section's sub-task with its own count (see [`Ctx::task`]).
fn bars(quiet: bool, sections: u64, target: ProgressDrawTarget) -> (ProgressBar, ProgressBar) {
    if quiet {
        return (ProgressBar::hidden(), ProgressBar::hidden());
    }
    let multi = MultiProgress::with_draw_target(target);
    let bar = multi.add(
        ProgressBar::new(sections).with_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} sections  {msg}",
            )
            .expect("a valid template"),
        ),
    );
    let sub = multi.add(
        ProgressBar::new(1).with_style(
            ProgressStyle::with_template("    {bar:30} {pos}/{len} {prefix} {msg}")
                .expect("a valid template"),
        ),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    (bar, sub)
}

/// Replaces `path` by `path.gz` (gzip, default level) and returns the new path.
pub fn gzip_in_place(path: &Path) -> Result<PathBuf> {
    let gz = PathBuf::from(format!("{}.gz", path.display()));
    let mut input =
        std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file =
        std::fs::File::create(&gz).with_context(|| format!("cannot create {}", gz.display()))?;
    let mut enc = flate2::write::GzEncoder::new(
        std::io::BufWriter::new(file),
        flate2::Compression::default(),
    );
    std::io::copy(&mut input, &mut enc)
        .and_then(|_| enc.finish())
        .and_then(|mut w| std::io::Write::flush(&mut w))
        .with_context(|| format!("cannot write {}", gz.display()))?;
    std::fs::remove_file(path).with_context(|| format!("cannot remove {}", path.display()))?;
    Ok(gz)
}

/// A two-column table from pairs.
pub fn kv_table(caption: &str, rows: &[(&str, String)]) -> Table {
    Table {
        caption: caption.into(),
        header: vec!["parameter".into(), "value".into()],
        rows: rows
            .iter()
            .map(|(k, v)| vec![(*k).to_string(), v.clone()])
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 14: the bar had one line per section and redrew only between sections. A second
    /// line shows the section's sub-task with its own count.
    #[test]
    fn the_second_line_shows_the_sub_task_and_its_count() {
        let cap = crate::capture::Capture::default();
        let (bar, sub) = bars(false, 11, cap.target());
        let ctx = Ctx {
            data: PathBuf::new(),
            root: PathBuf::new(),
            quick: true,
            traces: false,
            progress: sub.clone(),
        };
        bar.set_position(10);
        bar.set_message("stability maps");
        let task = ctx.task("grid points of the stability map of arm", 1);
        task.set_length(1168);
        task.set_position(500);
        task.abandon(); // finished bars are always drawn
        bar.abandon();
        let text = cap.text();
        assert!(text.contains("10/11 sections  stability maps"), "{text}");
        assert!(
            text.contains("500/1168 grid points of the stability map of arm"),
            "{text}"
        );
    }
}
