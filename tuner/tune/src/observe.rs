//! What watches a search (design §11): the search loop ([`crate::search`]) tells every
//! observer of each batch of evaluations as it is recorded and of each checkpoint; observers
//! never steer it. The JSONL trace ([`crate::trace`]) and the progress bar
//! ([`crate::progress`]) are the two the tuner uses.

use serde_json::{Map, Value};

use crate::error::TuneError;

/// Which solver made an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The particle swarm (its initial population included).
    Swarm,
    /// The Nelder–Mead polish.
    Polish,
}

impl Stage {
    /// The name in the trace: `swarm` or `polish`.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Swarm => "swarm",
            Stage::Polish => "polish",
        }
    }
}

/// One recorded evaluation.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// 0-based evaluation number.
    pub index: u64,
    pub stage: Stage,
    /// The finite cost the search saw.
    pub cost: f64,
    /// The evaluated point of the box [0, 1]^n.
    pub u: &'a [f64],
    /// What the objective said besides the cost (natural parameter values, scenario costs).
    pub detail: &'a Map<String, Value>,
}

/// An observer of a search.
pub trait Observe: Send {
    /// `batch` was just recorded, in evaluation order; `best` is the best cost so far.
    fn observe(&mut self, batch: &[Observation<'_>], best: f64) -> Result<(), TuneError>;

    /// A checkpoint is about to be written: make what was observed so far durable.
    fn persist(&mut self) -> Result<(), TuneError> {
        Ok(())
    }

    /// The search has ended (finished or stopped by the time limit).
    fn finish(&mut self) {}
}
