//! The optimal fixed duty per stiffness (thesis §4.3, figs 4.7 and 5.8) from a stiffness × duty
//! grid, its map file and its plots.

use anyhow::Result;
use impadm_plot::{Figure, Heatmap, Panel, Series, save_figure, save_heatmap};
use std::path::Path;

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

/// The overlay / curve of the optimal duty.
fn curve(rows: &[Optimum]) -> Series {
    Series::new(
        "optimal fixed n",
        rows.iter().map(|r| r.stiffness).collect(),
        rows.iter().map(|r| r.duty).collect(),
    )
}

/// Thesis fig 4.7: `J` over `(k_e, n)` on a log colour scale, unstable cells grey, the optimal
/// duty on top.
pub fn save_cost_map(
    title: &str,
    map: &CostMap,
    rows: &[Optimum],
    png: &Path,
    svg: &Path,
) -> Result<()> {
    let heat = Heatmap {
        title: format!("{title} — J over (k_e, n)"),
        x_label: "environment stiffness k_e (N/m)".into(),
        y_label: "duty cycle n".into(),
        z_label: "J summed over runs (m² s)".into(),
        x: map.stiffness.clone(),
        y: map.duty.clone(),
        z: map.cost.clone(),
        log_scale: true,
        overlays: vec![curve(rows)],
        missing_label: "unstable (a run diverged)".into(),
        ..Heatmap::default()
    };
    save_heatmap(&heat, png, svg)?;
    Ok(())
}

/// Thesis fig 5.8: the optimal fixed duty against stiffness.
pub fn save_optimal_curve(title: &str, rows: &[Optimum], png: &Path, svg: &Path) -> Result<()> {
    let fig = Figure {
        title: format!("{title} — optimal fixed n"),
        x_label: "environment stiffness k_e (N/m)".into(),
        panels: vec![Panel {
            y_label: "optimal duty n*".into(),
            series: vec![curve(rows)],
            y_range: Some((-0.05, 1.05)),
        }],
        size: Some((1000, 420)),
    };
    save_figure(&fig, png, svg)?;
    Ok(())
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
        let parsed = impadm_scenario::weights::parse_map_csv(&optimal_csv(&rows)).unwrap();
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
