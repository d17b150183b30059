//! What a job evaluates at each design row: a built-in test function or the formation model.

use quadform_model::{ConfigError, Named};
use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::factor::Factor;
use crate::functions::TestFunction;
use crate::model::target::ModelTarget;

/// What a job evaluates at each design row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Target {
    /// A built-in test function: `[target] function = "ishigami"`.
    Function(TestFunction),
    /// The quadcopter formation: `[target.model]`, evaluated by
    /// [`crate::model::ModelEvaluator`].
    Model(ModelTarget),
}

impl Target {
    /// The factors and outputs of a job for this target, checked against it: a built-in
    /// function takes its own factors and output when the job lists none, and exactly as many.
    pub fn space(
        &self,
        factors: &[Factor],
        outputs: &[String],
    ) -> Result<(Vec<Factor>, Vec<String>)> {
        match self {
            Target::Function(tf) => {
                let factors = if factors.is_empty() {
                    tf.factors()
                } else {
                    factors.to_vec()
                };
                if factors.len() != tf.dimension() {
                    return Err(ConfigError::new(
                        "factors",
                        format!("{} factors", factors.len()),
                        format!("function `{}` takes {}", tf.name(), tf.dimension()),
                    )
                    .into());
                }
                let outputs = if outputs.is_empty() {
                    tf.outputs()
                } else {
                    outputs.to_vec()
                };
                if outputs.len() != 1 {
                    return Err(ConfigError::new(
                        "outputs",
                        format!("{outputs:?}"),
                        format!("function `{}` has one output", tf.name()),
                    )
                    .into());
                }
                Ok((factors, outputs))
            }
            Target::Model(model) => {
                let outputs = if outputs.is_empty() {
                    model.default_outputs()
                } else {
                    outputs.to_vec()
                };
                model.check(factors, &outputs)?;
                Ok((factors.to_vec(), outputs))
            }
        }
    }

    /// The quantity and unit every output shares, for plot axes: the model's outputs are all
    /// formation RMSEs (m); a function's output has none.
    pub fn value_label(&self) -> Option<&'static str> {
        match self {
            Target::Function(_) => None,
            Target::Model(_) => Some("formation RMSE (m)"),
        }
    }
}
