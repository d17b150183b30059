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

use quadform_model::Named;
use std::collections::{BTreeMap, HashSet};
use std::path::Path;

use quadform_model::disturbance::DisturbanceKind;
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
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub factors: Vec<Factor>,
    /// Names of the outputs the target returns per row; default `["y"]` for a built-in
    /// function, `rmse.mean` and `rmse.<case>` per case for the model ([`ModelTarget`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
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
    /// The quadcopter formation: `[target.model]`, evaluated by
    /// [`super::model::ModelEvaluator`].
    Model(ModelTarget),
}

/// The model side of a job: which scenario parameters each factor drives, which disturbance
/// cases and seeds every design row runs, and for how long. Evaluated by
/// [`super::model::ModelEvaluator`]; the job's `outputs` name what is reported per row, chosen
/// from `rmse.<case>` (the formation RMSE of that case, mean over seeds) and `rmse.mean` (their
/// mean over the cases); default `rmse.mean` then one `rmse.<case>` per case.
///
/// ```toml
/// [target.model]
/// preset = "paper"                        # the preset the factors perturb (paper | tuned)
/// scenarios = ["nominal", "noise", "wind"] # disturbance cases run for every row
/// seeds = [1, 2]                          # noisy cases run once per seed; nominal once
/// duration = 30.0                         # simulated time per run, s
/// [target.model.set]                      # other scenario keys, the same for every row
/// "ki_law" = "zti"
/// [[target.model.factors]]
/// factor = "shift_xy"                     # a name in the job's [[factors]]
/// parameter = "center_shift"              # see ModelParameter
/// channels = ["x", "y"]                   # the channel group it applies to
/// inputs = ["e", "de"]                    # MF parameters: which inputs (default both)
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelTarget {
    /// The preset the factors perturb (SPEC §13): `paper` (default) or `tuned`.
    #[serde(default = "default_preset")]
    pub preset: String,
    /// Disturbance cases run for every design row (default nominal, noise, wind; unique).
    #[serde(default = "default_cases")]
    pub scenarios: Vec<DisturbanceKind>,
    /// Seeds of the noisy cases (default [1, 2]; unique, non-empty). Every row runs the same
    /// seeds (common random numbers), so output differences come from the factors alone. The
    /// nominal case has no randomness and runs once, with the first seed.
    #[serde(default = "default_seeds")]
    pub seeds: Vec<u64>,
    /// Simulated time per run, s (default 30: the step transient and the gust at 20 s);
    /// range (0, 3600].
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Further scenario keys (dotted, as `quadform simulate --set`) fixed for every row;
    /// `seed`, `duration` and `disturbance.kind` are set from the fields above and may not
    /// appear, nor may a key a factor drives.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub set: BTreeMap<String, toml::Value>,
    /// One spec per (factor, parameter, channel group); every job factor drives at least one.
    pub factors: Vec<ModelFactor>,
}

fn default_preset() -> String {
    "paper".to_string()
}

fn default_cases() -> Vec<DisturbanceKind> {
    vec![
        DisturbanceKind::Nominal,
        DisturbanceKind::Noise,
        DisturbanceKind::Wind,
    ]
}

fn default_seeds() -> Vec<u64> {
    vec![1, 2]
}

fn default_duration() -> f64 {
    30.0
}

/// Name of the output that averages the formation RMSE over the cases.
pub const MEAN_OUTPUT: &str = "rmse.mean";

/// The output name of disturbance case `kind`: `rmse.<case>`.
pub fn case_output(kind: DisturbanceKind) -> String {
    format!("rmse.{}", kind.name())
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
    /// MF parameters only: the inputs whose membership functions change (default both `e` and
    /// `de`: the paper uses one set of terms for both inputs, so one factor moves both).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<MfInput>>,
}

/// An input of a channel's fuzzy system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MfInput {
    /// The normalised error e_n (`fuzzy.<ch>.e_mf`).
    E,
    /// The normalised error rate ė_n (`fuzzy.<ch>.de_mf`).
    De,
}

impl MfInput {
    /// The scenario table of this input's membership functions.
    pub fn table(self) -> &'static str {
        match self {
            MfInput::E => "e_mf",
            MfInput::De => "de_mf",
        }
    }
}

/// Model parameters open to sensitivity study (SPEC §3.1 MF shape; optionally §3 gain bounds
/// and normalisation ranges). The factor value is written as the parameter's value.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelParameter {
    /// Input-MF center shift s (inner centers move by s·gap_min/2; range [−1, 1]):
    /// `fuzzy.<ch>.<input>.shift`.
    CenterShift,
    /// Input-MF width scale w (half-base = w × gap; range [0.25, 3]): `fuzzy.<ch>.<input>.width`.
    WidthScale,
    /// Input-MF overlap ratio o ∈ (0, 1] (1 = triangles; needs (1 − o)/2 < w):
    /// `fuzzy.<ch>.<input>.overlap`.
    OverlapRatio,
    /// `fuzzy.<ch>.kp_min`.
    KpMin,
    /// `fuzzy.<ch>.kp_max`.
    KpMax,
    /// `fuzzy.<ch>.kd_min`.
    KdMin,
    /// `fuzzy.<ch>.kd_max`.
    KdMax,
    /// `fuzzy.<ch>.alpha_min`.
    AlphaMin,
    /// `fuzzy.<ch>.alpha_max`.
    AlphaMax,
    /// `fuzzy.<ch>.e_max` (m or rad).
    EMax,
    /// `fuzzy.<ch>.de_max` (m/s or rad/s).
    DeMax,
}

impl ModelParameter {
    /// Whether this is a membership-function parameter (applies per input).
    pub fn is_mf(self) -> bool {
        matches!(
            self,
            ModelParameter::CenterShift | ModelParameter::WidthScale | ModelParameter::OverlapRatio
        )
    }

    /// The dotted scenario key of this parameter on channel `ch`; `input` is used by the MF
    /// parameters only.
    pub fn key(self, ch: Channel, input: MfInput) -> String {
        let leaf = match self {
            ModelParameter::CenterShift => "shift",
            ModelParameter::WidthScale => "width",
            ModelParameter::OverlapRatio => "overlap",
            ModelParameter::KpMin => "kp_min",
            ModelParameter::KpMax => "kp_max",
            ModelParameter::KdMin => "kd_min",
            ModelParameter::KdMax => "kd_max",
            ModelParameter::AlphaMin => "alpha_min",
            ModelParameter::AlphaMax => "alpha_max",
            ModelParameter::EMax => "e_max",
            ModelParameter::DeMax => "de_max",
        };
        if self.is_mf() {
            format!("fuzzy.{ch}.{}.{leaf}", input.table())
        } else {
            format!("fuzzy.{ch}.{leaf}")
        }
    }
}

impl ModelFactor {
    /// The dotted scenario keys this spec sets, channel-major (`e` before `de`).
    pub fn keys(&self) -> Vec<String> {
        let inputs: &[MfInput] = match (&self.inputs, self.parameter.is_mf()) {
            (Some(v), true) => v,
            (_, true) => &[MfInput::E, MfInput::De],
            (_, false) => &[MfInput::E],
        };
        self.channels
            .iter()
            .flat_map(|&ch| inputs.iter().map(move |&i| self.parameter.key(ch, i)))
            .collect()
    }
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
                if levels < 2 || !levels.is_multiple_of(2) || levels > 1000 {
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
                let outputs = if self.outputs.is_empty() {
                    model.default_outputs()
                } else {
                    self.outputs.clone()
                };
                model.check(&self.factors, &outputs)?;
                (self.factors.clone(), outputs)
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
    /// Checks the specs against the job factors and outputs: the preset is known, cases and
    /// seeds are non-empty and unique, every spec names a job factor, every job factor is used,
    /// channel groups and inputs are non-empty without repeats, no scenario key is set twice,
    /// and every output is `rmse.mean` or `rmse.<case>` of a listed case.
    fn check(&self, factors: &[Factor], outputs: &[String]) -> Result<(), ConfigError> {
        if !["paper", "tuned"].contains(&self.preset.as_str()) {
            return Err(ConfigError::new(
                "target.model.preset",
                &self.preset,
                "must be \"paper\" or \"tuned\"",
            ));
        }
        let mut seen = HashSet::new();
        if self.scenarios.is_empty() || !self.scenarios.iter().all(|c| seen.insert(*c)) {
            return Err(ConfigError::new(
                "target.model.scenarios",
                format!(
                    "{:?}",
                    self.scenarios.iter().map(|c| c.name()).collect::<Vec<_>>()
                ),
                "must list at least one disturbance case, each once",
            ));
        }
        let mut seen = HashSet::new();
        if self.seeds.is_empty() || !self.seeds.iter().all(|s| seen.insert(*s)) {
            return Err(ConfigError::new(
                "target.model.seeds",
                format!("{:?}", self.seeds),
                "must list at least one seed, each once",
            ));
        }
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 3600.0) {
            return Err(ConfigError::new(
                "target.model.duration",
                self.duration,
                "must be in (0, 3600] s",
            ));
        }
        for key in self.set.keys() {
            let field = format!("target.model.set.\"{key}\"");
            if ["seed", "duration", "disturbance.kind", "disturbance"].contains(&key.as_str()) {
                return Err(ConfigError::new(
                    field,
                    &self.set[key],
                    "is set from target.model.seeds, duration and scenarios",
                ));
            }
            if key.contains('[') || key.split('.').any(|p| p.trim().is_empty()) {
                return Err(ConfigError::new(
                    field,
                    &self.set[key],
                    "must be a dotted key without array indices (set the whole array)",
                ));
            }
        }
        // Key -> which entry set it first, to refuse a key set twice (or a table and a key
        // inside it).
        let mut keys: Vec<(String, String)> = self
            .set
            .keys()
            .map(|k| (k.clone(), format!("target.model.set.\"{k}\"")))
            .collect();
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
            if let Some(inputs) = &spec.inputs {
                if !spec.parameter.is_mf() {
                    return Err(ConfigError::new(
                        format!("{field}.inputs"),
                        format!("{inputs:?}"),
                        "applies to the MF parameters (center_shift, width_scale, overlap_ratio) only",
                    ));
                }
                let mut seen = HashSet::new();
                if inputs.is_empty() || !inputs.iter().all(|c| seen.insert(*c)) {
                    return Err(ConfigError::new(
                        format!("{field}.inputs"),
                        format!("{inputs:?}"),
                        "must list \"e\", \"de\" or both, each once",
                    ));
                }
            }
            for key in spec.keys() {
                let clash = keys.iter().find(|(k, _)| {
                    k == &key
                        || key.starts_with(&format!("{k}."))
                        || k.starts_with(&format!("{key}."))
                });
                if let Some((k, owner)) = clash {
                    return Err(ConfigError::new(
                        field.clone(),
                        &key,
                        format!("sets a key already set by {owner} ({k})"),
                    ));
                }
                keys.push((key, field.clone()));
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
        let allowed: Vec<String> = std::iter::once(MEAN_OUTPUT.to_string())
            .chain(self.scenarios.iter().map(|&c| case_output(c)))
            .collect();
        for (i, o) in outputs.iter().enumerate() {
            if !allowed.contains(o) {
                return Err(ConfigError::new(
                    format!("outputs[{i}]"),
                    o,
                    format!("must be one of {}", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }

    /// The default outputs: `rmse.mean`, then `rmse.<case>` for every case.
    pub fn default_outputs(&self) -> Vec<String> {
        std::iter::once(MEAN_OUTPUT.to_string())
            .chain(self.scenarios.iter().map(|&c| case_output(c)))
            .collect()
    }
}
