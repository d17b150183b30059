//! The FMU models, one directory each (design §10): a variable table, a live model
//! implementing [`crate::runtime::FmuModel`], packaging, and a [`crate::runtime::ModelEntry`]
//! that `registry.rs` lists.

pub mod controller;
pub mod formation;
pub mod plant;
pub mod wind;
