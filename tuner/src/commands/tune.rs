//! `quadform tune`: the job, its baselines, the search, the held-out validation, the reports.

use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::Context;
use quadform_model::control::ControllerKind;
use quadform_model::Scenario;

use crate::cli::{ControllerName, TuneArgs};
use crate::error::{CliError, CliResult};
use quadform_tune::error::{LibraryProblem, Refusal, TuneError};
use quadform_tune::job::Job;
use quadform_tune::job_file::DEFAULT_JOB;
use quadform_tune::objective::{normalised_cost, Engine, SimObjective};
use quadform_tune::report::{self, Assessment, Comparison, Report};
use quadform_tune::write_fmu::FmuTarget;
use quadform_tune::{job_hash, search_base, tune_with, RunOptions, SearchStatus};

/// A tuner error worded for the command line (naming the flags that fix it); the exit code
/// stays the library's class ([`CliError`]'s `From<TuneError>`).
fn on_command_line(e: TuneError) -> CliError {
    let worded = match &e {
        TuneError::Refused(r @ Refusal::Finished { .. }) => Some(format!(
            "{r}; pass --fresh to run it again (or --resume --write-fmu OUT.fmu to package it)"
        )),
        TuneError::Refused(r @ Refusal::Unfinished { .. }) => Some(format!(
            "{r}; pass --resume to continue it or --fresh to start over"
        )),
        TuneError::Refused(r @ Refusal::NoCheckpoint { .. }) => Some(format!("--resume: {r}")),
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
        let kind = match c {
            ControllerName::Pid => ControllerKind::Pid,
            ControllerName::Fuzzy => ControllerKind::Fuzzy,
        };
        job = job.with_controller(kind, user_params).map_err(bad)?;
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

fn assessment(obj: &SimObjective, candidate: &Scenario) -> Assessment {
    let (summaries, eval) = obj.assess(candidate);
    Assessment { summaries, eval }
}

/// The baseline PID (already run by the objective), the untuned start and the result.
fn comparison(obj: &SimObjective, before: &Scenario, after: &Scenario) -> Comparison {
    let pid = Assessment {
        summaries: obj.baseline_summary.clone(),
        eval: normalised_cost(
            &obj.baseline_summary,
            &obj.baseline,
            obj.aggregation,
            obj.penalty,
        ),
    };
    Comparison {
        set: obj.set.clone(),
        pid,
        before: assessment(obj, before),
        after: assessment(obj, after),
    }
}

/// The command line as typed (for "reproduce with").
fn command_line() -> String {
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

fn write(path: &Path, text: &str) -> CliResult<()> {
    std::fs::write(path, text)
        .with_context(|| format!("writing {}", path.display()))
        .map_err(CliError::Runtime)
}

/// `quadform tune`.
pub fn run(args: &TuneArgs) -> CliResult<()> {
    let began = Instant::now();
    let job = load_job(args)?;
    if args.print_job {
        // The commented built-in job when nothing overrides it, else the resolved job.
        if job == Job::default_job() {
            print!("{DEFAULT_JOB}");
        } else {
            print!("{}", job.to_toml());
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
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(CliError::usage("--threads 0: must be at least 1"));
        }
        pool = pool.num_threads(n);
    }
    let pool = pool
        .build()
        .map_err(|e| CliError::Runtime(anyhow::anyhow!("thread pool: {e}")))?;
    let threads = pool.current_num_threads();
    pool.install(|| run_in_pool(args, &job, time_limit, threads, began))
}

fn run_in_pool(
    args: &TuneArgs,
    job: &Job,
    time_limit: Option<Duration>,
    threads: usize,
    began: Instant,
) -> CliResult<()> {
    let base = search_base(job).map_err(on_command_line)?;
    let hash = job_hash(job, &base);
    let engine = Engine::open(&job.backend).map_err(on_command_line)?;
    engine.check(&base).map_err(on_command_line)?;
    // Checked before the search (a dry run), so a failure costs no search time.
    let fmu_out = match &args.write_fmu {
        Some(p) => Some(FmuTarget::prepare(p, &engine, &base).map_err(on_command_line)?),
        None => None,
    };
    let training =
        SimObjective::new(job, &engine, &base, &job.training).map_err(on_command_line)?;
    let opts = RunOptions {
        dir: args.out.clone(),
        resume: args.resume,
        fresh: args.fresh,
        time_limit,
        progress: !args.json,
        checkpoint_interval: Duration::from_secs(1),
        reopen_finished: args.write_fmu.is_some(),
        kill_after: None,
    };
    let (space, outcome) = tune_with(job, &training, &opts).map_err(on_command_line)?;
    let tuned = space.apply(&base, &outcome.best_u);
    let validation =
        SimObjective::new(job, &engine, &base, &job.validation).map_err(on_command_line)?;
    let report = Report {
        job,
        job_hash: &hash,
        space: &space,
        base: &base,
        outcome: &outcome,
        training: comparison(&training, &base, &tuned),
        validation: comparison(&validation, &base, &tuned),
        command: command_line(),
        threads,
        wall_time: began.elapsed().as_secs_f64(),
    };
    let out = &args.out;
    let json = report.json();
    let text = serde_json::to_string_pretty(&json).map_err(|e| CliError::Runtime(e.into()))?;
    write(&out.join("report.json"), &text)?;
    write(&out.join("report.md"), &report.markdown())?;
    write(&out.join("tuned.toml"), &report.tuned_toml())?;
    report::convergence_png(
        &out.join("convergence.png"),
        &outcome,
        &format!(
            "quadform tune {} ({} evaluations)",
            hash, outcome.evaluations
        ),
    )
    .map_err(|e| CliError::Runtime(e.into()))?;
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
        target.write(&tuned, &origin).map_err(on_command_line)?;
        if !args.json {
            println!("tuned QuadFormation FMU: {}", target.path.display());
        }
    }
    if args.json {
        println!("{text}");
    } else {
        let v = &report.validation;
        let t = &report.training;
        println!(
            "job {hash}: {} after {} evaluations in {:.1} s ({} threads)",
            match outcome.status {
                SearchStatus::Finished => "finished",
                _ => "stopped by the time limit (--resume continues)",
            },
            outcome.evaluations,
            report.wall_time,
            threads
        );
        println!(
            "training cost   {:.4} -> {:.4}   (PID = {:.4})",
            t.before.eval.cost, t.after.eval.cost, t.pid.eval.cost
        );
        println!(
            "validation cost {:.4} -> {:.4}   (PID = {:.4}, held-out seeds {})",
            v.before.eval.cost,
            v.after.eval.cost,
            v.pid.eval.cost,
            report::seeds_text(&v.set.seeds)
        );
        println!("reports in {}", out.display());
    }
    Ok(())
}
