//! Sensitivity analysis (SPEC §12): one-at-a-time sweeps, Morris elementary effects and Sobol
//! indices with bootstrap confidence half-widths.
//!
//! The flow is independent of what is evaluated:
//! 1. a TOML [`Job`] is parsed and checked ([`Job::from_toml`]);
//! 2. [`plan`] turns it into a [`Plan`]: the design rows (factor values), seed and job hash,
//!    stored as JSON ([`Plan::save`]);
//! 3. the rows are evaluated by a closure `Fn(&[f64]) -> Vec<f64>` (factor values → one value
//!    per named output: [`builtin_evaluator`] for a test function, [`ModelEvaluator::eval`] for
//!    the quadcopter formation, see [`model`]), in memory ([`evaluate`]) or as shards
//!    ([`eval_shard`]: shard k of N takes the rows i with i mod N = k − 1, writes JSONL,
//!    resumes, and any job array or Dask cluster can run the shards);
//! 4. [`analyze`] (or [`analyze_files`], which merges shard files exactly) gives an [`Analysis`],
//!    written as JSON ([`Analysis::to_json`]) or a Markdown table ([`Analysis::to_markdown`]).
//!
//! Everything is deterministic given the seed: designs come from a seeded Owen-scrambled Sobol
//! sequence or a ChaCha8 stream, evaluation results are ordered by row index, and each bootstrap
//! resample has its own ChaCha8 stream, so results are bit-identical on any thread count and
//! whether or not the evaluation was sharded.

mod error;
pub mod functions;
pub mod job;
pub mod model;
pub mod morris;
pub mod oat;
mod report;
pub mod shard;
pub mod sobol;
pub mod stats;

use std::path::Path;

use quadform_model::ConfigError;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

pub use error::{Result, SensitivityError};
pub use functions::TestFunction;
pub use job::{
    Bootstrap, Design, Job, MfInput, ModelFactor, ModelParameter, ModelTarget, Target, MEAN_OUTPUT,
};
pub use model::{ModelEvaluator, DIVERGED_RMSE};
pub use morris::MorrisIndices;
pub use oat::OatSweep;
pub use shard::{analyze_files, eval_shard, merge_shards, read_shard, Shard, ShardFile, ShardRun};
pub use sobol::SobolIndices;

/// Version of the plan file format; a plan of another version is refused.
pub const PLAN_FORMAT: u32 = 1;

/// An uncertain input with its range; designs are drawn in the unit cube and mapped linearly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// Name, unique within a job (used in reports).
    pub name: String,
    /// Lower end of the range, in the factor's own unit.
    pub lo: f64,
    /// Upper end of the range (> lo).
    pub hi: f64,
}

impl Factor {
    /// The factor value at unit-cube coordinate `u` ∈ [0, 1]: lo + u (hi − lo).
    pub fn value(&self, u: f64) -> f64 {
        self.lo + u * (self.hi - self.lo)
    }

    /// Checks name and range; `field` is the factor's key, e.g. `factors[2]`.
    pub fn check(&self, field: &str) -> Result<(), ConfigError> {
        if self.name.trim().is_empty() {
            return Err(ConfigError::new(
                format!("{field}.name"),
                "\"\"",
                "must be a non-empty name",
            ));
        }
        if !self.lo.is_finite() {
            return Err(ConfigError::new(
                format!("{field}.lo"),
                self.lo,
                "must be finite",
            ));
        }
        if !(self.hi.is_finite() && self.hi > self.lo) {
            return Err(ConfigError::new(
                format!("{field}.hi"),
                self.hi,
                format!("must be finite and > lo = {}", self.lo),
            ));
        }
        Ok(())
    }
}

/// The sensitivity method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// One-at-a-time sweeps around a nominal point.
    Oat,
    /// Morris elementary effects (screening).
    Morris,
    /// Sobol first-order and total indices from a Saltelli design.
    Sobol,
}

impl Method {
    /// The method's name as written in jobs and reports.
    pub fn name(self) -> &'static str {
        match self {
            Method::Oat => "oat",
            Method::Morris => "morris",
            Method::Sobol => "sobol",
        }
    }
}

/// A design ready to evaluate: every row is one model evaluation (factor values in factor
/// order). Stored as JSON; `method` and the method's sizes sit at the top level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Plan file format version ([`PLAN_FORMAT`]).
    pub format: u32,
    /// Method and its sizes (`"method": "sobol", "samples": N`, …).
    #[serde(flatten)]
    pub design: Design,
    /// The factors, in row order.
    pub factors: Vec<Factor>,
    /// Output names, in the order the evaluating closure returns them.
    pub outputs: Vec<String>,
    /// Seed of the design and of the bootstrap.
    pub seed: u64,
    /// Bootstrap settings for the analysis.
    pub bootstrap: Bootstrap,
    /// What is evaluated (a built-in function or the model specs).
    pub target: Target,
    /// SHA-256 (hex) of everything that fixes the rows and their outputs (format, design, seed,
    /// factors, outputs, target; not the bootstrap). Shard files carry it to be matched.
    pub job_hash: String,
    /// The design rows: factor values, one vector of length `factors.len()` per evaluation.
    pub rows: Vec<Vec<f64>>,
}

impl Plan {
    /// The method.
    pub fn method(&self) -> Method {
        self.design.method()
    }

    /// Number of evaluations (rows).
    pub fn evaluations(&self) -> usize {
        self.rows.len()
    }

    /// The job hash computed from this plan's settings.
    pub fn compute_hash(&self) -> String {
        job_hash(
            &self.design,
            self.seed,
            &self.factors,
            &self.outputs,
            &self.target,
        )
    }

    /// Checks that the plan is consistent: format, hash, row count and row lengths.
    pub fn check(&self) -> Result<()> {
        if self.format != PLAN_FORMAT {
            return Err(SensitivityError::Plan(format!(
                "format {} (this build reads {PLAN_FORMAT})",
                self.format
            )));
        }
        let hash = self.compute_hash();
        if hash != self.job_hash {
            return Err(SensitivityError::Plan(format!(
                "job_hash {} does not match the plan's settings (which hash to {hash}); the plan was edited",
                self.job_hash
            )));
        }
        let d = self.factors.len();
        let expected = match &self.design {
            Design::Oat { levels, .. } => d * levels,
            Design::Morris { trajectories, .. } => trajectories * (d + 1),
            Design::Sobol { samples } => samples * (d + 2),
        };
        if self.rows.len() != expected {
            return Err(SensitivityError::Plan(format!(
                "{} rows, the design has {expected}",
                self.rows.len()
            )));
        }
        if let Some((i, r)) = self.rows.iter().enumerate().find(|(_, r)| r.len() != d) {
            return Err(SensitivityError::Plan(format!(
                "row {i} has {} values, there are {d} factors",
                r.len()
            )));
        }
        Ok(())
    }

    /// The plan as JSON: settings pretty-printed, then one design row per line (floats in
    /// shortest round-trip form, read back bit-identical).
    pub fn to_json(&self) -> String {
        let head = Plan {
            format: self.format,
            design: self.design.clone(),
            factors: self.factors.clone(),
            outputs: self.outputs.clone(),
            seed: self.seed,
            bootstrap: self.bootstrap,
            target: self.target.clone(),
            job_hash: self.job_hash.clone(),
            rows: Vec::new(),
        };
        let head = serde_json::to_string_pretty(&head).unwrap_or_default();
        let Some(cut) = head.rfind("\"rows\": []") else {
            return head;
        };
        let mut text = head[..cut].to_string();
        text.push_str("\"rows\": [");
        for (i, row) in self.rows.iter().enumerate() {
            text.push_str(if i == 0 { "\n    " } else { ",\n    " });
            text.push_str(&serde_json::to_string(row).unwrap_or_default());
        }
        text.push_str(if self.rows.is_empty() {
            "]\n}"
        } else {
            "\n  ]\n}"
        });
        text
    }

    /// Parses and checks a plan from JSON text.
    pub fn from_json(text: &str) -> Result<Plan> {
        let plan: Plan =
            serde_json::from_str(text).map_err(|e| SensitivityError::Plan(e.to_string()))?;
        plan.check()?;
        Ok(plan)
    }

    /// Writes the plan as JSON.
    pub fn save(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_json() + "\n").map_err(|e| SensitivityError::io(path, e))
    }

    /// Reads and checks a plan file.
    pub fn load(path: &Path) -> Result<Plan> {
        let text = std::fs::read_to_string(path).map_err(|e| SensitivityError::io(path, e))?;
        Plan::from_json(&text).map_err(|e| match e {
            SensitivityError::Plan(m) => SensitivityError::format(path, m),
            other => other,
        })
    }
}

/// SHA-256 (hex) of the settings that fix the rows and outputs.
fn job_hash(
    design: &Design,
    seed: u64,
    factors: &[Factor],
    outputs: &[String],
    target: &Target,
) -> String {
    #[derive(Serialize)]
    struct Hashed<'a> {
        format: u32,
        design: &'a Design,
        seed: u64,
        factors: &'a [Factor],
        outputs: &'a [String],
        target: &'a Target,
    }
    let text = serde_json::to_string(&Hashed {
        format: PLAN_FORMAT,
        design,
        seed,
        factors,
        outputs,
        target,
    })
    .unwrap_or_default();
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Makes the design of a job: the rows to evaluate, with seed and job hash. For the model
/// target every row is checked to give a valid scenario first ([`model`]; the error names the
/// row and key).
pub fn plan(job: &Job) -> Result<Plan> {
    let r = job.resolve()?;
    let rows = match &r.design {
        Design::Oat { levels, nominal } => oat::design(&r.factors, *levels, nominal),
        Design::Morris {
            trajectories,
            levels,
        } => morris::design(&r.factors, *trajectories, *levels, r.seed),
        Design::Sobol { samples } => sobol::design(&r.factors, *samples, r.seed),
    };
    if let Target::Model(m) = &r.target {
        model::check_plan_rows(m, &r.factors, &r.outputs, &rows)?;
    }
    let job_hash = job_hash(&r.design, r.seed, &r.factors, &r.outputs, &r.target);
    Ok(Plan {
        format: PLAN_FORMAT,
        design: r.design,
        factors: r.factors,
        outputs: r.outputs,
        seed: r.seed,
        bootstrap: r.bootstrap,
        target: r.target,
        job_hash,
        rows,
    })
}

/// The evaluator of a built-in function target (`None` for the model target: use
/// [`ModelEvaluator`]).
pub fn builtin_evaluator(plan: &Plan) -> Option<impl Fn(&[f64]) -> Vec<f64> + Sync + Send> {
    match plan.target {
        Target::Function(tf) => Some(move |x: &[f64]| vec![tf.eval(x)]),
        Target::Model(_) => None,
    }
}

/// Evaluates every row of the plan in parallel (rayon); the result is ordered by row index, so
/// it does not depend on the thread count. Errors if a row returns the wrong number of outputs.
pub fn evaluate<F>(plan: &Plan, f: F) -> Result<Vec<Vec<f64>>>
where
    F: Fn(&[f64]) -> Vec<f64> + Sync,
{
    let outputs: Vec<Vec<f64>> = plan.rows.par_iter().map(|row| f(row)).collect();
    if let Some((row, y)) = outputs
        .iter()
        .enumerate()
        .find(|(_, y)| y.len() != plan.outputs.len())
    {
        return Err(SensitivityError::OutputCount {
            row,
            got: y.len(),
            expected: plan.outputs.len(),
        });
    }
    Ok(outputs)
}

/// The analysis of one plan: one result per output, in the plan's output order.
#[derive(Debug, Clone, PartialEq)]
pub enum Analysis {
    /// One-at-a-time sweeps.
    Oat(Vec<OatSweep>),
    /// Morris μ, μ*, σ and μ* half-widths.
    Morris(Vec<MorrisIndices>),
    /// Sobol S1, ST and half-widths.
    Sobol(Vec<SobolIndices>),
}

impl Analysis {
    /// The method.
    pub fn method(&self) -> Method {
        match self {
            Analysis::Oat(_) => Method::Oat,
            Analysis::Morris(_) => Method::Morris,
            Analysis::Sobol(_) => Method::Sobol,
        }
    }

    /// Number of outputs analysed.
    pub fn len(&self) -> usize {
        match self {
            Analysis::Oat(v) => v.len(),
            Analysis::Morris(v) => v.len(),
            Analysis::Sobol(v) => v.len(),
        }
    }

    /// True when no output was analysed (never for an analysis made by [`analyze`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Analyses the outputs of every plan row (`outputs[i]` = the closure's result for row i).
/// Errors when rows or outputs are missing, or a value is not finite (naming the row and output).
pub fn analyze(plan: &Plan, outputs: &[Vec<f64>]) -> Result<Analysis> {
    if outputs.len() != plan.rows.len() {
        return Err(SensitivityError::Outputs(format!(
            "{} rows of outputs for a plan of {} rows",
            outputs.len(),
            plan.rows.len()
        )));
    }
    let m = plan.outputs.len();
    let mut columns = vec![Vec::with_capacity(outputs.len()); m];
    for (row, y) in outputs.iter().enumerate() {
        if y.len() != m {
            return Err(SensitivityError::OutputCount {
                row,
                got: y.len(),
                expected: m,
            });
        }
        for (k, &v) in y.iter().enumerate() {
            if !v.is_finite() {
                return Err(SensitivityError::NonFinite {
                    row,
                    output: plan.outputs[k].clone(),
                    value: v,
                });
            }
            columns[k].push(v);
        }
    }
    Ok(match &plan.design {
        Design::Oat { levels, nominal } => {
            Analysis::Oat(oat::analyze(plan, *levels, nominal, &columns)?)
        }
        Design::Morris { levels, .. } => {
            Analysis::Morris(morris::analyze(plan, *levels, &columns)?)
        }
        Design::Sobol { samples } => Analysis::Sobol(sobol::analyze(plan, *samples, &columns)?),
    })
}

/// [`analyze`] for a plan with one output: `y[i]` is the output of row i.
pub fn analyze_scalar(plan: &Plan, y: &[f64]) -> Result<Analysis> {
    let outputs: Vec<Vec<f64>> = y.iter().map(|&v| vec![v]).collect();
    analyze(plan, &outputs)
}
