//! QuadPlant: one vehicle's plant (design §2, §10) as Co-Simulation and Model Exchange.
//!
//! Inputs ω1..ω4 (start at hover) and wind; outputs the 12 states; parameters the physical ones,
//! the equations (`paper` | `full`), ground contact, the CS internal step and the initial state
//! (default z0 = 1 m). The motor lag τ_m is 0, so there are exactly 12 continuous states.
//! Motor commands are clamped to [w_min, w_max] (the motors' range), in CS and ME alike.
//!
//! Ground contact (off by default) follows design §15: lift-off when k Σω² > m g strictly, at the
//! start of a step; touch-down when an airborne step ends with z < 0. In Model Exchange the one
//! event indicator is z while airborne and k Σω² − m g while grounded (a constant 1 when ground
//! contact is off).
//!
//! Model Exchange provides fmi2GetDirectionalDerivative: exact partial derivatives of the state
//! derivatives and the state outputs with respect to the 12 states and 13 inputs
//! ([`QuadPlant::directional_derivative`], on `Plant::derivatives_tangent` of the model crate).
//!
//! Files: [`variables`] (the table and start.toml), [`model`] (the live plant and its model
//! interface), [`noise`] (the internal force and torque noise), [`package`] (the archive's
//! reference result and notes).

pub mod model;
pub mod noise;
pub mod package;
pub mod variables;

pub use model::QuadPlant;
pub use variables::{default_table, pos, NAME};

use crate::runtime::{decode_snapshot, ModelEntry};

/// QuadPlant in the model registry.
pub const ENTRY: ModelEntry = ModelEntry {
    name: variables::NAME,
    fixed_guid: Some(variables::guid),
    find: variables::find,
    build: model::build,
    restore: model::restore,
    decode_snapshot: decode_snapshot::<QuadPlant>,
    package: package::package,
};
