//! An external batch runner (design §11): the search's batches evaluated by other processes,
//! for example the tasks of a Dask cluster (`tools/dask/tune_batches.py`), while the search,
//! its checkpoint and its trace stay in this process.
//!
//! The driver ([`Remote`]) starts the runner command once (`sh -c COMMAND`, on the first
//! batch) and talks to it over its standard input and output, one JSON line each way per
//! batch:
//!
//! - The driver writes the batch file `<dir>/batch-<hash>-<first>.json` ([`BatchFile`]: the
//!   resolved job as TOML, its hash, the first evaluation number, the points) and sends
//!   `{"batch": PATH, "first": N, "points": COUNT, "quadform": EXE, "cwd": DIR}`.
//! - The runner has the batch evaluated in chunks, each by
//!   `EXE tune --evaluate-batch PATH --chunk k/K --result FILE` run in `cwd`
//!   ([`evaluate_chunk`]), and answers `{"results": [FILE, ...]}` (or `{"error": "why"}`).
//! - The driver reads the result files ([`ResultLine`] per point, in any order), checks that
//!   every point of the batch has exactly one cost, of this job and of that very point (bit
//!   for bit), and deletes the batch's files.
//!
//! Every process must see the batch directory at the same path (a shared filesystem, or one
//! machine). A chunk that fails or whose worker dies is the runner's to retry; a chunk's
//! result file is written whole, so a retried chunk leaves one file. Floats travel as JSON
//! numbers written shortest-round-trip and read back exactly, so the costs and the trace's
//! detail fields are the local run's bits.
//!
//! A job with `objectives` sends each NSGA-II generation as one batch; its result lines carry
//! every point's objectives and constraint violation in the detail ([`crate::front::encode`],
//! non-finite values by their bit patterns), scored by the same [`FrontCost`] the local run
//! uses, with `[uncertainty]` over the same sampled plants.

use std::fmt;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use quadform_model::ConfigError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::batch::{CandidateCost, Evaluate, PointFn};
use crate::book::{Detail, PointCost};
use crate::error::TuneError;
use crate::front::{FrontCost, Plants};
use crate::identity::job_hash;
use crate::job::Job;
use crate::objective::{Engine, Objective};
use crate::run::{search_base, training_objectives};

/// The `format` of a batch file.
pub const BATCH_FORMAT: &str = "quadform-tune-batch/1";

/// One batch of candidates, as the driver writes it for the runner's tasks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchFile {
    /// [`BATCH_FORMAT`].
    pub format: String,
    /// The job hash the tasks must find in `job`.
    pub job_hash: String,
    /// The resolved job (file and command-line overrides), as TOML.
    pub job: String,
    /// Evaluation number (0-based) of `points[0]`.
    pub first: u64,
    /// The candidates: points of the normalised box [0, 1]^n.
    pub points: Vec<Vec<f64>>,
}

/// The cost of one point of a batch, one line of a chunk's result file (JSON Lines).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultLine {
    pub job_hash: String,
    /// Evaluation number of the point.
    pub eval: u64,
    /// The point, as the batch gave it.
    pub u: Vec<f64>,
    /// The cost the search sees (`None`: not finite, which the search replaces by the
    /// job's penalty).
    pub cost: Option<f64>,
    /// The trace's detail fields of the point.
    pub detail: Detail,
}

#[derive(Serialize)]
struct Request<'a> {
    batch: &'a Path,
    first: u64,
    points: usize,
    quadform: &'a Path,
    cwd: &'a Path,
}

#[derive(Deserialize)]
struct Reply {
    #[serde(default)]
    results: Option<Vec<PathBuf>>,
    #[serde(default)]
    error: Option<String>,
}

/// A chunk `k/K` of a batch: the points `[(k-1)·len/K, k·len/K)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Chunk {
    /// 1-based.
    pub k: usize,
    pub of: usize,
}

impl Chunk {
    /// Parses `k/K` with 1 ≤ k ≤ K.
    pub fn parse(s: &str) -> Result<Chunk, ConfigError> {
        let bad = || ConfigError::new("chunk", s, "k/K with 1 <= k <= K, for example 2/4");
        let (k, of) = s.split_once('/').ok_or_else(bad)?;
        let (k, of) = (
            k.trim().parse().map_err(|_| bad())?,
            of.trim().parse().map_err(|_| bad())?,
        );
        if k == 0 || k > of {
            return Err(bad());
        }
        Ok(Chunk { k, of })
    }

    /// The indices of this chunk in a batch of `len` points.
    pub fn range(self, len: usize) -> std::ops::Range<usize> {
        (self.k - 1) * len / self.of..self.k * len / self.of
    }
}

/// The driver's side: an external runner evaluates the batches (see the module docs).
pub struct Remote {
    command: String,
    job_toml: String,
    job_hash: String,
    /// Where batch and result files go (absolute).
    dir: PathBuf,
    /// The quadform the tasks run.
    quadform: PathBuf,
    cwd: PathBuf,
    runner: Mutex<Option<Runner>>,
    /// Whether the batch directory has been swept of this job's leftovers.
    swept: AtomicBool,
}

struct Runner {
    child: Child,
    stdin: ChildStdin,
    stdout: BufReader<ChildStdout>,
}

impl fmt::Debug for Remote {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Remote")
            .field("command", &self.command)
            .field("job_hash", &self.job_hash)
            .field("dir", &self.dir)
            .finish_non_exhaustive()
    }
}

impl Remote {
    /// A runner `command` (run by `sh -c` on the first batch) for `job`, its batch files in
    /// `dir` (created), whose tasks run `quadform` (the binary to give them: normally this
    /// executable).
    pub fn new(command: &str, job: &Job, dir: &Path, quadform: &Path) -> Result<Remote, TuneError> {
        if command.trim().is_empty() {
            return Err(ConfigError::new("evaluator", command, "a command line").into());
        }
        let base = search_base(job)?;
        std::fs::create_dir_all(dir).map_err(|e| TuneError::io(dir, e))?;
        let dir = dir.canonicalize().map_err(|e| TuneError::io(dir, e))?;
        let cwd = std::env::current_dir().map_err(|e| TuneError::io(Path::new("."), e))?;
        Ok(Remote {
            command: command.to_string(),
            job_toml: job.to_toml(),
            job_hash: job_hash(job, &base),
            dir,
            quadform: quadform.to_path_buf(),
            cwd,
            runner: Mutex::new(None),
            swept: AtomicBool::new(false),
        })
    }

    fn fail(&self, what: impl fmt::Display) -> TuneError {
        TuneError::Runtime(format!("evaluator `{}`: {what}", self.command))
    }

    /// Removes what earlier runs of this job left in the batch directory (a killed driver's
    /// batches), once, before the first batch (when the run holds the output directory's lock).
    fn sweep(&self) -> Result<(), TuneError> {
        if self.swept.swap(true, Ordering::SeqCst) {
            return Ok(());
        }
        let prefix = format!("batch-{}-", self.job_hash);
        let entries = std::fs::read_dir(&self.dir).map_err(|e| TuneError::io(&self.dir, e))?;
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().starts_with(&prefix) {
                remove(&e.path());
            }
        }
        Ok(())
    }

    fn spawn(&self) -> Result<Runner, TuneError> {
        let mut child = Command::new("sh")
            .arg("-c")
            .arg(&self.command)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| self.fail(format!("cannot start: {e}")))?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            return Err(self.fail("no pipes to the runner"));
        };
        Ok(Runner {
            child,
            stdin,
            stdout: BufReader::new(stdout),
        })
    }

    /// Sends one request and reads its reply line.
    fn ask(&self, request: &str, batch: &str) -> Result<Reply, TuneError> {
        let mut guard = self.runner.lock().unwrap_or_else(|p| p.into_inner());
        if guard.is_none() {
            *guard = Some(self.spawn()?);
        }
        let Some(r) = guard.as_mut() else {
            return Err(self.fail("not running"));
        };
        let sent = writeln!(r.stdin, "{request}").and_then(|()| r.stdin.flush());
        let mut line = String::new();
        let read = sent.and_then(|()| r.stdout.read_line(&mut line));
        match read {
            Ok(n) if n > 0 => serde_json::from_str(&line).map_err(|e| {
                self.fail(format!("{batch}: unreadable answer {:?}: {e}", line.trim()))
            }),
            _ => {
                // The runner has gone: say how it ended, and start anew on the next batch.
                let mut gone = guard.take().expect("a runner was running");
                drop(gone.stdin);
                let status = gone
                    .child
                    .wait()
                    .map_or("unknown".into(), |s| s.to_string());
                Err(self.fail(format!(
                    "{batch}: the runner ended without an answer ({status})"
                )))
            }
        }
    }

    /// Reads the result files of a batch into its points' costs.
    fn collect(
        &self,
        batch: &BatchFile,
        files: &[PathBuf],
        name: &str,
    ) -> Result<Vec<PointCost>, TuneError> {
        let mut slots: Vec<Option<PointCost>> = (0..batch.points.len()).map(|_| None).collect();
        for file in files {
            let text = std::fs::read_to_string(file).map_err(|e| TuneError::io(file, e))?;
            for (n, line) in text.lines().enumerate() {
                let at = || format!("{} line {}", file.display(), n + 1);
                let r: ResultLine =
                    serde_json::from_str(line).map_err(|e| self.fail(format!("{}: {e}", at())))?;
                if r.job_hash != batch.job_hash {
                    return Err(self.fail(format!(
                        "{}: a cost of job {}, not of job {}",
                        at(),
                        r.job_hash,
                        batch.job_hash
                    )));
                }
                let i = r
                    .eval
                    .checked_sub(batch.first)
                    .map(|i| i as usize)
                    .filter(|&i| i < batch.points.len())
                    .ok_or_else(|| {
                        self.fail(format!("{}: evaluation {} is not in {name}", at(), r.eval))
                    })?;
                if !same_point(&r.u, &batch.points[i]) {
                    return Err(self.fail(format!(
                        "{}: evaluation {} is of another point than {name} holds",
                        at(),
                        r.eval
                    )));
                }
                if slots[i].is_some() {
                    return Err(self.fail(format!("{}: evaluation {} twice", at(), r.eval)));
                }
                slots[i] = Some(PointCost {
                    cost: r.cost.unwrap_or(f64::NAN),
                    detail: r.detail,
                });
            }
        }
        let missing: Vec<String> = slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_none())
            .map(|(i, _)| (batch.first + i as u64).to_string())
            .collect();
        if !missing.is_empty() {
            return Err(self.fail(format!(
                "{name}: no cost for evaluation(s) {}",
                missing.join(", ")
            )));
        }
        Ok(slots.into_iter().flatten().collect())
    }
}

fn same_point(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn remove(path: &Path) {
    // A leftover is overwritten by the next batch of that number; nothing depends on it.
    let _ = std::fs::remove_file(path);
}

impl Evaluate for Remote {
    fn costs(
        &self,
        first: u64,
        points: &[Vec<f64>],
        _local: &PointFn,
    ) -> Result<Vec<PointCost>, TuneError> {
        self.sweep()?;
        let batch = BatchFile {
            format: BATCH_FORMAT.into(),
            job_hash: self.job_hash.clone(),
            job: self.job_toml.clone(),
            first,
            points: points.to_vec(),
        };
        let path = self
            .dir
            .join(format!("batch-{}-{first}.json", self.job_hash));
        let text = serde_json::to_string(&batch).map_err(|e| TuneError::io(&path, e))?;
        quadform_output::write(&path, text).map_err(|e| TuneError::io(&path, e))?;
        let name = format!(
            "batch {} (evaluations {first}..{})",
            path.display(),
            first + points.len() as u64
        );
        let request = serde_json::to_string(&Request {
            batch: &path,
            first,
            points: points.len(),
            quadform: &self.quadform,
            cwd: &self.cwd,
        })
        .map_err(|e| self.fail(e))?;
        let reply = self.ask(&request, &name)?;
        let files = match reply {
            Reply {
                error: Some(why), ..
            } => return Err(self.fail(format!("{name}: {why}"))),
            Reply {
                results: Some(files),
                ..
            } => files,
            _ => return Err(self.fail(format!("{name}: an answer with neither results nor error"))),
        };
        let costs = self.collect(&batch, &files, &name)?;
        for f in &files {
            remove(f);
        }
        remove(&path);
        Ok(costs)
    }
}

impl Drop for Remote {
    fn drop(&mut self) {
        // End of input tells the runner to shut down (and close a cluster it started).
        let runner = self
            .runner
            .get_mut()
            .unwrap_or_else(|p| p.into_inner())
            .take();
        if let Some(Runner {
            mut child, stdin, ..
        }) = runner
        {
            drop(stdin);
            let _ = child.wait();
        }
    }
}

/// A task's side: evaluates chunk `chunk` of the batch file `batch` and writes its
/// [`ResultLine`]s to `result` (whole). The job is read from the batch and must have the
/// batch's hash; its baselines (and `[uncertainty]` samples) are made here, as the driver made
/// them. A point costs what the search's process would compute: [`CandidateCost`], or for a
/// job with `objectives` its [`FrontCost`] scores. Returns the number of points evaluated.
pub fn evaluate_chunk(batch: &Path, chunk: Chunk, result: &Path) -> Result<usize, TuneError> {
    let text = std::fs::read_to_string(batch).map_err(|e| TuneError::io(batch, e))?;
    let b: BatchFile = serde_json::from_str(&text).map_err(|e| TuneError::io(batch, e))?;
    if b.format != BATCH_FORMAT {
        return Err(TuneError::io(
            batch,
            format!("format {:?}, expected {BATCH_FORMAT:?}", b.format),
        ));
    }
    let job = Job::from_toml_str(&b.job)?;
    let base = search_base(&job)?;
    let hash = job_hash(&job, &base);
    if hash != b.job_hash {
        return Err(TuneError::io(
            batch,
            format!(
                "its job reads as job {hash}, not as the driver's job {} (another quadform \
                 version?)",
                b.job_hash
            ),
        ));
    }
    let engine = Engine::open(&job.backend)?;
    engine.check(&base)?;
    let (training, robust) = training_objectives(&job, &engine, &base)?;
    let objective: &dyn Objective = match &robust {
        Some(r) => r,
        None => &training,
    };
    let space = job.space(&base)?;
    if let Some(u) = b.points.iter().find(|u| u.len() != space.dim()) {
        return Err(TuneError::io(
            batch,
            format!(
                "a point of {} coordinates for a search of {} dimensions",
                u.len(),
                space.dim()
            ),
        ));
    }
    // The search's own definitions of a point's cost: one merit, or a front job's objectives.
    let candidate = CandidateCost {
        job: &job,
        space: &space,
        base: &base,
        objective,
    };
    let front = FrontCost {
        job: &job,
        space: &space,
        base: &base,
        plants: Plants::of(&training, robust.as_ref()),
    };
    let single = |u: &[f64]| candidate.cost(u);
    let scores = |u: &[f64]| front.point_cost(u);
    let cost: &PointFn = if job.objectives.is_empty() {
        &single
    } else {
        &scores
    };
    let range = chunk.range(b.points.len());
    let lines: Vec<String> = range
        .clone()
        .into_par_iter()
        .map(|i| {
            let p = cost(&b.points[i]);
            serde_json::to_string(&ResultLine {
                job_hash: hash.clone(),
                eval: b.first + i as u64,
                u: b.points[i].clone(),
                cost: p.cost.is_finite().then_some(p.cost),
                detail: p.detail,
            })
            .map(|mut l| {
                l.push('\n');
                l
            })
        })
        .collect::<Result<_, _>>()
        .map_err(|e| TuneError::io(result, e))?;
    quadform_output::write(result, lines.concat()).map_err(|e| TuneError::io(result, e))?;
    Ok(range.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: brute force. For every batch length and chunk count, the chunks in order are
    /// 0..len exactly once each, and their sizes differ by at most one.
    #[test]
    fn chunks_partition_a_batch_evenly() {
        for len in 0..40 {
            for of in 1..=len + 3 {
                let ranges: Vec<_> = (1..=of).map(|k| Chunk { k, of }.range(len)).collect();
                let all: Vec<usize> = ranges.iter().cloned().flatten().collect();
                assert_eq!(all, (0..len).collect::<Vec<_>>(), "len {len}, {of} chunks");
                let sizes: Vec<usize> = ranges.iter().map(|r| r.len()).collect();
                let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
                assert!(hi - lo <= 1, "len {len}, {of} chunks: sizes {sizes:?}");
            }
        }
    }

    #[test]
    fn a_chunk_outside_its_count_is_refused_naming_it() {
        assert_eq!(Chunk::parse("2/3").unwrap(), Chunk { k: 2, of: 3 });
        for bad in ["0/2", "3/2", "1/0", "2", "a/b", "-1/2", ""] {
            let e = Chunk::parse(bad).unwrap_err();
            assert_eq!((e.field.as_str(), e.value.as_str()), ("chunk", bad));
            assert!(e.allowed.contains("1 <= k <= K"), "{}", e.allowed);
        }
    }
}
