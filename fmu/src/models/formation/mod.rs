//! QuadFormation (Co-Simulation): the whole closed loop, N vehicles fixed when the FMU is built
//! (design §10).
//!
//! Parameters: every scalar setting of the scenario (`Scenario::scalar_settings`, array
//! elements as `key[i]`, 0-based as in the configuration), all `fixed`, plus the String
//! parameter `config`: TOML merged over `resources/start.toml` for what is not scalar
//! (waypoints, offset lists, rule tables, per-channel law overrides). Precedence at
//! initialisation: start.toml < `config` < parameters the importer set explicitly.
//! Inputs: the leader reference `ref.{x,y,z,yaw}` (used when `reference.kind = "external"`)
//! and an extra wind `wind.{x,y,z}`. Outputs: every signal of design §1.
//!
//! Files: [`variables`] (the table and the GUID lookup), [`config`] (the scenario of an
//! instance), [`model`] (the live closed loop and its model interface), [`package`] (the
//! archive, tuned FMUs included).

pub mod config;
pub mod model;
pub mod package;
pub mod variables;

pub use model::QuadFormation;
pub use package::{package_scenario, reference_csv, start_toml_of};
pub use variables::{canonical_scenario, for_guid, table, MAX_VEHICLES, NAME};

use crate::runtime::{decode_snapshot, ModelEntry};

/// QuadFormation in the model registry.
pub const ENTRY: ModelEntry = ModelEntry {
    name: variables::NAME,
    fixed_guid: None,
    find: variables::find,
    build: model::build,
    restore: model::restore,
    decode_snapshot: decode_snapshot::<quadform_model::sim::Snapshot>,
    package: package::package,
};
