//! What the shipped trained policies (weights/) do on the thesis's training sets and on
//! held-out stiffnesses (thesis §6.1, issue "impadm train"): each test prints its table; run
//! `cargo test -p impadm-scenario --test trained_weights -- --nocapture` to see it.

use impadm::train::{BatchFitness, Candidate, Evaluation, TrainingSet, evaluate_reference};
use impadm_scenario::PlantKind;
use impadm_scenario::weights::WeightsFile;

fn weights(rel: &str, plant: PlantKind) -> (WeightsFile, impadm::policy::NeuralPolicy) {
    let path = format!("{}/../../{rel}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    WeightsFile::parse(&text, plant).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The fixed duties of the quantiser's grid at δ = 20 ms.
fn duties() -> Vec<f64> {
    (0..=20).map(|i| f64::from(i) * 0.05).collect()
}

/// `F` of the per-stiffness optimal fixed n (which knows k_e): for each stiffness the n with the
/// least cost summed over the steps, then `F = max_d R_d` of those runs.
fn per_stiffness_optimum(set: &TrainingSet, fixed: &[Evaluation]) -> f64 {
    let s = set.steps.len();
    let mut costs = vec![0.0; set.runs()];
    for i in 0..set.stiffness.len() {
        let best = fixed
            .iter()
            .min_by(|a, b| {
                let sa: f64 = a.costs[i * s..(i + 1) * s].iter().sum();
                let sb: f64 = b.costs[i * s..(i + 1) * s].iter().sum();
                sa.total_cmp(&sb)
            })
            .unwrap();
        costs[i * s..(i + 1) * s].copy_from_slice(&best.costs[i * s..(i + 1) * s]);
    }
    let c: Vec<Option<f64>> = costs.into_iter().map(Some).collect();
    Evaluation::from_costs(set, &c).fitness
}

struct Comparison {
    net: f64,
    impedance: f64,
    admittance: f64,
    best_fixed: (f64, f64),
    optimum: f64,
}

fn compare(set: &TrainingSet, net: impadm::policy::NeuralPolicy) -> Comparison {
    let fit = BatchFitness::new(set.clone()).unwrap();
    let mut candidates = vec![
        Candidate::Neural(net),
        Candidate::Impedance,
        Candidate::Admittance,
    ];
    candidates.extend(duties().into_iter().map(Candidate::Fixed));
    let e = fit.evaluate(&candidates);
    let fixed = &e[3..];
    let (i, best) = fixed
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.fitness.total_cmp(&b.1.fitness))
        .unwrap();
    Comparison {
        net: e[0].fitness,
        impedance: e[1].fitness,
        admittance: e[2].fitness,
        best_fixed: (duties()[i], best.fitness),
        optimum: per_stiffness_optimum(set, fixed),
    }
}

fn print(title: &str, c: &Comparison) {
    println!(
        "{title}: F net {:.4e} | impedance {:.4e} | admittance {:.4e} | best fixed n {:.2} {:.4e} | per-stiffness optimal n {:.4e} (net / optimum = {:.3})",
        c.net,
        c.impedance,
        c.admittance,
        c.best_fixed.0,
        c.best_fixed.1,
        c.optimum,
        c.net / c.optimum
    );
}

/// The 1-DOF network beats table 5.2's weights, both pure controllers and every fixed n on the
/// training set, and is within 20 % of the per-stiffness optimal fixed n (measured: 0.89 of it,
/// better, since the network can change n within a run). Its shipped fitness is what the scalar
/// simulator gives.
#[test]
fn claim_the_1dof_policy_beats_every_fixed_controller_on_the_training_set() {
    let (file, net) = weights("weights/mass_budget/weights.json", PlantKind::Mass);
    let set = TrainingSet::thesis_mass();
    let c = compare(&set, net);
    let (_, t52) = weights("weights/thesis_table_5_2.json", PlantKind::Mass);
    let f52 = evaluate_reference(&set, &Candidate::Neural(t52))
        .unwrap()
        .fitness;
    print("1-DOF", &c);
    println!("1-DOF: thesis table 5.2 {f52:.4e}");
    let scalar = evaluate_reference(&set, &Candidate::Neural(net))
        .unwrap()
        .fitness;
    let shipped = file.provenance.fitness.unwrap();
    assert!(
        ((scalar - shipped) / shipped).abs() < 1e-9,
        "shipped F {shipped:e}, scalar simulator {scalar:e}"
    );
    assert!(c.net < f52, "net {:e} vs table 5.2 {f52:e}", c.net);
    assert!(c.net < c.impedance && c.net < c.admittance);
    assert!(c.net < c.best_fixed.1, "net {:e} vs best fixed", c.net);
    assert!(
        c.net < 1.2 * c.optimum,
        "net / optimum {}",
        c.net / c.optimum
    );
}

/// The same for the 2-DOF network, within 30 % of the per-stiffness optimal fixed n (measured:
/// 1.14 of it).
#[test]
fn claim_the_2dof_policy_beats_every_fixed_controller_on_the_training_set() {
    let (file, net) = weights("weights/arm_table_5_4/weights.json", PlantKind::Arm);
    let set = TrainingSet::thesis_arm();
    let c = compare(&set, net);
    print("2-DOF", &c);
    let shipped = file.provenance.fitness.unwrap();
    assert!(
        ((c.net - shipped) / shipped).abs() < 1e-9,
        "shipped F {shipped:e}, kernel {:e}",
        c.net
    );
    assert!(c.net < c.impedance && c.net < c.admittance);
    assert!(c.net < c.best_fixed.1, "net {:e} vs best fixed", c.net);
    assert!(
        c.net < 1.3 * c.optimum,
        "net / optimum {}",
        c.net / c.optimum
    );
}

/// Held-out stiffnesses (not in the training set): at 700, 1500 and 2100 N/m the network beats
/// both pure controllers on each step, both plants. At 5000 N/m, outside the trained range, it
/// beats admittance (which oscillates) by orders of magnitude but not impedance — a finding the
/// report and docs/CLAIMS.md state; this test prints those numbers and checks only the
/// admittance part there.
#[test]
fn claim_the_policies_beat_both_pure_controllers_on_held_out_stiffnesses() {
    let mut failures = Vec::new();
    for (plant, rel) in [
        (PlantKind::Mass, "weights/mass_budget/weights.json"),
        (PlantKind::Arm, "weights/arm_table_5_4/weights.json"),
    ] {
        let (_, net) = weights(rel, plant);
        let mut set = match plant {
            PlantKind::Mass => TrainingSet::thesis_mass(),
            PlantKind::Arm => TrainingSet::thesis_arm(),
        };
        set.stiffness = vec![700.0, 1500.0, 2100.0, 5000.0];
        let fit = BatchFitness::new(set.clone()).unwrap();
        let e = fit.evaluate(&[
            Candidate::Neural(net),
            Candidate::Impedance,
            Candidate::Admittance,
        ]);
        for (j, r) in set.run_specs().enumerate() {
            let (n, i, a) = (e[0].costs[j], e[1].costs[j], e[2].costs[j]);
            println!(
                "{plant:?} k_e {:>5} step {:+.1}: net {n:.3e} impedance {i:.3e} admittance {a:.3e}",
                r.stiffness, r.step
            );
            let ok = if r.stiffness > 3210.0 {
                n < a
            } else {
                n < i && n < a
            };
            if !ok {
                failures.push(format!("{plant:?} at {} N/m step {}", r.stiffness, r.step));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
