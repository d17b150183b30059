//! The files of a run (design §12): job.toml and plan.json before evaluating; report.json,
//! report.md (what was analysed, then the method's tables) and the method's plot after.
//!
//! Every file is written whole or not at all (to a temporary file beside it, renamed into
//! place: a killed run leaves the old file or the new one, never half of one), and a run holds
//! the lock of its output directory ([`lock_dir`]) so that two processes never write one.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use quadform_model::Named;

use crate::error::{Result, SensitivityError};
use crate::job::Job;
use crate::methods::Analysis;
use crate::model::FigureOutput;
use crate::plan::Plan;
use crate::target::Target;

fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| SensitivityError::io(dir, e))
}

fn write(path: &Path, text: &str) -> Result<()> {
    quadform_output::write(path, text).map_err(|e| SensitivityError::io(path, e))
}

/// Takes the output directory `dir` (created if missing) for this process until the lock is
/// dropped, and removes the temporary files killed runs left there. A directory another
/// process holds is refused ([`SensitivityError::Busy`], naming the directory and its lock).
pub fn lock_dir(dir: &Path) -> Result<quadform_output::DirLock> {
    quadform_output::DirLock::acquire(dir).map_err(|e| match e {
        quadform_output::LockError::Busy(_) => SensitivityError::Busy(e.to_string()),
        quadform_output::LockError::Io(path, source) => SensitivityError::io(path, source),
    })
}

/// Writes `job.toml` (the job as run: running it again gives the same plan) and `plan.json`
/// into `dir`, created if missing; returns their paths.
pub fn write_job(dir: &Path, job: &Job, plan: &Plan) -> Result<[PathBuf; 2]> {
    create_dir(dir)?;
    let job_path = dir.join("job.toml");
    write(&job_path, &job.to_toml()?)?;
    let plan_path = dir.join("plan.json");
    plan.save(&plan_path)?;
    Ok([job_path, plan_path])
}

/// Writes report.json, report.md and the method's plot (`<method>.png`) into `dir`, created if
/// missing; returns their paths in that order.
pub fn write_reports(dir: &Path, plan: &Plan, analysis: &Analysis) -> Result<Vec<PathBuf>> {
    create_dir(dir)?;
    let json = dir.join("report.json");
    write(&json, &(analysis.to_json_string() + "\n"))?;
    let method = analysis.method();
    let png = dir.join(format!("{}.png", method.name()));
    analysis
        .plot(&png, plan.target.value_label())
        .map_err(|e| SensitivityError::Plot {
            path: png.clone(),
            message: e.to_string(),
        })?;
    let md = dir.join("report.md");
    let mut text = describe_plan(plan);
    if method != plan.method() {
        // A given-data method on another design's rows: say which rows.
        text = text.replacen(
            &format!("# Sensitivity analysis ({})", plan.method().name()),
            &format!("# Sensitivity analysis ({})", method.name()),
            1,
        );
        let _ = writeln!(
            text,
            "Analysed with `{}` as given data: the plan's random sample (every row of a random \
             design, the A and B rows of a Sobol design), no new evaluations.\n",
            method.name()
        );
    }
    text.push_str(&analysis.to_markdown());
    let _ = writeln!(
        text,
        "![{} plot]({})",
        method.name(),
        png.file_name().and_then(|n| n.to_str()).unwrap_or_default()
    );
    write(&md, &text)?;
    Ok(vec![json, md, png])
}

/// The Markdown head of a report: what was analysed and how.
pub fn describe_plan(plan: &Plan) -> String {
    let mut s = format!("# Sensitivity analysis ({})\n\n", plan.method().name());
    match &plan.target {
        Target::Function(f) => {
            let _ = writeln!(s, "- Target: the built-in function `{}`.", f.name());
        }
        Target::Model(m) => {
            let cases: Vec<&str> = m.scenarios.iter().map(|c| c.name()).collect();
            let _ = writeln!(
                s,
                "- Target: the formation, preset `{}`, cases {}, seeds {:?}, {} s per run \
                 ({} simulations per row); output = formation RMSE (mean of x, y, z; m), \
                 per case (mean over seeds) and `rmse.mean` over the cases.",
                m.preset,
                cases.join(", "),
                m.seeds,
                m.duration,
                m.runs_per_row()
            );
            let figures: Vec<String> = plan
                .outputs
                .iter()
                .filter(|o| FigureOutput::parse(o).is_ok() && !m.default_outputs().contains(o))
                .map(|o| format!("`{o}`"))
                .collect();
            if !figures.is_empty() {
                let _ = writeln!(
                    s,
                    "- Figures of `quadform simulate --json` (mean over the row's runs unless \
                     max/min; `@case` = that case's runs): {}.",
                    figures.join(", ")
                );
            }
            for (k, v) in &m.set {
                let _ = writeln!(s, "- Fixed: `{k} = {v}`.");
            }
        }
    }
    let _ = writeln!(
        s,
        "- Design: {}; {} rows; seed {}; bootstrap {} resamples at {} %; job `{}`.\n",
        plan.design.describe(),
        plan.rows.len(),
        plan.seed,
        plan.bootstrap.resamples,
        plan.bootstrap.confidence * 100.0,
        &plan.job_hash[..plan.job_hash.len().min(16)]
    );
    s.push_str("| factor | range | drives |\n|---|---|---|\n");
    for f in &plan.factors {
        let drives = match &plan.target {
            Target::Function(_) => String::new(),
            Target::Model(m) => m
                .factors
                .iter()
                .filter(|spec| spec.factor == f.name)
                .map(|spec| spec.keys().join(", "))
                .collect::<Vec<_>>()
                .join(", "),
        };
        let _ = writeln!(s, "| {} | {} | {} |", f.name, f.describe(), drives);
    }
    s.push('\n');
    s
}
