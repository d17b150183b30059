//! What can go wrong in the tuner, as typed values: a front end words them for its users
//! (naming its own flags) and decides their exit codes from the variant.

use std::path::{Path, PathBuf};

use quadform_model::ConfigError;

/// A failure of the tuner.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// A bad job value (names the field, the value and what is allowed).
    #[error("invalid tuning job: {0}")]
    Config(#[from] ConfigError),
    /// The job's `fmu:` backend cannot be used: it does not open, is no QuadFormation FMU, or
    /// would not run the job's scenario as it is.
    #[error("backend = \"fmu:{}\": {message}", path.display())]
    Backend { path: PathBuf, message: String },
    /// The backend FMU holds another number of vehicles than the job's scenario.
    #[error(
        "backend = \"fmu:{}\": the FMU was built for {fmu} vehicles, the job's scenario has \
         {scenario}",
        path.display()
    )]
    VehicleCount {
        path: PathBuf,
        fmu: usize,
        scenario: usize,
    },
    /// What is on disk does not allow the requested start.
    #[error(transparent)]
    Refused(#[from] Refusal),
    /// No shared library to package the tuned FMU `target` with.
    #[error("tuned FMU {}: {problem}", target.display())]
    FmuLibrary {
        target: PathBuf,
        problem: LibraryProblem,
    },
    /// Writing (or checking) the tuned FMU `path`, or its trial before the search, failed.
    #[error("tuned FMU {}: {message}", path.display())]
    Fmu { path: PathBuf, message: String },
    /// Reading or writing one of the search's files failed.
    #[error("{}: {message}", path.display())]
    Io { path: PathBuf, message: String },
    /// Anything else that failed while running (the solver, the baseline).
    #[error("{0}")]
    Runtime(String),
}

/// Why a run cannot start from what is on disk (design §11, checkpoint and resume): what the
/// job's checkpoint and reports say, a directory another process is using, a directory where
/// an output file is to go.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Refusal {
    /// The job has finished and its report is written; a fresh start or a reopening of the
    /// result was not asked for.
    #[error(
        "job {job} already finished ({evaluations} evaluations; checkpoint {}); its report is in {}",
        checkpoint.display(),
        dir.display()
    )]
    Finished {
        job: String,
        evaluations: u64,
        checkpoint: PathBuf,
        dir: PathBuf,
    },
    /// The job's search has finished but its report was not (all) written, the run having been
    /// stopped in between; resuming (which writes it from the recorded result) or a fresh
    /// start was not asked for.
    #[error(
        "job {job} finished its search ({evaluations} evaluations; checkpoint {}) but was \
         stopped before its report was written in {}",
        checkpoint.display(),
        dir.display()
    )]
    Unreported {
        job: String,
        evaluations: u64,
        checkpoint: PathBuf,
        dir: PathBuf,
    },
    /// An unfinished checkpoint exists; neither resuming nor a fresh start was asked for.
    #[error(
        "an unfinished checkpoint of job {job} exists ({evaluations} evaluations, {})",
        checkpoint.display()
    )]
    Unfinished {
        job: String,
        evaluations: u64,
        checkpoint: PathBuf,
    },
    /// Another process holds the lock of an output directory ([`quadform_output::DirLock`]).
    #[error("{}", quadform_output::LockError::Busy(dir.clone()))]
    InUse { dir: PathBuf },
    /// An output file is to be written where a directory is.
    #[error("{} is a directory, not a file to write", path.display())]
    Directory { path: PathBuf },
}

impl Refusal {
    /// A finished search whose reports are not all in the output directory (`reported` is
    /// false) is [`Refusal::Unreported`], not [`Refusal::Finished`]; any other refusal as is.
    pub fn unless_reported(self, reported: bool) -> Refusal {
        match self {
            Refusal::Finished {
                job,
                evaluations,
                checkpoint,
                dir,
            } if !reported => Refusal::Unreported {
                job,
                evaluations,
                checkpoint,
                dir,
            },
            r => r,
        }
    }
}

/// Why no FMU library was found (see [`crate::write_fmu`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LibraryProblem {
    /// The backend FMU's own binary cannot be located.
    #[error("the backend FMU's library: {0}")]
    Backend(String),
    /// `$QUADFORM_FMU_LIBRARY` names something that is not a file.
    #[error("QUADFORM_FMU_LIBRARY = {} is not a file", .0.display())]
    NotAFile(PathBuf),
    /// `libquadform_fmu.so` is in none of these places.
    #[error(
        "the FMU library libquadform_fmu.so is not beside the running executable (looked in: {})",
        paths(searched)
    )]
    NotFound { searched: Vec<PathBuf> },
}

fn paths(p: &[PathBuf]) -> String {
    let shown: Vec<String> = p.iter().map(|p| p.display().to_string()).collect();
    shown.join(", ")
}

impl TuneError {
    /// An I/O failure on `path`.
    pub fn io(path: &Path, e: impl std::fmt::Display) -> TuneError {
        TuneError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}
