//! Sensitivity analysis (design §12), one test binary: estimators against analytic indices and
//! closed-form expectations ([`methods`]), exact sharding and resume ([`shards`]), job
//! validation, plans and reports ([`jobs`]), thread-count determinism ([`determinism`]) and the
//! formation as a target ([`model`]).

// Parallel arrays (estimates, analytic values, half-widths) read best indexed by factor.
#![allow(clippy::needless_range_loop)]

mod determinism;
mod figures;
mod fixtures;
mod given;
mod jobs;
mod keys;
mod methods;
mod model;
mod reliability;
mod shards;
