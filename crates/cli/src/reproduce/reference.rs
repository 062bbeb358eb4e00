//! 1a. The reference response and the ideal case (thesis §2.7 fig 2.8, §4.3 fig 4.6).

use super::Ctx;
use super::experiments::claim;
use super::report::{FigureRef, Section, Table};
use anyhow::{Result, anyhow};
use impadm::Timing;
use impadm::control::ControllerKind;
use impadm::mass::{MassPlant, MassSetup};
use impadm::sim::{FnObserver, Outcome, Sample};
use impadm_plot::{Figure, Panel, Series, save_figure};

/// One run's `(t, x − x_r, x_r)` per sample, and its outcome.
struct Run {
    t: Vec<f64>,
    error: Vec<f64>,
    reference: Vec<f64>,
    outcome: Outcome,
}

fn record(setup: &MassSetup, kind: ControllerKind) -> Result<Run> {
    let (mut t, mut error, mut reference) = (Vec::new(), Vec::new(), Vec::new());
    let mut obs = FnObserver(|s: &Sample<'_, MassPlant>| {
        t.push(s.t);
        error.push(s.position - s.reference);
        reference.push(s.reference);
    });
    let outcome = setup.run_observed(kind, &mut obs)?;
    Ok(Run {
        t,
        error,
        reference,
        outcome,
    })
}

/// The ideal 1-DOF case (`m̂ = m`, no friction, delay or noise) at `ke` with sample period `t`.
fn ideal(ke: f64, t: f64) -> Result<MassSetup> {
    let mut s = MassSetup::ideal(ke);
    s.sim.timing = Timing::new(t, 10, 0.02)?;
    s.sim.samples = (1.0 / t).round() as usize;
    Ok(s)
}

fn save(fig: &Figure, dir: &std::path::Path, stem: &str) -> Result<()> {
    save_figure(
        fig,
        &dir.join(format!("{stem}.png")),
        &dir.join(format!("{stem}.svg")),
    )
    .map_err(|e| anyhow!("{e}"))
}

/// 1a. The reference and the ideal case.
pub fn section(ctx: &Ctx) -> Result<Section> {
    let id = "reference";
    let dir = ctx.section_dir(id)?;
    let mut s = Section {
        id: id.into(),
        title: "1a. The reference response and the ideal case".into(),
        figures_of_thesis: "§2.7 (fig 2.8), §4.3 (fig 4.6)".into(),
        text: "Every cost J measures the distance to the reference x_r: the response of the desired impedance (M_d, D_d, K_d) in contact with the environment to the commanded step x_0 = 0.5 m (eq 2.19). Fig 2.8 shows it re-scaled by its final value K_d x_0 / (K_d + k_e) for a soft and a stiff environment. Fig 4.6 shows why the reference is a fair yardstick: impedance control on the ideal plant (model mass equal to the true mass, no friction, no force delay, no noise) reproduces it up to the zero-order hold of the force over one sample, while on the thesis's plant (m̂ = 0.8 kg for m = 1 kg, 2 ms delay, friction, noise seed 1001) it does not.".into(),
        ..Section::default()
    };
    // Fig 2.8: the re-scaled reference, soft and stiff.
    let x0 = 0.5;
    let mut series = Vec::new();
    let mut settle = Vec::new();
    for ke in [10.0, 3200.0] {
        let run = record(&ideal(ke, 1e-3)?, ControllerKind::Impedance)?;
        let setup = MassSetup::nominal(ke);
        let fin = setup.target.stiffness * x0 / (setup.target.stiffness + ke);
        let last = *run.reference.last().expect("samples");
        settle.push((ke, fin, last));
        series.push(Series::new(
            format!("k_e = {ke} N/m"),
            run.t,
            run.reference.iter().map(|x| x / fin).collect(),
        ));
    }
    save(
        &Figure {
            title: "Fig 2.8 — the reference x_r re-scaled by its final value, step of 0.5 m".into(),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                y_label: "x_r / x_r(∞)".into(),
                series,
                y_range: None,
            }],
            size: None,
        },
        &dir,
        "fig2_8",
    )?;
    s.figures.push(FigureRef {
        svg: format!("{id}/fig2_8.svg"),
        png: format!("{id}/fig2_8.png"),
        caption: "Fig 2.8: the reference re-scaled, soft (10 N/m) and stiff (3200 N/m)".into(),
    });
    let worst = settle
        .iter()
        .map(|(_, fin, last)| (last / fin - 1.0).abs())
        .fold(0.0, f64::max);
    s.claims.push(claim(
        "The reference settles at the desired impedance's equilibrium K_d x_0 / (K_d + k_e) within the 1 s run, soft and stiff (eq 2.19, fig 2.8): within 1 %.",
        "M_d ẍ_ref + D_d ẋ_ref + (K_d + k_e) x_ref = K_d x_0 (eq 2.19).",
        settle
            .iter()
            .map(|(ke, fin, last)| format!("{ke} N/m: x_r(1 s) = {last:.5} m, K_d x_0/(K_d + k_e) = {fin:.5} m"))
            .collect::<Vec<_>>()
            .join("; "),
        worst < 0.01,
    ));
    // Fig 4.6: impedance control at 10 N/m, ideal plant against the thesis's plant.
    let ideal_run = record(&ideal(10.0, 1e-3)?, ControllerKind::Impedance)?;
    let mut nominal = MassSetup::nominal(10.0);
    nominal.sim.seed = 1001;
    let nominal_run = record(&nominal, ControllerKind::Impedance)?;
    save(
        &Figure {
            title: "Fig 4.6 — impedance control at k_e = 10 N/m: deviation from the reference"
                .into(),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                y_label: "x − x_r (mm)".into(),
                series: vec![
                    Series::new(
                        "ideal plant (m̂ = m, no friction, delay or noise)",
                        ideal_run.t.clone(),
                        ideal_run.error.iter().map(|e| 1e3 * e).collect(),
                    ),
                    Series::new(
                        "thesis plant (m̂ = 0.8 m, friction, 2 ms delay, noise)",
                        nominal_run.t.clone(),
                        nominal_run.error.iter().map(|e| 1e3 * e).collect(),
                    ),
                ],
                y_range: None,
            }],
            size: None,
        },
        &dir,
        "fig4_6",
    )?;
    s.figures.push(FigureRef {
        svg: format!("{id}/fig4_6.svg"),
        png: format!("{id}/fig4_6.png"),
        caption:
            "Fig 4.6: impedance control at 10 N/m, with and without uncertainty, delay and friction"
                .into(),
    });
    let mut rows = Vec::new();
    let mut halves = Vec::new();
    let mut ratio_nominal = f64::INFINITY;
    for ke in [10.0, 1300.0, 3200.0] {
        let j1 = ideal(ke, 1e-3)?.run(ControllerKind::Impedance)?.cost;
        let j2 = ideal(ke, 5e-4)?.run(ControllerKind::Impedance)?.cost;
        let mut n = MassSetup::nominal(ke);
        n.sim.seed = 1001;
        let jn = n.run(ControllerKind::Impedance)?.cost;
        let (Some(j1), Some(j2), Some(jn)) = (j1, j2, jn) else {
            return Err(anyhow!("an impedance run at {ke} N/m did not finish"));
        };
        halves.push(j2 / j1);
        ratio_nominal = ratio_nominal.min(jn / j1);
        rows.push(vec![
            format!("{ke}"),
            format!("{j1:.3e}"),
            format!("{j2:.3e}"),
            format!("{:.3}", j2 / j1),
            format!("{jn:.3e}"),
        ]);
    }
    s.tables.push(Table {
        caption: "Impedance control: J on the ideal plant at T = 1 ms and 0.5 ms, and on the thesis's plant (seed 1001), m² s".into(),
        header: vec![
            "k_e (N/m)".into(),
            "ideal, T = 1 ms".into(),
            "ideal, T = 0.5 ms".into(),
            "ratio".into(),
            "thesis plant".into(),
        ],
        rows,
    });
    s.claims.push(claim(
        "Without uncertainty, delay and uncompensated friction, impedance control reproduces the reference in any environment (fig 4.6): on the ideal plant J is at least 100× below the thesis plant's at 10, 1300 and 3200 N/m, and what is left is the sample-and-hold error (J falls 4× when T halves: ratio within 0.2–0.3).",
        "Without uncertainty, delay and uncompensated friction, impedance control gives exactly the eq 2.19 response whatever the environment (paraphrased).",
        format!(
            "J(thesis plant) / J(ideal) ≥ {ratio_nominal:.0}; J(T/2)/J(T) = {}; largest |x − x_r| at 10 N/m: {:.2} mm ideal, {:.1} mm thesis plant",
            halves.iter().map(|r| format!("{r:.3}")).collect::<Vec<_>>().join(", "),
            1e3 * ideal_run.outcome.max_abs_error,
            1e3 * nominal_run.outcome.max_abs_error,
        ),
        ratio_nominal >= 100.0 && halves.iter().all(|r| (0.2..0.3).contains(r)),
    ));
    Ok(s)
}
