//! QuadWind (Co-Simulation): the formation's shared wind for composing it from FMUs (design
//! §10.6): the closed loop's mean wind, Dryden turbulence and gust, one process advanced per
//! physics step from the leader's altitude and evaluated at each vehicle's own altitude.
//!
//! Parameters: `seed`, `sim.dt`, `disturbance.kind` and `disturbance.wind.*` (the scenario's
//! keys) and `config`. Inputs `uav<i>.z` (connect each QuadPlant's `z`), outputs
//! `uav<i>.wind.{x,y,z}` (connect to QuadPlant i's `wind.*`). The vehicle count is fixed when
//! the FMU is built (`build-fmu --vehicles N`). Timing: [`model`].
//!
//! Files: [`variables`] (the table), [`model`] (the live process), [`package`] (the archive).

pub mod model;
pub mod package;
pub mod variables;

pub use model::{QuadWind, WindState};
pub use variables::{table, NAME};

use crate::runtime::{decode_snapshot, ModelEntry};

/// QuadWind in the model registry.
pub const ENTRY: ModelEntry = ModelEntry {
    name: variables::NAME,
    fixed_guid: None,
    find: variables::find,
    build: model::build,
    restore: model::restore,
    decode_snapshot: decode_snapshot::<WindState>,
    package: package::package,
};
