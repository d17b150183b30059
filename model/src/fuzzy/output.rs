//! The output membership functions (design §3.1, item 3): five triangles NL..PL on [−3, 3]
//! whose centers may move, and the exact centroid of their clipped aggregate.
//!
//! With centers c_1 < … < c_5 in [−3, 3] and c_0 = −3, c_6 = 3 (the universe edges), term k is
//! `trimf [c_{k−1}, c_k, c_{k+1}]`: neighbours meet at each other's centers and sum to 1. The
//! default centers −2, −1, 0, 1, 2 give the paper's `trimf [c − 1, c, c + 1]`, for which
//! [`super::engine::output_centroid`] is the (bit-for-bit unchanged) fast path.

use serde::{Deserialize, Serialize};

use super::terms::{Term, Trapezoid, OUTPUT_HI, OUTPUT_LO};
use crate::error::ConfigError;

/// The paper's output centers.
pub const UNIT_CENTERS: [f64; 5] = [-2.0, -1.0, 0.0, 1.0, 2.0];

/// Output term centers of the three outputs (keys `fuzzy.<ch>.out_mf.{kp,kd,alpha}`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputMfs {
    /// Centers of y_p's NL..PL (default −2, −1, 0, 1, 2; strictly increasing within [−3, 3]).
    pub kp: [f64; 5],
    /// Centers of y_d's terms.
    pub kd: [f64; 5],
    /// Centers of y_α's terms.
    pub alpha: [f64; 5],
}

impl Default for OutputMfs {
    fn default() -> Self {
        OutputMfs {
            kp: UNIT_CENTERS,
            kd: UNIT_CENTERS,
            alpha: UNIT_CENTERS,
        }
    }
}

impl OutputMfs {
    /// The centers in output order (kp, kd, alpha).
    pub fn centers(&self) -> [&[f64; 5]; 3] {
        [&self.kp, &self.kd, &self.alpha]
    }

    /// True for the paper's centers on all three outputs.
    pub fn is_default(&self) -> bool {
        *self == OutputMfs::default()
    }

    /// Checks every output; the error names `kp`, `kd` or `alpha`, the value and the range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, c) in ["kp", "kd", "alpha"].iter().zip(self.centers()) {
            let ordered = c.windows(2).all(|w| w[0] < w[1]);
            let inside = c
                .iter()
                .all(|v| v.is_finite() && (OUTPUT_LO..=OUTPUT_HI).contains(v));
            if !ordered || !inside {
                return Err(ConfigError::new(
                    *name,
                    format!("{c:?}"),
                    "must be five strictly increasing values within [-3, 3]",
                ));
            }
        }
        Ok(())
    }
}

/// Output term `term` for `centers`: `trimf [c_{k−1}, c_k, c_{k+1}]` with the universe edges
/// as the outer feet (a vertical edge when an outer center sits on the edge).
pub fn output_shape_at(centers: &[f64; 5], term: Term) -> Trapezoid {
    let k = term.index();
    let left = if k == 0 { OUTPUT_LO } else { centers[k - 1] };
    let right = if k == 4 { OUTPUT_HI } else { centers[k + 1] };
    Trapezoid::triangle(left, centers[k], right)
}

/// ∫ f and ∫ t f over t ∈ [0, 1] of f(t) = max(min(hl, 1 − t), min(hr, t)): a falling term
/// clipped at hl and a rising one clipped at hr. f is linear between the kinks 1 − hl, hr (the
/// clips), ½, hl, 1 − hr (where the two pieces cross), so the trapezoid rule and its moment
/// form are exact piece by piece.
#[inline]
fn segment(hl: f64, hr: f64) -> (f64, f64) {
    let f = |t: f64| {
        let a = if hl < 1.0 - t { hl } else { 1.0 - t };
        let b = if hr < t { hr } else { t };
        if a > b {
            a
        } else {
            b
        }
    };
    let mut ts = [0.0, 1.0 - hl, hr, 0.5, hl, 1.0 - hr, 1.0];
    for t in &mut ts {
        *t = t.clamp(0.0, 1.0);
    }
    // Insertion sort of seven numbers: no allocation.
    for i in 1..ts.len() {
        let mut j = i;
        while j > 0 && ts[j - 1] > ts[j] {
            ts.swap(j - 1, j);
            j -= 1;
        }
    }
    let (mut area, mut moment) = (0.0, 0.0);
    let mut f0 = f(ts[0]);
    for w in ts.windows(2) {
        let (t0, t1) = (w[0], w[1]);
        let f1 = f(t1);
        let dt = t1 - t0;
        if dt > 0.0 {
            area += 0.5 * (f0 + f1) * dt;
            moment += dt * (f0 * (2.0 * t0 + t1) + f1 * (t0 + 2.0 * t1)) / 6.0;
        }
        f0 = f1;
    }
    (area, moment)
}

/// The exact centroid of `max_k min(h[k], T_k(y))` for the output terms of `centers`
/// ([`output_shape_at`]); 0 for an empty aggregate. On each interval between neighbouring
/// vertices (−3, c_1, …, c_5, 3) at most one falling and one rising term are non-zero, so the
/// integral is a sum of [`segment`]s. Allocation-free.
pub fn output_centroid_at(h: &[f64; 5], centers: &[f64; 5]) -> f64 {
    let (mut area, mut moment) = (0.0, 0.0);
    for s in 0..6 {
        let (a, b) = (
            if s == 0 { OUTPUT_LO } else { centers[s - 1] },
            if s == 5 { OUTPUT_HI } else { centers[s] },
        );
        let len = b - a;
        if len <= 0.0 {
            continue;
        }
        let hl = if s == 0 { 0.0 } else { h[s - 1] };
        let hr = if s == 5 { 0.0 } else { h[s] };
        let (ar, mo) = segment(hl, hr);
        // y = a + len·t: ∫ f dy = len·∫ f dt, ∫ y f dy = len·(a ∫ f dt + len ∫ t f dt).
        area += len * ar;
        moment += len * (a * ar + len * mo);
    }
    if area > 0.0 {
        moment / area
    } else {
        0.0
    }
}
