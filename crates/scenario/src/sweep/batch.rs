//! A sweep's points on the lane kernels ([`impadm::train::kernel::simulate_lanes`]) wherever
//! they reproduce the scalar simulator, the rest one run at a time ([`run_point`]).
//!
//! A point goes to the kernels when every one of its runs does
//! ([`impadm::train::kernel::lane_duty_of`]: no safety guard, no sensor glitch, the bilateral
//! spring, a constant stiffness, the switching hybrid with `n = 1` pure admittance, and a fixed
//! duty, pure impedance or admittance, or a network). Its row is then what [`run_point`] gives
//! but for the costs' rounding (about 1e-12 relative on the mass, 1e-10 on the arm): the same
//! stability, the same labels.

use super::{PointRow, RunRow, run_point};
use crate::{Scenario, Setup};
use anyhow::Result;
use impadm::train::SimdPath;
use impadm::train::kernel::{LaneDuty, lane_duty_of, simulate_lanes};
use impadm::train::set::PlantTemplate;
use rayon::prelude::*;

/// How a sweep's runs are simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Engine {
    /// On the lane kernels where they apply, else on the scalar simulator.
    #[default]
    Lanes,
    /// Every run on the scalar simulator (the reference).
    Scalar,
}

/// The kernels' duties of a point's runs with their setups, if they can run all of them.
pub fn lane_runs(point: &Scenario) -> Option<Vec<(PlantTemplate, LaneDuty)>> {
    point
        .runs
        .iter()
        .map(|r| {
            let t = match &r.setup {
                Setup::Mass(s) => PlantTemplate::Mass(s.clone()),
                Setup::Arm(s) => PlantTemplate::Arm(s.clone()),
            };
            lane_duty_of(&t, &r.controller).map(|d| (t, d))
        })
        .collect()
}

/// Every point's row, in order, on rayon's current pool; `done(n)` is called as `n` more runs
/// finish (a progress count). An error is the point's first failing run's, as [`run_point`]
/// gives it.
pub fn run_points(
    points: &[Scenario],
    engine: Engine,
    done: &(dyn Fn(usize) + Sync),
) -> Vec<Result<PointRow>> {
    let lanes: Vec<Option<Vec<(PlantTemplate, LaneDuty)>>> = match engine {
        Engine::Lanes => points.par_iter().map(lane_runs).collect(),
        Engine::Scalar => vec![None; points.len()],
    };
    let batched: Vec<(PlantTemplate, LaneDuty)> =
        lanes.iter().flatten().flatten().cloned().collect();
    let mut outcomes = simulate_lanes(&batched, SimdPath::detect(), done).into_iter();
    let mut rows: Vec<Option<Result<PointRow>>> = lanes
        .iter()
        .map(|l| {
            l.as_ref().map(|runs| {
                Ok(PointRow {
                    runs: runs
                        .iter()
                        .map(|_| {
                            let o = outcomes.next().expect("one outcome per batched run");
                            RunRow {
                                cost: o.cost,
                                stable: o.stable(),
                                label: o.label,
                            }
                        })
                        .collect(),
                })
            })
        })
        .collect();
    let scalar: Vec<(usize, Result<PointRow>)> = rows
        .par_iter()
        .enumerate()
        .filter(|(_, r)| r.is_none())
        .map(|(i, _)| {
            let row = run_point(&points[i]).map(|r| PointRow::from(&r));
            done(points[i].runs.len());
            (i, row)
        })
        .collect();
    for (i, r) in scalar {
        rows[i] = Some(r);
    }
    rows.into_iter()
        .map(|r| r.expect("every point run"))
        .collect()
}
