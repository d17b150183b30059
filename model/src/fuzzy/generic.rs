//! The generic exact path: any piecewise-linear Mamdani system (trimf/trapmf terms, AND min or
//! prod, implication min or prod, max aggregation, centroid), defuzzified exactly.
//!
//! Exactness: for each output, the clip (or scale) level of a term is the largest weighted firing
//! strength among the rules that conclude it (min/prod implication followed by max aggregation
//! commute with that merge). The aggregate is then the maximum of at most one clipped or scaled
//! trapezoid per term. Between consecutive breakpoints — every vertex, and for clipping every
//! point where an edge crosses its level — each of those is linear; the pairwise intersections
//! inside such an interval split it further into pieces on which the maximum is one line. The
//! area and first moment of each linear piece are trapezoid moments, exact up to rounding.
//!
//! Inputs are clamped to their variable's range (MATLAB's and FuzzyLite's `lock-range`
//! behaviour); an empty aggregate gives the midpoint of the output range (MATLAB's convention).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::error::ConfigError;

use super::terms::Trapezoid;

/// The fuzzy AND (T-norm) of the antecedents.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AndMethod {
    /// Minimum.
    Min,
    /// Algebraic product.
    Prod,
}

/// How a firing strength shapes its consequent term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ImplicationMethod {
    /// Clipping: min(strength, μ).
    Min,
    /// Scaling: strength · μ.
    Prod,
}

/// A piecewise-linear membership function.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MfShape {
    /// `trimf [a, b, c]`, a ≤ b ≤ c.
    Triangle([f64; 3]),
    /// `trapmf [a, b, c, d]`, a ≤ b ≤ c ≤ d.
    Trapezoid([f64; 4]),
}

impl MfShape {
    /// The shape as a trapezoid (a triangle has `b = c`).
    pub fn trapezoid(&self) -> Trapezoid {
        match *self {
            MfShape::Triangle([a, b, c]) => Trapezoid::triangle(a, b, c),
            MfShape::Trapezoid([a, b, c, d]) => Trapezoid::new(a, b, c, d),
        }
    }

    /// A triangle when the top is a point, otherwise a trapezoid. A shoulder (vertical outer
    /// edge with a flat top) stays a trapezoid.
    pub fn from_trapezoid(t: &Trapezoid) -> Self {
        if t.b == t.c && t.a < t.b && t.c < t.d {
            MfShape::Triangle([t.a, t.b, t.d])
        } else {
            MfShape::Trapezoid(t.vertices())
        }
    }

    /// The parameters in file order.
    pub fn params(&self) -> &[f64] {
        match self {
            MfShape::Triangle(p) => p,
            MfShape::Trapezoid(p) => p,
        }
    }

    fn check(&self) -> Result<(), String> {
        let p = self.params();
        if p.iter().any(|v| !v.is_finite()) {
            return Err("finite parameters".into());
        }
        if p.windows(2).any(|w| w[0] > w[1]) {
            return Err("non-decreasing parameters".into());
        }
        Ok(())
    }
}

/// A named membership function of a variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MfTerm {
    /// Name, an identifier (`[A-Za-z_][A-Za-z0-9_]*`).
    pub name: String,
    /// The membership function.
    pub shape: MfShape,
}

/// An input or output variable of a fuzzy system (a linguistic variable: a universe and its
/// terms).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FuzzyVariable {
    /// Name, an identifier, unique among all variables of the system.
    pub name: String,
    /// Universe `[lo, hi]`, lo < hi, finite.
    pub range: [f64; 2],
    /// The terms, at least one, names unique within the variable.
    pub terms: Vec<MfTerm>,
}

/// One rule: `if in_1 is A_1 and … then out_1 is B_1 and …` with a weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Rule {
    /// Term index per input, `None` = the input does not take part.
    pub antecedents: Vec<Option<usize>>,
    /// Term index per output, `None` = the rule does not affect that output.
    pub consequents: Vec<Option<usize>>,
    /// Weight in [0, 1], multiplies the firing strength.
    pub weight: f64,
}

/// A Mamdani fuzzy inference system with piecewise-linear terms.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Mamdani {
    /// System name, an identifier.
    pub name: String,
    /// T-norm of the antecedents.
    pub and: AndMethod,
    /// Implication.
    pub implication: ImplicationMethod,
    /// Input variables, at least one.
    pub inputs: Vec<FuzzyVariable>,
    /// Output variables, at least one.
    pub outputs: Vec<FuzzyVariable>,
    /// The rules.
    pub rules: Vec<Rule>,
}

/// Wrong number of inputs passed to [`Mamdani::eval`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Error)]
#[error("expected {expected} inputs, got {found}")]
pub struct InputCountError {
    /// Number of input variables of the system.
    pub expected: usize,
    /// Number of values passed.
    pub found: usize,
}

/// Words with a meaning in FuzzyLite rules, not allowed as names.
const RESERVED: [&str; 7] = ["if", "is", "and", "or", "then", "with", "not"];

/// Why `name` cannot be a system, variable or term name, or `None` when it can.
pub(crate) fn name_problem(name: &str) -> Option<&'static str> {
    let mut chars = name.chars();
    match chars.next() {
        None => return Some("a non-empty name"),
        Some(c) if !(c.is_ascii_alphabetic() || c == '_') => {
            return Some("a name starting with a letter or '_'")
        }
        _ => {}
    }
    if !chars.all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Some("a name of letters, digits and '_'");
    }
    if RESERVED.contains(&name) {
        return Some("a name other than if, is, and, or, then, with, not");
    }
    None
}

/// Checks one term; `Err` says what is required.
pub(crate) fn check_term(term: &MfTerm) -> Result<(), String> {
    if let Some(p) = name_problem(&term.name) {
        return Err(p.to_string());
    }
    term.shape.check()
}

/// Checks a range; `Err` says what is required.
pub(crate) fn check_range_pair(range: [f64; 2]) -> Result<(), &'static str> {
    if range[0].is_finite() && range[1].is_finite() && range[0] < range[1] {
        Ok(())
    } else {
        Err("a finite range [lo hi] with lo < hi")
    }
}

/// Checks a rule against the variables; `Err` says what is required.
pub(crate) fn check_rule(
    rule: &Rule,
    inputs: &[FuzzyVariable],
    outputs: &[FuzzyVariable],
) -> Result<(), String> {
    if rule.antecedents.len() != inputs.len() {
        return Err(format!("{} antecedents", inputs.len()));
    }
    if rule.consequents.len() != outputs.len() {
        return Err(format!("{} consequents", outputs.len()));
    }
    for (side, items, vars) in [
        ("antecedent", &rule.antecedents, inputs),
        ("consequent", &rule.consequents, outputs),
    ] {
        if items.iter().all(Option::is_none) {
            return Err(format!("at least one {side}"));
        }
        for (item, var) in items.iter().zip(vars) {
            if let Some(k) = *item {
                if k >= var.terms.len() {
                    return Err(format!(
                        "a term index of `{}` in 1..={}",
                        var.name,
                        var.terms.len()
                    ));
                }
            }
        }
    }
    if !(rule.weight.is_finite() && (0.0..=1.0).contains(&rule.weight)) {
        return Err("a weight in [0, 1]".into());
    }
    Ok(())
}

impl Mamdani {
    /// Checks names (identifiers, unique), ranges, term parameters and rule arity, indices and
    /// weights. Field names are paths such as `inputs[0].terms[2].params` or `rules[4].weight`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Some(p) = name_problem(&self.name) {
            return Err(ConfigError::new("name", &self.name, format!("must be {p}")));
        }
        if self.inputs.is_empty() {
            return Err(ConfigError::new(
                "inputs",
                0,
                "must have at least one input",
            ));
        }
        if self.outputs.is_empty() {
            return Err(ConfigError::new(
                "outputs",
                0,
                "must have at least one output",
            ));
        }
        let mut names: Vec<&str> = Vec::new();
        for (kind, vars) in [("inputs", &self.inputs), ("outputs", &self.outputs)] {
            for (i, var) in vars.iter().enumerate() {
                let field = format!("{kind}[{i}]");
                if let Some(p) = name_problem(&var.name) {
                    return Err(ConfigError::new(
                        format!("{field}.name"),
                        &var.name,
                        format!("must be {p}"),
                    ));
                }
                if names.contains(&var.name.as_str()) {
                    return Err(ConfigError::new(
                        format!("{field}.name"),
                        &var.name,
                        "must differ from every other variable name",
                    ));
                }
                names.push(&var.name);
                check_range_pair(var.range).map_err(|p| {
                    ConfigError::new(
                        format!("{field}.range"),
                        format!("{:?}", var.range),
                        format!("must be {p}"),
                    )
                })?;
                if var.terms.is_empty() {
                    return Err(ConfigError::new(
                        format!("{field}.terms"),
                        0,
                        "must have at least one term",
                    ));
                }
                for (k, term) in var.terms.iter().enumerate() {
                    check_term(term).map_err(|p| {
                        ConfigError::new(
                            format!("{field}.terms[{k}]"),
                            format!("{} {:?}", term.name, term.shape.params()),
                            format!("must have {p}"),
                        )
                    })?;
                    if var.terms[..k].iter().any(|t| t.name == term.name) {
                        return Err(ConfigError::new(
                            format!("{field}.terms[{k}].name"),
                            &term.name,
                            "must differ from the other term names of the variable",
                        ));
                    }
                }
            }
        }
        for (r, rule) in self.rules.iter().enumerate() {
            check_rule(rule, &self.inputs, &self.outputs).map_err(|p| {
                ConfigError::new(
                    format!("rules[{r}]"),
                    format!("{rule:?}"),
                    format!("must have {p}"),
                )
            })?;
        }
        Ok(())
    }

    /// Crisp outputs for `inputs` (one value per input variable, clamped to its range), exact
    /// centroids. A NaN input gives NaN outputs. Assumes a validated system (invalid rule
    /// indices are skipped, never a panic).
    pub fn eval(&self, inputs: &[f64]) -> Result<Vec<f64>, InputCountError> {
        if inputs.len() != self.inputs.len() {
            return Err(InputCountError {
                expected: self.inputs.len(),
                found: inputs.len(),
            });
        }
        if inputs.iter().any(|x| x.is_nan()) {
            return Ok(vec![f64::NAN; self.outputs.len()]);
        }
        let x: Vec<f64> = inputs
            .iter()
            .zip(&self.inputs)
            .map(|(&x, v)| x.max(v.range[0]).min(v.range[1]))
            .collect();
        let mut levels: Vec<Vec<f64>> = self
            .outputs
            .iter()
            .map(|o| vec![0.0; o.terms.len()])
            .collect();
        for rule in &self.rules {
            let f = self.firing(rule, &x);
            for (cons, lv) in rule.consequents.iter().zip(levels.iter_mut()) {
                if let Some(slot) = cons.and_then(|k| lv.get_mut(k)) {
                    *slot = slot.max(f);
                }
            }
        }
        Ok(self
            .outputs
            .iter()
            .zip(&levels)
            .map(|(out, lv)| {
                let shaped: Vec<(Trapezoid, f64)> = out
                    .terms
                    .iter()
                    .zip(lv)
                    .filter(|(_, &h)| h > 0.0)
                    .map(|(t, &h)| (t.shape.trapezoid(), h))
                    .collect();
                centroid(out.range, &shaped, self.implication)
            })
            .collect())
    }

    /// Weighted firing strength of `rule` at the clamped inputs `x`.
    fn firing(&self, rule: &Rule, x: &[f64]) -> f64 {
        let mut acc: Option<f64> = None;
        for ((ante, var), &xi) in rule.antecedents.iter().zip(&self.inputs).zip(x) {
            let Some(term) = ante.and_then(|k| var.terms.get(k)) else {
                continue;
            };
            let mu = term.shape.trapezoid().membership(xi);
            acc = Some(match (acc, self.and) {
                (None, _) => mu,
                (Some(a), AndMethod::Min) => a.min(mu),
                (Some(a), AndMethod::Prod) => a * mu,
            });
        }
        acc.map_or(0.0, |a| rule.weight * a)
    }
}

/// Exact centroid over `range` of `max_k imp(h_k, T_k(y))`; the midpoint when the aggregate is
/// empty.
pub fn centroid(
    range: [f64; 2],
    shaped: &[(Trapezoid, f64)],
    implication: ImplicationMethod,
) -> f64 {
    let [lo, hi] = range;
    let mut points = vec![lo, hi];
    for (t, h) in shaped {
        points.extend_from_slice(&t.vertices());
        if implication == ImplicationMethod::Min && *h < 1.0 {
            if t.b > t.a {
                points.push(t.a + h * (t.b - t.a));
            }
            if t.d > t.c {
                points.push(t.d - h * (t.d - t.c));
            }
        }
    }
    points.retain(|p| *p >= lo && *p <= hi);
    points.sort_by(f64::total_cmp);
    points.dedup();

    let mut lines: Vec<(f64, f64)> = Vec::with_capacity(shaped.len());
    let mut cuts: Vec<f64> = Vec::new();
    let mut area = 0.0;
    let mut moment = 0.0;
    for w in points.windows(2) {
        let (p, q) = (w[0], w[1]);
        if q <= p {
            continue;
        }
        let mid = 0.5 * (p + q);
        lines.clear();
        for (t, h) in shaped {
            let (vp, vq) = piece(t, mid, p, q);
            let (vp, vq) = match implication {
                ImplicationMethod::Min => {
                    if 0.5 * (vp + vq) > *h {
                        (*h, *h)
                    } else {
                        (vp, vq)
                    }
                }
                ImplicationMethod::Prod => (h * vp, h * vq),
            };
            if vp > 0.0 || vq > 0.0 {
                lines.push((vp, vq));
            }
        }
        if lines.is_empty() {
            continue;
        }
        cuts.clear();
        cuts.push(p);
        for i in 0..lines.len() {
            for j in i + 1..lines.len() {
                let dp = lines[i].0 - lines[j].0;
                let dq = lines[i].1 - lines[j].1;
                if (dp > 0.0 && dq < 0.0) || (dp < 0.0 && dq > 0.0) {
                    let t = p + (q - p) * (dp / (dp - dq));
                    if t > p && t < q {
                        cuts.push(t);
                    }
                }
            }
        }
        cuts.push(q);
        cuts.sort_by(f64::total_cmp);
        let at = |s: f64| {
            let u = (s - p) / (q - p);
            lines
                .iter()
                .map(|&(vp, vq)| vp + (vq - vp) * u)
                .fold(0.0f64, f64::max)
        };
        for c in cuts.windows(2) {
            let (s0, s1) = (c[0], c[1]);
            if s1 <= s0 {
                continue;
            }
            let (m0, m1) = (at(s0), at(s1));
            area += 0.5 * (s1 - s0) * (m0 + m1);
            moment += (s1 - s0) * (m0 * (2.0 * s0 + s1) + m1 * (s0 + 2.0 * s1)) / 6.0;
        }
    }
    if area > 0.0 {
        moment / area
    } else {
        0.5 * (lo + hi)
    }
}

/// Values at `p` and `q` of the linear piece of `t` that contains `mid` (no vertex of `t` lies
/// strictly between `p` and `q`).
fn piece(t: &Trapezoid, mid: f64, p: f64, q: f64) -> (f64, f64) {
    if mid <= t.a || mid >= t.d {
        (0.0, 0.0)
    } else if mid < t.b {
        let s = t.b - t.a;
        ((p - t.a) / s, (q - t.a) / s)
    } else if mid <= t.c {
        (1.0, 1.0)
    } else {
        let s = t.d - t.c;
        ((t.d - p) / s, (t.d - q) / s)
    }
}
