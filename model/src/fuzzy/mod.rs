//! The Mamdani fuzzy system of the fuzzy PID (design §3.1): two inputs (e_n, ė_n) on [−2, 2],
//! three outputs (y_p, y_d, y_α) on [−3, 3], the paper's Table 1 rules.
//!
//! - [`terms`]: labels, rule tables, input membership functions (centers, width, overlap, shift).
//! - [`output`]: the output membership functions (movable centers) and their exact centroid.
//! - [`engine`]: [`FuzzySystem`], the allocation-free closed-form evaluator used every control
//!   update.
//! - [`generic`]: [`generic::Mamdani`], any piecewise-linear Mamdani system, evaluated exactly;
//!   the reference the fast path is tested against and the target of the file formats.
//! - [`fis`], [`fll`]: MATLAB `.fis` and FuzzyLite `.fll` export and import.

pub mod engine;
pub mod fis;
pub mod fll;
pub mod generic;
pub mod output;
pub mod terms;
mod text;

use crate::names::{Choice, Named};

/// A file format of fuzzy inference systems.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum FisFormat {
    /// MATLAB Fuzzy Logic Toolbox `.fis`.
    Fis,
    /// FuzzyLite `.fll`.
    Fll,
}

impl Named for FisFormat {
    const WHAT: &'static str = "fuzzy system format";
    const CHOICES: &'static [Choice<Self>] = &[
        Choice {
            value: FisFormat::Fis,
            name: "fis",
            help: "MATLAB Fuzzy Logic Toolbox",
        },
        Choice {
            value: FisFormat::Fll,
            name: "fll",
            help: "FuzzyLite",
        },
    ];
}

crate::named_str!(FisFormat);

pub use engine::{output_centroid, FuzzySystem, OUTPUT_NAMES};
pub use generic::Mamdani;
pub use output::{output_centroid_at, OutputMfs};
pub use terms::{InputMf, RuleSet, RuleTable, Term, Trapezoid, PAPER_RULES};
pub use text::ParseError;
