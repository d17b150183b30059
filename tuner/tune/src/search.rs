//! The search loop (design §11): argmin's particle swarm, then a Nelder–Mead polish (optionally
//! from several starts), on the normalised box [0, 1]^n, within an evaluation budget and a
//! time limit.
//!
//! The solvers run through argmin's `Solver` trait; this loop plays argmin's executor: it owns
//! the iteration, the time limit and when to checkpoint. Its parts: the solvers' phases
//! (`phases.rs`), the book of evaluations with the budget (`book.rs`), the
//! checkpoint file ([`crate::checkpoint`]) and what watches the search ([`crate::observe`]:
//! the trace, the progress bar).
//!
//! - Swarm: `ParticleSwarm` with a seeded ChaCha8 generator (serialisable). Each iteration's
//!   population is one batch for the evaluator ([`crate::batch`]: rayon here, or an external
//!   runner); results are recorded in population order, so the outcome depends neither on the
//!   thread count nor on where the batch ran.
//! - Polish: `NelderMead` from the best evaluated points at least `separation` apart. It
//!   evaluates clamp(u) and adds `bounds_weight·|u − clamp(u)|²`; the budget is a hard cap.
//! - Checkpoint: after an iteration (at most every `checkpoint_interval`, always at a phase
//!   change, the end and a time-limit stop). Resuming continues from it: the result equals the
//!   uninterrupted run's bit for bit.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use argmin::core::Problem;
use quadform_model::ConfigError;
use serde::Serialize;

use crate::batch::{Evaluate, PointFn, Rayon};
pub use crate::book::PointCost;
use crate::book::{lock, Book, Cost};
use crate::checkpoint::{
    self, Checkpoint, JobFiles, Records, ResumePolicy, SearchStatus, CHECKPOINT_VERSION,
};
use crate::error::TuneError;
use crate::job::SolverSettings;
use crate::observe::{Observe, Stage};
use crate::phases::{phase_tag, Phase, Stepper};
use crate::progress::Progress;
use crate::trace::TraceWriter;

/// What the search minimises: a function of u ∈ [0, 1]^dim.
pub struct Search<'a> {
    pub dim: usize,
    /// Where the swarm's first particle starts (the base configuration).
    pub start: Vec<f64>,
    /// Cost of clamp(u) in this process; must be deterministic. Non-finite costs are replaced
    /// by `penalty`. [`RunOptions::evaluator`] decides where it is computed.
    pub eval: &'a PointFn<'a>,
    pub penalty: f64,
}

/// Budget and solver settings of one search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchPlan {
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
    /// Continue from this job's checkpoint (required when one exists; without one the search
    /// starts from the beginning).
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
    /// being refused, so that a finished job can be reported or packaged again.
    pub reopen_finished: bool,
    /// Test hook: panic, as a kill would stop the process, right after the evaluation that
    /// brings the count to at least this many has been written to the trace (before the
    /// iteration's checkpoint).
    pub kill_after: Option<u64>,
    /// Who evaluates the batches (`None`: this process, [`Rayon`]); the result does not
    /// depend on it.
    pub evaluator: Option<Arc<dyn Evaluate>>,
}

/// The result of a search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    pub status: SearchStatus,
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

/// What `dir` holds of job `job_hash`'s search: the status and evaluation count of its
/// checkpoint (`None` without one). A checkpoint of another job under that name is an error.
pub fn recorded(dir: &Path, job_hash: &str) -> Result<Option<(SearchStatus, u64)>, TuneError> {
    let any = ResumePolicy {
        resume: true,
        fresh: false,
        reopen_finished: true,
    };
    checkpoint::survey::<Phase>(&JobFiles::new(dir, job_hash), dir, job_hash, any)
}

/// Runs (or resumes) the search.
pub fn optimize(
    search: &Search,
    plan: &SearchPlan,
    opts: &RunOptions,
) -> Result<Outcome, TuneError> {
    let began = Instant::now();
    let so = &plan.solver;
    let n = search.dim;
    if n == 0 {
        return Err(ConfigError::new(
            "params",
            "(none free)",
            "must make at least one parameter free",
        )
        .into());
    }
    if search.start.len() != n {
        return Err(TuneError::Runtime(format!(
            "the start point has {} coordinates, the search {n} dimensions",
            search.start.len()
        )));
    }
    std::fs::create_dir_all(&opts.dir).map_err(|e| TuneError::io(&opts.dir, e))?;
    let files = JobFiles::new(&opts.dir, &plan.job_hash);
    let policy = ResumePolicy {
        resume: opts.resume,
        fresh: opts.fresh,
        reopen_finished: opts.reopen_finished,
    };
    let mut ck = checkpoint::start(&files, &opts.dir, &plan.job_hash, policy, Phase::Init)?;
    let resumed_at = if ck.rows == 0 && matches!(ck.phase, Phase::Init) {
        None
    } else {
        Some(ck.rows)
    };

    // The records and the trace continue exactly where the checkpoint left them.
    let (records, rows) = Records::open(&files.evaluations, ck.rows, n)?;
    let trace = TraceWriter::open(&files.trace, ck.trace_bytes)?;
    let mut observers: Vec<Box<dyn Observe>> = Vec::new();
    if opts.progress {
        observers.push(Box::new(Progress::new(plan.max_evals, rows.len() as u64)));
    }
    let best = rows.iter().map(|r| r.cost).fold(f64::INFINITY, f64::min);
    let book = Mutex::new(Book {
        rows,
        records,
        trace,
        observers,
        cap: plan.max_evals,
        stage: Stage::Swarm,
        kill_after: opts.kill_after,
        best,
        error: None,
    });
    let np = so.particles as u64;
    let swarm_budget = ((so.pso_fraction * plan.max_evals as f64).floor() as u64).max(np);
    let mut exec = Stepper {
        dim: n,
        start: &search.start,
        solver: so,
        seed: plan.seed,
        max_evals: plan.max_evals,
        book: &book,
        problem: Problem::new(Cost {
            eval: search.eval,
            evaluator: opts.evaluator.as_deref().unwrap_or(&Rayon),
            penalty: search.penalty,
            book: &book,
            bounds_weight: so.bounds_weight,
            ahead: Mutex::default(),
        }),
        swarm_iters: swarm_budget / np - 1,
        swarm_evaluations: ck.swarm_evaluations,
    };

    let mut phase = std::mem::replace(&mut ck.phase, Phase::Done);
    let mut stopped = false;
    let mut last_save: Option<Instant> = None;
    while !matches!(phase, Phase::Done) {
        let tag = phase_tag(&phase);
        phase = exec.step(phase)?;
        let finished = matches!(phase, Phase::Done);
        let timed_out = !finished && opts.time_limit.is_some_and(|l| began.elapsed() > l);
        let due = last_save.is_none_or(|t| t.elapsed() >= opts.checkpoint_interval);
        if !(finished || timed_out || due || tag != phase_tag(&phase)) {
            continue;
        }
        last_save = Some(Instant::now());
        // Records and trace on disk first, then the state.
        let (rows, trace_bytes) = lock(&book).persist()?;
        let snapshot = Checkpoint {
            version: CHECKPOINT_VERSION,
            job_hash: plan.job_hash.clone(),
            status: if finished {
                SearchStatus::Finished
            } else if timed_out {
                SearchStatus::Stopped
            } else {
                SearchStatus::Running
            },
            phase,
            rows,
            swarm_evaluations: exec.swarm_evaluations,
            trace_bytes,
        };
        checkpoint::save(&files.checkpoint, &snapshot)?;
        phase = snapshot.phase;
        if timed_out {
            stopped = true;
            break;
        }
    }
    let swarm_evaluations = exec.swarm_evaluations;
    let mut b = match book.into_inner() {
        Ok(b) => b,
        Err(p) => p.into_inner(),
    };
    for o in &mut b.observers {
        o.finish();
    }
    let costs: Vec<f64> = b.rows.iter().map(|r| r.cost).collect();
    let (best_index, best) = b
        .rows
        .iter()
        .enumerate()
        .min_by(|(i, a), (j, c)| a.cost.total_cmp(&c.cost).then(i.cmp(j)))
        .ok_or_else(|| TuneError::Runtime("no evaluation was made".into()))?;
    Ok(Outcome {
        status: if stopped {
            SearchStatus::Stopped
        } else {
            SearchStatus::Finished
        },
        best_u: best.u.clone(),
        best_cost: best.cost,
        best_index: best_index as u64,
        start_cost: b.rows[0].cost,
        evaluations: b.rows.len() as u64,
        swarm_evaluations: if swarm_evaluations == 0 {
            b.rows.len() as u64
        } else {
            swarm_evaluations
        },
        costs,
        resumed_at,
        elapsed: began.elapsed().as_secs_f64(),
        checkpoint: files.checkpoint,
        trace: files.trace,
    })
}
