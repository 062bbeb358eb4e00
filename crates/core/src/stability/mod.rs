//! Stability of the switched closed loop (thesis §2.6.2, §4.2 eq 4.2–4.7; MODEL §14).
//!
//! With Coulomb friction and force noise off, a constant stiffness `k_e` and the command at
//! `x_0 = 0`, the hybrid with a fixed duty cycle `n` is a linear, `δ`-periodic system. Its
//! complete state `z` at the switching-period boundaries `t = kδ` obeys `z_{k+1} = Φ z_k`, and it
//! is asymptotically stable iff the spectral radius `ρ(Φ) < 1`; a deviation then decays like
//! `ρ^{t/δ}`. (A constant `x_0 ≠ 0` adds a constant term, `z_{k+1} = Φ z_k + c`: same `Φ`, same
//! verdict, about the periodic steady state.)
//!
//! # The exact map ([`period_map`])
//!
//! `Φ` is computed from the simulator's own [`Simulation::step`](crate::sim::Simulation::step),
//! so the analysis and the simulation cannot disagree: column `j` is the state after one period
//! of `P = δ/T` samples started at a period boundary (slot 0, the duty chosen afresh) from the
//! `j`-th unit vector. It contains everything the digital implementation does: the 1 kHz
//! sampling, the zero-order hold of the impedance force, the first-order hold of the servo
//! set-point with the servo at the plant rate, RK4 at `h`, the exact ZOH admittance model, the
//! measured transfer with its backward difference, the model mass `m̂`, viscous friction and the
//! force delay at the plant-step resolution.
//!
//! The state vector ([`StateLayout`]) holds what carries memory across a period boundary:
//!
//! * the plant state `(x, ẋ)`;
//! * the sensor's delay line, `⌊T_d/h⌋ + 2` force samples, oldest first. Its newest sample
//!   always equals `−k_e x` and, for a delay that is a whole number of plant steps, its oldest
//!   is never read: each of these adds one zero eigenvalue;
//! * only for `n = 1` without the reset: the admittance model's state `(x_d, ẋ_d)`, which
//!   carries over (pure admittance, MODEL §9). For `n < 1` each period starts in impedance,
//!   which drops it (eq 2.16), and a fresh transfer (eq 2.12–2.14) rebuilds it within the
//!   period: it is not a state of `Φ`. With the thesis's reset (`FullDuty::Reset`) an `n = 1`
//!   period rebuilds it too, from the transfer at its boundary, whose backward difference reads
//!   the previous sample's impedance command: that command is then a state of `Φ` instead.
//!
//! Otherwise the last impedance command (the hybrid's memory for the transfer's backward
//! difference `Ḟ_i`) is left out: a switch reads it only right after an impedance sample of the
//! same period, which has overwritten it; for `n = 1` without the reset it is never written, and
//! keeping it would only add a spurious eigenvalue 1. The accessors can still read and write it
//! ([`read_state`] with a layout that includes it), which the tests use to show it is dead. The
//! dimension is therefore `⌊T_d/h⌋ + 4` (plus 2 for `n = 1`, plus 1 for `n = 1` with the reset):
//! 24, 26 or 25 at `T_d = 2 ms`, `h = 0.1 ms`.
//!
//! **Decision** ([`linear_setup`]): the analysis takes the setup's plant, model, gains, clocks
//! and delay as they are and removes only what is not linear and time-invariant: Coulomb friction
//! (`F_c = 0`), the force noise (`σ = 0`), the command (`x_0 ≡ 0`). Viscous friction `c_v` is
//! linear and stays; the case "without friction" is a setup with `c_v = 0` too (MODEL §14). A
//! time-varying stiffness is an error. The duty is quantised as the controller does (MODEL §9).
//!
//! # The thesis's model ([`continuous_model_map`])
//!
//! Eq 4.6, `Φ_4.6 = S_ia e^{A_a nδ} S_ai e^{A_i(1−n)δ}` on `(x, ẋ)`: continuous time, no delay,
//! the ideal impedance dynamics `A_i` (as if `m̂ = m`), the transfer with the exact `Ḟ`
//! (eq 2.15, with `m̂`), and at `n = 1` an admittance period that starts with a transfer (the
//! thesis's reset). Comparing it with the exact map shows what the delay and the digital
//! implementation change.
//!
//! # Beyond the 1-DOF plant
//!
//! [`period_matrix`], [`run_period`] and the state accessors are generic over the plant, the
//! laws and the duty policy. For a nonlinear plant the map is not linear: the [`arm`] analysis
//! finds the period map's fixed point (the periodic steady state) by Newton's method and
//! differences [`run_period`] about it ([`linearise`]).

pub mod arm;
mod continuous;
mod eigen;
mod grid;
pub mod linearise;
mod period;
mod state;

pub use arm::{
    ArmCoordinates, ArmGridRow, ArmPeriodMap, arm_max_stable_duty, arm_period_map,
    arm_period_map_with, arm_rho_grid, arm_rho_grid_observed,
};
pub use continuous::{
    admittance_matrix, continuous_model_map, continuous_model_radius, impedance_matrix,
};
pub use eigen::{eigenvalues, spectral_radius};
pub use grid::{
    Duties, GridRow, max_stable_duty, max_stable_in, rho_grid, rho_grid_observed, setup_at,
};
pub use linearise::{FixedPoint, LinearisationOptions, central_jacobian, fixed_point};
pub use period::{
    PeriodMap, boundary_layout, linear_setup, period_map, period_matrix, run_period,
    spectral_radius_of,
};
pub use state::{HybridSim, Probe, StateLayout, VectorState, labels, read_state, write_state};
