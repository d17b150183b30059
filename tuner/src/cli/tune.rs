//! `quadform tune`: the job from its file and the flags, then the tuner's run
//! ([`quadform_tune::tune`]: baselines, search, held-out validation, reports), its errors
//! worded for the command line, and a summary (or report.json) on standard output.

use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;

use crate::cli::exit::{CliError, CliResult};
use crate::cli::TuneArgs;
use quadform_tune::batch::Evaluate;
use quadform_tune::error::{LibraryProblem, Refusal, TuneError};
use quadform_tune::job::Job;
use quadform_tune::job_file::DEFAULT_JOB;
use quadform_tune::remote::{evaluate_chunk, Chunk, Remote};
use quadform_tune::report::seeds_text;
use quadform_tune::{tune, Notice, RunOptions, SearchStatus, TuneRequest};

/// A tuner error worded for the command line (naming the flags that fix it); the exit code
/// stays the library's class ([`CliError`]'s `From<TuneError>`).
pub(crate) fn on_command_line(e: TuneError, out: &std::path::Path) -> CliError {
    let worded = match &e {
        TuneError::Refused(r @ Refusal::Finished { .. }) => Some(format!(
            "{r}; pass --fresh to run it again (or --resume --write-fmu OUT.fmu to package it)"
        )),
        TuneError::Refused(r @ Refusal::Unreported { .. }) => Some(format!(
            "{r}; pass --resume to write it from the recorded result (no new search) or --fresh \
             to start over"
        )),
        TuneError::Refused(r @ Refusal::Unfinished { .. }) => Some(format!(
            "{r}; pass --resume to continue it or --fresh to start over"
        )),
        TuneError::Refused(r @ Refusal::InUse { dir }) if dir == out => Some(format!("--out: {r}")),
        TuneError::Refused(r @ Refusal::InUse { .. }) => Some(format!("--write-fmu: {r}")),
        TuneError::Refused(Refusal::Directory { path }) => Some(format!(
            "--write-fmu {}: is a directory; give the path of the .fmu file to write",
            path.display()
        )),
        TuneError::VehicleCount { .. } => Some(format!("{e} (build-fmu --vehicles N)")),
        TuneError::Fmu { path, message } => {
            Some(format!("--write-fmu {}: {message}", path.display()))
        }
        TuneError::FmuLibrary { target, problem } => {
            let advice = match problem {
                LibraryProblem::NotFound { .. } => {
                    "; build the workspace (`cargo build --release`), set QUADFORM_FMU_LIBRARY, \
                     or tune with backend = \"fmu:PATH\""
                }
                _ => "",
            };
            Some(format!(
                "--write-fmu {}: {problem}{advice}",
                target.display()
            ))
        }
        _ => None,
    };
    match (CliError::from(e), worded) {
        (CliError::Usage(_), Some(w)) => CliError::Usage(w),
        (CliError::Runtime(_), Some(w)) => CliError::Runtime(anyhow::anyhow!(w)),
        (c, _) => c,
    }
}

/// Reads the job file (or the defaults) and applies the command-line overrides.
pub fn load_job(args: &TuneArgs) -> CliResult<Job> {
    let (mut job, user_params) = match &args.job {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("reading {}", p.display()))
                .map_err(|e| CliError::usage(format!("{e:#}")))?;
            let has_params =
                toml::from_str::<toml::Table>(&text).is_ok_and(|t| t.contains_key("params"));
            let job = Job::from_toml_str(&text).map_err(|e| {
                CliError::usage(format!("{}: invalid tuning job: {e}", p.display()))
            })?;
            (job, has_params)
        }
        None => (Job::default_job(), false),
    };
    let bad = |e: quadform_model::ConfigError| CliError::usage(format!("invalid tuning job: {e}"));
    if let Some(c) = args.controller {
        job = job.with_controller(c, user_params).map_err(bad)?;
    }
    let mut table = job.to_table();
    if let Some(n) = args.max_evals {
        table.insert(
            "max_evals".into(),
            toml::Value::Integer(n.min(i64::MAX as u64) as i64),
        );
    }
    if let Some(s) = args.seed {
        table.insert(
            "seed".into(),
            toml::Value::Integer(s.min(i64::MAX as u64) as i64),
        );
    }
    let job = Job::from_table(table).map_err(|e| match e.field.as_str() {
        "max_evals" => CliError::usage(format!("--max-evals {}: {}", e.value, e.allowed)),
        "seed" => CliError::usage(format!("--seed {}: {}", e.value, e.allowed)),
        _ => bad(e),
    })?;
    Ok(job)
}

/// The command line as typed (for "reproduce with").
pub(crate) fn command_line() -> String {
    let mut parts: Vec<String> = std::env::args().collect();
    if let Some(first) = parts.first_mut() {
        *first = "quadform".into();
    }
    parts
        .into_iter()
        .map(|p| {
            if p.chars()
                .all(|c| c.is_ascii_alphanumeric() || "-_./=:".contains(c))
            {
                p
            } else {
                format!("'{}'", p.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// The first line of a finished or stopped tuning run: job, status, evaluations, wall time.
pub(crate) fn job_line(
    job_hash: &str,
    status: SearchStatus,
    evaluations: u64,
    wall_time: f64,
    threads: usize,
) -> CliResult<()> {
    crate::outln!(
        "job {job_hash}: {} after {evaluations} evaluations in {wall_time:.1} s ({threads} threads)",
        match status {
            SearchStatus::Finished => "finished",
            _ => "stopped by the time limit (--resume continues)",
        }
    )
}

/// A notice of the run, worded for the command line.
pub(crate) fn note(n: &Notice) {
    match n {
        Notice::NothingToResume { .. } => eprintln!("note: --resume: {n}"),
    }
}

/// `quadform tune --evaluate-batch`: one chunk of an external evaluator's batch.
fn evaluate_batch(args: &TuneArgs, batch: &std::path::Path) -> CliResult<()> {
    let chunk = match &args.chunk {
        Some(c) => Chunk::parse(c)
            .map_err(|e| CliError::usage(format!("--chunk {}: {}", e.value, e.allowed)))?,
        None => Chunk { k: 1, of: 1 },
    };
    let Some(result) = &args.result else {
        return Err(CliError::usage("--evaluate-batch needs --result OUT.jsonl"));
    };
    let pool = thread_pool(args.threads)?;
    let n = pool.install(|| evaluate_chunk(batch, chunk, result))?;
    crate::outln!(
        "{n} evaluations of {} into {}",
        batch.display(),
        result.display()
    )?;
    Ok(())
}

/// The run's thread pool: `threads` workers, else one per core.
fn thread_pool(threads: Option<usize>) -> CliResult<rayon::ThreadPool> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(CliError::usage("--threads 0: must be at least 1"));
        }
        pool = pool.num_threads(n);
    }
    pool.build()
        .map_err(|e| CliError::Runtime(anyhow::anyhow!("thread pool: {e}")))
}

/// `quadform tune`.
pub fn run(args: &TuneArgs) -> CliResult<()> {
    let began = Instant::now();
    if let Some(batch) = &args.evaluate_batch {
        return evaluate_batch(args, batch);
    }
    // A job with an [fmu] table tunes any Co-Simulation FMU.
    if let Some(table) = crate::cli::tune_fmu::foreign_table(args)? {
        return crate::cli::tune_fmu::run(args, table, began);
    }
    let job = load_job(args)?;
    if args.print_job {
        // The commented built-in job when nothing overrides it, else the resolved job.
        if job == Job::default_job() {
            crate::out!("{DEFAULT_JOB}")?;
        } else {
            crate::out!("{}", job.to_toml())?;
        }
        return Ok(());
    }
    let time_limit = match args.time_limit.or(job.time_limit) {
        None => None,
        Some(t) if t.is_finite() && t > 0.0 => Some(Duration::from_secs_f64(t)),
        Some(t) => {
            return Err(CliError::usage(format!(
                "--time-limit {t}: must be a number of seconds > 0"
            )))
        }
    };
    let pool = thread_pool(args.threads)?;
    let evaluator: Option<Arc<dyn Evaluate>> = match &args.evaluator {
        Some(command) => {
            let exe = std::env::current_exe().map_err(|e| {
                CliError::Runtime(anyhow::anyhow!("--evaluator: this executable: {e}"))
            })?;
            let remote = Remote::new(command, &job, &args.out.join("batches"), &exe)
                .map_err(|e| on_command_line(e, &args.out))?;
            Some(Arc::new(remote))
        }
        None => None,
    };
    let threads = pool.current_num_threads();
    let request = TuneRequest {
        options: RunOptions {
            dir: args.out.clone(),
            resume: args.resume,
            fresh: args.fresh,
            time_limit,
            progress: !args.json,
            checkpoint_interval: Duration::from_secs(1),
            // The run reopens a finished job itself when its report is missing or an FMU is
            // asked for (`--resume --write-fmu` packages it from its recorded result).
            reopen_finished: false,
            kill_after: None,
            evaluator,
        },
        write_fmu: args.write_fmu.clone(),
        command: command_line(),
        threads,
        began,
        notify: note,
        pick: args.pick.clone(),
    };
    let done = pool
        .install(|| tune(&job, &request))
        .map_err(|e| on_command_line(e, &args.out))?;
    if let Some(fmu) = &done.fmu {
        if !args.json {
            crate::outln!("tuned QuadFormation FMU: {}", fmu.display())?;
        }
    }
    if args.json {
        crate::outln!("{}", done.report_json)?;
    } else {
        let (t, v) = (&done.training, &done.validation);
        job_line(
            &done.job_hash,
            done.status,
            done.evaluations,
            done.wall_time,
            threads,
        )?;
        crate::outln!(
            "training cost   {:.4} -> {:.4}   (PID = {:.4})",
            t.before,
            t.after,
            t.pid
        )?;
        crate::outln!(
            "validation cost {:.4} -> {:.4}   (PID = {:.4}, held-out seeds {})",
            v.before,
            v.after,
            v.pid,
            seeds_text(&done.validation_seeds)
        )?;
        if let Some(f) = &done.front {
            let picked = &f.population[f.picked];
            let values: Vec<String> = f
                .objectives
                .iter()
                .zip(&picked.objectives)
                .map(|(n, v)| format!("{n} = {}", v.map_or("-".into(), |x| format!("{x:.6}"))))
                .collect();
            crate::outln!(
                "Pareto front: {} points (pareto.json, pareto.png); picked by {}: {}",
                f.front.len(),
                f.pick,
                values.join(", ")
            )?;
        }
        if let Some(r) = &done.robust {
            let (b, a) = (&r.validation.before, &r.validation.after);
            crate::outln!(
                "robust validation ({} fresh plants): mean {:.4} -> {:.4}, worst {:.4} -> {:.4}",
                r.validation_samples.len(),
                b.mean,
                a.mean,
                b.worst,
                a.worst
            )?;
        }
        crate::outln!("reports in {}", args.out.display())?;
    }
    match done.feasible {
        Some(f) if !f.met() => Err(CliError::Infeasible(format!(
            "the result violates the job's constraints on its {} runs (the point of least \
             violation is written; see the Constraints section of {})",
            if f.training { "validation" } else { "training" },
            args.out.join("report.md").display()
        ))),
        _ => Ok(()),
    }
}
