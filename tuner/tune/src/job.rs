//! The tuning job (design §11, §18): one validated [`Job`] and its settings. Reading, defaults
//! and validation of the TOML file are [`crate::job_file`]'s.
//!
//! The job's `Serialize` form (keys, order, number kinds) is its identity: it feeds
//! [`crate::identity::job_hash`], which names checkpoints and appears in every report, so a
//! change to it is a change of every job's hash.

use std::path::PathBuf;

use quadform_model::control::ControllerKind;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::names::Choice;
use quadform_model::preset::Preset;
use quadform_model::{ConfigError, Named, Scenario};
use serde::{Deserialize, Serialize};

use crate::constraint::Constraint;
use crate::space::{GroupSpec, Space};
use crate::uncertainty::UncertaintySettings;

/// Where candidates are simulated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Backend {
    /// In process, through `quadform_model::Simulation`.
    Native,
    /// Through a QuadFormation.fmu loaded by the FMI importer.
    Fmu(PathBuf),
}

impl Backend {
    /// The job-file spelling: `native` or `fmu:PATH`.
    pub fn spelling(&self) -> String {
        match self {
            Backend::Native => "native".into(),
            Backend::Fmu(p) => format!("fmu:{}", p.display()),
        }
    }

    /// Reads the job-file spelling; `None` for anything else (`fmu:` needs a path).
    pub fn parse(s: &str) -> Option<Backend> {
        match s.strip_prefix("fmu:") {
            _ if s == "native" => Some(Backend::Native),
            Some(p) if !p.is_empty() => Some(Backend::Fmu(PathBuf::from(p))),
            _ => None,
        }
    }
}

impl Serialize for Backend {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.spelling())
    }
}

impl<'de> Deserialize<'de> for Backend {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        Backend::parse(&s).ok_or_else(|| {
            serde::de::Error::custom(format!("{s:?} is neither \"native\" nor \"fmu:PATH\""))
        })
    }
}

/// The per-run figure of merit, averaged over vehicles and axes x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    /// The formation RMSE (mean of the per-vehicle RMSEs), m.
    Rmse,
    /// ∫₀ᵀ |e| dt, m·s.
    Iae,
    /// ∫₀ᵀ e² dt, m²·s.
    Ise,
    /// ∫₀ᵀ t |e| dt, m·s².
    Itae,
}

impl Named for Metric {
    const WHAT: &'static str = "cost metric";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: Metric::Rmse,
            name: "rmse",
            help: "formation RMSE, m",
        },
        Choice {
            value: Metric::Iae,
            name: "iae",
            help: "∫|e| dt, m·s",
        },
        Choice {
            value: Metric::Ise,
            name: "ise",
            help: "∫e² dt, m²·s",
        },
        Choice {
            value: Metric::Itae,
            name: "itae",
            help: "∫t|e| dt, m·s²",
        },
    ];
}

/// How scenario costs combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Aggregation {
    Mean,
    Max,
}

impl Named for Aggregation {
    const WHAT: &'static str = "cost aggregation";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: Aggregation::Mean,
            name: "mean",
            help: "mean of the scenario costs",
        },
        Choice {
            value: Aggregation::Max,
            name: "max",
            help: "largest scenario cost",
        },
    ];
}

/// `[cost]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostSettings {
    /// Per-run figure (default rmse).
    pub metric: Metric,
    /// Mean (default) or max of the baseline-normalised scenario costs.
    pub aggregate: Aggregation,
    /// Normalised cost of a diverged, crashed or invalid run (default 1000; [1, 1e12]).
    pub penalty: f64,
}

/// `[training]` or `[validation]`: the runs a cost is measured on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSet {
    /// Disturbance cases, in order (non-empty, no repeats).
    pub scenarios: Vec<DisturbanceKind>,
    /// Noise seeds (non-empty); `nominal` runs once with the first.
    pub seeds: Vec<u64>,
    /// Simulated time per run, s; [0.001, 3600].
    pub duration: f64,
}

impl RunSet {
    /// The (case, seed) pairs of this set, in evaluation order.
    pub fn runs(&self) -> Vec<(DisturbanceKind, u64)> {
        let mut out = Vec::new();
        for &k in &self.scenarios {
            if k == DisturbanceKind::Nominal {
                out.push((k, self.seeds[0]));
            } else {
                out.extend(self.seeds.iter().map(|&s| (k, s)));
            }
        }
        out
    }
}

/// `[solver]`: particle swarm then Nelder–Mead on the normalised box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSettings {
    /// Swarm size (default 12; [2, 1000]).
    pub particles: usize,
    /// Share of `max_evals` for the swarm (default 0.75; [0, 1]).
    pub pso_fraction: f64,
    /// Inertia weight (default 1/(2 ln 2)); [0, 10].
    pub inertia: f64,
    /// Cognitive weight (default 0.5 + ln 2); [0, 10].
    pub cognitive: f64,
    /// Social weight (default 0.5 + ln 2); [0, 10].
    pub social: f64,
    /// Initial simplex edge, normalised units (default 0.1; [1e-6, 0.5]).
    pub nm_step: f64,
    /// Nelder–Mead stops when the standard deviation of its simplex costs falls below this
    /// (default 1e-6; [0, 1e6]).
    pub nm_tolerance: f64,
    /// Nelder–Mead starts (default 1; [0, 100]); 0 = swarm only.
    pub starts: usize,
    /// Minimum max-norm distance between starts, normalised units (default 0.1; [0, 1]).
    pub separation: f64,
    /// Weight of the squared distance outside the box in the polish (default 10; [0, 1e12]).
    pub bounds_weight: f64,
}

/// The range of a numeric job setting.
#[derive(Debug, Clone, Copy)]
pub enum Range {
    /// An integer in [lo, hi].
    Integer(u64, u64),
    /// A finite number in [lo, hi].
    Real(f64, f64),
}

/// Every numeric setting of the job file with its range: the one source of the checks and of
/// the wording of a value of the wrong type.
pub const RANGES: [(&str, Range); 16] = [
    ("seed", Range::Integer(0, i64::MAX as u64)),
    ("max_evals", Range::Integer(1, 10_000_000)),
    ("time_limit", Range::Real(0.0, 1e9)),
    ("cost.penalty", Range::Real(1.0, 1e12)),
    ("training.duration", Range::Real(1e-3, 3600.0)),
    ("validation.duration", Range::Real(1e-3, 3600.0)),
    ("solver.particles", Range::Integer(2, 1000)),
    ("solver.pso_fraction", Range::Real(0.0, 1.0)),
    ("solver.inertia", Range::Real(0.0, 10.0)),
    ("solver.cognitive", Range::Real(0.0, 10.0)),
    ("solver.social", Range::Real(0.0, 10.0)),
    ("solver.nm_step", Range::Real(1e-6, 0.5)),
    ("solver.nm_tolerance", Range::Real(0.0, 1e6)),
    ("solver.starts", Range::Integer(0, 100)),
    ("solver.separation", Range::Real(0.0, 1.0)),
    ("solver.bounds_weight", Range::Real(0.0, 1e12)),
];

impl Range {
    /// What a value of this range must be.
    pub fn wording(self) -> String {
        match self {
            Range::Integer(lo, hi) => format!("must be an integer in [{lo}, {hi}]"),
            Range::Real(lo, hi) => format!("must be a number in [{lo}, {hi}]"),
        }
    }
}

/// A validated tuning job.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Job {
    pub controller: ControllerKind,
    /// Seed of the search.
    pub seed: u64,
    /// Evaluation budget (≥ solver.particles).
    pub max_evals: u64,
    /// Wall-time limit of the search, s (`None` = none); not part of the job's identity.
    #[serde(skip)]
    pub time_limit: Option<f64>,
    pub backend: Backend,
    /// The preset every run starts from (default `paper`); the search starts at its values.
    #[serde(skip_serializing_if = "is_paper")]
    pub preset: Preset,
    /// Scenario patch over the preset.
    pub base: toml::Table,
    pub cost: CostSettings,
    pub training: RunSet,
    pub validation: RunSet,
    pub solver: SolverSettings,
    /// The free set, one entry per group in [`crate::space::Group`] order.
    pub params: Vec<GroupSpec>,
    /// Requirements on per-run figures (none: the job is unconstrained, and its identity is
    /// what it was before constraints existed).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub constraints: Vec<Constraint>,
    /// Sampled plants every candidate runs on (none: the base plant only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<UncertaintySettings>,
}

fn is_paper(p: &Preset) -> bool {
    *p == Preset::Paper
}

impl Job {
    /// The scenario every run starts from: the job's preset with `[base]` applied.
    pub fn base_scenario(&self) -> Result<Scenario, ConfigError> {
        Scenario::from_table_over(&self.preset.scenario()?, self.base.clone())
            .map_err(|e| e.within("base"))
    }

    /// The search space of this job's free set around `base`.
    pub fn space(&self, base: &Scenario) -> Result<Space, ConfigError> {
        Space::new(self.controller, &self.params, base)
    }
}
