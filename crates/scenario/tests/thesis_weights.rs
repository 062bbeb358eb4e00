//! Thesis table 5.2 (the intermediate 1-DOF network) in our simulator: what it does, measured.
//!
//! The thesis trained these weights in Simulink; small differences in the simulation (solver,
//! force sign conventions, noise) change a network's behaviour, so this test states what holds
//! here and prints the full comparison (run with `--nocapture` to see it):
//! `cargo test -p impadm-scenario --test thesis_weights -- --nocapture`.

use impadm::control::ControllerKind;
use impadm::mass::{MassPlant, MassSetup};
use impadm::profile::CommandProfile;
use impadm::sim::{FnObserver, Sample};
use impadm_scenario::PlantKind;
use impadm_scenario::weights::WeightsFile;

fn table_5_2() -> impadm::policy::NeuralPolicy {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../weights/thesis_table_5_2.json"
    );
    let text = std::fs::read_to_string(path).unwrap();
    WeightsFile::parse(&text, PlantKind::Mass).unwrap().1
}

fn best_fixed(s: &MassSetup) -> (f64, f64) {
    (0..=20)
        .map(|i| f64::from(i) * 0.05)
        .map(|n| {
            (
                n,
                s.run(ControllerKind::Hybrid { duty: n })
                    .unwrap()
                    .cost
                    .unwrap_or(f64::INFINITY),
            )
        })
        .fold((0.0, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b })
}

#[test]
fn table_5_2_in_our_simulator() {
    let net = table_5_2();
    let mut lines = vec![format!(
        "{:>6} {:>5} | {:>10} {:>6} | {:>10} {:>5} | {:>10} {:>10}",
        "k_e", "step", "J net", "mean n", "J best n", "n*", "J imp", "J adm"
    )];
    let mut failures = Vec::new();
    for ke in [10.0, 700.0, 2100.0, 3200.0] {
        for amp in [0.5, -0.5] {
            let mut s = MassSetup::nominal(ke);
            s.command = CommandProfile::step(amp);
            let mut duties = Vec::new();
            let mut obs = FnObserver(|x: &Sample<'_, MassPlant>| {
                if x.k.is_multiple_of(20) && x.command.is_some() {
                    duties.push(x.duty);
                }
            });
            let o = s.run_hybrid(net, &mut obs);
            let mean = duties.iter().sum::<f64>() / duties.len() as f64;
            let (n_best, j_best) = best_fixed(&s);
            let j_imp = s.run(ControllerKind::Impedance).unwrap().cost.unwrap();
            let j_adm = s
                .run(ControllerKind::Admittance)
                .unwrap()
                .cost
                .unwrap_or(f64::INFINITY);
            let j = o.cost.unwrap_or(f64::INFINITY);
            lines.push(format!(
                "{ke:>6} {amp:>5} | {j:>10.3e} {mean:>6.2} | {j_best:>10.3e} {n_best:>5.2} | {j_imp:>10.3e} {j_adm:>10.3e}"
            ));
            if !o.stable() {
                failures.push(format!("k_e {ke}, step {amp}: unstable"));
            }
            if duties
                .iter()
                .any(|d| (d * 20.0 - (d * 20.0).round()).abs() > 1e-12)
            {
                failures.push(format!("k_e {ke}: duty not on the 1/20 grid: {duties:?}"));
            }
            // §6.1: "for k_e = 10 N/m it remains most of the time equal to 1".
            if ke < 100.0 && mean < 0.85 {
                failures.push(format!(
                    "k_e 10, step {amp}: mean n {mean:.2} (thesis: about 1)"
                ));
            }
            // In soft contact the network must beat impedance by far (it picks admittance).
            if ke <= 700.0 && j > 0.2 * j_imp {
                failures.push(format!(
                    "k_e {ke}, step {amp}: J {j:.3e} vs impedance {j_imp:.3e}"
                ));
            }
        }
    }
    let table = lines.join("\n");
    println!("{table}");
    assert!(failures.is_empty(), "{failures:#?}\n{table}");
}
