//! Borgonovo's moment-independent δ and a first-order index from given data (design §12):
//! Plischke, Borgonovo & Smith (2013), "Global sensitivity measures from given data", EJOR
//! 226(3), with the bias reduction of their eq. 30. Given data: any random sample of the
//! inputs with its outputs, so a finished Sobol design gives a second opinion without new
//! simulations (its A and B rows, 2N independent points: [`SensitivityMethod::sample_rows`]),
//! and a design of its own is N points of the seeded, Owen-scrambled Sobol sequence (the A
//! matrix of a Saltelli design of the same seed).
//!
//! Estimator (per output y of n points and factor x_i):
//! - M classes of equal frequency in the ranks of x_i (ties by row order), M = min(⌈n^e⌉, 48)
//!   with e = 2/(7 + tanh((1500 − n)/500)); class j holds the ranks in (j n/M, (j + 1) n/M];
//! - f_Y and each class's f_{Y|j}: Gaussian kernel densities with Silverman's bandwidth
//!   h = s (3n/4)^(−1/5) (s the sample standard deviation, divisor n − 1), on 100 points
//!   evenly spaced over [min y, max y];
//! - δ̂_i = Σ_j n_j/(2n) ∫ |f_Y − f_{Y|j}| dy (trapezoidal rule; a class whose outputs are all
//!   equal is skipped), and S1_i = Σ_j (n_j/n)(ȳ_j − ȳ)² / Var(y) (population variance);
//! - B bootstrap resamples of the n points (each its own ChaCha8 stream, the same draws for
//!   every factor and output; the grid and classes as for the data): δ = 2 δ̂ − mean_b δ̂_b
//!   (the bias-reduced estimate) with half-width z × std_b δ̂_b, and S1's half-width
//!   z × std_b S1_b.
//!
//! These are the estimators of SALib's `delta` module (calc_delta, sobol_first; its "raw"
//! bootstrap), which tests/python/test_salib.py checks on the same samples.
//!
//! A Morris plan is refused: its rows are trajectories on a grid of p levels, so each factor
//! takes p values and the class densities are degenerate; so is a one-at-a-time plan.
//!
//! Job keys (a design of its own): `samples` (n, default 1024, range [16, 65536]),
//! `bootstrap` and `confidence`.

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
use super::sobol::{MAX_FACTORS, MAX_SAMPLES};
use crate::error::{Result, SensitivityError};
use crate::factor::Factor;
use crate::stats::{half_widths, resample_rng, std_dev, z_value};

/// Points of the output grid the densities are evaluated on.
pub const GRID_POINTS: usize = 100;
/// The most classes per factor.
pub const MAX_CLASSES: usize = 48;

/// δ design settings: a random sample of `samples` points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Delta {
    /// Number of points n (rows).
    pub samples: usize,
}

/// δ and the given-data first-order index of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DeltaIndices {
    /// Output name.
    pub output: String,
    /// Factor names.
    pub factors: Vec<String>,
    /// Bias-reduced δ (Plischke et al. 2013, eq. 30): 2 δ̂ − mean of the bootstrap δ̂.
    pub delta: Vec<f64>,
    /// Bootstrap half-width of δ at `confidence`.
    pub delta_conf: Vec<f64>,
    /// The plug-in estimate δ̂ from all points.
    pub delta_hat: Vec<f64>,
    /// First-order index from the class means.
    #[serde(rename = "S1")]
    pub s1: Vec<f64>,
    /// Bootstrap half-width of S1.
    #[serde(rename = "S1_conf")]
    pub s1_conf: Vec<f64>,
    /// Confidence level of the half-widths.
    pub confidence: f64,
    /// Classes per factor, M.
    pub classes: usize,
    /// Points analysed (the sample: all rows of a δ design, A and B of a Sobol design).
    pub samples: usize,
    /// Rows of the plan (model evaluations).
    pub evaluations: usize,
}

impl SensitivityMethod for Delta {
    type Indices = DeltaIndices;

    const HELP: &'static str =
        "Borgonovo's delta and first-order index from given data (a random design, or a Sobol plan's rows)";
    const KEYS: &'static [Key] = &[Key::Samples, Key::Bootstrap, Key::Confidence];
    const SIZE: Key = Key::Samples;
    const NEEDS_BOUNDS: bool = false;
    const SIZE_RANGE: (usize, usize) = (16, MAX_SAMPLES);

    fn from_keys(keys: &Keys, factors: &[Factor]) -> Result<Delta> {
        let samples = keys.samples.unwrap_or(1024);
        let (min, max) = Self::SIZE_RANGE;
        if !(min..=max).contains(&samples) {
            return Err(
                ConfigError::new("samples", samples, format!("must be in [{min}, {max}]")).into(),
            );
        }
        if factors.len() > MAX_FACTORS {
            return Err(ConfigError::new(
                "factors",
                format!("{} factors", factors.len()),
                format!("a delta job takes at most {MAX_FACTORS} factors"),
            )
            .into());
        }
        Ok(Delta { samples })
    }

    fn builtin_settings(_point: &[f64]) -> String {
        "samples = 256\n".to_string()
    }

    fn size(&self) -> usize {
        self.samples
    }

    fn row_count(&self, _factors: usize) -> usize {
        self.samples
    }

    /// The first `samples` points of the Owen-scrambled Sobol sequence of `seed` in D
    /// dimensions, mapped through the factors' distributions.
    fn rows(&self, factors: &[Factor], seed: u64) -> Vec<Vec<f64>> {
        let s = (seed ^ (seed >> 32)) as u32;
        (0..self.samples)
            .map(|j| {
                factors
                    .iter()
                    .enumerate()
                    .map(|(i, f)| f.value(f64::from(sobol_burley::sample(j as u32, i as u32, s))))
                    .collect()
            })
            .collect()
    }

    fn describe(&self) -> String {
        format!("delta (given data), n = {} points", self.samples)
    }

    fn sample_rows(&self, _factors: usize) -> std::result::Result<Vec<usize>, String> {
        Ok((0..self.samples).collect())
    }

    fn from_sample(rows: usize) -> Option<Delta> {
        Some(Delta { samples: rows })
    }

    fn analyze(&self, input: &AnalysisInput) -> Result<Vec<DeltaIndices>> {
        let (d, n) = (input.factors.len(), input.rows.len());
        if n != self.samples {
            return Err(SensitivityError::Plan(format!(
                "{n} rows for a delta analysis of {} points",
                self.samples
            )));
        }
        if n < Self::SIZE_RANGE.0 {
            return Err(SensitivityError::Plan(format!(
                "{n} points are too few for a delta analysis (at least {})",
                Self::SIZE_RANGE.0
            )));
        }
        let z = z_value(input.bootstrap.confidence);
        let x: Vec<Vec<f64>> = (0..d)
            .map(|i| input.rows.iter().map(|r| r[i]).collect())
            .collect();
        let bounds = class_bounds(n);
        // Each bootstrap replicate draws n points from its own stream; the same draws serve
        // every factor and output.
        let draws: Vec<Vec<usize>> = (0..input.bootstrap.resamples)
            .into_par_iter()
            .map(|b| {
                let mut rng = resample_rng(input.seed, b);
                (0..n).map(|_| rng.random_range(0..n)).collect()
            })
            .collect();
        Ok(input
            .columns
            .iter()
            .zip(input.outputs)
            .map(|(y, name)| {
                let grid = output_grid(y);
                let all: Vec<usize> = (0..n).collect();
                let point = given_data(y, &x, &all, &grid, &bounds);
                let reps: Vec<(Vec<f64>, Vec<f64>)> = draws
                    .par_iter()
                    .map(|idx| {
                        let e = given_data(y, &x, idx, &grid, &bounds);
                        (e.delta, e.s1)
                    })
                    .collect();
                let (rep_delta, rep_s1): (Vec<Vec<f64>>, Vec<Vec<f64>>) = reps.into_iter().unzip();
                let delta = (0..d)
                    .map(|i| {
                        let mean =
                            rep_delta.iter().map(|r| r[i]).sum::<f64>() / rep_delta.len() as f64;
                        2.0 * point.delta[i] - mean
                    })
                    .collect();
                DeltaIndices {
                    output: name.clone(),
                    factors: input.factor_names(),
                    delta,
                    delta_conf: half_widths(&rep_delta, d, z),
                    delta_hat: point.delta,
                    s1: point.s1,
                    s1_conf: half_widths(&rep_s1, d, z),
                    confidence: input.bootstrap.confidence,
                    classes: bounds.len() - 1,
                    samples: n,
                    evaluations: input.evaluations,
                }
            })
            .collect())
    }

    fn markdown(indices: &[DeltaIndices]) -> String {
        let mut s = String::new();
        for r in indices {
            let pct = r.confidence * 100.0;
            let _ = writeln!(
                s,
                "### Moment-independent δ of `{}` ({} points of {} evaluations, {} classes, ± = {pct} % half-width)\n",
                r.output, r.samples, r.evaluations, r.classes
            );
            s.push_str("| factor | δ | ± | δ̂ | S1 | ± |\n|---|---:|---:|---:|---:|---:|\n");
            for i in ranking(&r.delta) {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} |",
                    r.factors[i],
                    num(r.delta[i]),
                    num(r.delta_conf[i]),
                    num(r.delta_hat[i]),
                    num(r.s1[i]),
                    num(r.s1_conf[i])
                );
            }
            s.push('\n');
        }
        s
    }

    /// δ and S1 bars with half-width whiskers, one panel per output.
    fn plot(
        indices: &[DeltaIndices],
        path: &Path,
        _value_label: Option<&str>,
    ) -> std::result::Result<(), PlotError> {
        let panels: Vec<BarPanel> = indices
            .iter()
            .map(|r| BarPanel {
                title: format!("{} ({} points)", r.output, r.samples),
                value_label: format!(
                    "index (whiskers: {} % bootstrap half-width)",
                    r.confidence * 100.0
                ),
                categories: &r.factors,
                groups: vec![
                    BarGroup {
                        label: "δ (moment-independent)".into(),
                        color: PALETTE[0],
                        values: &r.delta,
                        conf: Some(&r.delta_conf),
                    },
                    BarGroup {
                        label: "S1 (given data)".into(),
                        color: PALETTE[1],
                        values: &r.s1,
                        conf: Some(&r.s1_conf),
                    },
                ],
            })
            .collect();
        let factors = indices.first().map_or(0, |r| r.factors.len()) as u32;
        let (cols, size) = grid_layout(panels.len(), 2, 760, 150 + 46 * factors);
        bar_grid(
            path,
            "Moment-independent δ (given data)",
            &panels,
            cols,
            size,
        )
    }
}

/// The class edges in rank: j n/M for j < M, then n (M classes of equal frequency).
fn class_bounds(n: usize) -> Vec<f64> {
    let e = 2.0 / (7.0 + ((1500.0 - n as f64) / 500.0).tanh());
    let classes = ((n as f64).powf(e).ceil() as usize).clamp(1, MAX_CLASSES);
    let step = n as f64 / classes as f64;
    (0..=classes)
        .map(|j| {
            if j == classes {
                n as f64
            } else {
                j as f64 * step
            }
        })
        .collect()
}

/// [`GRID_POINTS`] points evenly spaced over [min y, max y] (the last exactly max y).
fn output_grid(y: &[f64]) -> Vec<f64> {
    let lo = y.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let step = (hi - lo) / (GRID_POINTS - 1) as f64;
    (0..GRID_POINTS)
        .map(|k| {
            if k == GRID_POINTS - 1 {
                hi
            } else {
                lo + k as f64 * step
            }
        })
        .collect()
}

/// Gaussian kernel density of `data` with Silverman's bandwidth, on `grid`; `None` when the
/// data have no spread.
fn density(data: &[f64], grid: &[f64]) -> Option<Vec<f64>> {
    let n = data.len() as f64;
    let sd = std_dev(data);
    if sd.is_nan() || sd <= 0.0 {
        return None;
    }
    let factor = (n * 3.0 / 4.0).powf(-0.2);
    let h2 = sd * sd * factor * factor;
    let norm = 1.0 / (n * (2.0 * std::f64::consts::PI * h2).sqrt());
    Some(
        grid.iter()
            .map(|&g| {
                data.iter()
                    .map(|&x| (-(g - x) * (g - x) / (2.0 * h2)).exp())
                    .sum::<f64>()
                    * norm
            })
            .collect(),
    )
}

/// Trapezoidal rule of `f` over `grid`.
fn trapezoid(f: &[f64], grid: &[f64]) -> f64 {
    f.windows(2)
        .zip(grid.windows(2))
        .map(|(f, g)| (g[1] - g[0]) * (f[0] + f[1]) / 2.0)
        .sum()
}

/// δ̂ and S1 per factor.
struct GivenData {
    delta: Vec<f64>,
    s1: Vec<f64>,
}

/// δ̂ and S1 of every factor from the points `idx` (repeats allowed: a bootstrap resample),
/// with the data's output grid and class edges.
fn given_data(y: &[f64], x: &[Vec<f64>], idx: &[usize], grid: &[f64], bounds: &[f64]) -> GivenData {
    let n = idx.len();
    let ys: Vec<f64> = idx.iter().map(|&k| y[k]).collect();
    let mean = ys.iter().sum::<f64>() / n as f64;
    let variance = ys.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n as f64;
    let fy = density(&ys, grid);
    let mut delta = Vec::with_capacity(x.len());
    let mut s1 = Vec::with_capacity(x.len());
    for xi in x {
        // Ranks 1..n of the resampled x, ties in resample order (a stable sort).
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| xi[idx[a]].total_cmp(&xi[idx[b]]));
        let (mut d_hat, mut vi) = (0.0, 0.0);
        let mut start = 0;
        for w in bounds.windows(2) {
            // Positions p (rank p + 1) with w[0] < p + 1 <= w[1].
            let mut end = start;
            while end < n && (end + 1) as f64 <= w[1] {
                end += 1;
            }
            let class: Vec<f64> = order[start..end].iter().map(|&p| ys[p]).collect();
            start = end;
            if class.is_empty() {
                continue;
            }
            let nm = class.len() as f64;
            let class_mean = class.iter().sum::<f64>() / nm;
            vi += nm / n as f64 * (class_mean - mean) * (class_mean - mean);
            if let (Some(fy), Some(fc)) = (&fy, density(&class, grid)) {
                let diff: Vec<f64> = fy.iter().zip(&fc).map(|(a, b)| (a - b).abs()).collect();
                d_hat += nm / (2.0 * n as f64) * trapezoid(&diff, grid);
            }
        }
        delta.push(if fy.is_some() { d_hat } else { f64::NAN });
        s1.push(if variance > 0.0 { vi / variance } else { 0.0 });
    }
    GivenData { delta, s1 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes_follow_the_sample_size() {
        // n = 2048: e = 2/(7 + tanh(-1.096)) = 0.3174..., ⌈2048^e⌉ = 12 classes.
        let b = class_bounds(2048);
        assert_eq!(b.len(), 13);
        assert_eq!((b[0], b[12]), (0.0, 2048.0));
        assert!((b[1] - 2048.0 / 12.0).abs() < 1e-12);
        // Large samples are capped at 48 classes.
        assert_eq!(class_bounds(1 << 20).len(), 49);
    }

    #[test]
    fn density_integrates_to_one_and_matches_a_single_kernel() {
        let data = [0.0, 1.0];
        let grid: Vec<f64> = (0..2001).map(|k| -10.0 + k as f64 * 0.01).collect();
        let f = density(&data, &grid).expect("spread");
        assert!((trapezoid(&f, &grid) - 1.0).abs() < 1e-9);
        // sd = 1/√2, h² = sd² (3/2)^(-2/5); at 0.5 both kernels are at distance 0.5.
        let h2 = 0.5 * 1.5f64.powf(-0.4);
        let at = density(&data, &[0.5]).expect("spread")[0];
        let want = (-0.125 / h2).exp() / (2.0 * std::f64::consts::PI * h2).sqrt();
        assert!((at - want).abs() < 1e-15);
        assert!(density(&[2.0, 2.0], &grid).is_none());
    }
}
