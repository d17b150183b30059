//! From the outputs of every plan row to the method's indices (design §12).

use crate::error::{Result, SensitivityError};
use crate::methods::{Analysis, AnalysisInput};
use crate::plan::Plan;

/// Analyses the outputs of every plan row (`outputs[i]` = the evaluator's result for row i).
/// Errors when rows or outputs are missing, or a value is not finite (naming the row and output).
pub fn analyze(plan: &Plan, outputs: &[Vec<f64>]) -> Result<Analysis> {
    if outputs.len() != plan.rows.len() {
        return Err(SensitivityError::Outputs(format!(
            "{} rows of outputs for a plan of {} rows",
            outputs.len(),
            plan.rows.len()
        )));
    }
    let m = plan.outputs.len();
    let mut columns = vec![Vec::with_capacity(outputs.len()); m];
    for (row, y) in outputs.iter().enumerate() {
        if y.len() != m {
            return Err(SensitivityError::OutputCount {
                row,
                got: y.len(),
                expected: m,
            });
        }
        for (k, &v) in y.iter().enumerate() {
            if !v.is_finite() {
                return Err(SensitivityError::NonFinite {
                    row,
                    output: plan.outputs[k].clone(),
                    value: v,
                });
            }
            columns[k].push(v);
        }
    }
    plan.design.analyze(&AnalysisInput {
        factors: &plan.factors,
        outputs: &plan.outputs,
        rows: &plan.rows,
        columns: &columns,
        seed: plan.seed,
        bootstrap: plan.bootstrap,
    })
}

/// [`analyze`] for a plan with one output: `y[i]` is the output of row i.
pub fn analyze_scalar(plan: &Plan, y: &[f64]) -> Result<Analysis> {
    let outputs: Vec<Vec<f64>> = y.iter().map(|&v| vec![v]).collect();
    analyze(plan, &outputs)
}
