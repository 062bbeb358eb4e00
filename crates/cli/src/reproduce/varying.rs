//! 4. Time-varying stiffness (figs 6.10–6.15, and two arm profiles within the training range).

use super::Ctx;
use super::experiments::*;
use super::report::{Section, Table};
use anyhow::Result;

/// 4. Time-varying stiffness (figs 6.10–6.15).
pub fn time_varying(ctx: &Ctx) -> Result<Section> {
    let mut s = Section {
        id: "varying".into(),
        title: "4. Time-varying stiffness".into(),
        figures_of_thesis: "figs 6.10–6.15".into(),
        text: "The thesis shows these experiments only as plots, so each profile is defined in a shipped scenario file. (a) scenarios/fig6_10_mass_piecewise.toml: k_e jumps 10 → 3000 → 300 → 2000 N/m every 2 s while the command makes unit steps up and down every second. (b) scenarios/fig6_12_mass_exponential.toml: one unit step; k_e starts stiff (3000 N/m), relaxes exponentially (τ = 0.15 s) to a soft 10 N/m from t = 1 s, then back to 3000 N/m from t = 2.5 s. (c) scenarios/fig6_14_arm_exponential.toml: the arm starts at 4500 N/m (outside the training range), softening exponentially to 300 N/m, with a 0.7 m step (larger than the 0.5 m trained). The map run knows k_e(t) and uses the optimal fixed n of the current stiffness; the adaptive network does not know k_e.".into(),
        ..Section::default()
    };
    let files = [
        (
            "scenarios/fig6_10_mass_piecewise.toml",
            "Figs 6.10–6.11 — 1-DOF, piecewise-constant k_e, unit steps",
        ),
        (
            "scenarios/fig6_12_mass_exponential.toml",
            "Figs 6.12–6.13 — 1-DOF, exponential k_e, one unit step",
        ),
        (
            "scenarios/fig6_14_arm_exponential.toml",
            "Figs 6.14–6.15 — arm, from 4500 N/m exponentially softer, 0.7 m step",
        ),
        (
            "scenarios/varying_arm_piecewise.toml",
            "Arm, piecewise-constant k_e (10 → 3000 → 300 → 2000 N/m), 0.5 m steps",
        ),
        (
            "scenarios/varying_arm_drift.toml",
            "Arm, k_e drifting 3000 → 10 → 3000 N/m, one 0.5 m step",
        ),
    ];
    let res = compare_all(ctx, &mut s, &files, false)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let mut rows = Vec::new();
    for ((rel, caption), (_, r)) in files.iter().zip(&res) {
        let (b, text) = beats_both(r);
        let within_range = !rel.contains("fig6_14");
        let study = super::fresh_seeds::study(ctx, rel, &seeds)?;
        rows.push(super::fresh_seeds::row(caption, &study));
        let target = if rel.contains("_arm_") { 0.8 } else { 0.9 };
        let best = study.best_fixed();
        let n = seeds.len();
        if within_range {
            s.claims.push(claim(
                &format!("{caption}: on fresh noise seeds the adaptive hybrid beats both pure controllers in at least {:.0} % of runs, and its median J is below that of the best single fixed n for this profile (§6.2).", 100.0 * target),
                "The adaptive system follows the variation of the stiffness, with admittance-like accuracy when soft and impedance-like stability when stiff. (A profile within the training range; the best single fixed n knows the profile in advance.)",
                format!(
                    "{}/{n} seeds beat both; median J {:.3e} vs best fixed n = {:.2}: {:.3e} (ratio {:.2}, {}/{n} seeds beat it)",
                    study.wins_over(&[0, study.fixed.len() - 1]),
                    study.adaptive_spread().median,
                    super::fresh_seeds::duties()[best],
                    study.fixed_spread(best).median,
                    study.ratio_to_best_fixed(),
                    study.wins_over(&[best]),
                ),
                study.share_beating_both() >= target && study.ratio_to_best_fixed() < 1.0,
            ));
        } else {
            s.claims.push(claim(
                &format!("{caption}: the adaptive hybrid beats both pure controllers (§6.2; starts outside the training range)."),
                "The adaptive system follows the variation, with admittance-like accuracy when soft and impedance-like stability when stiff.",
                format!("seed {}: {text}; fresh seeds: {}/{n} beat both", seeds[0], study.wins_over(&[0, study.fixed.len() - 1])),
                b && study.share_beating_both() >= target,
            ));
        }
    }
    s.tables.insert(
        0,
        Table {
            caption: format!(
                "Time-varying stiffness on {} fresh noise seeds (J in m² s)",
                seeds.len()
            ),
            header: super::fresh_seeds::header("profile"),
            rows,
        },
    );
    Ok(s)
}
