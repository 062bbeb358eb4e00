//! Sweeps: a scenario over a grid of key values (`impadm sweep`, `impadm.sweep` in Python) —
//! the grid, each point's result, and for a stiffness × duty grid the optimal fixed duty per
//! stiffness (thesis §4.3, figs 4.7 and 5.8). The CLI adds threads, files and plots.

mod batch;
mod files;
mod grid;

pub use batch::{Engine, lane_runs, run_points};

pub use files::{
    AxisSummary, OptimalSummary, PointRow, RunRow, Summary, Timing, parse_label, points_csv,
    stiffness_duty_rows,
};
pub use grid::{Axis, Grid, MAX_POINTS};

use crate::{Scenario, Setup};
use anyhow::{Context, Result, bail};
use impadm::control::ControllerSpec;
use impadm::policy::Policy;
use impadm::sim::Outcome;

/// The grid keys that make a stiffness × duty grid.
pub const STIFFNESS: &str = "environment.stiffness";
pub const DUTY: &str = "controller.duty";

/// One grid point's result.
pub struct PointResult {
    /// Each run's outcome, in scenario order.
    pub outcomes: Vec<Outcome>,
}

impl PointResult {
    /// Whether every run finished.
    pub fn stable(&self) -> bool {
        self.outcomes.iter().all(|o| o.stable() && o.cost.is_some())
    }

    /// The worst of the runs' labels (converged < oscillating < diverging < diverged < failed).
    pub fn label(&self) -> impadm::RunLabel {
        self.outcomes
            .iter()
            .map(|o| o.label)
            .max()
            .unwrap_or(impadm::RunLabel::Converged)
    }

    /// `J` summed over the runs in scenario order, `+∞` if any run did not finish.
    pub fn cost(&self) -> f64 {
        if self.stable() {
            self.outcomes.iter().filter_map(|o| o.cost).sum()
        } else {
            f64::INFINITY
        }
    }
}

/// Runs every run of one point with no observer.
pub fn run_point(scenario: &Scenario) -> Result<PointResult> {
    let outcomes = scenario
        .runs
        .iter()
        .map(|run| {
            let outcome = match &run.setup {
                Setup::Mass(s) => s.run_spec(&run.controller, &mut ()),
                Setup::Arm(s) => s.run_spec(&run.controller, &mut ()),
            };
            outcome.with_context(|| format!("run \"{}\"", run.name))
        })
        .collect::<Result<_>>()?;
    Ok(PointResult { outcomes })
}

/// A duty axis must reach every run: a pure controller would ignore the duty silently.
pub fn check_duty_axis(grid: &Grid, first: &Scenario) -> Result<()> {
    for a in &grid.axes {
        let (path, one_run) = a.path();
        if one_run || path != ["controller", "duty"] {
            continue;
        }
        for r in &first.runs {
            if !matches!(r.controller, ControllerSpec::Hybrid(Policy::Fixed(_))) {
                bail!(
                    "--grid {}: run \"{}\" is {}, not a hybrid with a fixed duty, so the duty would have no effect",
                    a.arg,
                    r.name,
                    r.controller.label()
                );
            }
        }
    }
    Ok(())
}

/// The runs' names, as in the first point; `run<i>` if they change across the grid (a run
/// named after its controller).
pub fn run_names(points: &[Scenario]) -> Vec<String> {
    let names: Vec<String> = points[0].runs.iter().map(|r| r.name.clone()).collect();
    let same = points.iter().all(|p| {
        p.runs.len() == names.len() && p.runs.iter().zip(&names).all(|(r, n)| &r.name == n)
    });
    if same {
        names
    } else {
        (0..names.len()).map(|i| format!("run{i}")).collect()
    }
}

/// The cost map and its optimum, if the grid is exactly stiffness × duty with numbers.
pub fn stiffness_duty(
    grid: &Grid,
    results: &[PointResult],
) -> Option<(CostMap, Vec<Optimum>, Vec<f64>)> {
    let costs: Vec<f64> = results.iter().map(PointResult::cost).collect();
    files::stiffness_duty_costs(grid, &costs)
}

/// The cost of a stiffness × duty grid on sorted axes.
pub struct CostMap {
    /// Stiffnesses `k_e` (N/m), ascending.
    pub stiffness: Vec<f64>,
    /// Duties `n`, ascending.
    pub duty: Vec<f64>,
    /// `cost[i_duty][i_stiffness]`: `J` summed over the runs (m² s), `+∞` if any run diverged.
    pub cost: Vec<Vec<f64>>,
}

/// One row of `optimal.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Optimum {
    /// `k_e` (N/m).
    pub stiffness: f64,
    /// The duty of least cost; the smaller duty on a tie.
    pub duty: f64,
    /// Its cost (m² s).
    pub cost: f64,
}

/// The ranks that sort `v` ascending: `order[r]` is the index of the `r`-th smallest value.
pub fn ascending(v: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    order
}

impl CostMap {
    /// The optimum per stiffness, and the stiffnesses where no duty was stable.
    pub fn optimal(&self) -> (Vec<Optimum>, Vec<f64>) {
        let mut best = Vec::new();
        let mut none = Vec::new();
        for (ik, &k) in self.stiffness.iter().enumerate() {
            // Strictly smaller wins, so a tie keeps the smaller duty (duties ascend).
            let mut pick: Option<(f64, f64)> = None;
            for (&n, row) in self.duty.iter().zip(&self.cost) {
                let c = row[ik];
                if c.is_finite() && pick.is_none_or(|(_, b)| c < b) {
                    pick = Some((n, c));
                }
            }
            match pick {
                Some((duty, cost)) => best.push(Optimum {
                    stiffness: k,
                    duty,
                    cost,
                }),
                None => none.push(k),
            }
        }
        (best, none)
    }
}

/// `optimal.csv`: columns exactly `stiffness,duty,cost`, readable as a map policy.
pub fn optimal_csv(rows: &[Optimum]) -> String {
    let mut s = String::from("stiffness,duty,cost\n");
    for r in rows {
        s.push_str(&format!("{},{},{:e}\n", r.stiffness, r.duty, r.cost));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_go_to_the_smaller_duty_and_unstable_cells_are_skipped() {
        let inf = f64::INFINITY;
        let map = CostMap {
            stiffness: vec![10.0, 20.0, 30.0],
            duty: vec![0.0, 0.5, 1.0],
            cost: vec![
                vec![3.0, inf, inf],
                vec![1.0, 2.0, inf],
                vec![1.0, 1.0, inf],
            ],
        };
        let (rows, none) = map.optimal();
        assert_eq!(
            rows,
            vec![
                Optimum {
                    stiffness: 10.0,
                    duty: 0.5,
                    cost: 1.0
                },
                Optimum {
                    stiffness: 20.0,
                    duty: 1.0,
                    cost: 1.0
                },
            ]
        );
        assert_eq!(none, vec![30.0]);
        assert_eq!(
            optimal_csv(&rows),
            "stiffness,duty,cost\n10,0.5,1e0\n20,1,1e0\n"
        );
        let parsed = crate::weights::parse_map_csv(&optimal_csv(&rows)).unwrap();
        assert_eq!(
            parsed.points().collect::<Vec<_>>(),
            vec![(10.0, 0.5), (20.0, 1.0)]
        );
    }

    #[test]
    fn ascending_ranks() {
        assert_eq!(ascending(&[3.0, 1.0, 2.0]), vec![1, 2, 0]);
    }
}
