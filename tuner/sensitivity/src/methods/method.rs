//! The role every sensitivity method fills (design §12): a method is one type holding its
//! resolved design settings, and implements [`SensitivityMethod`] for its job keys, design,
//! analysis and report.

use std::path::Path;

use quadform_plot::PlotError;
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::error::Result;
use crate::factor::Factor;
use crate::stats::Bootstrap;

/// A job key that sizes or tunes a design (design §18). Each method reads some of them; one it
/// does not read is refused when a job sets it ("does not apply to method").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Key {
    /// `samples`: a base sample size.
    Samples,
    /// `trajectories`: a number of trajectories.
    Trajectories,
    /// `levels`: grid levels or points per factor.
    Levels,
    /// `nominal`: a point in factor space, one value per factor.
    Nominal,
    /// `bootstrap`: bootstrap resamples of the confidence half-widths.
    Bootstrap,
    /// `confidence`: the confidence level of the half-widths.
    Confidence,
    /// `second_order`: second-order indices (a larger design).
    SecondOrder,
    /// `convergence`: the analysis at a quarter and half of the design as well.
    Convergence,
}

impl Key {
    /// Every key, in the job's order (the order in which keys that do not apply are reported).
    pub const ALL: [Key; 8] = [
        Key::Samples,
        Key::Trajectories,
        Key::Levels,
        Key::Nominal,
        Key::Bootstrap,
        Key::Confidence,
        Key::SecondOrder,
        Key::Convergence,
    ];

    /// The key as written in a job.
    pub fn name(self) -> &'static str {
        match self {
            Key::Samples => "samples",
            Key::Trajectories => "trajectories",
            Key::Levels => "levels",
            Key::Nominal => "nominal",
            Key::Bootstrap => "bootstrap",
            Key::Confidence => "confidence",
            Key::SecondOrder => "second_order",
            Key::Convergence => "convergence",
        }
    }
}

/// The design keys of a job as written (`None`: not set; defaults are the method's).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Keys<'a> {
    pub samples: Option<usize>,
    pub trajectories: Option<usize>,
    pub levels: Option<usize>,
    pub nominal: Option<&'a [f64]>,
    pub bootstrap: Option<usize>,
    pub confidence: Option<f64>,
    pub second_order: Option<bool>,
    pub convergence: Option<bool>,
}

impl Keys<'_> {
    /// The value of `key` as text for messages, `None` when the job does not set it.
    pub fn text(&self, key: Key) -> Option<String> {
        match key {
            Key::Samples => self.samples.map(|v| v.to_string()),
            Key::Trajectories => self.trajectories.map(|v| v.to_string()),
            Key::Levels => self.levels.map(|v| v.to_string()),
            Key::Nominal => self.nominal.map(|v| format!("{v:?}")),
            Key::Bootstrap => self.bootstrap.map(|v| v.to_string()),
            Key::Confidence => self.confidence.map(|v| v.to_string()),
            Key::SecondOrder => self.second_order.map(|v| v.to_string()),
            Key::Convergence => self.convergence.map(|v| v.to_string()),
        }
    }
}

/// What an analysis reads: the plan's factors, output names, rows, seed and bootstrap
/// settings, and the outputs of every row by column.
#[derive(Debug, Clone, Copy)]
pub struct AnalysisInput<'a> {
    /// The factors, in row order.
    pub factors: &'a [Factor],
    /// Output names, one per column.
    pub outputs: &'a [String],
    /// The design rows (factor values): the plan's, or the sample a given-data method
    /// analyses.
    pub rows: &'a [Vec<f64>],
    /// Rows of the plan (model evaluations), also when `rows` is a sample of them.
    pub evaluations: usize,
    /// `columns[k][i]`: output k of row i, every value finite.
    pub columns: &'a [Vec<f64>],
    /// Seed of the design and of the bootstrap streams.
    pub seed: u64,
    /// Bootstrap settings of the confidence half-widths.
    pub bootstrap: Bootstrap,
    /// Also analyse the first quarter and half of the design (`convergence`; methods that
    /// read the key).
    pub convergence: bool,
}

impl AnalysisInput<'_> {
    /// The factor names, in row order.
    pub fn factor_names(&self) -> Vec<String> {
        self.factors.iter().map(|f| f.name.clone()).collect()
    }
}

/// A sensitivity method: the type is its resolved design settings, stored in the plan after
/// `"method"` (so its serde form is part of plan.json and of the job hash).
pub trait SensitivityMethod:
    Sized + Clone + PartialEq + std::fmt::Debug + Serialize + DeserializeOwned
{
    /// The result for one output; report.json holds one object per output, `"method"` first,
    /// then these fields.
    type Indices: Clone + PartialEq + std::fmt::Debug + Serialize;

    /// One line for help texts.
    const HELP: &'static str;
    /// The design keys the method reads; any other key of [`Key::ALL`] set in a job is refused.
    const KEYS: &'static [Key];
    /// The key a front end's single "design size" setting writes.
    const SIZE: Key;
    /// The design puts levels at both ends (u = 0 and 1) of every factor, so factors must be
    /// bounded (a grid or a sweep); a sampling design needs no bounds.
    const NEEDS_BOUNDS: bool;
    /// The values [`Self::SIZE`] may take, inclusive (before the memory limit of a plan,
    /// [`crate::job::MAX_VALUES`], which may lower the upper end).
    const SIZE_RANGE: (usize, usize);

    /// The settings from a job's keys: defaults filled in and checked (errors name the key).
    /// Only keys of [`Self::KEYS`] are ever set.
    fn from_keys(keys: &Keys, factors: &[Factor]) -> Result<Self>;

    /// The method's settings in the built-in model job, as TOML lines; `point` is the paper
    /// point of the built-in factors (design §12).
    fn builtin_settings(point: &[f64]) -> String;

    /// The value of the design's size key [`Self::SIZE`].
    fn size(&self) -> usize;

    /// Number of design rows for `factors` factors; proportional to [`Self::size`].
    fn row_count(&self, factors: usize) -> usize;

    /// The design rows: factor values, [`Self::row_count`] rows of `factors.len()` values, drawn
    /// from `seed` where the design is random.
    fn rows(&self, factors: &[Factor], seed: u64) -> Vec<Vec<f64>>;

    /// The design in a few words for the report head ("Sobol/Saltelli, N = 64").
    fn describe(&self) -> String;

    /// Analyses every output column; checks that the rows have the design's structure.
    fn analyze(&self, input: &AnalysisInput) -> Result<Vec<Self::Indices>>;

    /// The rows of this design that form a random sample of the inputs (independent points
    /// of their joint distribution), which a given-data method can analyse; `Err` says why
    /// the design has none.
    fn sample_rows(&self, factors: usize) -> std::result::Result<Vec<usize>, String> {
        let _ = factors;
        Err(format!(
            "the rows of a `{}` design are not a random sample",
            self.describe()
        ))
    }

    /// A given-data method: its settings for analysing `rows` rows of another design's
    /// random sample ([`Self::sample_rows`]). `None` (the default): the method needs its own
    /// design.
    fn from_sample(rows: usize) -> Option<Self> {
        let _ = rows;
        None
    }

    /// The Markdown tables of report.md: per output a heading and a table, factors ranked by
    /// importance.
    fn markdown(indices: &[Self::Indices]) -> String;

    /// Draws the method's plot into the PNG `path`. `value_label` names the outputs' common
    /// quantity and unit when they share one (the model's: formation RMSE, m).
    fn plot(
        indices: &[Self::Indices],
        path: &Path,
        value_label: Option<&str>,
    ) -> std::result::Result<(), PlotError>;
}
