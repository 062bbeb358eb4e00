//! A shipped scenario re-run on fresh noise seeds: its adaptive run against the pure controllers
//! and every fixed duty of the 0.05 grid, on the same noise per seed (common random numbers).
//! The single-run figures show one noise draw; this says how often what they show holds.

use super::Ctx;
use crate::simulate::load_scenario;
use anyhow::{Context, Result, anyhow, bail};
use impadm::control::ControllerSpec;
use impadm::policy::{FixedDuty, Policy};
use impadm::train::Spread;
use impadm_scenario::{Run, Setup};
use rayon::prelude::*;

/// The duties every study compares with: `0, 0.05, …, 1` (0 is pure impedance, 1 pure
/// admittance).
pub fn duties() -> Vec<f64> {
    (0..=20).map(|i| f64::from(i) / 20.0).collect()
}

/// The costs of one scenario over fresh seeds.
pub struct Study {
    /// The noise seeds.
    pub seeds: Vec<u64>,
    /// The adaptive run's cost per seed (`None`: diverged or failed).
    pub adaptive: Vec<Option<f64>>,
    /// `fixed[d][seed]`: the hybrid with duty `duties()[d]`.
    pub fixed: Vec<Vec<Option<f64>>>,
}

/// The cost a diverged or failed run counts as (m² s): far above any finished run's, and finite
/// so that quartiles interpolate.
pub const PENALTY: f64 = 1e3;

fn cost_or_inf(c: Option<f64>) -> f64 {
    c.unwrap_or(PENALTY)
}

impl Study {
    /// The adaptive run's spread over the seeds (a diverged run counts as [`PENALTY`]).
    pub fn adaptive_spread(&self) -> Spread {
        Spread::of(
            &self
                .adaptive
                .iter()
                .map(|c| cost_or_inf(*c))
                .collect::<Vec<_>>(),
        )
    }

    /// The spread of fixed duty `d`.
    pub fn fixed_spread(&self, d: usize) -> Spread {
        Spread::of(
            &self.fixed[d]
                .iter()
                .map(|c| cost_or_inf(*c))
                .collect::<Vec<_>>(),
        )
    }

    /// The index of the fixed duty with the lowest median cost: the best single fixed n for
    /// this scenario, knowing it in advance.
    pub fn best_fixed(&self) -> usize {
        (0..self.fixed.len())
            .min_by(|&a, &b| {
                self.fixed_spread(a)
                    .median
                    .total_cmp(&self.fixed_spread(b).median)
            })
            .expect("duties")
    }

    /// In how many seeds the adaptive run costs less than every one of `duties` (indices).
    pub fn wins_over(&self, against: &[usize]) -> usize {
        (0..self.seeds.len())
            .filter(|&s| {
                let a = cost_or_inf(self.adaptive[s]);
                a < PENALTY && against.iter().all(|&d| a < cost_or_inf(self.fixed[d][s]))
            })
            .count()
    }
}

/// Runs the scenario at `rel` once per seed: its run whose name starts with "adaptive" and the
/// hybrid at every duty of [`duties`], on the first run's setup.
pub fn study(ctx: &Ctx, rel: &str, seeds: &[u64]) -> Result<Study> {
    let path = ctx.data(rel);
    let bar = ctx.task(&format!("noise seeds of {rel}"), seeds.len() as u64);
    let per_seed: Vec<(Option<f64>, Vec<Option<f64>>)> = seeds
        .par_iter()
        .map(|&seed| {
            let scenario = load_scenario(&path, &[format!("seed={seed}")])?;
            let adaptive = scenario
                .runs
                .iter()
                .find(|r| r.name.starts_with("adaptive"))
                .ok_or_else(|| anyhow!("{rel}: no run named \"adaptive …\""))?;
            let Some(first) = scenario.runs.first() else {
                bail!("{rel}: no runs");
            };
            let a = cost(adaptive, &adaptive.controller)?;
            let fixed = duties()
                .into_iter()
                .map(|n| cost(first, &ControllerSpec::Hybrid(Policy::Fixed(FixedDuty(n)))))
                .collect::<Result<Vec<_>>>()?;
            bar.inc(1);
            Ok((a, fixed))
        })
        .collect::<Result<_>>()
        .with_context(|| format!("fresh-seed study of {rel}"))?;
    let n = duties().len();
    Ok(Study {
        seeds: seeds.to_vec(),
        adaptive: per_seed.iter().map(|(a, _)| *a).collect(),
        fixed: (0..n)
            .map(|d| per_seed.iter().map(|(_, f)| f[d]).collect())
            .collect(),
    })
}

fn cost(run: &Run, controller: &ControllerSpec) -> Result<Option<f64>> {
    let outcome = match &run.setup {
        Setup::Mass(s) => s.run_spec(controller, &mut ()),
        Setup::Arm(s) => s.run_spec(controller, &mut ()),
    }
    .with_context(|| format!("run \"{}\"", run.name))?;
    Ok(outcome.cost)
}

/// The table header matching [`row`].
pub fn header(case: &str) -> Vec<String> {
    [
        case,
        "adaptive median J",
        "q1 … q3",
        "best fixed n",
        "its median J",
        "ratio",
        "beats both pure",
        "beats best fixed n",
    ]
    .map(String::from)
    .to_vec()
}

/// One row: the adaptive run's median and quartiles, the best single fixed n with its median,
/// their ratio, and the seeds won against both pure controllers and against the best fixed n.
pub fn row(case: &str, s: &Study) -> Vec<String> {
    let a = s.adaptive_spread();
    let b = s.best_fixed();
    let last = s.fixed.len() - 1;
    let n = s.seeds.len();
    vec![
        case.to_string(),
        format!("{:.3e}", a.median),
        format!("{:.2e} … {:.2e}", a.q1, a.q3),
        format!("{:.2}", duties()[b]),
        format!("{:.3e}", s.fixed_spread(b).median),
        format!("{:.2}", s.ratio_to_best_fixed()),
        format!("{}/{n}", s.wins_over(&[0, last])),
        format!("{}/{n}", s.wins_over(&[b])),
    ]
}

impl Study {
    /// The adaptive run's median cost over the best fixed n's.
    pub fn ratio_to_best_fixed(&self) -> f64 {
        self.adaptive_spread().median / self.fixed_spread(self.best_fixed()).median
    }

    /// The share of seeds in which the adaptive run beats both pure controllers.
    pub fn share_beating_both(&self) -> f64 {
        let last = self.fixed.len() - 1;
        self.wins_over(&[0, last]) as f64 / self.seeds.len() as f64
    }
}

/// The fresh seeds of a report run: [`super::heldout::SEEDS`], three of them in quick mode.
pub fn seeds(ctx: &Ctx) -> Vec<u64> {
    if ctx.quick {
        super::heldout::SEEDS.take(3).collect()
    } else {
        super::heldout::SEEDS.collect()
    }
}

/// A study per `(scenario, caption)`, and the table of their rows.
pub fn studies(
    ctx: &Ctx,
    files: &[(&str, &str)],
    seeds: &[u64],
    case: &str,
) -> Result<(Vec<Study>, super::report::Table)> {
    let mut out = Vec::new();
    let mut rows = Vec::new();
    for (rel, caption) in files {
        let st = study(ctx, rel, seeds)?;
        rows.push(row(caption, &st));
        out.push(st);
    }
    let table = super::report::Table {
        caption: format!(
            "On {} fresh noise seeds ({} … {}): the adaptive run against the pure controllers and every fixed n of the 0.05 grid (J in m² s)",
            seeds.len(),
            seeds[0],
            seeds[seeds.len() - 1]
        ),
        header: header(case),
        rows,
    };
    Ok((out, table))
}

/// `"<label>: a/b"` per case, for a claim's evidence: seeds beating both pure controllers.
pub fn wins_text(labels: &[&str], studies: &[&Study]) -> String {
    labels
        .iter()
        .zip(studies)
        .map(|(l, s)| {
            format!(
                "{l}: {}/{}",
                s.wins_over(&[0, s.fixed.len() - 1]),
                s.seeds.len()
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// `"<label>: ratio (n = best)"` per case, for a claim's evidence.
pub fn ratios_text(labels: &[&str], studies: &[&Study]) -> String {
    labels
        .iter()
        .zip(studies)
        .map(|(l, s)| {
            format!(
                "{l}: {:.2} (best fixed n = {:.2})",
                s.ratio_to_best_fixed(),
                duties()[s.best_fixed()]
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}
