//! # impadm — the pure core
//!
//! Simulation, control and cost of the adaptive hybrid impedance/admittance controller
//! (Ott, Mukherjee & Nakamura; the source thesis's chapters 2–5), as `docs/MODEL.md` states it.
//!
//! The crate has no files, no printing and no global state. Its pieces:
//!
//! * [`plant`] — the [`Plant`](plant::Plant) trait: a robot, its drive and its environment, as a
//!   pure right-hand side `ẋ = f(t, x, u)`; [`mass`] is the 1-DOF plant of thesis ch. 2.
//! * [`control`] — clocked controllers (`update(&mut self, input) -> command`) at period `T`: pure
//!   impedance, pure admittance and the [`Hybrid`](control::Hybrid) switch with its state
//!   transfer. The same objects run in a 1 kHz deployment loop.
//! * [`policy`] — the duty-cycle policies and the quantiser; [`estimate`] — the online stiffness
//!   estimator the estimated-map policy reads.
//! * [`contact`] — the contact law: the thesis's bilateral spring or a unilateral wall (MODEL §6a),
//!   and the contact metrics of a trace.
//! * [`sensor`], [`profile`], [`reference`], [`cost`], [`integrate`] — the parts the simulator uses.
//! * [`sim`] — the one loop that owns time: the two-rate digital loop of MODEL §2.
//! * [`label`] — a finished run's label (converged, oscillating, diverging) from its error
//!   envelope.
//! * [`stability`] — the exact period map of the linear closed loop and its spectral radius
//!   (thesis §2.6.2, eq 4.6).
//! * [`train`] — offline training of the neural duty policy: fitness, batched kernels, optimisers.
//!
//! ```
//! use impadm::mass::{MassSetup, ControllerKind};
//! let setup = MassSetup::nominal(1300.0);        // thesis §2.7 parameters, k_e = 1300 N/m
//! let run = setup.run(ControllerKind::Hybrid { duty: 0.6 }).unwrap();
//! assert!(run.stable());
//! assert!(run.settled()); // converged, not merely inside the divergence bound
//! assert!(run.cost.unwrap() < 1e-4);
//! ```

#![cfg_attr(test, allow(clippy::float_cmp))] // exact comparisons in tests are deliberate

pub mod arm;
pub mod contact;
pub mod control;
pub mod cost;
pub mod error;
pub mod estimate;
pub mod integrate;
pub mod label;
pub mod lin;
pub mod mass;
pub mod ndof;
pub mod plant;
pub mod policy;
pub mod profile;
pub mod reference;
pub mod safety;
pub mod sensor;
pub mod setup;
pub mod sim;
pub mod stability;
pub mod target;
pub mod timing;
pub mod train;

pub use error::{Fault, ParamError};
pub use label::RunLabel;
pub use timing::Timing;

/// The README's Rust examples compile and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct ReadmeDoctests;
