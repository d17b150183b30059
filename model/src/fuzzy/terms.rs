//! Linguistic terms, the rule tables and the input membership functions of design §3.1.

use serde::{Deserialize, Serialize};

use crate::error::{check_range, ConfigError};

/// Lower end of the normalised input universe.
pub const INPUT_LO: f64 = -2.0;
/// Upper end of the normalised input universe.
pub const INPUT_HI: f64 = 2.0;
/// Lower end of the output universe.
pub const OUTPUT_LO: f64 = -3.0;
/// Upper end of the output universe.
pub const OUTPUT_HI: f64 = 3.0;

/// One of the five linguistic labels, in increasing order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Term {
    /// Negative large.
    NL,
    /// Negative small.
    NS,
    /// Zero.
    Z,
    /// Positive small.
    PS,
    /// Positive large.
    PL,
}

impl Term {
    /// All labels in increasing order.
    pub const ALL: [Term; 5] = [Term::NL, Term::NS, Term::Z, Term::PS, Term::PL];

    /// Index 0..5 in [`Term::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The label with index `i` (0..5).
    pub fn from_index(i: usize) -> Option<Term> {
        Term::ALL.get(i).copied()
    }

    /// The label's name, `"NL"` … `"PL"`.
    pub fn name(self) -> &'static str {
        match self {
            Term::NL => "NL",
            Term::NS => "NS",
            Term::Z => "Z",
            Term::PS => "PS",
            Term::PL => "PL",
        }
    }

    /// The mirrored label (NL ↔ PL, NS ↔ PS, Z ↔ Z).
    pub fn negated(self) -> Term {
        Term::ALL[4 - self.index()]
    }

    /// Center of the output term on the output universe: −2, −1, 0, 1, 2.
    pub fn output_center(self) -> f64 {
        self.index() as f64 - 2.0
    }
}

/// A 5×5 rule table: `table[ė label][e label]` is the consequent (row = ė, column = e, as the
/// paper's Table 1).
pub type RuleTable = [[Term; 5]; 5];

/// The paper's Table 1 (row = ė label NL..PL, column = e label NL..PL).
///
/// It is not antisymmetric: mirroring both inputs, `t[4−j][4−i] = −t[j][i]` holds in 17 of the
/// 25 cells; it fails in the pairs (ė, e) = (NL, PS)/(PL, NS), (NL, PL)/(PL, NL),
/// (NS, PS)/(PS, NS) and (PS, NL)/(NS, PL).
pub const PAPER_RULES: RuleTable = {
    use Term::*;
    [
        [NL, NL, NS, Z, PS],
        [NL, NS, Z, PS, PL],
        [NS, Z, Z, Z, PS],
        [Z, PS, Z, PS, PL],
        [PS, PL, PS, PL, PL],
    ]
};

/// The rule tables of the three outputs (y_p → Kp, y_d → Kd, y_α → α).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RuleSet {
    /// Table for y_p (default [`PAPER_RULES`]).
    pub kp: RuleTable,
    /// Table for y_d (default [`PAPER_RULES`]).
    pub kd: RuleTable,
    /// Table for y_α (default [`PAPER_RULES`]).
    pub alpha: RuleTable,
}

impl Default for RuleSet {
    fn default() -> Self {
        RuleSet {
            kp: PAPER_RULES,
            kd: PAPER_RULES,
            alpha: PAPER_RULES,
        }
    }
}

impl RuleSet {
    /// The same table for all three outputs.
    pub fn uniform(table: RuleTable) -> Self {
        RuleSet {
            kp: table,
            kd: table,
            alpha: table,
        }
    }

    /// True when the three tables are equal, so one inference serves all three outputs.
    pub fn shared(&self) -> bool {
        self.kp == self.kd && self.kd == self.alpha
    }

    /// The tables in output order (kp, kd, alpha).
    pub fn tables(&self) -> [&RuleTable; 3] {
        [&self.kp, &self.kd, &self.alpha]
    }
}

/// A trapezoidal membership function with vertices `a ≤ b ≤ c ≤ d`: 0 outside `[a, d]`, 1 on
/// `[b, c]`, linear in between. `a = b` or `c = d` is a vertical edge (membership 1 at the
/// vertex); `b = c` is a triangle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trapezoid {
    /// Left foot.
    pub a: f64,
    /// Left end of the top.
    pub b: f64,
    /// Right end of the top.
    pub c: f64,
    /// Right foot.
    pub d: f64,
}

impl Trapezoid {
    /// A trapezoid from its four vertices.
    pub const fn new(a: f64, b: f64, c: f64, d: f64) -> Self {
        Trapezoid { a, b, c, d }
    }

    /// The triangle `trimf [a, b, c]`.
    pub const fn triangle(a: f64, b: f64, c: f64) -> Self {
        Trapezoid { a, b, c: b, d: c }
    }

    /// The vertices as an array `[a, b, c, d]`.
    pub fn vertices(&self) -> [f64; 4] {
        [self.a, self.b, self.c, self.d]
    }

    /// True when the vertices are finite and ordered `a ≤ b ≤ c ≤ d`.
    pub fn is_valid(&self) -> bool {
        self.vertices().iter().all(|v| v.is_finite())
            && self.a <= self.b
            && self.b <= self.c
            && self.c <= self.d
    }

    /// Membership of `x`, in [0, 1]. NaN gives 0.
    #[inline]
    pub fn membership(&self, x: f64) -> f64 {
        if x >= self.b && x <= self.c {
            1.0
        } else if x > self.a && x < self.b {
            (x - self.a) / (self.b - self.a)
        } else if x > self.c && x < self.d {
            (self.d - x) / (self.d - self.c)
        } else {
            0.0
        }
    }
}

/// The five input membership functions of one input (e or ė), design §3.1.
///
/// With gaps g_k = c_{k+1} − c_k, term k is the trapezoid
/// `[c_k − w·g_l, c_k − (1 − o)·g_l/2, c_k + (1 − o)·g_r/2, c_k + w·g_r]`, g_l and g_r being the
/// gaps to its left and right neighbours (so w = o = 1 is `trimf [c_{k−1}, c_k, c_{k+1}]`). NL and
/// PL are shoulders: membership 1 from the universe edge (−2, resp. 2) to their flat top.
///
/// Center shift and ordering repair (deterministic): the three inner centers move together by
/// Δ = s·g_min/2, g_min the smallest gap of `centers`; the outer centers stay. The repair
/// saturates Δ to `[−(g_1 − g_min/2), g_4 − g_min/2]`, so the outer gaps never fall below
/// g_min/2 and the centers stay ordered and inside `[c_1, c_5] ⊂ [−2, 2]`. For |s| ≤ 1 (the
/// validated range) the saturation never acts, because g_1, g_4 ≥ g_min.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InputMf {
    /// Centers c_1 < … < c_5 of NL..PL on the normalised universe (default −2, −1, 0, 1, 2;
    /// strictly increasing, within [−2, 2]).
    pub centers: [f64; 5],
    /// Half-base of every term as a multiple of the gap to the neighbouring center, each side its
    /// own gap (default 1; range [0.25, 3]).
    pub width: f64,
    /// Overlap o: the flat top has half-width (1 − o)·gap/2 on each side (default 1 = triangles;
    /// range (0, 1], and (1 − o)/2 < width so the top is narrower than the base).
    pub overlap: f64,
    /// Center shift s of the inner three centers, in units of g_min/2 (default 0; range [−1, 1]).
    pub shift: f64,
}

impl Default for InputMf {
    fn default() -> Self {
        InputMf {
            centers: [-2.0, -1.0, 0.0, 1.0, 2.0],
            width: 1.0,
            overlap: 1.0,
            shift: 0.0,
        }
    }
}

/// Smallest allowed [`InputMf::width`].
pub const WIDTH_MIN: f64 = 0.25;
/// Largest allowed [`InputMf::width`].
pub const WIDTH_MAX: f64 = 3.0;

impl InputMf {
    /// Checks every field; errors name the field relative to the MF (`centers`, `width`,
    /// `overlap`, `shift`), the value and the allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let c = &self.centers;
        let ordered = c.windows(2).all(|w| w[0] < w[1]);
        let inside = c
            .iter()
            .all(|v| v.is_finite() && (INPUT_LO..=INPUT_HI).contains(v));
        if !ordered || !inside {
            return Err(ConfigError::new(
                "centers",
                format!("{c:?}"),
                "must be five strictly increasing values within [-2, 2]",
            ));
        }
        check_range("width", self.width, WIDTH_MIN, WIDTH_MAX, "")?;
        let o = self.overlap;
        if !(o.is_finite() && o > 0.0 && o <= 1.0) {
            return Err(ConfigError::new("overlap", o, "must be in (0, 1]"));
        }
        if (1.0 - o) / 2.0 >= self.width {
            return Err(ConfigError::new(
                "overlap",
                o,
                format!(
                    "must be > 1 - 2*width = {} (the flat top must be narrower than the base)",
                    1.0 - 2.0 * self.width
                ),
            ));
        }
        check_range("shift", self.shift, -1.0, 1.0, "")
    }

    /// The centers after the shift and the ordering repair (see the type's documentation).
    pub fn shifted_centers(&self) -> [f64; 5] {
        let c = self.centers;
        let gaps = [c[1] - c[0], c[2] - c[1], c[3] - c[2], c[4] - c[3]];
        let g_min = gaps.iter().copied().fold(f64::INFINITY, f64::min);
        let lo = -(gaps[0] - g_min / 2.0);
        let hi = gaps[3] - g_min / 2.0;
        let delta = self.shift * g_min / 2.0;
        // `max` then `min` (not `clamp`): no panic if an unvalidated MF gives lo > hi or NaN.
        let delta = delta.max(lo).min(hi);
        if delta == 0.0 || !delta.is_finite() {
            return c;
        }
        [c[0], c[1] + delta, c[2] + delta, c[3] + delta, c[4]]
    }

    /// The five membership functions NL..PL after shift and repair. The shoulders use the
    /// universe edges as their outer vertices (`[−2, −2, ·, ·]` and `[·, ·, 2, 2]`); inputs are
    /// clamped to [−2, 2] before evaluation.
    pub fn shapes(&self) -> [Trapezoid; 5] {
        let c = self.shifted_centers();
        let w = self.width;
        let top = (1.0 - self.overlap) / 2.0;
        let mut out = [Trapezoid::new(0.0, 0.0, 0.0, 0.0); 5];
        for (k, shape) in out.iter_mut().enumerate() {
            let (a, b) = if k == 0 {
                (INPUT_LO, INPUT_LO)
            } else {
                let g = c[k] - c[k - 1];
                (c[k] - w * g, c[k] - top * g)
            };
            let (cc, d) = if k == 4 {
                (INPUT_HI, INPUT_HI)
            } else {
                let g = c[k + 1] - c[k];
                (c[k] + top * g, c[k] + w * g)
            };
            *shape = Trapezoid::new(a, b, cc, d);
        }
        out
    }
}

/// The output term NL..PL: `trimf [c − 1, c, c + 1]`, c = −2..2, on [−3, 3].
pub fn output_shape(term: Term) -> Trapezoid {
    let c = term.output_center();
    Trapezoid::triangle(c - 1.0, c, c + 1.0)
}
