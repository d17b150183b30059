//! The plan of a job (design §12): its design rows, seed and job hash, stored as JSON
//! (plan.json) so that shards on other machines evaluate the same rows.

use std::io::Write;
use std::path::Path;

use quadform_model::{ConfigError, Named};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Result, SensitivityError};
use crate::factor::Factor;
use crate::job::Job;
use crate::methods::{Design, Method};
use crate::model::ModelEvaluator;
use crate::stats::Bootstrap;
use crate::target::Target;

/// Version of the plan file format; a plan of another version is refused.
pub const PLAN_FORMAT: u32 = 1;

/// A design ready to evaluate: every row is one model evaluation (factor values in factor
/// order). Stored as JSON; `method` and the method's sizes sit at the top level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// Plan file format version ([`PLAN_FORMAT`]).
    pub format: u32,
    /// Method and its sizes (`"method": "sobol", "samples": N`, …).
    #[serde(flatten)]
    pub design: Design,
    /// The factors, in row order.
    pub factors: Vec<Factor>,
    /// Output names, in the order the evaluating closure returns them.
    pub outputs: Vec<String>,
    /// Seed of the design and of the bootstrap.
    pub seed: u64,
    /// Bootstrap settings for the analysis.
    pub bootstrap: Bootstrap,
    /// Analyse the first quarter and half of the design as well (Sobol `convergence`). Like
    /// the bootstrap, an analysis setting: not part of the job hash.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub convergence: bool,
    /// What is evaluated (a built-in function or the model specs).
    pub target: Target,
    /// SHA-256 (hex) of everything that fixes the rows and their outputs (format, design, seed,
    /// factors, outputs, target; not the bootstrap). Shard files carry it to be matched.
    pub job_hash: String,
    /// The design rows: factor values, one vector of length `factors.len()` per evaluation.
    pub rows: Vec<Vec<f64>>,
}

/// Makes the design of a job: the rows to evaluate, with seed and job hash. For the model
/// target the factors are first checked against the scenario and an unbounded distribution on
/// a bounded key is truncated to the key's valid range
/// ([`ModelEvaluator::resolve_factors`]: the plan stores the factors so resolved), and then
/// every row is checked to give a valid scenario ([`crate::model`]; the error names the row
/// and key). A method that needs bounded factors refuses an unbounded one.
pub fn plan(job: &Job) -> Result<Plan> {
    let mut r = job.resolve()?;
    let evaluator = match &r.target {
        Target::Model(m) => Some(ModelEvaluator::new(m, &r.factors, &r.outputs)?),
        Target::Function(_) => None,
    };
    if let Some(ev) = &evaluator {
        let resolved = ev.resolve_factors(&r.factors)?;
        if resolved != r.factors {
            // Settings that derive from the factors (the one-at-a-time nominal point: the
            // medians) follow the truncated distributions.
            r.design = Design::from_keys(r.design.method(), &job.keys(), &resolved)?;
            r.factors = resolved;
        }
    }
    if r.design.needs_bounds() {
        if let Some((i, f)) = r.factors.iter().enumerate().find(|(_, f)| !f.is_bounded()) {
            return Err(ConfigError::new(
                format!("factors[{i}].distribution"),
                f.distribution.name(),
                format!(
                    "factor `{}` is unbounded ({}); method = \"{}\" puts levels at both ends of \
                     every factor: give lo and hi, or use a sampling method (sobol)",
                    f.name,
                    f.describe(),
                    r.design.method().name()
                ),
            )
            .into());
        }
    }
    let rows = r.design.rows(&r.factors, r.seed);
    if let Some(ev) = &evaluator {
        ev.check_rows(&rows)?;
    }
    let job_hash = job_hash(&r.design, r.seed, &r.factors, &r.outputs, &r.target);
    Ok(Plan {
        format: PLAN_FORMAT,
        design: r.design,
        factors: r.factors,
        outputs: r.outputs,
        seed: r.seed,
        bootstrap: r.bootstrap,
        convergence: r.convergence,
        target: r.target,
        job_hash,
        rows,
    })
}

impl Plan {
    /// The method.
    pub fn method(&self) -> Method {
        self.design.method()
    }

    /// Number of evaluations (rows).
    pub fn evaluations(&self) -> usize {
        self.rows.len()
    }

    /// The job hash computed from this plan's settings.
    pub fn compute_hash(&self) -> String {
        job_hash(
            &self.design,
            self.seed,
            &self.factors,
            &self.outputs,
            &self.target,
        )
    }

    /// Checks that the plan is consistent: format, hash, row count and row lengths.
    pub fn check(&self) -> Result<()> {
        if self.format != PLAN_FORMAT {
            return Err(SensitivityError::Plan(format!(
                "format {} (this build reads {PLAN_FORMAT})",
                self.format
            )));
        }
        let hash = self.compute_hash();
        if hash != self.job_hash {
            return Err(SensitivityError::Plan(format!(
                "job_hash {} does not match the plan's settings (which hash to {hash}); the plan was edited",
                self.job_hash
            )));
        }
        let d = self.factors.len();
        let expected = self.design.row_count(d);
        if self.rows.len() != expected {
            return Err(SensitivityError::Plan(format!(
                "{} rows, the design has {expected}",
                self.rows.len()
            )));
        }
        if let Some((i, r)) = self.rows.iter().enumerate().find(|(_, r)| r.len() != d) {
            return Err(SensitivityError::Plan(format!(
                "row {i} has {} values, there are {d} factors",
                r.len()
            )));
        }
        Ok(())
    }

    /// The plan as JSON: settings pretty-printed, then one design row per line (floats in
    /// shortest round-trip form, read back bit-identical).
    pub fn to_json(&self) -> String {
        let mut text = Vec::new();
        // Writing into memory cannot fail.
        let _ = self.write_json(&mut text);
        String::from_utf8(text).unwrap_or_default()
    }

    /// Streams [`Self::to_json`] into `w` row by row, so a large plan is never held as text.
    pub fn write_json(&self, w: &mut dyn Write) -> std::io::Result<()> {
        let head = Plan {
            format: self.format,
            design: self.design.clone(),
            factors: self.factors.clone(),
            outputs: self.outputs.clone(),
            seed: self.seed,
            bootstrap: self.bootstrap,
            convergence: self.convergence,
            target: self.target.clone(),
            job_hash: self.job_hash.clone(),
            rows: Vec::new(),
        };
        let head = serde_json::to_string_pretty(&head).unwrap_or_default();
        let Some(cut) = head.rfind("\"rows\": []") else {
            return w.write_all(head.as_bytes());
        };
        w.write_all(&head.as_bytes()[..cut])?;
        w.write_all(b"\"rows\": [")?;
        for (i, row) in self.rows.iter().enumerate() {
            w.write_all(if i == 0 { b"\n    " } else { b",\n    " })?;
            serde_json::to_writer(&mut *w, row)?;
        }
        w.write_all(if self.rows.is_empty() {
            b"]\n}"
        } else {
            b"\n  ]\n}"
        })
    }

    /// Parses and checks a plan from JSON text.
    pub fn from_json(text: &str) -> Result<Plan> {
        let plan: Plan =
            serde_json::from_str(text).map_err(|e| SensitivityError::Plan(e.to_string()))?;
        plan.check()?;
        Ok(plan)
    }

    /// Writes the plan as JSON, whole or not at all (streamed into a temporary file beside
    /// `path`, renamed into place when complete).
    pub fn save(&self, path: &Path) -> Result<()> {
        quadform_output::write_with(path, |w| {
            self.write_json(w)?;
            w.write_all(b"\n")
        })
        .map_err(|e| SensitivityError::io(path, e))
    }

    /// Reads and checks a plan file.
    pub fn load(path: &Path) -> Result<Plan> {
        let text = std::fs::read_to_string(path).map_err(|e| SensitivityError::io(path, e))?;
        Plan::from_json(&text).map_err(|e| match e {
            SensitivityError::Plan(m) => SensitivityError::format(path, m),
            other => other,
        })
    }
}

/// SHA-256 (hex) of the settings that fix the rows and outputs.
fn job_hash(
    design: &Design,
    seed: u64,
    factors: &[Factor],
    outputs: &[String],
    target: &Target,
) -> String {
    #[derive(Serialize)]
    struct Hashed<'a> {
        format: u32,
        design: &'a Design,
        seed: u64,
        factors: &'a [Factor],
        outputs: &'a [String],
        target: &'a Target,
    }
    let text = serde_json::to_string(&Hashed {
        format: PLAN_FORMAT,
        design,
        seed,
        factors,
        outputs,
        target,
    })
    .unwrap_or_default();
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}
