//! `quadform sensitivity` (design §12): flags become a job request, plan path or shard; the
//! sensitivity library plans, evaluates, analyses and writes the reports.
//!
//! Exit codes: 2 for a bad job, plan or shard file (the message names the field, row or file),
//! 1 for failures while running (writing files, a model row that fails).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::Instant;

use anyhow::anyhow;
use indicatif::{ProgressBar, ProgressStyle};
use quadform_model::Named;
use quadform_sensitivity::{
    analyze, analyze_files_with, lock_dir, plan, write_job, write_reports, Evaluator, Job,
    JobRequest, JobSource, Method, Plan, Progress, SensitivityError, Shard, DIVERGED_RMSE,
};

use crate::cli::exit::{CliError, CliResult};
use crate::cli::{SensitivityArgs, SensitivityCommand, SensitivityJobArgs};

pub fn run(args: &SensitivityArgs) -> CliResult<()> {
    match &args.command {
        None => run_job(args),
        Some(SensitivityCommand::Plan { job, out }) => plan_command(job, out),
        Some(SensitivityCommand::Eval { plan, shard, out }) => eval_command(plan, shard, out),
        Some(SensitivityCommand::Analyze {
            plan,
            out,
            json,
            method,
            shards,
        }) => analyze_command(plan, out.as_deref(), *json, shards, *method),
    }
}

/// The exit-code class of a sensitivity error: the user's input (2) or a failure while running (1).
fn cli_error(e: SensitivityError) -> CliError {
    match e {
        SensitivityError::Config(c) => CliError::Config(c),
        SensitivityError::Io { ref source, .. }
            if source.kind() != std::io::ErrorKind::NotFound =>
        {
            CliError::Runtime(anyhow!("{e}"))
        }
        SensitivityError::OutputCount { .. }
        | SensitivityError::Outputs(_)
        | SensitivityError::NonFinite { .. }
        | SensitivityError::InvalidRows { .. }
        | SensitivityError::Plot { .. } => CliError::Runtime(anyhow!("{e}")),
        other => CliError::usage(other.to_string()),
    }
}

/// The job of a command line: the file, a built-in function's job, or the built-in model job;
/// then `--method`, `--samples` (the method's design size) and `--seed`. Checked.
pub fn job_from_args(a: &SensitivityJobArgs) -> CliResult<Job> {
    let source = match (&a.job_file, a.function) {
        (Some(path), _) => JobSource::File(path.clone()),
        (None, Some(f)) => JobSource::Function(f),
        (None, None) => JobSource::Builtin,
    };
    let request = JobRequest {
        source,
        method: a.method,
        design_size: a.samples,
        seed: a.seed,
    };
    request.job().map_err(cli_error)
}

/// A progress bar over the rows, for the model only (a built-in function takes no time) and
/// not when `quiet`; indicatif hides it off a terminal.
struct Bar {
    simulations: Option<usize>,
    bar: OnceLock<ProgressBar>,
}

impl Bar {
    fn new(evaluator: &Evaluator, quiet: bool) -> Bar {
        Bar {
            simulations: evaluator.simulations_per_row().filter(|_| !quiet),
            bar: OnceLock::new(),
        }
    }
}

impl Progress for Bar {
    fn start(&self, rows: usize, done: usize) {
        let Some(runs) = self.simulations else {
            return;
        };
        let bar = ProgressBar::new(rows as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {bar:30} {pos}/{len} rows ({msg}) eta {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.set_message(format!("{runs} simulations each"));
        bar.set_position(done as u64);
        let _ = self.bar.set(bar);
    }

    fn row_done(&self) {
        if let Some(bar) = self.bar.get() {
            bar.inc(1);
        }
    }

    fn finish(&self) {
        if let Some(bar) = self.bar.get() {
            bar.finish_and_clear();
        }
    }
}

/// Diverged runs are reported on stderr (they count as a large finite RMSE).
fn warn_diverged(evaluator: &Evaluator) {
    let diverged = evaluator.diverged_runs();
    if diverged > 0 {
        eprintln!(
            "warning: {diverged} simulations diverged; each counts as a formation RMSE of {DIVERGED_RMSE} m"
        );
    }
}

fn paths(written: &[PathBuf]) -> String {
    written
        .iter()
        .map(|p| p.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// `quadform sensitivity [JOB.toml]`: plan, evaluate, analyse and report in one process.
fn run_job(args: &SensitivityArgs) -> CliResult<()> {
    let job = job_from_args(&args.job)?;
    let plan = plan(&job).map_err(cli_error)?;
    // One process per output directory, for the whole run.
    let _lock = lock_dir(&args.out).map_err(cli_error)?;
    let [job_path, _] = write_job(&args.out, &job, &plan).map_err(cli_error)?;
    let start = Instant::now();
    let evaluator = Evaluator::new(&plan).map_err(cli_error)?;
    let outputs = evaluator
        .evaluate(&plan, &Bar::new(&evaluator, args.json))
        .map_err(cli_error)?;
    warn_diverged(&evaluator);
    let elapsed = start.elapsed().as_secs_f64();
    let analysis = analyze(&plan, &outputs).map_err(cli_error)?;
    let written = write_reports(&args.out, &plan, &analysis).map_err(cli_error)?;
    if args.json {
        crate::outln!("{}", analysis.to_json_string())?;
    } else {
        crate::out!("{}", analysis.to_markdown())?;
        crate::outln!(
            "{} evaluations in {elapsed:.1} s. Wrote {} and {}.",
            plan.rows.len(),
            job_path.display(),
            paths(&written)
        )?;
    }
    Ok(())
}

/// `quadform sensitivity plan`: writes the plan file.
fn plan_command(job: &SensitivityJobArgs, out: &Path) -> CliResult<()> {
    let job = job_from_args(job)?;
    let plan = plan(&job).map_err(cli_error)?;
    plan.save(out).map_err(cli_error)?;
    crate::outln!(
        "{} rows ({} of {} factors, seed {}), job {}: wrote {}",
        plan.rows.len(),
        plan.method().name(),
        plan.factors.len(),
        plan.seed,
        plan.job_hash,
        out.display()
    )?;
    Ok(())
}

/// `quadform sensitivity eval`: evaluates (or resumes) one shard.
fn eval_command(plan_path: &Path, shard: &str, out: &Path) -> CliResult<()> {
    let plan = Plan::load(plan_path).map_err(cli_error)?;
    let shard: Shard = shard.parse()?;
    let evaluator = Evaluator::new(&plan).map_err(cli_error)?;
    let start = Instant::now();
    let run = evaluator
        .eval_shard(&plan, shard, out, &Bar::new(&evaluator, false))
        .map_err(cli_error)?;
    warn_diverged(&evaluator);
    crate::outln!(
        "shard {}: {} rows, {} already in {}, {} evaluated in {:.1} s",
        run.shard,
        run.rows,
        run.skipped,
        out.display(),
        run.evaluated,
        start.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// `quadform sensitivity analyze`: merges the shards and reports, with the plan's method or
/// `method` (a given-data method on the plan's random sample).
fn analyze_command(
    plan_path: &Path,
    out: Option<&Path>,
    json: bool,
    shards: &[PathBuf],
    method: Option<Method>,
) -> CliResult<()> {
    let plan = Plan::load(plan_path).map_err(cli_error)?;
    let analysis = analyze_files_with(&plan, shards, method).map_err(cli_error)?;
    let written = match out {
        Some(dir) => {
            let _lock = lock_dir(dir).map_err(cli_error)?;
            write_reports(dir, &plan, &analysis).map_err(cli_error)?
        }
        None => Vec::new(),
    };
    if json {
        crate::outln!("{}", analysis.to_json_string())?;
    } else {
        crate::out!("{}", analysis.to_markdown())?;
        if !written.is_empty() {
            crate::outln!("Wrote {}.", paths(&written))?;
        }
    }
    Ok(())
}
