//! The plots of the optimal fixed duty per stiffness (thesis §4.3, figs 4.7 and 5.8); the map
//! itself is `impadm_scenario::sweep`.

use anyhow::Result;
use impadm_plot::{Figure, Heatmap, Panel, Series, save_figure, save_heatmap};
use impadm_scenario::sweep::Optimum;
pub use impadm_scenario::sweep::{CostMap, optimal_csv};
use std::path::Path;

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
