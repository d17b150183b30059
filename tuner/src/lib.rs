//! quadform-tuner: the `quadform` command line, tuning, sensitivity analysis, reports.

pub mod cli;
pub mod commands;
pub mod error;
pub mod paper;
pub mod plan;
pub mod presets;
pub mod trace;
