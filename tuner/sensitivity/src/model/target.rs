//! The model side of a job (design §12, §18): which scenario parameters each factor drives,
//! which disturbance cases and seeds every design row runs, and what is reported.

use std::collections::{BTreeMap, HashSet};

use quadform_model::control::FuzzyConfig;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::error::ConfigError;
use quadform_model::fuzzy::terms::InputMf;
use quadform_model::{keypath, Channel, Named, Scenario};
use serde::{Deserialize, Serialize};

use crate::factor::Factor;

/// The model target, `[target.model]`: evaluated by [`super::ModelEvaluator`]; the job's
/// `outputs` name what is reported per row: `rmse.<case>` (the formation RMSE of that case,
/// mean over seeds), `rmse.mean` (their mean over the cases), or any figure of
/// `quadform simulate --json` ([`FigureOutput`]: `formation.min_distance`,
/// `max(aggregate.step.z.overshoot_pct)`, `min(formation.min_distance@wind)`); default
/// `rmse.mean` then one `rmse.<case>` per case.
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
/// [[target.model.factors]]
/// factor = "mass"                         # or any numeric scenario key by its dotted path
/// key = "plant.m"
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelTarget {
    /// The preset the factors perturb (design §13): `paper` (default) or `tuned`.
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

/// How a figure output reduces the values of a row's runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reduce {
    Mean,
    Max,
    Min,
}

/// An output that reads a figure of `quadform simulate --json` from every run of a row
/// ([`quadform_model::report::figure`]) and reduces them: `<path>` (the mean over the runs),
/// `max(<path>)`, `min(<path>)` or `mean(<path>)`; `<path>@<case>` keeps the runs of one
/// disturbance case. Examples: `formation.min_distance`, `min(formation.min_distance@wind)`,
/// `max(aggregate.step.z.overshoot_pct)`, `effort.energy@nominal`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureOutput {
    pub reduce: Reduce,
    /// The dotted figure path.
    pub path: String,
    /// Only the runs of this case (default every run).
    pub case: Option<DisturbanceKind>,
}

impl FigureOutput {
    /// Parses an output name; `Err` says what is wrong with it. `rmse.mean` and `rmse.<case>`
    /// are not figures (see [`ModelTarget::default_outputs`]).
    pub fn parse(name: &str) -> std::result::Result<FigureOutput, String> {
        let name = name.trim();
        let (reduce, inner) = [
            ("mean(", Reduce::Mean),
            ("max(", Reduce::Max),
            ("min(", Reduce::Min),
        ]
        .iter()
        .find_map(|(prefix, r)| {
            name.strip_prefix(prefix)
                .map(|rest| (*r, rest.strip_suffix(')')))
        })
        .map_or((Reduce::Mean, Some(name)), |(r, inner)| (r, inner));
        let inner = inner.ok_or("a reduction `max(`, `min(` or `mean(` must end with `)`")?;
        let (path, case) = match inner.split_once('@') {
            None => (inner.trim(), None),
            Some((path, case)) => {
                let kind = DisturbanceKind::from_name(case.trim()).ok_or_else(|| {
                    format!(
                        "`@{}` names no disturbance case (one of {})",
                        case.trim(),
                        DisturbanceKind::CHOICES
                            .iter()
                            .map(|c| c.name)
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                })?;
                (path.trim(), Some(kind))
            }
        };
        if path.is_empty() || path.contains(['(', ')', '@', ' ']) {
            return Err("must be a dotted figure path".into());
        }
        Ok(FigureOutput {
            reduce,
            path: path.to_string(),
            case,
        })
    }
}

/// What the allowed outputs are, for messages.
pub const OUTPUT_HELP: &str = "outputs are rmse.mean, rmse.<case> of a listed case, or a figure \
    of `quadform simulate --json` by dotted path (mean over the row's runs), as max(<path>), \
    min(<path>) or mean(<path>), optionally <path>@<case> for one case's runs";

/// What a job factor drives: a model parameter over a group of channels (`parameter`,
/// `channels`, `inputs`), or any numeric scenario key (`key`, a dotted path such as `plant.m`,
/// `disturbance.wind.w20`, `formation.d`, `fuzzy.z.kp_max` or `disturbance.wind.gust.direction[1]`).
/// Exactly one of `parameter` and `key` is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFactor {
    /// The job factor whose value sets the parameter or key.
    pub factor: String,
    /// Which parameter (with `channels`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameter: Option<ModelParameter>,
    /// The channel group the parameter is set on (non-empty, no repeats; `parameter` only).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub channels: Vec<Channel>,
    /// MF parameters only: the inputs whose membership functions change (default both `e` and
    /// `de`: the paper uses one set of terms for both inputs, so one factor moves both).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inputs: Option<Vec<MfInput>>,
    /// A numeric scenario key the factor's value is written to (instead of `parameter`). An
    /// integer key takes integral values only (a `discrete` factor); keys tied to the time grid
    /// ([`TIME_GRID_KEYS`]) take a `discrete` factor of valid values only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub key: Option<String>,
}

/// Keys tied to the time grid (the control period is an integer multiple of the physics
/// step, the link's delay and sending period multiples of the control period): a factor
/// driving one must be `discrete`, listing valid values.
pub const TIME_GRID_KEYS: [&str; 4] = [
    "sim.dt",
    "ctrl.period",
    "formation.link.delay",
    "formation.link.period",
];

/// Keys the target sets itself (from `seeds`, `duration` and `scenarios`).
const RESERVED_KEYS: [&str; 4] = ["seed", "duration", "disturbance.kind", "disturbance"];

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

    /// This input's membership functions in a channel's fuzzy settings.
    pub fn mf(self, fuzzy: &mut FuzzyConfig) -> &mut InputMf {
        match self {
            MfInput::E => &mut fuzzy.e_mf,
            MfInput::De => &mut fuzzy.de_mf,
        }
    }
}

/// Model parameters open to sensitivity study (design §3.1 MF shape; optionally §3 gain bounds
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

    /// The last segment of the parameter's scenario key.
    fn leaf(self) -> &'static str {
        match self {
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
        }
    }

    /// The dotted scenario key of this parameter on channel `ch`; `input` is used by the MF
    /// parameters only.
    pub fn key(self, ch: Channel, input: MfInput) -> String {
        if self.is_mf() {
            format!("fuzzy.{ch}.{}.{}", input.table(), self.leaf())
        } else {
            format!("fuzzy.{ch}.{}", self.leaf())
        }
    }

    /// Writes `value` into the field [`Self::key`] names, without validating.
    pub fn set(self, scenario: &mut Scenario, ch: Channel, input: MfInput, value: f64) {
        let fuzzy = scenario.fuzzy.get_mut(ch);
        let field = match self {
            ModelParameter::CenterShift => &mut input.mf(fuzzy).shift,
            ModelParameter::WidthScale => &mut input.mf(fuzzy).width,
            ModelParameter::OverlapRatio => &mut input.mf(fuzzy).overlap,
            ModelParameter::KpMin => &mut fuzzy.kp_min,
            ModelParameter::KpMax => &mut fuzzy.kp_max,
            ModelParameter::KdMin => &mut fuzzy.kd_min,
            ModelParameter::KdMax => &mut fuzzy.kd_max,
            ModelParameter::AlphaMin => &mut fuzzy.alpha_min,
            ModelParameter::AlphaMax => &mut fuzzy.alpha_max,
            ModelParameter::EMax => &mut fuzzy.e_max,
            ModelParameter::DeMax => &mut fuzzy.de_max,
        };
        *field = value;
    }
}

impl ModelFactor {
    /// The (channel, input) pairs this spec sets, channel-major (`e` before `de`); the input
    /// is `e` for parameters that are not per input.
    pub fn targets(&self) -> Vec<(Channel, MfInput)> {
        let Some(parameter) = self.parameter else {
            return Vec::new();
        };
        let inputs: &[MfInput] = match (&self.inputs, parameter.is_mf()) {
            (Some(v), true) => v,
            (_, true) => &[MfInput::E, MfInput::De],
            (_, false) => &[MfInput::E],
        };
        self.channels
            .iter()
            .flat_map(|&ch| inputs.iter().map(move |&i| (ch, i)))
            .collect()
    }

    /// The dotted scenario keys this spec sets, in [`Self::targets`] order (or its `key`).
    pub fn keys(&self) -> Vec<String> {
        match (&self.key, self.parameter) {
            (Some(key), _) => vec![key.clone()],
            (None, Some(p)) => self
                .targets()
                .into_iter()
                .map(|(ch, i)| p.key(ch, i))
                .collect(),
            (None, None) => Vec::new(),
        }
    }
}

impl ModelTarget {
    /// Checks the specs against the job factors and outputs: the preset is known, cases and
    /// seeds are non-empty and unique, every spec names a job factor, every job factor is used,
    /// channel groups and inputs are non-empty without repeats, no scenario key is set twice,
    /// and every output is `rmse.mean` or `rmse.<case>` of a listed case.
    pub fn check(&self, factors: &[Factor], outputs: &[String]) -> Result<(), ConfigError> {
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
            match (spec.parameter, &spec.key) {
                (Some(_), Some(key)) => {
                    return Err(ConfigError::new(
                        format!("{field}.key"),
                        key,
                        "a spec sets either `parameter` (over `channels`) or `key`, not both",
                    ))
                }
                (None, None) => {
                    return Err(ConfigError::new(
                        field.clone(),
                        format!("factor = \"{}\"", spec.factor),
                        "must set `parameter` (an MF shape or gain bound over `channels`) or \
                         `key` (a dotted scenario key such as \"plant.m\")",
                    ))
                }
                (None, Some(key)) => check_key(&field, spec, key)?,
                (Some(parameter), None) => check_parameter(&field, spec, parameter)?,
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
        let allowed = self.default_outputs();
        for (i, o) in outputs.iter().enumerate() {
            if allowed.contains(o) {
                continue;
            }
            if o.starts_with("rmse.") {
                return Err(ConfigError::new(
                    format!("outputs[{i}]"),
                    o,
                    format!("must be one of {} (the listed cases)", allowed.join(", ")),
                ));
            }
            let figure = FigureOutput::parse(o).map_err(|why| {
                ConfigError::new(format!("outputs[{i}]"), o, format!("{why}; {OUTPUT_HELP}"))
            })?;
            if let Some(case) = figure.case {
                if !self.scenarios.contains(&case) {
                    return Err(ConfigError::new(
                        format!("outputs[{i}]"),
                        o,
                        format!(
                            "`@{}` is not one of target.model.scenarios ({})",
                            case.name(),
                            self.scenarios
                                .iter()
                                .map(|c| c.name())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The default outputs, also every output allowed: `rmse.mean`, then `rmse.<case>` for
    /// every case.
    pub fn default_outputs(&self) -> Vec<String> {
        std::iter::once(MEAN_OUTPUT.to_string())
            .chain(self.scenarios.iter().map(|&c| case_output(c)))
            .collect()
    }

    /// Simulations per design row: the nominal case once, every other case once per seed.
    pub fn runs_per_row(&self) -> usize {
        self.scenarios
            .iter()
            .map(|&c| {
                if c == DisturbanceKind::Nominal {
                    1
                } else {
                    self.seeds.len()
                }
            })
            .sum()
    }
}

/// A `key` spec: no channels or inputs; a well-formed dotted key (array elements as `key[i]`)
/// that the target does not set itself.
fn check_key(field: &str, spec: &ModelFactor, key: &str) -> Result<(), ConfigError> {
    if !spec.channels.is_empty() || spec.inputs.is_some() {
        return Err(ConfigError::new(
            format!("{field}.channels"),
            format!("{:?}", spec.channels),
            "`channels` and `inputs` apply to `parameter` specs only (a key names its channel)",
        ));
    }
    if keypath::segments(key).is_err() || key.split('.').any(|p| p.trim() != p) {
        return Err(ConfigError::new(
            format!("{field}.key"),
            key,
            "must be a dotted scenario key (`plant.m`, `disturbance.wind.w20`, `a.b[2]`)",
        ));
    }
    if RESERVED_KEYS
        .iter()
        .any(|r| key == *r || (key.starts_with(&format!("{r}.")) && *r != "disturbance"))
    {
        return Err(ConfigError::new(
            format!("{field}.key"),
            key,
            "is set from target.model.seeds, duration and scenarios",
        ));
    }
    Ok(())
}

/// A `parameter` spec: a channel group without repeats; `inputs` for MF parameters only.
fn check_parameter(
    field: &str,
    spec: &ModelFactor,
    parameter: ModelParameter,
) -> Result<(), ConfigError> {
    let mut seen = HashSet::new();
    if spec.channels.is_empty() || !spec.channels.iter().all(|c| seen.insert(*c)) {
        return Err(ConfigError::new(
            format!("{field}.channels"),
            format!("{:?}", spec.channels),
            "must list at least one channel, each once",
        ));
    }
    if let Some(inputs) = &spec.inputs {
        if !parameter.is_mf() {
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
    Ok(())
}
