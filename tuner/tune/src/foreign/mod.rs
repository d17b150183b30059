//! Tuning any Co-Simulation FMU (a job file with an `[fmu]` table): the search of the
//! QuadFormation jobs — particle swarm and Nelder–Mead on the normalised box, the checkpoint and
//! exact resume, the time limit, the JSONL trace — over FMU variables named by the job, with a
//! cost made of named figures of FMU variables (integrals over the run, or final values).
//!
//! - [`job`]: the job form, its defaults and its checks (its sub-tables read in `job_tables.rs`).
//! - [`model`]: the FMU with the job's names resolved, and one run of a case.
//! - [`run`]: a whole run (lock, search, reports: `report.json`, `report.md`, `tuned.toml`,
//!   `convergence.png`).
//!
//! The cost of a candidate: per case Σᵢ wᵢ·Fᵢ over the job's figures, then the mean (or max)
//! over the cases; a failed run costs the job's penalty.

pub mod job;
mod job_tables;
pub mod model;
pub mod run;

use rayon::prelude::*;
use serde::Serialize;
use sha2::{Digest, Sha256};

pub use job::{is_foreign, ForeignJob};
pub use model::ForeignFmu;
pub use run::{tune_foreign, ForeignSummary};

use crate::checkpoint::CHECKPOINT_VERSION;
use crate::identity::crate_versions;
use crate::job::Aggregation;

/// One case of a candidate: its figures (job order) and cost, or why its run failed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseOutcome {
    pub case: String,
    /// Figure values, job order (empty when the run failed).
    pub figures: Vec<f64>,
    /// Σ wᵢ·Fᵢ, or the penalty when the run failed.
    pub cost: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// A candidate measured on every case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Assessment {
    /// The searched variables' values (job order).
    pub params: Vec<f64>,
    pub cases: Vec<CaseOutcome>,
    /// Mean (or max) of the case costs.
    pub cost: f64,
    pub failures: usize,
}

/// The searched variables at normalised point `u` ∈ [0, 1]ⁿ: lower + u·(upper − lower).
pub fn natural(job: &ForeignJob, u: &[f64]) -> Vec<f64> {
    job.params
        .iter()
        .zip(u)
        .map(|(p, &u)| p.bounds[0] + u.clamp(0.0, 1.0) * (p.bounds[1] - p.bounds[0]))
        .collect()
}

/// Where the search starts: the FMU's start values of the searched variables, normalised and
/// clamped into the box (the box's middle for a variable without one).
pub fn start_point(job: &ForeignJob, fmu: &ForeignFmu) -> Vec<f64> {
    job.params
        .iter()
        .zip(&fmu.starts)
        .map(|(p, s)| match s {
            Some(x) if x.is_finite() => {
                ((x - p.bounds[0]) / (p.bounds[1] - p.bounds[0])).clamp(0.0, 1.0)
            }
            _ => 0.5,
        })
        .collect()
}

/// Runs every case of `job` with the searched variables at `params` (cases in parallel,
/// collected in job order: the result does not depend on the thread count).
pub fn assess(job: &ForeignJob, fmu: &ForeignFmu, params: &[f64]) -> Assessment {
    assess_cases(job, fmu, params, 0, &job.cases)
}

/// The same on the job's held-out validation cases (`None`: the job has none).
pub fn assess_validation(job: &ForeignJob, fmu: &ForeignFmu, params: &[f64]) -> Option<Assessment> {
    (!job.validation.is_empty())
        .then(|| assess_cases(job, fmu, params, job.cases.len(), &job.validation))
}

/// Runs `cases`, the FMU's cases from `offset` on.
fn assess_cases(
    job: &ForeignJob,
    fmu: &ForeignFmu,
    params: &[f64],
    offset: usize,
    cases: &[job::Case],
) -> Assessment {
    let cases: Vec<CaseOutcome> = (0..cases.len())
        .into_par_iter()
        .map(|c| {
            let case = cases[c].name.clone();
            match fmu.run(offset + c, params) {
                Ok(r) => {
                    let cost = job
                        .figures
                        .iter()
                        .zip(&r.values)
                        .map(|(g, v)| g.weight * v)
                        .sum::<f64>();
                    let cost = if cost.is_finite() { cost } else { job.penalty };
                    CaseOutcome {
                        case,
                        figures: r.values,
                        cost,
                        error: None,
                    }
                }
                Err(e) => CaseOutcome {
                    case,
                    figures: Vec::new(),
                    cost: job.penalty,
                    error: Some(e),
                },
            }
        })
        .collect();
    let failures = cases.iter().filter(|c| c.error.is_some()).count();
    let costs = cases.iter().map(|c| c.cost);
    let cost = match job.aggregate {
        Aggregation::Mean => costs.sum::<f64>() / cases.len() as f64,
        Aggregation::Max => costs.fold(f64::NEG_INFINITY, f64::max),
    };
    Assessment {
        params: params.to_vec(),
        cases,
        cost,
        failures,
    }
}

/// The job's identity: SHA-256 (first 16 hex digits) of the job, the FMU file's SHA-256, the
/// crate versions and the checkpoint format. The time limit, thread count and output paths are
/// not part of it.
pub fn foreign_job_hash(job: &ForeignJob) -> String {
    let mut v = match serde_json::to_value(job) {
        Ok(v) => v,
        Err(e) => unreachable!("a job always serialises: {e}"),
    };
    if let Some(o) = v.as_object_mut() {
        o.insert("kind".into(), "foreign-fmu".into());
        o.insert("versions".into(), serde_json::json!(crate_versions()));
        o.insert(
            "checkpoint_format".into(),
            serde_json::json!(CHECKPOINT_VERSION),
        );
        // Unreadable: opening the FMU fails right after, with the reason.
        let content = std::fs::read(&job.fmu)
            .map(|b| format!("{:x}", Sha256::digest(&b)))
            .unwrap_or_default();
        o.insert("fmu_sha256".into(), content.into());
    }
    let digest = Sha256::digest(v.to_string().as_bytes());
    digest.iter().take(8).map(|b| format!("{b:02x}")).collect()
}
