//! Errors of the study library.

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
