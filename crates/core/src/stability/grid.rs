//! Stability over a grid of switching periods, delays, stiffnesses and duty cycles.
//!
//! Every grid point is an independent pure computation on its own copy of the setup, so the grid
//! runs in parallel (rayon) and gives the same numbers, in the same order, on any thread count.

use super::continuous::continuous_model_radius;
use super::period::period_map;
use crate::error::ParamError;
use crate::mass::MassSetup;
use crate::profile::Stiffness;
use crate::setup::Setup;
use crate::timing::Timing;
use rayon::prelude::*;

/// Which duty cycles a grid visits at each switching period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Duties<'a> {
    /// Every multiple of `1/P`: `0, 1/P, …, 1` (the values the quantiser can produce).
    Grid,
    /// These values, each quantised to the period's `1/P` grid.
    List(&'a [f64]),
}

/// One grid point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridRow {
    /// `δ` (s), as given to [`rho_grid`] (the analysis uses `P = δ/T` samples).
    pub period: f64,
    /// `T_d` (s).
    pub delay: f64,
    /// `k_e` (N/m).
    pub stiffness: f64,
    /// `n`, quantised to `1/P`.
    pub duty: f64,
    /// `ρ` of the exact period map of the simulator.
    pub rho_exact: f64,
    /// `ρ` of the thesis's continuous model (eq 4.6).
    pub rho_eq46: f64,
}

impl GridRow {
    /// Whether the exact map is asymptotically stable (`ρ < 1`).
    pub fn stable(&self) -> bool {
        self.rho_exact < 1.0
    }
}

/// `setup` (either plant) with switching period `period`, force delay `delay` and constant
/// stiffness `ke` (its `n = 1` semantics, [`Timing::full_duty`], kept).
pub fn setup_at<S: Setup>(setup: &S, period: f64, delay: f64, ke: f64) -> Result<S, ParamError> {
    let mut s = setup.clone();
    let sim = s.sim_mut();
    let t = sim.timing;
    sim.timing = Timing {
        full_duty: t.full_duty,
        mixing: t.mixing,
        ..Timing::new(t.sample_period, t.substeps, period)?
    };
    sim.sensor.delay = delay;
    // The analysis runs one period; the setup's own duration only has to hold the delay.
    let min_samples = (delay / t.sample_period).ceil() as usize + 1;
    sim.samples = sim.samples.max(min_samples);
    *s.stiffness_mut() = Stiffness::Constant(ke);
    s.validate()?;
    Ok(s)
}

/// The grid's points in row order — period-major, then delay, stiffness, duty — each set up by
/// `make(period, delay, k_e) -> (setup, P)` and computed by `point(setup, n, period)` in
/// parallel. Each point works on its own copy of the setup, so the rows do not depend on the
/// thread count or the order the points finish in.
pub(crate) fn for_each_point<S, R, M, F>(
    stiffnesses: &[f64],
    duties: Duties<'_>,
    periods: &[f64],
    delays: &[f64],
    make: M,
    point: F,
) -> Result<Vec<R>, ParamError>
where
    S: Clone + Send + Sync,
    R: Send,
    M: Fn(f64, f64, f64) -> Result<(S, u32), ParamError>,
    F: Fn(&S, f64, f64) -> Result<R, ParamError> + Sync,
{
    let mut jobs = Vec::new();
    for &period in periods {
        for &delay in delays {
            for &ke in stiffnesses {
                let (s, p) = make(period, delay, ke)?;
                match duties {
                    Duties::Grid => {
                        for a in 0..=p {
                            jobs.push((s.clone(), f64::from(a) / f64::from(p), period));
                        }
                    }
                    Duties::List(list) => {
                        jobs.extend(list.iter().map(|&n| (s.clone(), n, period)));
                    }
                }
            }
        }
    }
    jobs.par_iter()
        .map(|(s, n, period)| point(s, *n, *period))
        .collect()
}

/// `ρ` of the exact map and of eq 4.6 at every point of periods × delays × stiffnesses × duties,
/// all other parameters from `setup` (see [`period_map`] for what the analysis changes). Rows
/// are period-major, then delay, stiffness, duty; each is computed independently, in parallel.
pub fn rho_grid(
    setup: &MassSetup,
    stiffnesses: &[f64],
    duties: Duties<'_>,
    periods: &[f64],
    delays: &[f64],
) -> Result<Vec<GridRow>, ParamError> {
    rho_grid_observed(setup, stiffnesses, duties, periods, delays, &|_| {})
}

/// [`rho_grid`], with `on_row` called on each row as it is done (in any order: for progress
/// reports). The rows are the same.
pub fn rho_grid_observed(
    setup: &MassSetup,
    stiffnesses: &[f64],
    duties: Duties<'_>,
    periods: &[f64],
    delays: &[f64],
    on_row: &(dyn Fn(&GridRow) + Sync),
) -> Result<Vec<GridRow>, ParamError> {
    for_each_point(
        stiffnesses,
        duties,
        periods,
        delays,
        |period, delay, ke| {
            let s = setup_at(setup, period, delay, ke)?;
            let p = s.sim.timing.period_samples;
            Ok((s, p))
        },
        |s: &MassSetup, n, period| {
            let map = period_map(s, n)?;
            let row = GridRow {
                period,
                delay: s.sim.sensor.delay,
                stiffness: s.stiffness.at(0.0),
                duty: map.duty,
                rho_exact: map.spectral_radius(),
                rho_eq46: continuous_model_radius(s, n)?,
            };
            on_row(&row);
            Ok(row)
        },
    )
}

/// The largest duty `n` of `rows` (`(n, ρ)`, in increasing `n`) such that every row up to it is
/// stable (`ρ < 1`), or `None` if the first is unstable. Rows after the first unstable one are
/// not considered, even if some are stable again.
pub fn max_stable_in(rows: impl IntoIterator<Item = (f64, f64)>) -> Option<f64> {
    rows.into_iter()
        .take_while(|&(_, rho)| rho < 1.0)
        .last()
        .map(|(n, _)| n)
}

/// For each stiffness, the largest duty `n` on `setup`'s `1/P` grid such that every duty from
/// `0` to `n` is stable (`ρ < 1`), or `None` if pure impedance (`n = 0`) is unstable already.
/// Duties above the first unstable one are not considered, even if some are stable again.
pub fn max_stable_duty(
    setup: &MassSetup,
    stiffnesses: &[f64],
) -> Result<Vec<Option<f64>>, ParamError> {
    let period = setup.sim.timing.switching_period();
    let delay = setup.sim.sensor.delay;
    let rows = rho_grid(setup, stiffnesses, Duties::Grid, &[period], &[delay])?;
    let per_ke = setup.sim.timing.period_samples as usize + 1;
    Ok(rows
        .chunks(per_ke)
        .map(|c| max_stable_in(c.iter().map(|r| (r.duty, r.rho_exact))))
        .collect())
}
