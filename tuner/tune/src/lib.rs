//! The tuner (SPEC §11): searches the fuzzy controller's gain bounds, normalisation ranges
//! and input MF centers (or, for the fair comparison, the PID gains) to minimise the
//! baseline-normalised cost over the training scenarios and seeds.
//!
//! - [`job`]: the job and its settings; [`job_file`]: its TOML file, defaults and validation.
//! - [`space`]: the free-set vocabulary and normalised points ↔ scenarios; [`form`]: the
//!   ordering-free reparameterisation of one channel.
//! - [`objective`]: run sets, normalisation, penalties; [`figures`]: per-run figures (rmse,
//!   iae, ise, itae) shared by both backends; [`fmu_backend`]: the `fmu:PATH` backend.
//! - [`search`]: the search loop (argmin particle swarm + Nelder–Mead, budget, time limit);
//!   [`checkpoint`]: its checkpoint file and resume rules; [`observe`]: what watches it, the
//!   JSONL [`trace`] and the [`progress`] bar.
//! - [`identity`]: the job hash and crate versions.
//! - [`report`]: JSON and Markdown reports, convergence plot, the tuned preset patch.
//! - [`write_fmu`]: a QuadFormation.fmu with the tuned start values.
//! - [`error`]: what can fail, typed.

mod book;
pub mod checkpoint;
pub mod error;
pub mod figures;
pub mod fmu_backend;
pub mod form;
pub mod identity;
pub mod job;
pub mod job_file;
pub mod objective;
pub mod observe;
mod phases;
pub mod progress;
pub mod report;
pub mod search;
pub mod space;
pub mod trace;
pub mod write_fmu;

use quadform_model::Scenario;

pub use checkpoint::SearchStatus;
pub use error::TuneError;
pub use identity::{crate_versions, job_hash};
pub use job::Job;
pub use objective::{Evaluation, Objective};
pub use search::{Outcome, RunOptions, SearchPlan};
pub use space::Space;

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
        search::PointCost {
            cost: e.cost,
            detail,
        }
    };
    let search = search::Search {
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
    let outcome = search::optimize(&search, &plan, opts)?;
    Ok((space, outcome))
}
