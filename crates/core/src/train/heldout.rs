//! Out-of-sample evaluation: a policy against every fixed duty on noise seeds and stiffnesses
//! the policy was not trained on, summarised per stiffness with the median, the spread and the
//! count of runs in which the policy beats each comparator.
//!
//! Every candidate meets the same noise (common random numbers): run `(seed, stiffness, step)`
//! uses `ChaCha8Rng::seed_from_u64(seed)` on stream `i·S + d`, for the policy and for every fixed
//! duty alike, so a win counts a difference of the controllers, not of the noise. The comparator
//! "best fixed n" of a stiffness is the duty of the grid with the lowest median over the seeds
//! of the J summed over the steps (the per-stiffness optimum of a sweep, taken on the same
//! fresh seeds: it is the best a fixed duty that knew `k_e` could do there).
//!
//! The runs go through the batched kernels ([`BatchFitness`]), which agree with the scalar
//! simulator to rounding (tested in the kernel's tests and in `tests/heldout.rs`).

use super::fitness::Candidate;
use super::kernel::BatchFitness;
use super::set::TrainingSet;
use super::simd::SimdPath;
use crate::error::ParamError;
use rayon::prelude::*;

/// The protocol: the plant, stiffnesses and steps of `set` (its `noise_seed` and `draws` are
/// replaced), the noise seeds, and the fixed duties to compare with.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOut {
    /// Plant, stiffnesses, steps, penalty.
    pub set: TrainingSet,
    /// Noise seeds, one run per (seed, stiffness, step).
    pub seeds: Vec<u64>,
    /// The fixed duties compared with; must hold 0 (impedance) and 1 (admittance).
    pub duties: Vec<f64>,
}

/// Order statistics of a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spread {
    /// Smallest value.
    pub min: f64,
    /// First quartile (linear interpolation between order statistics).
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
}

impl Spread {
    /// The spread of `values` (NaN-free; the penalty stands for runs that did not finish).
    ///
    /// # Panics
    /// If `values` is empty.
    pub fn of(values: &[f64]) -> Self {
        assert!(!values.is_empty(), "a spread needs values");
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let q = |p: f64| {
            let x = p * (v.len() - 1) as f64;
            let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
            v[lo] + (v[hi] - v[lo]) * (x - lo as f64)
        };
        Self {
            min: v[0],
            q1: q(0.25),
            median: q(0.5),
            q3: q(0.75),
            max: v[v.len() - 1],
        }
    }
}

/// Wins of the policy over one comparator: runs in which the policy's `J` is strictly lower.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Wins {
    /// Runs the policy won.
    pub won: usize,
    /// Runs compared.
    pub of: usize,
}

impl Wins {
    /// `won / of`.
    pub fn fraction(&self) -> f64 {
        self.won as f64 / self.of.max(1) as f64
    }
}

/// The result at one stiffness.
#[derive(Debug, Clone, PartialEq)]
pub struct StiffnessResult {
    /// `k_e` (N/m).
    pub stiffness: f64,
    /// The policy's `J` per run, `[seed][step]` flattened (penalty if it did not finish).
    pub policy_runs: Vec<f64>,
    /// Spread over the seeds of the policy's `J` summed over the steps.
    pub policy: Spread,
    /// Runs of the policy that did not finish.
    pub policy_failures: usize,
    /// Spread of each fixed duty's summed `J` (in the order of [`HeldOut::duties`]).
    pub fixed: Vec<Spread>,
    /// Index (into the duties) of the best fixed duty: the lowest median summed `J`.
    pub best_fixed: usize,
    /// The policy's median summed `J` over the best fixed duty's.
    pub ratio_to_best_fixed: f64,
    /// Wins over pure impedance (`n = 0`), per run.
    pub vs_impedance: Wins,
    /// Wins over pure admittance (`n = 1`), per run.
    pub vs_admittance: Wins,
    /// Runs the policy beat both pure controllers.
    pub vs_both: Wins,
    /// Wins over the best fixed duty, per run.
    pub vs_best_fixed: Wins,
}

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct HeldOutResult {
    /// The duties compared with.
    pub duties: Vec<f64>,
    /// The noise seeds.
    pub seeds: Vec<u64>,
    /// The steps (m).
    pub steps: Vec<f64>,
    /// One result per stiffness, in the set's order.
    pub per_stiffness: Vec<StiffnessResult>,
}

impl HeldOutResult {
    /// The smallest fraction of runs, over the stiffnesses, in which the policy beat both pure
    /// controllers.
    pub fn worst_win_fraction(&self) -> f64 {
        self.per_stiffness
            .iter()
            .map(|s| s.vs_both.fraction())
            .fold(f64::INFINITY, f64::min)
    }

    /// The largest ratio, over the stiffnesses, of the policy's median `J` to the best fixed
    /// duty's.
    pub fn worst_ratio(&self) -> f64 {
        self.per_stiffness
            .iter()
            .map(|s| s.ratio_to_best_fixed)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// The fixed duties 0, 1/`steps`, …, 1.
pub fn duty_grid(steps: u32) -> Vec<f64> {
    (0..=steps)
        .map(|i| f64::from(i) / f64::from(steps))
        .collect()
}

impl HeldOut {
    /// The protocol on `set`'s plant, stiffnesses and steps with `seeds` and the 0.05 duty grid.
    pub fn new(set: TrainingSet, seeds: Vec<u64>) -> Self {
        Self {
            set,
            seeds,
            duties: duty_grid(20),
        }
    }

    /// Checks the protocol: a valid set, at least one seed, distinct seeds, duties in `[0, 1]`
    /// holding 0 and 1.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.set.validate()?;
        if self.seeds.is_empty() {
            return Err(ParamError::new("seeds", 0.0, "needs at least one seed"));
        }
        let mut s = self.seeds.clone();
        s.sort_unstable();
        if let Some(w) = s.windows(2).find(|w| w[0] == w[1]) {
            return Err(ParamError::new(
                "seeds",
                w[0] as f64,
                "is given twice; every seed must be distinct",
            ));
        }
        if let Some(n) = self.duties.iter().find(|n| !(0.0..=1.0).contains(*n)) {
            return Err(ParamError::new("duties", *n, "must lie in [0, 1]"));
        }
        for want in [0.0, 1.0] {
            if !self.duties.contains(&want) {
                return Err(ParamError::new(
                    "duties",
                    want,
                    "must be among the duties (the pure controllers)",
                ));
            }
        }
        Ok(())
    }

    /// The set of one seed.
    fn seed_set(&self, seed: u64) -> TrainingSet {
        let mut s = self.set.clone();
        s.noise_seed = seed;
        s.draws = 1;
        s
    }

    /// Evaluates `policy` against the duties (see the module docs).
    pub fn evaluate(&self, policy: &Candidate) -> Result<HeldOutResult, ParamError> {
        self.evaluate_on(policy, SimdPath::detect())
    }

    /// As [`Self::evaluate`], the kernels on `simd`.
    pub fn evaluate_on(
        &self,
        policy: &Candidate,
        simd: SimdPath,
    ) -> Result<HeldOutResult, ParamError> {
        self.evaluate_observed(policy, simd, &|| {})
    }

    /// As [`Self::evaluate_on`], calling `done` after each seed's runs (a progress count; the
    /// seeds run in parallel).
    pub fn evaluate_observed(
        &self,
        policy: &Candidate,
        simd: SimdPath,
        done: &(dyn Fn() + Sync),
    ) -> Result<HeldOutResult, ParamError> {
        self.validate()?;
        if let Candidate::Neural(n) = policy
            && n.inputs() != self.set.plant.inputs()
        {
            return Err(ParamError::new(
                "weights.inputs",
                n.inputs() as f64,
                format!(
                    "the {} network has {} inputs",
                    self.set.plant.name(),
                    self.set.plant.inputs()
                ),
            ));
        }
        let mut candidates = vec![policy.clone()];
        candidates.extend(self.duties.iter().map(|&n| Candidate::Fixed(n)));
        // costs[seed][candidate][run]
        let costs: Vec<Vec<Vec<f64>>> = self
            .seeds
            .par_iter()
            .map(|&seed| {
                let set = self.seed_set(seed);
                let fit = BatchFitness::with_simd(set.clone(), simd)?;
                let costs: Vec<Vec<f64>> = fit
                    .costs(&candidates)
                    .into_iter()
                    .map(|c| c.into_iter().map(|c| c.unwrap_or(set.penalty)).collect())
                    .collect();
                done();
                Ok(costs)
            })
            .collect::<Result<_, ParamError>>()?;
        let penalty = self.set.penalty;
        let s = self.set.steps.len();
        let i0 = 1 + self
            .duties
            .iter()
            .position(|n| n.abs() < 1e-12)
            .expect("checked");
        let i1 = 1 + self
            .duties
            .iter()
            .position(|n| (n - 1.0).abs() < 1e-12)
            .expect("checked");
        let per_stiffness = self
            .set
            .stiffness
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                // runs[candidate] = [seed][step] flattened; summed[candidate] = per seed.
                let runs: Vec<Vec<f64>> = (0..candidates.len())
                    .map(|c| {
                        costs
                            .iter()
                            .flat_map(|per| per[c][i * s..(i + 1) * s].iter().copied())
                            .collect()
                    })
                    .collect();
                let summed: Vec<Vec<f64>> = runs
                    .iter()
                    .map(|r| r.chunks(s).map(|c| c.iter().sum()).collect())
                    .collect();
                let spreads: Vec<Spread> = summed.iter().map(|v| Spread::of(v)).collect();
                let best = (1..candidates.len())
                    .min_by(|a, b| spreads[*a].median.total_cmp(&spreads[*b].median))
                    .expect("at least two duties");
                let wins = |other: usize| Wins {
                    won: runs[0]
                        .iter()
                        .zip(&runs[other])
                        .filter(|(p, o)| p < o)
                        .count(),
                    of: runs[0].len(),
                };
                let both = Wins {
                    won: (0..runs[0].len())
                        .filter(|&j| runs[0][j] < runs[i0][j] && runs[0][j] < runs[i1][j])
                        .count(),
                    of: runs[0].len(),
                };
                StiffnessResult {
                    stiffness: k,
                    policy_failures: runs[0].iter().filter(|c| **c >= penalty).count(),
                    policy: spreads[0],
                    fixed: spreads[1..].to_vec(),
                    best_fixed: best - 1,
                    ratio_to_best_fixed: spreads[0].median / spreads[best].median,
                    vs_impedance: wins(i0),
                    vs_admittance: wins(i1),
                    vs_both: both,
                    vs_best_fixed: wins(best),
                    policy_runs: runs[0].clone(),
                }
            })
            .collect();
        Ok(HeldOutResult {
            duties: self.duties.clone(),
            seeds: self.seeds.clone(),
            steps: self.set.steps.clone(),
            per_stiffness,
        })
    }
}

/// The best fixed duty of every (stiffness, step) pair of `set` and its cost, `[i·S + d]`: the
/// duty of `duties` with the lowest cost averaged over the set's noise draws. For
/// [`TrainingSet::cost_scale`] (see [`normalised`]).
pub fn best_fixed_per_pair(
    set: &TrainingSet,
    duties: &[f64],
) -> Result<Vec<(f64, f64)>, ParamError> {
    let mut plain = set.clone();
    plain.cost_scale = Vec::new();
    let fit = BatchFitness::new(plain)?;
    let candidates: Vec<Candidate> = duties.iter().map(|&n| Candidate::Fixed(n)).collect();
    let costs = fit.costs(&candidates);
    let pairs = set.stiffness.len() * set.steps.len();
    Ok((0..pairs)
        .map(|p| {
            let mean = |c: &Vec<Option<f64>>| {
                (0..set.draws)
                    .map(|r| c[r * pairs + p].unwrap_or(set.penalty))
                    .sum::<f64>()
                    / set.draws as f64
            };
            costs
                .iter()
                .zip(duties)
                .map(|(c, &n)| (n, mean(c)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("at least one duty")
        })
        .collect())
}

/// `set` with every pair's cost divided by its best fixed duty's (on the 0.05 grid), so `F` sums
/// ratios to the per-stiffness optimum and every stiffness weighs the same.
pub fn normalised(set: &TrainingSet) -> Result<TrainingSet, ParamError> {
    let best = best_fixed_per_pair(set, &duty_grid(20))?;
    let mut s = set.clone();
    s.cost_scale = best.iter().map(|(_, c)| 1.0 / c).collect();
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_interpolates_quartiles() {
        let s = Spread::of(&[4.0, 1.0, 3.0, 2.0, 5.0]);
        assert_eq!(
            (s.min, s.q1, s.median, s.q3, s.max),
            (1.0, 2.0, 3.0, 4.0, 5.0)
        );
        let s = Spread::of(&[1.0, 2.0]);
        assert_eq!((s.q1, s.median, s.q3), (1.25, 1.5, 1.75));
    }

    #[test]
    fn protocol_refuses_repeated_seeds_and_missing_pure_controllers() {
        let mut h = HeldOut::new(TrainingSet::thesis_mass(), vec![3, 4, 3]);
        assert_eq!(h.validate().unwrap_err().field, "seeds");
        h.seeds = vec![3, 4];
        h.duties = vec![0.0, 0.5];
        assert_eq!(h.validate().unwrap_err().field, "duties");
        h.duties = duty_grid(4);
        h.validate().unwrap();
    }

    #[test]
    fn a_fixed_duty_against_itself_never_wins_and_the_grid_optimum_is_found() {
        let mut set = TrainingSet::thesis_mass();
        set.stiffness = vec![10.0, 3000.0];
        let mut h = HeldOut::new(set, vec![11, 12, 13]);
        h.duties = duty_grid(4);
        let r = h.evaluate(&Candidate::Fixed(0.5)).unwrap();
        for s in &r.per_stiffness {
            let half = &s.fixed[2];
            assert_eq!(s.policy, *half, "the policy n = 0.5 is the grid's n = 0.5");
            assert_eq!(s.vs_best_fixed.won, 0);
            assert_eq!(s.vs_best_fixed.of, 6);
            assert!(s.ratio_to_best_fixed >= 1.0);
            let best = s.fixed[s.best_fixed].median;
            assert!(s.fixed.iter().all(|f| f.median >= best));
        }
        // Soft contact: admittance-heavy duties win; stiff contact: impedance-heavy ones.
        assert!(
            r.per_stiffness[0].best_fixed >= 3,
            "{:?}",
            r.per_stiffness[0]
        );
        assert!(
            r.per_stiffness[1].best_fixed <= 2,
            "{:?}",
            r.per_stiffness[1]
        );
    }

    #[test]
    fn a_normalised_set_scores_the_per_pair_optimum_at_one_per_pair() {
        let mut set = TrainingSet::thesis_mass();
        set.stiffness = vec![10.0, 1500.0, 3000.0];
        set.draws = 2;
        let best = best_fixed_per_pair(&set, &duty_grid(20)).unwrap();
        let norm = normalised(&set).unwrap();
        // A map holding each stiffness's best duty: every pair at ratio 1 when the step-wise
        // optima coincide; the per-pair optimum is a lower bound of any fixed duty's F.
        for n in duty_grid(20) {
            let e = BatchFitness::new(norm.clone())
                .unwrap()
                .evaluate(&[Candidate::Fixed(n)])
                .remove(0);
            assert!(e.fitness >= 3.0 - 1e-9, "n = {n}: F = {}", e.fitness);
        }
        assert!(best[0].0 >= 0.8 && best[4].0 <= 0.5, "{best:?}");
    }
}
