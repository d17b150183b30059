//! Robustness to the plant (design §11): a job's `[uncertainty]` names plant settings with a
//! spread; each candidate runs on K sampled plants (the same samples for every candidate), each
//! sample's cost normalised by the baseline PID on that plant, and the costs aggregate by their
//! mean, their worst case or a CVaR level. Validation draws fresh samples from another stream.
//!
//! Samples are drawn once per job from a ChaCha8 generator seeded by `seed` and the run set
//! (training or validation), factor by factor in key order, so they never depend on the thread
//! count, and each is validated as a scenario before any run.

use std::collections::BTreeMap;

use quadform_model::names::Choice;
use quadform_model::{ConfigError, Named, Scenario};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::constraint::ConstraintCheck;
use crate::objective::{Evaluation, Objective, SimObjective};

/// How the per-sample costs combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RobustAggregate {
    /// The mean over the samples.
    Mean,
    /// The largest sample cost.
    Worst,
    /// The mean of the worst ⌈level·K⌉ sample costs (conditional value at risk).
    Cvar,
}

impl Named for RobustAggregate {
    const WHAT: &'static str = "robust aggregate";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: RobustAggregate::Mean,
            name: "mean",
            help: "mean over the sampled plants",
        },
        Choice {
            value: RobustAggregate::Worst,
            name: "worst",
            help: "the worst sampled plant",
        },
        Choice {
            value: RobustAggregate::Cvar,
            name: "cvar",
            help: "mean of the worst `level` share of the sampled plants",
        },
    ];
}

/// The spread of one uncertain setting: exactly one of its keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spread {
    /// Uniform within ±relative·nominal; (0, 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative: Option<f64>,
    /// Uniform in [lower, upper], in the setting's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// Normal around the nominal with this standard deviation relative to it, truncated at
    /// ±3σ; (0, 0.3].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sd_relative: Option<f64>,
}

/// `[uncertainty]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintySettings {
    /// Sampled plants per candidate on the training runs (default 8; [1, 1000]).
    #[serde(default = "default_samples")]
    pub samples: usize,
    /// Fresh sampled plants for the validation (default 16; [1, 1000]).
    #[serde(default = "default_validation_samples")]
    pub validation_samples: usize,
    /// Seed of the plant samples (default 1).
    #[serde(default = "one")]
    pub seed: u64,
    /// How the sample costs combine (default worst).
    #[serde(default = "worst")]
    pub aggregate: RobustAggregate,
    /// CVaR level, the share of worst samples averaged (default 0.25; (0, 1]).
    #[serde(default = "quarter")]
    pub level: f64,
    /// Uncertain settings by dotted scenario key (`plant.m`, `plant.ixx`, `plant.k`, …).
    pub parameters: BTreeMap<String, Spread>,
}

fn default_samples() -> usize {
    8
}
fn default_validation_samples() -> usize {
    16
}
fn one() -> u64 {
    1
}
fn worst() -> RobustAggregate {
    RobustAggregate::Worst
}
fn quarter() -> f64 {
    0.25
}

/// The base value of a numeric scenario key (`None`: no such key, or not a number).
fn nominal(base: &Scenario, key: &str) -> Option<f64> {
    base.get(key)
        .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)))
}

/// One sampled plant: the settings it changes.
pub type Sample = Vec<(String, toml::Value)>;

/// Which stream a set of samples comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    Training,
    Validation,
}

impl UncertaintySettings {
    /// Checks counts, levels and every spread against `base` (each key a number there), and
    /// that every sample of both streams is a valid scenario.
    pub fn validate(&self, base: &Scenario) -> Result<(), ConfigError> {
        let within = |key: &str, v: f64, lo: f64, hi: f64, allowed: &str| {
            if v.is_finite() && v > lo && v <= hi {
                Ok(())
            } else {
                Err(ConfigError::new(format!("uncertainty.{key}"), v, allowed))
            }
        };
        for (key, n) in [
            ("samples", self.samples),
            ("validation_samples", self.validation_samples),
        ] {
            if !(1..=1000).contains(&n) {
                return Err(ConfigError::new(
                    format!("uncertainty.{key}"),
                    n,
                    "must be an integer in [1, 1000]",
                ));
            }
        }
        within("level", self.level, 0.0, 1.0, "must be in (0, 1]")?;
        if self.parameters.is_empty() {
            return Err(ConfigError::new(
                "uncertainty.parameters",
                "{}",
                "must name at least one setting (for example \"plant.m\" = { relative = 0.1 })",
            ));
        }
        for (key, spread) in &self.parameters {
            let field = format!("uncertainty.parameters.\"{key}\"");
            let Some(nominal) = nominal(base, key) else {
                return Err(ConfigError::new(
                    &field,
                    key,
                    "must be a numeric scenario key (for example plant.m, plant.ixx, plant.k)",
                ));
            };
            if nominal == 0.0 && spread.range.is_none() {
                return Err(ConfigError::new(
                    &field,
                    nominal,
                    "is 0 at the base: a relative spread cannot move it (give a range)",
                ));
            }
            match (spread.relative, spread.range, spread.sd_relative) {
                (Some(r), None, None) => within(
                    &format!("parameters.\"{key}\".relative"),
                    r,
                    0.0,
                    0.999,
                    "must be in (0, 1)",
                )?,
                (None, Some([lo, hi]), None) => {
                    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                        return Err(ConfigError::new(
                            format!("{field}.range"),
                            format!("[{lo}, {hi}]"),
                            "must be [lower, upper] with lower < upper",
                        ));
                    }
                }
                (None, None, Some(sd)) => within(
                    &format!("parameters.\"{key}\".sd_relative"),
                    sd,
                    0.0,
                    0.3,
                    "must be in (0, 0.3]",
                )?,
                _ => {
                    return Err(ConfigError::new(
                        &field,
                        "(table)",
                        "needs exactly one of relative, range, sd_relative",
                    ))
                }
            }
        }
        for stream in [Stream::Training, Stream::Validation] {
            for (i, sample) in self.draw(base, stream).iter().enumerate() {
                base.with_settings(sample).map_err(|e| {
                    ConfigError::new(
                        "uncertainty.parameters",
                        format!("{stream:?} sample {}", i + 1),
                        format!("draws an invalid plant: {e}"),
                    )
                })?;
            }
        }
        Ok(())
    }

    /// The samples of `stream`, in order (the base's value is the nominal of a relative
    /// spread).
    pub fn draw(&self, base: &Scenario, stream: Stream) -> Vec<Sample> {
        let (n, salt) = match stream {
            Stream::Training => (self.samples, 0x7261_696e),
            Stream::Validation => (self.validation_samples, 0x7661_6c69),
        };
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ (salt << 20));
        (0..n)
            .map(|_| {
                self.parameters
                    .iter()
                    .map(|(key, spread)| {
                        let nominal = nominal(base, key).unwrap_or(0.0);
                        let value = match (spread.relative, spread.range, spread.sd_relative) {
                            (Some(r), _, _) => {
                                nominal * (1.0 + r * (2.0 * rng.random::<f64>() - 1.0))
                            }
                            (_, Some([lo, hi]), _) => lo + (hi - lo) * rng.random::<f64>(),
                            (_, _, Some(sd)) => {
                                let z: f64 = StandardNormal.sample(&mut rng);
                                nominal * (1.0 + sd * z.clamp(-3.0, 3.0))
                            }
                            _ => nominal,
                        };
                        (key.clone(), toml::Value::Float(value))
                    })
                    .collect()
            })
            .collect()
    }
}

/// The aggregate of per-sample costs.
pub fn aggregate(costs: &[f64], how: RobustAggregate, level: f64) -> f64 {
    match how {
        RobustAggregate::Mean => costs.iter().sum::<f64>() / costs.len().max(1) as f64,
        RobustAggregate::Worst => costs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        RobustAggregate::Cvar => {
            let mut sorted = costs.to_vec();
            sorted.sort_by(|a, b| b.total_cmp(a));
            let k = ((level * costs.len() as f64).ceil() as usize).clamp(1, costs.len().max(1));
            sorted[..k.min(sorted.len())].iter().sum::<f64>() / k as f64
        }
    }
}

/// One sampled plant's objective: its settings and the simulation cost on that plant,
/// normalised by the baseline PID on the same plant.
#[derive(Debug, Clone)]
pub struct Member {
    pub sample: Sample,
    pub objective: SimObjective,
}

/// A candidate's cost over sampled plants.
#[derive(Debug, Clone)]
pub struct RobustObjective {
    pub members: Vec<Member>,
    pub aggregate: RobustAggregate,
    pub level: f64,
    pub penalty: f64,
    /// The job's constraints (a sample the candidate cannot take violates each by +∞).
    pub constraints: Vec<crate::constraint::Constraint>,
}

/// What a candidate costs on each sampled plant, and the aggregate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustEvaluation {
    /// Per sample, in sample order.
    pub costs: Vec<f64>,
    pub mean: f64,
    pub worst: f64,
    /// The job's aggregate of `costs`.
    pub cost: f64,
    /// Every constraint of the job holds on every sampled plant (true without constraints).
    pub feasible: bool,
}

impl RobustObjective {
    /// Each sample of `samples` applied to `candidate`, measured by its member.
    pub fn assess(&self, candidate: &Scenario) -> (RobustEvaluation, Vec<Evaluation>) {
        let evals: Vec<Evaluation> = self
            .members
            .par_iter()
            .map(|m| match candidate.with_settings(&m.sample) {
                Ok(plant) => m.objective.assess(&plant).1,
                Err(_) => Evaluation {
                    cost: self.penalty,
                    failures: 1,
                    constraints: self.constraints.iter().map(|c| c.unmeasured()).collect(),
                    ..Evaluation::default()
                },
            })
            .collect();
        let costs: Vec<f64> = evals.iter().map(|e| e.cost).collect();
        let summary = RobustEvaluation {
            mean: aggregate(&costs, RobustAggregate::Mean, 1.0),
            worst: aggregate(&costs, RobustAggregate::Worst, 1.0),
            cost: aggregate(&costs, self.aggregate, self.level),
            costs,
            feasible: evals.iter().all(Evaluation::feasible),
        };
        (summary, evals)
    }
}

/// Per constraint, the check of the sample where it is violated most (a constraint must hold
/// on every sampled plant).
pub fn worst_checks(evals: &[Evaluation]) -> Vec<ConstraintCheck> {
    let Some(first) = evals.first() else {
        return Vec::new();
    };
    (0..first.constraints.len())
        .map(|i| {
            evals
                .iter()
                .map(|e| &e.constraints[i])
                .fold(&first.constraints[i], |a, b| {
                    if b.violation > a.violation {
                        b
                    } else {
                        a
                    }
                })
                .clone()
        })
        .collect()
}

impl Objective for RobustObjective {
    fn evaluate(&self, candidate: &Scenario) -> Evaluation {
        let (summary, evals) = self.assess(candidate);
        Evaluation {
            cost: if summary.cost.is_finite() {
                summary.cost
            } else {
                self.penalty
            },
            failures: evals.iter().map(|e| e.failures).sum(),
            scenarios: summary
                .costs
                .iter()
                .enumerate()
                .map(|(i, c)| (format!("plant{}", i + 1), *c))
                .collect(),
            constraints: worst_checks(&evals),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand-computed: costs 1, 4, 2, 3 — mean 2.5, worst 4, CVaR at 0.5 = (4 + 3)/2, CVaR at
    /// 0.3 takes ⌈1.2⌉ = 2 samples too, at 0.25 one.
    #[test]
    fn aggregates_are_mean_worst_and_cvar() {
        let c = [1.0, 4.0, 2.0, 3.0];
        assert_eq!(aggregate(&c, RobustAggregate::Mean, 1.0), 2.5);
        assert_eq!(aggregate(&c, RobustAggregate::Worst, 1.0), 4.0);
        assert_eq!(aggregate(&c, RobustAggregate::Cvar, 0.5), 3.5);
        assert_eq!(aggregate(&c, RobustAggregate::Cvar, 0.3), 3.5);
        assert_eq!(aggregate(&c, RobustAggregate::Cvar, 0.25), 4.0);
        assert_eq!(aggregate(&c, RobustAggregate::Cvar, 1.0), 2.5);
    }

    fn settings(text: &str) -> UncertaintySettings {
        toml::from_str(text).unwrap()
    }

    /// Samples stay within their spread, are reproducible, and the validation stream differs.
    #[test]
    fn samples_are_seeded_bounded_and_streams_differ() {
        let base = Scenario::default();
        let u = settings(
            "samples = 50\n[parameters]\n\"plant.m\" = { relative = 0.1 }\n\
             \"plant.ixx\" = { range = [0.004, 0.005] }\n",
        );
        let m0 = base.plant.m;
        let a = u.draw(&base, Stream::Training);
        assert_eq!(a, u.draw(&base, Stream::Training));
        assert_ne!(a[0], u.draw(&base, Stream::Validation)[0]);
        assert_eq!(a.len(), 50);
        for s in &a {
            let ixx = s[0].1.as_float().unwrap();
            let m = s[1].1.as_float().unwrap();
            assert_eq!((s[0].0.as_str(), s[1].0.as_str()), ("plant.ixx", "plant.m"));
            assert!((0.004..=0.005).contains(&ixx), "{ixx}");
            assert!((m - m0).abs() <= 0.1 * m0 + 1e-15, "{m}");
        }
        u.validate(&base).unwrap();
    }
}

impl RobustObjective {
    /// The objective of `job` on `set` over the samples of `stream`: each sample's baseline
    /// PID measured on its own plant.
    pub fn new(
        job: &crate::job::Job,
        engine: &crate::objective::Engine,
        base: &Scenario,
        set: &crate::job::RunSet,
        stream: Stream,
    ) -> Result<Option<RobustObjective>, crate::TuneError> {
        let Some(u) = &job.uncertainty else {
            return Ok(None);
        };
        let members = u
            .draw(base, stream)
            .into_par_iter()
            .map(|sample| {
                let plant = base.with_settings(&sample)?;
                let objective = SimObjective::new(job, engine, &plant, set)?;
                Ok(Member { sample, objective })
            })
            .collect::<Result<Vec<_>, crate::TuneError>>()?;
        Ok(Some(RobustObjective {
            members,
            aggregate: u.aggregate,
            level: u.level,
            penalty: job.cost.penalty,
            constraints: job.constraints.clone(),
        }))
    }
}

/// The start and the result measured on the sampled plants of both run sets.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustReport {
    pub aggregate: RobustAggregate,
    pub level: f64,
    /// The training samples' settings, in order.
    pub training_samples: Vec<Sample>,
    pub validation_samples: Vec<Sample>,
    pub training: RobustSide,
    pub validation: RobustSide,
}

/// The start (`before`) and the result (`after`) on one set of sampled plants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustSide {
    pub before: RobustEvaluation,
    pub after: RobustEvaluation,
}

impl RobustReport {
    /// `before` and `after` on the training objective and on the validation one.
    pub fn of(
        training: &RobustObjective,
        validation: &RobustObjective,
        before: &Scenario,
        after: &Scenario,
    ) -> RobustReport {
        let side = |o: &RobustObjective| RobustSide {
            before: o.assess(before).0,
            after: o.assess(after).0,
        };
        let samples = |o: &RobustObjective| o.members.iter().map(|m| m.sample.clone()).collect();
        RobustReport {
            aggregate: training.aggregate,
            level: training.level,
            training_samples: samples(training),
            validation_samples: samples(validation),
            training: side(training),
            validation: side(validation),
        }
    }

    /// The robustness section of `report.md`.
    pub fn markdown(&self, s: &mut String) {
        use std::fmt::Write as _;
        let how = match self.aggregate {
            RobustAggregate::Cvar => format!("cvar at level {}", self.level),
            a => a.name().to_string(),
        };
        let _ = writeln!(
            s,
            "\n## Robustness over sampled plants (cost aggregated by {how})\n"
        );
        let _ = writeln!(
            s,
            "Each sample's cost is normalised by the PID on the same plant. {} training and {} \
             fresh validation samples.\n",
            self.training_samples.len(),
            self.validation_samples.len()
        );
        let _ = writeln!(
            s,
            "| samples | start mean | start worst | tuned mean | tuned worst |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for (name, side) in [
            ("training", &self.training),
            ("validation (fresh)", &self.validation),
        ] {
            let _ = writeln!(
                s,
                "| {name} | {:.4} | {:.4} | {:.4} | {:.4} |",
                side.before.mean, side.before.worst, side.after.mean, side.after.worst
            );
        }
        for (name, side) in [
            ("training", &self.training),
            ("validation", &self.validation),
        ] {
            if !side.after.feasible {
                let _ = writeln!(
                    s,
                    "\n**The tuned point violates a constraint on a {name} sample plant.**"
                );
            }
        }
        if self.validation.after.worst > self.validation.before.worst {
            let _ = writeln!(
                s,
                "\n**The tuned point's validation worst case ({:.4}) is worse than the start's \
                 ({:.4}).**",
                self.validation.after.worst, self.validation.before.worst
            );
        }
    }
}
