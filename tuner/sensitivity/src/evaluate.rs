//! Evaluating a plan's rows (design §12): by a closure ([`evaluate`]), or by what the plan's
//! target names ([`Evaluator`]: a built-in function or the formation model), in memory or as a
//! shard, with progress reported to an observer.

use std::path::Path;

use rayon::prelude::*;

use crate::error::{Result, SensitivityError};
use crate::functions::TestFunction;
use crate::model::ModelEvaluator;
use crate::plan::Plan;
use crate::progress::Progress;
use crate::shard::{eval_shard, Shard, ShardRun};
use crate::target::Target;

/// Evaluates every row of the plan in parallel (rayon); the result is ordered by row index, so
/// it does not depend on the thread count. Errors if a row returns the wrong number of outputs.
pub fn evaluate<F>(plan: &Plan, f: F) -> Result<Vec<Vec<f64>>>
where
    F: Fn(&[f64]) -> Vec<f64> + Sync,
{
    let outputs: Vec<Vec<f64>> = plan.rows.par_iter().map(|row| f(row)).collect();
    if let Some((row, y)) = outputs
        .iter()
        .enumerate()
        .find(|(_, y)| y.len() != plan.outputs.len())
    {
        return Err(SensitivityError::OutputCount {
            row,
            got: y.len(),
            expected: plan.outputs.len(),
        });
    }
    Ok(outputs)
}

/// What evaluates the rows of a plan: its target.
// One evaluator per process, built once: the size of the model variant does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum Evaluator {
    /// A built-in function: one output per row.
    Function(TestFunction),
    /// The formation model: simulations per row, reduced to the job's outputs.
    Model(ModelEvaluator),
}

impl Evaluator {
    /// The evaluator of the plan's target (the model's base scenarios built and checked).
    pub fn new(plan: &Plan) -> Result<Evaluator> {
        Ok(match &plan.target {
            Target::Function(f) => Evaluator::Function(*f),
            Target::Model(m) => {
                Evaluator::Model(ModelEvaluator::new(m, &plan.factors, &plan.outputs)?)
            }
        })
    }

    /// The outputs of one row (NaN for a model row whose scenario is invalid, counted).
    pub fn eval(&self, row: &[f64]) -> Vec<f64> {
        match self {
            Evaluator::Function(f) => vec![f.eval(row)],
            Evaluator::Model(m) => m.eval(row),
        }
    }

    /// Simulations per row; `None` for a built-in function (which takes no time).
    pub fn simulations_per_row(&self) -> Option<usize> {
        match self {
            Evaluator::Function(_) => None,
            Evaluator::Model(m) => Some(m.runs_per_row()),
        }
    }

    /// Simulations so far that diverged, each counted as
    /// [`DIVERGED_RMSE`](crate::model::DIVERGED_RMSE).
    pub fn diverged_runs(&self) -> usize {
        match self {
            Evaluator::Function(_) => 0,
            Evaluator::Model(m) => m.diverged_runs(),
        }
    }

    /// Evaluates every row of the plan in this process ([`evaluate`]), telling `progress`.
    /// Errors when a row's scenario was invalid ([`SensitivityError::InvalidRows`]).
    pub fn evaluate(&self, plan: &Plan, progress: &dyn Progress) -> Result<Vec<Vec<f64>>> {
        progress.start(plan.rows.len(), 0);
        let outputs = evaluate(plan, |x: &[f64]| {
            let y = self.eval(x);
            progress.row_done();
            y
        });
        progress.finish();
        let outputs = outputs?;
        self.check_rows()?;
        Ok(outputs)
    }

    /// Evaluates (or resumes) shard `shard` of the plan into the JSONL file `out`
    /// ([`eval_shard`]), telling `progress`. Errors when a row's scenario was invalid (its
    /// outputs are in the file as `null`).
    pub fn eval_shard(
        &self,
        plan: &Plan,
        shard: Shard,
        out: &Path,
        progress: &dyn Progress,
    ) -> Result<ShardRun> {
        let run = eval_shard(plan, shard, out, |x: &[f64]| self.eval(x), progress)?;
        self.check_rows()?;
        Ok(run)
    }

    /// An error when model rows were invalid while evaluating.
    fn check_rows(&self) -> Result<()> {
        let Evaluator::Model(m) = self else {
            return Ok(());
        };
        match m.failures() {
            (0, _) => Ok(()),
            (count, first) => Err(SensitivityError::InvalidRows {
                count,
                first: first.unwrap_or_default(),
            }),
        }
    }
}
