//! The quadcopter formation as a sensitivity target (design §12): a design row sets scenario
//! fields, every run of the row is simulated, and the formation RMSEs become the job's outputs.
//!
//! For a design row x (one value per job factor):
//! 1. Every run starts from the preset (design §13), then `target.model.set`, then the run's
//!    `duration`, `disturbance.kind` and `seed`. The runs of a row: each case of
//!    `target.model.scenarios`, the nominal case once (with the first seed; it has no
//!    randomness), every noisy case once per seed. All rows run the same seeds (common random
//!    numbers), so output differences come from the factors.
//! 2. Each `[[target.model.factors]]` spec writes its factor's value x_f to its fields
//!    ([`ModelFactor::keys`]): `fuzzy.<ch>.{e_mf,de_mf}.{shift,width,overlap}` for the MF
//!    parameters (both inputs unless the spec's `inputs` says otherwise: the paper uses one set
//!    of input terms, so a shape factor moves the e and ė terms together), `fuzzy.<ch>.<bound>`
//!    for gain bounds and normalisation ranges; a `key` spec writes its factor's value to that
//!    scenario key (a float, or an integer for an integer key), applied with the others through
//!    [`Scenario::with_settings`]. A row's fields are all written, then the
//!    scenario is validated once, so the result does not depend on their order (kp_min may
//!    move above the preset's kp_max when kp_max moves too).
//! 3. A run's formation RMSE is the mean over x, y, z of `metrics.aggregate.rmse` (m); a case's
//!    value is the mean over its runs; `rmse.mean` is the mean over the cases.
//!
//! Invalid combinations: a row whose scenario fails validation (an overlap with (1 − o)/2 ≥ w,
//! kp_min > kp_max, α_max beyond the stability bound, …) is an error naming the row, its factor
//! values and the key ([`SensitivityError::Row`]). [`crate::plan::plan`] checks every row before
//! a plan exists, so a job whose ranges hold invalid points fails at once and nothing is
//! simulated: narrow the ranges. Diverged runs (a non-finite state, or a vehicle beyond 10 km:
//! [`SimError`]) and non-finite metrics count as a formation RMSE of [`DIVERGED_RMSE`], a finite
//! penalty (the analysis stays defined and such factors rank high), and are counted
//! ([`ModelEvaluator::diverged_runs`]).

pub mod builtin;
pub mod target;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use quadform_model::disturbance::DisturbanceKind;
use quadform_model::metrics::Metrics;
use quadform_model::report::{check_figure, figure};
use quadform_model::{
    keypath, Channel, ConfigError, Named, Preset, RunReport, Scenario, SimError, Simulation,
};
use rayon::prelude::*;

use crate::error::{Result, SensitivityError};
use crate::factor::{Distribution, Factor};
pub use builtin::{default_job, default_job_toml};
pub use target::{
    case_output, FigureOutput, MfInput, ModelFactor, ModelParameter, ModelTarget, Reduce,
    MEAN_OUTPUT, OUTPUT_HELP, TIME_GRID_KEYS,
};

/// Formation RMSE (m) given to a run that diverged or gave non-finite metrics: about 200 times
/// the paper system's typical value (≈ 0.5 m), finite so that the analysis stays defined.
pub const DIVERGED_RMSE: f64 = 100.0;

/// One simulation of every design row: its case and its base scenario (everything but the
/// factors applied).
#[derive(Debug, Clone)]
struct Run {
    case: usize,
    base: Scenario,
}

/// A numeric scenario key a factor writes (a `key` spec).
#[derive(Debug, Clone)]
struct KeySetting {
    /// Index of the job factor whose value is written.
    factor: usize,
    key: String,
    /// The key holds an integer: the value is written as one (and must be integral).
    integer: bool,
}

/// One output of a row.
#[derive(Debug, Clone)]
enum Output {
    /// The formation RMSE, mean over the cases (`rmse.mean`).
    MeanRmse,
    /// The formation RMSE of case c (`rmse.<case>`).
    CaseRmse(usize),
    /// A figure of the runs (of case `case`, else all), reduced.
    Figure {
        path: String,
        reduce: Reduce,
        case: Option<usize>,
    },
}

/// One scenario field a factor writes.
#[derive(Debug, Clone, Copy)]
struct Setting {
    /// Index of the job factor whose value is written.
    factor: usize,
    parameter: ModelParameter,
    channel: Channel,
    input: MfInput,
}

/// Evaluates design rows of a model target: factor values → one value per job output.
#[derive(Debug)]
pub struct ModelEvaluator {
    runs: Vec<Run>,
    cases: Vec<DisturbanceKind>,
    /// Every field a `parameter` spec sets, in spec order.
    settings: Vec<Setting>,
    /// Every key a `key` spec sets, in spec order (written after the parameters, as one patch
    /// with them, validated once).
    key_settings: Vec<KeySetting>,
    /// Per factor: the scenario keys it drives (for messages).
    factor_keys: Vec<Vec<String>>,
    outputs: Vec<Output>,
    /// Whether any output reads a figure (the runs' reports are then built).
    figures: bool,
    factor_names: Vec<String>,
    diverged: AtomicUsize,
    failed: AtomicUsize,
    first_failure: Mutex<Option<String>>,
}

impl ModelEvaluator {
    /// Builds the evaluator of a model target: resolves the preset, `set`, cases and seeds into
    /// base scenarios (validated), and the specs into scenario fields. Errors name the field.
    pub fn new(target: &ModelTarget, factors: &[Factor], outputs: &[String]) -> Result<Self> {
        let preset = Preset::from_name(&target.preset).ok_or_else(|| {
            ConfigError::new(
                "target.model.preset",
                &target.preset,
                "must be \"paper\" or \"tuned\"",
            )
        })?;
        let preset = preset.scenario().map_err(|e| e.within("target.model"))?;
        let with_set = Scenario::from_table_over(&preset, fixed_keys(target)?)
            .map_err(|e| e.within("target.model.set"))?;
        let mut runs = Vec::new();
        for (case, &kind) in target.scenarios.iter().enumerate() {
            let seeds = if kind == DisturbanceKind::Nominal {
                &target.seeds[..1]
            } else {
                &target.seeds[..]
            };
            for &seed in seeds {
                check_seed(seed)?;
                let mut base = with_set.clone();
                base.duration = target.duration;
                base.seed = seed;
                base.disturbance.kind = kind;
                base.validate().map_err(|e| e.within("target.model"))?;
                runs.push(Run { case, base });
            }
        }
        let mut settings = Vec::new();
        let mut key_settings = Vec::new();
        let mut factor_keys = vec![Vec::new(); factors.len()];
        for (i, spec) in target.factors.iter().enumerate() {
            let Some(factor) = factors.iter().position(|f| f.name == spec.factor) else {
                return Err(ConfigError::new(
                    "target.model.factors",
                    &spec.factor,
                    "must name one of the job's [[factors]]",
                )
                .into());
            };
            factor_keys[factor].extend(spec.keys());
            if let Some(key) = &spec.key {
                let integer = match with_set.get(key) {
                    None | Some(toml::Value::Float(_)) => false,
                    Some(toml::Value::Integer(_)) => true,
                    Some(other) => {
                        return Err(ConfigError::new(
                            format!("target.model.factors[{i}].key"),
                            key,
                            format!(
                                "holds {} ({other}); a factor drives a numeric key",
                                keypath::type_name(&other)
                            ),
                        )
                        .into())
                    }
                };
                key_settings.push(KeySetting {
                    factor,
                    key: key.clone(),
                    integer,
                });
            }
            if let Some(parameter) = spec.parameter {
                settings.extend(spec.targets().into_iter().map(|(channel, input)| Setting {
                    factor,
                    parameter,
                    channel,
                    input,
                }));
            }
        }
        let mut outs = Vec::with_capacity(outputs.len());
        for (i, name) in outputs.iter().enumerate() {
            let field = format!("outputs[{i}]");
            if name == MEAN_OUTPUT {
                outs.push(Output::MeanRmse);
            } else if let Some(c) = target
                .scenarios
                .iter()
                .position(|&k| case_output(k) == *name)
            {
                outs.push(Output::CaseRmse(c));
            } else {
                let f = FigureOutput::parse(name).map_err(|why| {
                    ConfigError::new(&field, name, format!("{why}; {OUTPUT_HELP}"))
                })?;
                let case = match f.case {
                    None => None,
                    Some(kind) => Some(
                        target
                            .scenarios
                            .iter()
                            .position(|&k| k == kind)
                            .ok_or_else(|| {
                                ConfigError::new(
                                    &field,
                                    name,
                                    format!(
                                        "`@{}` is not one of target.model.scenarios",
                                        kind.name()
                                    ),
                                )
                            })?,
                    ),
                };
                // The report's shape depends on the scenario only: check the path on every
                // run the output reads.
                for run in runs.iter().filter(|r| case.is_none_or(|c| r.case == c)) {
                    check_figure(&run.base, &f.path).map_err(|e| {
                        ConfigError::new(&field, name, format!("{}; {OUTPUT_HELP}", e.allowed))
                    })?;
                }
                outs.push(Output::Figure {
                    path: f.path,
                    reduce: f.reduce,
                    case,
                });
            }
        }
        let figures = outs.iter().any(|o| matches!(o, Output::Figure { .. }));
        Ok(ModelEvaluator {
            runs,
            cases: target.scenarios.clone(),
            settings,
            key_settings,
            factor_keys,
            outputs: outs,
            figures,
            factor_names: factors.iter().map(|f| f.name.clone()).collect(),
            diverged: AtomicUsize::new(0),
            failed: AtomicUsize::new(0),
            first_failure: Mutex::new(None),
        })
    }

    /// Simulations per design row.
    pub fn runs_per_row(&self) -> usize {
        self.runs.len()
    }

    /// The disturbance cases, in output order of `rmse.<case>`.
    pub fn cases(&self) -> &[DisturbanceKind] {
        &self.cases
    }

    /// `base` with every factor field of the row written and the result validated.
    fn apply(&self, base: &Scenario, row: &[f64]) -> std::result::Result<Scenario, ConfigError> {
        let value = |factor: usize| {
            row.get(factor).copied().ok_or_else(|| {
                ConfigError::new(
                    "row",
                    format!("{} values", row.len()),
                    format!(
                        "must have one value per factor ({})",
                        self.factor_names.len()
                    ),
                )
            })
        };
        let mut s = base.clone();
        for set in &self.settings {
            set.parameter
                .set(&mut s, set.channel, set.input, value(set.factor)?);
        }
        if self.key_settings.is_empty() {
            s.validate()?;
            return Ok(s);
        }
        let keys = self
            .key_settings
            .iter()
            .map(|k| Ok((k.key.clone(), key_value(k, value(k.factor)?)?)))
            .collect::<std::result::Result<Vec<_>, ConfigError>>()?;
        s.with_settings(&keys)
    }

    /// Checks that factor `factor` alone at `value` (the others at the preset and
    /// `target.model.set`) gives a valid scenario.
    fn validate_one(&self, factor: usize, value: f64) -> std::result::Result<(), ConfigError> {
        let Some(run) = self.runs.first() else {
            return Ok(());
        };
        let mut s = run.base.clone();
        for set in self.settings.iter().filter(|k| k.factor == factor) {
            set.parameter.set(&mut s, set.channel, set.input, value);
        }
        let keys = self
            .key_settings
            .iter()
            .filter(|k| k.factor == factor)
            .map(|k| Ok((k.key.clone(), key_value(k, value)?)))
            .collect::<std::result::Result<Vec<_>, ConfigError>>()?;
        if keys.is_empty() {
            s.validate()
        } else {
            s.with_settings(&keys).map(|_| ())
        }
    }

    /// The job's factors as the plan uses them, checked against the scenario. Each factor is
    /// tried alone (the others at the preset and `target.model.set`):
    /// - a factor driving a key tied to the time grid ([`TIME_GRID_KEYS`]) or an integer key
    ///   must be `discrete`;
    /// - a uniform or triangular factor driving a `key` must be valid at both ends, a discrete
    ///   factor at every value (MF parameters and gain bounds of uniform factors are left to the
    ///   row check, as they always were);
    /// - a normal or lognormal factor is valid at its median and at any bound it is given; at
    ///   an open end it is tried at the design's extreme value (u = 2^-25 or 1 − 2^-25), and if
    ///   that is invalid it is truncated to the key's valid range there, whose end is found by
    ///   bisection to the last valid number.
    ///
    /// Errors name the factor, its keys and the value.
    pub fn resolve_factors(&self, factors: &[Factor]) -> Result<Vec<Factor>> {
        factors
            .iter()
            .enumerate()
            .map(|(i, f)| self.resolve_factor(i, f))
            .collect()
    }

    fn resolve_factor(&self, i: usize, f: &Factor) -> Result<Factor> {
        let keys = &self.factor_keys[i];
        let drives_key = self.key_settings.iter().any(|k| k.factor == i);
        let fail = |what: &str, v: f64, e: ConfigError| -> SensitivityError {
            ConfigError::new(
                format!("factors[{i}]"),
                v,
                format!(
                    "factor `{}` ({}) at {what} gives an invalid scenario: {e}",
                    f.name,
                    keys.join(", ")
                ),
            )
            .into()
        };
        let grid = self
            .key_settings
            .iter()
            .find(|k| k.factor == i && (k.integer || TIME_GRID_KEYS.contains(&k.key.as_str())));
        if let Some(k) = grid {
            if f.distribution != Distribution::Discrete {
                let why = if k.integer {
                    "holds an integer"
                } else {
                    "is tied to the time grid (ctrl.period is an integer multiple of sim.dt, the \
                     link's delay and period multiples of ctrl.period)"
                };
                return Err(ConfigError::new(
                    format!("factors[{i}].distribution"),
                    f.distribution.name(),
                    format!(
                        "factor `{}` drives {}, which {why}: use distribution = \"discrete\" \
                         with valid values",
                        f.name, k.key
                    ),
                )
                .into());
            }
        }
        match f.distribution {
            Distribution::Uniform | Distribution::Triangular => {
                if drives_key || f.distribution == Distribution::Triangular {
                    let (lo, hi) = f.support();
                    self.validate_one(i, lo).map_err(|e| fail("lo", lo, e))?;
                    self.validate_one(i, hi).map_err(|e| fail("hi", hi, e))?;
                }
                Ok(f.clone())
            }
            Distribution::Discrete => {
                for (k, &v) in f.values.iter().flatten().enumerate() {
                    self.validate_one(i, v)
                        .map_err(|e| fail(&format!("values[{k}]"), v, e))?;
                }
                Ok(f.clone())
            }
            Distribution::Normal | Distribution::Lognormal => {
                let median = f.value(0.5);
                self.validate_one(i, median)
                    .map_err(|e| fail("its median", median, e))?;
                let end = |given: Option<f64>, u: f64, what: &str| -> Result<Option<f64>> {
                    if let Some(b) = given {
                        self.validate_one(i, b).map_err(|e| fail(what, b, e))?;
                        return Ok(None);
                    }
                    let extreme = f.value(u);
                    if self.validate_one(i, extreme).is_ok() {
                        return Ok(None);
                    }
                    Ok(Some(last_valid(median, extreme, |v| {
                        self.validate_one(i, v).is_ok()
                    })))
                };
                let lo = end(f.lo, 0.0, "lo")?;
                let hi = end(f.hi, 1.0, "hi")?;
                let t = f.truncated(lo, hi);
                t.check(&format!("factors[{i}]"))?;
                Ok(t)
            }
        }
    }

    /// The scenarios of every run of a row, in run order (cases in job order, seeds within).
    pub fn scenarios(&self, row: &[f64]) -> std::result::Result<Vec<Scenario>, ConfigError> {
        self.runs.iter().map(|r| self.apply(&r.base, row)).collect()
    }

    /// Checks that a row gives a valid scenario (the factors do not interact with the case or
    /// seed, so the first run's base stands for all).
    pub fn validate(&self, row: &[f64]) -> std::result::Result<(), ConfigError> {
        match self.runs.first() {
            Some(r) => self.apply(&r.base, row).map(|_| ()),
            None => Ok(()),
        }
    }

    /// Checks every row (in parallel); the error names the first invalid row.
    pub fn check_rows(&self, rows: &[Vec<f64>]) -> Result<()> {
        let bad = rows
            .par_iter()
            .enumerate()
            .map(|(i, r)| (i, self.validate(r).err()))
            .find_first(|(_, e)| e.is_some());
        match bad {
            Some((row, Some(source))) => Err(SensitivityError::Row {
                row,
                values: self.describe(&rows[row]),
                source,
            }),
            _ => Ok(()),
        }
    }

    /// `name = value, …` of a row, for messages.
    pub fn describe(&self, row: &[f64]) -> String {
        self.factor_names
            .iter()
            .zip(row)
            .map(|(n, v)| format!("{n} = {v}"))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Simulates every run of a row (in parallel) and reduces the formation RMSEs and figures
    /// to the outputs. Errors only when the row's scenario is invalid. A figure output is NaN
    /// when one of its runs diverged or leaves the figure undefined (null), which the analysis
    /// refuses naming the row.
    pub fn eval_row(&self, row: &[f64]) -> std::result::Result<Vec<f64>, ConfigError> {
        let scenarios = self.scenarios(row)?;
        let results: Vec<(f64, Option<serde_json::Value>)> = scenarios
            .par_iter()
            .map(|s| {
                let mut sim = Simulation::new(s)?;
                let result = sim.run();
                let report = match (&result, self.figures) {
                    (Ok(m), true) => Some(RunReport::new(s, m.clone()).to_json()),
                    _ => None,
                };
                let rmse = formation_rmse(&result).unwrap_or_else(|| {
                    self.diverged.fetch_add(1, Ordering::Relaxed);
                    DIVERGED_RMSE
                });
                Ok((rmse, report))
            })
            .collect::<std::result::Result<_, ConfigError>>()?;
        let rmse: Vec<f64> = results.iter().map(|r| r.0).collect();
        let mut sum = vec![0.0; self.cases.len()];
        let mut count = vec![0usize; self.cases.len()];
        for (run, v) in self.runs.iter().zip(&rmse) {
            sum[run.case] += v;
            count[run.case] += 1;
        }
        let per_case: Vec<f64> = sum.iter().zip(&count).map(|(s, &n)| s / n as f64).collect();
        let mean = per_case.iter().sum::<f64>() / per_case.len() as f64;
        Ok(self
            .outputs
            .iter()
            .map(|o| match o {
                Output::MeanRmse => mean,
                Output::CaseRmse(c) => per_case[*c],
                Output::Figure { path, reduce, case } => {
                    let values: Vec<f64> = self
                        .runs
                        .iter()
                        .zip(&results)
                        .filter(|(run, _)| case.is_none_or(|c| run.case == c))
                        .map(|(_, (_, report))| {
                            report
                                .as_ref()
                                .and_then(|r| figure(r, path).ok().flatten())
                                .unwrap_or(f64::NAN)
                        })
                        .collect();
                    reduce_values(*reduce, &values)
                }
            })
            .collect())
    }

    /// [`Self::eval_row`] as the closure the runners take: an invalid row (impossible for a
    /// plan made by [`crate::plan::plan`], which checks every row) gives NaN outputs, which the
    /// analysis refuses naming the row; the failure is counted and the first one kept
    /// ([`Self::failures`]).
    pub fn eval(&self, row: &[f64]) -> Vec<f64> {
        match self.eval_row(row) {
            Ok(y) => y,
            Err(e) => {
                self.failed.fetch_add(1, Ordering::Relaxed);
                if let Ok(mut first) = self.first_failure.lock() {
                    first.get_or_insert_with(|| format!("{}: {e}", self.describe(row)));
                }
                vec![f64::NAN; self.outputs.len()]
            }
        }
    }

    /// Runs so far that diverged (penalised with [`DIVERGED_RMSE`]).
    pub fn diverged_runs(&self) -> usize {
        self.diverged.load(Ordering::Relaxed)
    }

    /// Rows so far whose scenario was invalid, and the first such message.
    pub fn failures(&self) -> (usize, Option<String>) {
        let first = self.first_failure.lock().ok().and_then(|f| f.clone());
        (self.failed.load(Ordering::Relaxed), first)
    }
}

/// The formation RMSE of a finished run: mean over x, y, z of the vehicle-averaged RMSE (m);
/// `None` when the run diverged or the value is not finite.
pub fn formation_rmse(result: &std::result::Result<Metrics, SimError>) -> Option<f64> {
    match result {
        Ok(m) => Some(m.aggregate.rmse.mean()).filter(|v| v.is_finite()),
        Err(_) => None,
    }
}

/// `values` reduced (in run order, so the result does not depend on the thread count); NaN
/// when any value is NaN.
fn reduce_values(reduce: Reduce, values: &[f64]) -> f64 {
    if values.iter().any(|v| v.is_nan()) {
        return f64::NAN;
    }
    match reduce {
        Reduce::Mean => values.iter().sum::<f64>() / values.len() as f64,
        Reduce::Max => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        Reduce::Min => values.iter().copied().fold(f64::INFINITY, f64::min),
    }
}

/// `target.model.set` as one scenario patch: each dotted key (segments trimmed) written with
/// [`keypath`]; a key that goes through another key's value is refused.
fn fixed_keys(target: &ModelTarget) -> std::result::Result<toml::Table, ConfigError> {
    let mut set = toml::Table::new();
    for (key, value) in &target.set {
        let key: String = key.split('.').map(str::trim).collect::<Vec<_>>().join(".");
        let written = keypath::set_with(&mut set, &key, value.clone(), |_, v| Ok(v), |e| e);
        if written.is_err() {
            // ModelTarget::check refuses indices and empty segments, so only a segment that is
            // a value, not a table, can stop the key.
            let through = key
                .match_indices('.')
                .map(|(i, _)| &key[..i])
                .find(|p| keypath::get(&set, p).is_some_and(|v| !v.is_table()))
                .and_then(|p| p.rsplit('.').next())
                .unwrap_or_default();
            return Err(ConfigError::new(
                key.as_str(),
                "",
                format!("`{through}` is a value, not a table"),
            )
            .within("target.model.set"));
        }
    }
    Ok(set)
}

/// Seeds go into the scenario's TOML form, whose integers are i64.
fn check_seed(seed: u64) -> std::result::Result<(), ConfigError> {
    if i64::try_from(seed).is_err() {
        return Err(ConfigError::new(
            "target.model.seeds",
            seed,
            format!("must be at most {}", i64::MAX),
        ));
    }
    Ok(())
}

/// The TOML value a key setting writes: a float, or an integer for an integer key.
fn key_value(k: &KeySetting, v: f64) -> std::result::Result<toml::Value, ConfigError> {
    if !k.integer {
        return Ok(toml::Value::Float(v));
    }
    if v.fract() != 0.0 || v.is_nan() || v.abs() >= 9.0e15 {
        return Err(ConfigError::new(k.key.as_str(), v, "must be an integer"));
    }
    Ok(toml::Value::Integer(v as i64))
}

/// The number `x` as an integer in the order of the numbers (-0 just below +0), so that
/// bisection on it visits every double between two ends in at most 64 steps.
fn ordered(x: f64) -> i64 {
    let b = x.to_bits() as i64;
    b ^ (((b >> 63) as u64) >> 1) as i64
}

fn from_ordered(k: i64) -> f64 {
    f64::from_bits((k ^ (((k >> 63) as u64) >> 1) as i64) as u64)
}

/// The last number from `good` toward `bad` (valid and invalid ends) for which `valid` holds,
/// assuming one boundary between them: bisection over the doubles.
fn last_valid(good: f64, bad: f64, valid: impl Fn(f64) -> bool) -> f64 {
    let (mut g, mut b) = (i128::from(ordered(good)), i128::from(ordered(bad)));
    while (b - g).abs() > 1 {
        let mid = g + (b - g) / 2;
        if valid(from_ordered(mid as i64)) {
            g = mid;
        } else {
            b = mid;
        }
    }
    from_ordered(g as i64)
}
