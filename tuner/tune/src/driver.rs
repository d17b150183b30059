//! The search driver: argmin's particle swarm, then a Nelder–Mead polish (optionally from
//! several starts), on the normalised box [0, 1]^n, with a checkpoint after every iteration.
//!
//! The solvers run through argmin's `Solver` trait; this driver plays the executor so that it
//! owns the budget, the time limit, the trace and the checkpoint:
//!
//! - Swarm: `ParticleSwarm` with a seeded ChaCha8 generator (serialisable). The initial
//!   population is the start point plus uniform random points (from its own ChaCha stream),
//!   with SPSO 2011 velocities toward a random point of the box. Each iteration's population is
//!   evaluated in parallel with rayon; results are collected and recorded in population order,
//!   so the outcome does not depend on the thread count.
//! - Polish: `NelderMead` from the best evaluated points at least `separation` apart. It
//!   evaluates clamp(u) and adds `bounds_weight·|u − clamp(u)|²`; the budget is a hard cap.
//! - Checkpoint: after every iteration, the solver and its state, every evaluation (point and
//!   cost) and the trace length are written to `checkpoint-<hash>.bin` (postcard, exact floats)
//!   through a temporary file, fsync and rename. Resuming truncates the trace to the recorded
//!   length and continues: the result equals the uninterrupted run's bit for bit.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use argmin::core::{
    CostFunction, Error as ArgminError, IterState, PopulationState, Problem, Solver, State,
};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use indicatif::{ProgressBar, ProgressStyle};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::job::SolverSettings;
use super::TuneError;

type Pso = ParticleSwarm<Vec<f64>, f64, ChaCha8Rng>;
type PsoState = PopulationState<Particle<Vec<f64>, f64>, f64>;
type Nm = NelderMead<Vec<f64>, f64>;
type NmState = IterState<Vec<f64>, (), (), (), (), f64>;

/// Checkpoint format version (bumped when the layout changes).
const CHECKPOINT_VERSION: u32 = 1;
const MAGIC: &[u8; 8] = b"QFTUNE\0\x01";

/// One evaluated point, as the driver sees it.
pub struct Evaluated {
    /// Finite cost.
    pub cost: f64,
    /// Extra fields for the trace line (e.g. natural parameter values, scenario costs).
    pub detail: serde_json::Map<String, serde_json::Value>,
}

/// What the driver minimises: a function of u ∈ [0, 1]^dim.
pub struct Search<'a> {
    pub dim: usize,
    /// Where the swarm's first particle starts (the base configuration).
    pub start: Vec<f64>,
    /// Cost of clamp(u); must be deterministic. Non-finite costs are replaced by `penalty`.
    pub eval: &'a (dyn Fn(&[f64]) -> Evaluated + Sync),
    pub penalty: f64,
}

/// Budget and solver settings of one search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    pub solver: SolverSettings,
    pub max_evals: u64,
    pub seed: u64,
    /// Names checkpoint and trace files.
    pub job_hash: String,
}

/// How to run: files, resume policy, limits.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Directory of `checkpoint-<hash>.bin` and `trace-<hash>.jsonl`.
    pub dir: PathBuf,
    /// Continue from this job's checkpoint (required when one exists).
    pub resume: bool,
    /// Delete this job's checkpoint and trace and start over.
    pub fresh: bool,
    /// Stop (resumably) after the first iteration that ends past this wall time.
    pub time_limit: Option<Duration>,
    /// Draw a progress bar on standard error.
    pub progress: bool,
    /// Least wall time between two checkpoints (zero: after every iteration). Phase changes,
    /// the end and a time-limit stop are always checkpointed. Resuming from any checkpoint
    /// gives the same result; this only bounds the fsync cost of very cheap objectives.
    pub checkpoint_interval: Duration,
    /// With `resume`: a finished job returns its recorded result (no evaluation) instead of
    /// being refused; `quadform tune --resume --write-fmu` uses it to package a finished job.
    pub reopen_finished: bool,
    /// Test hook: panic, as a kill would stop the process, right after the evaluation that
    /// brings the count to at least this many has been written to the trace (before the
    /// iteration's checkpoint).
    pub kill_after: Option<u64>,
}

/// How a search ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// In progress (only seen in checkpoints).
    Running,
    /// Stopped by the time limit; `--resume` continues it.
    Stopped,
    /// Budget spent or polish converged.
    Finished,
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    pub status: Status,
    /// Best evaluated point (normalised) and its cost.
    pub best_u: Vec<f64>,
    pub best_cost: f64,
    /// Index (0-based) of the best evaluation.
    pub best_index: u64,
    /// Cost of the first evaluation: the start point.
    pub start_cost: f64,
    pub evaluations: u64,
    pub swarm_evaluations: u64,
    /// Cost of every evaluation, in order.
    pub costs: Vec<f64>,
    /// Evaluations already done when this session resumed (None = fresh start).
    pub resumed_at: Option<u64>,
    /// Wall time of this session, s.
    pub elapsed: f64,
    pub checkpoint: PathBuf,
    pub trace: PathBuf,
}

#[derive(Debug, Clone, PartialEq)]
struct Row {
    u: Vec<f64>,
    cost: f64,
}

#[derive(Serialize, Deserialize)]
enum Phase {
    Init,
    Swarm {
        solver: Box<Pso>,
        state: Box<PsoState>,
        iter: u64,
        iters: u64,
    },
    Polish {
        /// Which start runs now.
        k: usize,
        starts: Vec<Vec<f64>>,
        /// Evaluation count at which this start stops.
        cap: u64,
        run: Option<Box<(Nm, NmState)>>,
    },
    Done,
}

#[derive(Serialize, Deserialize)]
struct Checkpoint {
    version: u32,
    job_hash: String,
    status: Status,
    phase: Phase,
    /// Evaluations recorded (the rows file holds exactly this many records).
    rows: u64,
    swarm_evaluations: u64,
    trace_bytes: u64,
}

/// Bookkeeping shared by the cost function: every evaluation, the trace, the budget.
struct Book {
    rows: Vec<Row>,
    trace: BufWriter<File>,
    /// Every evaluation as raw little-endian f64s: cost, then u (exact on resume).
    rows_file: BufWriter<File>,
    cap: u64,
    phase: &'static str,
    kill_after: Option<u64>,
    bar: ProgressBar,
    best: f64,
    io_error: Option<std::io::Error>,
}

#[derive(Debug, thiserror::Error)]
#[error("evaluation budget exhausted")]
struct BudgetExhausted;

struct Cost<'a> {
    search: &'a Search<'a>,
    book: &'a Mutex<Book>,
    bounds_weight: f64,
}

fn clamp01(u: &[f64]) -> Vec<f64> {
    u.iter()
        .map(|&x| if x.is_nan() { 0.5 } else { x.clamp(0.0, 1.0) })
        .collect()
}

impl Cost<'_> {
    fn book(&self) -> std::sync::MutexGuard<'_, Book> {
        match self.book.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        }
    }

    /// Refuses a batch of `n` that would exceed the cap.
    fn admit(&self, n: usize) -> Result<(), ArgminError> {
        let b = self.book();
        if b.rows.len() as u64 + n as u64 > b.cap {
            return Err(BudgetExhausted.into());
        }
        Ok(())
    }

    fn evaluate(&self, u: &[f64]) -> (f64, serde_json::Map<String, serde_json::Value>) {
        let e = (self.search.eval)(u);
        let c = if e.cost.is_finite() {
            e.cost
        } else {
            self.search.penalty
        };
        (c, e.detail)
    }

    fn record(
        &self,
        points: Vec<Vec<f64>>,
        results: Vec<(f64, serde_json::Map<String, serde_json::Value>)>,
    ) {
        let mut b = self.book();
        for (u, (cost, detail)) in points.into_iter().zip(results) {
            let mut line = serde_json::Map::new();
            line.insert("eval".into(), (b.rows.len() as u64).into());
            line.insert("phase".into(), b.phase.into());
            line.insert("cost".into(), serde_json::json!(cost));
            line.insert("u".into(), serde_json::json!(u));
            line.extend(detail);
            let text = serde_json::Value::Object(line).to_string();
            if let Err(e) = writeln!(b.trace, "{text}") {
                b.io_error.get_or_insert(e);
            }
            let mut rec = Vec::with_capacity(8 * (u.len() + 1));
            rec.extend(cost.to_le_bytes());
            for x in &u {
                rec.extend(x.to_le_bytes());
            }
            if let Err(e) = b.rows_file.write_all(&rec) {
                b.io_error.get_or_insert(e);
            }
            if cost < b.best {
                b.best = cost;
            }
            b.rows.push(Row { u, cost });
        }
        if let Err(e) = b.trace.flush() {
            b.io_error.get_or_insert(e);
        }
        if let Err(e) = b.rows_file.flush() {
            b.io_error.get_or_insert(e);
        }
        b.bar.set_position(b.rows.len() as u64);
        let best = b.best;
        b.bar.set_message(format!("best {best:.6}"));
        if let Some(k) = b.kill_after {
            if b.rows.len() as u64 >= k {
                drop(b);
                panic!("tuning killed by the test hook after {k} evaluations");
            }
        }
    }
}

impl CostFunction for Cost<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    /// The polish's cost: clamped, penalised outside the box.
    fn cost(&self, u: &Vec<f64>) -> Result<f64, ArgminError> {
        self.admit(1)?;
        let uc = clamp01(u);
        let outside: f64 = u.iter().zip(&uc).map(|(a, b)| (a - b) * (a - b)).sum();
        let outside = if outside.is_finite() { outside } else { 1.0 };
        let r = self.evaluate(&uc);
        let c = r.0;
        self.record(vec![uc], vec![r]);
        Ok(c + self.bounds_weight * outside)
    }

    /// The swarm's population, evaluated in parallel and recorded in order.
    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, ArgminError>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
        f64: argmin::core::SendAlias,
        Self: argmin::core::SyncAlias,
    {
        self.admit(params.len())?;
        let points: Vec<Vec<f64>> = params.iter().map(|p| clamp01(p.borrow())).collect();
        let results: Vec<_> = points.par_iter().map(|u| self.evaluate(u)).collect();
        let costs = results.iter().map(|r| r.0).collect();
        self.record(points, results);
        Ok(costs)
    }
}

/// Paths of a job's files: checkpoint, JSONL trace, evaluation records.
pub fn files(dir: &Path, job_hash: &str) -> (PathBuf, PathBuf, PathBuf) {
    (
        dir.join(format!("checkpoint-{job_hash}.bin")),
        dir.join(format!("trace-{job_hash}.jsonl")),
        dir.join(format!("evaluations-{job_hash}.bin")),
    )
}

/// Opens `path` for appending after truncating it to `len` bytes.
fn open_at(path: &Path, len: u64) -> Result<File, TuneError> {
    let mut f = OpenOptions::new()
        .create(true)
        .truncate(false)
        .read(true)
        .write(true)
        .open(path)
        .map_err(|e| io(path, e))?;
    let have = f.metadata().map_err(|e| io(path, e))?.len();
    if have < len {
        return Err(io(
            path,
            format!("is {have} bytes, the checkpoint expects {len}"),
        ));
    }
    f.set_len(len).map_err(|e| io(path, e))?;
    std::io::Seek::seek(&mut f, std::io::SeekFrom::End(0)).map_err(|e| io(path, e))?;
    Ok(f)
}

/// Reads `count` evaluation records of dimension `n`.
fn read_rows(path: &Path, count: u64, n: usize) -> Result<Vec<Row>, TuneError> {
    let bytes = fs::read(path).map_err(|e| io(path, e))?;
    let rec = 8 * (n + 1);
    if (bytes.len() as u64) < count * rec as u64 {
        return Err(io(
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

fn io(path: &Path, e: impl std::fmt::Display) -> TuneError {
    TuneError::Runtime(format!("{}: {e}", path.display()))
}

fn read_checkpoint(path: &Path) -> Result<Option<Checkpoint>, TuneError> {
    let bytes = match fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(io(path, e)),
    };
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(io(path, "not a quadform tuning checkpoint"));
    }
    let ck: Checkpoint = postcard::from_bytes(&bytes[MAGIC.len()..])
        .map_err(|e| io(path, format!("unreadable checkpoint: {e}")))?;
    if ck.version != CHECKPOINT_VERSION {
        return Err(io(
            path,
            format!(
                "checkpoint version {} (this build reads {CHECKPOINT_VERSION})",
                ck.version
            ),
        ));
    }
    Ok(Some(ck))
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TuneError> {
    let tmp = path.with_extension("tmp");
    let mut f = File::create(&tmp).map_err(|e| io(&tmp, e))?;
    f.write_all(bytes).map_err(|e| io(&tmp, e))?;
    f.sync_all().map_err(|e| io(&tmp, e))?;
    drop(f);
    fs::rename(&tmp, path).map_err(|e| io(path, e))?;
    if let Some(dir) = path.parent() {
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}

fn save(path: &Path, ck: &Checkpoint) -> Result<(), TuneError> {
    let mut bytes = MAGIC.to_vec();
    bytes.extend(
        postcard::to_stdvec(ck).map_err(|e| io(path, format!("encoding checkpoint: {e}")))?,
    );
    write_atomic(path, &bytes)
}

/// Which phase (and polish start) a step is in: a change is always checkpointed.
fn phase_tag(p: &Phase) -> (u8, usize, bool) {
    match p {
        Phase::Init => (0, 0, false),
        Phase::Swarm { .. } => (1, 0, false),
        Phase::Polish { k, run, .. } => (2, *k, run.is_some()),
        Phase::Done => (3, 0, false),
    }
}

/// Greedy pick of up to `k` best rows at least `sep` apart (max-norm), cost then index order.
fn pick_starts(rows: &[Row], k: usize, sep: f64) -> Vec<Vec<f64>> {
    let mut order: Vec<usize> = (0..rows.len()).collect();
    order.sort_by(|&a, &b| rows[a].cost.total_cmp(&rows[b].cost).then(a.cmp(&b)));
    let mut out: Vec<Vec<f64>> = Vec::new();
    for i in order {
        if out.len() >= k {
            break;
        }
        let u = &rows[i].u;
        let far = out.iter().all(|v| {
            let d = v
                .iter()
                .zip(u)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            d >= sep && d > 0.0
        });
        if far {
            out.push(u.clone());
        }
    }
    out
}

/// The initial simplex: x0 and x0 ± h e_i (inward when x0 + h leaves the box).
fn simplex(x0: &[f64], h: f64) -> Vec<Vec<f64>> {
    let mut s = vec![x0.to_vec()];
    for i in 0..x0.len() {
        let mut v = x0.to_vec();
        v[i] = if x0[i] + h <= 1.0 {
            x0[i] + h
        } else {
            x0[i] - h
        };
        s.push(v);
    }
    s
}

fn argmin_err(e: ArgminError) -> TuneError {
    TuneError::Runtime(format!("solver: {e}"))
}

/// Runs (or resumes) the search.
pub fn optimize(search: &Search, plan: &Plan, opts: &RunOptions) -> Result<Outcome, TuneError> {
    let began = Instant::now();
    let so = &plan.solver;
    let n = search.dim;
    if n == 0 || search.start.len() != n {
        return Err(TuneError::Usage("the search has no free dimension".into()));
    }
    fs::create_dir_all(&opts.dir).map_err(|e| io(&opts.dir, e))?;
    let (ck_path, trace_path, rows_path) = files(&opts.dir, &plan.job_hash);
    if opts.fresh {
        for p in [&ck_path, &trace_path, &rows_path] {
            match fs::remove_file(p) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(p, e)),
                _ => {}
            }
        }
    }
    let existing = read_checkpoint(&ck_path)?;
    let mut ck = match (existing, opts.resume) {
        (Some(ck), _) if ck.job_hash != plan.job_hash => {
            return Err(io(
                &ck_path,
                format!("belongs to job {}, not {}", ck.job_hash, plan.job_hash),
            ));
        }
        (Some(ck), _)
            if ck.status == Status::Finished && !(opts.resume && opts.reopen_finished) =>
        {
            return Err(TuneError::Usage(format!(
                "job {} already finished ({} evaluations; checkpoint {}); its report is in {}; \
                 pass --fresh to run it again (or --resume --write-fmu OUT.fmu to package it)",
                plan.job_hash,
                ck.rows,
                ck_path.display(),
                opts.dir.display()
            )));
        }
        (Some(ck), false) => {
            return Err(TuneError::Usage(format!(
                "an unfinished checkpoint of job {} exists ({} evaluations, {}); pass --resume to \
                 continue it or --fresh to start over",
                plan.job_hash,
                ck.rows,
                ck_path.display()
            )));
        }
        (None, true) => {
            return Err(TuneError::Usage(format!(
                "--resume: no checkpoint of job {} in {}",
                plan.job_hash,
                opts.dir.display()
            )));
        }
        (Some(ck), true) => ck,
        (None, false) => Checkpoint {
            version: CHECKPOINT_VERSION,
            job_hash: plan.job_hash.clone(),
            status: Status::Running,
            phase: Phase::Init,
            rows: 0,
            swarm_evaluations: 0,
            trace_bytes: 0,
        },
    };
    let resumed_at = if ck.rows == 0 && matches!(ck.phase, Phase::Init) {
        None
    } else {
        Some(ck.rows)
    };
    ck.status = Status::Running;

    // The trace and the records continue exactly where the checkpoint left them.
    let rows = if ck.rows > 0 {
        read_rows(&rows_path, ck.rows, n)?
    } else {
        Vec::new()
    };
    let rows_file = open_at(&rows_path, ck.rows * 8 * (n as u64 + 1))?;
    let trace_file = open_at(&trace_path, ck.trace_bytes)?;

    let bar = if opts.progress {
        ProgressBar::new(plan.max_evals)
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "tuning [{elapsed_precise}] {bar:30} {pos}/{len} evaluations, {msg} (eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(rows.len() as u64);
    let best0 = rows.iter().map(|r| r.cost).fold(f64::INFINITY, f64::min);
    let book = Mutex::new(Book {
        rows,
        trace: BufWriter::new(trace_file),
        rows_file: BufWriter::new(rows_file),
        cap: plan.max_evals,
        phase: "swarm",
        kill_after: opts.kill_after,
        bar: bar.clone(),
        best: best0,
        io_error: None,
    });
    let cost = Cost {
        search,
        book: &book,
        bounds_weight: so.bounds_weight,
    };
    let mut problem = Problem::new(cost);

    let np = so.particles;
    let swarm_budget = ((so.pso_fraction * plan.max_evals as f64).floor() as u64).max(np as u64);
    let swarm_iters = swarm_budget / np as u64 - 1;

    let set_book = |f: &dyn Fn(&mut Book)| {
        let mut b = match book.lock() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        f(&mut b)
    };
    let rows_now = || -> u64 {
        match book.lock() {
            Ok(g) => g.rows.len() as u64,
            Err(p) => p.into_inner().rows.len() as u64,
        }
    };

    let mut phase = std::mem::replace(&mut ck.phase, Phase::Done);
    let mut stopped = false;
    let mut last_save: Option<Instant> = None;
    loop {
        let tag = phase_tag(&phase);
        phase = match phase {
            Phase::Init => {
                set_book(&|b| b.phase = "swarm");
                let mut rng = ChaCha8Rng::seed_from_u64(plan.seed);
                rng.set_stream(1);
                let mut positions = vec![search.start.clone()];
                for _ in 1..np {
                    positions.push((0..n).map(|_| rng.random::<f64>()).collect());
                }
                let velocities: Vec<Vec<f64>> = positions
                    .iter()
                    .map(|x| x.iter().map(|&xi| rng.random::<f64>() - xi).collect())
                    .collect();
                let costs = problem.bulk_cost(&positions).map_err(argmin_err)?;
                let particles = positions
                    .into_iter()
                    .zip(velocities)
                    .zip(costs)
                    .map(|((p, v), c)| Particle::new(p, c, v))
                    .collect();
                let mut gen = ChaCha8Rng::seed_from_u64(plan.seed);
                gen.set_stream(2);
                let mut solver: Pso = ParticleSwarm::new((vec![0.0; n], vec![1.0; n]), np)
                    .with_rng_generator(gen)
                    .with_inertia_factor(so.inertia)
                    .and_then(|s| s.with_cognitive_factor(so.cognitive))
                    .and_then(|s| s.with_social_factor(so.social))
                    .map_err(argmin_err)?;
                let state = PsoState::new().population(particles);
                let (mut state, _) = solver.init(&mut problem, state).map_err(argmin_err)?;
                state.update();
                Phase::Swarm {
                    solver: Box::new(solver),
                    state: Box::new(state),
                    iter: 0,
                    iters: swarm_iters,
                }
            }
            Phase::Swarm {
                mut solver,
                state,
                iter,
                iters,
            } => {
                if iter >= iters {
                    ck.swarm_evaluations = rows_now();
                    let rows = match book.lock() {
                        Ok(g) => g.rows.clone(),
                        Err(p) => p.into_inner().rows.clone(),
                    };
                    let starts = pick_starts(&rows, so.starts, so.separation);
                    Phase::Polish {
                        k: 0,
                        starts,
                        cap: 0,
                        run: None,
                    }
                } else {
                    set_book(&|b| b.phase = "swarm");
                    let (mut next, _) =
                        solver.next_iter(&mut problem, *state).map_err(argmin_err)?;
                    next.update();
                    next.increment_iter();
                    let state = Box::new(next);
                    Phase::Swarm {
                        solver,
                        state,
                        iter: iter + 1,
                        iters,
                    }
                }
            }
            Phase::Polish {
                k,
                starts,
                cap,
                run,
            } => {
                if k >= starts.len() {
                    Phase::Done
                } else {
                    match run {
                        None => {
                            let done = rows_now();
                            let left = plan.max_evals.saturating_sub(done);
                            let cap = done + left / (starts.len() - k) as u64;
                            if cap - done < n as u64 + 2 {
                                // Not enough budget for a simplex and one step.
                                Phase::Polish {
                                    k: k + 1,
                                    starts,
                                    cap: 0,
                                    run: None,
                                }
                            } else {
                                set_book(&|b| {
                                    b.phase = "polish";
                                    b.cap = cap;
                                });
                                let mut nm: Nm = NelderMead::new(simplex(&starts[k], so.nm_step))
                                    .with_sd_tolerance(so.nm_tolerance)
                                    .map_err(argmin_err)?;
                                let (mut st, _) =
                                    nm.init(&mut problem, NmState::new()).map_err(argmin_err)?;
                                st.update();
                                Phase::Polish {
                                    k,
                                    starts,
                                    cap,
                                    run: Some(Box::new((nm, st))),
                                }
                            }
                        }
                        Some(run) => {
                            let (mut nm, st) = *run;
                            set_book(&|b| {
                                b.phase = "polish";
                                b.cap = cap;
                            });
                            let converged = matches!(
                                Solver::<Cost, NmState>::terminate(&mut nm, &st),
                                argmin::core::TerminationStatus::Terminated(_)
                            );
                            if converged || rows_now() >= cap {
                                Phase::Polish {
                                    k: k + 1,
                                    starts,
                                    cap: 0,
                                    run: None,
                                }
                            } else {
                                match nm.next_iter(&mut problem, st) {
                                    Ok((mut st, _)) => {
                                        st.update();
                                        st.increment_iter();
                                        Phase::Polish {
                                            k,
                                            starts,
                                            cap,
                                            run: Some(Box::new((nm, st))),
                                        }
                                    }
                                    Err(e) if e.downcast_ref::<BudgetExhausted>().is_some() => {
                                        Phase::Polish {
                                            k: k + 1,
                                            starts,
                                            cap: 0,
                                            run: None,
                                        }
                                    }
                                    Err(e) => return Err(argmin_err(e)),
                                }
                            }
                        }
                    }
                }
            }
            Phase::Done => break,
        };
        let finished = matches!(phase, Phase::Done);
        let timed_out = !finished && opts.time_limit.is_some_and(|l| began.elapsed() > l);
        let due = last_save.is_none_or(|t| t.elapsed() >= opts.checkpoint_interval);
        if !(finished || timed_out || due || tag != phase_tag(&phase)) {
            continue;
        }
        last_save = Some(Instant::now());
        // Checkpoint: records and trace on disk first, then the state.
        let (rows, trace_bytes) = {
            let mut b = match book.lock() {
                Ok(g) => g,
                Err(p) => p.into_inner(),
            };
            if let Some(e) = b.io_error.take() {
                return Err(io(&trace_path, e));
            }
            b.trace.flush().map_err(|e| io(&trace_path, e))?;
            b.trace
                .get_ref()
                .sync_data()
                .map_err(|e| io(&trace_path, e))?;
            b.rows_file.flush().map_err(|e| io(&rows_path, e))?;
            b.rows_file
                .get_ref()
                .sync_data()
                .map_err(|e| io(&rows_path, e))?;
            let len = b
                .trace
                .get_ref()
                .metadata()
                .map_err(|e| io(&trace_path, e))?
                .len();
            (b.rows.len() as u64, len)
        };
        let snapshot = Checkpoint {
            version: CHECKPOINT_VERSION,
            job_hash: plan.job_hash.clone(),
            status: if finished {
                Status::Finished
            } else if timed_out {
                Status::Stopped
            } else {
                Status::Running
            },
            phase,
            rows,
            swarm_evaluations: ck.swarm_evaluations,
            trace_bytes,
        };
        save(&ck_path, &snapshot)?;
        phase = snapshot.phase;
        if timed_out {
            stopped = true;
            break;
        }
    }
    bar.finish_and_clear();

    let b = match book.into_inner() {
        Ok(b) => b,
        Err(p) => p.into_inner(),
    };
    let costs: Vec<f64> = b.rows.iter().map(|r| r.cost).collect();
    let (best_index, best) = b
        .rows
        .iter()
        .enumerate()
        .min_by(|(i, a), (j, c)| a.cost.total_cmp(&c.cost).then(i.cmp(j)))
        .ok_or_else(|| TuneError::Runtime("no evaluation was made".into()))?;
    let swarm_evaluations = if ck.swarm_evaluations == 0 {
        b.rows.len() as u64
    } else {
        ck.swarm_evaluations
    };
    Ok(Outcome {
        status: if stopped {
            Status::Stopped
        } else {
            Status::Finished
        },
        best_u: best.u.clone(),
        best_cost: best.cost,
        best_index: best_index as u64,
        start_cost: b.rows[0].cost,
        evaluations: b.rows.len() as u64,
        swarm_evaluations,
        costs,
        resumed_at,
        elapsed: began.elapsed().as_secs_f64(),
        checkpoint: ck_path,
        trace: trace_path,
    })
}
