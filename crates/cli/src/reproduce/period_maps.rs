//! 2c. The optimal-n map's dependence on the switching period δ (thesis remark at fig 4.7; issue
//! 12 item 7).

use super::Ctx;
use super::experiments::*;
use super::report::{FigureRef, Section, Table};
use anyhow::Result;
use impadm_plot::{Figure, Panel, Series, save_figure};

/// The switching periods compared (s): half, the thesis's, and twice it.
const PERIODS: [f64; 3] = [0.01, 0.02, 0.04];

/// Sweeps one plant's ±0.5 m steps at switching period `period` over stiffness × the duties
/// that period can realise (multiples of `T/δ`) into `<section>/<plant>_<ms>ms/`; returns
/// `optimal.csv`'s rows and `points.csv`'s (stiffness, duty, cost).
fn sweep_at(
    ctx: &Ctx,
    section: &str,
    plant: &str,
    period: f64,
) -> Result<(Vec<Point3>, Vec<Point3>)> {
    let ms = (period * 1e3).round() as u32;
    let dir = ctx.section_dir(section)?.join(format!("{plant}_{ms}ms"));
    let ke = if ctx.quick {
        "10:3210:400"
    } else {
        "10:3210:100"
    };
    // T = 1 ms: the quantiser's step is T/δ.
    let step = 1e-3 / period;
    let bar = ctx.task(
        &format!("grid points of the {plant} sweep at δ = {ms} ms"),
        1,
    );
    crate::sweep::run_counted(
        &crate::sweep::Args {
            scenario: ctx.data(&format!("scenarios/sweep_{plant}_steps.toml")),
            grid: vec![
                format!("environment.stiffness={ke}"),
                format!("controller.duty=0:1:{step}"),
            ],
            out: Some(dir.clone()),
            set: vec![format!("controller.period={period}")],
            threads: None,
            quiet: true,
            allow_large: false,
            scalar: false,
        },
        Some(&bar),
    )?;
    read_sweep(&dir)
}

/// 2c. The optimal fixed n per stiffness at δ = 10, 20 and 40 ms.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "period";
    let mut s = Section {
        id: id.into(),
        title: "2c. The optimal n depends on the switching period δ".into(),
        figures_of_thesis: "the remark after fig 4.7 (no figure)".into(),
        text: "Section 2's sweep (J summed over a +0.5 m and a −0.5 m step, pure impedance at n = 0, pure admittance at n = 1) repeated with the switching period δ = 10, 20 and 40 ms, each over the duties its quantiser can realise (multiples of T/δ: steps 0.1, 0.05 and 0.025) and k_e = 10 … 3210 N/m in steps of 100 N/m (400 in quick mode), on the lane kernels. Everything else is the nominal setup; the sensor noise is the same seed at every δ. Section 8 shows how δ changes the stable region; this one how it changes the best n inside it.".into(),
        ..Section::default()
    };
    for plant in ["mass", "arm"] {
        let label = if plant == "mass" { "1-DOF" } else { "arm" };
        let mut maps = Vec::new();
        for &p in &PERIODS {
            let (opt, points) = sweep_at(ctx, id, plant, p)?;
            maps.push((p, opt, points));
        }
        let stiffness: Vec<f64> = maps[0].1.iter().map(|o| o.0).collect();
        let series: Vec<Series> = maps
            .iter()
            .enumerate()
            .map(|(i, (p, opt, _))| Series {
                color: Some(i),
                ..Series::new(
                    format!("δ = {:.0} ms", p * 1e3),
                    opt.iter().map(|o| o.0).collect(),
                    opt.iter().map(|o| o.1).collect(),
                )
            })
            .collect();
        let dir = ctx.section_dir(id)?;
        let name = format!("optimal_duty_{plant}");
        save_figure(
            &Figure {
                title: format!(
                    "{label}: the optimal fixed n per stiffness at three switching periods"
                ),
                x_label: "k_e (N/m)".into(),
                panels: vec![Panel {
                    y_label: "n*".into(),
                    series,
                    y_range: Some((-0.02, 1.02)),
                }],
                size: None,
            },
            &dir.join(format!("{name}.png")),
            &dir.join(format!("{name}.svg")),
        )?;
        s.figures.push(FigureRef {
            svg: format!("{id}/{name}.svg"),
            png: format!("{id}/{name}.png"),
            caption: format!("{label}: the optimal fixed n per stiffness, δ = 10, 20, 40 ms"),
        });
        // The map's values at the same stiffnesses, and J at the optimum.
        let at = |opt: &[Point3], ke: f64| {
            opt.iter()
                .find(|o| (o.0 - ke).abs() < 1e-9)
                .copied()
                .unwrap_or((ke, f64::NAN, f64::NAN))
        };
        let shown: Vec<f64> = stiffness
            .iter()
            .copied()
            .enumerate()
            .filter(|(i, _)| ctx.quick || i % 4 == 0 || *i + 1 == stiffness.len())
            .map(|(_, k)| k)
            .collect();
        s.tables.push(Table {
            caption: format!("{label}: optimal fixed n and its J (m² s) per switching period"),
            header: [
                "k_e (N/m)",
                "n* (10 ms)",
                "n* (20 ms)",
                "n* (40 ms)",
                "J (10 ms)",
                "J (20 ms)",
                "J (40 ms)",
            ]
            .map(String::from)
            .to_vec(),
            rows: shown
                .iter()
                .map(|&k| {
                    let r: Vec<Point3> = maps.iter().map(|m| at(&m.1, k)).collect();
                    let mut row = vec![format!("{k}")];
                    row.extend(r.iter().map(|x| format!("{:.3}", x.1)));
                    row.extend(r.iter().map(|x| format!("{:.3e}", x.2)));
                    row
                })
                .collect(),
        });
        // The remark: the mapping changes with δ. Measured as the largest difference of n*
        // between δ = 10 and 40 ms over the stiffnesses, against the coarsest quantisation (0.1).
        let (mut worst, mut worst_k, mut differ) = (0.0_f64, 0.0, 0usize);
        for &k in &stiffness {
            let d = (at(&maps[0].1, k).1 - at(&maps[2].1, k).1).abs();
            if d > 0.1 + 1e-9 {
                differ += 1;
            }
            if d > worst {
                worst = d;
                worst_k = k;
            }
        }
        s.claims.push(claim(
            &format!("{label}: the optimal-n map changes with the switching period: between δ = 10 and 40 ms n* differs by more than the coarser quantiser's step (0.1) somewhere in 10 … 3210 N/m."),
            "Considering the same stiffness range, the mapping can vary if different δ periods are chosen (remark at fig 4.7).",
            format!(
                "largest |n*(10 ms) − n*(40 ms)| = {worst:.3} at {worst_k} N/m; more than 0.1 at {differ} of {} stiffnesses",
                stiffness.len()
            ),
            worst > 0.1 + 1e-9,
        ));
        // What the choice of δ costs: J at each period's own optimum, summed over the stiffnesses.
        let totals: Vec<f64> = maps.iter().map(|m| m.1.iter().map(|o| o.2).sum()).collect();
        s.tables.push(Table {
            caption: format!(
                "{label}: Σ J(n*) over the stiffnesses (m² s), each period with its own optimal n"
            ),
            header: ["δ = 10 ms", "δ = 20 ms", "δ = 40 ms"]
                .map(String::from)
                .to_vec(),
            rows: vec![totals.iter().map(|t| format!("{t:.4e}")).collect()],
        });
    }
    Ok(s)
}
