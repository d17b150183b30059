//! Sensitivity analysis (design §12): one-at-a-time sweeps, Morris elementary effects, Sobol
//! indices (first order, total and second order, with a convergence check) and Borgonovo's
//! moment-independent δ from given data, with bootstrap confidence half-widths. Factors have
//! distributions ([`factor`]) and, on the model, drive MF parameters or any numeric scenario
//! key ([`job`] documents the job keys).
//!
//! The flow is independent of what is evaluated and of the method:
//! 1. a TOML [`Job`] is parsed and checked ([`Job::from_toml`]; [`JobRequest`] picks a file, a
//!    built-in function or the built-in model job and overrides its method, size and seed);
//! 2. [`plan()`] turns it into a [`Plan`]: the design rows (factor values), seed and job hash,
//!    stored as JSON ([`Plan::save`]);
//! 3. the rows are evaluated by the plan's [`Evaluator`] (a [`TestFunction`] or the formation
//!    [`ModelEvaluator`], see [`model`]) or any closure `Fn(&[f64]) -> Vec<f64>` (factor
//!    values → one value per named output), in memory ([`Evaluator::evaluate`], [`evaluate`])
//!    or as shards ([`Evaluator::eval_shard`], [`eval_shard`]: shard k of N takes the rows i
//!    with i mod N = k − 1, writes JSONL, resumes, and any job array or Dask cluster can run
//!    the shards), reporting to a [`Progress`] observer;
//! 4. [`analyze`] (or [`analyze_files`], which merges shard files exactly) gives an
//!    [`Analysis`], written with [`write_reports`] (report.json, report.md, the method's plot,
//!    each written whole or not at all; [`lock_dir`] keeps other processes out of the output
//!    directory). [`analyze_with`] analyses a plan's random sample with a given-data method
//!    (δ on a finished Sobol design's A and B rows).
//!
//! Each method is one file of [`methods`] implementing [`SensitivityMethod`] (job keys,
//! design, analysis, report), registered once in `methods/mod.rs`.
//!
//! Everything is deterministic given the seed: designs come from a seeded Owen-scrambled Sobol
//! sequence or a ChaCha8 stream, evaluation results are ordered by row index, and each bootstrap
//! resample has its own ChaCha8 stream, so results are bit-identical on any thread count and
//! whether or not the evaluation was sharded.

pub mod analysis;
mod error;
pub mod evaluate;
pub mod factor;
pub mod functions;
pub mod job;
pub mod methods;
pub mod model;
pub mod plan;
pub mod progress;
pub mod report;
pub mod request;
pub mod shard;
pub mod stats;
pub mod target;

pub use analysis::{analyze, analyze_scalar, analyze_with};
pub use error::{Result, SensitivityError};
pub use evaluate::{evaluate, Evaluator};
pub use factor::{Distribution, Factor};
pub use functions::TestFunction;
pub use job::{Job, Resolved};
pub use methods::delta::{Delta, DeltaIndices};
pub use methods::morris::{Morris, MorrisIndices};
pub use methods::oat::{Oat, OatSweep};
pub use methods::sobol::{Sobol, SobolConvergence, SobolIndices};
pub use methods::{Analysis, Design, Method, SensitivityMethod};
pub use model::{
    MfInput, ModelEvaluator, ModelFactor, ModelParameter, ModelTarget, DIVERGED_RMSE, MEAN_OUTPUT,
};
pub use plan::{plan, Plan, PLAN_FORMAT};
pub use progress::{Progress, Silent};
pub use report::{describe_plan, lock_dir, write_job, write_reports};
pub use request::{JobRequest, JobSource};
pub use shard::{
    analyze_files, analyze_files_with, eval_shard, merge_shards, read_shard, Shard, ShardFile,
    ShardRun,
};
pub use stats::Bootstrap;
pub use target::Target;
