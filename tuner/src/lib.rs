//! quadform-tuner: the `quadform` command line, tuning, sensitivity analysis, reports.

pub mod fmi;
pub mod sensitivity;
