//! Sobol first-order and total indices from a Saltelli design.
//!
//! Design: points j = 0..N of an Owen-scrambled Sobol sequence in 2D dimensions (Burley's
//! hash-based scrambling, seeded): dimensions 0..D form matrix A, D..2D matrix B; A_B^(i) is A
//! with column i taken from B. Rows come in blocks of D + 2 per point j: A_j, A_B^(1)_j, …,
//! A_B^(D)_j, B_j; N (D + 2) evaluations.
//!
//! Estimators (outputs first centred by the mean over all rows; V = population variance of the
//! 2N values f(A), f(B)):
//! - first order, Saltelli et al. 2010: S1_i = mean_j f(B)_j (f(A_B^(i))_j − f(A)_j) / V;
//! - total, Jansen 1999: ST_i = mean_j (f(A)_j − f(A_B^(i))_j)² / (2V).
//!
//! Confidence: bootstrap over the N points (each resample its own ChaCha8 stream), half-width =
//! z × std of the resampled index, as SALib's `S1_conf`/`ST_conf`.

use rand::Rng;
use rayon::prelude::*;
use serde::Serialize;

use super::stats::{half_widths, resample_rng, z_value};
use super::{Factor, Method, Plan, Result, SensitivityError};

/// The 32-bit scramble seed of the Sobol sequence, folded from the plan seed.
fn sequence_seed(seed: u64) -> u32 {
    (seed ^ (seed >> 32)) as u32
}

/// The Saltelli design rows for base size `samples` (≤ 2^16; at most 128 factors).
pub fn design(factors: &[Factor], samples: usize, seed: u64) -> Vec<Vec<f64>> {
    let d = factors.len();
    let s = sequence_seed(seed);
    let mut rows = Vec::with_capacity(samples * (d + 2));
    for j in 0..samples {
        let point = |dim: usize| f64::from(sobol_burley::sample(j as u32, dim as u32, s));
        let a: Vec<f64> = (0..d).map(|i| factors[i].value(point(i))).collect();
        let b: Vec<f64> = (0..d).map(|i| factors[i].value(point(d + i))).collect();
        rows.push(a.clone());
        for i in 0..d {
            let mut ab = a.clone();
            ab[i] = b[i];
            rows.push(ab);
        }
        rows.push(b);
    }
    rows
}

/// Sobol indices of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SobolIndices {
    /// Always `sobol`.
    pub method: Method,
    /// Output name.
    pub output: String,
    /// Factor names.
    pub factors: Vec<String>,
    /// First-order indices.
    #[serde(rename = "S1")]
    pub s1: Vec<f64>,
    /// Bootstrap half-widths of S1 at `confidence`.
    #[serde(rename = "S1_conf")]
    pub s1_conf: Vec<f64>,
    /// Total indices.
    #[serde(rename = "ST")]
    pub st: Vec<f64>,
    /// Bootstrap half-widths of ST.
    #[serde(rename = "ST_conf")]
    pub st_conf: Vec<f64>,
    /// Confidence level of the half-widths.
    pub confidence: f64,
    /// Number of model evaluations, N (D + 2).
    pub evaluations: usize,
}

/// Checks the block structure: every A_B^(i) row equals A but for column i, which is B's.
fn check_structure(plan: &Plan, samples: usize) -> Result<()> {
    let d = plan.factors.len();
    for j in 0..samples {
        let base = j * (d + 2);
        let (a, b) = (&plan.rows[base], &plan.rows[base + d + 1]);
        for i in 0..d {
            let ab = &plan.rows[base + 1 + i];
            let ok = (0..d).all(|k| ab[k].to_bits() == if k == i { b[k] } else { a[k] }.to_bits());
            if !ok {
                return Err(SensitivityError::Plan(format!(
                    "row {} is not A_B^({}) of point {j}",
                    base + 1 + i,
                    i + 1
                )));
            }
        }
    }
    Ok(())
}

/// Centred outputs of one column, split into f(A), f(B) and f(A_B) (`ab[j * d + i]`).
struct Split {
    a: Vec<f64>,
    b: Vec<f64>,
    ab: Vec<f64>,
    d: usize,
}

impl Split {
    fn new(y: &[f64], samples: usize, d: usize) -> Split {
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let mut split = Split {
            a: Vec::with_capacity(samples),
            b: Vec::with_capacity(samples),
            ab: Vec::with_capacity(samples * d),
            d,
        };
        for block in y.chunks_exact(d + 2) {
            split.a.push(block[0] - mean);
            split.ab.extend(block[1..=d].iter().map(|v| v - mean));
            split.b.push(block[d + 1] - mean);
        }
        split
    }

    /// (S1, ST) over the points `idx` (all points, or a bootstrap resample).
    fn estimate(&self, idx: impl Iterator<Item = usize>) -> (Vec<f64>, Vec<f64>) {
        let d = self.d;
        let (mut n, mut sum, mut sum2) = (0usize, 0.0, 0.0);
        let mut first = vec![0.0; d];
        let mut total = vec![0.0; d];
        for j in idx {
            let (fa, fb) = (self.a[j], self.b[j]);
            n += 1;
            sum += fa + fb;
            sum2 += fa * fa + fb * fb;
            for (i, &fab) in self.ab[j * d..(j + 1) * d].iter().enumerate() {
                first[i] += fb * (fab - fa);
                total[i] += (fa - fab) * (fa - fab);
            }
        }
        let m = 2.0 * n as f64;
        let variance = sum2 / m - (sum / m) * (sum / m);
        let s1 = first.iter().map(|v| v / n as f64 / variance).collect();
        let st = total
            .iter()
            .map(|v| 0.5 * v / n as f64 / variance)
            .collect();
        (s1, st)
    }
}

/// Analyses every output column of a Saltelli plan. A constant output gives NaN indices.
pub fn analyze(plan: &Plan, samples: usize, columns: &[Vec<f64>]) -> Result<Vec<SobolIndices>> {
    check_structure(plan, samples)?;
    let d = plan.factors.len();
    let z = z_value(plan.bootstrap.confidence);
    Ok(columns
        .iter()
        .zip(&plan.outputs)
        .map(|(y, name)| {
            let split = Split::new(y, samples, d);
            let (s1, st) = split.estimate(0..samples);
            let reps: Vec<(Vec<f64>, Vec<f64>)> = (0..plan.bootstrap.resamples)
                .into_par_iter()
                .map(|b| {
                    let mut rng = resample_rng(plan.seed, b);
                    split.estimate((0..samples).map(|_| rng.random_range(0..samples)))
                })
                .collect();
            let (rep_s1, rep_st): (Vec<Vec<f64>>, Vec<Vec<f64>>) = reps.into_iter().unzip();
            SobolIndices {
                method: Method::Sobol,
                output: name.clone(),
                factors: plan.factors.iter().map(|f| f.name.clone()).collect(),
                s1,
                s1_conf: half_widths(&rep_s1, d, z),
                st,
                st_conf: half_widths(&rep_st, d, z),
                confidence: plan.bootstrap.confidence,
                evaluations: plan.rows.len(),
            }
        })
        .collect())
}
