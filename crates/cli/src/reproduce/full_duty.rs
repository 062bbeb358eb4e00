//! 2a. What `n = 1` means: pure admittance, or admittance with the thesis's per-period reset
//! (thesis §2.6.2, §2.7 figs 2.9–2.10, §4.3 fig 4.8).

use super::Ctx;
use super::experiments::claim;
use super::nominal::Plant;
use super::report::{FigureRef, Section, Table};
use anyhow::{Result, anyhow};
use impadm::control::FullDuty;
use impadm::train::Spread;
use impadm_plot::{Figure, Panel, Series, save_figure};
use rayon::prelude::*;

const SEMANTICS: [FullDuty; 2] = [FullDuty::Admittance, FullDuty::Reset];

/// `J` of the hybrid at `n = 1` (infinite if the run did not finish).
fn cost_at(plant: Plant, ke: f64, full_duty: FullDuty, seed: u64) -> Result<f64> {
    plant.cost(ke, 1.0, |t| t.full_duty = full_duty, seed, 0.5)
}

/// `ρ` of the period map at `n = 1`.
fn rho_at(plant: Plant, ke: f64, full_duty: FullDuty) -> Result<f64> {
    plant.rho(ke, 1.0, |t| t.full_duty = full_duty)
}

/// The lowest stiffness with `ρ ≥ 1` in `[lo, hi]`, to 1 N/m, assuming one crossing
/// (`None` if `ρ(hi) < 1`).
fn first_unstable(plant: Plant, full_duty: FullDuty, lo: f64, hi: f64) -> Result<Option<f64>> {
    if rho_at(plant, hi, full_duty)? < 1.0 {
        return Ok(None);
    }
    let (mut a, mut b) = (lo, hi);
    while b - a > 1.0 {
        let m = 0.5 * (a + b);
        if rho_at(plant, m, full_duty)? < 1.0 {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(Some(b))
}

/// Per-seed costs at `ke`: `[admittance, reset]`, each over `seeds`.
fn costs(plant: Plant, ke: f64, seeds: &[u64]) -> Result<[Vec<f64>; 2]> {
    let run = |fd: FullDuty| -> Result<Vec<f64>> {
        seeds
            .par_iter()
            .map(|&seed| cost_at(plant, ke, fd, seed))
            .collect()
    };
    Ok([run(FullDuty::Admittance)?, run(FullDuty::Reset)?])
}

/// Paired comparison on the same noise: (median adm, median reset, seeds where reset is lower).
fn compare(c: &[Vec<f64>; 2]) -> (f64, f64, usize) {
    let wins = c[0].iter().zip(&c[1]).filter(|(a, r)| r < a).count();
    (Spread::of(&c[0]).median, Spread::of(&c[1]).median, wins)
}

/// `±x.x %` of `reset` against `adm`.
fn change(adm: f64, reset: f64) -> String {
    format!("{:+.1} %", 100.0 * (reset / adm - 1.0))
}

/// A plant's `ρ(k_e)` at `n = 1`: the stiffnesses, and `ρ` without and with the reset.
type RhoCurve = (Plant, Vec<f64>, [Vec<f64>; 2]);

fn rho_figure(curves: &[RhoCurve], png: &std::path::Path) -> Result<()> {
    let panels: Vec<Panel> = curves
        .iter()
        .map(|(plant, ks, rho)| Panel {
            y_label: format!("{}: ρ at n = 1", plant.label()),
            series: vec![
                Series::new("pure admittance (default)", ks.clone(), rho[0].clone()),
                Series::new("with the reset", ks.clone(), rho[1].clone()),
                Series {
                    dashed: true,
                    ..Series::new("ρ = 1", ks.clone(), vec![1.0; ks.len()])
                },
            ],
            y_range: None,
        })
        .chain(std::iter::once(Panel {
            y_label: "ρ(reset) − ρ(pure admittance)".into(),
            series: curves
                .iter()
                .map(|(plant, ks, rho)| {
                    Series::new(
                        plant.label(),
                        ks.clone(),
                        rho[1].iter().zip(&rho[0]).map(|(r, a)| r - a).collect(),
                    )
                })
                .collect(),
            y_range: None,
        }))
        .collect();
    let fig = Figure {
        title: "Spectral radius of the period map at n = 1, δ = 20 ms, T_d = 2 ms".into(),
        x_label: "k_e (N/m)".into(),
        panels,
        size: Some((900, 900)),
    };
    save_figure(&fig, png, &png.with_extension("svg")).map_err(|e| anyhow!("{e}"))
}

/// 2a. The reset at `n = 1`.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "full_duty";
    let dir = ctx.section_dir(id)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let mut s = Section {
        id: id.into(),
        title: "2a. What n = 1 means: the reset every period".into(),
        figures_of_thesis: "§2.6.2, §2.7 (figs 2.9–2.10), §4.3 (fig 4.8)".into(),
        text: format!(
            "In the thesis a hybrid period with n = 1 is not quite pure admittance: at every period boundary the impedance law acts for one instant, which restarts the admittance model from the transfer (eq 2.12–2.14). impadm offers both readings ([controller] full_duty = \"admittance\", the default, or \"reset\"; docs/MODEL.md). Here both run at n = 1 on the thesis's nominal plants, on {n} fresh noise seeds ({a} … {b}) with the same noise for both (paired), and their period maps are compared (δ = 20 ms, T_d = 2 ms, Coulomb friction and noise off, the linear viscous friction kept; the mass's map exact, the arm's linearised about its steady state). The default stays pure admittance: the reset helps the 1-DOF mass in stiff contact and changes little in soft contact, and it is worse on the arm in soft contact (docs/ARM_SOFT_CONTACT.md).",
            n = seeds.len(),
            a = seeds.first().copied().unwrap_or(0),
            b = seeds.last().copied().unwrap_or(0),
        ),
        ..Section::default()
    };
    let stiffnesses: &[f64] = if ctx.quick {
        &[10.0, 3200.0]
    } else {
        &[10.0, 100.0, 300.0, 1000.0, 3200.0]
    };
    let mut table = Table {
        caption: format!(
            "J at n = 1 (median over {} seeds, m² s) without and with the reset",
            seeds.len()
        ),
        header: vec![
            "plant".into(),
            "k_e (N/m)".into(),
            "pure admittance".into(),
            "with the reset".into(),
            "change".into(),
            "seeds where the reset is lower".into(),
        ],
        rows: Vec::new(),
    };
    let mut at = std::collections::HashMap::new();
    for plant in [Plant::Mass, Plant::Arm] {
        for &ke in stiffnesses {
            let (adm, reset, wins) = compare(&costs(plant, ke, &seeds)?);
            table.rows.push(vec![
                plant.label().into(),
                format!("{ke}"),
                format!("{adm:.3e}"),
                format!("{reset:.3e}"),
                change(adm, reset),
                format!("{wins}/{}", seeds.len()),
            ]);
            at.insert((plant.label(), ke as u64), (adm, reset, wins));
        }
    }
    s.tables.push(table);
    // Period maps: ρ(k_e) at n = 1 for both readings, and where each first reaches 1.
    let grid: Vec<f64> = if ctx.quick {
        vec![1000.0, 3200.0, 6000.0, 10000.0]
    } else {
        (1..=40).map(|i| 500.0 * f64::from(i)).collect()
    };
    let mut curves = Vec::new();
    let mut boundary = Vec::new();
    for plant in [Plant::Mass, Plant::Arm] {
        let rho: Vec<Vec<f64>> = SEMANTICS
            .iter()
            .map(|&fd| grid.par_iter().map(|&k| rho_at(plant, k, fd)).collect())
            .collect::<Result<_>>()?;
        // Bisect between the last stable and the first unstable grid stiffness.
        let first: Vec<Option<f64>> = SEMANTICS
            .iter()
            .zip(&rho)
            .map(|(&fd, r)| match r.iter().position(|&x| x >= 1.0) {
                Some(0) => Ok(Some(grid[0])),
                Some(i) => first_unstable(plant, fd, grid[i - 1], grid[i]),
                None => first_unstable(plant, fd, grid[grid.len() - 1], 40000.0),
            })
            .collect::<Result<_>>()?;
        boundary.push((plant, first));
        curves.push((plant, grid.clone(), [rho[0].clone(), rho[1].clone()]));
    }
    rho_figure(&curves, &dir.join("rho_full_duty.png"))?;
    s.figures.push(FigureRef {
        svg: format!("{id}/rho_full_duty.svg"),
        png: format!("{id}/rho_full_duty.png"),
        caption: "ρ of the period map at n = 1: pure admittance and with the reset".into(),
    });
    let k_text =
        |k: Option<f64>| k.map_or("none up to 40 000 N/m".into(), |k| format!("{k:.0} N/m"));
    let mut rows = Vec::new();
    for (plant, first) in &boundary {
        let (_, ks, rho) = curves
            .iter()
            .find(|c| c.0 == *plant)
            .expect("a curve per plant");
        let lower = rho[0].iter().zip(&rho[1]).filter(|(a, r)| r < a).count();
        rows.push(vec![
            plant.label().into(),
            k_text(first[0]),
            k_text(first[1]),
            format!("{lower} of {}", ks.len()),
        ]);
        let label = plant.label();
        let soft = at[&(label, 10)];
        let stiff = at[&(label, 3200)];
        let majority = seeds.len() * 4 / 5;
        s.claims.push(claim(
            &format!("{label}: at 10 N/m the reset makes n = 1 better than pure admittance (§4.3, fig 4.8): lower median J and lower J on at least 80 % of the seeds."),
            "At 10 N/m (fig 4.8) the state reset every 20 ms, from the switch to impedance, makes the hybrid better than pure admittance (paraphrased).",
            format!(
                "median J {:.3e} with the reset vs {:.3e} without ({}); lower on {}/{} seeds",
                soft.1, soft.0, change(soft.0, soft.1), soft.2, seeds.len()
            ),
            soft.1 < soft.0 && soft.2 >= majority,
        ));
        let rho3200 = |fd: usize| rho_at(*plant, 3200.0, SEMANTICS[fd]);
        let (r0, r1) = (rho3200(0)?, rho3200(1)?);
        s.claims.push(claim(
            &format!("{label}: the reset makes n = 1 better behaved than pure admittance in stiff contact (3200 N/m, figs 2.9–2.10): lower median J, lower J on at least 80 % of the seeds, and faster decay (lower ρ)."),
            "Figs 2.9 and 2.10 show admittance control made more stable inside the hybrid by the reset (paraphrased).",
            format!(
                "median J {:.3e} with the reset vs {:.3e} without ({}), lower on {}/{} seeds; ρ {r1:.4} vs {r0:.4}",
                stiff.1, stiff.0, change(stiff.0, stiff.1), stiff.2, seeds.len()
            ),
            stiff.1 < stiff.0 && stiff.2 >= majority && r1 < r0,
        ));
        s.claims.push(claim(
            &format!("{label}: the reset enlarges the stable range of n = 1 (§2.6.2): the first unstable stiffness is higher with the reset."),
            "At n = 1 the hybrid is admittance control with a reset, and the reset makes it more stable than pure admittance (paraphrased).",
            format!(
                "first k_e with ρ ≥ 1 at n = 1: {} with the reset, {} without; ρ lower with the reset at {lower} of {} grid stiffnesses",
                k_text(first[1]), k_text(first[0]), ks.len()
            ),
            match (first[0], first[1]) {
                (Some(a), Some(r)) => r > a,
                (Some(_), None) => true,
                _ => false,
            },
        ));
    }
    s.tables.push(Table {
        caption: "Stability of n = 1 (δ = 20 ms, T_d = 2 ms)".into(),
        header: vec![
            "plant".into(),
            "first unstable k_e, pure admittance".into(),
            "first unstable k_e, with the reset".into(),
            "grid stiffnesses where the reset lowers ρ".into(),
        ],
        rows,
    });
    Ok(s)
}
