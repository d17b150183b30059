//! The tuner (SPEC §11): searches the fuzzy controller's gain bounds, normalisation ranges
//! and input MF centers (or, for the fair comparison, the PID gains) to minimise the
//! baseline-normalised cost over the training scenarios and seeds.
//!
//! - [`job`]: the job and its settings; [`job_file`]: its TOML file, defaults and validation.
//! - [`space`]: the free-set vocabulary and normalised points ↔ scenarios, with the ordering
//!   constraints removed by reparameterisation; [`form`]: that form for one channel.
//! - [`objective`]: run sets, per-run figures (rmse, iae, ise, itae), normalisation, penalties.
//! - [`fmu_backend`]: the `fmu:PATH` backend (runs through a QuadFormation.fmu).
//! - [`driver`]: argmin particle swarm + Nelder–Mead, parallel evaluation, checkpoint/resume.
//! - [`report`]: JSON and Markdown reports, convergence plot, the tuned preset patch.
//! - [`write_fmu`]: `--write-fmu`, a QuadFormation.fmu with the tuned start values.

pub mod driver;
pub mod fmu_backend;
pub mod form;
pub mod job;
pub mod job_file;
pub mod objective;
pub mod report;
pub mod space;
pub mod write_fmu;

use quadform_model::{ConfigError, Scenario};
use sha2::{Digest, Sha256};

pub use driver::{Outcome, RunOptions, Status};
pub use job::Job;
pub use objective::{Evaluation, Objective};
pub use space::Space;

/// A failure of the tuner.
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// A bad job value (names the field).
    #[error("invalid tuning job: {0}")]
    Config(#[from] ConfigError),
    /// Bad usage: a refused resume, an unavailable backend.
    #[error("{0}")]
    Usage(String),
    /// Anything that failed while running (I/O, the baseline).
    #[error("{0}")]
    Runtime(String),
}

impl TuneError {
    pub fn usage(m: impl Into<String>) -> Self {
        TuneError::Usage(m.into())
    }
}

/// Versions of the crates that decide a result, read from the workspace's Cargo.lock at build
/// time (name, version).
pub fn crate_versions() -> Vec<(String, String)> {
    const LOCK: &str = include_str!("../../../Cargo.lock");
    const WANTED: [&str; 7] = [
        "quadform-model",
        "quadform-tuner",
        "argmin",
        "argmin-math",
        "rayon",
        "rand_chacha",
        "clarabel",
    ];
    let mut out = Vec::new();
    let mut name: Option<&str> = None;
    for line in LOCK.lines() {
        if let Some(n) = line
            .strip_prefix("name = \"")
            .and_then(|s| s.strip_suffix('"'))
        {
            name = Some(n);
        } else if let Some(v) = line
            .strip_prefix("version = \"")
            .and_then(|s| s.strip_suffix('"'))
        {
            if let Some(n) = name.take() {
                if WANTED.contains(&n) && !out.iter().any(|(m, _): &(String, String)| m == n) {
                    out.push((n.to_string(), v.to_string()));
                }
            }
        }
    }
    out.sort();
    out
}

/// The job's identity: SHA-256 (first 16 hex digits) of the job with its base patch replaced
/// by the full base scenario, the crate versions, the checkpoint format and, for the `fmu:`
/// backend, the SHA-256 of the FMU file (a rebuilt FMU is another job). The time limit, thread
/// count and output paths are not part of it: they do not change the result.
pub fn job_hash(job: &Job, base: &Scenario) -> String {
    let mut v = match serde_json::to_value(job) {
        Ok(v) => v,
        Err(e) => unreachable!("a job always serialises: {e}"),
    };
    if let Some(o) = v.as_object_mut() {
        o.insert("base".into(), serde_json::Value::String(base.to_toml()));
        o.insert("versions".into(), serde_json::json!(crate_versions()));
        o.insert("checkpoint_format".into(), serde_json::json!(1));
        if let job::Backend::Fmu(p) = &job.backend {
            // Unreadable: the backend fails to open right after, with the reason.
            let content = std::fs::read(p)
                .map(|b| format!("{:x}", Sha256::digest(&b)))
                .unwrap_or_default();
            o.insert("fmu_sha256".into(), serde_json::Value::String(content));
        }
    }
    let digest = Sha256::digest(v.to_string().as_bytes());
    digest.iter().take(8).map(|b| format!("{b:02x}")).collect()
}

/// The scenario the search perturbs: the job's base with its controller.
pub fn search_base(job: &Job) -> Result<Scenario, TuneError> {
    let mut base = job.base_scenario()?;
    base.controller = job.controller;
    Ok(base)
}

/// Runs (or resumes) the search of `job` on `objective`: the machinery `quadform tune` uses,
/// with any objective. Returns the space (to map the best point back) and the outcome.
pub fn tune_with(
    job: &Job,
    objective: &dyn Objective,
    opts: &RunOptions,
) -> Result<(Space, Outcome), TuneError> {
    let base = search_base(job)?;
    let space = job.space(&base)?;
    let eval = |u: &[f64]| {
        let cand = space.apply(&base, u);
        let e = objective.evaluate(&cand);
        let mut detail = serde_json::Map::new();
        detail.insert("params".into(), serde_json::json!(space.named(u)));
        if !e.scenarios.is_empty() {
            let m: serde_json::Map<String, serde_json::Value> = e
                .scenarios
                .iter()
                .map(|(k, v)| (k.clone(), serde_json::json!(v)))
                .collect();
            detail.insert("scenarios".into(), serde_json::Value::Object(m));
        }
        detail.insert("failures".into(), e.failures.into());
        driver::Evaluated {
            cost: e.cost,
            detail,
        }
    };
    let search = driver::Search {
        dim: space.dim(),
        start: space.start(),
        eval: &eval,
        penalty: job.cost.penalty,
    };
    let plan = driver::Plan {
        solver: job.solver.clone(),
        max_evals: job.max_evals,
        seed: job.seed,
        job_hash: job_hash(job, &base),
    };
    let outcome = driver::optimize(&search, &plan, opts)?;
    Ok((space, outcome))
}
