//! Batched fitness: many candidates × the training set's runs, in structure-of-arrays blocks
//! spread over the cores with rayon.
//!
//! A block is one training run with up to `WIDTH` candidates in its lanes. Blocks are
//! independent and each lane performs the same operations whatever its neighbours, so the result
//! does not depend on the thread count, the block size or which lane a candidate lands in.

mod arm;
mod mass;
mod runs;
pub mod vmath;

pub use arm::{ArmKernel, WIDTH as ARM_WIDTH};
pub use mass::{
    MassKernel, NARROW as MASS_NARROW, WIDTH_AVX512 as MASS_WIDTH_AVX512,
    WIDTH_PORTABLE as MASS_WIDTH_PORTABLE,
};

pub use runs::{LaneOutcome, lane_duty_of, simulate_lanes};

use super::fitness::{Candidate, Evaluation, simulate_set};
use super::set::{PlantTemplate, TrainingSet};
use super::simd::SimdPath;
use crate::error::ParamError;
use crate::policy::{NeuralPolicy, quantize};
use rayon::prelude::*;

/// How a lane chooses its duty: a network, or a fixed number of admittance samples per period.
#[derive(Debug, Clone, Copy, PartialEq)]
#[allow(clippy::large_enum_variant)] // inline weights: no indirection once per period per lane
pub enum LaneDuty {
    /// The neural policy, evaluated at each period's first sample.
    Neural(NeuralPolicy),
    /// `n_a = floor(n P + 0.5)` admittance samples in every period.
    Fixed(u32),
}

/// A lane's outcome.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LaneResult {
    /// `J` (m² s), or `None` if the run diverged.
    pub cost: Option<f64>,
    /// Samples measured before the run ended (as [`crate::sim::Outcome::samples`]).
    pub samples: usize,
    /// Whether a control fault ended it (the arm's set-point outside the workspace or
    /// singular: [`crate::error::Fault::Control`]) rather than a divergence.
    pub failed: bool,
}

/// The blocks `(first lane, width)` that hold `n` lanes: full blocks of `wide`, then the
/// remainder in blocks of `narrow` (so 200 candidates fill 200 lanes rather than 224).
fn lane_blocks(n: usize, wide: usize, narrow: usize) -> Vec<(usize, usize)> {
    let full = n / wide;
    let mut blocks: Vec<(usize, usize)> = (0..full).map(|g| (g * wide, wide)).collect();
    let mut start = full * wide;
    while start < n {
        blocks.push((start, narrow));
        start += narrow;
    }
    blocks
}

/// Whether the reference is finite and inside the divergence bound, as the scalar loop checks
/// it at every sample.
fn reference_ok(r: &crate::reference::Reference, bound: f64) -> bool {
    let x = r.position();
    x.is_finite() && r.velocity().is_finite() && x.abs() <= bound
}

/// The plant-specific kernel.
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)] // one per training
enum Kernel {
    Mass(MassKernel),
    Arm(ArmKernel),
}

/// The fitness of many candidates on one training set, computed in batches.
#[derive(Debug, Clone)]
pub struct BatchFitness {
    set: TrainingSet,
    kernel: Kernel,
}

impl BatchFitness {
    /// Validates `set` and precomputes what its runs share (reference, command, noise); the
    /// kernels run on the fastest path this CPU supports ([`SimdPath::detect`]).
    pub fn new(set: TrainingSet) -> Result<Self, ParamError> {
        Self::with_simd(set, SimdPath::detect())
    }

    /// As [`Self::new`], on `simd` where this CPU supports it, else on the portable path
    /// ([`Self::simd`] tells which). [`SimdPath::Portable`] forces the portable path.
    pub fn with_simd(set: TrainingSet, simd: SimdPath) -> Result<Self, ParamError> {
        set.validate()?;
        let kernel = match &set.plant {
            PlantTemplate::Mass(_) => {
                let setups: Vec<_> = set
                    .run_specs()
                    .map(|r| set.mass_setup(&r).expect("mass plant"))
                    .collect();
                Kernel::Mass(MassKernel::new(&setups, simd))
            }
            PlantTemplate::Arm(_) => {
                let setups: Vec<_> = set
                    .run_specs()
                    .map(|r| set.arm_setup(&r).expect("arm plant"))
                    .collect();
                Kernel::Arm(ArmKernel::new(&setups, simd))
            }
        };
        Ok(Self { set, kernel })
    }

    /// The path the kernels run on.
    pub fn simd(&self) -> SimdPath {
        match &self.kernel {
            Kernel::Mass(k) => k.simd(),
            Kernel::Arm(k) => k.simd(),
        }
    }

    /// The training set.
    pub fn set(&self) -> &TrainingSet {
        &self.set
    }

    /// Per-run costs (`None`: did not finish), `[candidate][run]`.
    ///
    /// # Panics
    /// If a neural candidate's input count is not the plant's.
    pub fn costs(&self, candidates: &[Candidate]) -> Vec<Vec<Option<f64>>> {
        let runs = self.set.runs();
        let period = self.set.plant.sim().timing.period_samples;
        for c in candidates {
            if let Candidate::Neural(n) = c {
                assert_eq!(n.inputs(), self.set.plant.inputs(), "network inputs");
            }
        }
        // The lane duties of candidates `start..start + n` on run `r`.
        let lanes = |start: usize, n: usize, r: usize| -> Vec<LaneDuty> {
            let ke = self.set.run(r).stiffness;
            candidates[start..(start + n).min(candidates.len())]
                .iter()
                .map(|c| lane_duty(c, ke, period))
                .collect()
        };
        // Blocks of (first candidate, width): full blocks, then for the mass the remainder in
        // narrow blocks, so a population of 200 fills 200 lanes rather than 224.
        let (wide, narrow) = match &self.kernel {
            Kernel::Mass(k) => (k.width(), MASS_NARROW),
            Kernel::Arm(_) => (ARM_WIDTH, ARM_WIDTH),
        };
        let blocks = lane_blocks(candidates.len(), wide, narrow);
        // (first candidate, run, the block's lanes), blocks × runs in parallel.
        let results: Vec<(usize, usize, Vec<LaneResult>)> = (0..blocks.len() * runs)
            .into_par_iter()
            .map(|j| {
                let ((start, w), r) = (blocks[j / runs], j % runs);
                let l = lanes(start, w, r);
                let res = match (&self.kernel, w) {
                    (Kernel::Mass(k), MASS_WIDTH_AVX512) => k
                        .block::<MASS_WIDTH_AVX512, _>(r, &l, |_, _, _, _, _| {})
                        .to_vec(),
                    (Kernel::Mass(k), MASS_WIDTH_PORTABLE) => k
                        .block::<MASS_WIDTH_PORTABLE, _>(r, &l, |_, _, _, _, _| {})
                        .to_vec(),
                    (Kernel::Mass(k), _) => k
                        .block::<MASS_NARROW, _>(r, &l, |_, _, _, _, _| {})
                        .to_vec(),
                    (Kernel::Arm(k), _) => k.block(r, &l, |_, _, _, _| {}).to_vec(),
                };
                (start, r, res)
            })
            .collect();
        let mut out = vec![vec![None; runs]; candidates.len()];
        for (start, r, res) in results {
            for (i, lr) in res.iter().enumerate() {
                if let Some(row) = out.get_mut(start + i) {
                    row[r] = lr.cost;
                }
            }
        }
        out
    }

    /// The evaluation of each candidate.
    pub fn evaluate(&self, candidates: &[Candidate]) -> Vec<Evaluation> {
        self.costs(candidates)
            .iter()
            .map(|c| Evaluation::from_costs(&self.set, c))
            .collect()
    }

    /// `F` of each parameter vector (the objective the optimisers minimise). A vector that is
    /// not a valid network (wrong length, non-finite values) gets the fitness of a candidate
    /// whose every run failed.
    pub fn fitness(&self, params: &[Vec<f64>]) -> Vec<f64> {
        let inputs = self.set.plant.inputs();
        let max_scale = self.set.cost_scale.iter().copied().fold(1.0_f64, f64::max);
        let worst = self.set.penalty * max_scale * self.set.stiffness.len() as f64;
        let valid: Vec<Option<Candidate>> = params
            .iter()
            .map(|p| {
                NeuralPolicy::from_params(inputs, p)
                    .ok()
                    .map(Candidate::Neural)
            })
            .collect();
        let ok: Vec<Candidate> = valid.iter().flatten().cloned().collect();
        let mut fit = self.evaluate(&ok).into_iter().map(|e| e.fitness);
        valid
            .iter()
            .map(|v| match v {
                Some(_) => fit.next().expect("one evaluation per valid vector"),
                None => worst,
            })
            .collect()
    }

    /// The scalar reference for the same candidate (for tests and reports).
    pub fn reference(&self, candidate: &Candidate) -> Result<Evaluation, ParamError> {
        let outcomes = simulate_set(&self.set, candidate)?;
        let costs: Vec<Option<f64>> = outcomes.iter().map(|o| o.cost).collect();
        Ok(Evaluation::from_costs(&self.set, &costs))
    }

    /// The mass kernel, if the plant is the mass (for tests and benchmarks).
    pub fn mass_kernel(&self) -> Option<&MassKernel> {
        match &self.kernel {
            Kernel::Mass(k) => Some(k),
            Kernel::Arm(_) => None,
        }
    }

    /// The arm kernel, if the plant is the arm (for tests and benchmarks).
    pub fn arm_kernel(&self) -> Option<&ArmKernel> {
        match &self.kernel {
            Kernel::Arm(k) => Some(k),
            Kernel::Mass(_) => None,
        }
    }
}

/// A candidate's lane duty on a run of stiffness `ke`.
pub fn lane_duty(c: &Candidate, ke: f64, period: u32) -> LaneDuty {
    match (c, c.fixed_duty(ke)) {
        (Candidate::Neural(n), _) => LaneDuty::Neural(*n),
        (_, Some(n)) => LaneDuty::Fixed(quantize(n, period)),
        (_, None) => unreachable!("only the network has no fixed duty"),
    }
}
