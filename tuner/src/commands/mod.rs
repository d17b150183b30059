//! One module per subcommand.

pub mod calibrate;
pub mod config;
pub mod fis;
pub mod paper;
pub mod sensitivity;
pub mod simulate;
pub mod tune;

use std::io::Write;

use crate::error::{CliError, CliResult};

/// Writes to standard output and flushes; a reader that went away ends the command quietly
/// ([`CliError::StdoutClosed`]), any other write error is a runtime error (exit 1).
pub fn emit(args: std::fmt::Arguments) -> CliResult<()> {
    let mut out = std::io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.flush())
        .map_err(CliError::stdout)
}

/// `println!` that returns write errors instead of panicking.
#[macro_export]
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::commands::emit(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `print!` that returns write errors instead of panicking.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {
        $crate::commands::emit(format_args!($($t)*))
    };
}
