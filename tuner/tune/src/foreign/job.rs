//! The job form of a foreign-FMU tuning job: a job file with an `[fmu]` table. It shares
//! `backend`, `seed`, `max_evals`, `time_limit` and `[solver]` with the QuadFormation job (same
//! defaults, same ranges); `[fmu]` holds the experiment (stop time, communication step), the
//! searched FMU variables with their bounds, the named figures whose weighted sum is the cost,
//! the cases (named sets of start values) and, optionally, held-out validation cases that the
//! search never sees. Every error names the dotted key, the value and
//! what is allowed; the names are checked against the FMU when it is opened
//! ([`super::model::ForeignFmu::bind`]).

use std::path::PathBuf;

use quadform_model::names::Choice;
use quadform_model::{keypath, ConfigError, Named};
use serde::Serialize;
use toml::{Table, Value};

use super::job_tables::{case_table, read_cases, read_figures, read_params, real, table, unknown};
use crate::job::{Aggregation, Backend, Range, SolverSettings, RANGES};
use crate::job_file::DEFAULT_JOB;
use crate::job_wording::{check, one_of, shown};

/// The top-level keys a foreign-FMU job may hold.
pub const TOP_KEYS: [&str; 6] = [
    "backend",
    "seed",
    "max_evals",
    "time_limit",
    "solver",
    "fmu",
];
/// The keys of `[fmu]`.
const FMU_KEYS: [&str; 8] = [
    "stop_time",
    "step",
    "penalty",
    "aggregate",
    "params",
    "figures",
    "cases",
    "validation",
];
/// Numeric keys of `[fmu]` with their ranges.
const FMU_RANGES: [(&str, Range); 3] = [
    ("fmu.stop_time", Range::Real(1e-9, 1e9)),
    ("fmu.step", Range::Real(1e-12, 1e9)),
    ("fmu.penalty", Range::Real(1.0, 1e300)),
];
/// Most communication steps of one run.
pub const MAX_STEPS: f64 = 1e8;

/// Whether a job table is a foreign-FMU job (it has an `[fmu]` table).
pub fn is_foreign(table: &Table) -> bool {
    table.contains_key("fmu")
}

/// What a figure takes of its variable v(t) over one run, t ∈ [0, stop_time].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FigureKind {
    /// ∫ v dt (trapezoid over the communication points).
    Integral,
    /// ∫ |v| dt (trapezoid).
    IntegralAbs,
    /// ∫ v² dt (trapezoid).
    IntegralSquare,
    /// v(stop_time).
    Final,
}

impl Named for FigureKind {
    const WHAT: &'static str = "figure kind";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: FigureKind::Integral,
            name: "integral",
            help: "∫ v dt over the run (trapezoid over the communication points)",
        },
        Choice {
            value: FigureKind::IntegralAbs,
            name: "integral_abs",
            help: "∫ |v| dt",
        },
        Choice {
            value: FigureKind::IntegralSquare,
            name: "integral_square",
            help: "∫ v² dt",
        },
        Choice {
            value: FigureKind::Final,
            name: "final",
            help: "v at the stop time",
        },
    ];
}

/// One named figure: what is taken of which FMU variable, and its weight in the cost.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FigureSpec {
    pub name: String,
    /// A Real variable of the FMU.
    pub variable: String,
    pub of: FigureKind,
    /// Weight in the cost (≥ 0; 0: reported only).
    pub weight: f64,
}

/// A searched FMU variable and its bounds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeVariable {
    /// A Real parameter or input of the FMU.
    pub name: String,
    pub bounds: [f64; 2],
}

/// A start value of a case, as written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CaseValue {
    Real(f64),
    Integer(i64),
    Boolean(bool),
}

/// A case: a named set of start values (the FMU's own start values for the rest).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    pub name: String,
    /// (FMU variable, start value), by variable name.
    pub values: Vec<(String, CaseValue)>,
}

/// A validated foreign-FMU job. Its `Serialize` form is its identity (with the FMU's content,
/// [`super::foreign_job_hash`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ForeignJob {
    pub seed: u64,
    pub max_evals: u64,
    /// Wall-time limit of the search, s; not part of the job's identity.
    #[serde(skip)]
    pub time_limit: Option<f64>,
    /// The FMU file (`backend = "fmu:PATH"`).
    pub fmu: PathBuf,
    /// Simulated time of every run, s.
    pub stop_time: f64,
    /// Communication step, s (the last step of a run ends at `stop_time`).
    pub step: f64,
    /// Cost of a run that failed (an FMI error, a discarded step, a non-finite figure).
    pub penalty: f64,
    /// How case costs combine.
    pub aggregate: Aggregation,
    /// The searched variables, by name.
    pub params: Vec<FreeVariable>,
    /// The figures, by name.
    pub figures: Vec<FigureSpec>,
    /// The cases the search runs, by name.
    pub cases: Vec<Case>,
    /// Held-out cases the result is checked on (never seen by the search), by name.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub validation: Vec<Case>,
    pub solver: SolverSettings,
}

/// The shared keys' defaults: those of the built-in job.
fn defaults() -> Table {
    let all: Table = match toml::from_str(DEFAULT_JOB) {
        Ok(t) => t,
        Err(e) => unreachable!("the built-in job parses: {e}"),
    };
    all.into_iter()
        .filter(|(k, _)| ["seed", "max_evals", "time_limit", "solver"].contains(&k.as_str()))
        .collect()
}
impl ForeignJob {
    /// Reads a foreign-FMU job file's text (its shared keys merged over the built-in defaults).
    pub fn from_toml_str(text: &str) -> Result<ForeignJob, ConfigError> {
        let user: Table = toml::from_str(text)
            .map_err(|e| ConfigError::new("job", e.message().trim(), "must be valid TOML"))?;
        ForeignJob::from_table(user)
    }

    /// Reads a foreign-FMU job table.
    pub fn from_table(user: Table) -> Result<ForeignJob, ConfigError> {
        for (k, v) in &user {
            if !TOP_KEYS.contains(&k.as_str()) {
                return Err(ConfigError::new(
                    k,
                    v,
                    format!(
                        "is not a key of a job with an [fmu] table (which tunes any \
                         Co-Simulation FMU); allowed: {}",
                        TOP_KEYS.join(", ")
                    ),
                ));
            }
        }
        let mut raw = defaults();
        keypath::merge(&mut raw, user);
        for (key, range) in RANGES.iter().chain(FMU_RANGES.iter()) {
            check(&raw, key, *range)?;
        }
        let solver: SolverSettings = {
            let t = table(&raw, "solver")?;
            serde_path_to_error::deserialize(Value::Table(t.clone())).map_err(|e| {
                let field = format!("solver.{}", e.path());
                let allowed = crate::job_wording::reworded(e.inner().message());
                ConfigError::new(&field, shown(&raw, &field), allowed)
            })?
        };
        let integer = |key: &str| match keypath::get(&raw, key) {
            Some(Value::Integer(i)) => *i as u64,
            _ => unreachable!("checked by its range"),
        };
        let (seed, max_evals) = (integer("seed"), integer("max_evals"));
        let time_limit = real(&raw, "time_limit")?;
        let fmu = match raw.get("backend") {
            Some(Value::String(s)) => match Backend::parse(s) {
                Some(Backend::Fmu(p)) => p,
                _ => {
                    return Err(ConfigError::new(
                        "backend",
                        shown(&raw, "backend"),
                        "must be \"fmu:PATH\" in a job with an [fmu] table (the Co-Simulation \
                         FMU to tune)",
                    ))
                }
            },
            v => {
                return Err(ConfigError::new(
                    "backend",
                    v.map_or("(missing)".into(), Value::to_string),
                    "must be \"fmu:PATH\" in a job with an [fmu] table (the Co-Simulation FMU \
                     to tune)",
                ))
            }
        };
        let f = table(&raw, "fmu")?;
        for (k, v) in f {
            if !FMU_KEYS.contains(&k.as_str()) {
                return Err(unknown(&format!("fmu.{k}"), v, &FMU_KEYS));
            }
        }
        let stop_time = real(&raw, "fmu.stop_time")?;
        let step = real(&raw, "fmu.step")?;
        if step > stop_time {
            return Err(ConfigError::new(
                "fmu.step",
                step,
                format!("must be at most fmu.stop_time = {stop_time}"),
            ));
        }
        if stop_time / step > MAX_STEPS {
            return Err(ConfigError::new(
                "fmu.step",
                step,
                format!(
                    "must be at least fmu.stop_time / {MAX_STEPS:e} = {:e} (at most {MAX_STEPS:e} \
                     communication steps per run)",
                    stop_time / MAX_STEPS
                ),
            ));
        }
        let penalty = match f.get("penalty") {
            Some(_) => real(&raw, "fmu.penalty")?,
            None => 1e12,
        };
        let aggregate = match f.get("aggregate") {
            None => Aggregation::Mean,
            Some(v) => v
                .as_str()
                .and_then(Aggregation::from_name)
                .ok_or_else(|| ConfigError::new("fmu.aggregate", v, one_of::<Aggregation>()))?,
        };
        let params = read_params(&raw)?;
        let figures = read_figures(&raw)?;
        let cases = read_cases(&raw, "fmu.cases", &params)?;
        let validation = match f.get("validation") {
            Some(_) => read_cases(&raw, "fmu.validation", &params)?,
            None => Vec::new(),
        };
        if max_evals < solver.particles as u64 {
            return Err(ConfigError::new(
                "max_evals",
                max_evals,
                format!(
                    "must be >= solver.particles = {} (one swarm initialisation)",
                    solver.particles
                ),
            ));
        }
        Ok(ForeignJob {
            seed,
            max_evals,
            time_limit: (time_limit > 0.0).then_some(time_limit),
            fmu,
            stop_time,
            step,
            penalty,
            aggregate,
            params,
            figures,
            cases,
            validation,
            solver,
        })
    }

    /// The job as a TOML table in the job-file layout (reads back as the same job).
    pub fn to_table(&self) -> Table {
        let mut t = Table::new();
        t.insert(
            "backend".into(),
            Backend::Fmu(self.fmu.clone()).spelling().into(),
        );
        t.insert("seed".into(), Value::Integer(self.seed as i64));
        t.insert("max_evals".into(), Value::Integer(self.max_evals as i64));
        t.insert(
            "time_limit".into(),
            Value::Float(self.time_limit.unwrap_or(0.0)),
        );
        let mut f = Table::new();
        f.insert("stop_time".into(), self.stop_time.into());
        f.insert("step".into(), self.step.into());
        f.insert("penalty".into(), self.penalty.into());
        f.insert("aggregate".into(), self.aggregate.name().into());
        let params: Table = self
            .params
            .iter()
            .map(|p| {
                (
                    p.name.clone(),
                    Value::Array(vec![p.bounds[0].into(), p.bounds[1].into()]),
                )
            })
            .collect();
        f.insert("params".into(), Value::Table(params));
        let figures: Table = self
            .figures
            .iter()
            .map(|g| {
                let mut e = Table::new();
                e.insert("variable".into(), g.variable.clone().into());
                e.insert("of".into(), g.of.name().into());
                e.insert("weight".into(), g.weight.into());
                (g.name.clone(), Value::Table(e))
            })
            .collect();
        f.insert("figures".into(), Value::Table(figures));
        f.insert("cases".into(), Value::Table(case_table(&self.cases)));
        if !self.validation.is_empty() {
            f.insert(
                "validation".into(),
                Value::Table(case_table(&self.validation)),
            );
        }
        t.insert("fmu".into(), Value::Table(f));
        if let Ok(Value::Table(s)) = Value::try_from(&self.solver) {
            t.insert("solver".into(), Value::Table(s));
        }
        t
    }

    /// The job as job-file TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_table()).unwrap_or_default()
    }
}
