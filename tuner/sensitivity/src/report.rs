//! Report writers: JSON (one object per output, the keys) and a Markdown table.

use std::fmt::Write as _;
use std::path::Path;

use serde_json::Value;

use super::{Analysis, Result, SensitivityError};

impl Analysis {
    /// The report as JSON. Each output gives one object: Sobol
    /// `{"method": "sobol", "output", "factors", "S1", "S1_conf", "ST", "ST_conf", "confidence",
    /// "evaluations"}`, Morris `{"method": "morris", "output", "factors", "mu", "mu_star", "sigma",
    /// "mu_star_conf", "confidence", "evaluations"}`, one-at-a-time `{"method": "oat", "output",
    /// "factors", "nominal", "levels", "values", "swing", "evaluations"}`. One output: that
    /// object; several: an array of them in output order. NaN (a constant output) is `null`.
    pub fn to_json(&self) -> Value {
        let items: Result<Vec<Value>, serde_json::Error> = match self {
            Analysis::Oat(v) => v.iter().map(serde_json::to_value).collect(),
            Analysis::Morris(v) => v.iter().map(serde_json::to_value).collect(),
            Analysis::Sobol(v) => v.iter().map(serde_json::to_value).collect(),
        };
        let mut items = items.unwrap_or_default();
        if items.len() == 1 {
            items.pop().unwrap_or(Value::Null)
        } else {
            Value::Array(items)
        }
    }

    /// The report as Markdown: per output a heading and a table, factors ranked by ST (Sobol),
    /// μ* (Morris) or swing (one-at-a-time), largest first.
    pub fn to_markdown(&self) -> String {
        let mut s = String::new();
        match self {
            Analysis::Sobol(v) => {
                for r in v {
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
            }
            Analysis::Morris(v) => {
                for r in v {
                    let pct = r.confidence * 100.0;
                    let _ = writeln!(s, "### Morris elementary effects of `{}` ({} evaluations, ± = {pct} % half-width)\n", r.output, r.evaluations);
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
            }
            Analysis::Oat(v) => {
                for r in v {
                    let _ = writeln!(
                        s,
                        "### One-at-a-time sweeps of `{}` ({} evaluations)\n",
                        r.output, r.evaluations
                    );
                    s.push_str(
                        "| factor | nominal | min | max | swing |\n|---|---:|---:|---:|---:|\n",
                    );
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
            }
        }
        s
    }

    /// [`Self::to_json`] as pretty text, keys in the order listed there.
    pub fn to_json_string(&self) -> String {
        fn pretty<T: serde::Serialize>(v: &[T]) -> String {
            let text = match v {
                [one] => serde_json::to_string_pretty(one),
                many => serde_json::to_string_pretty(many),
            };
            text.unwrap_or_default()
        }
        match self {
            Analysis::Oat(v) => pretty(v),
            Analysis::Morris(v) => pretty(v),
            Analysis::Sobol(v) => pretty(v),
        }
    }

    /// Writes [`Self::to_json_string`] to `path`.
    pub fn write_json(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_json_string() + "\n")
            .map_err(|e| SensitivityError::io(path, e))
    }

    /// Writes [`Self::to_markdown`] to `path`.
    pub fn write_markdown(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_markdown()).map_err(|e| SensitivityError::io(path, e))
    }
}

/// Indices sorted by value, largest first (NaN last; ties keep factor order).
fn ranking(values: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&a, &b| {
        let (x, y) = (values[a], values[b]);
        match (x.is_nan(), y.is_nan()) {
            (true, true) => std::cmp::Ordering::Equal,
            (true, false) => std::cmp::Ordering::Greater,
            (false, true) => std::cmp::Ordering::Less,
            (false, false) => y.total_cmp(&x),
        }
    });
    idx
}

/// A number with 4 significant digits (scientific outside [1e-3, 1e5)); `n/a` for NaN.
fn num(x: f64) -> String {
    if x.is_nan() {
        return "n/a".to_string();
    }
    let a = x.abs();
    if a == 0.0 {
        "0".to_string()
    } else if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_have_four_significant_digits() {
        assert_eq!(num(0.31391), "0.3139");
        assert_eq!(num(12.3456), "12.35");
        assert_eq!(num(-0.00123442), "-0.001234");
        assert_eq!(num(1.5e-6), "1.500e-6");
        assert_eq!(num(f64::NAN), "n/a");
        assert_eq!(ranking(&[0.1, f64::NAN, 0.5, 0.1]), vec![2, 0, 3, 1]);
    }
}
