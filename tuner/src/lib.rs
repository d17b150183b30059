//! quadform-tuner: the `quadform` command line, tuning, sensitivity analysis, reports.

pub mod sensitivity;
