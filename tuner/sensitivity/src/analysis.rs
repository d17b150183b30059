//! From the outputs of every plan row to the method's indices (design §12).

use quadform_model::{ConfigError, Named};

use crate::error::{Result, SensitivityError};
use crate::methods::{Analysis, AnalysisInput, Design, Method};
use crate::plan::Plan;

/// Analyses the outputs of every plan row (`outputs[i]` = the evaluator's result for row i).
/// Errors when rows or outputs are missing, or a value is not finite (naming the row and output).
pub fn analyze(plan: &Plan, outputs: &[Vec<f64>]) -> Result<Analysis> {
    analyze_with(plan, outputs, None)
}

/// [`analyze`] with method `method` instead of the plan's own: a given-data method (`delta`)
/// analyses the plan's random sample ([`crate::methods::Design::sample_rows`]: all rows of its
/// own design, the A and B rows of a Sobol design), so a finished design gives a second
/// opinion without new evaluations. Any other method, or a design without a random sample (a
/// Morris or one-at-a-time plan), is refused saying why.
pub fn analyze_with(plan: &Plan, outputs: &[Vec<f64>], method: Option<Method>) -> Result<Analysis> {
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
    let method = method.unwrap_or(plan.method());
    if method != plan.method() {
        let refuse = |why: String| {
            ConfigError::new(
                "method",
                method.name(),
                format!("cannot analyse this {} plan: {why}", plan.method().name()),
            )
        };
        let sample = plan
            .design
            .sample_rows(plan.factors.len())
            .map_err(refuse)?;
        let design = Design::given_data(method, sample.len()).ok_or_else(|| {
            refuse(format!(
                "`{}` needs a design of its own; only a given-data method (delta) analyses the \
                 rows of another design",
                method.name()
            ))
        })?;
        let rows: Vec<Vec<f64>> = sample.iter().map(|&i| plan.rows[i].clone()).collect();
        let columns: Vec<Vec<f64>> = columns
            .iter()
            .map(|c| sample.iter().map(|&i| c[i]).collect())
            .collect();
        return design.analyze(&AnalysisInput {
            factors: &plan.factors,
            outputs: &plan.outputs,
            rows: &rows,
            evaluations: plan.rows.len(),
            columns: &columns,
            seed: plan.seed,
            bootstrap: plan.bootstrap,
            convergence: false,
        });
    }
    plan.design.analyze(&AnalysisInput {
        factors: &plan.factors,
        outputs: &plan.outputs,
        rows: &plan.rows,
        evaluations: plan.rows.len(),
        columns: &columns,
        seed: plan.seed,
        bootstrap: plan.bootstrap,
        convergence: plan.convergence,
    })
}

/// [`analyze`] for a plan with one output: `y[i]` is the output of row i.
pub fn analyze_scalar(plan: &Plan, y: &[f64]) -> Result<Analysis> {
    let outputs: Vec<Vec<f64>> = y.iter().map(|&v| vec![v]).collect();
    analyze(plan, &outputs)
}
