//! One-at-a-time sweeps: each factor in turn takes `levels` evenly spaced values over its range
//! while the others stay at the nominal point. Rows are factor-major: rows i·levels .. (i+1)·levels
//! sweep factor i from lo to hi. Evaluations D × levels.

use serde::Serialize;

use super::{Factor, Method, Plan, Result, SensitivityError};

/// The design rows of one-at-a-time sweeps around `nominal`.
pub fn design(factors: &[Factor], levels: usize, nominal: &[f64]) -> Vec<Vec<f64>> {
    let mut rows = Vec::with_capacity(factors.len() * levels);
    for (i, f) in factors.iter().enumerate() {
        for l in 0..levels {
            let mut row = nominal.to_vec();
            row[i] = f.value(l as f64 / (levels - 1) as f64);
            rows.push(row);
        }
    }
    rows
}

/// The sweeps of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OatSweep {
    /// Always `oat`.
    pub method: Method,
    /// Output name.
    pub output: String,
    /// Factor names.
    pub factors: Vec<String>,
    /// The point swept around (factor values).
    pub nominal: Vec<f64>,
    /// `levels[i]`: the values factor i takes in its sweep (ascending).
    pub levels: Vec<Vec<f64>>,
    /// `values[i][l]`: the output at `levels[i][l]`, the other factors at nominal.
    pub values: Vec<Vec<f64>>,
    /// `swing[i]` = max − min of `values[i]`: the output range factor i alone spans.
    pub swing: Vec<f64>,
    /// Number of model evaluations.
    pub evaluations: usize,
}

/// Analyses every output column of a one-at-a-time plan.
pub fn analyze(
    plan: &Plan,
    levels: usize,
    nominal: &[f64],
    columns: &[Vec<f64>],
) -> Result<Vec<OatSweep>> {
    let d = plan.factors.len();
    // Each sweep row differs from the nominal point in its own factor only.
    for (r, row) in plan.rows.iter().enumerate() {
        let i = r / levels;
        if row
            .iter()
            .zip(nominal)
            .enumerate()
            .any(|(k, (x, n))| k != i && x.to_bits() != n.to_bits())
        {
            return Err(SensitivityError::Plan(format!(
                "row {r} of a one-at-a-time plan moves a factor other than {i}"
            )));
        }
    }
    let level_values: Vec<Vec<f64>> = (0..d)
        .map(|i| (0..levels).map(|l| plan.rows[i * levels + l][i]).collect())
        .collect();
    Ok(columns
        .iter()
        .zip(&plan.outputs)
        .map(|(y, name)| {
            let values: Vec<Vec<f64>> = (0..d)
                .map(|i| y[i * levels..(i + 1) * levels].to_vec())
                .collect();
            let swing = values
                .iter()
                .map(|v| {
                    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
                    max - min
                })
                .collect();
            OatSweep {
                method: Method::Oat,
                output: name.clone(),
                factors: plan.factors.iter().map(|f| f.name.clone()).collect(),
                nominal: nominal.to_vec(),
                levels: level_values.clone(),
                values,
                swing,
                evaluations: plan.rows.len(),
            }
        })
        .collect())
}
