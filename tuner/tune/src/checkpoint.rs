//! A search's checkpoint (design §11, checkpoint and resume): the file format, the evaluation
//! records, and the rules that decide whether a search starts fresh, resumes or is refused.
//!
//! A job's directory holds, named by its hash, `checkpoint-<hash>.bin` (the magic bytes, then
//! postcard: format version, job hash, status, the loop's phase with its solver state, the
//! number of evaluations, the swarm's share and the trace length), `evaluations-<hash>.bin`
//! (every evaluation as little-endian f64s, cost then u: exact on resume) and the JSONL trace
//! `trace-<hash>.jsonl` ([`crate::trace`]). The checkpoint is written whole or not at all
//! (temporary file in the same directory, fsync, rename, fsync of the directory) after the
//! records and the trace are on disk, so a resume truncates both to what it recorded (a torn
//! last trace line of a killed run included) and continues bit for bit. The phase is opaque here: the search loop
//! ([`crate::search`]) owns it.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{Refusal, TuneError};

/// Checkpoint format version (bumped when the layout changes; part of the job hash).
pub const CHECKPOINT_VERSION: u32 = 1;
const MAGIC: &[u8; 8] = b"QFTUNE\0\x01";

/// Where a search stands: in a checkpoint, and how it ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SearchStatus {
    /// In progress (only seen in checkpoints).
    Running,
    /// Stopped by the time limit; resuming continues it.
    Stopped,
    /// Budget spent or polish converged.
    Finished,
}

/// The files of one job in its directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JobFiles {
    pub checkpoint: PathBuf,
    pub trace: PathBuf,
    pub evaluations: PathBuf,
}

impl JobFiles {
    /// The files of job `job_hash` in `dir`.
    pub fn new(dir: &Path, job_hash: &str) -> JobFiles {
        JobFiles {
            checkpoint: dir.join(format!("checkpoint-{job_hash}.bin")),
            trace: dir.join(format!("trace-{job_hash}.jsonl")),
            evaluations: dir.join(format!("evaluations-{job_hash}.bin")),
        }
    }
}

/// The checkpoint record; `P` is the search loop's phase (with its solver state).
#[derive(Serialize, Deserialize)]
pub struct Checkpoint<P> {
    pub version: u32,
    pub job_hash: String,
    pub status: SearchStatus,
    pub phase: P,
    /// Evaluations recorded (the evaluations file holds at least this many records).
    pub rows: u64,
    /// Evaluations of the swarm (0 until the swarm has ended).
    pub swarm_evaluations: u64,
    /// Length of the trace when the checkpoint was written, bytes.
    pub trace_bytes: u64,
}

/// How a search may start from what its directory holds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ResumePolicy {
    /// Continue from the job's checkpoint (required when an unfinished one exists; without
    /// one, the search starts from the beginning).
    pub resume: bool,
    /// Delete the job's checkpoint, records and trace first.
    pub fresh: bool,
    /// With `resume`: a finished job is reopened (its recorded result returned) rather than
    /// refused.
    pub reopen_finished: bool,
}

/// The checkpoint a search starts from: the job's own when resuming, else a new one at
/// `init` (with no evaluation). Applies [`ResumePolicy`] (see [`admit`]); `fresh` first deletes
/// the job's files.
pub fn start<P: DeserializeOwned>(
    files: &JobFiles,
    dir: &Path,
    job_hash: &str,
    policy: ResumePolicy,
    init: P,
) -> Result<Checkpoint<P>, TuneError> {
    if policy.fresh {
        for p in [&files.checkpoint, &files.trace, &files.evaluations] {
            match fs::remove_file(p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(TuneError::io(p, e))
                }
                _ => {}
            }
        }
    }
    let ck = read::<P>(&files.checkpoint)?;
    admit(ck.as_ref(), files, dir, job_hash, policy)?;
    Ok(ck.unwrap_or_else(|| Checkpoint {
        version: CHECKPOINT_VERSION,
        job_hash: job_hash.into(),
        status: SearchStatus::Running,
        phase: init,
        rows: 0,
        swarm_evaluations: 0,
        trace_bytes: 0,
    }))
}

/// What [`start`] would start from, without changing anything: the recorded checkpoint's status
/// and evaluation count, or `None` when the search starts from the beginning (no checkpoint,
/// or `fresh`); the refusal `start` would return.
pub fn survey<P: DeserializeOwned>(
    files: &JobFiles,
    dir: &Path,
    job_hash: &str,
    policy: ResumePolicy,
) -> Result<Option<(SearchStatus, u64)>, TuneError> {
    if policy.fresh {
        return Ok(None);
    }
    let ck = read::<P>(&files.checkpoint)?;
    admit(ck.as_ref(), files, dir, job_hash, policy)?;
    Ok(ck.map(|c| (c.status, c.rows)))
}

/// Whether `policy` may start from the recorded checkpoint `ck`: a checkpoint of another job is
/// an error, a finished job is refused unless reopened, and an unfinished one needs `resume`.
/// `resume` without a checkpoint (none was written yet) starts from the beginning.
fn admit<P>(
    ck: Option<&Checkpoint<P>>,
    files: &JobFiles,
    dir: &Path,
    job_hash: &str,
    policy: ResumePolicy,
) -> Result<(), TuneError> {
    let path = &files.checkpoint;
    match ck {
        None => Ok(()),
        Some(ck) if ck.job_hash != job_hash => Err(TuneError::io(
            path,
            format!("belongs to job {}, not {job_hash}", ck.job_hash),
        )),
        Some(ck) if ck.status == SearchStatus::Finished => {
            if policy.resume && policy.reopen_finished {
                Ok(())
            } else {
                Err(Refusal::Finished {
                    job: job_hash.into(),
                    evaluations: ck.rows,
                    checkpoint: path.clone(),
                    dir: dir.to_path_buf(),
                }
                .into())
            }
        }
        Some(_) if policy.resume => Ok(()),
        Some(ck) => Err(Refusal::Unfinished {
            job: job_hash.into(),
            evaluations: ck.rows,
            checkpoint: path.clone(),
        }
        .into()),
    }
}

fn read<P: DeserializeOwned>(path: &Path) -> Result<Option<Checkpoint<P>>, TuneError> {
    let bytes = match fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(TuneError::io(path, e)),
    };
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(TuneError::io(path, "not a quadform tuning checkpoint"));
    }
    let ck: Checkpoint<P> = postcard::from_bytes(&bytes[MAGIC.len()..])
        .map_err(|e| TuneError::io(path, format!("unreadable checkpoint: {e}")))?;
    if ck.version != CHECKPOINT_VERSION {
        return Err(TuneError::io(
            path,
            format!(
                "checkpoint version {} (this build reads {CHECKPOINT_VERSION})",
                ck.version
            ),
        ));
    }
    Ok(Some(ck))
}

/// Writes the checkpoint `ck` to `path` whole or not at all: a temporary file in the same
/// directory, fsync, rename ([`quadform_output::write`]), then an fsync of the directory so
/// that the rename itself is on disk before the search goes on.
pub fn save<P: Serialize>(path: &Path, ck: &Checkpoint<P>) -> Result<(), TuneError> {
    let mut bytes = MAGIC.to_vec();
    bytes.extend(
        postcard::to_stdvec(ck)
            .map_err(|e| TuneError::io(path, format!("encoding checkpoint: {e}")))?,
    );
    quadform_output::write(path, &bytes).map_err(|e| TuneError::io(path, e))?;
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

/// Opens `path` for appending after truncating it to `len` bytes, the length a checkpoint
/// recorded (a shorter file is an error).
pub fn open_at(path: &Path, len: u64) -> Result<File, TuneError> {
    let io = |e: std::io::Error| TuneError::io(path, e);
    let mut f = OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(path)
        .map_err(io)?;
    let have = f.metadata().map_err(io)?.len();
    if have < len {
        return Err(TuneError::io(
            path,
            format!("is {have} bytes, the checkpoint expects {len}"),
        ));
    }
    f.set_len(len).map_err(io)?;
    f.seek(SeekFrom::End(0)).map_err(io)?;
    Ok(f)
}

/// One evaluated point of the search: u (in the box) and its cost.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub u: Vec<f64>,
    pub cost: f64,
}

/// The evaluation records of a job, `evaluations-<hash>.bin`: every evaluation as
/// little-endian f64s, the cost then the dim coordinates of u.
pub struct Records {
    path: PathBuf,
    file: BufWriter<File>,
}

impl Records {
    /// Opens the records of a checkpoint holding `count` evaluations of dimension `dim`: reads
    /// them back and continues after them.
    pub fn open(path: &Path, count: u64, dim: usize) -> Result<(Records, Vec<Row>), TuneError> {
        let rows = if count > 0 {
            read_rows(path, count, dim)?
        } else {
            Vec::new()
        };
        let file = open_at(path, count * 8 * (dim as u64 + 1))?;
        let records = Records {
            path: path.to_path_buf(),
            file: BufWriter::new(file),
        };
        Ok((records, rows))
    }

    /// Appends one evaluation (buffered; see [`Records::flush`]).
    pub fn append(&mut self, cost: f64, u: &[f64]) -> Result<(), TuneError> {
        let mut rec = Vec::with_capacity(8 * (u.len() + 1));
        rec.extend(cost.to_le_bytes());
        for x in u {
            rec.extend(x.to_le_bytes());
        }
        self.file
            .write_all(&rec)
            .map_err(|e| TuneError::io(&self.path, e))
    }

    /// Hands what was appended to the operating system.
    pub fn flush(&mut self) -> Result<(), TuneError> {
        self.file.flush().map_err(|e| TuneError::io(&self.path, e))
    }

    /// Flushes and syncs: the records are on disk before the checkpoint that counts them.
    pub fn persist(&mut self) -> Result<(), TuneError> {
        self.flush()?;
        self.file
            .get_ref()
            .sync_data()
            .map_err(|e| TuneError::io(&self.path, e))
    }
}

/// Reads `count` evaluation records of dimension `n`.
fn read_rows(path: &Path, count: u64, n: usize) -> Result<Vec<Row>, TuneError> {
    let bytes = fs::read(path).map_err(|e| TuneError::io(path, e))?;
    let rec = 8 * (n + 1);
    if (bytes.len() as u64) < count * rec as u64 {
        return Err(TuneError::io(
            path,
            format!("holds fewer than the {count} evaluations of the checkpoint"),
        ));
    }
    let f = |c: &[u8]| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
    Ok(bytes
        .chunks_exact(rec)
        .take(count as usize)
        .map(|r| Row {
            cost: f(&r[..8]),
            u: r[8..].chunks_exact(8).map(f).collect(),
        })
        .collect())
}
