//! A sweep's files, shared by `impadm sweep` (the CLI), `impadm.sweep` and `impadm.ray.sweep`
//! (Python): each point's [`PointRow`] (what the files need of its runs' outcomes, small enough
//! to ship between processes), `points.csv` ([`points_csv`]), `optimal.csv`
//! ([`optimal_csv`](super::optimal_csv)) and `summary.json` ([`Summary`]). One writer, so a
//! sweep split over a Ray cluster and gathered gives the same bytes as one run on one machine.

use super::{CostMap, DUTY, Grid, Optimum, PointResult, STIFFNESS, ascending};
use crate::PlantKind;
use impadm::RunLabel;
use serde::Serialize;
use std::collections::BTreeMap;

/// What the files need of one run's outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunRow {
    /// `J` (m² s), `None` if the run did not finish.
    pub cost: Option<f64>,
    /// Whether the run finished without a fault ([`impadm::sim::Outcome::stable`]).
    pub stable: bool,
    /// How the run behaved.
    pub label: RunLabel,
}

/// What the files need of one grid point: its runs, in scenario order.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRow {
    /// Each run's row.
    pub runs: Vec<RunRow>,
}

impl From<&PointResult> for PointRow {
    fn from(r: &PointResult) -> Self {
        Self {
            runs: r
                .outcomes
                .iter()
                .map(|o| RunRow {
                    cost: o.cost,
                    stable: o.stable(),
                    label: o.label,
                })
                .collect(),
        }
    }
}

impl PointRow {
    /// Whether every run finished (as [`PointResult::stable`]).
    pub fn stable(&self) -> bool {
        self.runs.iter().all(|o| o.stable && o.cost.is_some())
    }

    /// The worst of the runs' labels (as [`PointResult::label`]).
    pub fn label(&self) -> RunLabel {
        self.runs
            .iter()
            .map(|o| o.label)
            .max()
            .unwrap_or(RunLabel::Converged)
    }

    /// `J` summed over the runs in scenario order, `+∞` if any did not finish (as
    /// [`PointResult::cost`]).
    pub fn cost(&self) -> f64 {
        if self.stable() {
            self.runs.iter().filter_map(|o| o.cost).sum()
        } else {
            f64::INFINITY
        }
    }

    /// Run `k`'s cost as the files give it: `+∞` unless it finished without a fault.
    pub fn run_cost(&self, k: usize) -> f64 {
        let o = &self.runs[k];
        o.cost.filter(|_| o.stable).unwrap_or(f64::INFINITY)
    }
}

/// A label from its name ([`RunLabel::as_str`]).
pub fn parse_label(s: &str) -> Option<RunLabel> {
    RunLabel::ALL.into_iter().find(|l| l.as_str() == s)
}

/// A number for the CSV: shortest round-trip form, `inf` for a diverged run.
fn num(v: Option<f64>) -> String {
    match v {
        Some(c) if c.is_finite() => format!("{c:e}"),
        _ => "inf".into(),
    }
}

/// `points.csv`: the grid values, `cost`, `stable`, `label` (the worst run's), then `cost_<run>`
/// and `label_<run>` per run; one row per grid point, in grid order.
pub fn points_csv(grid: &Grid, run_names: &[String], rows: &[PointRow]) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = grid.axes.iter().map(|a| a.key.clone()).collect();
    header.extend([
        "cost".to_string(),
        "stable".to_string(),
        "label".to_string(),
    ]);
    header.extend(run_names.iter().map(|n| format!("cost_{n}")));
    header.extend(run_names.iter().map(|n| format!("label_{n}")));
    w.write_record(&header).expect("writing to memory");
    for (i, r) in rows.iter().enumerate() {
        let mut rec: Vec<String> = grid
            .coords(i)
            .iter()
            .zip(&grid.axes)
            .map(|(&j, a)| a.labels[j].clone())
            .collect();
        rec.push(num(Some(r.cost())));
        rec.push(r.stable().to_string());
        rec.push(r.label().as_str().to_string());
        rec.extend(r.runs.iter().map(|o| num(o.cost.filter(|_| o.stable))));
        rec.extend(r.runs.iter().map(|o| o.label.as_str().to_string()));
        w.write_record(&rec).expect("writing to memory");
    }
    w.into_inner().expect("writing to memory")
}

/// The cost map and its optimum from each point's cost (in grid order), if the grid is exactly
/// stiffness × duty with numbers ([`stiffness_duty`](super::stiffness_duty) of the points' rows).
pub fn stiffness_duty_rows(
    grid: &Grid,
    rows: &[PointRow],
) -> Option<(CostMap, Vec<Optimum>, Vec<f64>)> {
    let costs: Vec<f64> = rows.iter().map(PointRow::cost).collect();
    stiffness_duty_costs(grid, &costs)
}

/// The cost map and its optimum from each point's cost, in grid order.
pub(super) fn stiffness_duty_costs(
    grid: &Grid,
    costs: &[f64],
) -> Option<(CostMap, Vec<Optimum>, Vec<f64>)> {
    if grid.axes.len() != 2 {
        return None;
    }
    let find = |key: &str| grid.axes.iter().position(|a| a.key == key);
    let (ak, an) = (find(STIFFNESS)?, find(DUTY)?);
    let (ks, ns) = (grid.axes[ak].numbers()?, grid.axes[an].numbers()?);
    let (ok, on) = (ascending(&ks), ascending(&ns));
    // rank[i] = position of value i in ascending order
    let rank = |order: &[usize]| {
        let mut r = vec![0; order.len()];
        for (pos, &i) in order.iter().enumerate() {
            r[i] = pos;
        }
        r
    };
    let (rk, rn) = (rank(&ok), rank(&on));
    let mut cost = vec![vec![f64::INFINITY; ks.len()]; ns.len()];
    for (i, &c) in costs.iter().enumerate() {
        let x = grid.coords(i);
        cost[rn[x[an]]][rk[x[ak]]] = c;
    }
    let map = CostMap {
        stiffness: ok.iter().map(|&i| ks[i]).collect(),
        duty: on.iter().map(|&i| ns[i]).collect(),
        cost,
    };
    let (rows, none) = map.optimal();
    Some((map, rows, none))
}

/// One grid axis in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct AxisSummary {
    /// The scenario key.
    pub key: String,
    /// The `--grid` argument.
    pub arg: String,
    /// Its number of values.
    pub count: usize,
    /// Its values as written in points.csv.
    pub values: Vec<String>,
}

/// The optimum in `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct OptimalSummary {
    /// `optimal.csv`, unless no stiffness had a stable duty.
    pub file: Option<String>,
    /// Rows of optimal.csv.
    pub stiffnesses: usize,
    /// Stiffnesses left out of it.
    pub stiffnesses_without_a_stable_duty: Vec<f64>,
    /// How a tie is broken.
    pub tie_break: &'static str,
}

/// `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// The version that wrote it.
    pub impadm_version: &'static str,
    /// The scenario file, as given.
    pub scenario: String,
    /// The scenario's title (else the file's stem).
    pub title: String,
    /// The plant of the first run.
    pub plant: PlantKind,
    /// The runs of every point, whose J add up to its cost.
    pub runs: Vec<String>,
    /// The grid's axes.
    pub grid: Vec<AxisSummary>,
    /// The `--set` overrides.
    pub set: Vec<String>,
    /// Grid points.
    pub points: usize,
    /// Points whose runs all finished.
    pub stable_points: usize,
    /// The others.
    pub unstable_points: usize,
    /// Points per label (a point's label is its worst run's).
    pub labels: BTreeMap<&'static str, usize>,
    /// Runs simulated.
    pub runs_simulated: usize,
    /// Worker threads (for a Ray sweep: the CPUs of the cluster's workers used).
    pub threads: usize,
    /// Seconds spent simulating.
    pub simulation_time_s: f64,
    /// Seconds from start to the written results.
    pub wall_time_s: f64,
    /// Runs per second of simulation time.
    pub runs_per_second: f64,
    /// The optimum of a stiffness × duty grid.
    pub optimal: Option<OptimalSummary>,
}

/// The numbers of a sweep that are not its results: where it ran and how long it took.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    /// Worker threads (or CPUs).
    pub threads: usize,
    /// Seconds spent simulating.
    pub simulation_time_s: f64,
    /// Seconds from start to the written results (0 until known).
    pub wall_time_s: f64,
}

impl Summary {
    /// The summary of a sweep of `scenario` (as given, with its title and plant) over `grid`
    /// with the overrides `set`, whose points gave `rows`.
    #[allow(clippy::too_many_arguments)] // the summary's independent parts
    pub fn new(
        scenario: String,
        title: String,
        plant: PlantKind,
        run_names: &[String],
        grid: &Grid,
        set: &[String],
        rows: &[PointRow],
        timing: Timing,
    ) -> Self {
        let optimum = stiffness_duty_rows(grid, rows);
        let runs = rows.len() * run_names.len();
        Summary {
            impadm_version: env!("CARGO_PKG_VERSION"),
            scenario,
            title,
            plant,
            runs: run_names.to_vec(),
            grid: grid
                .axes
                .iter()
                .map(|a| AxisSummary {
                    key: a.key.clone(),
                    arg: a.arg.clone(),
                    count: a.len(),
                    values: a.labels.clone(),
                })
                .collect(),
            set: set.to_vec(),
            points: rows.len(),
            stable_points: rows.iter().filter(|r| r.stable()).count(),
            unstable_points: rows.iter().filter(|r| !r.stable()).count(),
            labels: RunLabel::ALL
                .iter()
                .map(|&l| (l.as_str(), rows.iter().filter(|r| r.label() == l).count()))
                .collect(),
            runs_simulated: runs,
            threads: timing.threads,
            simulation_time_s: timing.simulation_time_s,
            wall_time_s: timing.wall_time_s,
            runs_per_second: runs as f64 / timing.simulation_time_s.max(1e-9),
            optimal: optimum.as_ref().map(|(_, rows, none)| OptimalSummary {
                file: (!rows.is_empty()).then(|| "optimal.csv".into()),
                stiffnesses: rows.len(),
                stiffnesses_without_a_stable_duty: none.clone(),
                tie_break: "the smaller duty",
            }),
        }
    }

    /// `summary.json`'s text: pretty JSON and a newline.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary serialises") + "\n"
    }
}
