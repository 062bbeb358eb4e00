//! Section 3: the recommended adaptive hybrid against fixed controllers at fixed stiffnesses
//! (figs 6.1 to 6.9), one figure run per stiffness on a fresh noise seed, and the thesis's
//! sentences checked over [`super::heldout::SEEDS`] (via `fresh_seeds::seeds`).

use super::Ctx;
use super::experiments::{claim, cost_table, mean_duty, named, run_scenario_with};
use super::fresh_seeds::{self, Study, duties};
use super::heldout::targets;
use super::report::{Section, Table};
use anyhow::Result;
use impadm_scenario::PlantKind;

/// The largest |error along the wall| of a run (m).
fn max_tangential(r: &crate::simulate::RunResult) -> f64 {
    r.trace
        .column("tangential_error")
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
}

/// The section.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "trained";
    let seeds = fresh_seeds::seeds(ctx);
    let mut s = Section {
        id: id.into(),
        title: "3. The trained adaptive hybrid against fixed controllers".into(),
        figures_of_thesis: "figs 6.1–6.4 (1-DOF), 6.5–6.8 (arm), 6.9 (joint angles)".into(),
        text: format!(
            "The recommended networks (weights/mass, weights/arm; docs/TRAINING.md) run against pure impedance, pure admittance, the hybrid with the per-stiffness optimal fixed n read from the map of `impadm sweep`, and the hybrid with the best fixed n found by search for this very run. None of 10, 700, 2100 and 3200 N/m is a training stiffness. Each figure is one run on noise seed {a}, which no training used (the thesis's figures are runs on its training noise). The claims are checked on {n} fresh seeds ({a} … {b}) per stiffness: each seed runs the network, the pure controllers and every fixed n of the 0.05 grid on the same noise; the best fixed n is the one with the lowest median J over those seeds. The duty panel shows n(t) as the network chooses it once per switching period.",
            a = seeds[0],
            b = seeds[seeds.len() - 1],
            n = seeds.len()
        ),
        ..Section::default()
    };
    let mut summary = Vec::new();
    for plant in [PlantKind::Mass, PlantKind::Arm] {
        let (name, label) = match plant {
            PlantKind::Mass => ("mass", "1-DOF"),
            PlantKind::Arm => ("arm", "arm"),
        };
        let figs: &[(u32, &str)] = match plant {
            PlantKind::Mass => &[(10, "6.1"), (700, "6.2"), (2100, "6.3"), (3200, "6.4")],
            PlantKind::Arm => &[(10, "6.5"), (700, "6.6"), (2100, "6.7"), (3200, "6.8")],
        };
        let (target_win, target_ratio) = targets(plant);
        let mut studies: Vec<(u32, Study)> = Vec::new();
        let mut means = Vec::new();
        let mut tangential = Vec::new();
        for (ke, fig) in figs {
            let rel = format!(
                "scenarios/fig{}_{name}_neural_ke{ke}.toml",
                fig.replace('.', "_")
            );
            let caption = format!(
                "Fig. {fig} — {label}, k_e = {ke} N/m (noise seed {})",
                seeds[0]
            );
            let (r, f) = run_scenario_with(ctx, id, &rel, &caption, true)?;
            s.figures.extend(f);
            s.tables.push(cost_table(&caption, &r));
            if let Some(a) = named(&r, "adaptive") {
                means.push((*ke, mean_duty(a)));
                if plant == PlantKind::Arm {
                    tangential.push((*ke, max_tangential(a)));
                }
            }
            let study = fresh_seeds::study(ctx, &rel, &seeds)?;
            summary.push(fresh_seeds::row(&format!("{label}, {ke} N/m"), &study));
            studies.push((*ke, study));
        }
        let n = seeds.len();
        let wins: Vec<String> = studies
            .iter()
            .map(|(k, st)| format!("{k} N/m: {}/{n}", st.wins_over(&[0, duties().len() - 1])))
            .collect();
        s.claims.push(claim(
            &format!("{label}: the adaptive hybrid beats both pure controllers in at least {:.0} % of fresh-seed runs at 10, 700, 2100 and 3200 N/m (§6.1).", 100.0 * target_win),
            "In any case it improves the performance of the pure impedance and admittance control. (Read per run; the threshold leaves room for runs where a pure controller and the policy act alike and the noise decides.)",
            format!("seeds beating both: {}", wins.join(", ")),
            studies.iter().all(|(_, st)| st.share_beating_both() >= target_win),
        ));
        let ratios: Vec<String> = studies
            .iter()
            .map(|(k, st)| {
                format!(
                    "{k} N/m: {:.2} (best fixed n = {:.2})",
                    st.ratio_to_best_fixed(),
                    duties()[st.best_fixed()]
                )
            })
            .collect();
        s.claims.push(claim(
            &format!("{label}: the adaptive hybrid is comparable to the best fixed n at each stiffness — median J within {target_ratio}× (§6.1)."),
            "An error response comparable to the one with the best fixed n, at the extremes and in the middle of the range. (\"Comparable\" quantified as 1.25× for the 1-DOF mass and 1.35× for the arm, about the quartile spread of J over noise seeds at one stiffness.)",
            format!("median J_adaptive / median J_best fixed n: {}", ratios.join(", ")),
            studies.iter().all(|(_, st)| st.ratio_to_best_fixed() <= target_ratio),
        ));
        let best_n = |k: u32| {
            studies
                .iter()
                .find(|(kk, _)| *kk == k)
                .map_or(f64::NAN, |(_, st)| duties()[st.best_fixed()])
        };
        match plant {
            PlantKind::Mass => {
                let within = means.iter().all(|(k, m)| (m - best_n(*k)).abs() <= 0.1);
                s.claims.push(claim(
                    "1-DOF: the network's n settles near the best fixed n at each stiffness — its mean n within 0.1 (two grid steps) of the best fixed n (§6.1).",
                    "The n trend sets itself near the best fixed n: about 1 at 10 N/m, around 0.8 at 700 N/m, … about 0.4 at 3200 N/m.",
                    means
                        .iter()
                        .map(|(k, m)| format!("{k} N/m: mean n {m:.2}, best fixed {:.2}", best_n(*k)))
                        .collect::<Vec<_>>()
                        .join("; "),
                    within,
                ));
            }
            PlantKind::Arm => {
                let soft = means.first().map_or(f64::NAN, |m| m.1);
                s.claims.push(claim(
                    "Arm: in soft contact (10 N/m) the network chooses pure admittance — mean n ≥ 0.975, i.e. n = 1 after the 20-sample quantisation (§6.1).",
                    "For the 2 d.o.f. system n starts from 1 in the soft environment and jumps between values as the stiffness increases. (On the arm one impedance sample per period costs about 10× at 10 N/m: docs/ARM_SOFT_CONTACT.md.)",
                    format!("mean n at 10 N/m: {soft:.3} (best fixed n there: {:.2})", best_n(10)),
                    soft >= 0.975,
                ));
                let (k_max, t_max) = tangential
                    .iter()
                    .copied()
                    .fold((0, 0.0f64), |a, b| if b.1 > a.1 { b } else { a });
                s.claims.push(claim(
                    "Arm: along the wall the adaptive hybrid's largest error is around 1 mm (0.3–3 mm) and occurs in the stiffest wall (§6.1).",
                    "Along the wall the maximum measured error is around 1 mm, and it occurs in stiff environment.",
                    format!(
                        "largest |t̂·(p − p_0)| of the adaptive runs: {}",
                        tangential
                            .iter()
                            .map(|(k, t)| format!("{k} N/m: {:.2} mm", t * 1e3))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                    (0.3e-3..3e-3).contains(&t_max) && k_max == 3200,
                ));
            }
        }
    }
    s.tables.insert(
        0,
        Table {
            caption: format!(
                "Adaptive hybrid vs fixed controllers on {} fresh noise seeds (J in m² s; step 0 → 0.5 m)",
                seeds.len()
            ),
            header: fresh_seeds::header("plant, k_e"),
            rows: summary,
        },
    );
    Ok(s)
}
