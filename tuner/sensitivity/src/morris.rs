//! Morris elementary effects (Morris 1991), with the μ* of Campolongo et al. (2007).
//!
//! Grid: p levels {0, 1/(p−1), …, 1} of the unit cube (p even), jump Δ = p/(2(p−1)) (so every
//! jump lands on the grid). A trajectory starts at a random grid point, then moves each factor
//! once by ±Δ in a random order: D + 1 rows, r (D + 1) in all, rows t(D+1) .. (t+1)(D+1) being
//! trajectory t. The elementary effect of factor i on a step is EE = (y_after − y_before)/(±Δ),
//! in output units per unit of the factor's normalised range (as SALib). Per factor:
//! μ = mean EE, μ* = mean |EE|, σ = sample standard deviation of EE (n − 1), and the half-width
//! of μ* from a bootstrap over trajectories (z × std of the resampled μ*).

use rand::seq::SliceRandom;
use rand::Rng;
use rayon::prelude::*;
use serde::Serialize;

use super::stats::{design_rng, half_widths, resample_rng, z_value};
use super::{Factor, Method, Plan, Result, SensitivityError};

/// The unit-scale jump Δ = p/(2(p−1)) of a p-level grid.
pub fn delta(levels: usize) -> f64 {
    levels as f64 / (2.0 * (levels - 1) as f64)
}

/// The design rows: `trajectories` Morris trajectories on a `levels`-level grid, from the
/// ChaCha8 stream of `seed`. `levels` must be even and ≥ 2.
pub fn design(factors: &[Factor], trajectories: usize, levels: usize, seed: u64) -> Vec<Vec<f64>> {
    let d = factors.len();
    let half = levels / 2; // the jump in grid steps
    let value = |i: usize, level: usize| factors[i].value(level as f64 / (levels - 1) as f64);
    let mut rng = design_rng(seed);
    let mut rows = Vec::with_capacity(trajectories * (d + 1));
    let mut order: Vec<usize> = (0..d).collect();
    let mut level = vec![0usize; d];
    let mut up = vec![false; d];
    for _ in 0..trajectories {
        for i in 0..d {
            let base = rng.random_range(0..half);
            up[i] = rng.random_bool(0.5);
            level[i] = if up[i] { base } else { base + half };
        }
        order.sort_unstable();
        order.shuffle(&mut rng);
        let mut row: Vec<f64> = (0..d).map(|i| value(i, level[i])).collect();
        rows.push(row.clone());
        for &i in &order {
            level[i] = if up[i] {
                level[i] + half
            } else {
                level[i] - half
            };
            row[i] = value(i, level[i]);
            rows.push(row.clone());
        }
    }
    rows
}

/// Morris statistics of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MorrisIndices {
    /// Always `morris`.
    pub method: Method,
    /// Output name.
    pub output: String,
    /// Factor names.
    pub factors: Vec<String>,
    /// Mean elementary effect per factor (output units per normalised range).
    pub mu: Vec<f64>,
    /// Mean absolute elementary effect per factor.
    pub mu_star: Vec<f64>,
    /// Sample standard deviation of the elementary effects per factor.
    pub sigma: Vec<f64>,
    /// Bootstrap half-width of μ* at `confidence`.
    pub mu_star_conf: Vec<f64>,
    /// Confidence level of `mu_star_conf`.
    pub confidence: f64,
    /// Number of model evaluations.
    pub evaluations: usize,
}

/// One step of a trajectory: the factor moved and whether it moved up.
#[derive(Debug, Clone, Copy)]
struct Step {
    factor: usize,
    up: bool,
}

/// Recovers the steps of every trajectory from the rows (exactly one factor changes per step,
/// each factor once per trajectory).
fn steps(plan: &Plan, trajectories: usize) -> Result<Vec<Step>> {
    let d = plan.factors.len();
    let mut steps = Vec::with_capacity(trajectories * d);
    for t in 0..trajectories {
        let mut moved = vec![false; d];
        for s in 0..d {
            let r = t * (d + 1) + s;
            let (before, after) = (&plan.rows[r], &plan.rows[r + 1]);
            let mut changed = (0..d).filter(|&i| before[i].to_bits() != after[i].to_bits());
            let (Some(factor), None) = (changed.next(), changed.next()) else {
                return Err(SensitivityError::Plan(format!(
                    "rows {r} and {} of a Morris plan do not differ in exactly one factor",
                    r + 1
                )));
            };
            if std::mem::replace(&mut moved[factor], true) {
                return Err(SensitivityError::Plan(format!(
                    "trajectory {t} moves factor {factor} twice"
                )));
            }
            steps.push(Step {
                factor,
                up: after[factor] > before[factor],
            });
        }
    }
    Ok(steps)
}

/// Analyses every output column of a Morris plan.
pub fn analyze(plan: &Plan, levels: usize, columns: &[Vec<f64>]) -> Result<Vec<MorrisIndices>> {
    let d = plan.factors.len();
    let r = plan.rows.len() / (d + 1);
    let steps = steps(plan, r)?;
    let delta = delta(levels);
    let z = z_value(plan.bootstrap.confidence);
    let resamples = plan.bootstrap.resamples;
    // Each bootstrap replicate draws r trajectory indices from its own stream; the same draws
    // serve every output.
    let draws: Vec<Vec<usize>> = (0..resamples)
        .into_par_iter()
        .map(|b| {
            let mut rng = resample_rng(plan.seed, b);
            (0..r).map(|_| rng.random_range(0..r)).collect()
        })
        .collect();
    Ok(columns
        .iter()
        .zip(&plan.outputs)
        .map(|(y, name)| {
            // ee[t * d + i]: the elementary effect of factor i in trajectory t.
            let mut ee = vec![0.0; r * d];
            for t in 0..r {
                for s in 0..d {
                    let row = t * (d + 1) + s;
                    let step = steps[t * d + s];
                    let dy = y[row + 1] - y[row];
                    ee[t * d + step.factor] = if step.up { dy / delta } else { -dy / delta };
                }
            }
            let mean_of =
                |f: &dyn Fn(f64) -> f64, i: usize, idx: &mut dyn Iterator<Item = usize>| {
                    let mut sum = 0.0;
                    let mut n = 0usize;
                    for t in idx {
                        sum += f(ee[t * d + i]);
                        n += 1;
                    }
                    sum / n as f64
                };
            let mu: Vec<f64> = (0..d).map(|i| mean_of(&|e| e, i, &mut (0..r))).collect();
            let mu_star: Vec<f64> = (0..d).map(|i| mean_of(&f64::abs, i, &mut (0..r))).collect();
            let sigma: Vec<f64> = (0..d)
                .map(|i| {
                    let column: Vec<f64> = (0..r).map(|t| ee[t * d + i]).collect();
                    super::stats::std_dev(&column)
                })
                .collect();
            let reps: Vec<Vec<f64>> = draws
                .par_iter()
                .map(|idx| {
                    (0..d)
                        .map(|i| mean_of(&f64::abs, i, &mut idx.iter().copied()))
                        .collect()
                })
                .collect();
            MorrisIndices {
                method: Method::Morris,
                output: name.clone(),
                factors: plan.factors.iter().map(|f| f.name.clone()).collect(),
                mu,
                mu_star,
                sigma,
                mu_star_conf: half_widths(&reps, d, z),
                confidence: plan.bootstrap.confidence,
                evaluations: plan.rows.len(),
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jump_lands_on_the_grid() {
        for p in [2usize, 4, 6, 8] {
            let steps = delta(p) * (p - 1) as f64;
            assert_eq!(steps, (p / 2) as f64, "p = {p}");
        }
        assert_eq!(delta(4), 2.0 / 3.0);
    }
}
