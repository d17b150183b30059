//! Built-in test functions with known sensitivity indices, for verifying the methods.
//!
//! - [`TestFunction::Ishigami`]: y = sin x1 + a sin² x2 + b x3⁴ sin x1 with a = 7, b = 0.1, every
//!   factor on [−π, π]. Analytic indices S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437).
//! - [`TestFunction::SobolG`]: Sobol' G-function y = ∏ (|4 x_i − 2| + a_i)/(1 + a_i) on [0, 1]⁸ with
//!   a = (0, 1, 4.5, 9, 99, 99, 99, 99). The smaller a_i, the more important x_i, so the expected
//!   ranking (Morris μ*, Sobol S1 and ST alike) is x1 > x2 > x3 > x4 > {x5, x6, x7, x8}; the last
//!   four are practically inert (S1 ≈ 7.2e-5 each; S1 = 0.716, 0.179, 0.0237, 0.0072) and tie with each other.

use std::f64::consts::PI;

use quadform_model::names::{Choice, Named};
use serde::{Deserialize, Serialize};

use crate::factor::Factor;

/// Ishigami constant a.
pub const ISHIGAMI_A: f64 = 7.0;
/// Ishigami constant b.
pub const ISHIGAMI_B: f64 = 0.1;
/// The G-function's a_i (importance falls as a_i grows).
pub const SOBOL_G_A: [f64; 8] = [0.0, 1.0, 4.5, 9.0, 99.0, 99.0, 99.0, 99.0];

/// A built-in function of the factors, selected in a job as `target = { function = "..." }`;
/// its name there, in reports and on the command line is its [`Named`] name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TestFunction {
    /// Ishigami–Homma, 3 factors on [−π, π], a = 7, b = 0.1.
    Ishigami,
    /// Sobol' G-function, 8 factors on [0, 1], a = [`SOBOL_G_A`].
    SobolG,
}

impl Named for TestFunction {
    const WHAT: &'static str = "test function";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: TestFunction::Ishigami,
            name: "ishigami",
            help: "Ishigami-Homma (a = 7, b = 0.1), 3 factors",
        },
        Choice {
            value: TestFunction::SobolG,
            name: "sobol_g",
            help: "Sobol' G-function, 8 factors",
        },
    ];
}

quadform_model::named_str!(TestFunction);

impl TestFunction {
    /// Number of factors.
    pub fn dimension(self) -> usize {
        match self {
            TestFunction::Ishigami => 3,
            TestFunction::SobolG => SOBOL_G_A.len(),
        }
    }

    /// The factors with their standard ranges, named x1, x2, ….
    pub fn factors(self) -> Vec<Factor> {
        let (lo, hi) = match self {
            TestFunction::Ishigami => (-PI, PI),
            TestFunction::SobolG => (0.0, 1.0),
        };
        (1..=self.dimension())
            .map(|i| Factor::uniform(format!("x{i}"), lo, hi))
            .collect()
    }

    /// The output names (one output, `y`).
    pub fn outputs(self) -> Vec<String> {
        vec!["y".to_string()]
    }

    /// Evaluates the function at factor values `x` (length [`Self::dimension`]).
    pub fn eval(self, x: &[f64]) -> f64 {
        match self {
            TestFunction::Ishigami => ishigami(x[0], x[1], x[2]),
            TestFunction::SobolG => sobol_g(x, &SOBOL_G_A),
        }
    }

    /// Analytic first-order indices S1.
    pub fn first_order(self) -> Vec<f64> {
        match self {
            TestFunction::Ishigami => {
                let (v1, v2, _, v) = ishigami_variances();
                vec![v1 / v, v2 / v, 0.0]
            }
            TestFunction::SobolG => {
                let (vi, v) = sobol_g_variances(&SOBOL_G_A);
                vi.iter().map(|x| x / v).collect()
            }
        }
    }

    /// Analytic total indices ST.
    pub fn total(self) -> Vec<f64> {
        match self {
            TestFunction::Ishigami => {
                let (v1, v2, v13, v) = ishigami_variances();
                vec![(v1 + v13) / v, v2 / v, v13 / v]
            }
            TestFunction::SobolG => {
                let (vi, v) = sobol_g_variances(&SOBOL_G_A);
                let all: f64 = vi.iter().map(|x| 1.0 + x).product();
                vi.iter().map(|x| x * all / (1.0 + x) / v).collect()
            }
        }
    }
}

/// Ishigami function with a = 7, b = 0.1.
pub fn ishigami(x1: f64, x2: f64, x3: f64) -> f64 {
    let s2 = x2.sin();
    x1.sin() * (1.0 + ISHIGAMI_B * x3.powi(4)) + ISHIGAMI_A * s2 * s2
}

/// (V1, V2, V13, V) of the Ishigami function for x uniform on [−π, π]³.
fn ishigami_variances() -> (f64, f64, f64, f64) {
    let (a, b) = (ISHIGAMI_A, ISHIGAMI_B);
    let pi4 = PI.powi(4);
    let v1 = 0.5 * (1.0 + b * pi4 / 5.0).powi(2);
    let v2 = a * a / 8.0;
    let v13 = b * b * pi4 * pi4 * 8.0 / 225.0;
    (v1, v2, v13, v1 + v2 + v13)
}

/// Sobol' G-function ∏ (|4 x_i − 2| + a_i)/(1 + a_i); `x` and `a` of equal length.
pub fn sobol_g(x: &[f64], a: &[f64]) -> f64 {
    x.iter()
        .zip(a)
        .map(|(&xi, &ai)| ((4.0 * xi - 2.0).abs() + ai) / (1.0 + ai))
        .product()
}

/// Partial variances V_i = 1/(3 (1 + a_i)²) and total variance V = ∏ (1 + V_i) − 1.
fn sobol_g_variances(a: &[f64]) -> (Vec<f64>, f64) {
    let vi: Vec<f64> = a
        .iter()
        .map(|ai| 1.0 / (3.0 * (1.0 + ai).powi(2)))
        .collect();
    let v = vi.iter().map(|x| 1.0 + x).product::<f64>() - 1.0;
    (vi, v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_serde_names_and_parse_back() {
        for c in TestFunction::CHOICES {
            assert_eq!(
                serde_json::to_value(c.value).ok(),
                Some(serde_json::Value::String(c.name.into()))
            );
            assert_eq!(c.name.parse::<TestFunction>().ok(), Some(c.value));
            assert_eq!(c.value.factors().len(), c.value.dimension());
        }
        let err = "rosenbrock".parse::<TestFunction>().unwrap_err();
        assert!(err.to_string().contains("ishigami, sobol_g"), "{err}");
    }

    #[test]
    fn ishigami_analytic_matches_published_values() {
        let s1 = TestFunction::Ishigami.first_order();
        let st = TestFunction::Ishigami.total();
        for (got, want) in s1.iter().zip([0.3139, 0.4424, 0.0]) {
            assert!((got - want).abs() < 1e-4, "S1 {got} vs {want}");
        }
        for (got, want) in st.iter().zip([0.5576, 0.4424, 0.2437]) {
            assert!((got - want).abs() < 1e-4, "ST {got} vs {want}");
        }
    }

    #[test]
    fn g_function_indices_fall_with_a() {
        let s1 = TestFunction::SobolG.first_order();
        // Published for this a: S1(x1) = 0.716, S1(x2) = 0.179, S1(x3) = 0.0237.
        assert!(
            (s1[0] - 0.716).abs() < 5e-4
                && (s1[1] - 0.179).abs() < 5e-4
                && (s1[2] - 0.0237).abs() < 5e-5,
            "{s1:?}"
        );
        assert!(s1.windows(2).take(4).all(|w| w[0] > w[1]));
    }
}
