//! The TOML job format of a sensitivity analysis.
//!
//! ```toml
//! method = "sobol"          # "oat" | "morris" | "sobol"
//! samples = 1024            # sobol: Saltelli base size N (evaluations N (D + 2)), [2, 65536]
//! seed = 1                  # design and bootstrap seed (default 1)
//! bootstrap = 1000          # morris/sobol: bootstrap resamples for the confidence half-widths
//! confidence = 0.95         # morris/sobol: confidence level of the half-widths, (0, 1)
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
//! Morris jobs take `trajectories` (r, default 10) and `levels` (p, even, default 4); one-at-a-time
//! jobs take `levels` (points per factor, default 5) and `nominal` (the point swept around,
//! default the range centers). A setting that does not apply to the method is an error, as is
//! any unknown key. The quadcopter model is the other target, `[target.model]` ([`ModelTarget`]).

use std::collections::HashSet;
use std::path::Path;

use quadform_model::error::{check_range, ConfigError};
use quadform_model::Channel;
use serde::{Deserialize, Serialize};

use super::functions::TestFunction;
use super::{Factor, Method, Result, SensitivityError};

/// Largest Saltelli base size: the Sobol sequence used has 2^16 points.
pub const MAX_SOBOL_SAMPLES: usize = 1 << 16;
/// Largest number of factors of a Sobol job: the sequence has 256 dimensions, the design uses 2 D.
pub const MAX_SOBOL_FACTORS: usize = 128;

/// A sensitivity job as written in TOML. Optional settings get their defaults in [`Job::resolve`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Job {
    /// The method: `oat`, `morris` or `sobol`.
    pub method: Method,
    /// Sobol only: Saltelli base size N (the CLI's `--samples`); default 1024, range [2, 65536].
    /// Powers of two keep the scrambled Sobol points balanced.
    pub samples: Option<usize>,
    /// Seed of the design (Sobol scramble, Morris trajectories) and of the bootstrap; default 1.
    pub seed: Option<u64>,
    /// Morris only: number of trajectories r; default 10, at least 2.
    pub trajectories: Option<usize>,
    /// Morris: grid levels p (even, ≥ 2; default 4). One-at-a-time: points per factor (≥ 2;
    /// default 5).
    pub levels: Option<usize>,
    /// One-at-a-time only: the point swept around, one value per factor; default the centers.
    pub nominal: Option<Vec<f64>>,
    /// Morris and Sobol: bootstrap resamples; default 1000, range [2, 100000].
    pub bootstrap: Option<usize>,
    /// Morris and Sobol: confidence level of the bootstrap half-widths; default 0.95, in (0, 1).
    pub confidence: Option<f64>,
    /// The factors with their ranges; default (and only allowed count) for a built-in function:
    /// its own factors.
    #[serde(default)]
    pub factors: Vec<Factor>,
    /// Names of the outputs the target returns per row; default `["y"]` for a built-in function.
    #[serde(default)]
    pub outputs: Vec<String>,
    /// What is evaluated.
    pub target: Target,
}

/// What a job evaluates at each design row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Target {
    /// A built-in test function: `[target] function = "ishigami"`.
    Function(TestFunction),
    /// The quadcopter formation: `[target.model]`. Parsed and checked here; evaluating it is the
    /// caller's closure (the CLI builds the scenario patch from these specs).
    Model(ModelTarget),
}

/// The model side of a job: which model parameters each factor drives. Extension point: the
/// lead engineer maps these specs onto a scenario patch; nothing here evaluates the model.
///
/// ```toml
/// [target.model]
/// preset = "paper"
/// [[target.model.factors]]
/// factor = "shift_xy"          # a name in the job's [[factors]]
/// parameter = "center_shift"   # see ModelParameter
/// channels = ["x", "y"]        # the channel group it applies to
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelTarget {
    /// The preset the factors perturb (SPEC §13); default `paper`.
    #[serde(default = "default_preset")]
    pub preset: String,
    /// Scenario name or file; default: the caller's choice (the three disturbance cases).
    #[serde(default)]
    pub scenario: Option<String>,
    /// One spec per (factor, parameter, channel group); every job factor drives at least one.
    pub factors: Vec<ModelFactor>,
}

fn default_preset() -> String {
    "paper".to_string()
}

/// A model parameter driven by a job factor, over a group of channels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFactor {
    /// The job factor whose value sets the parameter.
    pub factor: String,
    /// Which parameter.
    pub parameter: ModelParameter,
    /// The channel group the parameter is set on (non-empty, no repeats).
    pub channels: Vec<Channel>,
}

/// Model parameters open to sensitivity study (SPEC §3.1 MF shape; optionally §3 gain bounds).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelParameter {
    /// Input-MF center shift s (inner centers move by s·gap_min/2).
    CenterShift,
    /// Input-MF width scale w (half-base = w × gap).
    WidthScale,
    /// Input-MF overlap ratio o ∈ (0, 1] (1 = triangles).
    OverlapRatio,
    /// Fuzzy gain bounds.
    KpMin,
    KpMax,
    KdMin,
    KdMax,
    AlphaMin,
    AlphaMax,
}

/// Method-specific design settings, resolved with defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "lowercase")]
pub enum Design {
    /// One-at-a-time sweeps: `levels` points per factor around `nominal`.
    Oat { levels: usize, nominal: Vec<f64> },
    /// Morris: `trajectories` r on a grid of `levels` p.
    Morris { trajectories: usize, levels: usize },
    /// Sobol/Saltelli: base size `samples` N.
    Sobol { samples: usize },
}

impl Design {
    /// The method of this design.
    pub fn method(&self) -> Method {
        match self {
            Design::Oat { .. } => Method::Oat,
            Design::Morris { .. } => Method::Morris,
            Design::Sobol { .. } => Method::Sobol,
        }
    }
}

/// Bootstrap settings of the confidence half-widths.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bootstrap {
    /// Number of resamples.
    pub resamples: usize,
    /// Confidence level in (0, 1).
    pub confidence: f64,
}

/// A job with every default filled in and every setting checked: what a plan is made from.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    pub design: Design,
    pub seed: u64,
    pub bootstrap: Bootstrap,
    pub factors: Vec<Factor>,
    pub outputs: Vec<String>,
    pub target: Target,
}

impl Job {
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

    /// Fills in defaults and checks every setting; errors name the field.
    pub fn resolve(&self) -> Result<Resolved> {
        let not_for = |field: &str, value: String| {
            ConfigError::new(
                field,
                value,
                format!("does not apply to method = \"{}\"", self.method.name()),
            )
        };
        let (factors, outputs) = self.resolve_space()?;
        let d = factors.len();
        let design = match self.method {
            Method::Sobol => {
                if let Some(v) = self.trajectories {
                    return Err(not_for("trajectories", v.to_string()).into());
                }
                if let Some(v) = self.levels {
                    return Err(not_for("levels", v.to_string()).into());
                }
                if let Some(v) = &self.nominal {
                    return Err(not_for("nominal", format!("{v:?}")).into());
                }
                let samples = self.samples.unwrap_or(1024);
                if !(2..=MAX_SOBOL_SAMPLES).contains(&samples) {
                    return Err(ConfigError::new(
                        "samples",
                        samples,
                        format!("must be in [2, {MAX_SOBOL_SAMPLES}]"),
                    )
                    .into());
                }
                if d > MAX_SOBOL_FACTORS {
                    return Err(ConfigError::new(
                        "factors",
                        format!("{d} factors"),
                        format!("a Sobol job takes at most {MAX_SOBOL_FACTORS} factors"),
                    )
                    .into());
                }
                Design::Sobol { samples }
            }
            Method::Morris => {
                if let Some(v) = self.samples {
                    return Err(not_for("samples", v.to_string()).into());
                }
                if let Some(v) = &self.nominal {
                    return Err(not_for("nominal", format!("{v:?}")).into());
                }
                let trajectories = self.trajectories.unwrap_or(10);
                if !(2..=1_000_000).contains(&trajectories) {
                    return Err(ConfigError::new(
                        "trajectories",
                        trajectories,
                        "must be in [2, 1000000]",
                    )
                    .into());
                }
                let levels = self.levels.unwrap_or(4);
                if levels < 2 || levels % 2 != 0 || levels > 1000 {
                    return Err(ConfigError::new(
                        "levels",
                        levels,
                        "must be an even number in [2, 1000]",
                    )
                    .into());
                }
                Design::Morris {
                    trajectories,
                    levels,
                }
            }
            Method::Oat => {
                if let Some(v) = self.samples {
                    return Err(not_for("samples", v.to_string()).into());
                }
                if let Some(v) = self.trajectories {
                    return Err(not_for("trajectories", v.to_string()).into());
                }
                if let Some(v) = self.bootstrap {
                    return Err(not_for("bootstrap", v.to_string()).into());
                }
                if let Some(v) = self.confidence {
                    return Err(not_for("confidence", v.to_string()).into());
                }
                let levels = self.levels.unwrap_or(5);
                if !(2..=100_000).contains(&levels) {
                    return Err(ConfigError::new("levels", levels, "must be in [2, 100000]").into());
                }
                let nominal = match &self.nominal {
                    None => factors.iter().map(|f| f.value(0.5)).collect(),
                    Some(v) => {
                        if v.len() != d {
                            return Err(ConfigError::new(
                                "nominal",
                                format!("{} values", v.len()),
                                format!("must have one value per factor ({d})"),
                            )
                            .into());
                        }
                        for (i, (x, f)) in v.iter().zip(&factors).enumerate() {
                            check_range(&format!("nominal[{i}]"), *x, f.lo, f.hi, "")?;
                        }
                        v.clone()
                    }
                };
                Design::Oat { levels, nominal }
            }
        };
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
            factors,
            outputs,
            target: self.target.clone(),
        })
    }

    /// The factors and outputs, defaulted from a built-in function and checked.
    fn resolve_space(&self) -> Result<(Vec<Factor>, Vec<String>)> {
        let (factors, outputs) = match &self.target {
            Target::Function(tf) => {
                let factors = if self.factors.is_empty() {
                    tf.factors()
                } else {
                    self.factors.clone()
                };
                if factors.len() != tf.dimension() {
                    return Err(ConfigError::new(
                        "factors",
                        format!("{} factors", factors.len()),
                        format!("function `{}` takes {}", tf.name(), tf.dimension()),
                    )
                    .into());
                }
                let outputs = if self.outputs.is_empty() {
                    tf.outputs()
                } else {
                    self.outputs.clone()
                };
                if outputs.len() != 1 {
                    return Err(ConfigError::new(
                        "outputs",
                        format!("{outputs:?}"),
                        format!("function `{}` has one output", tf.name()),
                    )
                    .into());
                }
                (factors, outputs)
            }
            Target::Model(model) => {
                model.check(&self.factors)?;
                (self.factors.clone(), self.outputs.clone())
            }
        };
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

impl ModelTarget {
    /// Checks the specs against the job factors: every spec names a job factor, every job
    /// factor is used, channel groups are non-empty without repeats.
    fn check(&self, factors: &[Factor]) -> Result<(), ConfigError> {
        if self.preset.trim().is_empty() {
            return Err(ConfigError::new(
                "target.model.preset",
                "\"\"",
                "must name a preset",
            ));
        }
        for (i, spec) in self.factors.iter().enumerate() {
            let field = format!("target.model.factors[{i}]");
            if !factors.iter().any(|f| f.name == spec.factor) {
                return Err(ConfigError::new(
                    format!("{field}.factor"),
                    &spec.factor,
                    "must name one of the job's [[factors]]",
                ));
            }
            let mut seen = HashSet::new();
            if spec.channels.is_empty() || !spec.channels.iter().all(|c| seen.insert(*c)) {
                return Err(ConfigError::new(
                    format!("{field}.channels"),
                    format!("{:?}", spec.channels),
                    "must list at least one channel, each once",
                ));
            }
        }
        for (i, f) in factors.iter().enumerate() {
            if !self.factors.iter().any(|s| s.factor == f.name) {
                return Err(ConfigError::new(
                    format!("factors[{i}].name"),
                    &f.name,
                    "is driven by no [[target.model.factors]] entry",
                ));
            }
        }
        Ok(())
    }
}
