//! Requirements on per-run figures (design §11): a job's `[[constraints]]`, each a bound on one
//! figure of the run report (`quadform simulate --json`, read by [`quadform_model::report`]'s
//! dotted-path accessor), aggregated over the runs of a run set.
//!
//! The search handles them as constraints, not as a weighted sum (Deb's feasibility rules): a
//! feasible point always beats an infeasible one, feasible points are ranked by their cost,
//! infeasible ones by their total violation. The search sees one number per point, the
//! [`merit`]: the cost when feasible (costs lie in [0, penalty]), else `penalty` plus the
//! violation, which orders points exactly as those rules do.
//!
//! A constraint's violation is relative to its bound (divided by |bound|, or by 1 for a zero
//! bound) so that figures of different units add up. A figure a run leaves undefined (null: a
//! step that never reached 90 %) or that a failed run never produced violates by +∞; in the
//! merit such a constraint counts [`UNDEFINED_VIOLATION`], above any finite violation.

use quadform_model::disturbance::DisturbanceKind;
use quadform_model::{Named, Scenario};
use serde::{Deserialize, Serialize};

use crate::job::Aggregation;

/// What the merit counts for a constraint whose figure is undefined (a relative violation of
/// 10⁹: no finite violation of a sensible bound comes near it).
pub const UNDEFINED_VIOLATION: f64 = 1e9;

/// Which side of the bound the figure must stay on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Sense {
    /// figure ≤ bound (the job file's `max = …`).
    Max,
    /// figure ≥ bound (`min = …`).
    Min,
}

impl Sense {
    /// `<=` or `>=`.
    pub fn symbol(self) -> &'static str {
        match self {
            Sense::Max => "<=",
            Sense::Min => ">=",
        }
    }
}

/// One `[[constraints]]` entry, checked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "ConstraintFile", try_from = "ConstraintFile")]
pub struct Constraint {
    /// Dotted path of a run-report figure, e.g. `aggregate.step.z.overshoot_pct`.
    pub figure: String,
    pub sense: Sense,
    /// The bound, in the figure's unit.
    pub bound: f64,
    /// Over the runs: `max` = every run must meet the bound (the worst run decides), `mean` =
    /// the mean figure must.
    pub aggregate: Aggregation,
    /// The cases it applies to; empty = every case of the run set.
    pub scenarios: Vec<DisturbanceKind>,
}

/// The job-file form of a constraint: exactly one of `max` and `min`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstraintFile {
    pub figure: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(default = "worst_run")]
    pub aggregate: Aggregation,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub scenarios: Vec<DisturbanceKind>,
}

fn worst_run() -> Aggregation {
    Aggregation::Max
}

impl From<Constraint> for ConstraintFile {
    fn from(c: Constraint) -> Self {
        let (max, min) = match c.sense {
            Sense::Max => (Some(c.bound), None),
            Sense::Min => (None, Some(c.bound)),
        };
        ConstraintFile {
            figure: c.figure,
            max,
            min,
            aggregate: c.aggregate,
            scenarios: c.scenarios,
        }
    }
}

impl TryFrom<ConstraintFile> for Constraint {
    type Error = String;

    fn try_from(f: ConstraintFile) -> Result<Self, String> {
        let (sense, bound) = match (f.max, f.min) {
            (Some(b), None) => (Sense::Max, b),
            (None, Some(b)) => (Sense::Min, b),
            _ => return Err("a constraint needs exactly one of `max` and `min`".into()),
        };
        Ok(Constraint {
            figure: f.figure,
            sense,
            bound,
            aggregate: f.aggregate,
            scenarios: f.scenarios,
        })
    }
}

impl Constraint {
    /// `aggregate.step.z.overshoot_pct <= 10 (max over runs)`.
    pub fn describe(&self) -> String {
        let over = match self.aggregate {
            Aggregation::Max => "every run",
            Aggregation::Mean => "mean over runs",
        };
        let cases = if self.scenarios.is_empty() {
            String::new()
        } else {
            let names: Vec<&str> = self.scenarios.iter().map(|k| k.name()).collect();
            format!(", {}", names.join(", "))
        };
        format!(
            "{} {} {} ({over}{cases})",
            self.figure,
            self.sense.symbol(),
            self.bound
        )
    }

    /// Whether the constraint applies to runs of case `kind`.
    pub fn applies_to(&self, kind: DisturbanceKind) -> bool {
        self.scenarios.is_empty() || self.scenarios.contains(&kind)
    }

    /// This constraint when no run could be made (a sampled plant the candidate cannot
    /// take): undefined, violated by +∞.
    pub fn unmeasured(&self) -> ConstraintCheck {
        let kinds: Vec<(DisturbanceKind, Option<f64>)> = match self.scenarios.first() {
            Some(k) => vec![(*k, None)],
            None => vec![(DisturbanceKind::Nominal, None)],
        };
        self.check(&kinds)
    }

    /// This constraint on the runs it applies to: `figures` holds each run's case and its
    /// figure (`None` = undefined or the run failed).
    pub fn check(&self, figures: &[(DisturbanceKind, Option<f64>)]) -> ConstraintCheck {
        let mine: Vec<Option<f64>> = figures
            .iter()
            .filter(|(k, _)| self.applies_to(*k))
            .map(|(_, f)| *f)
            .collect();
        let undefined = mine
            .iter()
            .filter(|f| f.is_none_or(|v| !v.is_finite()))
            .count();
        let value = if undefined > 0 || mine.is_empty() {
            None
        } else {
            let values = mine.iter().flatten().copied();
            Some(match (self.aggregate, self.sense) {
                (Aggregation::Mean, _) => values.sum::<f64>() / mine.len() as f64,
                (Aggregation::Max, Sense::Max) => values.fold(f64::NEG_INFINITY, f64::max),
                (Aggregation::Max, Sense::Min) => values.fold(f64::INFINITY, f64::min),
            })
        };
        let margin = value.map(|v| match self.sense {
            Sense::Max => self.bound - v,
            Sense::Min => v - self.bound,
        });
        let scale = if self.bound == 0.0 {
            1.0
        } else {
            self.bound.abs()
        };
        let violation = match margin {
            _ if mine.is_empty() => 0.0,
            Some(m) => (-m).max(0.0) / scale,
            None => f64::INFINITY,
        };
        ConstraintCheck {
            constraint: self.describe(),
            value,
            margin,
            violation,
            runs: mine.len(),
            undefined,
        }
    }
}

/// A constraint measured on a run set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintCheck {
    /// The constraint as [`Constraint::describe`] words it.
    pub constraint: String,
    /// The aggregated figure (`None` when a run left it undefined).
    pub value: Option<f64>,
    /// How far inside the bound the value is, in the figure's unit (negative: violated).
    pub margin: Option<f64>,
    /// Relative violation, ≥ 0; +∞ when undefined. Serialised as null when infinite.
    #[serde(serialize_with = "finite_or_null")]
    pub violation: f64,
    /// Runs it applies to.
    pub runs: usize,
    /// Of those, runs where the figure was undefined or the run failed.
    pub undefined: usize,
}

impl ConstraintCheck {
    /// Whether the constraint holds (a constraint that applies to no run holds).
    pub fn holds(&self) -> bool {
        self.violation == 0.0
    }
}

fn finite_or_null<S: serde::Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

/// Every constraint on a set of runs: each run's case and its constraint figures, in
/// constraint order.
pub fn check_all(
    constraints: &[Constraint],
    runs: &[(DisturbanceKind, Vec<Option<f64>>)],
) -> Vec<ConstraintCheck> {
    constraints
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let figures: Vec<(DisturbanceKind, Option<f64>)> = runs
                .iter()
                .map(|(k, f)| (*k, f.get(i).copied().flatten()))
                .collect();
            c.check(&figures)
        })
        .collect()
}

/// The total violation of a point's checks, as the search ranks it: finite violations add up,
/// an undefined one counts [`UNDEFINED_VIOLATION`].
pub fn ranked_violation(checks: &[ConstraintCheck]) -> f64 {
    checks
        .iter()
        .map(|c| c.violation.min(UNDEFINED_VIOLATION))
        .sum()
}

/// The one number the search minimises for a point of cost `cost` ∈ [0, penalty] and ranked
/// violation `violation` (see [`ranked_violation`]): the cost when feasible, else
/// `penalty + violation` — every infeasible point above every feasible one, infeasible points
/// ordered by their violation.
pub fn merit(cost: f64, violation: f64, penalty: f64) -> f64 {
    if violation > 0.0 {
        penalty + violation
    } else {
        cost
    }
}

/// Checks a job's constraints against its base scenario and training cases: each figure exists
/// in a run report, each bound is finite, each named case is a training case.
pub fn validate(
    constraints: &[Constraint],
    base: &Scenario,
    training: &[DisturbanceKind],
) -> Result<(), quadform_model::ConfigError> {
    use quadform_model::ConfigError;
    for (i, c) in constraints.iter().enumerate() {
        let field = |k: &str| format!("constraints[{i}].{k}");
        quadform_model::report::check_figure(base, &c.figure).map_err(|e| {
            ConfigError::new(
                field("figure"),
                format!("{:?}", c.figure),
                format!(
                    "must name a number of `quadform simulate --json` by dotted path \
                     (for example aggregate.step.z.overshoot_pct): {}",
                    e.allowed
                ),
            )
        })?;
        if !c.bound.is_finite() {
            let key = match c.sense {
                Sense::Max => "max",
                Sense::Min => "min",
            };
            return Err(ConfigError::new(
                field(key),
                c.bound,
                "must be a finite number",
            ));
        }
        for (j, k) in c.scenarios.iter().enumerate() {
            if !training.contains(k) {
                return Err(ConfigError::new(
                    format!("constraints[{i}].scenarios[{j}]"),
                    format!("\"{}\"", k.name()),
                    "must be one of the training cases (training.scenarios)",
                ));
            }
            if c.scenarios[..j].contains(k) {
                return Err(ConfigError::new(
                    format!("constraints[{i}].scenarios[{j}]"),
                    format!("\"{}\"", k.name()),
                    "is listed twice",
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use DisturbanceKind::{Nominal, Wind};

    fn at_most(bound: f64, aggregate: Aggregation) -> Constraint {
        Constraint {
            figure: "aggregate.step.z.overshoot_pct".into(),
            sense: Sense::Max,
            bound,
            aggregate,
            scenarios: vec![],
        }
    }

    /// Hand-computed: figures 8, 12 against ≤ 10 — the worst run violates by 2 (0.2 relative),
    /// the mean (10) holds with margin 0.
    #[test]
    fn worst_run_and_mean_aggregate_as_stated() {
        let runs = [(Nominal, Some(8.0)), (Wind, Some(12.0))];
        let worst = at_most(10.0, Aggregation::Max).check(&runs);
        assert_eq!(worst.value, Some(12.0));
        assert_eq!(worst.margin, Some(-2.0));
        assert!((worst.violation - 0.2).abs() < 1e-15);
        assert!(!worst.holds());
        let mean = at_most(10.0, Aggregation::Mean).check(&runs);
        assert_eq!(
            (mean.value, mean.margin, mean.violation),
            (Some(10.0), Some(0.0), 0.0)
        );
        assert!(mean.holds());
        // A lower bound: the smallest figure decides; 0.4 against ≥ 0.5 violates by 0.2.
        let min = Constraint {
            sense: Sense::Min,
            ..at_most(0.5, Aggregation::Max)
        };
        let c = min.check(&[(Nominal, Some(0.9)), (Wind, Some(0.4))]);
        assert_eq!(c.value, Some(0.4));
        assert!((c.violation - 0.2).abs() < 1e-15);
    }

    #[test]
    fn an_undefined_figure_violates_by_infinity_and_scenarios_filter_runs() {
        let runs = [(Nominal, Some(1.0)), (Wind, None)];
        let all = at_most(10.0, Aggregation::Mean).check(&runs);
        assert_eq!(
            (all.value, all.violation, all.undefined),
            (None, f64::INFINITY, 1)
        );
        let nominal_only = Constraint {
            scenarios: vec![Nominal],
            ..at_most(10.0, Aggregation::Max)
        };
        let c = nominal_only.check(&runs);
        assert_eq!((c.runs, c.violation), (1, 0.0));
        assert_eq!(
            serde_json::to_value(&all).unwrap()["violation"],
            serde_json::Value::Null
        );
    }

    /// Deb's rules through the merit: feasible beats infeasible whatever the costs, feasible
    /// points rank by cost, infeasible ones by violation, an undefined figure ranks last.
    #[test]
    fn merit_orders_points_by_the_feasibility_rules() {
        let penalty = 1000.0;
        let feasible_bad = merit(penalty, 0.0, penalty);
        let infeasible_good = merit(0.0, 1e-12, penalty);
        assert!(feasible_bad < infeasible_good);
        assert!(merit(0.3, 0.0, penalty) < merit(0.4, 0.0, penalty));
        assert!(merit(0.0, 0.1, penalty) < merit(0.0, 0.2, penalty));
        let undefined =
            ranked_violation(&[at_most(1.0, Aggregation::Max).check(&[(Nominal, None)])]);
        assert_eq!(undefined, UNDEFINED_VIOLATION);
        assert!(merit(0.0, 1e6, penalty) < merit(0.0, undefined, penalty));
    }

    #[test]
    fn the_file_form_needs_exactly_one_bound() {
        let both: Result<Constraint, _> =
            toml::from_str("figure = \"effort.energy\"\nmax = 1.0\nmin = 0.0\n");
        assert!(both
            .unwrap_err()
            .message()
            .contains("exactly one of `max` and `min`"));
        let c: Constraint =
            toml::from_str("figure = \"formation.min_distance\"\nmin = 0.5\n").unwrap();
        assert_eq!(
            (c.sense, c.bound, c.aggregate),
            (Sense::Min, 0.5, Aggregation::Max)
        );
        let back = toml::to_string(&c).unwrap();
        assert_eq!(toml::from_str::<Constraint>(&back).unwrap(), c);
    }
}
