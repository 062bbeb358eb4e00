//! # impadm-scenario — scenario files
//!
//! A scenario is a TOML file describing one or more runs of a plant under a controller. Keys not
//! given take the thesis's nominal values (thesis §2.7), so a few lines suffice:
//!
//! ```toml
//! plant = "mass"
//! [controller]
//! kind = "hybrid"
//! duty = 0.6
//! [environment]
//! stiffness = 1300
//! ```
//!
//! The top-level keys are the base; each `[[runs]]` entry overrides any of them for one run (with
//! `name = "…"` as its label). Command-line overrides (`--set key=value`) apply to every run after
//! the merge, or to one run with `runs.<name or index>.key=value`. Every key is checked: unknown
//! keys, wrong types and invalid values are errors that name the key and the value.
//!
//! The keys are documented in `docs/SCENARIO.md`.

mod adaptive;
mod doc;
mod error;
pub mod evaluate;
mod load;
mod overrides;
mod resolve;
pub mod stability;
pub mod sweep;
pub mod train;
pub mod weights;

pub use doc::{
    ArmDoc, ArmModelDoc, CommandDoc, ContactDoc, ControllerDoc, ControllerKindDoc, EnvironmentDoc,
    EstimatorDoc, MassDoc, PlantKind, PolicyDoc, RunDoc, SensorDoc, ServoDoc, StiffnessDoc,
    StiffnessProfileDoc, SupervisorDoc, TargetDoc, TimingDoc,
};
pub use error::ScenarioError;
pub use load::{Run, Scenario, Setup, load_file, load_str, load_str_at};
pub use overrides::Override;
