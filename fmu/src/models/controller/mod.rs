//! QuadController (Co-Simulation): one vehicle's cascade (fuzzy) PID controller exactly as in
//! the closed loop, for composing the formation from FMUs (design §10).
//!
//! Parameters: `vehicle` (1 = the leader), every scalar scenario setting a controller reads
//! (`controller`, `ctrl.*`, `pid.*`, `fuzzy.*`, `alloc.*`, `plant.*` as its plant model,
//! `formation.*` for the slot and who followers follow, `reference.*`, `disturbance.kind`,
//! `disturbance.noise_scale` and `disturbance.sensor.*` with `seed` for its sensor noise,
//! `sim.dt` for the clock), and `config` (TOML for the rest), as in QuadFormation. Inputs: the
//! vehicle's true state under QuadPlant's output names, `grounded`, a follower's
//! `leader.{x,y,z,yaw}` (the leader controller's `measured.*`), the leader's `ref.*`
//! (reference.kind = external). Outputs: `motor.w1..w4` (QuadPlant's input names),
//! `measured.*`, `setpoint.*`, `error.*`, `gain.<ch>.{kp,ki,kd}`. Timing: [`model`].
//!
//! One control update is `quadform_model::control::vehicle::update`, the function the closed
//! loop calls for each vehicle, and the sensor noise is the vehicle's own stream of `seed`:
//! the same scenario gives the same commands in both shapes.
//!
//! Files: [`variables`] (the table), [`model`] (the live controller), [`package`] (the
//! archive).

pub mod model;
pub mod package;
pub mod variables;

pub use model::{ControllerState, QuadController};
pub use variables::{default_table, NAME};

use crate::runtime::{decode_snapshot, ModelEntry};

/// QuadController in the model registry.
pub const ENTRY: ModelEntry = ModelEntry {
    name: variables::NAME,
    fixed_guid: Some(variables::guid),
    find: variables::find,
    build: model::build,
    restore: model::restore,
    decode_snapshot: decode_snapshot::<ControllerState>,
    package: package::package,
};
