//! Errors of the study library ([`Error`]) and, at the command-line edge, their exit codes
//! ([`CliError`]: 0 ok, 2 usage/config, 1 runtime).

use std::path::PathBuf;

use quadform_model::ConfigError;
use quadform_plot::PlotError;

/// A failure of the study library (scenario setup, traces, the paper study, calibration).
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value out of range, an unknown key or a wrong type.
    #[error("invalid configuration: {0}")]
    Config(#[from] ConfigError),
    /// An input the user gave that cannot be used (an unreadable or invalid file, a bad
    /// setting): the message says which and why.
    #[error("{0}")]
    Input(String),
    /// Reading or writing a file failed.
    #[error("{what} {}: {cause}", path.display())]
    Io {
        what: &'static str,
        path: PathBuf,
        cause: std::io::Error,
    },
    /// Writing to a stream (standard output, a CSV writer) failed.
    #[error("{what}: {cause}")]
    Write {
        what: &'static str,
        cause: std::io::Error,
    },
    /// A simulation stopped early.
    #[error("{0}")]
    Sim(String),
    /// A plot could not be drawn or written.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// Anything else that failed while running.
    #[error("{0}")]
    Runtime(String),
}

impl Error {
    /// An I/O error on `path`; `what` is the action ("reading", "writing", "creating").
    pub fn io(what: &'static str, path: impl Into<PathBuf>, cause: std::io::Error) -> Self {
        Error::Io {
            what,
            path: path.into(),
            cause,
        }
    }

    /// Whether the user's input is at fault (exit code 2) rather than the run (exit code 1).
    pub fn is_usage(&self) -> bool {
        matches!(self, Error::Config(_) | Error::Input(_))
    }
}

impl From<std::io::Error> for Error {
    fn from(cause: std::io::Error) -> Self {
        Error::Write {
            what: "writing",
            cause,
        }
    }
}

/// A result of the study library.
pub type Result<T> = std::result::Result<T, Error>;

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
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage(_) | CliError::Config(_) => 2,
            CliError::Runtime(_) => 1,
            CliError::StdoutClosed => 0,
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
