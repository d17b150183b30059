//! The sensitivity methods and their one registration point (design §12).
//!
//! A method is one file here: a type holding its resolved design settings that implements
//! [`SensitivityMethod`] (job keys with defaults and checks, design rows, analysis, Markdown
//! table, plot). `methods!` at the end of this file registers it under its name; that one
//! line gives the [`Method`] name, the [`Design`] stored in plans and the [`Analysis`] result,
//! and every dispatch between them. Adding a method: write `methods/<name>.rs`, add
//! `pub mod <name>;` and one line to the registration.

pub mod delta;
mod format;
mod method;
pub mod morris;
pub mod oat;
pub mod sobol;

use std::path::Path;

use quadform_model::names::{Choice, Named};
use quadform_model::ConfigError;
use quadform_plot::PlotError;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::Result;
use crate::factor::Factor;
pub use method::{AnalysisInput, Key, Keys, SensitivityMethod};

/// Resolves method `M`'s settings: a key `M` does not read is refused (in [`Key::ALL`] order),
/// then `M` checks its own.
fn resolve<M: SensitivityMethod>(method: Method, keys: &Keys, factors: &[Factor]) -> Result<M> {
    for key in Key::ALL {
        if M::KEYS.contains(&key) {
            continue;
        }
        if let Some(value) = keys.text(key) {
            return Err(ConfigError::new(
                key.name(),
                value,
                format!("does not apply to method = \"{}\"", method.name()),
            )
            .into());
        }
    }
    M::from_keys(keys, factors)
}

/// A report.json object: `"method"` first, then the method's fields.
#[derive(Serialize)]
struct Tagged<'a, T> {
    method: Method,
    #[serde(flatten)]
    indices: &'a T,
}

fn tagged<T>(method: Method, items: &[T]) -> Vec<Tagged<'_, T>> {
    items
        .iter()
        .map(|indices| Tagged { method, indices })
        .collect()
}

/// One object for one output, else an array in output order (pretty JSON text).
fn pretty<T: Serialize>(items: &[T]) -> String {
    let text = match items {
        [one] => serde_json::to_string_pretty(one),
        many => serde_json::to_string_pretty(many),
    };
    text.unwrap_or_default()
}

/// Registers the methods: `Variant = "name" => Type`, `Type` implementing
/// [`SensitivityMethod`]. Generates [`Method`], [`Design`], [`Analysis`] and their dispatch.
macro_rules! methods {
    ($($(#[$doc:meta])* $variant:ident = $name:literal => $ty:ty),+ $(,)?) => {
        /// A sensitivity method, as named in jobs, plans, reports and on the command line.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
        pub enum Method {
            $($(#[$doc])* #[serde(rename = $name)] $variant,)+
        }

        impl Named for Method {
            const WHAT: &'static str = "sensitivity method";
            const CHOICES: &'static [Choice<Self>] = &[$(Choice {
                value: Method::$variant,
                name: $name,
                help: <$ty as SensitivityMethod>::HELP,
            },)+];
        }

        /// A method with its resolved design settings: in a plan, `"method": "<name>"` followed
        /// by the settings' fields.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        #[serde(tag = "method")]
        pub enum Design {
            $($(#[$doc])* #[serde(rename = $name)] $variant($ty),)+
        }

        /// The analysis of one plan: one result per output, in the plan's output order.
        #[derive(Debug, Clone, PartialEq)]
        pub enum Analysis {
            $($(#[$doc])* $variant(Vec<<$ty as SensitivityMethod>::Indices>),)+
        }

        impl Method {
            /// The design key a single "design size" setting writes (Sobol `samples`, Morris
            /// `trajectories`, one-at-a-time `levels`).
            pub fn size_key(self) -> Key {
                match self {
                    $(Method::$variant => <$ty as SensitivityMethod>::SIZE,)+
                }
            }

            /// The method's settings in the built-in model job (TOML lines); `point` is the
            /// paper point of its factors.
            pub fn builtin_settings(self, point: &[f64]) -> String {
                match self {
                    $(Method::$variant => <$ty as SensitivityMethod>::builtin_settings(point),)+
                }
            }
        }

        impl Design {
            /// The method settings of a job's keys, checked (errors name the key).
            pub fn from_keys(method: Method, keys: &Keys, factors: &[Factor]) -> Result<Design> {
                match method {
                    $(Method::$variant => Ok(Design::$variant(resolve::<$ty>(method, keys, factors)?)),)+
                }
            }

            /// The method.
            pub fn method(&self) -> Method {
                match self {
                    $(Design::$variant(_) => Method::$variant,)+
                }
            }

            /// Whether the design needs bounded factors ([`SensitivityMethod::NEEDS_BOUNDS`]).
            pub fn needs_bounds(&self) -> bool {
                match self {
                    $(Design::$variant(_) => <$ty as SensitivityMethod>::NEEDS_BOUNDS,)+
                }
            }

            /// The value of the method's size key ([`Method::size_key`]).
            pub fn size(&self) -> usize {
                match self {
                    $(Design::$variant(d) => d.size(),)+
                }
            }

            /// The values the method's size key may take (before the memory limit).
            pub fn size_range(&self) -> (usize, usize) {
                match self {
                    $(Design::$variant(_) => <$ty as SensitivityMethod>::SIZE_RANGE,)+
                }
            }

            /// Number of design rows for `factors` factors.
            pub fn row_count(&self, factors: usize) -> usize {
                match self {
                    $(Design::$variant(d) => d.row_count(factors),)+
                }
            }

            /// The design rows (factor values), drawn from `seed` where the design is random.
            pub fn rows(&self, factors: &[Factor], seed: u64) -> Vec<Vec<f64>> {
                match self {
                    $(Design::$variant(d) => d.rows(factors, seed),)+
                }
            }

            /// The design in a few words, for the report head.
            pub fn describe(&self) -> String {
                match self {
                    $(Design::$variant(d) => d.describe(),)+
                }
            }

            /// The rows that form a random sample of the inputs, for a given-data method; `Err`
            /// says why the design has none.
            pub fn sample_rows(&self, factors: usize) -> std::result::Result<Vec<usize>, String> {
                match self {
                    $(Design::$variant(d) => d.sample_rows(factors),)+
                }
            }

            /// The design of given-data method `method` over `rows` rows of another design's
            /// sample; `None` when `method` needs its own design.
            pub fn given_data(method: Method, rows: usize) -> Option<Design> {
                match method {
                    $(Method::$variant => <$ty as SensitivityMethod>::from_sample(rows).map(Design::$variant),)+
                }
            }

            /// Analyses every output column of the design's rows.
            pub fn analyze(&self, input: &AnalysisInput) -> Result<Analysis> {
                match self {
                    $(Design::$variant(d) => Ok(Analysis::$variant(d.analyze(input)?)),)+
                }
            }
        }

        impl Analysis {
            /// The method.
            pub fn method(&self) -> Method {
                match self {
                    $(Analysis::$variant(_) => Method::$variant,)+
                }
            }

            /// Number of outputs analysed.
            pub fn len(&self) -> usize {
                match self {
                    $(Analysis::$variant(v) => v.len(),)+
                }
            }

            /// The report as JSON: per output one object, `"method"` first, then the method's
            /// fields (NaN, a constant output's index, is `null`). One output: that object;
            /// several: an array of them in output order.
            pub fn to_json(&self) -> Value {
                let items = match self {
                    $(Analysis::$variant(v) => serde_json::to_value(tagged(self.method(), v)),)+
                };
                match items.unwrap_or_default() {
                    Value::Array(mut v) if v.len() == 1 => v.pop().unwrap_or_default(),
                    other => other,
                }
            }

            /// [`Self::to_json`] as pretty text, keys in the methods' field order (report.json).
            pub fn to_json_string(&self) -> String {
                match self {
                    $(Analysis::$variant(v) => pretty(&tagged(self.method(), v)),)+
                }
            }

            /// The Markdown tables: per output a heading and a table, factors ranked by
            /// importance (Sobol ST, Morris μ*, one-at-a-time swing), largest first.
            pub fn to_markdown(&self) -> String {
                match self {
                    $(Analysis::$variant(v) => <$ty as SensitivityMethod>::markdown(v),)+
                }
            }

            /// Draws the method's plot into the PNG `path` (see [`SensitivityMethod::plot`]).
            pub fn plot(
                &self,
                path: &Path,
                value_label: Option<&str>,
            ) -> std::result::Result<(), PlotError> {
                match self {
                    $(Analysis::$variant(v) => <$ty as SensitivityMethod>::plot(v, path, value_label),)+
                }
            }
        }
    };
}

methods! {
    /// One-at-a-time sweeps around a nominal point.
    Oat = "oat" => oat::Oat,
    /// Morris elementary effects (screening).
    Morris = "morris" => morris::Morris,
    /// Sobol first-order and total indices from a Saltelli design.
    Sobol = "sobol" => sobol::Sobol,
    /// Borgonovo's δ from given data (a random design or another plan's random sample).
    Delta = "delta" => delta::Delta,
}

quadform_model::named_str!(Method);

impl Method {
    /// The method of the built-in job when none is named: Morris screening.
    pub const DEFAULT: Method = Method::Morris;
}

impl Analysis {
    /// True when no output was analysed (never for an analysis made from a plan).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn method_names_are_the_serde_names_and_parse_back() {
        for c in Method::CHOICES {
            assert_eq!(
                serde_json::to_value(c.value).ok(),
                Some(Value::String(c.name.into()))
            );
            assert_eq!(c.name.parse::<Method>().ok(), Some(c.value));
            assert_eq!(c.value.to_string(), c.name);
            assert!(!c.help.is_empty());
        }
        let err = "sobel".parse::<Method>().unwrap_err().to_string();
        assert!(err.contains("oat, morris, sobol"), "{err}");
    }
}
