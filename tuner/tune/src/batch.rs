//! Batches of candidates (design §11): the seam between the search and whatever evaluates
//! its candidates. The search hands an [`Evaluate`] one batch at a time — a swarm generation,
//! the Nelder–Mead start simplex, each later Nelder–Mead evaluation, or a front job's NSGA-II
//! generation ([`crate::front`]) — and records the costs in batch order, so where the costs
//! were computed never changes the result.
//!
//! - [`Rayon`]: this process, the batch's candidates in parallel (the default).
//! - [`crate::remote::Remote`]: an external batch runner (for example a Dask cluster,
//!   `tools/dask/tune_batches.py`), which evaluates the same [`CandidateCost`] in other
//!   processes, `quadform tune --evaluate-batch` ([`crate::remote::evaluate_chunk`]).
//!
//! Why the search stays in this process and only batches go out: the checkpoint, the trace
//! and the solver states stay where they are (so `--resume` stays exact and nothing but
//! points and costs crosses the wire), and a candidate's cost is a pure function of the job and
//! the point, so any process that reads the same job computes the same bits.

use std::fmt;
use std::panic::RefUnwindSafe;

use quadform_model::Scenario;
use rayon::prelude::*;

use crate::book::PointCost;
use crate::constraint::merit;
use crate::error::TuneError;
use crate::job::Job;
use crate::objective::Objective;
use crate::space::Space;

/// The cost of one point of the box [0, 1]^n, in this process.
pub type PointFn<'a> = dyn Fn(&[f64]) -> PointCost + Sync + 'a;

/// What evaluates the search's batches (unwind-safe: a run may be caught as a kill would stop
/// it, and its evaluator is left as it was).
pub trait Evaluate: Send + Sync + RefUnwindSafe + fmt::Debug {
    /// The costs of `points` (clamped into the box), in their order; `first` is the evaluation
    /// number of `points[0]`. `local` is the cost function of this process: an evaluator either
    /// calls it or computes the same function elsewhere (bit for bit). An error ends the search
    /// at the last checkpoint, from which `--resume` continues.
    fn costs(
        &self,
        first: u64,
        points: &[Vec<f64>],
        local: &PointFn,
    ) -> Result<Vec<PointCost>, TuneError>;
}

/// This process: the batch's candidates in parallel on the current rayon pool, collected in
/// batch order.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rayon;

impl Evaluate for Rayon {
    fn costs(
        &self,
        _first: u64,
        points: &[Vec<f64>],
        local: &PointFn,
    ) -> Result<Vec<PointCost>, TuneError> {
        Ok(points.par_iter().map(|u| local(u)).collect())
    }
}

/// A job's cost of one normalised point as the search sees it: the candidate scenario (the
/// base with the point applied) evaluated by the objective, its constraints folded in by the
/// feasibility-first merit, and the trace's detail fields.
pub struct CandidateCost<'a> {
    pub job: &'a Job,
    pub space: &'a Space,
    pub base: &'a Scenario,
    pub objective: &'a dyn Objective,
}

impl CandidateCost<'_> {
    /// The cost of the point `u` of [0, 1]^dim.
    pub fn cost(&self, u: &[f64]) -> PointCost {
        let cand = self.space.apply(self.base, u);
        let e = self.objective.evaluate(&cand);
        let mut detail = serde_json::Map::new();
        detail.insert("params".into(), serde_json::json!(self.space.named(u)));
        if !e.scenarios.is_empty() {
            let m: serde_json::Map<String, serde_json::Value> = e
                .scenarios
                .iter()
                .map(|(k, v)| (k.clone(), serde_json::json!(v)))
                .collect();
            detail.insert("scenarios".into(), serde_json::Value::Object(m));
        }
        detail.insert("failures".into(), e.failures.into());
        let violation = e.violation();
        if !e.constraints.is_empty() {
            // The trace's `cost` is the merit the search ranks by; the objective beside it.
            detail.insert("objective".into(), e.cost.into());
            detail.insert("violation".into(), violation.into());
        }
        PointCost {
            cost: merit(e.cost, violation, self.job.cost.penalty),
            detail,
        }
    }
}
