//! quadform-model: the physics and control of a leader–follower quadcopter formation.
//!
//! Pure and deterministic: no I/O, no FFI, no threads. The FMU, the CLI and the tuner all drive
//! [`sim::Simulation`]; none of them re-implements physics. See SPEC.md for the behaviour.

pub mod allocation;
pub mod channel;
pub mod disturbance;
pub mod error;
pub mod fuzzy;
pub mod metrics;
pub mod params;
pub mod rng;

pub use channel::Channel;
pub use error::ConfigError;
pub use params::PlantParams;
