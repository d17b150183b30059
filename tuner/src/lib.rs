//! quadform-tuner: the `quadform` command line, tuning, sensitivity analysis, reports.

pub mod cli;
pub mod commands;
pub mod error;
pub mod setup;
pub mod study;
pub mod trace;
