//! The paper study (design §9): {nominal, noise, wind} × {PID, fuzzy PID}, run over seeds,
//! aggregated into the paper's tables, with traces and plots.
//!
//! - [`grid`]: the runs and their parallel, deterministic execution (CSV traces on the way);
//! - [`report`]: aggregates over seeds, the published values beside ours, JSON and Markdown;
//! - [`figures`]: the study's plots; [`published`]: the paper's numbers;
//! - [`levels`]: realistic or paper-level noise; [`calibrate`]: how the paper levels were found.

pub mod calibrate;
pub mod figures;
pub mod grid;
pub mod levels;
pub mod published;
pub mod report;

use std::path::PathBuf;

use quadform_model::{Named, Preset};
use serde_json::Value;

use crate::error::{Error, Result};
pub use levels::Levels;

/// What a study runs and where it writes.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    pub preset: Preset,
    /// Seeds S..S+N−1 of the noisy cases: N.
    pub seeds: u64,
    /// The first seed S.
    pub seed: u64,
    pub levels: Levels,
    /// Simulated time per run, s.
    pub duration: f64,
    /// Directory of report.md, report.json, traces/ and the plots.
    pub out: PathBuf,
    /// No progress bar.
    pub quiet: bool,
}

/// A finished study: the report as JSON and as Markdown (both also written to `out`).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyReport {
    pub json: Value,
    pub markdown: String,
}

/// Takes the output directory for this process (design §14), removing what killed runs left.
pub fn lock(dir: &std::path::Path) -> Result<quadform_output::DirLock> {
    quadform_output::DirLock::acquire(dir).map_err(|e| match e {
        quadform_output::LockError::Busy(_) => Error::Input(e.to_string()),
        quadform_output::LockError::Io(..) => Error::Runtime(e.to_string()),
    })
}

/// Time between trace rows and plot samples, s.
const OUTPUT_INTERVAL: f64 = 0.01;

/// Runs the study and writes its traces, then its report, then its plots.
pub fn run(opts: &StudyOptions) -> Result<StudyReport> {
    let mut base = opts.preset.scenario()?;
    base.duration = opts.duration;
    base.validate()?;
    let _lock = lock(&opts.out)?;
    let seeds: Vec<u64> = (0..opts.seeds).map(|i| opts.seed + i).collect();
    let specs = grid::grid(&base, &seeds, opts.levels.noise_scales())?;
    let traces_dir = opts.out.join("traces");
    std::fs::create_dir_all(&traces_dir).map_err(|e| Error::io("creating", &traces_dir, e))?;
    let every = crate::trace::interval_steps(OUTPUT_INTERVAL, base.sim.dt).ok_or_else(|| {
        Error::Input(format!(
            "sim.dt = {} s does not divide the study's output interval {OUTPUT_INTERVAL} s",
            base.sim.dt
        ))
    })?;
    let results = grid::run_all(&specs, every, Some(&traces_dir), opts.quiet)?;
    let aggs = report::aggregate(&results, opts.seeds > 1)?;
    let (preset, levels) = (opts.preset, opts.levels.name());
    let json = report::json_report(&aggs, opts.seeds, opts.seed, preset, levels);
    let markdown = report::markdown(&aggs, opts.seeds, opts.seed, preset, levels);
    let write = |file: &str, text: &str| -> Result<()> {
        let p = opts.out.join(file);
        quadform_output::write(&p, text).map_err(|e| Error::io("writing", &p, e))
    };
    let text = serde_json::to_string_pretty(&json).map_err(|e| Error::Runtime(e.to_string()))?;
    write("report.json", &text)?;
    write("report.md", &markdown)?;
    for scen in grid::SCENARIOS.map(|k| k.name()) {
        let label = match scen {
            "nominal" => "Nominal",
            "noise" => "External noise",
            _ => "Noise and wind",
        };
        figures::scenario_figures(&opts.out, &results, scen, label)?;
    }
    Ok(StudyReport { json, markdown })
}
