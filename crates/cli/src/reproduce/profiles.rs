//! 7. Command profiles the policy was not trained on (thesis §5.2.1).

use super::Ctx;
use super::experiments::*;
use super::report::Section;
use anyhow::Result;

/// 7. Generalisation to other command profiles (thesis §5.2.1).
pub fn command_profiles(ctx: &Ctx) -> Result<Section> {
    let mut s = Section {
        id: "profiles".into(),
        title: "7. Command profiles the policy was not trained on".into(),
        figures_of_thesis: "§5.2.1 (no figure)".into(),
        text: "The policies were trained on ±0.5 m steps. Here they face ramps, triangles, trapezoids and larger steps (1 m for the mass; 0.7 m for the arm, whose workspace ends near 1.2 m), at a soft (300 N/m) and a stiff (2500 N/m) environment.".into(),
        ..Section::default()
    };
    let mut files = Vec::new();
    for plant in ["mass", "arm"] {
        for ke in [300, 2500] {
            for p in ["ramp", "triangle", "trapezoid", "step1"] {
                let label = if plant == "mass" { "1-DOF" } else { "arm" };
                files.push((
                    format!("scenarios/profile_{plant}_{p}_ke{ke}.toml"),
                    format!("{label}, {p}, k_e = {ke} N/m"),
                ));
            }
        }
    }
    let refs: Vec<(&str, &str)> = files
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    compare_all(ctx, &mut s, &refs, true)?;
    let seeds = super::fresh_seeds::seeds(ctx);
    let (studies, table) = super::fresh_seeds::studies(ctx, &refs, &seeds, "case")?;
    s.tables.insert(0, table);
    for (plant, target_win) in [("1-DOF", 0.9), ("arm", 0.8)] {
        let cases: Vec<(&str, &super::fresh_seeds::Study)> = refs
            .iter()
            .zip(&studies)
            .filter(|((_, c), _)| c.starts_with(plant))
            .map(|((_, c), st)| (*c, st))
            .collect();
        let labels: Vec<&str> = cases.iter().map(|c| c.0).collect();
        let sts: Vec<&super::fresh_seeds::Study> = cases.iter().map(|c| c.1).collect();
        let held = sts
            .iter()
            .filter(|st| st.share_beating_both() >= target_win)
            .count();
        s.claims.push(claim(
            &format!("{plant}: the step-trained policy beats both pure controllers in at least {:.0} % of fresh-seed runs on ramp, triangle, trapezoid and larger-step commands (§5.2.1).", 100.0 * target_win),
            "Training with steps generalises to ramps, triangles and trapezoids.",
            format!("{held} of {} cases meet it; seeds beating both: {}", sts.len(), super::fresh_seeds::wins_text(&labels, &sts)),
            held == sts.len(),
        ));
    }
    Ok(s)
}
