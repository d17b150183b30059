//! Sobol first-order and total indices from a Saltelli design (design §12).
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
//!
//! Job keys: `samples` (N, default 1024, range [2, 65536]; powers of two keep the scrambled
//! points balanced), `bootstrap` and `confidence`; at most [`MAX_FACTORS`] factors.

use std::fmt::Write as _;
use std::path::Path;

use quadform_model::ConfigError;
use quadform_plot::bars::{bar_grid, BarGroup, BarPanel};
use quadform_plot::{PlotError, PALETTE};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::format::{grid_layout, num, ranking};
use super::method::{AnalysisInput, Key, Keys, SensitivityMethod};
use crate::error::{Result, SensitivityError};
use crate::factor::Factor;
use crate::stats::{half_widths, resample_rng, z_value};

/// Largest Saltelli base size: the Sobol sequence used has 2^16 points.
pub const MAX_SAMPLES: usize = 1 << 16;
/// Largest number of factors: the sequence has 256 dimensions, the design uses 2 D.
pub const MAX_FACTORS: usize = 128;

/// Sobol/Saltelli design settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sobol {
    /// Saltelli base size N.
    pub samples: usize,
}

/// Sobol indices of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SobolIndices {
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

/// The 32-bit scramble seed of the Sobol sequence, folded from the plan seed.
fn sequence_seed(seed: u64) -> u32 {
    (seed ^ (seed >> 32)) as u32
}

impl SensitivityMethod for Sobol {
    type Indices = SobolIndices;

    const HELP: &'static str = "Sobol first-order and total indices (Saltelli design)";
    const KEYS: &'static [Key] = &[Key::Samples, Key::Bootstrap, Key::Confidence];
    const SIZE: Key = Key::Samples;
    const SIZE_RANGE: (usize, usize) = (2, MAX_SAMPLES);

    fn from_keys(keys: &Keys, factors: &[Factor]) -> Result<Sobol> {
        let samples = keys.samples.unwrap_or(1024);
        if !(2..=MAX_SAMPLES).contains(&samples) {
            return Err(ConfigError::new(
                "samples",
                samples,
                format!("must be in [2, {MAX_SAMPLES}]"),
            )
            .into());
        }
        let d = factors.len();
        if d > MAX_FACTORS {
            return Err(ConfigError::new(
                "factors",
                format!("{d} factors"),
                format!("a Sobol job takes at most {MAX_FACTORS} factors"),
            )
            .into());
        }
        Ok(Sobol { samples })
    }

    fn builtin_settings(_point: &[f64]) -> String {
        "samples = 64\n".to_string()
    }

    fn size(&self) -> usize {
        self.samples
    }

    fn row_count(&self, factors: usize) -> usize {
        self.samples * (factors + 2)
    }

    fn rows(&self, factors: &[Factor], seed: u64) -> Vec<Vec<f64>> {
        let d = factors.len();
        let s = sequence_seed(seed);
        let mut rows = Vec::with_capacity(self.row_count(d));
        for j in 0..self.samples {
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

    fn describe(&self) -> String {
        format!("Sobol/Saltelli, N = {}", self.samples)
    }

    /// A constant output gives NaN indices.
    fn analyze(&self, input: &AnalysisInput) -> Result<Vec<SobolIndices>> {
        let (d, samples) = (input.factors.len(), self.samples);
        check_structure(input.rows, samples, d)?;
        let z = z_value(input.bootstrap.confidence);
        Ok(input
            .columns
            .iter()
            .zip(input.outputs)
            .map(|(y, name)| {
                let split = Split::new(y, samples, d);
                let (s1, st) = split.estimate(0..samples);
                let reps: Vec<(Vec<f64>, Vec<f64>)> = (0..input.bootstrap.resamples)
                    .into_par_iter()
                    .map(|b| {
                        let mut rng = resample_rng(input.seed, b);
                        split.estimate((0..samples).map(|_| rng.random_range(0..samples)))
                    })
                    .collect();
                let (rep_s1, rep_st): (Vec<Vec<f64>>, Vec<Vec<f64>>) = reps.into_iter().unzip();
                SobolIndices {
                    output: name.clone(),
                    factors: input.factor_names(),
                    s1,
                    s1_conf: half_widths(&rep_s1, d, z),
                    st,
                    st_conf: half_widths(&rep_st, d, z),
                    confidence: input.bootstrap.confidence,
                    evaluations: input.rows.len(),
                }
            })
            .collect())
    }

    fn markdown(indices: &[SobolIndices]) -> String {
        let mut s = String::new();
        for r in indices {
            let pct = r.confidence * 100.0;
            let _ = writeln!(
                s,
                "### Sobol indices of `{}` ({} evaluations, ± = {pct} % half-width)\n",
                r.output, r.evaluations
            );
            s.push_str("| factor | S1 | ± | ST | ± |\n|---|---:|---:|---:|---:|\n");
            for i in ranking(&r.st) {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} |",
                    r.factors[i],
                    num(r.s1[i]),
                    num(r.s1_conf[i]),
                    num(r.st[i]),
                    num(r.st_conf[i])
                );
            }
            s.push('\n');
        }
        s
    }

    /// S1 and ST bars with half-width whiskers, one panel per output.
    fn plot(
        indices: &[SobolIndices],
        path: &Path,
        _value_label: Option<&str>,
    ) -> std::result::Result<(), PlotError> {
        let panels: Vec<BarPanel> = indices
            .iter()
            .map(|r| BarPanel {
                title: format!("{} ({} evaluations)", r.output, r.evaluations),
                value_label: format!(
                    "Sobol index (whiskers: {} % bootstrap half-width)",
                    r.confidence * 100.0
                ),
                categories: &r.factors,
                groups: vec![
                    BarGroup {
                        label: "S1 (first order)".into(),
                        color: PALETTE[0],
                        values: &r.s1,
                        conf: Some(&r.s1_conf),
                    },
                    BarGroup {
                        label: "ST (total)".into(),
                        color: PALETTE[1],
                        values: &r.st,
                        conf: Some(&r.st_conf),
                    },
                ],
            })
            .collect();
        let factors = indices.first().map_or(0, |r| r.factors.len()) as u32;
        let (cols, size) = grid_layout(panels.len(), 2, 760, 150 + 46 * factors);
        bar_grid(path, "Sobol indices", &panels, cols, size)
    }
}

/// Checks the block structure: every A_B^(i) row equals A but for column i, which is B's.
fn check_structure(rows: &[Vec<f64>], samples: usize, d: usize) -> Result<()> {
    for j in 0..samples {
        let base = j * (d + 2);
        let (a, b) = (&rows[base], &rows[base + d + 1]);
        for i in 0..d {
            let ab = &rows[base + 1 + i];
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
