//! The closed-form fast path: the two-input, three-output Mamdani system of design §3.1.
//!
//! Each output's aggregate is `μ(y) = max_k min(h_k, T_k(y))` with T_k the output triangles
//! `[c−1, c, c+1]`, c = −2..2, and h_k the largest firing strength among the rules whose
//! consequent is k (clipping several times by the same triangle is clipping once at the largest
//! level). On each unit interval of [−3, 3] at most two adjacent triangles are non-zero, so by
//! inclusion–exclusion `∫μ = Σ_k ∫min(h_k, T_k) − Σ_k ∫min(h_k, h_{k+1}, T_k, T_{k+1})`. With
//! m = min(h_k, h_{k+1}, ½):
//! - a clipped triangle has area h(2 − h) and centroid at its center c_k;
//! - the overlap of neighbours k, k+1 is the symmetric trapezoid `min(m, t, 1 − t)` on
//!   [c_k, c_k + 1], area m(1 − m), centroid c_k + ½.
//!
//! So the centroid is exact: `(Σ c_k h_k(2 − h_k) − Σ (c_k + ½) m_k(1 − m_k)) / (Σ h_k(2 − h_k)
//! − Σ m_k(1 − m_k))`, 0 for an empty aggregate. No sampling, no allocation.

use crate::error::ConfigError;

use super::generic::{AndMethod, FuzzyVariable, ImplicationMethod, Mamdani, MfShape, MfTerm, Rule};
use super::output::{output_centroid_at, output_shape_at, OutputMfs, UNIT_CENTERS};
use super::terms::{
    InputMf, RuleSet, RuleTable, Term, Trapezoid, INPUT_HI, INPUT_LO, OUTPUT_HI, OUTPUT_LO,
};

/// Names of the outputs in the generic system, in [`FuzzySystem::eval`] order.
pub const OUTPUT_NAMES: [&str; 3] = ["kp", "kd", "alpha"];

/// The exact centroid of `max_k min(h[k], T_k(y))` over the output universe [−3, 3], T_k the
/// output triangle centered at k − 2. Levels are expected in [0, 1]; all zero gives 0.
#[inline]
pub fn output_centroid(h: &[f64; 5]) -> f64 {
    let mut area = 0.0;
    let mut moment = 0.0;
    for (k, &hk) in h.iter().enumerate() {
        let a = hk * (2.0 - hk);
        area += a;
        moment += (k as f64 - 2.0) * a;
    }
    for k in 0..4 {
        let m = h[k].min(h[k + 1]).min(0.5);
        let o = m * (1.0 - m);
        area -= o;
        moment -= (k as f64 - 1.5) * o;
    }
    if area > 0.0 {
        moment / area
    } else {
        0.0
    }
}

/// A rule table with the consequents as indices 0..5.
type IndexTable = [[u8; 5]; 5];

fn index_table(t: &RuleTable) -> IndexTable {
    t.map(|row| row.map(|term| term.index() as u8))
}

/// The Mamdani fuzzy system of one fuzzy PID channel, ready to evaluate (plain data, `Copy`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuzzySystem {
    e_mf: InputMf,
    de_mf: InputMf,
    rules: RuleSet,
    out_mf: OutputMfs,
    /// Per output: the paper's centers, for which [`output_centroid`] is the fast path.
    unit_out: [bool; 3],
    e: [Trapezoid; 5],
    de: [Trapezoid; 5],
    e_fast: [Ramp; 5],
    de_fast: [Ramp; 5],
    tables: [IndexTable; 3],
    shared: bool,
    /// Per input (e, ė): the terms' left feet and right feet are both nondecreasing, so the
    /// terms with non-zero membership at any x are consecutive and a scan can stop early.
    ordered: [bool; 2],
}

/// A trapezoid as two ramps for branch-free evaluation:
/// `μ(x) = clamp(min((x − a)·rise, (d − x)·fall), 0, 1)`. The shoulders' vertical outer edge at the
/// universe edge becomes an infinitely distant foot (inputs are clamped, so membership stays 1
/// there). The reciprocal slopes make it differ from [`Trapezoid::membership`] by rounding only.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ramp {
    a: f64,
    rise: f64,
    d: f64,
    fall: f64,
}

impl Ramp {
    fn new(t: &Trapezoid, k: usize) -> Self {
        let (a, rise) = if k == 0 {
            (f64::NEG_INFINITY, 1.0)
        } else {
            (t.a, 1.0 / (t.b - t.a))
        };
        let (d, fall) = if k == 4 {
            (f64::INFINITY, 1.0)
        } else {
            (t.d, 1.0 / (t.d - t.c))
        };
        Ramp { a, rise, d, fall }
    }

    #[inline(always)]
    fn membership(&self, x: f64) -> f64 {
        let up = (x - self.a) * self.rise;
        let down = (self.d - x) * self.fall;
        let m = if up < down { up } else { down };
        if m > 1.0 {
            1.0
        } else if m > 0.0 {
            m
        } else {
            0.0
        }
    }
}

/// True when the ramps' feet `a` and `d` are both nondecreasing in the term index.
fn feet_ordered(r: &[Ramp; 5]) -> bool {
    r.windows(2).all(|w| w[0].a <= w[1].a && w[0].d <= w[1].d)
}

/// The terms of `ramps` with non-zero membership at `x`, in increasing order: their indices in
/// `on[..n]` and memberships in `mu` (other entries of `mu` are left as they are). With
/// `ordered` feet, only the terms from the first whose right foot lies beyond `x` up to the
/// last whose left foot lies before it are evaluated; the selection is the same as testing all
/// five (membership > 0 needs a < x < d).
#[inline(always)]
fn active_terms(
    ramps: &[Ramp; 5],
    ordered: bool,
    x: f64,
    mu: &mut [f64; 5],
    on: &mut [usize; 5],
) -> usize {
    let mut n = 0;
    let mut k = 0;
    if ordered {
        while k < 4 && x >= ramps[k].d {
            k += 1;
        }
    }
    while k < 5 {
        if ordered && ramps[k].a >= x {
            break;
        }
        let m = ramps[k].membership(x);
        if m > 0.0 {
            mu[k] = m;
            on[n] = k;
            n += 1;
        }
        k += 1;
    }
    n
}

fn ramps(shapes: &[Trapezoid; 5]) -> [Ramp; 5] {
    let mut out = [Ramp {
        a: 0.0,
        rise: 0.0,
        d: 0.0,
        fall: 0.0,
    }; 5];
    for (k, (r, t)) in out.iter_mut().zip(shapes).enumerate() {
        *r = Ramp::new(t, k);
    }
    out
}

impl Default for FuzzySystem {
    /// The paper's system, [`FuzzySystem::paper`].
    fn default() -> Self {
        FuzzySystem::paper()
    }
}

impl FuzzySystem {
    /// Builds the system from the membership functions of e and ė and the rule tables. Errors
    /// name the field as `e.<field>` or `de.<field>`.
    pub fn new(e: &InputMf, de: &InputMf, rules: &RuleSet) -> Result<Self, ConfigError> {
        e.validate().map_err(|err| err.within("e"))?;
        de.validate().map_err(|err| err.within("de"))?;
        Ok(Self::build(e, de, rules))
    }

    /// The same system with the output term centers `out` (default: the paper's); errors name
    /// the field as `out_mf.<output>`.
    pub fn with_outputs(mut self, out: &OutputMfs) -> Result<Self, ConfigError> {
        out.validate().map_err(|err| err.within("out_mf"))?;
        self.out_mf = *out;
        self.unit_out = out.centers().map(|c| *c == UNIT_CENTERS);
        self.shared = self.rules.shared() && out.kp == out.kd && out.kd == out.alpha;
        Ok(self)
    }

    /// The paper's system: default membership functions, Table 1 for all outputs.
    pub fn paper() -> Self {
        Self::build(
            &InputMf::default(),
            &InputMf::default(),
            &RuleSet::default(),
        )
    }

    fn build(e: &InputMf, de: &InputMf, rules: &RuleSet) -> Self {
        let (e_shapes, de_shapes) = (e.shapes(), de.shapes());
        let (e_fast, de_fast) = (ramps(&e_shapes), ramps(&de_shapes));
        FuzzySystem {
            e_mf: *e,
            de_mf: *de,
            rules: *rules,
            out_mf: OutputMfs::default(),
            unit_out: [true; 3],
            e: e_shapes,
            de: de_shapes,
            e_fast,
            de_fast,
            tables: rules.tables().map(index_table),
            shared: rules.shared(),
            ordered: [feet_ordered(&e_fast), feet_ordered(&de_fast)],
        }
    }

    /// Membership functions of e.
    pub fn e_mf(&self) -> &InputMf {
        &self.e_mf
    }

    /// Membership functions of ė.
    pub fn de_mf(&self) -> &InputMf {
        &self.de_mf
    }

    /// The rule tables.
    pub fn rules(&self) -> &RuleSet {
        &self.rules
    }

    /// The output term centers.
    pub fn out_mf(&self) -> &OutputMfs {
        &self.out_mf
    }

    /// The centroid of output `k` (0 = kp, 1 = kd, 2 = alpha) for the levels `h`.
    #[inline(always)]
    fn centroid(&self, k: usize, h: &[f64; 5]) -> f64 {
        if self.unit_out[k] {
            output_centroid(h)
        } else {
            output_centroid_at(h, self.out_mf.centers()[k])
        }
    }

    /// Crisp outputs (y_p, y_d, y_α) on [−3, 3] for the normalised inputs e_n, ė_n, which are
    /// clamped to [−2, 2] first. A NaN input gives NaN outputs.
    #[inline]
    pub fn eval(&self, e_n: f64, de_n: f64) -> [f64; 3] {
        if e_n.is_nan() || de_n.is_nan() {
            return [f64::NAN; 3];
        }
        let x = e_n.clamp(INPUT_LO, INPUT_HI);
        let v = de_n.clamp(INPUT_LO, INPUT_HI);
        // Only terms with non-zero membership can fire a rule: with the default partition that
        // is at most two per input, so 4 of the 25 cells are visited instead of all.
        let (mut mu_e, mut mu_de) = ([0.0; 5], [0.0; 5]);
        let (mut on_e, mut on_de) = ([0usize; 5], [0usize; 5]);
        let ne = active_terms(&self.e_fast, self.ordered[0], x, &mut mu_e, &mut on_e);
        let nde = active_terms(&self.de_fast, self.ordered[1], v, &mut mu_de, &mut on_de);
        if self.shared {
            let table = &self.tables[0];
            let mut h = [0.0f64; 5];
            for &j in &on_de[..nde] {
                let md = mu_de[j];
                for &i in &on_e[..ne] {
                    let me = mu_e[i];
                    // AND = min; plain comparisons: no NaN can reach here.
                    let f = if md < me { md } else { me };
                    let slot = &mut h[table[j][i] as usize % 5];
                    if f > *slot {
                        *slot = f;
                    }
                }
            }
            return [self.centroid(0, &h); 3];
        }
        let mut h = [[0.0f64; 5]; 3];
        for &j in &on_de[..nde] {
            let md = mu_de[j];
            for &i in &on_e[..ne] {
                let me = mu_e[i];
                let f = if md < me { md } else { me };
                for (levels, table) in h.iter_mut().zip(&self.tables) {
                    let slot = &mut levels[table[j][i] as usize % 5];
                    if f > *slot {
                        *slot = f;
                    }
                }
            }
        }
        [
            self.centroid(0, &h[0]),
            self.centroid(1, &h[1]),
            self.centroid(2, &h[2]),
        ]
    }

    /// The equivalent generic system: inputs `e`, `de` on [−2, 2], outputs `kp`, `kd`, `alpha`
    /// on [−3, 3], terms NL..PL, AND = min, implication = min, and the 25 rules in row-major
    /// order (ė label outer, e label inner), weight 1. Terms with a point top are `trimf`, the
    /// others (shoulders included) `trapmf`.
    pub fn to_mamdani(&self) -> Mamdani {
        let input = |name: &str, shapes: &[Trapezoid; 5]| FuzzyVariable {
            name: name.to_string(),
            range: [INPUT_LO, INPUT_HI],
            terms: Term::ALL
                .iter()
                .zip(shapes)
                .map(|(t, s)| MfTerm {
                    name: t.name().to_string(),
                    shape: MfShape::from_trapezoid(s),
                })
                .collect(),
        };
        let output = |name: &str, centers: &[f64; 5]| FuzzyVariable {
            name: name.to_string(),
            range: [OUTPUT_LO, OUTPUT_HI],
            terms: Term::ALL
                .iter()
                .map(|&t| MfTerm {
                    name: t.name().to_string(),
                    shape: MfShape::from_trapezoid(&output_shape_at(centers, t)),
                })
                .collect(),
        };
        let tables = self.rules.tables();
        let mut rules = Vec::with_capacity(25);
        for j in 0..5 {
            for i in 0..5 {
                rules.push(Rule {
                    antecedents: vec![Some(i), Some(j)],
                    consequents: tables.iter().map(|t| Some(t[j][i].index())).collect(),
                    weight: 1.0,
                });
            }
        }
        Mamdani {
            name: "fuzzy_pid".to_string(),
            and: AndMethod::Min,
            implication: ImplicationMethod::Min,
            inputs: vec![input("e", &self.e), input("de", &self.de)],
            outputs: OUTPUT_NAMES
                .iter()
                .zip(self.out_mf.centers())
                .map(|(n, c)| output(n, c))
                .collect(),
            rules,
        }
    }
}
