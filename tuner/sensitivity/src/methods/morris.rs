//! Morris elementary effects (Morris 1991), with the μ* of Campolongo et al. (2007); design §12.
//!
//! Grid: p levels {0, 1/(p−1), …, 1} of the unit cube (p even), jump Δ = p/(2(p−1)) (so every
//! jump lands on the grid). A trajectory starts at a random grid point, then moves each factor
//! once by ±Δ in a random order: D + 1 rows, r (D + 1) in all, rows t(D+1) .. (t+1)(D+1) being
//! trajectory t. The elementary effect of factor i on a step is EE = (y_after − y_before)/(±Δ),
//! in output units per unit of the factor's normalised range (as SALib). Per factor:
//! μ = mean EE, μ* = mean |EE|, σ = sample standard deviation of EE (n − 1), and the half-width
//! of μ* from a bootstrap over trajectories (z × std of the resampled μ*).
//!
//! Job keys: `trajectories` (r, default 10, range [2, 1000000]), `levels` (p, even, default 4,
//! range [2, 1000]), `bootstrap` and `confidence`.

use std::fmt::Write as _;
use std::path::Path;

use quadform_model::ConfigError;
use quadform_plot::bars::{scatter_grid, ScatterPanel, ScatterPoint};
use quadform_plot::PlotError;
use rand::seq::SliceRandom;
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::format::{grid_layout, num, ranking};
use super::method::{AnalysisInput, Key, Keys, SensitivityMethod};
use crate::error::{Result, SensitivityError};
use crate::factor::Factor;
use crate::stats::{design_rng, half_widths, resample_rng, std_dev, z_value};

/// Morris design settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Morris {
    /// Number of trajectories r.
    pub trajectories: usize,
    /// Grid levels p (even, ≥ 2).
    pub levels: usize,
}

/// Morris statistics of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MorrisIndices {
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

/// The unit-scale jump Δ = p/(2(p−1)) of a p-level grid.
pub fn delta(levels: usize) -> f64 {
    levels as f64 / (2.0 * (levels - 1) as f64)
}

impl SensitivityMethod for Morris {
    type Indices = MorrisIndices;

    const HELP: &'static str = "Morris elementary effects (screening)";
    const KEYS: &'static [Key] = &[
        Key::Trajectories,
        Key::Levels,
        Key::Bootstrap,
        Key::Confidence,
    ];
    const SIZE: Key = Key::Trajectories;
    const NEEDS_BOUNDS: bool = true;
    const SIZE_RANGE: (usize, usize) = (2, 1_000_000);

    fn from_keys(keys: &Keys, _factors: &[Factor]) -> Result<Morris> {
        let trajectories = keys.trajectories.unwrap_or(10);
        let (min, max) = Self::SIZE_RANGE;
        if !(min..=max).contains(&trajectories) {
            return Err(ConfigError::new(
                "trajectories",
                trajectories,
                format!("must be in [{min}, {max}]"),
            )
            .into());
        }
        let levels = keys.levels.unwrap_or(4);
        if levels < 2 || !levels.is_multiple_of(2) || levels > 1000 {
            return Err(
                ConfigError::new("levels", levels, "must be an even number in [2, 1000]").into(),
            );
        }
        Ok(Morris {
            trajectories,
            levels,
        })
    }

    fn builtin_settings(_point: &[f64]) -> String {
        "trajectories = 20\nlevels = 4\n".to_string()
    }

    fn size(&self) -> usize {
        self.trajectories
    }

    fn row_count(&self, factors: usize) -> usize {
        self.trajectories * (factors + 1)
    }

    /// Trajectories from the ChaCha8 stream of `seed`.
    fn rows(&self, factors: &[Factor], seed: u64) -> Vec<Vec<f64>> {
        let (d, levels) = (factors.len(), self.levels);
        let half = levels / 2; // the jump in grid steps
        let value = |i: usize, level: usize| factors[i].value(level as f64 / (levels - 1) as f64);
        let mut rng = design_rng(seed);
        let mut rows = Vec::with_capacity(self.row_count(d));
        let mut order: Vec<usize> = (0..d).collect();
        let mut level = vec![0usize; d];
        let mut up = vec![false; d];
        for _ in 0..self.trajectories {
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

    fn describe(&self) -> String {
        format!(
            "Morris, r = {} trajectories, p = {} levels",
            self.trajectories, self.levels
        )
    }

    fn sample_rows(&self, _factors: usize) -> std::result::Result<Vec<usize>, String> {
        Err(format!(
            "its rows are trajectories on a grid of {} levels (each factor takes {} values and \
             consecutive rows differ in one factor), on which the class densities of a \
             given-data method are degenerate; use a sobol or delta design",
            self.levels, self.levels
        ))
    }

    fn analyze(&self, input: &AnalysisInput) -> Result<Vec<MorrisIndices>> {
        let d = input.factors.len();
        let r = input.rows.len() / (d + 1);
        let steps = steps(input.rows, d, r)?;
        let delta = delta(self.levels);
        let z = z_value(input.bootstrap.confidence);
        // Each bootstrap replicate draws r trajectory indices from its own stream; the same
        // draws serve every output.
        let draws: Vec<Vec<usize>> = (0..input.bootstrap.resamples)
            .into_par_iter()
            .map(|b| {
                let mut rng = resample_rng(input.seed, b);
                (0..r).map(|_| rng.random_range(0..r)).collect()
            })
            .collect();
        Ok(input
            .columns
            .iter()
            .zip(input.outputs)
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
                let mu_star: Vec<f64> =
                    (0..d).map(|i| mean_of(&f64::abs, i, &mut (0..r))).collect();
                let sigma: Vec<f64> = (0..d)
                    .map(|i| {
                        let column: Vec<f64> = (0..r).map(|t| ee[t * d + i]).collect();
                        std_dev(&column)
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
                    output: name.clone(),
                    factors: input.factor_names(),
                    mu,
                    mu_star,
                    sigma,
                    mu_star_conf: half_widths(&reps, d, z),
                    confidence: input.bootstrap.confidence,
                    evaluations: input.evaluations,
                }
            })
            .collect())
    }

    fn markdown(indices: &[MorrisIndices]) -> String {
        let mut s = String::new();
        for r in indices {
            let pct = r.confidence * 100.0;
            let _ = writeln!(
                s,
                "### Morris elementary effects of `{}` ({} evaluations, ± = {pct} % half-width)\n",
                r.output, r.evaluations
            );
            s.push_str("| factor | μ* | ± | μ | σ |\n|---|---:|---:|---:|---:|\n");
            for i in ranking(&r.mu_star) {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} |",
                    r.factors[i],
                    num(r.mu_star[i]),
                    num(r.mu_star_conf[i]),
                    num(r.mu[i]),
                    num(r.sigma[i])
                );
            }
            s.push('\n');
        }
        s
    }

    /// The μ*–σ plane, one panel per output, μ* half-widths as whiskers.
    fn plot(
        indices: &[MorrisIndices],
        path: &Path,
        _value_label: Option<&str>,
    ) -> std::result::Result<(), PlotError> {
        let panels: Vec<ScatterPanel> = indices
            .iter()
            .map(|r| ScatterPanel {
                title: format!("{} ({} evaluations)", r.output, r.evaluations),
                x_label: format!(
                    "μ* (mean |elementary effect|; whiskers {} %)",
                    r.confidence * 100.0
                ),
                y_label: "σ (std of elementary effects)".into(),
                points: r
                    .factors
                    .iter()
                    .enumerate()
                    .map(|(i, name)| ScatterPoint {
                        label: name.clone(),
                        x: r.mu_star[i],
                        y: r.sigma[i],
                        x_err: Some(r.mu_star_conf[i]),
                    })
                    .collect(),
                rays: vec![(1.0, "σ = μ*".into()), (0.1, "σ = 0.1 μ*".into())],
            })
            .collect();
        let (cols, size) = grid_layout(panels.len(), 2, 760, 600);
        scatter_grid(path, "Morris screening: μ* vs σ", &panels, cols, size)
    }
}

/// One step of a trajectory: the factor moved and whether it moved up.
#[derive(Debug, Clone, Copy)]
struct Step {
    factor: usize,
    up: bool,
}

/// Recovers the steps of `trajectories` trajectories of `d` factors from the rows (exactly one
/// factor changes per step, each factor once per trajectory).
fn steps(rows: &[Vec<f64>], d: usize, trajectories: usize) -> Result<Vec<Step>> {
    let mut steps = Vec::with_capacity(trajectories * d);
    for t in 0..trajectories {
        let mut moved = vec![false; d];
        for s in 0..d {
            let r = t * (d + 1) + s;
            let (before, after) = (&rows[r], &rows[r + 1]);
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
