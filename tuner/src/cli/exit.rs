//! How a command ends: its errors and their exit codes (0 success, 2 bad usage or
//! configuration, 1 runtime failure, 3 a tuning job whose result violates its constraints; a
//! closed standard output is a quiet 0), and writing to standard output without panicking.

use quadform_model::ConfigError;
use quadform_tuner::error::Error;

/// A failure of a command.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad usage or configuration: exit code 2.
    #[error("{0}")]
    Usage(String),
    /// A configuration value out of range, unknown key or wrong type: exit code 2.
    #[error("invalid configuration: {0}")]
    Config(#[from] ConfigError),
    /// Anything that went wrong while running: exit code 1.
    #[error(transparent)]
    Runtime(#[from] anyhow::Error),
    /// Standard output was closed by its reader (`quadform … | head`): a quiet end, exit 0.
    #[error("standard output closed")]
    StdoutClosed,
    /// The job ran and wrote its reports, but its result violates a constraint: exit code 3.
    #[error("{0}")]
    Infeasible(String),
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage(_) | CliError::Config(_) => 2,
            CliError::Runtime(_) => 1,
            CliError::StdoutClosed => 0,
            CliError::Infeasible(_) => 3,
        }
    }

    /// A failed write to standard output: quiet when the reader went away, else exit 1.
    pub fn stdout(e: std::io::Error) -> Self {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            CliError::StdoutClosed
        } else {
            CliError::Runtime(anyhow::anyhow!("writing to standard output: {e}"))
        }
    }

    pub fn usage(msg: impl Into<String>) -> Self {
        CliError::Usage(msg.into())
    }
}

impl From<Error> for CliError {
    fn from(e: Error) -> Self {
        match e {
            Error::Config(c) => CliError::Config(c),
            Error::Input(m) => CliError::Usage(m),
            Error::Write { cause, .. } if cause.kind() == std::io::ErrorKind::BrokenPipe => {
                CliError::StdoutClosed
            }
            other => CliError::Runtime(anyhow::Error::new(other)),
        }
    }
}

pub type CliResult<T> = std::result::Result<T, CliError>;

/// The tuner's exit codes: a bad job, an unusable backend, a refused start or a missing FMU
/// library is usage (2); a failure while running is runtime (1). The message is the library's
/// (`commands::tune` words some for the command line first).
impl From<quadform_tune::TuneError> for CliError {
    fn from(e: quadform_tune::TuneError) -> Self {
        use quadform_tune::TuneError;
        match e {
            TuneError::Config(c) => CliError::Usage(format!("invalid tuning job: {c}")),
            TuneError::Backend { .. }
            | TuneError::VehicleCount { .. }
            | TuneError::Refused(_)
            | TuneError::FmuLibrary { .. } => CliError::Usage(e.to_string()),
            TuneError::Fmu { .. } | TuneError::Io { .. } | TuneError::Runtime(_) => {
                CliError::Runtime(anyhow::anyhow!(e.to_string()))
            }
        }
    }
}

use std::io::Write;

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
        $crate::cli::exit::emit(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `print!` that returns write errors instead of panicking.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => {
        $crate::cli::exit::emit(format_args!($($t)*))
    };
}
