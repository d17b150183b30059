//! The cascade fuzzy PID controller (design §3): one file per piece, this module only lists them.
//!
//! - [`law`]: the seam, what a channel law gets and gives ([`law::ChannelLaw`]);
//! - [`pid`], [`fuzzy_pid`]: the laws, each with its configuration and defaults;
//! - [`registry`]: the registered laws, dispatched per channel ([`registry::Law`]);
//! - [`config`]: the law names ([`ControllerKind`]), `[ctrl]` and the cascade's configuration;
//! - [`cascade`]: one vehicle's position loop, thrust-vector inversion, attitude loop and
//!   allocation (design §3, §15).

pub mod cascade;
pub mod config;
pub mod fuzzy_pid;
pub mod law;
pub mod pid;
pub mod registry;
pub mod vehicle;

pub use crate::allocation::AllocConfig;
pub use crate::channel::PerChannel;
pub use cascade::{Cascade, ControlOutput, Measurement, Setpoint};
pub use config::{ChannelOverrides, ControlConfig, ControllerKind, CtrlTiming};
pub use fuzzy_pid::{default_fuzzy, FuzzyConfig, KiLaw};
pub use pid::{default_pid, PidConfig};
