//! Errors of the sensitivity analysis: each names the field, row, file or shard at fault.

use std::fmt::Write as _;
use std::path::PathBuf;

use quadform_model::ConfigError;
use thiserror::Error;

/// Any failure of planning, evaluating, merging or analysing a sensitivity job.
#[derive(Debug, Error)]
pub enum SensitivityError {
    /// A job setting is out of range (names the field, value and what is allowed).
    #[error("sensitivity job: {0}")]
    Config(#[from] ConfigError),
    /// The job TOML does not parse or has a wrong type or unknown key (the message names it).
    #[error("sensitivity job: {0}")]
    Toml(String),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A plan or shard file has content that does not fit the format or the plan.
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
    /// A plan is internally inconsistent (e.g. a Morris trajectory that moves two factors at once).
    #[error("plan: {0}")]
    Plan(String),
    /// The model returned the wrong number of outputs for a row.
    #[error("row {row}: the model returned {got} outputs, the plan names {expected}")]
    OutputCount {
        row: usize,
        got: usize,
        expected: usize,
    },
    /// The outputs given to an analysis do not match the plan's rows or outputs.
    #[error("outputs: {0}")]
    Outputs(String),
    /// An output value is NaN or infinite (written as `null` in a shard file).
    #[error("row {row}, output `{output}`: value {value} is not finite")]
    NonFinite {
        row: usize,
        output: String,
        value: f64,
    },
    /// A design row gives an invalid model configuration (names the row, its factor values and
    /// the scenario key at fault). Found when the plan is made, before anything runs.
    #[error("row {row} ({values}): {source}")]
    Row {
        row: usize,
        values: String,
        #[source]
        source: ConfigError,
    },
    /// Design rows whose scenario patch was invalid while evaluating (impossible for a plan made
    /// by [`crate::plan::plan`], which checks every row); their outputs were written as `null`.
    #[error("{count} design rows gave an invalid scenario (written as null); first: {first}")]
    InvalidRows { count: usize, first: String },
    /// A plot could not be drawn or written.
    #[error("plotting {}: {message}", path.display())]
    Plot { path: PathBuf, message: String },
    /// An output directory or shard file is in use by another process (the message names it
    /// and its lock).
    #[error("{0}")]
    Busy(String),
    /// Merging shard files: these design rows were in none of them.
    #[error("{} design rows missing from the shard files: {}", rows.len(), row_list(rows))]
    MissingRows { rows: Vec<usize> },
    /// Merging shard files: these design rows were present more than once.
    #[error("{} design rows present more than once in the shard files: {}", rows.len(), row_list(rows))]
    DuplicateRows { rows: Vec<usize> },
}

/// `Result` with a [`SensitivityError`].
pub type Result<T, E = SensitivityError> = std::result::Result<T, E>;

/// The first 20 row numbers, then a count of the rest.
fn row_list(rows: &[usize]) -> String {
    const SHOWN: usize = 20;
    let mut s = String::new();
    for (k, r) in rows.iter().take(SHOWN).enumerate() {
        if k > 0 {
            s.push_str(", ");
        }
        let _ = write!(s, "{r}");
    }
    if rows.len() > SHOWN {
        let _ = write!(s, " and {} more", rows.len() - SHOWN);
    }
    s
}

impl SensitivityError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        SensitivityError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        SensitivityError::Format {
            path: path.into(),
            message: message.into(),
        }
    }
}
