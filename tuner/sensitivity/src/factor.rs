//! The uncertain inputs of a study and their distributions.
//!
//! Designs are drawn in the unit cube; coordinate u ∈ [0, 1] of a factor becomes its value
//! through the inverse CDF of its distribution ([`Factor::value`]):
//!
//! | `distribution` | keys | value at u |
//! |---|---|---|
//! | `uniform` (default) | `lo`, `hi` | lo + u (hi − lo) |
//! | `normal` | `mean`, `sd`; optional `lo`, `hi` (truncation) | mean + sd Φ⁻¹(Φ(α) + u (Φ(β) − Φ(α))), α, β the standardised bounds |
//! | `lognormal` | `log_mean`, `log_sd` (of ln x); optional `lo`, `hi` (truncation, lo ≥ 0) | exp of the normal's value in ln x |
//! | `triangular` | `lo`, `mode`, `hi` | lo + √(u (hi − lo)(mode − lo)) below F(mode), else hi − √((1 − u)(hi − lo)(hi − mode)) |
//! | `discrete` | `values` (strictly increasing, equally likely) | values[⌊u n⌋] (the last for u = 1) |
//!
//! Φ⁻¹ is Wichura's AS 241 ([`crate::stats::inverse_normal_cdf`]), Φ from libm's erfc (the upper
//! tail through erfc directly, so a truncation far in either tail keeps its precision). A
//! distribution with an infinite end (a normal, a lognormal above) is evaluated at u clamped to
//! [2^-25, 1 − 2^-25], half the resolution of the Sobol points (multiples of 2^-24), so the
//! point u = 0 gives Φ⁻¹(2^-25) ≈ −5.4 sd rather than −∞. The uniform map is unchanged from
//! the plain range of earlier jobs, so their designs are bit for bit the same.
//!
//! Methods that place levels at u = 0 and u = 1 (Morris, one-at-a-time) need bounded factors:
//! an unbounded normal or lognormal must be truncated (`lo`, `hi`) or, on a model key with a
//! valid range, is truncated to it when the plan is made ([`crate::model`]).

use quadform_model::ConfigError;
use serde::{Deserialize, Serialize};

use crate::stats::{inverse_normal_cdf, normal_cdf, normal_sf};

/// The smallest unit coordinate an unbounded distribution is evaluated at (and 1 − it the
/// largest): half the spacing of the design's Sobol points.
pub const U_EPS: f64 = 1.0 / (1u64 << 25) as f64;

/// The distribution of a factor's values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform on [`lo`, `hi`].
    #[default]
    Uniform,
    /// Normal (`mean`, `sd`), truncated to [`lo`, `hi`] where given.
    Normal,
    /// Lognormal: ln x normal (`log_mean`, `log_sd`), truncated to [`lo`, `hi`] where given.
    Lognormal,
    /// Triangular on [`lo`, `hi`] with its peak at `mode`.
    Triangular,
    /// Equally likely `values`.
    Discrete,
}

impl Distribution {
    /// The name in a job file.
    pub fn name(self) -> &'static str {
        match self {
            Distribution::Uniform => "uniform",
            Distribution::Normal => "normal",
            Distribution::Lognormal => "lognormal",
            Distribution::Triangular => "triangular",
            Distribution::Discrete => "discrete",
        }
    }

    fn is_uniform(&self) -> bool {
        *self == Distribution::Uniform
    }

    /// The job keys this distribution reads: (required, optional).
    fn keys(self) -> (&'static [&'static str], &'static [&'static str]) {
        match self {
            Distribution::Uniform => (&["lo", "hi"], &[]),
            Distribution::Normal => (&["mean", "sd"], &["lo", "hi"]),
            Distribution::Lognormal => (&["log_mean", "log_sd"], &["lo", "hi"]),
            Distribution::Triangular => (&["lo", "mode", "hi"], &[]),
            Distribution::Discrete => (&["values"], &[]),
        }
    }
}

/// An uncertain input: its name and distribution. As written in a job (`[[factors]]`) and
/// stored in a plan; a uniform factor is `{name, lo, hi}` as it always was.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Factor {
    /// Name, unique within a job (used in reports).
    pub name: String,
    /// The distribution (default uniform).
    #[serde(default, skip_serializing_if = "Distribution::is_uniform")]
    pub distribution: Distribution,
    /// Lower end: of the range (uniform, triangular) or the truncation (normal, lognormal).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lo: Option<f64>,
    /// Upper end (> lo).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hi: Option<f64>,
    /// Normal: mean (before truncation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// Normal: standard deviation (> 0, before truncation).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sd: Option<f64>,
    /// Lognormal: mean of ln x.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_mean: Option<f64>,
    /// Lognormal: standard deviation of ln x (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub log_sd: Option<f64>,
    /// Triangular: the peak, in [lo, hi].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<f64>,
    /// Discrete: the values, strictly increasing, equally likely.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<f64>>,
}

/// `x` as written in messages and reports (`-inf`, `inf` for the open ends).
fn shown(x: f64) -> String {
    format!("{x}")
}

impl Factor {
    /// A uniform factor on [lo, hi].
    pub fn uniform(name: impl Into<String>, lo: f64, hi: f64) -> Factor {
        Factor {
            name: name.into(),
            distribution: Distribution::Uniform,
            lo: Some(lo),
            hi: Some(hi),
            mean: None,
            sd: None,
            log_mean: None,
            log_sd: None,
            mode: None,
            values: None,
        }
    }

    /// A factor of `distribution` with no keys set (fill in the ones it reads).
    pub fn of(name: impl Into<String>, distribution: Distribution) -> Factor {
        Factor {
            distribution,
            lo: None,
            hi: None,
            ..Factor::uniform(name, 0.0, 0.0)
        }
    }

    fn lo_or(&self, default: f64) -> f64 {
        self.lo.unwrap_or(default)
    }

    fn hi_or(&self, default: f64) -> f64 {
        self.hi.unwrap_or(default)
    }

    /// The smallest and largest value the factor can take (infinite for an open end).
    pub fn support(&self) -> (f64, f64) {
        match self.distribution {
            Distribution::Uniform | Distribution::Triangular => {
                (self.lo_or(f64::NAN), self.hi_or(f64::NAN))
            }
            Distribution::Normal => (self.lo_or(f64::NEG_INFINITY), self.hi_or(f64::INFINITY)),
            Distribution::Lognormal => (self.lo_or(0.0), self.hi_or(f64::INFINITY)),
            Distribution::Discrete => {
                let v = self.values.as_deref().unwrap_or_default();
                (
                    v.first().copied().unwrap_or(f64::NAN),
                    v.last().copied().unwrap_or(f64::NAN),
                )
            }
        }
    }

    /// Whether both ends of the support are finite.
    pub fn is_bounded(&self) -> bool {
        let (lo, hi) = self.support();
        lo.is_finite() && hi.is_finite()
    }

    /// The factor value at unit-cube coordinate `u` ∈ [0, 1]: the inverse CDF of the
    /// distribution (uniform: lo + u (hi − lo)); a truncated end is reached exactly at u = 0 or
    /// 1. See the module doc.
    pub fn value(&self, u: f64) -> f64 {
        match self.distribution {
            Distribution::Uniform => {
                let (lo, hi) = (self.lo_or(f64::NAN), self.hi_or(f64::NAN));
                lo + u * (hi - lo)
            }
            Distribution::Normal | Distribution::Lognormal if u <= 0.0 && self.lo.is_some() => {
                self.support().0
            }
            Distribution::Normal | Distribution::Lognormal if u >= 1.0 && self.hi.is_some() => {
                self.support().1
            }
            Distribution::Normal => {
                let (mean, sd) = (self.mean.unwrap_or(f64::NAN), self.sd.unwrap_or(f64::NAN));
                let (lo, hi) = self.support();
                let z = truncated_standard_normal(u, (lo - mean) / sd, (hi - mean) / sd);
                (mean + sd * z).clamp(lo, hi)
            }
            Distribution::Lognormal => {
                let (m, s) = (
                    self.log_mean.unwrap_or(f64::NAN),
                    self.log_sd.unwrap_or(f64::NAN),
                );
                let (lo, hi) = self.support();
                let z = truncated_standard_normal(u, (lo.ln() - m) / s, (hi.ln() - m) / s);
                (m + s * z).exp().clamp(lo, hi)
            }
            Distribution::Triangular => {
                let (lo, hi) = self.support();
                let c = self.mode.unwrap_or(f64::NAN);
                let at_mode = (c - lo) / (hi - lo);
                let x = if u <= at_mode {
                    lo + (u * (hi - lo) * (c - lo)).sqrt()
                } else {
                    hi - ((1.0 - u) * (hi - lo) * (hi - c)).sqrt()
                };
                x.clamp(lo, hi)
            }
            Distribution::Discrete => {
                let v = self.values.as_deref().unwrap_or_default();
                let n = v.len();
                let k = ((u * n as f64).floor().max(0.0) as usize).min(n.saturating_sub(1));
                v.get(k).copied().unwrap_or(f64::NAN)
            }
        }
    }

    /// A normal's or lognormal's probability within its truncation (`None` for the other
    /// distributions).
    fn truncation_mass(&self) -> Option<f64> {
        let (lo, hi) = self.support();
        let (a, b) = match self.distribution {
            Distribution::Normal => {
                let (m, s) = (self.mean?, self.sd?);
                ((lo - m) / s, (hi - m) / s)
            }
            Distribution::Lognormal => {
                let (m, s) = (self.log_mean?, self.log_sd?);
                ((lo.ln() - m) / s, (hi.ln() - m) / s)
            }
            _ => return None,
        };
        Some(if a > 0.0 {
            normal_sf(a) - normal_sf(b)
        } else {
            normal_cdf(b) - normal_cdf(a)
        })
    }

    /// The factor truncated to [lo, hi] (a normal or lognormal; for the other distributions,
    /// which are bounded already, the factor unchanged).
    pub fn truncated(&self, lo: Option<f64>, hi: Option<f64>) -> Factor {
        let mut f = self.clone();
        if matches!(
            f.distribution,
            Distribution::Normal | Distribution::Lognormal
        ) {
            f.lo = lo.or(f.lo);
            f.hi = hi.or(f.hi);
        }
        f
    }

    /// The distribution in a few words, for reports: `[lo, hi]` for a uniform factor (as
    /// earlier reports), else its name and parameters.
    pub fn describe(&self) -> String {
        let bounds = || match (self.lo, self.hi) {
            (None, None) => String::new(),
            (lo, hi) => format!(
                " on [{}, {}]",
                shown(lo.unwrap_or(f64::NEG_INFINITY)),
                shown(hi.unwrap_or(f64::INFINITY))
            ),
        };
        let n = |x: Option<f64>| shown(x.unwrap_or(f64::NAN));
        match self.distribution {
            Distribution::Uniform => format!("[{}, {}]", n(self.lo), n(self.hi)),
            Distribution::Normal => {
                format!(
                    "normal(mean {}, sd {}){}",
                    n(self.mean),
                    n(self.sd),
                    bounds()
                )
            }
            Distribution::Lognormal => format!(
                "lognormal(ln x: mean {}, sd {}){}",
                n(self.log_mean),
                n(self.log_sd),
                bounds()
            ),
            Distribution::Triangular => format!(
                "triangular({}, mode {}, {})",
                n(self.lo),
                n(self.mode),
                n(self.hi)
            ),
            Distribution::Discrete => {
                let v: Vec<String> = self.values.iter().flatten().map(|x| shown(*x)).collect();
                format!("one of {{{}}}", v.join(", "))
            }
        }
    }

    /// Checks the name, that the distribution's keys (and only those) are set, and their
    /// ranges; `field` is the factor's key, e.g. `factors[2]`. Messages name the key, its value
    /// and the allowed range.
    pub fn check(&self, field: &str) -> Result<(), ConfigError> {
        if self.name.trim().is_empty() {
            return Err(ConfigError::new(
                format!("{field}.name"),
                "\"\"",
                "must be a non-empty name",
            ));
        }
        let dist = self.distribution;
        let (required, optional) = dist.keys();
        let given: [(&str, bool); 8] = [
            ("lo", self.lo.is_some()),
            ("hi", self.hi.is_some()),
            ("mean", self.mean.is_some()),
            ("sd", self.sd.is_some()),
            ("log_mean", self.log_mean.is_some()),
            ("log_sd", self.log_sd.is_some()),
            ("mode", self.mode.is_some()),
            ("values", self.values.is_some()),
        ];
        for (key, set) in given {
            if set && !required.contains(&key) && !optional.contains(&key) {
                return Err(ConfigError::new(
                    format!("{field}.{key}"),
                    "(set)",
                    format!(
                        "does not apply to distribution = \"{}\" (it reads {})",
                        dist.name(),
                        required
                            .iter()
                            .chain(optional)
                            .copied()
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
            if !set && required.contains(&key) {
                return Err(ConfigError::new(
                    format!("{field}.{key}"),
                    "(missing)",
                    format!("is required by distribution = \"{}\"", dist.name()),
                ));
            }
        }
        let finite = |key: &str, x: Option<f64>, allowed: String| match x {
            Some(v) if !v.is_finite() => Err(ConfigError::new(
                format!("{field}.{key}"),
                v,
                format!("must be a finite number{allowed}"),
            )),
            _ => Ok(()),
        };
        let hi_text = self
            .hi
            .map(|h| format!(" below hi = {h}"))
            .unwrap_or_default();
        finite("lo", self.lo, hi_text)?;
        let lo_text = self
            .lo
            .map(|l| format!(" above lo = {l}"))
            .unwrap_or_default();
        finite("hi", self.hi, lo_text)?;
        if let (Some(lo), Some(hi)) = (self.lo, self.hi) {
            if hi <= lo {
                return Err(ConfigError::new(
                    format!("{field}.hi"),
                    hi,
                    format!("must be a finite number above lo = {lo}"),
                ));
            }
        }
        let positive = |key: &str, x: Option<f64>| match x {
            Some(v) if !(v.is_finite() && v > 0.0) => Err(ConfigError::new(
                format!("{field}.{key}"),
                v,
                "must be a finite number > 0",
            )),
            _ => Ok(()),
        };
        finite("mean", self.mean, String::new())?;
        positive("sd", self.sd)?;
        finite("log_mean", self.log_mean, String::new())?;
        positive("log_sd", self.log_sd)?;
        match dist {
            Distribution::Lognormal => {
                if let Some(lo) = self.lo.filter(|&l| l < 0.0) {
                    return Err(ConfigError::new(
                        format!("{field}.lo"),
                        lo,
                        "must be >= 0 (a lognormal value is positive)",
                    ));
                }
            }
            Distribution::Triangular => {
                let (lo, hi) = self.support();
                if let Some(c) = self
                    .mode
                    .filter(|c| !(c.is_finite() && lo <= *c && *c <= hi))
                {
                    return Err(ConfigError::new(
                        format!("{field}.mode"),
                        c,
                        format!("must be in [lo, hi] = [{lo}, {hi}]"),
                    ));
                }
            }
            Distribution::Discrete => {
                let v = self.values.as_deref().unwrap_or_default();
                let increasing = v.windows(2).all(|w| w[0] < w[1]);
                if v.len() < 2 || !v.iter().all(|x| x.is_finite()) || !increasing {
                    return Err(ConfigError::new(
                        format!("{field}.values"),
                        format!("{v:?}"),
                        "must be at least two finite numbers, strictly increasing",
                    ));
                }
            }
            Distribution::Uniform | Distribution::Normal => {}
        }
        if let Some(mass) = self.truncation_mass().filter(|m| m.is_nan() || *m <= 0.0) {
            let (lo, hi) = self.support();
            return Err(ConfigError::new(
                format!("{field}.lo"),
                shown(lo),
                format!(
                    "the truncation [{}, {}] of {} holds no probability ({mass}): move the \
                     bounds toward the center",
                    shown(lo),
                    shown(hi),
                    self.describe()
                ),
            ));
        }
        Ok(())
    }
}

/// The standard normal truncated to [a, b] (either end may be infinite) at coordinate u:
/// Φ⁻¹(Φ(a) + u (Φ(b) − Φ(a))), worked in the upper tail when a > 0 so that a truncation far in
/// a tail keeps its precision. An infinite end clamps u into [U_EPS, 1 − U_EPS].
fn truncated_standard_normal(u: f64, a: f64, b: f64) -> f64 {
    let lo_u = if a == f64::NEG_INFINITY { U_EPS } else { 0.0 };
    let hi_u = if b == f64::INFINITY { 1.0 - U_EPS } else { 1.0 };
    let u = u.clamp(lo_u, hi_u);
    if a > 0.0 {
        // Both ends in the upper half: with Q the upper tail, z = −Φ⁻¹(Q(a) − u (Q(a) − Q(b))).
        let (qa, qb) = (normal_sf(a), normal_sf(b));
        -inverse_normal_cdf(qa - u * (qa - qb))
    } else {
        let (pa, pb) = (normal_cdf(a), normal_cdf(b));
        inverse_normal_cdf(pa + u * (pb - pa))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn normal(mean: f64, sd: f64, lo: Option<f64>, hi: Option<f64>) -> Factor {
        Factor {
            mean: Some(mean),
            sd: Some(sd),
            lo,
            hi,
            ..Factor::of("x", Distribution::Normal)
        }
    }

    #[test]
    fn uniform_is_the_plain_linear_map() {
        let f = Factor::uniform("x", -1.0, 3.0);
        for u in [0.0, 0.125, 0.3, 1.0] {
            assert_eq!(f.value(u).to_bits(), (-1.0 + u * 4.0).to_bits());
        }
        assert_eq!(
            serde_json::to_string(&f).expect("json"),
            r#"{"name":"x","lo":-1.0,"hi":3.0}"#
        );
    }

    #[test]
    fn inverse_cdfs_invert_the_closed_form_cdfs() {
        // Each value x = Q(u) is checked by the distribution's own CDF: F(x) = u.
        let n = normal(2.0, 0.5, None, None);
        let t = normal(2.0, 0.5, Some(1.8), Some(3.5));
        let ln = Factor {
            log_mean: Some(0.1),
            log_sd: Some(0.3),
            hi: Some(1.5),
            ..Factor::of("x", Distribution::Lognormal)
        };
        let tri = Factor {
            lo: Some(1.0),
            mode: Some(1.5),
            hi: Some(4.0),
            ..Factor::of("x", Distribution::Triangular)
        };
        let phi = |x: f64, m: f64, s: f64| normal_cdf((x - m) / s);
        for k in 1..100 {
            let u = k as f64 / 100.0;
            assert!((phi(n.value(u), 2.0, 0.5) - u).abs() < 1e-13, "normal {u}");
            let (pa, pb) = (phi(1.8, 2.0, 0.5), phi(3.5, 2.0, 0.5));
            assert!(((phi(t.value(u), 2.0, 0.5) - pa) / (pb - pa) - u).abs() < 1e-12);
            let pb = phi(1.5f64.ln(), 0.1, 0.3);
            assert!((phi(ln.value(u).ln(), 0.1, 0.3) / pb - u).abs() < 1e-12);
            let x = tri.value(u);
            let cdf = if x <= 1.5 {
                (x - 1.0).powi(2) / (3.0 * 0.5)
            } else {
                1.0 - (4.0 - x).powi(2) / (3.0 * 2.5)
            };
            assert!((cdf - u).abs() < 1e-12, "triangular {u}: {cdf}");
        }
        // Bounded ends are reached exactly; an open end is clamped (Φ⁻¹(2^-25) ≈ −5.4).
        assert_eq!((t.value(0.0), t.value(1.0)), (1.8, 3.5));
        assert_eq!((tri.value(0.0), tri.value(1.0)), (1.0, 4.0));
        assert!((n.value(0.0) - (2.0 + 0.5 * inverse_normal_cdf(U_EPS))).abs() < 1e-12);
        assert!(n.value(0.0).is_finite() && n.value(1.0).is_finite());
        // A truncation deep in the upper tail keeps its precision.
        let far = normal(0.0, 1.0, Some(9.0), Some(9.5));
        assert!(far.value(0.0) >= 9.0 && far.value(0.5) > 9.0 && far.value(0.5) < 9.5);
        let d = Factor {
            values: Some(vec![0.001, 0.002, 0.004]),
            ..Factor::of("x", Distribution::Discrete)
        };
        let got: Vec<f64> = [0.0, 0.33, 0.34, 0.66, 0.67, 1.0]
            .iter()
            .map(|&u| d.value(u))
            .collect();
        assert_eq!(got, [0.001, 0.001, 0.002, 0.002, 0.004, 0.004]);
    }

    #[test]
    fn checks_name_the_key_and_range() {
        let cases: Vec<(Factor, &str)> = vec![
            (
                normal(1.0, 0.0, None, None),
                "factors[0].sd = 0: must be a finite number > 0",
            ),
            (
                Factor {
                    mode: Some(1.0),
                    ..normal(1.0, 0.1, None, None)
                },
                "factors[0].mode = (set): does not apply to distribution = \"normal\"",
            ),
            (
                Factor::of("x", Distribution::Triangular),
                "factors[0].lo = (missing): is required by distribution = \"triangular\"",
            ),
            (
                Factor {
                    lo: Some(0.0),
                    mode: Some(5.0),
                    hi: Some(1.0),
                    ..Factor::of("x", Distribution::Triangular)
                },
                "factors[0].mode = 5: must be in [lo, hi] = [0, 1]",
            ),
            (
                Factor {
                    values: Some(vec![1.0, 1.0]),
                    ..Factor::of("x", Distribution::Discrete)
                },
                "factors[0].values = [1.0, 1.0]: must be at least two finite numbers",
            ),
            (
                normal(0.0, 1.0, Some(40.0), Some(41.0)),
                "holds no probability",
            ),
        ];
        for (f, want) in cases {
            let err = f.check("factors[0]").expect_err(want).to_string();
            assert!(err.contains(want), "{err}");
        }
    }
}
