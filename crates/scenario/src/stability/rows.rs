//! The rows of a stability grid for either plant (`impadm stability`'s `rho.csv`, and
//! `impadm.stability` in Python), their checks and their per-map summaries.

use super::{DutyGrid, StabilityConfig};
use crate::{PlantKind, Setup};
use anyhow::{Result, bail};
use impadm::stability::{Duties, arm_rho_grid_observed, max_stable_in, rho_grid_observed};

/// One grid point, for either plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub period: f64,
    pub delay: f64,
    pub stiffness: f64,
    pub duty: f64,
    pub rho: f64,
    /// The plant's extra columns (see [`extra_columns`]).
    pub extra: Vec<f64>,
    /// Whether the arm's fixed-point iteration converged (always, for the exact map).
    pub converged: bool,
}

impl Row {
    /// Stable: `ρ < 1` about a linearisation point that was found. A point whose fixed-point
    /// iteration did not converge is not called stable, whatever its `ρ`.
    pub fn stable(&self) -> bool {
        self.converged && self.rho < 1.0
    }

    /// `ρ` as the stability verdict reads it: infinite where the point is not known stable
    /// by convergence.
    pub fn verdict_rho(&self) -> f64 {
        if self.converged {
            self.rho
        } else {
            f64::INFINITY
        }
    }
}

/// The columns after `period,delay,stiffness,duty,rho`.
pub fn extra_columns(plant: PlantKind) -> &'static [&'static str] {
    match plant {
        PlantKind::Mass => &["rho_eq46"],
        PlantKind::Arm => &[
            "normal_offset",
            "tangential_offset",
            "fixed_point_residual",
            "converged",
        ],
    }
}

/// The rows of `config`'s grid restricted to these stiffnesses, periods and delays (all of
/// them: `compute(c, &c.stiffness, &c.periods, &c.delays, …)`), period-major, then delay,
/// stiffness, duty; `tick` after each point. A non-finite result is refused, naming the point.
pub fn compute(
    config: &StabilityConfig,
    stiffness: &[f64],
    periods: &[f64],
    delays: &[f64],
    tick: &(dyn Fn() + Sync),
) -> Result<Vec<Row>> {
    let duties = match &config.duty {
        DutyGrid::Grid => Duties::Grid,
        DutyGrid::List(l) => Duties::List(l),
    };
    let (k, p, d) = (stiffness, periods, delays);
    let rows: Vec<Row> = match &config.setup {
        Setup::Mass(s) => rho_grid_observed(s, k, duties, p, d, &|_| tick())?
            .into_iter()
            .map(|r| Row {
                period: r.period,
                delay: r.delay,
                stiffness: r.stiffness,
                duty: r.duty,
                rho: r.rho_exact,
                extra: vec![r.rho_eq46],
                converged: true,
            })
            .collect(),
        Setup::Arm(s) => {
            arm_rho_grid_observed(s, k, duties, p, d, &config.linearisation, &|_| tick())?
                .into_iter()
                .map(|r| Row {
                    period: r.period,
                    delay: r.delay,
                    stiffness: r.stiffness,
                    duty: r.duty,
                    rho: r.rho,
                    extra: vec![r.normal_offset, r.tangential_offset, r.residual],
                    converged: r.converged,
                })
                .collect()
        }
    };
    refuse_non_finite(config.plant, &rows)?;
    Ok(rows)
}

/// A point whose `ρ` or linearisation point is not a finite number means the settings are
/// beyond what the analysis resolves (issue 11 item 7: `ρ = inf` and NaN offsets were written
/// as results, and such a point could be counted stable): refused, naming the point.
pub fn refuse_non_finite(plant: PlantKind, rows: &[Row]) -> Result<()> {
    let names = extra_columns(plant);
    for r in rows {
        let bad: Vec<String> = std::iter::once(("rho", r.rho))
            .chain(names.iter().copied().zip(r.extra.iter().copied()))
            .filter(|(_, v)| !v.is_finite())
            .map(|(n, v)| format!("{n} = {v}"))
            .collect();
        if !bad.is_empty() {
            bail!(
                "the grid point period = {} s, delay = {} s, stiffness = {} N/m, duty = {} gives {}: \
                 these settings are beyond what the stability analysis resolves; change the \
                 [grid] or the plant's values",
                r.period,
                r.delay,
                r.stiffness,
                r.duty,
                bad.join(", ")
            );
        }
    }
    Ok(())
}

/// The rows of one `(δ, T_d)` map, stiffness-major.
pub struct Block<'a> {
    /// `δ` (s).
    pub period: f64,
    /// `T_d` (s).
    pub delay: f64,
    /// Its rows.
    pub rows: &'a [Row],
    /// Rows per stiffness.
    pub per_ke: usize,
}

impl Block<'_> {
    /// The rows of stiffness `i`, in duty order.
    pub fn at(&self, i: usize) -> &[Row] {
        &self.rows[i * self.per_ke..(i + 1) * self.per_ke]
    }

    /// The distinct (quantised) duties, ascending, with the index of their first row.
    pub fn duties(&self) -> Vec<(usize, f64)> {
        let mut out: Vec<(usize, f64)> = Vec::new();
        for (j, r) in self.at(0).iter().enumerate() {
            if out.last().is_none_or(|&(_, d)| r.duty > d) {
                out.push((j, r.duty));
            }
        }
        out
    }
}

/// The rows of every `(δ, T_d)` map, in grid order.
pub fn blocks<'a>(config: &StabilityConfig, rows: &'a [Row]) -> Vec<Block<'a>> {
    let mut out = Vec::new();
    let mut at = 0;
    for &period in &config.periods {
        let per_ke = match &config.duty {
            DutyGrid::Grid => config.period_samples(period) as usize + 1,
            DutyGrid::List(l) => l.len(),
        };
        for &delay in &config.delays {
            let n = per_ke * config.stiffness.len();
            out.push(Block {
                period,
                delay,
                rows: &rows[at..at + n],
                per_ke,
            });
            at += n;
        }
    }
    out
}

/// The largest duty with every duty from the first to it stable, per stiffness.
pub fn max_stable(b: &Block<'_>, n_ke: usize) -> Vec<Option<f64>> {
    (0..n_ke)
        .map(|i| max_stable_in(b.at(i).iter().map(|r| (r.duty, r.verdict_rho()))))
        .collect()
}
