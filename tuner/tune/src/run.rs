//! A whole tuning run (design §11): the baseline PID on the training runs, the search, the
//! held-out validation, the reports in the output directory and, when asked, the tuned FMU
//! (tried once before the search, so that a problem with it costs no search time). A front end
//! turns its arguments into a [`TuneRequest`] and shows the [`TuneSummary`].
//!
//! The run holds its output directory's lock ([`DirLock`]) throughout, and that of the tuned
//! FMU's directory when it is another; taking them removes what killed runs left there. Every
//! output is written whole or not at all, and `report.json` last: present, it says that the
//! rest of the report and the tuned FMU asked for are written too. A resumed job whose search
//! had finished but whose report is missing (a run stopped in between) is reported from its
//! recorded result, without searching again.

use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

use quadform_model::Scenario;
use quadform_output::{DirLock, LockError};

use crate::batch::CandidateCost;
use crate::checkpoint::{self, JobFiles, ResumePolicy, SearchStatus};
use crate::error::{Refusal, TuneError};
use crate::front::{self, Front, Pick};
use crate::identity::job_hash;
use crate::job::Job;
use crate::objective::{Engine, Objective, SimObjective};
use crate::phases::Phase;
use crate::report::{self, Comparison, Report};
use crate::search::{optimize, Outcome, RunOptions, Search, SearchPlan};
use crate::space::Space;
use crate::uncertainty::{RobustObjective, RobustReport, Stream};
use crate::write_fmu::FmuTarget;

/// What a tuning run needs besides its job.
#[derive(Debug, Clone)]
pub struct TuneRequest {
    /// The search's files, resume policy and limits; the reports go to `options.dir` too.
    pub options: RunOptions,
    /// Also write a tuned QuadFormation.fmu here.
    pub write_fmu: Option<PathBuf>,
    /// How the run was invoked: the "reproduce with" line of the reports and the FMU.
    pub command: String,
    /// Worker threads of the pool the run is installed in (reported, never deciding).
    pub threads: usize,
    /// When the run began: the reported wall time counts from here.
    pub began: Instant,
    /// Shows a [`Notice`] (called before the work it announces).
    pub notify: fn(&Notice),
    /// Which point of a multi-objective job's front is packaged (ignored otherwise).
    pub pick: Pick,
}

/// What a run tells its front end to show before it works.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Notice {
    /// Resuming was asked for, but the directory holds no checkpoint of the job (the run to
    /// resume was stopped before its first one, or never started): the job starts.
    NothingToResume { job: String, dir: PathBuf },
}

impl fmt::Display for Notice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Notice::NothingToResume { job, dir } => write!(
                f,
                "no checkpoint of job {job} in {} yet: starting the job",
                dir.display()
            ),
        }
    }
}

/// Normalised costs of the baseline PID, the untuned start and the result on one run set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Costs {
    pub pid: f64,
    pub before: f64,
    pub after: f64,
}

/// What a tuning run did.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneSummary {
    pub job_hash: String,
    pub status: SearchStatus,
    pub evaluations: u64,
    /// Wall time from [`TuneRequest::began`] to the reports, s.
    pub wall_time: f64,
    pub training: Costs,
    pub validation: Costs,
    /// The held-out seeds.
    pub validation_seeds: Vec<u64>,
    /// `report.json` as written.
    pub report_json: String,
    /// The tuned FMU, when one was asked for.
    pub fmu: Option<PathBuf>,
    /// With constraints: whether the chosen point meets every one on the training and on the
    /// validation runs (`None`: the job has no constraints).
    pub feasible: Option<Feasibility>,
    /// With `[uncertainty]`: the start and the result on the sampled plants.
    pub robust: Option<RobustReport>,
    /// With `objectives`: the front the result was picked from.
    pub front: Option<Front>,
}

/// Whether a constrained job's chosen point meets its constraints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Feasibility {
    pub training: bool,
    pub validation: bool,
}

impl Feasibility {
    /// Every constraint holds on every run set.
    pub fn met(self) -> bool {
        self.training && self.validation
    }
}

fn costs(c: &Comparison) -> Costs {
    Costs {
        pid: c.pid.eval.cost,
        before: c.before.eval.cost,
        after: c.after.eval.cost,
    }
}

fn write(path: &Path, text: &str) -> Result<(), TuneError> {
    quadform_output::write(path, text).map_err(|e| TuneError::io(path, e))
}

fn lock(dir: &Path) -> Result<DirLock, TuneError> {
    DirLock::acquire(dir).map_err(|e| match e {
        LockError::Busy(dir) => Refusal::InUse { dir }.into(),
        LockError::Io(dir, e) => TuneError::io(&dir, format!("cannot lock: {e}")),
    })
}

/// The lock of the directory the tuned FMU `target` goes to, unless that is `out`, whose lock
/// the run holds already. A directory in the target's place is refused here, before any work.
fn lock_fmu_dir(target: &Path, out: &Path) -> Result<Option<DirLock>, TuneError> {
    if std::fs::symlink_metadata(target).is_ok_and(|m| m.is_dir()) {
        return Err(Refusal::Directory {
            path: target.to_path_buf(),
        }
        .into());
    }
    let dir = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let same = match (dir.canonicalize(), out.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Ok(None);
    }
    DirLock::acquire(dir).map(Some).map_err(|e| match e {
        LockError::Busy(dir) => Refusal::InUse { dir }.into(),
        e @ LockError::Io(..) => TuneError::Fmu {
            path: target.to_path_buf(),
            message: e.to_string(),
        },
    })
}

const REPORT_JSON: &str = "report.json";
/// The rest of a run's report, written before `report.json`.
const REPORT_FILES: [&str; 3] = ["report.md", "tuned.toml", "convergence.png"];

/// The front files of a multi-objective job, written before `report.json`.
const FRONT_FILES: [&str; 2] = ["pareto.json", "pareto.png"];

/// Whether `out` holds the whole report of job `hash`: its `report.json` (written last) and the
/// files written before it.
fn reported(out: &Path, hash: &str, front_job: bool) -> bool {
    let json = std::fs::read(out.join(REPORT_JSON))
        .ok()
        .and_then(|b| serde_json::from_slice::<serde_json::Value>(&b).ok());
    let extra: &[&str] = if front_job { &FRONT_FILES } else { &[] };
    json.is_some_and(|v| v["job_hash"] == hash)
        && REPORT_FILES
            .iter()
            .chain(extra)
            .all(|f| out.join(f).is_file())
}

/// The resume policy of a front job's checkpoint (the single-objective search applies its own
/// in [`checkpoint::survey`]): the same refusals and the same notice.
fn survey_front(
    out: &Path,
    hash: &str,
    done: bool,
    options: &RunOptions,
    notify: fn(&Notice),
) -> Result<(), TuneError> {
    let checkpoint = front::checkpoint_path(out, hash);
    match front::recorded(out, hash)? {
        _ if options.fresh => Ok(()),
        Some((SearchStatus::Finished, evaluations)) if done && !options.reopen_finished => {
            Err(Refusal::Finished {
                job: hash.into(),
                evaluations,
                checkpoint,
                dir: out.to_path_buf(),
            }
            .into())
        }
        Some((SearchStatus::Finished, evaluations)) if !options.resume => {
            Err(Refusal::Unreported {
                job: hash.into(),
                evaluations,
                checkpoint,
                dir: out.to_path_buf(),
            }
            .into())
        }
        None if options.resume => {
            notify(&Notice::NothingToResume {
                job: hash.into(),
                dir: out.to_path_buf(),
            });
            Ok(())
        }
        _ => Ok(()),
    }
}

/// Runs (or resumes) `job` as `request` says and writes `report.md`, `tuned.toml`,
/// `convergence.png`, the tuned FMU when asked, then `report.json` into the output directory.
///
/// A finished search is reopened by a resume, without any new evaluation, when its report is
/// not all written or a tuned FMU is asked for; otherwise the finished job is refused.
pub fn tune(job: &Job, request: &TuneRequest) -> Result<TuneSummary, TuneError> {
    let out = &request.options.dir;
    let _lock = lock(out)?;
    let _fmu_lock = match &request.write_fmu {
        Some(p) => lock_fmu_dir(p, out)?,
        None => None,
    };
    let base = search_base(job)?;
    let hash = job_hash(job, &base);
    let front_job = !job.objectives.is_empty();
    let done = reported(out, &hash, front_job);
    let mut options = request.options.clone();
    options.reopen_finished |= request.write_fmu.is_some() || !done;
    let policy = ResumePolicy {
        resume: options.resume,
        fresh: options.fresh,
        reopen_finished: options.reopen_finished,
    };
    let survey = if front_job {
        survey_front(out, &hash, done, &options, request.notify)
            .map(|()| Some((SearchStatus::Running, 0)))
    } else {
        checkpoint::survey::<Phase>(&JobFiles::new(out, &hash), out, &hash, policy)
    };
    match survey {
        Err(TuneError::Refused(r)) => return Err(r.unless_reported(done).into()),
        Err(e) => return Err(e),
        Ok(None) if options.resume && !options.fresh && !front_job => {
            (request.notify)(&Notice::NothingToResume {
                job: hash.clone(),
                dir: out.clone(),
            })
        }
        Ok(_) => {}
    }
    let engine = Engine::open(&job.backend)?;
    engine.check(&base)?;
    let fmu_out = match &request.write_fmu {
        Some(p) => Some(FmuTarget::prepare(p, &engine, &base)?),
        None => None,
    };
    let (training, robust) = training_objectives(job, &engine, &base)?;
    let objective: &dyn Objective = match &robust {
        Some(r) => r,
        None => &training,
    };
    let (space, outcome, front) = if front_job {
        let space = job.space(&base)?;
        let (outcome, front) = front::search_front(
            job,
            &hash,
            &space,
            &base,
            front::Plants::of(&training, robust.as_ref()),
            &options,
            &request.pick,
        )?;
        (space, outcome, Some(front))
    } else {
        let (space, outcome) = tune_with(job, objective, &options)?;
        (space, outcome, None)
    };
    let tuned = space.apply(&base, &outcome.best_u);
    let validation = SimObjective::new(job, &engine, &base, &job.validation)?;
    let robust = match robust {
        Some(t) => {
            let v = RobustObjective::new(job, &engine, &base, &job.validation, Stream::Validation)?;
            v.map(|v| RobustReport::of(&t, &v, &base, &tuned))
        }
        None => None,
    };
    let report = Report {
        job,
        job_hash: &hash,
        space: &space,
        base: &base,
        outcome: &outcome,
        training: Comparison::of(&training, &base, &tuned),
        validation: Comparison::of(&validation, &base, &tuned),
        robust: robust.clone(),
        front: front.clone(),
        command: request.command.clone(),
        threads: request.threads,
        wall_time: request.began.elapsed().as_secs_f64(),
    };
    let text = serde_json::to_string_pretty(&report.json())
        .map_err(|e| TuneError::Runtime(format!("{REPORT_JSON}: {e}")))?;
    // The report set is complete once report.json is back: none until then.
    let json_path = out.join(REPORT_JSON);
    match std::fs::remove_file(&json_path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(TuneError::io(&json_path, e))
        }
        _ => {}
    }
    let [md, toml, png] = REPORT_FILES.map(|f| out.join(f));
    write(&md, &report.markdown())?;
    write(&toml, &report.tuned_toml())?;
    let title = format!(
        "quadform tune {} ({} evaluations)",
        hash, outcome.evaluations
    );
    report::convergence_png(&png, &outcome, &title).map_err(|e| TuneError::io(&png, e))?;
    if let Some(f) = &front {
        write_front(out, f, &title)?;
    }
    if let Some(target) = &fmu_out {
        let v = &report.validation;
        let origin = format!(
            "`{}` (job {hash}, {} evaluations{}; validation cost {:.4} -> {:.4})",
            report.command,
            outcome.evaluations,
            match outcome.status {
                SearchStatus::Finished => "",
                _ => ", stopped by the time limit: the best so far",
            },
            v.before.eval.cost,
            v.after.eval.cost
        );
        target.write(&tuned, &origin)?;
    }
    write(&json_path, &text)?;
    Ok(TuneSummary {
        job_hash: hash.clone(),
        status: outcome.status,
        evaluations: outcome.evaluations,
        wall_time: report.wall_time,
        training: costs(&report.training),
        validation: costs(&report.validation),
        validation_seeds: job.validation.seeds.clone(),
        report_json: text,
        fmu: fmu_out.map(|t| t.path),
        feasible: (!job.constraints.is_empty()).then(|| {
            let (training, validation) = report.feasibility();
            Feasibility {
                training,
                validation,
            }
        }),
        robust,
        front,
    })
}

/// `pareto.json` and `pareto.png` of a front.
fn write_front(out: &Path, f: &Front, title: &str) -> Result<(), TuneError> {
    let json = out.join(FRONT_FILES[0]);
    let text = serde_json::to_string_pretty(f).map_err(|e| TuneError::io(&json, e))?;
    write(&json, &text)?;
    let png = out.join(FRONT_FILES[1]);
    let xy = |i: usize| {
        let o = &f.population[i].objectives;
        (o[0].unwrap_or(f64::INFINITY), o[1].unwrap_or(f64::INFINITY))
    };
    let population: Vec<(f64, f64)> = (0..f.population.len()).map(xy).collect();
    let members: Vec<(f64, f64)> = f.front.iter().map(|&i| xy(i)).collect();
    let picked = f.front.contains(&f.picked).then(|| xy(f.picked));
    quadform_plot::pareto::pareto(
        &png,
        &population,
        &members,
        picked,
        (&f.objectives[0], &f.objectives[1]),
        &format!("{title}: Pareto front, picked by {}", f.pick),
    )
    .map_err(|e| TuneError::io(&png, e))
}

/// What the search of `job` minimises on its training runs: the baseline-normalised cost and,
/// with `[uncertainty]`, the robust cost over the sampled plants (which the search then uses).
pub fn training_objectives(
    job: &Job,
    engine: &Engine,
    base: &Scenario,
) -> Result<(SimObjective, Option<RobustObjective>), TuneError> {
    let training = SimObjective::new(job, engine, base, &job.training)?;
    let robust = RobustObjective::new(job, engine, base, &job.training, Stream::Training)?;
    Ok((training, robust))
}

/// The scenario the search perturbs: the job's base with its controller.
pub fn search_base(job: &Job) -> Result<Scenario, TuneError> {
    let mut base = job.base_scenario()?;
    base.controller = job.controller;
    Ok(base)
}

/// Runs (or resumes) the search of `job` on `objective`: the machinery [`tune`] uses, with
/// any objective. Returns the space (to map the best point back) and the outcome. The caller
/// keeps other processes out of `opts.dir` ([`tune`] holds its [`DirLock`]).
pub fn tune_with(
    job: &Job,
    objective: &dyn Objective,
    opts: &RunOptions,
) -> Result<(Space, Outcome), TuneError> {
    let base = search_base(job)?;
    let space = job.space(&base)?;
    let candidate = CandidateCost {
        job,
        space: &space,
        base: &base,
        objective,
    };
    let eval = |u: &[f64]| candidate.cost(u);
    let search = Search {
        dim: space.dim(),
        start: space.start(),
        eval: &eval,
        penalty: job.cost.penalty,
    };
    let plan = SearchPlan {
        solver: job.solver.clone(),
        max_evals: job.max_evals,
        seed: job.seed,
        job_hash: job_hash(job, &base),
    };
    let outcome = optimize(&search, &plan, opts)?;
    Ok((space, outcome))
}
