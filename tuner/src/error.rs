//! Errors at the command-line edge and their exit codes (0 ok, 2 usage/config, 1 runtime).

use quadform_model::ConfigError;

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
}

impl CliError {
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage(_) | CliError::Config(_) => 2,
            CliError::Runtime(_) => 1,
        }
    }

    pub fn usage(msg: impl Into<String>) -> Self {
        CliError::Usage(msg.into())
    }
}

pub type CliResult<T> = Result<T, CliError>;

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
