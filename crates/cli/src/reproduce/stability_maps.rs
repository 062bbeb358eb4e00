//! 8. Stability maps of the switched system (thesis §2.6.2, §4.2).

use super::Ctx;
use super::experiments::*;
use super::report::{FigureRef, Section};
use anyhow::Result;

/// Runs `impadm stability` for one plant into `<section>/stability_<plant>/` and returns its
/// `summary.json`. Quick mode writes a coarse config of its own.
pub fn stability_plant(ctx: &Ctx, section: &str, plant: &str) -> Result<serde_json::Value> {
    let dir = ctx.section_dir(section)?.join(format!("stability_{plant}"));
    let config = if ctx.quick {
        let (setup, stiff) = match plant {
            "mass" => (
                "plant = \"mass\"\nmass = { viscous = 0.0, coulomb = 0.0 }",
                "{ from = 500, to = 10000, step = 500, include = [3200] }",
            ),
            _ => (
                "plant = \"arm\"\narm = { viscous = 0.0, coulomb = 0.0 }",
                "{ from = 1000, to = 10000, step = 1500, include = [3200] }",
            ),
        };
        let text = format!(
            "title = \"{plant}, quick grid\"\n[setup]\n{setup}\n[grid]\nstiffness = {stiff}\nduty = \"grid\"\nperiods = [0.01, 0.02, 0.04]\ndelays = [0.0, 0.002]\n"
        );
        let p = ctx
            .section_dir(section)?
            .join(format!("stability_{plant}_quick.toml"));
        std::fs::write(&p, text)?;
        p
    } else {
        ctx.data(&format!("configs/stability_{plant}.toml"))
    };
    let bar = ctx.task(&format!("grid points of the stability map of {plant}"), 1);
    crate::stability::run_counted(
        &crate::stability::Args {
            config,
            out: Some(dir.clone()),
            threads: None,
            quiet: true,
            allow_large: false,
        },
        Some(&bar),
    )?;
    Ok(serde_json::from_str(&std::fs::read_to_string(
        dir.join("summary.json"),
    )?)?)
}

/// The map of `summary` for period `period` and delay `delay`.
fn stability_map(
    summary: &serde_json::Value,
    period: f64,
    delay: f64,
) -> Option<&serde_json::Value> {
    summary["maps"].as_array()?.iter().find(|m| {
        (m["period"].as_f64().unwrap_or(-1.0) - period).abs() < 1e-12
            && (m["delay"].as_f64().unwrap_or(-1.0) - delay).abs() < 1e-12
    })
}

/// 8. Stability maps of the switched system (thesis §2.6.2, §4.2).
pub fn stability_maps(ctx: &Ctx) -> Result<Section> {
    let id = "stability";
    let mut s = Section {
        id: id.into(),
        title: "8. Stability of the switched system".into(),
        figures_of_thesis: "§2.6.2 (statements attributed to Ott et al.), §4.2 eq 4.6; no figure".into(),
        text: "With friction and noise off and a fixed n, the closed loop over one switching period is a linear map of its complete state (plant, the force sensor's delay line, the admittance model); its spectral radius ρ decides stability. `impadm stability` computes it from the simulator's own step code — exactly for the mass, linearised about its steady state for the arm — over stiffness, n, the switching period δ and the force delay. The heat maps show ρ per period with the ρ = 1 contour; the curves show the largest n stable from 0 upwards. docs/stability.md has the method, the tables and eq 4.6's (delay-free, continuous-time) comparison.".into(),
        ..Section::default()
    };
    for plant in ["mass", "arm"] {
        let label = if plant == "mass" { "1-DOF" } else { "arm" };
        let summary = stability_plant(ctx, id, plant)?;
        s.figures.push(FigureRef {
            svg: format!("{id}/stability_{plant}/max_stable_duty.svg"),
            png: format!("{id}/stability_{plant}/max_stable_duty.png"),
            caption: format!("{label}: largest stable n per stiffness, per δ and T_d"),
        });
        for delay in [0.0, 0.002] {
            let ms = (delay * 1e3) as u32;
            s.figures.push(FigureRef {
                svg: format!("{id}/stability_{plant}/rho_period20ms_delay{ms}ms.svg"),
                png: format!("{id}/stability_{plant}/rho_period20ms_delay{ms}ms.png"),
                caption: format!("{label}: ρ per period over (k_e, n), δ = 20 ms, T_d = {ms} ms"),
            });
        }
        let periods: Vec<f64> = if ctx.quick {
            vec![0.01, 0.02, 0.04]
        } else {
            vec![0.005, 0.01, 0.02, 0.04]
        };
        // The duty grid is 1/P, finer for longer periods: compare the stable share of each map.
        let shares: Vec<f64> = periods
            .iter()
            .map(|&p| {
                stability_map(&summary, p, 0.002).map_or(0.0, |m| {
                    m["stable_points"].as_f64().unwrap_or(0.0)
                        / m["points"].as_f64().unwrap_or(1.0).max(1.0)
                })
            })
            .collect();
        s.claims.push(claim(
            &format!("{label}: the stable region shrinks as the switching period δ grows (§2.6.2, after Ott et al.)."),
            "The stability region of the system decreases as δ increases.",
            format!(
                "stable share of the (k_e, n) grid at T_d = 2 ms for δ = {}: {}",
                periods.iter().map(|p| format!("{:.0} ms", p * 1e3)).collect::<Vec<_>>().join(", "),
                shares.iter().map(|x| format!("{:.1} %", 100.0 * x)).collect::<Vec<_>>().join(", ")
            ),
            shares.windows(2).all(|w| w[1] <= w[0] + 1e-12) && shares.first() > shares.last(),
        ));
        let m = stability_map(&summary, 0.02, 0.002);
        let first: Vec<(f64, Option<f64>)> = m
            .and_then(|m| m["first_unstable_stiffness"].as_array())
            .map(|a| {
                a.iter()
                    .map(|x| {
                        (
                            x["duty"].as_f64().unwrap_or(f64::NAN),
                            x["stiffness"].as_f64(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        let at_one = first
            .iter()
            .find(|(n, _)| (*n - 1.0).abs() < 1e-9)
            .and_then(|x| x.1);
        let earliest = first.iter().all(|(_, k)| match (k, at_one) {
            (Some(k), Some(k1)) => *k >= k1,
            (None, _) => true,
            (Some(_), None) => false,
        });
        s.claims.push(claim(
            &format!("{label}: instabilities appear in stiff environments with n close to 1: n = 1 is the first duty to lose stability as k_e rises (§2.6.2)."),
            "Instabilities can occur in very stiff environments with n close to one.",
            format!(
                "δ = 20 ms, T_d = 2 ms: first unstable k_e — n = 1: {}; n = 0: {}",
                at_one.map_or("none on the grid".into(), |k| format!("{k} N/m")),
                first.first().and_then(|x| x.1).map_or("none on the grid".into(), |k| format!("{k} N/m"))
            ),
            at_one.is_some() && earliest,
        ));
        let at3200 = m
            .and_then(|m| m["max_stable_duty"].as_array())
            .and_then(|a| {
                a.iter()
                    .find(|x| (x["stiffness"].as_f64().unwrap_or(0.0) - 3200.0).abs() < 1e-9)
            })
            .and_then(|x| x["duty"].as_f64());
        s.claims.push(claim(
            &format!("{label}: with δ = 20 ms and the 2 ms delay every n is stable up to 3200 N/m, the top of the training range (§2.7)."),
            "Taking into account the stability analysis results, the selected value for δ is 20 ms.",
            format!("largest stable n at 3200 N/m: {}", at3200.map_or("—".into(), |n| format!("{n:.2}"))),
            at3200.is_some_and(|n| n >= 1.0 - 1e-9),
        ));
    }
    Ok(s)
}
