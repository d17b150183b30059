//! The TOML job format of a sensitivity analysis (design §18).
//!
//! ```toml
//! method = "sobol"          # "oat" | "morris" | "sobol" | "delta"
//! samples = 1024            # sobol: Saltelli base size N (evaluations N (D + 2)), [2, 65536]
//! second_order = true       # sobol: also S2 (evaluations N (2D + 2)); default false
//! convergence = true        # sobol: also the indices at N/4 and N/2 (needs N >= 8)
//! seed = 1                  # design and bootstrap seed (default 1)
//! bootstrap = 1000          # morris/sobol/delta: bootstrap resamples of the half-widths
//! confidence = 0.95         # morris/sobol/delta: confidence level of the half-widths, (0, 1)
//! outputs = ["y"]           # names of the model outputs (one or several metrics)
//!
//! [target]                  # what is evaluated: a built-in function ...
//! function = "ishigami"
//!
//! [[factors]]               # optional for a built-in function (its standard ranges)
//! name = "x1"
//! lo = -3.141592653589793
//! hi = 3.141592653589793
//! ```
//!
//! The design keys (`samples`, `trajectories`, `levels`, `nominal`, `second_order`,
//! `convergence`, `bootstrap`, `confidence`) belong to the methods: each method's file says
//! which it reads, their defaults and ranges (Morris `trajectories` and `levels`,
//! one-at-a-time `levels` and `nominal`, Sobol `samples`, `second_order` and `convergence`,
//! delta `samples`). A key that does not apply to the method is an error, as is any unknown
//! key. `convergence`, like the bootstrap, is an analysis setting: it changes neither the rows
//! nor the job hash. A design whose rows and outputs would hold more than [`MAX_VALUES`]
//! (2^26) numbers is refused, naming its size key and the range that fits.
//!
//! # Factors and their distributions
//!
//! Each `[[factors]]` entry has a `name` and a `distribution` (default `uniform`); designs are
//! drawn in the unit cube and mapped through the distribution's inverse CDF
//! ([`crate::factor`]):
//!
//! ```toml
//! [[factors]]                 # uniform on [lo, hi] (as every earlier job)
//! name = "shift_att"
//! lo = -1.0
//! hi = 1.0
//! [[factors]]                 # normal; optional lo and/or hi truncate it
//! name = "mass"
//! distribution = "normal"
//! mean = 0.468
//! sd = 0.05
//! [[factors]]                 # lognormal: ln x ~ normal(log_mean, log_sd); optional lo, hi
//! name = "drag"
//! distribution = "lognormal"
//! log_mean = -1.386
//! log_sd = 0.2
//! [[factors]]                 # triangular on [lo, hi], peak at mode
//! name = "wind"
//! distribution = "triangular"
//! lo = 0.0
//! mode = 2.0
//! hi = 8.0
//! [[factors]]                 # equally likely values, strictly increasing
//! name = "period"
//! distribution = "discrete"
//! values = [0.001, 0.002, 0.004]
//! ```
//!
//! Morris and one-at-a-time put levels at both ends of every factor, so they refuse an
//! unbounded factor (a normal or lognormal left open); Sobol and delta sample and take any.
//!
//! # The model target: factors over scenario keys
//!
//! With `[target.model]` ([`ModelTarget`]) every factor drives one or more scenario fields, one
//! `[[target.model.factors]]` entry each: an MF parameter or gain bound over a channel group
//! (`parameter`, `channels`, `inputs`), or any numeric scenario key by its dotted path (`key`;
//! array elements as `a.b[1]`):
//!
//! ```toml
//! method = "sobol"
//! samples = 256
//! [target.model]
//! scenarios = ["nominal", "wind"]
//! [[target.model.factors]]
//! factor = "mass"
//! key = "plant.m"
//! [[target.model.factors]]
//! factor = "wind"
//! key = "disturbance.wind.w20"
//! [[target.model.factors]]
//! factor = "period"
//! key = "ctrl.period"
//! [[target.model.factors]]
//! factor = "shift_att"
//! parameter = "center_shift"
//! channels = ["roll", "pitch", "yaw"]
//! ```
//!
//! A row's keys and parameters are one patch over the preset and `target.model.set`,
//! validated once ([`quadform_model::Scenario::with_settings`]). When the plan is made each
//! factor is tried alone ([`crate::model::ModelEvaluator::resolve_factors`]): a uniform or
//! triangular factor on a key must be valid at both ends and a discrete one at every value; a
//! normal or lognormal on a bounded key is truncated to the key's valid range (found by
//! bisection where the design's extreme value is invalid; `plant.m` becomes [0.001, 1.2151] kg,
//! the upper end the heaviest vehicle the motors lift), and the plan stores the factor so
//! truncated. Keys of the time grid (`sim.dt`, `ctrl.period`) and integer keys
//! (`formation.vehicles`) take discrete factors only. Keys the target sets itself (`seed`,
//! `duration`, `disturbance.kind`), keys of `target.model.set` and keys another factor drives
//! are refused, as is a non-numeric key; every error names the factor, key and value. Then every
//! design row is checked as before.
//!
//! [`ModelTarget`]: crate::model::ModelTarget

use std::collections::HashSet;
use std::path::Path;

use quadform_model::{ConfigError, Named};
use serde::{Deserialize, Serialize};

use crate::error::{Result, SensitivityError};
use crate::factor::Factor;
use crate::functions::TestFunction;
use crate::methods::{Design, Key, Keys, Method};
use crate::stats::Bootstrap;
use crate::target::Target;

/// The most numbers a plan may hold: rows × (factors + outputs) ≤ 2^26, 512 MiB as f64. The
/// design rows, the outputs of every row and the analysis's columns are all in memory at once
/// (with the per-row vectors and the plan's JSON text about twice that), so a design above
/// this is refused when the job is read, naming its size key and the range that fits.
pub const MAX_VALUES: u64 = 1 << 26;

/// A sensitivity job as written in TOML. Optional settings get their defaults in
/// [`Job::resolve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Job {
    /// The method: `oat`, `morris` or `sobol`.
    pub method: Method,
    /// Sobol: Saltelli base size N; default 1024, range [2, 65536].
    pub samples: Option<usize>,
    /// Seed of the design (Sobol scramble, Morris trajectories) and of the bootstrap; default 1.
    pub seed: Option<u64>,
    /// Morris: number of trajectories r; default 10, at least 2.
    pub trajectories: Option<usize>,
    /// Morris: grid levels p (even, ≥ 2; default 4). One-at-a-time: points per factor (≥ 2;
    /// default 5).
    pub levels: Option<usize>,
    /// One-at-a-time: the point swept around, one value per factor; default the centers.
    pub nominal: Option<Vec<f64>>,
    /// Morris and Sobol: bootstrap resamples; default 1000, range [2, 100000].
    pub bootstrap: Option<usize>,
    /// Morris and Sobol: confidence level of the bootstrap half-widths; default 0.95, in (0, 1).
    pub confidence: Option<f64>,
    /// Sobol: also second-order indices S2 (a design of N (2D + 2) rows); default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_order: Option<bool>,
    /// Sobol: also the analysis at N/4 and N/2 from the same design, flagging indices that
    /// still move (not hashed: the rows and outputs are the same); default false.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub convergence: Option<bool>,
    /// The factors with their ranges; default (and only allowed count) for a built-in function:
    /// its own factors.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub factors: Vec<Factor>,
    /// Names of the outputs the target returns per row; default `["y"]` for a built-in
    /// function, `rmse.mean` and `rmse.<case>` per case for the model.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub outputs: Vec<String>,
    /// What is evaluated.
    pub target: Target,
}

/// A job with every default filled in and every setting checked: what a plan is made from.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub design: Design,
    pub seed: u64,
    pub bootstrap: Bootstrap,
    /// Analyse the first quarter and half of the design too (`convergence`).
    pub convergence: bool,
    pub factors: Vec<Factor>,
    pub outputs: Vec<String>,
    pub target: Target,
}

impl Job {
    /// The job of a built-in function with its own factors and output, every setting default.
    pub fn function(method: Method, function: TestFunction) -> Job {
        Job {
            method,
            samples: None,
            seed: None,
            trajectories: None,
            levels: None,
            nominal: None,
            bootstrap: None,
            confidence: None,
            second_order: None,
            convergence: None,
            factors: Vec::new(),
            outputs: Vec::new(),
            target: Target::Function(function),
        }
    }

    /// Parses and checks a job from TOML text. Errors name the offending key.
    pub fn from_toml(text: &str) -> Result<Job> {
        let job: Job = toml::from_str(text).map_err(|e| SensitivityError::Toml(e.to_string()))?;
        job.resolve()?;
        Ok(job)
    }

    /// Reads and checks a job file.
    pub fn load(path: &Path) -> Result<Job> {
        let text = std::fs::read_to_string(path).map_err(|e| SensitivityError::io(path, e))?;
        Job::from_toml(&text).map_err(|e| match e {
            SensitivityError::Toml(m) => SensitivityError::format(path, m),
            other => other,
        })
    }

    /// The job as TOML (what `job.toml` of a run holds; [`Job::from_toml`] reads it back).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| SensitivityError::Toml(e.to_string()))
    }

    /// The design keys as written.
    pub fn keys(&self) -> Keys<'_> {
        Keys {
            samples: self.samples,
            trajectories: self.trajectories,
            levels: self.levels,
            nominal: self.nominal.as_deref(),
            bootstrap: self.bootstrap,
            confidence: self.confidence,
            second_order: self.second_order,
            convergence: self.convergence,
        }
    }

    /// Sets the design size of the job's method: the key [`Method::size_key`] names (Sobol
    /// `samples`, Morris `trajectories`, one-at-a-time `levels`).
    pub fn set_design_size(&mut self, size: usize) {
        match self.method.size_key() {
            Key::Samples => self.samples = Some(size),
            Key::Trajectories => self.trajectories = Some(size),
            Key::Levels => self.levels = Some(size),
            Key::Bootstrap => self.bootstrap = Some(size),
            // Not counts: no method names one as its size.
            Key::Nominal | Key::Confidence | Key::SecondOrder | Key::Convergence => {}
        }
    }

    /// Fills in defaults and checks every setting; errors name the field.
    pub fn resolve(&self) -> Result<Resolved> {
        let (factors, outputs) = self.resolve_space()?;
        let design = Design::from_keys(self.method, &self.keys(), &factors)?;
        check_memory(&design, factors.len(), outputs.len())?;
        let resamples = self.bootstrap.unwrap_or(1000);
        if !(2..=100_000).contains(&resamples) {
            return Err(ConfigError::new("bootstrap", resamples, "must be in [2, 100000]").into());
        }
        let confidence = self.confidence.unwrap_or(0.95);
        if !(confidence.is_finite() && confidence > 0.0 && confidence < 1.0) {
            return Err(ConfigError::new("confidence", confidence, "must be in (0, 1)").into());
        }
        Ok(Resolved {
            design,
            seed: self.seed.unwrap_or(1),
            bootstrap: Bootstrap {
                resamples,
                confidence,
            },
            convergence: self.convergence.unwrap_or(false),
            factors,
            outputs,
            target: self.target.clone(),
        })
    }

    /// The factors and outputs, defaulted from the target and checked.
    fn resolve_space(&self) -> Result<(Vec<Factor>, Vec<String>)> {
        let (factors, outputs) = self.target.space(&self.factors, &self.outputs)?;
        if factors.is_empty() {
            return Err(ConfigError::new("factors", "[]", "must list at least one factor").into());
        }
        let mut names = HashSet::new();
        for (i, f) in factors.iter().enumerate() {
            f.check(&format!("factors[{i}]"))?;
            if !names.insert(f.name.as_str()) {
                return Err(ConfigError::new(
                    format!("factors[{i}].name"),
                    &f.name,
                    "must be unique",
                )
                .into());
            }
        }
        if outputs.is_empty() {
            return Err(ConfigError::new("outputs", "[]", "must name at least one output").into());
        }
        let mut names = HashSet::new();
        for (i, o) in outputs.iter().enumerate() {
            if o.trim().is_empty() || !names.insert(o.as_str()) {
                return Err(ConfigError::new(
                    format!("outputs[{i}]"),
                    o,
                    "must be a non-empty, unique name",
                )
                .into());
            }
        }
        Ok((factors, outputs))
    }
}

/// Refuses a design whose rows and outputs hold more than [`MAX_VALUES`] numbers, naming the
/// method's size key, its value and the range that fits with these factors and outputs. Rows
/// are proportional to the size, so the largest size that fits follows from one row count.
fn check_memory(design: &Design, factors: usize, outputs: usize) -> Result<()> {
    let size = design.size();
    let rows = design.row_count(factors) as u128;
    let width = (factors + outputs) as u128;
    if rows * width <= u128::from(MAX_VALUES) {
        return Ok(());
    }
    let rows_per_size = rows / size.max(1) as u128;
    let fits = u128::from(MAX_VALUES) / width / rows_per_size.max(1);
    let (min, max) = design.size_range();
    let key = design.method().size_key().name();
    let allowed = if fits < min as u128 {
        format!(
            "no {} design of {factors} factors and {outputs} outputs fits the limit: use fewer \
             factors or outputs",
            design.method().name()
        )
    } else {
        format!(
            "must be in [{min}, {}] with {factors} factors and {outputs} outputs",
            fits.min(max as u128)
        )
    };
    Err(ConfigError::new(
        key,
        size,
        format!(
            "the design would hold {rows} rows x ({factors} factors + {outputs} outputs) = {} \
             numbers, above the limit of 2^26 = {MAX_VALUES} (512 MiB as f64); {allowed}",
            rows * width
        ),
    )
    .into())
}
