//! quadform-fmu: the FMI 2.0 FMUs of quadform (design §10).
//!
//! One shared library serves every FMU; fmi2Instantiate picks the model by GUID:
//! - `QuadFormation` (Co-Simulation): the closed-loop formation `Simulation`;
//! - `QuadPlant` (Co-Simulation and Model Exchange): one vehicle's plant;
//! - `QuadController` (Co-Simulation): one vehicle's controller, the closed loop's own update;
//! - `QuadWind` (Co-Simulation): the formation's shared wind.
//!
//! Layout (design §10): [`runtime`] (the model interface the FMI layer calls), [`registry`]
//! (the one table of models), [`models`] (one directory per FMU model), [`variables`] (the
//! variable table of a model), [`model_description`] (XML from the table), [`instance`] (the
//! FMI state machine), [`fmi2`] (the `extern "C"` shims, `catch_unwind` at every entry),
//! [`state`] (FMU state serialisation), [`package`] (writing the .fmu archives), [`system`]
//! (the formation as a system of these FMUs: the SSP file and the container description).
//! No threads and no thread-locals. The one piece of global state is the registry of the
//! handles the library handed out ([`fmi2::handles`], design §10.1): a process-global
//! `Mutex` over the live instances and FMU states, keyed by opaque numbers that are never
//! reused. Every entry point looks its handles up there first, so a freed, foreign or garbage
//! handle is refused and never read; fmi2FreeInstance frees the instance's states too.
//! Instances are otherwise independent, and the library may be unloaded right after the last
//! fmi2FreeInstance: the registry then holds no memory.

pub mod ffi;
pub mod fmi2;
pub mod instance;
pub mod logging;
pub mod model_description;
pub mod models;
pub mod package;
pub mod registry;
pub mod runtime;
pub mod state;
pub mod system;
pub mod variables;
