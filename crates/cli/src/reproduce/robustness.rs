//! 5. Robustness: outside the training range and increased uncertainty (figs 6.16–6.20).

use super::Ctx;
use super::experiments::*;
use super::report::Section;
use anyhow::Result;

/// 5. Robustness: outside the training range and increased uncertainty (figs 6.16–6.20).
pub fn robustness(ctx: &Ctx) -> Result<Section> {
    let mut s = Section {
        id: "robustness".into(),
        title: "5. Robustness".into(),
        figures_of_thesis: "figs 6.16–6.20".into(),
        text: "Conditions outside the training: a stiffness of 5000 N/m (trained up to 3210 N/m); and increased uncertainty — 1-DOF: delay 2.5 ms, m̂ = 0.7 kg, c_v = 2 N s/m, F_c = 4 N; arm: delay 3 ms, M̂ = 0.7 M, Ĵ = 0.7 J, c_v = 5, τ_c = 2 — at 10, 1200, 2600 and 3200 N/m. The best fixed n is searched for each condition (it knows the condition; the network does not).".into(),
        ..Section::default()
    };
    let mut files: Vec<(String, String)> = vec![(
        "scenarios/fig6_16_mass_ke5000.toml".into(),
        "Fig. 6.16 — 1-DOF, k_e = 5000 N/m".into(),
    )];
    for (ke, fm, fa) in [
        (10, "6_17", "6_19"),
        (1200, "6_17", "6_19"),
        (2600, "6_18", "6_20"),
        (3200, "6_18", "6_20"),
    ] {
        files.push((
            format!("scenarios/fig{fm}_mass_uncertain_ke{ke}.toml"),
            format!(
                "Fig. {} — 1-DOF, more uncertainty, k_e = {ke} N/m",
                fm.replace('_', ".")
            ),
        ));
        files.push((
            format!("scenarios/fig{fa}_arm_uncertain_ke{ke}.toml"),
            format!(
                "Fig. {} — arm, more uncertainty, k_e = {ke} N/m",
                fa.replace('_', ".")
            ),
        ));
    }
    let refs: Vec<(&str, &str)> = files
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let res = compare_all(ctx, &mut s, &refs, true)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let (studies, table) = super::fresh_seeds::studies(ctx, &refs, &seeds, "condition")?;
    s.tables.insert(0, table);
    let n = seeds.len();
    let (_, text) = beats_both(&res[0].1);
    let st = &studies[0];
    s.claims.push(claim(
        "1-DOF at 5000 N/m (outside the training range): the adaptive hybrid beats both pure controllers in at least 90 % of fresh-seed runs, and its median J is within 1.25× the best fixed n's (§6.3).",
        "Good performance even outside the range; slightly worse than the best fixed n, only in the transient. (\"Slightly worse\" read as at most 1.25×, the bound of section 3a.)",
        format!(
            "seed {}: {text}; fresh seeds: {}/{n} beat both, median ratio to the best fixed n = {:.2} {:.2}",
            seeds[0],
            st.wins_over(&[0, st.fixed.len() - 1]),
            super::fresh_seeds::duties()[st.best_fixed()],
            st.ratio_to_best_fixed()
        ),
        st.share_beating_both() >= 0.9 && st.ratio_to_best_fixed() <= 1.25,
    ));
    for (plant, target_win, target_ratio) in [("1-DOF", 0.9, 1.25), ("arm", 0.8, 1.35)] {
        let cases: Vec<(&str, &super::fresh_seeds::Study)> = refs[1..]
            .iter()
            .zip(&studies[1..])
            .filter(|((_, c), _)| c.contains(plant))
            .map(|((_, c), st)| (c.rsplit("k_e = ").next().unwrap_or(c), st))
            .collect();
        let labels: Vec<&str> = cases.iter().map(|c| c.0).collect();
        let sts: Vec<&super::fresh_seeds::Study> = cases.iter().map(|c| c.1).collect();
        s.claims.push(claim(
            &format!("{plant}, increased uncertainty: the adaptive hybrid beats both pure controllers in at least {:.0} % of fresh-seed runs at 10, 1200, 2600 and 3200 N/m (§6.3).", 100.0 * target_win),
            "Robust when conditions differ from the training; interpolates between impedance and admittance correctly.",
            format!("seeds beating both: {}", super::fresh_seeds::wins_text(&labels, &sts)),
            sts.iter().all(|st| st.share_beating_both() >= target_win),
        ));
        s.claims.push(claim(
            &format!("{plant}, increased uncertainty: the adaptive hybrid performs similarly to the best fixed n — median J within {target_ratio}× (§6.3)."),
            "Performance similar to the optimal fixed n solution; same settling time. (\"Similar\" read as the bound of section 3a; the best fixed n knows the condition, the network does not.)",
            format!("median J_adaptive / J_best fixed n: {}", super::fresh_seeds::ratios_text(&labels, &sts)),
            sts.iter().all(|st| st.ratio_to_best_fixed() <= target_ratio),
        ));
    }
    Ok(s)
}
