//! 6. Specialised training at one known stiffness (fig 6.21).

use super::Ctx;
use super::experiments::*;
use super::report::Section;
use anyhow::Result;

/// 6. Specialised training at one known stiffness (fig 6.21).
pub fn specialised(ctx: &Ctx) -> Result<Section> {
    let mut s = Section {
        id: "specialised".into(),
        title: "6. Specialised training at a known stiffness".into(),
        figures_of_thesis: "fig 6.21".into(),
        text: "A network trained for one known stiffness, 1600 N/m (weights/mass_specialised_1600/weights.json), against the hybrid with the best fixed n for that stiffness and the network trained over the whole range.".into(),
        ..Section::default()
    };
    let res = compare_all(
        ctx,
        &mut s,
        &[(
            "scenarios/fig6_21_mass_specialised_ke1600.toml",
            "Fig. 6.21 — 1-DOF, k_e = 1600 N/m",
        )],
        true,
    )?;
    let r = &res[0].1;
    let (a, b) = (
        j_of(r, "adaptive (trained at 1600"),
        j_of(r, "hybrid, best fixed"),
    );
    let seeds = super::fresh_seeds::seeds(ctx);
    let (studies, table) = super::fresh_seeds::studies(
        ctx,
        &[(
            "scenarios/fig6_21_mass_specialised_ke1600.toml",
            "1-DOF, 1600 N/m, the specialised network",
        )],
        &seeds,
        "case",
    )?;
    s.tables.insert(0, table);
    let st = &studies[0];
    let best = st.best_fixed();
    s.claims.push(claim(
        "A network trained at the known stiffness (1600 N/m) beats the best fixed n there: lower median J and lower J in most fresh-seed runs (§6.4).",
        "The adaptive hybrid follows the reference better than the optimal fixed n.",
        format!(
            "seed {}: specialised {}, best fixed n {}; fresh seeds: median {:.3e} vs best fixed n = {:.2}: {:.3e}, {}/{} seeds beat it",
            seeds[0],
            fmt_j(a),
            fmt_j(b),
            st.adaptive_spread().median,
            super::fresh_seeds::duties()[best],
            st.fixed_spread(best).median,
            st.wins_over(&[best]),
            seeds.len()
        ),
        st.ratio_to_best_fixed() < 1.0 && 2 * st.wins_over(&[best]) > seeds.len(),
    ));
    Ok(s)
}
