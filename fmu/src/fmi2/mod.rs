//! The exported FMI 2.0 functions: thin `extern "C"` shims. Every entry point checks its
//! pointers, runs inside `catch_unwind` (no panic crosses the FFI) and delegates to
//! [`ModelInstance`](crate::instance::ModelInstance).
//!
//! Grouped as the standard's sections (design §10.1): [`common`] (§2.1.4 to §2.1.6, §2.1.9),
//! [`values`] (§2.1.7), [`fmu_state`] (§2.1.8), [`model_exchange`] (§3.2),
//! [`co_simulation`] (§4.2); [`handles`] is the registry of live instances and FMU states
//! (the library's one piece of global state), `guard.rs` the one `catch_unwind` guard.
#![allow(non_snake_case, clippy::missing_safety_doc)]

pub mod co_simulation;
pub mod common;
pub mod fmu_state;
mod guard;
pub mod handles;
pub mod model_exchange;
pub mod values;

pub use co_simulation::*;
pub use common::*;
pub use fmu_state::*;
pub use handles::live_handles;
pub use model_exchange::*;
pub use values::*;
