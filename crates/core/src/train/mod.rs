//! Offline training of the neural duty policy (thesis §5.2, §5.4; MODEL §13).
//!
//! * [`set`] — the training set: a plant, the stiffnesses and steps, one noise stream per run.
//! * [`fitness`] — `F = max(R_fwd, R_bwd)` (eq 5.6–5.8) with the scalar simulator, the reference.
//! * [`heldout`] — out-of-sample evaluation: fresh noise seeds, any stiffnesses, the policy
//!   against every fixed duty with medians, spreads and win counts.
//! * [`kernel`] — the same fitness for many candidates at once, in structure-of-arrays lanes
//!   spread over the cores.
//! * [`lanes`] — the lane type the kernels are written in.
//! * [`simd`] — the kernels' runtime CPU dispatch (AVX-512 or portable).
//! * [`optim`] — the GA (MATLAB `ga` semantics), CMA-ES, and the two-stage schedule.
//!
//! Everything here is pure: no files, no printing; optimisers report through observers.

pub mod fitness;
pub mod heldout;
pub mod kernel;
pub mod lanes;
pub mod optim;
pub mod set;
pub mod simd;

pub use fitness::{
    Candidate, Evaluation, check_set, evaluate_reference, simulate_run, simulate_set,
    simulate_set_observed,
};
pub use heldout::{HeldOut, HeldOutResult, Spread, StiffnessResult, Wins};
pub use kernel::BatchFitness;
pub use set::{PlantTemplate, RunSpec, SecondStep, TrainingSet};
pub use simd::SimdPath;
