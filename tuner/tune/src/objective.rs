//! Costs (design §11): runs a candidate scenario on a [`RunSet`], reduces each run to one figure
//! ([`Metric`]), normalises each scenario by the baseline PID on the same runs, and aggregates.
//! A run that diverged, crashed (panicked) or was invalid counts as `penalty` (normalised);
//! costs are always finite.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Arc;

use quadform_model::control::ControllerKind;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::metrics::Axes;
use quadform_model::{Named, Scenario};
use rayon::prelude::*;
use serde::Serialize;

use crate::constraint::{check_all, ranked_violation, Constraint, ConstraintCheck};
use crate::error::TuneError;
use crate::figures::{run_figure, RunFigures};
use crate::fmu_backend::FmuBackend;
use crate::job::{Aggregation, Backend, Job, Metric, RunSet};

/// What simulates a run: the in-process model or a QuadFormation FMU (the job's `backend`).
#[derive(Debug, Clone)]
pub enum Engine {
    Native,
    Fmu(Arc<FmuBackend>),
}

impl Engine {
    /// Opens the job's backend (the FMU once, shared by every run).
    pub fn open(backend: &Backend) -> Result<Engine, TuneError> {
        match backend {
            Backend::Native => Ok(Engine::Native),
            Backend::Fmu(p) => match FmuBackend::open(p) {
                Ok(f) => Ok(Engine::Fmu(Arc::new(f))),
                Err(message) => Err(TuneError::Backend {
                    path: p.clone(),
                    message,
                }),
            },
        }
    }

    /// Checks that the engine can run `base` at all (an FMU's fixed vehicle count, its
    /// start.toml), so a mismatch is found before any run.
    pub fn check(&self, base: &Scenario) -> Result<(), TuneError> {
        let Engine::Fmu(f) = self else {
            return Ok(());
        };
        if f.vehicles() != base.formation.count() {
            return Err(TuneError::VehicleCount {
                path: f.path().to_path_buf(),
                fmu: f.vehicles(),
                scenario: base.formation.count(),
            });
        }
        f.agrees(base).map_err(|message| TuneError::Backend {
            path: f.path().to_path_buf(),
            message,
        })
    }

    /// One run's per-axis RMSE, figure and the run-report figures at `paths` (the `fmu:`
    /// backend has none: a job with constraints is refused for it when read).
    fn run(&self, s: &Scenario, metric: Metric, paths: &[String]) -> Result<RunFigures, String> {
        match self {
            Engine::Native => run_figure(s, metric, paths),
            Engine::Fmu(f) => f.run(s, metric).map(|(rmse, figure)| RunFigures {
                rmse,
                figure,
                named: vec![None; paths.len()],
            }),
        }
    }
}

/// What one candidate costs.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Evaluation {
    /// The aggregate cost: finite, penalised when runs failed.
    pub cost: f64,
    /// Runs that diverged, crashed or were invalid.
    pub failures: usize,
    /// Normalised cost per scenario, in run-set order (empty for objectives without scenarios).
    pub scenarios: Vec<(String, f64)>,
    /// The job's constraints on these runs, in job order (empty without constraints).
    pub constraints: Vec<ConstraintCheck>,
}

impl Evaluation {
    /// Whether every constraint holds.
    pub fn feasible(&self) -> bool {
        self.constraints.iter().all(ConstraintCheck::holds)
    }

    /// The total violation as the search ranks it ([`ranked_violation`]); 0 when feasible.
    pub fn violation(&self) -> f64 {
        ranked_violation(&self.constraints)
    }
}

/// Anything the tuner can minimise over scenarios: the simulation cost, or (in tests) an
/// analytic function of the configuration.
pub trait Objective: Sync {
    /// The cost of one candidate scenario (the base with the free parameters applied).
    fn evaluate(&self, candidate: &Scenario) -> Evaluation;
}

/// One finished run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunOutcome {
    pub scenario: DisturbanceKind,
    pub seed: u64,
    /// `None` when the run diverged, crashed or was invalid; else the formation RMSE per axis.
    pub rmse: Option<Axes>,
    /// The run's figure of merit (`None` when failed).
    pub figure: Option<f64>,
    /// The figures the job's constraints name, in job order (`None` = undefined or failed).
    pub constrained: Vec<Option<f64>>,
    /// Why the run failed.
    pub failure: Option<String>,
}

/// One scenario of a run set: per-axis RMSE and the figure, means over its seeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioSummary {
    pub scenario: DisturbanceKind,
    /// Mean over the successful runs (NaN-free: zeros when every run failed).
    pub rmse: Axes,
    /// Mean figure over the successful runs.
    pub figure: f64,
    pub runs: usize,
    pub failures: usize,
    /// Every run's figure in seed order (`None` = failed).
    pub figures: Vec<Option<f64>>,
}

/// Runs `candidate` on every run of `set` (in parallel; results in run order).
pub fn run_set(
    engine: &Engine,
    candidate: &Scenario,
    set: &RunSet,
    metric: Metric,
    paths: &[String],
) -> Vec<RunOutcome> {
    set.runs()
        .par_iter()
        .map(|&(kind, seed)| run_one(engine, candidate, kind, seed, set.duration, metric, paths))
        .collect()
}

/// The constraints on a set of runs.
pub fn check_constraints(constraints: &[Constraint], runs: &[RunOutcome]) -> Vec<ConstraintCheck> {
    let figures: Vec<_> = runs
        .iter()
        .map(|r| (r.scenario, r.constrained.clone()))
        .collect();
    check_all(constraints, &figures)
}

/// Summaries per scenario of a run set's outcomes.
pub fn summarise(set: &RunSet, runs: &[RunOutcome]) -> Vec<ScenarioSummary> {
    set.scenarios
        .iter()
        .map(|&k| {
            let mine: Vec<&RunOutcome> = runs.iter().filter(|r| r.scenario == k).collect();
            let ok: Vec<&RunOutcome> = mine
                .iter()
                .copied()
                .filter(|r| r.figure.is_some())
                .collect();
            let n = ok.len().max(1) as f64;
            let sum = ok.iter().fold(Axes::default(), |a, r| {
                let x = r.rmse.unwrap_or_default();
                Axes {
                    x: a.x + x.x,
                    y: a.y + x.y,
                    z: a.z + x.z,
                }
            });
            ScenarioSummary {
                scenario: k,
                rmse: sum.map(|v| v / n),
                figure: ok.iter().filter_map(|r| r.figure).sum::<f64>() / n,
                runs: mine.len(),
                failures: mine.len() - ok.len(),
                figures: mine.iter().map(|r| r.figure).collect(),
            }
        })
        .collect()
}

/// Normalised scenario costs and their aggregate: scenario cost = mean over its runs of
/// figure / baseline (a failed run counts `penalty`), aggregate = mean or max over scenarios.
pub fn normalised_cost(
    summaries: &[ScenarioSummary],
    baseline: &[f64],
    aggregation: Aggregation,
    penalty: f64,
) -> Evaluation {
    let mut scenarios = Vec::with_capacity(summaries.len());
    let mut failures = 0;
    for (s, &b) in summaries.iter().zip(baseline) {
        let total: f64 = s
            .figures
            .iter()
            .map(|f| match f {
                Some(v) if v.is_finite() => (v / b).min(penalty),
                _ => penalty,
            })
            .sum();
        failures += s.failures;
        scenarios.push((s.scenario.name().to_string(), total / s.runs.max(1) as f64));
    }
    let values = scenarios.iter().map(|(_, v)| *v);
    let cost = match aggregation {
        Aggregation::Mean => values.sum::<f64>() / scenarios.len().max(1) as f64,
        Aggregation::Max => values.fold(f64::NEG_INFINITY, f64::max),
    };
    Evaluation {
        cost: if cost.is_finite() { cost } else { penalty },
        failures,
        scenarios,
        constraints: Vec::new(),
    }
}

/// One run of `candidate` on case `kind` with `seed` for `duration` seconds.
pub fn run_one(
    engine: &Engine,
    candidate: &Scenario,
    kind: DisturbanceKind,
    seed: u64,
    duration: f64,
    metric: Metric,
    paths: &[String],
) -> RunOutcome {
    let mut s = candidate.clone();
    s.disturbance.kind = kind;
    s.seed = seed;
    s.duration = duration;
    let fail = |why: String| RunOutcome {
        scenario: kind,
        seed,
        rmse: None,
        figure: None,
        constrained: vec![None; paths.len()],
        failure: Some(why),
    };
    let result = catch_unwind(AssertUnwindSafe(|| engine.run(&s, metric, paths)));
    match result {
        Ok(Ok(RunFigures {
            rmse,
            figure,
            named,
        })) if figure.is_finite() && [rmse.x, rmse.y, rmse.z].iter().all(|v| v.is_finite()) => {
            RunOutcome {
                scenario: kind,
                seed,
                rmse: Some(rmse),
                figure: Some(figure),
                constrained: named,
                failure: None,
            }
        }
        Ok(Ok(_)) => fail("non-finite metric".into()),
        Ok(Err(why)) => fail(why),
        Err(_) => fail("the simulation panicked".into()),
    }
}

/// The simulation cost of a job: the training runs, normalised by the baseline PID.
#[derive(Debug, Clone)]
pub struct SimObjective {
    pub engine: Engine,
    pub set: RunSet,
    pub metric: Metric,
    pub aggregation: Aggregation,
    pub penalty: f64,
    /// The baseline PID's mean figure per scenario of `set`.
    pub baseline: Vec<f64>,
    /// The baseline PID's summaries on `set`.
    pub baseline_summary: Vec<ScenarioSummary>,
    /// The job's constraints (checked on every candidate's runs).
    pub constraints: Vec<Constraint>,
    /// Their figures' paths, in order.
    pub paths: Vec<String>,
    /// The constraints on the baseline PID's runs.
    pub baseline_constraints: Vec<ConstraintCheck>,
}

impl SimObjective {
    /// Measures the baseline PID (the base scenario with controller = pid) on `set` with
    /// `engine` (see [`Engine::open`]).
    pub fn new(
        job: &Job,
        engine: &Engine,
        base: &Scenario,
        set: &RunSet,
    ) -> Result<SimObjective, TuneError> {
        let mut pid = base.clone();
        pid.controller = ControllerKind::Pid;
        let paths: Vec<String> = job.constraints.iter().map(|c| c.figure.clone()).collect();
        let runs = run_set(engine, &pid, set, job.cost.metric, &paths);
        if let Some(bad) = runs.iter().find(|r| r.figure.is_none_or(|f| f <= 0.0)) {
            return Err(TuneError::Runtime(format!(
                "the baseline PID cannot normalise the cost: {} seed {}: {}",
                bad.scenario.name(),
                bad.seed,
                bad.failure.as_deref().unwrap_or("zero figure")
            )));
        }
        let summary = summarise(set, &runs);
        Ok(SimObjective {
            engine: engine.clone(),
            set: set.clone(),
            metric: job.cost.metric,
            aggregation: job.cost.aggregate,
            penalty: job.cost.penalty,
            baseline: summary.iter().map(|s| s.figure).collect(),
            baseline_summary: summary,
            baseline_constraints: check_constraints(&job.constraints, &runs),
            constraints: job.constraints.clone(),
            paths,
        })
    }

    /// Summaries and cost of one candidate.
    pub fn assess(&self, candidate: &Scenario) -> (Vec<ScenarioSummary>, Evaluation) {
        let runs = run_set(&self.engine, candidate, &self.set, self.metric, &self.paths);
        let summary = summarise(&self.set, &runs);
        let mut eval = normalised_cost(&summary, &self.baseline, self.aggregation, self.penalty);
        eval.constraints = check_constraints(&self.constraints, &runs);
        (summary, eval)
    }
}

impl Objective for SimObjective {
    fn evaluate(&self, candidate: &Scenario) -> Evaluation {
        self.assess(candidate).1
    }
}
