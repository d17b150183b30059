//! One-at-a-time sweeps (design §12): each factor in turn takes `levels` evenly spaced values
//! over its range while the others stay at the nominal point. Rows are factor-major: rows
//! i·levels .. (i+1)·levels sweep factor i from lo to hi; D × levels rows.
//!
//! Job keys: `levels` (points per factor, default 5, range [2, 100000]) and `nominal` (the point
//! swept around, one value per factor within its range; default the range centers). No
//! bootstrap: a sweep has no sampling error.

use std::fmt::Write as _;
use std::path::Path;

use plotters::style::RGBColor;
use quadform_model::error::{check_range, ConfigError};
use quadform_plot::bars::{curve_grid, Curve, CurvePanel};
use quadform_plot::{PlotError, PALETTE};
use serde::{Deserialize, Serialize};

use super::format::{grid_layout, num, ranking};
use super::method::{AnalysisInput, Key, Keys, SensitivityMethod};
use crate::error::{Result, SensitivityError};
use crate::factor::Factor;

/// One-at-a-time design settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Oat {
    /// Points per factor (≥ 2), lo and hi included.
    pub levels: usize,
    /// The point swept around, one value per factor.
    pub nominal: Vec<f64>,
}

/// The sweeps of one output.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OatSweep {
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

impl SensitivityMethod for Oat {
    type Indices = OatSweep;

    const HELP: &'static str = "One-at-a-time sweeps around a point";
    const KEYS: &'static [Key] = &[Key::Levels, Key::Nominal];
    const SIZE: Key = Key::Levels;
    const NEEDS_BOUNDS: bool = true;
    const SIZE_RANGE: (usize, usize) = (2, 100_000);

    fn from_keys(keys: &Keys, factors: &[Factor]) -> Result<Oat> {
        let levels = keys.levels.unwrap_or(5);
        let (min, max) = Self::SIZE_RANGE;
        if !(min..=max).contains(&levels) {
            return Err(
                ConfigError::new("levels", levels, format!("must be in [{min}, {max}]")).into(),
            );
        }
        let nominal = match keys.nominal {
            None => factors.iter().map(|f| f.value(0.5)).collect(),
            Some(v) => {
                if v.len() != factors.len() {
                    return Err(ConfigError::new(
                        "nominal",
                        format!("{} values", v.len()),
                        format!("must have one value per factor ({})", factors.len()),
                    )
                    .into());
                }
                for (i, (x, f)) in v.iter().zip(factors).enumerate() {
                    let (lo, hi) = f.support();
                    check_range(&format!("nominal[{i}]"), *x, lo, hi, "")?;
                }
                v.to_vec()
            }
        };
        Ok(Oat { levels, nominal })
    }

    fn builtin_settings(point: &[f64]) -> String {
        let nominal: Vec<String> = point.iter().map(|v| format!("{v:?}")).collect();
        format!("levels = 5\nnominal = [{}]\n", nominal.join(", "))
    }

    fn size(&self) -> usize {
        self.levels
    }

    fn row_count(&self, factors: usize) -> usize {
        factors * self.levels
    }

    fn rows(&self, factors: &[Factor], _seed: u64) -> Vec<Vec<f64>> {
        let mut rows = Vec::with_capacity(self.row_count(factors.len()));
        for (i, f) in factors.iter().enumerate() {
            for l in 0..self.levels {
                let mut row = self.nominal.clone();
                row[i] = f.value(l as f64 / (self.levels - 1) as f64);
                rows.push(row);
            }
        }
        rows
    }

    fn describe(&self) -> String {
        format!("one-at-a-time, {} levels per factor", self.levels)
    }

    fn sample_rows(&self, _factors: usize) -> std::result::Result<Vec<usize>, String> {
        Err(
            "its rows sweep one factor at a time around a point, not a random sample of the \
             inputs; use a sobol or delta design"
                .to_string(),
        )
    }

    fn analyze(&self, input: &AnalysisInput) -> Result<Vec<OatSweep>> {
        let (d, levels) = (input.factors.len(), self.levels);
        // Each sweep row differs from the nominal point in its own factor only.
        for (r, row) in input.rows.iter().enumerate() {
            let i = r / levels;
            if row
                .iter()
                .zip(&self.nominal)
                .enumerate()
                .any(|(k, (x, n))| k != i && x.to_bits() != n.to_bits())
            {
                return Err(SensitivityError::Plan(format!(
                    "row {r} of a one-at-a-time plan moves a factor other than {i}"
                )));
            }
        }
        let level_values: Vec<Vec<f64>> = (0..d)
            .map(|i| (0..levels).map(|l| input.rows[i * levels + l][i]).collect())
            .collect();
        Ok(input
            .columns
            .iter()
            .zip(input.outputs)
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
                    output: name.clone(),
                    factors: input.factor_names(),
                    nominal: self.nominal.clone(),
                    levels: level_values.clone(),
                    values,
                    swing,
                    evaluations: input.evaluations,
                }
            })
            .collect())
    }

    fn markdown(indices: &[OatSweep]) -> String {
        let mut s = String::new();
        for r in indices {
            let _ = writeln!(
                s,
                "### One-at-a-time sweeps of `{}` ({} evaluations)\n",
                r.output, r.evaluations
            );
            s.push_str("| factor | nominal | min | max | swing |\n|---|---:|---:|---:|---:|\n");
            for i in ranking(&r.swing) {
                let min = r.values[i].iter().copied().fold(f64::INFINITY, f64::min);
                let max = r.values[i]
                    .iter()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max);
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} |",
                    r.factors[i],
                    num(r.nominal[i]),
                    num(min),
                    num(max),
                    num(r.swing[i])
                );
            }
            s.push('\n');
        }
        s
    }

    /// One panel per factor, one curve per output, the nominal value dashed.
    fn plot(
        indices: &[OatSweep],
        path: &Path,
        value_label: Option<&str>,
    ) -> std::result::Result<(), PlotError> {
        let Some(first) = indices.first() else {
            return Ok(());
        };
        let y_label = value_label.unwrap_or(&first.output).to_string();
        let panels: Vec<CurvePanel> = first
            .factors
            .iter()
            .enumerate()
            .map(|(i, factor)| CurvePanel {
                title: format!("sweep of {factor}"),
                x_label: factor.clone(),
                y_label: y_label.clone(),
                curves: indices
                    .iter()
                    .enumerate()
                    .map(|(k, r)| Curve {
                        color: PALETTE[k % PALETTE.len()],
                        x: &r.levels[i],
                        y: &r.values[i],
                    })
                    .collect(),
                marker: Some(first.nominal[i]),
            })
            .collect();
        let mut legend: Vec<(String, RGBColor)> = indices
            .iter()
            .enumerate()
            .map(|(k, r)| (r.output.clone(), PALETTE[k % PALETTE.len()]))
            .collect();
        legend.push(("nominal point (dashed)".into(), RGBColor(120, 120, 120)));
        let (cols, size) = grid_layout(panels.len(), 3, 520, 380);
        curve_grid(
            path,
            "One-at-a-time sweeps (other factors at the nominal point)",
            &panels,
            &legend,
            cols,
            (size.0, size.1 + 26),
        )
    }
}
