//! The book of a search's evaluations and argmin's view of its cost: every evaluation is
//! admitted within the budget, evaluated by the search's [`Evaluate`] one batch at a time (a
//! population, collected in population order), and recorded in order: the evaluation records of the checkpoint, the
//! trace and the other observers.

use std::collections::VecDeque;
use std::sync::{Mutex, MutexGuard};

use argmin::core::{CostFunction, Error as ArgminError};

use crate::batch::{Evaluate, PointFn};
use crate::checkpoint::{Records, Row};
use crate::error::TuneError;
use crate::observe::{Observation, Observe, Stage};
use crate::trace::TraceWriter;

pub(crate) type Detail = serde_json::Map<String, serde_json::Value>;

/// A point's finite cost and its trace detail.
type Scored = (f64, Detail);

/// The cost of one point, as the search sees it.
pub struct PointCost {
    /// Finite cost.
    pub cost: f64,
    /// Extra fields for the trace line (e.g. natural parameter values, scenario costs).
    pub detail: Detail,
}

/// Every evaluation so far, where they are recorded, and the budget.
pub(crate) struct Book {
    pub(crate) rows: Vec<Row>,
    pub(crate) records: Records,
    /// The trace: observed like the others, and its length goes into the checkpoint.
    pub(crate) trace: TraceWriter,
    pub(crate) observers: Vec<Box<dyn Observe>>,
    pub(crate) cap: u64,
    pub(crate) stage: Stage,
    pub(crate) kill_after: Option<u64>,
    pub(crate) best: f64,
    /// The first failure to record, reported at the next checkpoint.
    pub(crate) error: Option<TuneError>,
}

impl Book {
    fn record(&mut self, points: Vec<Vec<f64>>, results: Vec<(f64, Detail)>) {
        let first = self.rows.len() as u64;
        let mut failed = None;
        for (u, (cost, _)) in points.iter().zip(&results) {
            if let Err(e) = self.records.append(*cost, u) {
                failed.get_or_insert(e);
            }
            self.best = self.best.min(*cost);
        }
        if let Err(e) = self.records.flush() {
            failed.get_or_insert(e);
        }
        let batch: Vec<Observation> = points
            .iter()
            .zip(&results)
            .enumerate()
            .map(|(k, (u, (cost, detail)))| Observation {
                index: first + k as u64,
                stage: self.stage,
                cost: *cost,
                u,
                detail,
            })
            .collect();
        let observers = std::iter::once(&mut self.trace as &mut dyn Observe).chain(
            self.observers
                .iter_mut()
                .map(|o| o.as_mut() as &mut dyn Observe),
        );
        for o in observers {
            if let Err(e) = o.observe(&batch, self.best) {
                failed.get_or_insert(e);
            }
        }
        drop(batch);
        if let Some(e) = failed {
            self.error.get_or_insert(e);
        }
        for (u, (cost, _)) in points.into_iter().zip(results) {
            self.rows.push(Row { u, cost });
        }
    }

    /// Records, trace and observers on disk; returns the evaluation count and trace length a
    /// checkpoint may now record.
    pub(crate) fn persist(&mut self) -> Result<(u64, u64), TuneError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.trace.persist()?;
        self.records.persist()?;
        for o in &mut self.observers {
            o.persist()?;
        }
        Ok((self.rows.len() as u64, self.trace.bytes()?))
    }
}

pub(crate) fn lock(book: &Mutex<Book>) -> MutexGuard<'_, Book> {
    match book.lock() {
        Ok(g) => g,
        Err(p) => p.into_inner(),
    }
}

#[derive(Debug, thiserror::Error)]
#[error("evaluation budget exhausted")]
pub(crate) struct BudgetExhausted;

/// The search's cost function as argmin sees it: admits within the budget, has the
/// evaluator cost each batch, and records.
pub(crate) struct Cost<'a> {
    /// Cost of clamp(u) in this process (see [`crate::search::Search`]).
    pub(crate) eval: &'a PointFn<'a>,
    /// Who evaluates the batches (this process, or an external runner).
    pub(crate) evaluator: &'a dyn Evaluate,
    /// Replaces a non-finite cost.
    pub(crate) penalty: f64,
    pub(crate) book: &'a Mutex<Book>,
    pub(crate) bounds_weight: f64,
    /// Costs evaluated ahead as one batch (the Nelder–Mead start simplex), taken in order by
    /// the single-point calls that ask for exactly these points.
    pub(crate) ahead: Mutex<VecDeque<(Vec<f64>, Scored)>>,
}

fn clamp01(u: &[f64]) -> Vec<f64> {
    u.iter()
        .map(|&x| if x.is_nan() { 0.5 } else { x.clamp(0.0, 1.0) })
        .collect()
}

/// Bitwise equality of two points.
fn same(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

impl Cost<'_> {
    /// Refuses a batch of `n` that would exceed the cap.
    fn admit(&self, n: usize) -> Result<(), ArgminError> {
        let b = lock(self.book);
        if b.rows.len() as u64 + n as u64 > b.cap {
            return Err(BudgetExhausted.into());
        }
        Ok(())
    }

    /// The evaluator's costs of `points` (already clamped), non-finite ones replaced.
    fn evaluate(&self, points: &[Vec<f64>]) -> Result<Vec<Scored>, TuneError> {
        let first = lock(self.book).rows.len() as u64;
        let costs = self.evaluator.costs(first, points, self.eval)?;
        if costs.len() != points.len() {
            return Err(TuneError::Runtime(format!(
                "the evaluator returned {} costs for a batch of {}",
                costs.len(),
                points.len()
            )));
        }
        Ok(costs
            .into_iter()
            .map(|e| {
                let c = if e.cost.is_finite() {
                    e.cost
                } else {
                    self.penalty
                };
                (c, e.detail)
            })
            .collect())
    }

    /// Evaluates `points` now as one batch, to be taken by the single-point calls that follow
    /// (in this order) instead of one batch each.
    pub(crate) fn evaluate_ahead(&self, points: &[Vec<f64>]) -> Result<(), TuneError> {
        let points: Vec<Vec<f64>> = points.iter().map(|u| clamp01(u)).collect();
        let results = self.evaluate(&points)?;
        let mut ahead = self.ahead.lock().unwrap_or_else(|p| p.into_inner());
        ahead.clear();
        ahead.extend(points.into_iter().zip(results));
        Ok(())
    }

    /// The cost evaluated ahead for `u`, if it is the next one.
    fn take_ahead(&self, u: &[f64]) -> Option<Scored> {
        let mut ahead = self.ahead.lock().unwrap_or_else(|p| p.into_inner());
        match ahead.front() {
            Some((v, _)) if same(v, u) => ahead.pop_front().map(|(_, r)| r),
            _ => {
                ahead.clear();
                None
            }
        }
    }

    fn record(&self, points: Vec<Vec<f64>>, results: Vec<(f64, Detail)>) {
        let mut b = lock(self.book);
        b.record(points, results);
        if let Some(k) = b.kill_after {
            if b.rows.len() as u64 >= k {
                drop(b);
                panic!("tuning killed by the test hook after {k} evaluations");
            }
        }
    }
}

impl CostFunction for Cost<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    /// The polish's cost: clamped, penalised outside the box.
    fn cost(&self, u: &Vec<f64>) -> Result<f64, ArgminError> {
        self.admit(1)?;
        let uc = clamp01(u);
        let outside: f64 = u.iter().zip(&uc).map(|(a, b)| (a - b) * (a - b)).sum();
        let outside = if outside.is_finite() { outside } else { 1.0 };
        let r = match self.take_ahead(&uc) {
            Some(r) => r,
            None => self.evaluate(std::slice::from_ref(&uc))?.remove(0),
        };
        let c = r.0;
        self.record(vec![uc], vec![r]);
        Ok(c + self.bounds_weight * outside)
    }

    /// The swarm's population: one batch, recorded in order.
    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, ArgminError>
    where
        P: std::borrow::Borrow<Vec<f64>> + argmin::core::SyncAlias,
        f64: argmin::core::SendAlias,
        Self: argmin::core::SyncAlias,
    {
        self.admit(params.len())?;
        let points: Vec<Vec<f64>> = params.iter().map(|p| clamp01(p.borrow())).collect();
        let results = self.evaluate(&points)?;
        let costs = results.iter().map(|r| r.0).collect();
        self.record(points, results);
        Ok(costs)
    }
}
