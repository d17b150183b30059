//! A job with `objectives` (design §11): a Pareto front instead of one point. NSGA-II
//! ([`crate::pareto::Nsga2`]) searches the job's normalised box; each point scores the listed
//! objectives on the training runs — `cost` (the job's normalised cost, also spelled by its
//! metric's name, e.g. `rmse`) or a run-report figure by dotted path, averaged over the runs
//! (a run that leaves it undefined makes it +∞) — with the job's constraints as its violation.
//! With `[uncertainty]` every objective is the job's robust aggregate over the sampled plants
//! (mean, worst case or CVaR of the per-plant values) and a constraint's violation is its
//! worst over the plants.
//!
//! One generation is one batch (evaluated in parallel, recorded in population order); after
//! each, the solver and its population are checkpointed (`front-<hash>.bin`: magic bytes,
//! then postcard, exact floats, written whole), so `--resume` continues bit for bit and `--time-limit` stops after the
//! generation that passes it. The budget: ⌊max_evals / population⌋ − 1 generations after the
//! initial population (`solver.particles` members, rounded up to even).
//!
//! The picked point (`--pick`): `knee` (default), the front member closest to the ideal point
//! once every objective is scaled to [0, 1] over the front, or `weights:w1,w2[,w3]`, the
//! member of least Σ wᵢ·scaled fᵢ. Ties go to the lower population index.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use argmin::core::{
    CostFunction, Error as ArgminError, PopulationState, Problem, Solver, State as _,
};
use quadform_model::{Named, Scenario};
use serde::{Deserialize, Serialize};

use crate::checkpoint::SearchStatus;
use crate::constraint::ranked_violation;
use crate::error::{Refusal, TuneError};
use crate::job::Job;
use crate::objective::{Evaluation, RunOutcome, SimObjective};
use crate::pareto::{constrained_fronts, Individual, Nsga2, Objectives, State};
use crate::search::{Outcome, RunOptions};
use crate::space::Space;
use crate::uncertainty::{aggregate, worst_checks, RobustObjective};
use rayon::prelude::*;

/// Version of the front checkpoint's layout.
const FRONT_CHECKPOINT_VERSION: u32 = 1;
const MAGIC: &[u8; 8] = b"QFFRONT\x01";

/// Which member of the front is packaged as the result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Pick {
    /// Closest to the ideal point, objectives scaled to [0, 1] over the front.
    Knee,
    /// Least weighted sum of the scaled objectives.
    Weights(Vec<f64>),
}

impl Pick {
    /// Reads `knee` or `weights:w1,w2[,w3]` (non-negative, not all zero).
    pub fn parse(s: &str) -> Result<Pick, String> {
        if s == "knee" {
            return Ok(Pick::Knee);
        }
        let Some(list) = s.strip_prefix("weights:") else {
            return Err(format!("{s:?}: must be \"knee\" or \"weights:w1,w2[,w3]\""));
        };
        let w: Vec<f64> = list
            .split(',')
            .map(|t| t.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("{s:?}: weights must be numbers"))?;
        if w.iter().any(|x| !x.is_finite() || *x < 0.0) || w.iter().all(|x| *x == 0.0) {
            return Err(format!("{s:?}: weights must be >= 0 and not all 0"));
        }
        Ok(Pick::Weights(w))
    }

    /// The spelling [`Pick::parse`] reads.
    pub fn spelling(&self) -> String {
        match self {
            Pick::Knee => "knee".into(),
            Pick::Weights(w) => {
                let parts: Vec<String> = w.iter().map(|x| x.to_string()).collect();
                format!("weights:{}", parts.join(","))
            }
        }
    }
}

/// Whether `name` is the job's normalised cost rather than a run-report figure.
pub fn is_cost(job: &Job, name: &str) -> bool {
    name == "cost" || name == job.cost.metric.name()
}

/// One member of the final population.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrontPoint {
    /// Normalised point.
    pub u: Vec<f64>,
    /// The free quantities at `u`.
    pub params: BTreeMap<String, f64>,
    /// The objectives in job order (+∞ serialised as null).
    pub objectives: Vec<Option<f64>>,
    /// Ranked constraint violation (0 = feasible).
    pub violation: f64,
}

/// What a multi-objective search found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Front {
    pub objectives: Vec<String>,
    pub population: Vec<FrontPoint>,
    /// Indices into `population` of the feasible, mutually non-dominated members (distinct
    /// points), in population order.
    pub front: Vec<usize>,
    /// Index into `population` of the packaged point.
    pub picked: usize,
    pub pick: String,
    pub generations: u64,
}

/// The plants a front job scores its points on.
#[derive(Clone, Copy)]
pub enum Plants<'a> {
    /// The base plant only.
    Nominal(&'a SimObjective),
    /// The `[uncertainty]` samples: each objective is the job's robust aggregate (mean, worst
    /// case or CVaR) of its per-plant values, and a constraint must hold on every plant.
    Sampled(&'a RobustObjective),
}

/// The objectives of a point, as NSGA-II sees them.
struct FrontProblem<'a> {
    job: &'a Job,
    space: &'a Space,
    base: &'a Scenario,
    plants: Plants<'a>,
}

/// The job's objectives on one plant: the normalised cost, or a figure's mean over the runs
/// (+∞ when a run leaves it undefined).
fn objectives_on_plant(job: &Job, eval: &Evaluation, runs: &[RunOutcome]) -> Vec<f64> {
    let first_figure = job.constraints.len();
    let mut k = 0;
    job.objectives
        .iter()
        .map(|name| {
            if is_cost(job, name) {
                return eval.cost;
            }
            let i = first_figure + k;
            k += 1;
            let values: Option<Vec<f64>> = runs
                .iter()
                .map(|r| {
                    r.constrained
                        .get(i)
                        .copied()
                        .flatten()
                        .filter(|v| v.is_finite())
                })
                .collect();
            values.map_or(f64::INFINITY, |v| {
                v.iter().sum::<f64>() / v.len().max(1) as f64
            })
        })
        .collect()
}

impl CostFunction for FrontProblem<'_> {
    type Param = Vec<f64>;
    type Output = Objectives;

    fn cost(&self, u: &Vec<f64>) -> Result<Objectives, ArgminError> {
        let candidate = self.space.apply(self.base, u);
        match self.plants {
            Plants::Nominal(objective) => {
                let (_, eval, runs) = objective.assess_runs(&candidate);
                Ok(Objectives {
                    f: objectives_on_plant(self.job, &eval, &runs),
                    violation: ranked_violation(&eval.constraints),
                })
            }
            Plants::Sampled(robust) => {
                let per_plant: Vec<(Vec<f64>, Evaluation)> = robust
                    .members
                    .par_iter()
                    .map(|m| match candidate.with_settings(&m.sample) {
                        Ok(plant) => {
                            let (_, eval, runs) = m.objective.assess_runs(&plant);
                            (objectives_on_plant(self.job, &eval, &runs), eval)
                        }
                        // A sample the candidate cannot take: every objective and every
                        // constraint at its worst.
                        Err(_) => (
                            vec![f64::INFINITY; self.job.objectives.len()],
                            Evaluation {
                                cost: robust.penalty,
                                failures: 1,
                                constraints: robust
                                    .constraints
                                    .iter()
                                    .map(|c| c.unmeasured())
                                    .collect(),
                                ..Evaluation::default()
                            },
                        ),
                    })
                    .collect();
                let f = (0..self.job.objectives.len())
                    .map(|j| {
                        let values: Vec<f64> = per_plant.iter().map(|(f, _)| f[j]).collect();
                        aggregate(&values, robust.aggregate, robust.level)
                    })
                    .collect();
                let evals: Vec<Evaluation> = per_plant.into_iter().map(|(_, e)| e).collect();
                Ok(Objectives {
                    f,
                    violation: ranked_violation(&worst_checks(&evals)),
                })
            }
        }
    }
}

/// The checkpoint after a generation.
#[derive(Debug, Serialize, Deserialize)]
struct FrontCheckpoint {
    version: u32,
    job_hash: String,
    status: SearchStatus,
    generation: u64,
    evaluations: u64,
    solver: Nsga2,
    population: Vec<Individual>,
    /// The first objective of every evaluation, in evaluation order (the convergence plot).
    first: Vec<f64>,
}

/// The checkpoint file of job `hash` in `dir`.
pub fn checkpoint_path(dir: &Path, hash: &str) -> PathBuf {
    dir.join(format!("front-{hash}.bin"))
}

fn read_checkpoint(path: &Path, hash: &str) -> Result<Option<FrontCheckpoint>, TuneError> {
    let bytes = match std::fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(TuneError::io(path, e)),
    };
    let c: FrontCheckpoint = bytes
        .strip_prefix(MAGIC.as_slice())
        .ok_or_else(|| "no front-checkpoint header".to_string())
        .and_then(|b| postcard::from_bytes(b).map_err(|e| e.to_string()))
        .map_err(|e| TuneError::io(path, format!("not a front checkpoint: {e}")))?;
    if c.version != FRONT_CHECKPOINT_VERSION || c.job_hash != hash {
        return Err(TuneError::io(
            path,
            format!(
                "a checkpoint of another job or version ({} v{})",
                c.job_hash, c.version
            ),
        ));
    }
    Ok(Some(c))
}

/// What the directory holds of job `hash`'s front search: its status and evaluations.
pub fn recorded(dir: &Path, hash: &str) -> Result<Option<(SearchStatus, u64)>, TuneError> {
    Ok(read_checkpoint(&checkpoint_path(dir, hash), hash)?.map(|c| (c.status, c.evaluations)))
}

/// Runs (or resumes) the front search of `job` and picks its packaged point. The caller has
/// applied the resume policy (a finished checkpoint is reopened here without evaluating).
pub fn search_front(
    job: &Job,
    hash: &str,
    space: &Space,
    base: &Scenario,
    plants: Plants<'_>,
    options: &RunOptions,
    pick: &Pick,
) -> Result<(Outcome, Front), TuneError> {
    let began = Instant::now();
    let path = checkpoint_path(&options.dir, hash);
    if options.fresh {
        match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(TuneError::io(&path, e))
            }
            _ => {}
        }
    }
    let existing = read_checkpoint(&path, hash)?;
    if let Some(c) = &existing {
        if !options.resume {
            return Err(Refusal::Unfinished {
                job: hash.to_string(),
                evaluations: c.evaluations,
                checkpoint: path,
            }
            .into());
        }
    }
    let problem_fn = FrontProblem {
        job,
        space,
        base,
        plants,
    };
    let mut problem = Problem::new(problem_fn);
    let members = job.solver.particles.max(4).next_multiple_of(2);
    let generations = (job.max_evals / members as u64).saturating_sub(1);
    let resumed_at = existing.as_ref().map(|c| c.evaluations);
    let (mut solver, mut state, mut generation, mut evaluations, mut first, mut status): (
        Nsga2,
        State,
        u64,
        u64,
        Vec<f64>,
        SearchStatus,
    ) = match existing {
        Some(c) => (
            c.solver,
            PopulationState::new().population(c.population),
            c.generation,
            c.evaluations,
            c.first,
            c.status,
        ),
        None => {
            let mut solver = Nsga2::new(
                vec![0.0; space.dim()],
                vec![1.0; space.dim()],
                members,
                job.seed,
            );
            let (state, _) = solver
                .init(&mut problem, PopulationState::new())
                .map_err(|e| TuneError::Runtime(format!("NSGA-II: {e}")))?;
            let first = first_objectives(&solver.evaluated);
            (
                solver,
                state,
                0,
                members as u64,
                first,
                SearchStatus::Running,
            )
        }
    };
    let save = |solver: &Nsga2,
                state: &State,
                generation: u64,
                evaluations: u64,
                first: &[f64],
                status: SearchStatus| {
        let c = FrontCheckpoint {
            version: FRONT_CHECKPOINT_VERSION,
            job_hash: hash.to_string(),
            status,
            generation,
            evaluations,
            solver: solver.clone(),
            population: state.population.clone().unwrap_or_default(),
            first: first.to_vec(),
        };
        let mut bytes = MAGIC.to_vec();
        bytes.extend(postcard::to_stdvec(&c).map_err(|e| TuneError::io(&path, e))?);
        quadform_output::write(&path, &bytes).map_err(|e| TuneError::io(&path, e))
    };
    if resumed_at.is_none() {
        save(&solver, &state, generation, evaluations, &first, status)?;
    }
    while status == SearchStatus::Running || status == SearchStatus::Stopped {
        if generation >= generations {
            status = SearchStatus::Finished;
            save(&solver, &state, generation, evaluations, &first, status)?;
            break;
        }
        let (next, _) = solver
            .next_iter(&mut problem, state)
            .map_err(|e| TuneError::Runtime(format!("NSGA-II: {e}")))?;
        state = next;
        generation += 1;
        evaluations += members as u64;
        first.extend(first_objectives(&solver.evaluated));
        status = SearchStatus::Running;
        if options.time_limit.is_some_and(|l| began.elapsed() >= l) && generation < generations {
            status = SearchStatus::Stopped;
            save(&solver, &state, generation, evaluations, &first, status)?;
            break;
        }
        save(&solver, &state, generation, evaluations, &first, status)?;
    }
    let population = state.population.clone().unwrap_or_default();
    let front = front_of(&population);
    let picked = pick_member(&population, &front, pick);
    let best = &population[picked];
    let outcome = Outcome {
        status,
        best_u: best.x.clone(),
        best_cost: best.f[0],
        best_index: picked as u64,
        start_cost: first.first().copied().unwrap_or(0.0),
        evaluations,
        swarm_evaluations: evaluations,
        costs: first,
        resumed_at,
        elapsed: began.elapsed().as_secs_f64(),
        checkpoint: path,
        trace: options.dir.join("pareto.json"),
    };
    let points = population
        .iter()
        .map(|m| FrontPoint {
            u: m.x.clone(),
            params: space.named(&m.x),
            objectives: m.f.iter().map(|v| v.is_finite().then_some(*v)).collect(),
            violation: m.violation,
        })
        .collect();
    Ok((
        outcome,
        Front {
            objectives: job.objectives.clone(),
            population: points,
            front,
            picked,
            pick: pick.spelling(),
            generations: generation,
        },
    ))
}

fn first_objectives(evaluated: &[Individual]) -> Vec<f64> {
    evaluated.iter().map(|m| m.f[0]).collect()
}

/// The feasible, mutually non-dominated, distinct members (population order).
fn front_of(pop: &[Individual]) -> Vec<usize> {
    let scored: Vec<Objectives> = pop
        .iter()
        .map(|m| Objectives {
            f: m.f.clone(),
            violation: m.violation,
        })
        .collect();
    let first = constrained_fronts(&scored)
        .into_iter()
        .next()
        .unwrap_or_default();
    let mut out: Vec<usize> = Vec::new();
    for i in first {
        if pop[i].violation == 0.0 && !out.iter().any(|&j| pop[j].f == pop[i].f) {
            out.push(i);
        }
    }
    out.sort_unstable();
    out
}

/// The picked member: from the front, or (no feasible member) the least-violation one.
fn pick_member(pop: &[Individual], front: &[usize], pick: &Pick) -> usize {
    if front.is_empty() {
        return (0..pop.len())
            .min_by(|&a, &b| {
                pop[a]
                    .violation
                    .total_cmp(&pop[b].violation)
                    .then(a.cmp(&b))
            })
            .unwrap_or(0);
    }
    let m = pop[front[0]].f.len();
    let (lo, hi): (Vec<f64>, Vec<f64>) = (0..m)
        .map(|k| {
            front
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &i| {
                    (l.min(pop[i].f[k]), h.max(pop[i].f[k]))
                })
        })
        .unzip();
    let scaled = |i: usize, k: usize| {
        let span = hi[k] - lo[k];
        if span > 0.0 {
            (pop[i].f[k] - lo[k]) / span
        } else {
            0.0
        }
    };
    let score = |i: usize| -> f64 {
        match pick {
            Pick::Knee => (0..m).map(|k| scaled(i, k).powi(2)).sum::<f64>().sqrt(),
            Pick::Weights(w) => (0..m)
                .map(|k| w.get(k).copied().unwrap_or(0.0) * scaled(i, k))
                .sum(),
        }
    };
    front
        .iter()
        .copied()
        .min_by(|&a, &b| score(a).total_cmp(&score(b)).then(a.cmp(&b)))
        .unwrap_or(0)
}
