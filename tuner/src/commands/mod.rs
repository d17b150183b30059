//! One module per subcommand.

pub mod config;
pub mod fis;
pub mod simulate;
