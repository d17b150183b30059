//! One module per subcommand.

pub mod calibrate;
pub mod config;
pub mod fis;
pub mod paper;
pub mod sensitivity;
pub mod simulate;
pub mod tune;
