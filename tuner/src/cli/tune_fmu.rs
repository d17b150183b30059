//! `quadform tune` with a job file holding an `[fmu]` table: any Co-Simulation FMU tuned over
//! the variables the job names ([`quadform_tune::foreign`]); the flags that apply to such a job
//! (`--max-evals`, `--seed`, `--time-limit`, `--resume`, `--fresh`, `--out`, `--json`,
//! `--threads`, `--print-job`), the others refused.

use std::time::{Duration, Instant};

use anyhow::Context;

use crate::cli::exit::{CliError, CliResult};
use crate::cli::tune::{command_line, note, on_command_line};
use crate::cli::TuneArgs;
use quadform_tune::error::{Refusal, TuneError};
use quadform_tune::foreign::{is_foreign, tune_foreign, ForeignJob};
use quadform_tune::{RunOptions, TuneRequest};

/// The job file's table when it is a foreign-FMU job (it has an `[fmu]` table).
pub fn foreign_table(args: &TuneArgs) -> CliResult<Option<toml::Table>> {
    let Some(p) = &args.job else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(p)
        .with_context(|| format!("reading {}", p.display()))
        .map_err(|e| CliError::usage(format!("{e:#}")))?;
    Ok(toml::from_str::<toml::Table>(&text).ok().filter(is_foreign))
}

/// Reads the foreign-FMU job and applies `--max-evals` and `--seed`.
fn load(args: &TuneArgs, mut table: toml::Table) -> CliResult<ForeignJob> {
    let file = args.job.as_deref().unwrap_or(std::path::Path::new("job"));
    if args.controller.is_some() {
        return Err(CliError::usage(
            "--controller: a job with an [fmu] table tunes the FMU's own variables, not a \
             quadform controller; leave --controller out",
        ));
    }
    if let Some(cmd) = &args.evaluator {
        return Err(CliError::usage(format!(
            "--evaluator {cmd}: a job with an [fmu] table is evaluated in this process (its \
             runs need the FMU file here); leave --evaluator out"
        )));
    }
    if let Some(p) = &args.write_fmu {
        return Err(CliError::usage(format!(
            "--write-fmu {}: a job with an [fmu] table tunes a foreign FMU, which the tuner does \
             not repackage; the tuned values are written to tuned.toml in --out (set them as the \
             FMU's start values)",
            p.display()
        )));
    }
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
    ForeignJob::from_table(table).map_err(|e| match e.field.as_str() {
        "max_evals" if args.max_evals.is_some() => {
            CliError::usage(format!("--max-evals {}: {}", e.value, e.allowed))
        }
        "seed" if args.seed.is_some() => {
            CliError::usage(format!("--seed {}: {}", e.value, e.allowed))
        }
        _ => CliError::usage(format!("{}: invalid tuning job: {e}", file.display())),
    })
}

/// `quadform tune --job FILE` for a foreign-FMU job.
pub fn run(args: &TuneArgs, table: toml::Table, began: Instant) -> CliResult<()> {
    let job = load(args, table)?;
    if args.print_job {
        crate::out!("{}", job.to_toml())?;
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
    let request = TuneRequest {
        options: RunOptions {
            dir: args.out.clone(),
            resume: args.resume,
            fresh: args.fresh,
            time_limit,
            progress: !args.json,
            checkpoint_interval: Duration::from_secs(1),
            reopen_finished: false,
            kill_after: None,
            evaluator: None,
        },
        write_fmu: None,
        command: command_line(),
        threads,
        began,
        notify: note,
        pick: args.pick.clone(),
    };
    let done = pool
        .install(|| tune_foreign(&job, &request))
        .map_err(|e| match e {
            TuneError::Refused(r @ Refusal::Finished { .. }) => {
                CliError::usage(format!("{r}; pass --fresh to run it again"))
            }
            e => on_command_line(e, &args.out),
        })?;
    if args.json {
        crate::outln!("{}", done.report_json)?;
        return Ok(());
    }
    super::tune::job_line(
        &done.job_hash,
        done.status,
        done.evaluations,
        done.wall_time,
        threads,
    )?;
    crate::outln!(
        "cost over {} cases {:.6} -> {:.6}",
        done.best.cases.len(),
        done.start.cost,
        done.best.cost
    )?;
    if let Some((b, a)) = &done.validation {
        crate::outln!(
            "validation cost over {} held-out cases {:.6} -> {:.6}",
            a.cases.len(),
            b.cost,
            a.cost
        )?;
    }
    let values: Vec<String> = done
        .names
        .iter()
        .zip(&done.best.params)
        .map(|(n, v)| format!("{n} = {v:.6}"))
        .collect();
    crate::outln!("tuned: {}", values.join(", "))?;
    crate::outln!("reports in {}", args.out.display())?;
    Ok(())
}
