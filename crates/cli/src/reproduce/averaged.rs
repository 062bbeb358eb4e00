//! 2b. Averaged control against switching (thesis §2.6.1): `F = (1 − n) F_imp + n F_adm` at
//! every sample, the alternative the thesis argues against, on its stability and its cost.

use super::Ctx;
use super::experiments::claim;
use super::nominal::Plant;
use super::report::{FigureRef, Section, Table};
use anyhow::{Result, anyhow};
use impadm::control::Mixing;
use impadm::train::Spread;
use impadm_plot::{Figure, Panel, Series, save_figure};
use rayon::prelude::*;

const MIXINGS: [Mixing; 2] = [Mixing::Switch, Mixing::Average];

/// The first stiffness of `grid` with `ρ ≥ 1` for `mixing` at `duty`, refined by bisection to
/// 1 N/m against the grid point before it (`None`: stable on the whole grid).
fn first_unstable(plant: Plant, duty: f64, mixing: Mixing, grid: &[f64]) -> Result<Option<f64>> {
    let rho: Vec<f64> = grid
        .par_iter()
        .map(|&k| plant.rho(k, duty, |t| t.mixing = mixing))
        .collect::<Result<_>>()?;
    let Some(i) = rho.iter().position(|&r| r >= 1.0) else {
        return Ok(None);
    };
    if i == 0 {
        return Ok(Some(grid[0]));
    }
    let (mut a, mut b) = (grid[i - 1], grid[i]);
    while b - a > 1.0 {
        let m = 0.5 * (a + b);
        if plant.rho(m, duty, |t| t.mixing = mixing)? < 1.0 {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(Some(b))
}

fn k_text(k: Option<f64>, top: f64) -> String {
    k.map_or(format!("none up to {top:.0}"), |k| format!("{k:.0}"))
}

/// 2b. Averaged control.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "averaged";
    let dir = ctx.section_dir(id)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let duties: &[f64] = if ctx.quick {
        &[0.4, 0.8]
    } else {
        &[0.2, 0.4, 0.6, 0.8]
    };
    let stiffnesses: &[f64] = if ctx.quick {
        &[10.0, 3200.0]
    } else {
        &[10.0, 1300.0, 3200.0]
    };
    let grid: Vec<f64> = if ctx.quick {
        vec![1000.0, 4000.0, 10_000.0, 20_000.0]
    } else {
        (1..=40).map(|i| 500.0 * f64::from(i)).collect()
    };
    let top = grid[grid.len() - 1];
    let mut s = Section {
        id: id.into(),
        title: "2b. Averaged control against switching".into(),
        figures_of_thesis: "§2.6.1 (after Ott et al.)".into(),
        text: format!(
            "The thesis sets switching apart from averaging the two laws, F = (1 − n) F_imp + n F_adm, citing Ott et al.: in the averaged controller the low-gain impedance law disturbs the high-gain admittance loop, and stability is lost with respect to pure admittance. impadm runs averaged control as a controller of its own ([controller] kind = \"averaged\", docs/MODEL.md §9a): at every sample the impedance law and an uninterrupted admittance model both run, and the drive applies the mix, with the servo's share evaluated at the plant rate like the servo itself. Its limits n = 0 and n = 1 are the pure controllers bit for bit. Below, the stability of both at the same n (period maps as in section 2a: δ = 20 ms, T_d = 2 ms, Coulomb friction and noise off; the mass's exact, the arm's linearised; the first unstable stiffness searched on 500 … {top:.0} N/m and refined to 1 N/m) and their costs on {n} fresh noise seeds ({a} … {b}), J summed over steps of +0.5 m and −0.5 m, the same noise for both (paired).",
            n = seeds.len(),
            a = seeds.first().copied().unwrap_or(0),
            b = seeds.last().copied().unwrap_or(0),
        ),
        ..Section::default()
    };
    // Stability: the first unstable stiffness of each mixing at each n, and pure admittance's.
    let mut rows = Vec::new();
    let mut first = std::collections::HashMap::new();
    for plant in [Plant::Mass, Plant::Arm] {
        let adm = first_unstable(plant, 1.0, Mixing::Switch, &grid)?;
        first.insert((plant.label(), 100), (adm, adm));
        for &n in duties {
            let sw = first_unstable(plant, n, Mixing::Switch, &grid)?;
            let av = first_unstable(plant, n, Mixing::Average, &grid)?;
            first.insert((plant.label(), (n * 100.0).round() as u32), (sw, av));
            rows.push(vec![
                plant.label().into(),
                format!("{n:.1}"),
                k_text(sw, top),
                k_text(av, top),
                k_text(adm, top),
            ]);
        }
    }
    s.tables.push(Table {
        caption: "First unstable stiffness (N/m): switching and averaging at the same n, and pure admittance (n = 1)".into(),
        header: vec![
            "plant".into(),
            "n".into(),
            "switching".into(),
            "averaged".into(),
            "pure admittance".into(),
        ],
        rows,
    });
    // ρ(k_e) at n = 0.6 for both, and pure admittance, as a figure.
    let curve_n = if ctx.quick { 0.4 } else { 0.6 };
    let mut panels = Vec::new();
    for plant in [Plant::Mass, Plant::Arm] {
        let series: Vec<Series> = [
            (format!("switching, n = {curve_n}"), curve_n, Mixing::Switch),
            (format!("averaged, n = {curve_n}"), curve_n, Mixing::Average),
            ("pure admittance".to_string(), 1.0, Mixing::Switch),
        ]
        .into_iter()
        .map(|(name, n, m)| {
            let rho: Vec<f64> = grid
                .par_iter()
                .map(|&k| plant.rho(k, n, |t| t.mixing = m))
                .collect::<Result<_>>()?;
            Ok(Series::new(&name, grid.clone(), rho))
        })
        .chain(std::iter::once(Ok(Series {
            dashed: true,
            ..Series::new("ρ = 1", grid.clone(), vec![1.0; grid.len()])
        })))
        .collect::<Result<_>>()?;
        panels.push(Panel {
            y_label: format!("{}: ρ", plant.label()),
            series,
            y_range: None,
        });
    }
    let png = dir.join("rho_averaged.png");
    save_figure(
        &Figure {
            title: "Spectral radius of the period map: switching against averaging".into(),
            x_label: "k_e (N/m)".into(),
            panels,
            size: Some((900, 800)),
        },
        &png,
        &png.with_extension("svg"),
    )
    .map_err(|e| anyhow!("{e}"))?;
    s.figures.push(FigureRef {
        svg: format!("{id}/rho_averaged.svg"),
        png: format!("{id}/rho_averaged.png"),
        caption: format!(
            "ρ of the period map at n = {curve_n}, switching and averaged, with pure admittance"
        ),
    });
    // Costs: median over the seeds of J(+0.5) + J(−0.5), paired.
    let mut table = Table {
        caption: format!(
            "J (median over {} seeds of J(+0.5 m) + J(−0.5 m), m² s): switching and averaging",
            seeds.len()
        ),
        header: vec![
            "plant".into(),
            "k_e (N/m)".into(),
            "n".into(),
            "switching".into(),
            "averaged".into(),
            "seeds where switching is lower".into(),
        ],
        rows: Vec::new(),
    };
    let mut best = std::collections::HashMap::new();
    let mut pure = std::collections::HashMap::new();
    for plant in [Plant::Mass, Plant::Arm] {
        for &ke in stiffnesses {
            let median_at = |n: f64| -> Result<f64> {
                let j: Vec<f64> = seeds
                    .par_iter()
                    .map(|&seed| -> Result<f64> {
                        let switch = |t: &mut impadm::Timing| t.mixing = Mixing::Switch;
                        Ok(plant.cost(ke, n, switch, seed, 0.5)?
                            + plant.cost(ke, n, switch, seed, -0.5)?)
                    })
                    .collect::<Result<_>>()?;
                Ok(Spread::of(&j).median)
            };
            let (imp, adm) = (median_at(0.0)?, median_at(1.0)?);
            for (name, j) in [("0 (pure impedance)", imp), ("1 (pure admittance)", adm)] {
                table.rows.push(vec![
                    plant.label().into(),
                    format!("{ke}"),
                    name.into(),
                    format!("{j:.3e}"),
                    format!("{j:.3e}"),
                    "—".into(),
                ]);
            }
            let mut averaged_costs = Vec::new();
            let mut best_sw = (f64::INFINITY, 0.0);
            let mut best_av = (f64::INFINITY, 0.0);
            for &n in duties {
                let per: Vec<[f64; 2]> = seeds
                    .par_iter()
                    .map(|&seed| -> Result<[f64; 2]> {
                        let j = |m| -> Result<f64> {
                            let mix = |t: &mut impadm::Timing| t.mixing = m;
                            Ok(plant.cost(ke, n, mix, seed, 0.5)?
                                + plant.cost(ke, n, mix, seed, -0.5)?)
                        };
                        Ok([j(MIXINGS[0])?, j(MIXINGS[1])?])
                    })
                    .collect::<Result<_>>()?;
                let sw: Vec<f64> = per.iter().map(|p| p[0]).collect();
                let av: Vec<f64> = per.iter().map(|p| p[1]).collect();
                let (ms, ma) = (Spread::of(&sw).median, Spread::of(&av).median);
                averaged_costs.push(ma);
                let wins = per.iter().filter(|p| p[0] < p[1]).count();
                if ms < best_sw.0 {
                    best_sw = (ms, n);
                }
                if ma < best_av.0 {
                    best_av = (ma, n);
                }
                table.rows.push(vec![
                    plant.label().into(),
                    format!("{ke}"),
                    format!("{n:.1}"),
                    format!("{ms:.3e}"),
                    format!("{ma:.3e}"),
                    format!("{wins}/{}", seeds.len()),
                ]);
            }
            best.insert((plant.label(), ke as u64), (best_sw, best_av));
            // Whether averaged J at every n is nearer (in ratio) pure admittance's than pure
            // impedance's, and the largest ratio to admittance's.
            let nearer = averaged_costs
                .iter()
                .all(|j| (j / adm).ln().abs() < (j / imp).ln().abs());
            let ratio = averaged_costs
                .iter()
                .map(|j| (j / adm).max(adm / j))
                .fold(1.0_f64, f64::max);
            pure.insert((plant.label(), ke as u64), (nearer, ratio));
        }
    }
    s.tables.push(table);
    for plant in [Plant::Mass, Plant::Arm] {
        let label = plant.label();
        let adm = first[&(label, 100)].0;
        let below: Vec<String> = duties
            .iter()
            .map(|&n| {
                let av = first[&(label, (n * 100.0).round() as u32)].1;
                format!("n = {n:.1}: {}", k_text(av, top))
            })
            .collect();
        let less_stable = duties.iter().all(|&n| {
            let av = first[&(label, (n * 100.0).round() as u32)].1;
            match (av, adm) {
                (Some(a), Some(p)) => a < p,
                (Some(_), None) => true,
                _ => false,
            }
        });
        s.claims.push(claim(
            &format!("{label}: averaged control is less stable than pure admittance (§2.6.1): at every n tested its first unstable stiffness is lower."),
            "In the averaged control the impedance controller, with its low gain, disturbs the high-gain admittance controller, which depletes the stability with respect to pure admittance (paraphrased, after Ott et al.).",
            format!(
                "first unstable k_e of averaged control: {}; pure admittance: {} N/m",
                below.join(", "),
                k_text(adm, top)
            ),
            less_stable,
        ));
        let cmp: Vec<String> = duties
            .iter()
            .map(|&n| {
                let (sw, av) = first[&(label, (n * 100.0).round() as u32)];
                format!("n = {n:.1}: {} vs {}", k_text(sw, top), k_text(av, top))
            })
            .collect();
        let switch_more = duties.iter().all(|&n| {
            let (sw, av) = first[&(label, (n * 100.0).round() as u32)];
            match (sw, av) {
                (None, Some(_)) => true,
                (Some(a), Some(b)) => a > b,
                _ => false,
            }
        });
        s.claims.push(claim(
            &format!("{label}: switching is more stable than averaging at the same n (§2.6.1): its first unstable stiffness is higher at every n tested."),
            "The switching approach is different from averaging the control effort, which does not give good results (paraphrased).",
            format!("first unstable k_e, switching vs averaged (N/m): {}", cmp.join("; ")),
            switch_more,
        ));
        let lines: Vec<String> = stiffnesses
            .iter()
            .map(|&ke| {
                let ((js, ns), (ja, na)) = best[&(label, ke as u64)];
                format!(
                    "{ke} N/m: switching {js:.3e} (n = {ns:.1}) vs averaged {ja:.3e} (n = {na:.1})"
                )
            })
            .collect();
        // Every stiffness tested, soft contact included: the thesis's sentence has no exception.
        let better = stiffnesses.iter().all(|&ke| {
            let ((js, _), (ja, _)) = best[&(label, ke as u64)];
            js < ja
        });
        s.claims.push(claim(
            &format!("{label}: averaged control does not give results as good as switching (§2.6.1): at every stiffness tested the best switching n has a lower median J than the best averaged n."),
            "Averaged control does not provide good results (paraphrased, after Ott et al.).",
            format!("best over n = {}: {}", duties.iter().map(|n| format!("{n:.1}")).collect::<Vec<_>>().join(", "), lines.join("; ")),
            better,
        ));
        // What the mechanism predicts: the stiff servo dominates any mix, so averaged control
        // behaves as admittance for every n > 0.
        let spread: Vec<String> = stiffnesses
            .iter()
            .map(|&ke| format!("{ke} N/m: {:.2}×", pure[&(label, ke as u64)].1))
            .collect();
        let nearer_j = stiffnesses.iter().all(|&ke| pure[&(label, ke as u64)].0);
        let nearer_k = duties.iter().all(|&n| {
            let (sw, av) = first[&(label, (n * 100.0).round() as u32)];
            match (sw, av, adm) {
                (Some(sw), Some(av), Some(p)) => (av - p).abs() < (av - sw).abs(),
                (None, Some(_), Some(_)) => true,
                _ => false,
            }
        });
        s.claims.push(claim(
            &format!("{label}: averaged control does not interpolate between the laws, it behaves as admittance (the high-gain servo dominates the mix): at every n and stiffness tested its median J is nearer, in ratio, pure admittance's than pure impedance's, and its first unstable stiffness nearer pure admittance's than switching's at the same n."),
            "In the averaged control the impedance controller with its low gain works as a disturbance to the high-gain admittance controller (paraphrased).",
            format!(
                "averaged J against pure admittance's, largest ratio over n: {}; first unstable stiffness: see the table",
                spread.join(", ")
            ),
            nearer_j && nearer_k,
        ));
    }
    Ok(s)
}
