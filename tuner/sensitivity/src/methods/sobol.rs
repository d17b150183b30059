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
//! Second order (`second_order = true`): the design adds B_A^(i) (B with column i taken from A)
//! after the A_B rows, blocks of 2D + 2 rows (A_j, A_B^(1..D)_j, B_A^(1..D)_j, B_j; the order
//! of SALib's Saltelli sampler), N (2D + 2) evaluations. For i < k (Saltelli 2002, as SALib):
//! S2_ik = mean_j (f(B_A^(i))_j f(A_B^(k))_j − f(A)_j f(B)_j) / V − S1_i − S1_k, with the same
//! centred outputs; S2 is a D × D matrix, defined above the diagonal (null elsewhere).
//!
//! Confidence: bootstrap over the N points (each resample its own ChaCha8 stream), half-width =
//! z × std of the resampled index, as SALib's `S1_conf`/`ST_conf`/`S2_conf`.
//!
//! Convergence (`convergence = true`): the indices from the first N/4 and N/2 points of the
//! same design (their blocks, centred by their own mean: what a plan of that size and seed
//! gives), beside those from all N, and a flag on every index whose change from N/2 to N is
//! larger than its half-width at N (it has not settled at this N).
//!
//! Job keys: `samples` (N, default 1024, range [2, 65536]; powers of two keep the scrambled
//! points balanced), `second_order`, `convergence` (needs N ≥ 8), `bootstrap` and
//! `confidence`; at most [`MAX_FACTORS`] factors.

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
    /// The design includes the B_A^(i) rows for second-order indices.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub second_order: bool,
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
    /// Second-order indices `S2[i][k]` for i < k (NaN, `null` in JSON, on and below the
    /// diagonal); with `second_order` only.
    #[serde(rename = "S2", skip_serializing_if = "Option::is_none")]
    pub s2: Option<Vec<Vec<f64>>>,
    /// Bootstrap half-widths of S2.
    #[serde(rename = "S2_conf", skip_serializing_if = "Option::is_none")]
    pub s2_conf: Option<Vec<Vec<f64>>>,
    /// Confidence level of the half-widths.
    pub confidence: f64,
    /// Number of model evaluations, N (D + 2), or N (2D + 2) with second order.
    pub evaluations: usize,
    /// The indices at N/4, N/2 and N; with `convergence` only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub convergence: Option<SobolConvergence>,
}

/// Sobol indices from the first N/4, N/2 and all N points of one design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SobolConvergence {
    /// The base sizes analysed: N/4, N/2, N (rounded down).
    pub samples: [usize; 3],
    /// `S1[s][i]`: S1 of factor i at size `samples[s]`.
    #[serde(rename = "S1")]
    pub s1: Vec<Vec<f64>>,
    /// `ST[s][i]`.
    #[serde(rename = "ST")]
    pub st: Vec<Vec<f64>>,
    /// `S2[s][i][k]`, with second order.
    #[serde(rename = "S2", skip_serializing_if = "Option::is_none")]
    pub s2: Option<Vec<Vec<Vec<f64>>>>,
    /// The indices whose change from N/2 to N exceeds their half-width at N, as
    /// `S1[name]`, `ST[name]`, `S2[name,name]`.
    pub unsettled: Vec<String>,
}

/// The 32-bit scramble seed of the Sobol sequence, folded from the plan seed.
fn sequence_seed(seed: u64) -> u32 {
    (seed ^ (seed >> 32)) as u32
}

impl SensitivityMethod for Sobol {
    type Indices = SobolIndices;

    const HELP: &'static str = "Sobol first-order and total indices (Saltelli design)";
    const KEYS: &'static [Key] = &[
        Key::Samples,
        Key::Bootstrap,
        Key::Confidence,
        Key::SecondOrder,
        Key::Convergence,
    ];
    const SIZE: Key = Key::Samples;
    const NEEDS_BOUNDS: bool = false;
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
        let second_order = keys.second_order.unwrap_or(false);
        if keys.convergence == Some(true) && samples < 8 {
            return Err(ConfigError::new(
                "samples",
                samples,
                "must be at least 8 with convergence = true (its smallest analysis has N/4 points)",
            )
            .into());
        }
        Ok(Sobol {
            samples,
            second_order,
        })
    }

    fn builtin_settings(_point: &[f64]) -> String {
        "samples = 64\n".to_string()
    }

    fn size(&self) -> usize {
        self.samples
    }

    fn row_count(&self, factors: usize) -> usize {
        self.samples * self.block(factors)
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
            if self.second_order {
                for i in 0..d {
                    let mut ba = b.clone();
                    ba[i] = a[i];
                    rows.push(ba);
                }
            }
            rows.push(b);
        }
        rows
    }

    fn describe(&self) -> String {
        if self.second_order {
            format!("Sobol/Saltelli with second order, N = {}", self.samples)
        } else {
            format!("Sobol/Saltelli, N = {}", self.samples)
        }
    }

    /// The A and B rows of every point: 2N independent points of the inputs.
    fn sample_rows(&self, factors: usize) -> std::result::Result<Vec<usize>, String> {
        let block = self.block(factors);
        Ok((0..self.samples)
            .flat_map(|j| [j * block, j * block + block - 1])
            .collect())
    }

    /// A constant output gives NaN indices.
    fn analyze(&self, input: &AnalysisInput) -> Result<Vec<SobolIndices>> {
        let (d, samples) = (input.factors.len(), self.samples);
        check_structure(input.rows, samples, d, self.second_order)?;
        let z = z_value(input.bootstrap.confidence);
        let block = self.block(d);
        let names = input.factor_names();
        Ok(input
            .columns
            .iter()
            .zip(input.outputs)
            .map(|(y, name)| {
                let split = Split::new(y, samples, d, self.second_order);
                let full = split.estimate(0..samples);
                let reps: Vec<Estimate> = (0..input.bootstrap.resamples)
                    .into_par_iter()
                    .map(|b| {
                        let mut rng = resample_rng(input.seed, b);
                        split.estimate((0..samples).map(|_| rng.random_range(0..samples)))
                    })
                    .collect();
                let rep_s1: Vec<Vec<f64>> = reps.iter().map(|r| r.s1.clone()).collect();
                let rep_st: Vec<Vec<f64>> = reps.iter().map(|r| r.st.clone()).collect();
                let s1_conf = half_widths(&rep_s1, d, z);
                let st_conf = half_widths(&rep_st, d, z);
                let s2_conf = full.s2.as_ref().map(|_| {
                    let flat: Vec<Vec<f64>> = reps
                        .iter()
                        .map(|r| r.s2.iter().flatten().flatten().copied().collect())
                        .collect();
                    let conf = half_widths(&flat, d * d, z);
                    (0..d)
                        .map(|i| {
                            (0..d)
                                .map(|k| if k > i { conf[i * d + k] } else { f64::NAN })
                                .collect()
                        })
                        .collect::<Vec<Vec<f64>>>()
                });
                let convergence = input.convergence.then(|| {
                    let sizes = [samples / 4, samples / 2, samples];
                    let at: Vec<Estimate> = sizes[..2]
                        .iter()
                        .map(|&n| {
                            Split::new(&y[..n * block], n, d, self.second_order).estimate(0..n)
                        })
                        .chain([full.clone()])
                        .collect();
                    let mut unsettled = Vec::new();
                    let mut flag = |what: String, half: f64, now: f64, full: f64| {
                        if (full - half).abs() > now {
                            unsettled.push(what);
                        }
                    };
                    for i in 0..d {
                        flag(
                            format!("S1[{}]", names[i]),
                            at[1].s1[i],
                            s1_conf[i],
                            at[2].s1[i],
                        );
                        flag(
                            format!("ST[{}]", names[i]),
                            at[1].st[i],
                            st_conf[i],
                            at[2].st[i],
                        );
                    }
                    if let (Some(half), Some(all), Some(conf)) = (&at[1].s2, &at[2].s2, &s2_conf) {
                        for i in 0..d {
                            for k in i + 1..d {
                                let what = format!("S2[{},{}]", names[i], names[k]);
                                flag(what, half[i][k], conf[i][k], all[i][k]);
                            }
                        }
                    }
                    SobolConvergence {
                        samples: sizes,
                        s1: at.iter().map(|e| e.s1.clone()).collect(),
                        st: at.iter().map(|e| e.st.clone()).collect(),
                        s2: self.second_order.then(|| {
                            at.iter()
                                .map(|e| e.s2.clone().unwrap_or_default())
                                .collect()
                        }),
                        unsettled,
                    }
                });
                SobolIndices {
                    output: name.clone(),
                    factors: names.clone(),
                    s1: full.s1,
                    s1_conf,
                    st: full.st,
                    st_conf,
                    s2: full.s2,
                    s2_conf,
                    confidence: input.bootstrap.confidence,
                    evaluations: input.evaluations,
                    convergence,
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
            if let (Some(s2), Some(conf)) = (&r.s2, &r.s2_conf) {
                second_order_table(&mut s, r, s2, conf);
            }
            if let Some(c) = &r.convergence {
                convergence_table(&mut s, r, c);
            }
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

impl Sobol {
    /// Rows per point: D + 2, or 2D + 2 with second order.
    fn block(&self, factors: usize) -> usize {
        if self.second_order {
            2 * factors + 2
        } else {
            factors + 2
        }
    }
}

/// The second-order table of one output: pairs ranked by S2.
fn second_order_table(s: &mut String, r: &SobolIndices, s2: &[Vec<f64>], conf: &[Vec<f64>]) {
    let d = r.factors.len();
    let pairs: Vec<(usize, usize)> = (0..d)
        .flat_map(|i| (i + 1..d).map(move |k| (i, k)))
        .collect();
    let values: Vec<f64> = pairs.iter().map(|&(i, k)| s2[i][k]).collect();
    let _ = writeln!(
        s,
        "#### Second-order indices of `{}` (± = {} % half-width)\n",
        r.output,
        r.confidence * 100.0
    );
    s.push_str("| pair | S2 | ± |\n|---|---:|---:|\n");
    for p in ranking(&values) {
        let (i, k) = pairs[p];
        let _ = writeln!(
            s,
            "| {} × {} | {} | {} |",
            r.factors[i],
            r.factors[k],
            num(s2[i][k]),
            num(conf[i][k])
        );
    }
    s.push('\n');
}

/// The convergence table of one output: every index at N/4, N/2 and N, with its half-width at
/// N and a mark where it moved by more than that from N/2.
fn convergence_table(s: &mut String, r: &SobolIndices, c: &SobolConvergence) {
    let [q, h, n] = c.samples;
    let _ = writeln!(
        s,
        "#### Convergence of `{}`: the same design at N = {q}, {h}, {n}\n",
        r.output
    );
    s.push_str(&format!(
        "| index | N = {q} | N = {h} | N = {n} | ± at N = {n} | settled |\n|---|---:|---:|---:|---:|---|\n"
    ));
    let mut row = |what: String, v: [f64; 3], conf: f64| {
        let settled = if c.unsettled.contains(&what) {
            "**no**: moved more than ±"
        } else {
            "yes"
        };
        let _ = writeln!(
            s,
            "| {what} | {} | {} | {} | {} | {settled} |",
            num(v[0]),
            num(v[1]),
            num(v[2]),
            num(conf)
        );
    };
    for i in 0..r.factors.len() {
        let name = &r.factors[i];
        row(
            format!("S1[{name}]"),
            [c.s1[0][i], c.s1[1][i], c.s1[2][i]],
            r.s1_conf[i],
        );
        row(
            format!("ST[{name}]"),
            [c.st[0][i], c.st[1][i], c.st[2][i]],
            r.st_conf[i],
        );
    }
    if let (Some(s2), Some(conf)) = (&c.s2, &r.s2_conf) {
        let d = r.factors.len();
        for i in 0..d {
            for k in i + 1..d {
                let what = format!("S2[{},{}]", r.factors[i], r.factors[k]);
                row(what, [s2[0][i][k], s2[1][i][k], s2[2][i][k]], conf[i][k]);
            }
        }
    }
    let _ = writeln!(
        s,
        "\n{} of the indices moved by more than their half-width from N = {h} to N = {n}.\n",
        c.unsettled.len()
    );
}

/// Checks the block structure: every A_B^(i) row equals A but for column i, which is B's (and
/// every B_A^(i) row B but for column i, A's).
fn check_structure(rows: &[Vec<f64>], samples: usize, d: usize, second_order: bool) -> Result<()> {
    let block = if second_order { 2 * d + 2 } else { d + 2 };
    let same = |row: &[f64], base: &[f64], other: &[f64], i: usize| {
        (0..d).all(|k| row[k].to_bits() == if k == i { other[k] } else { base[k] }.to_bits())
    };
    for j in 0..samples {
        let base = j * block;
        let (a, b) = (&rows[base], &rows[base + block - 1]);
        for i in 0..d {
            if !same(&rows[base + 1 + i], a, b, i) {
                return Err(SensitivityError::Plan(format!(
                    "row {} is not A_B^({}) of point {j}",
                    base + 1 + i,
                    i + 1
                )));
            }
            if second_order && !same(&rows[base + 1 + d + i], b, a, i) {
                return Err(SensitivityError::Plan(format!(
                    "row {} is not B_A^({}) of point {j}",
                    base + 1 + d + i,
                    i + 1
                )));
            }
        }
    }
    Ok(())
}

/// Centred outputs of one column, split into f(A), f(B), f(A_B) (`ab[j * d + i]`) and, with
/// second order, f(B_A) (`ba[j * d + i]`).
struct Split {
    a: Vec<f64>,
    b: Vec<f64>,
    ab: Vec<f64>,
    ba: Option<Vec<f64>>,
    d: usize,
}

/// The indices from one set of points.
#[derive(Debug, Clone)]
struct Estimate {
    s1: Vec<f64>,
    st: Vec<f64>,
    /// `s2[i][k]` for i < k (NaN elsewhere), with second order.
    s2: Option<Vec<Vec<f64>>>,
}

impl Split {
    /// The first `samples` points of `y` (blocks of D + 2, or 2D + 2 with second order),
    /// centred by their mean.
    fn new(y: &[f64], samples: usize, d: usize, second_order: bool) -> Split {
        let block = if second_order { 2 * d + 2 } else { d + 2 };
        let y = &y[..samples * block];
        let mean = y.iter().sum::<f64>() / y.len() as f64;
        let mut split = Split {
            a: Vec::with_capacity(samples),
            b: Vec::with_capacity(samples),
            ab: Vec::with_capacity(samples * d),
            ba: second_order.then(|| Vec::with_capacity(samples * d)),
            d,
        };
        for block in y.chunks_exact(block) {
            split.a.push(block[0] - mean);
            split.ab.extend(block[1..=d].iter().map(|v| v - mean));
            if let Some(ba) = &mut split.ba {
                ba.extend(block[d + 1..=2 * d].iter().map(|v| v - mean));
            }
            split.b.push(block[block.len() - 1] - mean);
        }
        split
    }

    /// The indices over the points `idx` (all points, or a bootstrap resample).
    fn estimate(&self, idx: impl Iterator<Item = usize>) -> Estimate {
        let d = self.d;
        let (mut n, mut sum, mut sum2) = (0usize, 0.0, 0.0);
        let mut first = vec![0.0; d];
        let mut total = vec![0.0; d];
        let mut cross = self.ba.as_ref().map(|_| vec![0.0; d * d]);
        let mut ab_product = 0.0;
        for j in idx {
            let (fa, fb) = (self.a[j], self.b[j]);
            n += 1;
            sum += fa + fb;
            sum2 += fa * fa + fb * fb;
            let ab = &self.ab[j * d..(j + 1) * d];
            for (i, &fab) in ab.iter().enumerate() {
                first[i] += fb * (fab - fa);
                total[i] += (fa - fab) * (fa - fab);
            }
            if let (Some(cross), Some(ba)) = (&mut cross, &self.ba) {
                let ba = &ba[j * d..(j + 1) * d];
                ab_product += fa * fb;
                for i in 0..d {
                    for k in i + 1..d {
                        cross[i * d + k] += ba[i] * ab[k];
                    }
                }
            }
        }
        let m = 2.0 * n as f64;
        let variance = sum2 / m - (sum / m) * (sum / m);
        let s1: Vec<f64> = first.iter().map(|v| v / n as f64 / variance).collect();
        let st = total
            .iter()
            .map(|v| 0.5 * v / n as f64 / variance)
            .collect();
        let s2 = cross.map(|cross| {
            (0..d)
                .map(|i| {
                    (0..d)
                        .map(|k| {
                            if k > i {
                                (cross[i * d + k] - ab_product) / n as f64 / variance
                                    - s1[i]
                                    - s1[k]
                            } else {
                                f64::NAN
                            }
                        })
                        .collect()
                })
                .collect()
        });
        Estimate { s1, st, s2 }
    }
}
