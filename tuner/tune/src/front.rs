//! A job with `objectives` (design §11): a Pareto front instead of one point. NSGA-II
//! ([`crate::pareto::Nsga2`]) searches the job's normalised box; each point scores the listed
//! objectives on the training runs — `cost` (the job's normalised cost, also spelled by its
//! metric's name, e.g. `rmse`) or a run-report figure by dotted path, averaged over the runs
//! (a run that leaves it undefined makes it +∞) — with the job's constraints as its violation.
//! With `[uncertainty]` every objective is the job's robust aggregate over the sampled plants
//! (mean, worst case or CVaR of the per-plant values) and a constraint's violation is its
//! worst over the plants.
//!
//! One generation is one batch for the run's evaluator ([`crate::batch`]: this process's rayon
//! pool, or an external runner whose tasks score the points with this module's [`FrontCost`],
//! the wire carrying each point's objectives and violation exactly); its results are taken in
//! population order, so where they were computed changes nothing. After each generation the
//! solver and its population are checkpointed (`front-<hash>.bin`: magic bytes, then postcard,
//! exact floats, written whole) by this process, so `--resume` continues bit for bit and
//! `--time-limit` stops after the generation that passes it. The budget: ⌊max_evals /
//! population⌋ − 1 generations after the initial population (`solver.particles` members,
//! rounded up to even).
//!
//! The picked point (`--pick`): `knee` (default), the front member closest to the ideal point
//! once every objective is scaled to [0, 1] over the front, or `weights:w1,w2[,w3]`, the
//! member of least Σ wᵢ·scaled fᵢ. Ties go to the lower population index.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use argmin::core::{
    CostFunction, Error as ArgminError, PopulationState, Problem, Solver, State as _,
};
use quadform_model::{Named, Scenario};
use serde::{Deserialize, Serialize};

use crate::batch::{Evaluate, Rayon};
use crate::book::{Detail, PointCost};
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

impl<'a> Plants<'a> {
    /// The plants of a job whose training objectives are `training` and, with
    /// `[uncertainty]`, `robust` ([`crate::run::training_objectives`]).
    pub fn of(training: &'a SimObjective, robust: Option<&'a RobustObjective>) -> Plants<'a> {
        match robust {
            Some(r) => Plants::Sampled(r),
            None => Plants::Nominal(training),
        }
    }
}

/// A front job's scores of one normalised point: the one definition both the search's own
/// process and an external evaluator's tasks ([`crate::remote::evaluate_chunk`]) use.
pub struct FrontCost<'a> {
    pub job: &'a Job,
    pub space: &'a Space,
    pub base: &'a Scenario,
    pub plants: Plants<'a>,
}

/// NSGA-II's view of the job: every population is one batch of `evaluator`, numbered from
/// `next` on.
struct FrontProblem<'a> {
    cost: FrontCost<'a>,
    evaluator: &'a dyn Evaluate,
    /// Evaluation number of the next batch's first point.
    next: AtomicU64,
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

impl FrontCost<'_> {
    /// The objectives (job order) and the ranked constraint violation of the point `u`.
    pub fn objectives(&self, u: &[f64]) -> Objectives {
        let candidate = self.space.apply(self.base, u);
        match self.plants {
            Plants::Nominal(objective) => {
                let (_, eval, runs) = objective.assess_runs(&candidate);
                Objectives {
                    f: objectives_on_plant(self.job, &eval, &runs),
                    violation: ranked_violation(&eval.constraints),
                }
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
                Objectives {
                    f,
                    violation: ranked_violation(&worst_checks(&evals)),
                }
            }
        }
    }

    /// [`FrontCost::objectives`] of `u` as a batch carries it ([`encode`]).
    pub fn point_cost(&self, u: &[f64]) -> PointCost {
        encode(&self.objectives(u))
    }
}

/// A float of a batch result: a JSON number when finite (written shortest-round-trip, read
/// back exactly), else its bit pattern as a `0x` string (JSON has no infinities; the pattern
/// keeps a NaN's sign, which the ranking's total order sees).
fn wire(v: f64) -> serde_json::Value {
    if v.is_finite() {
        v.into()
    } else {
        format!("{:#018x}", v.to_bits()).into()
    }
}

fn unwire(v: &serde_json::Value) -> Option<f64> {
    match v {
        serde_json::Value::Number(n) => n.as_f64(),
        serde_json::Value::String(s) => s
            .strip_prefix("0x")
            .and_then(|h| u64::from_str_radix(h, 16).ok())
            .map(f64::from_bits)
            .filter(|x| !x.is_finite()),
        _ => None,
    }
}

/// A point's scores as a batch result carries them: the first objective as its cost (what the
/// convergence plot shows), and `objectives` and `violation` in the detail, every bit kept.
pub fn encode(o: &Objectives) -> PointCost {
    let mut detail = Detail::new();
    detail.insert(
        "objectives".into(),
        serde_json::Value::Array(o.f.iter().map(|&v| wire(v)).collect()),
    );
    detail.insert("violation".into(), wire(o.violation));
    PointCost {
        cost: o.f.first().copied().unwrap_or(f64::NAN),
        detail,
    }
}

/// The scores [`encode`] wrote into `p`, `m` objectives of them.
pub fn decode(p: &PointCost, m: usize) -> Result<Objectives, String> {
    let f: Vec<f64> = p
        .detail
        .get("objectives")
        .and_then(|v| v.as_array())
        .ok_or("no `objectives` in its result")?
        .iter()
        .map(unwire)
        .collect::<Option<_>>()
        .ok_or("an unreadable objective value in its result")?;
    if f.len() != m {
        return Err(format!("{} objective values for a job of {m}", f.len()));
    }
    let violation = p
        .detail
        .get("violation")
        .and_then(unwire)
        .ok_or("no readable `violation` in its result")?;
    Ok(Objectives { f, violation })
}

impl CostFunction for FrontProblem<'_> {
    type Param = Vec<f64>;
    type Output = Objectives;

    fn cost(&self, u: &Vec<f64>) -> Result<Objectives, ArgminError> {
        let mut one = self.bulk_cost(std::slice::from_ref(u))?;
        Ok(one.remove(0))
    }

    /// A population: one batch of the evaluator, its scores in population order.
    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<Objectives>, ArgminError>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
        Objectives: argmin::core::SendAlias,
        Self: argmin::core::SyncAlias,
    {
        let points: Vec<Vec<f64>> = params.iter().map(|p| p.borrow().clone()).collect();
        let first = self.next.fetch_add(points.len() as u64, Ordering::SeqCst);
        let local = |u: &[f64]| self.cost.point_cost(u);
        let costs = self.evaluator.costs(first, &points, &local)?;
        if costs.len() != points.len() {
            return Err(TuneError::Runtime(format!(
                "the evaluator returned {} results for a batch of {}",
                costs.len(),
                points.len()
            ))
            .into());
        }
        let m = self.cost.job.objectives.len();
        costs
            .iter()
            .zip(first..)
            .map(|(c, eval)| {
                decode(c, m).map_err(|why| {
                    TuneError::Runtime(format!("the evaluator's evaluation {eval}: {why}")).into()
                })
            })
            .collect()
    }
}

/// A solver's error as the tuner's: an evaluator's failure as it was, anything else as
/// NSGA-II's.
fn nsga_err(e: ArgminError) -> TuneError {
    match e.downcast::<TuneError>() {
        Ok(e) => e,
        Err(e) => TuneError::Runtime(format!("NSGA-II: {e}")),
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
        cost: FrontCost {
            job,
            space,
            base,
            plants,
        },
        evaluator: options.evaluator.as_deref().unwrap_or(&Rayon),
        next: AtomicU64::new(existing.as_ref().map_or(0, |c| c.evaluations)),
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
                .map_err(nsga_err)?;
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
        let (next, _) = solver.next_iter(&mut problem, state).map_err(nsga_err)?;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Oracle: the bit patterns themselves. Scores written into a batch result, sent as JSON
    /// text and read back, are the same bits, non-finite values (either sign of infinity and of
    /// NaN) and a negative zero included; a result without them is refused, naming what is
    /// missing.
    #[test]
    fn scores_cross_the_wire_bit_for_bit() {
        let f = vec![
            0.1 + 0.2,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::MIN_POSITIVE / 3.0,
            1e300,
        ];
        let o = Objectives {
            f: f.clone(),
            violation: f64::INFINITY,
        };
        let text = serde_json::to_string(&encode(&o).detail).unwrap();
        let back = PointCost {
            cost: 0.0,
            detail: serde_json::from_str(&text).unwrap(),
        };
        let got = decode(&back, f.len()).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&got.f), bits(&f), "{text}");
        assert_eq!(got.violation.to_bits(), f64::INFINITY.to_bits());
        assert!(decode(&back, 2).unwrap_err().contains("8 objective values"));
        let empty = PointCost {
            cost: 0.0,
            detail: Detail::new(),
        };
        assert!(decode(&empty, 2).unwrap_err().contains("objectives"));
        // A finite value written as a bit pattern is not one this encoding writes.
        let mut forged = encode(&Objectives::free(vec![1.0, 2.0]));
        forged.detail["objectives"][0] = format!("{:#018x}", 1.0f64.to_bits()).into();
        assert!(decode(&forged, 2).is_err());
    }
}
