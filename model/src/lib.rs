//! quadform-model: the physics and control of a leader–follower quadcopter formation.
//!
//! Pure and deterministic: no I/O, no FFI, no threads. The FMU, the CLI and the tuner all drive
//! [`sim::Simulation`]; none of them re-implements physics. See docs/design.md for the behaviour.

pub mod alias;
pub mod allocation;
pub mod channel;
pub mod control;
pub mod disturbance;
pub mod docs;
pub mod error;
pub mod formation;
pub mod fuzzy;
pub mod keypath;
pub mod link;
pub mod metrics;
pub mod names;
pub mod params;
pub mod plant;
pub mod preset;
pub mod reference;
pub mod report;
pub mod rng;
pub mod scenario;
pub mod signals;
pub mod sim;
pub mod trace;

pub use channel::Channel;
pub use error::ConfigError;
pub use names::Named;
pub use params::PlantParams;
pub use preset::Preset;
pub use report::RunReport;
pub use scenario::Scenario;
pub use sim::{SimError, Simulation, Snapshot};
