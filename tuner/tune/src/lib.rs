//! The tuner (design §11): searches the fuzzy controller's gain bounds, normalisation ranges,
//! input and output MF centers and rule consequents (or, for the fair comparison, the PID gains) to minimise the
//! baseline-normalised cost over the training scenarios and seeds.
//!
//! - [`job`]: the job and its settings; [`job_file`]: its TOML file, defaults and validation.
//! - [`space`]: the free-set vocabulary ([`param`]: the gain quantities) and normalised points ↔ scenarios; [`form`]: the
//!   ordering-free reparameterisation of one channel; [`structure`]: output MF centers and
//!   rule consequents as free dimensions.
//! - [`constraint`]: requirements on per-run figures and the feasibility-first merit.
//! - [`uncertainty`]: sampled plants and the robust cost (mean, worst case, CVaR).
//! - [`front`]: a job with `objectives`: the NSGA-II search, its checkpoint, the picked point.
//! - [`pareto`]: NSGA-II as an argmin solver, dominance, fronts and the hypervolume.
//! - [`objective`]: run sets, normalisation, penalties; [`figures`]: per-run figures (rmse,
//!   iae, ise, itae) shared by both backends; [`fmu_backend`]: the `fmu:PATH` backend.
//! - [`batch`]: the seam where the search hands batches of candidates to an evaluator (rayon
//!   here); [`remote`]: an external batch runner (a Dask cluster) and its tasks' side.
//! - [`search`]: the search loop (argmin particle swarm + Nelder–Mead, budget, time limit);
//!   [`checkpoint`]: its checkpoint file and resume rules; [`observe`]: what watches it, the
//!   JSONL [`trace`] and the [`progress`] bar.
//! - [`run`]: a whole tuning run (its directories' locks, baselines, search, validation,
//!   reports, tuned FMU) and the search of a job on any objective.
//! - [`foreign`]: a job with an `[fmu]` table: any Co-Simulation FMU tuned over its variables.
//! - [`identity`]: the job hash and crate versions.
//! - [`report`]: JSON and Markdown reports, convergence plot, the tuned preset patch.
//! - [`write_fmu`]: a QuadFormation.fmu with the tuned start values.
//! - [`error`]: what can fail, typed.

pub mod batch;
mod book;
pub mod checkpoint;
pub mod constraint;
pub mod error;
pub mod figures;
pub mod fmu_backend;
pub mod foreign;
pub mod form;
pub mod front;
pub mod identity;
pub mod job;
pub mod job_file;
mod job_wording;
pub mod objective;
pub mod observe;
pub mod param;
pub mod pareto;
mod phases;
pub mod progress;
pub mod remote;
pub mod report;
pub mod run;
pub mod search;
pub mod space;
pub mod structure;
pub mod trace;
pub mod uncertainty;
pub mod write_fmu;

pub use checkpoint::SearchStatus;
pub use error::TuneError;
pub use identity::{crate_versions, job_hash};
pub use job::Job;
pub use objective::{Evaluation, Objective};
pub use run::{search_base, tune, tune_with, Feasibility, Notice, TuneRequest, TuneSummary};
pub use search::{recorded, Outcome, RunOptions, SearchPlan};
pub use space::Space;
