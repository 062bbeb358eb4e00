//! `evaluate --sweep` (CLI) and `impadm.evaluate(sweep=True)` (Python): every fixed duty on the
//! 0.05 grid over a training set, the best single duty, and the per-stiffness optimum (the duty
//! minimising each stiffness's cost summed over its steps).

use impadm::train::{Evaluation, TrainingSet};

/// The duties of the sweep: `0, 0.05, …, 1`.
pub fn sweep_duties() -> Vec<f64> {
    (0..=20).map(|i| f64::from(i) / 20.0).collect()
}

/// The result of a fixed-duty sweep.
#[derive(Debug, Clone)]
pub struct FixedSweep {
    /// The duties, as given.
    pub duties: Vec<f64>,
    /// The evaluation at each duty.
    pub evals: Vec<Evaluation>,
    /// The index of the duty of least `F`.
    pub best: usize,
    /// Per stiffness: `(k_e, the duty of least summed cost, that cost)`.
    pub map: Vec<(f64, f64, f64)>,
    /// The evaluation of the per-stiffness optimum (each stiffness at its own duty).
    pub optimal: Evaluation,
}

/// The best duty and the per-stiffness optimum of `evals` (one per duty, at least one).
pub fn fixed_sweep(set: &TrainingSet, duties: Vec<f64>, evals: Vec<Evaluation>) -> FixedSweep {
    let best = evals
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.fitness.total_cmp(&b.1.fitness))
        .map_or(0, |(i, _)| i);
    let s = set.steps.len();
    let mut map = Vec::new();
    let mut costs = vec![None; set.runs()];
    for (i, &k) in set.stiffness.iter().enumerate() {
        let total = |e: &Evaluation| (0..s).map(|d| e.costs[i * s + d]).sum::<f64>();
        if let Some((j, e)) = evals
            .iter()
            .enumerate()
            .min_by(|a, b| total(a.1).total_cmp(&total(b.1)))
        {
            for d in 0..s {
                costs[i * s + d] = e.finished[i * s + d].then_some(e.costs[i * s + d]);
            }
            map.push((k, duties[j], total(e)));
        }
    }
    let optimal = Evaluation::from_costs(set, &costs);
    FixedSweep {
        duties,
        evals,
        best,
        map,
        optimal,
    }
}
