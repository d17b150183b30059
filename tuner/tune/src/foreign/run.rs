//! A whole foreign-FMU tuning run: the output directory's lock, the resume rules of the
//! QuadFormation jobs (a finished job is refused, an unfinished one needs `--resume`, a search
//! finished but unreported is reported from its record), the search, then `report.md`,
//! `tuned.toml`, `convergence.png` and, last, `report.json`, each written whole.
//!
//! No tuned FMU is written: the tuner does not repackage an FMU it did not build (a request
//! for one is refused before any work); `tuned.toml` holds the tuned values by FMU variable
//! name, the form a case's start values take.

use std::fmt::Write as _;
use std::path::Path;

use quadform_output::{DirLock, LockError};
use serde_json::{json, Value};

use super::job::ForeignJob;
use super::model::ForeignFmu;
use super::{assess, assess_validation, foreign_job_hash, natural, start_point, Assessment};
use crate::book::PointCost;
use crate::checkpoint::{self, JobFiles, ResumePolicy, SearchStatus};
use crate::error::{Refusal, TuneError};
use crate::identity::crate_versions;
use crate::phases::Phase;
use crate::report::{best_so_far, convergence_png};
use crate::run::{Notice, TuneRequest};
use crate::search::{optimize, Outcome, Search, SearchPlan};
use quadform_model::Named;

const REPORT_JSON: &str = "report.json";
/// The rest of the report, written before `report.json`.
const REPORT_FILES: [&str; 3] = ["report.md", "tuned.toml", "convergence.png"];
/// A searched variable this close to a bound (share of its range) is flagged in the report.
const NEAR_BOUND: f64 = 0.01;

/// What a foreign-FMU tuning run did.
#[derive(Debug, Clone, PartialEq)]
pub struct ForeignSummary {
    pub job_hash: String,
    pub status: SearchStatus,
    pub evaluations: u64,
    /// Wall time from the request's start to the reports, s.
    pub wall_time: f64,
    /// The start point and the result on every case.
    pub start: Assessment,
    pub best: Assessment,
    /// The start point and the result on the held-out validation cases (`None`: none).
    pub validation: Option<(Assessment, Assessment)>,
    /// The searched variables' names (the order of `best.params`).
    pub names: Vec<String>,
    /// `report.json` as written.
    pub report_json: String,
}

fn write(path: &Path, text: &str) -> Result<(), TuneError> {
    quadform_output::write(path, text).map_err(|e| TuneError::io(path, e))
}

/// Whether `out` holds the whole report of job `hash`.
fn reported(out: &Path, hash: &str) -> bool {
    let json = std::fs::read(out.join(REPORT_JSON))
        .ok()
        .and_then(|b| serde_json::from_slice::<Value>(&b).ok());
    json.is_some_and(|v| v["job_hash"] == hash)
        && REPORT_FILES.iter().all(|f| out.join(f).is_file())
}

/// Runs (or resumes) the foreign-FMU job `job` as `request` says (its `pick` is ignored: one
/// objective) and writes the reports.
pub fn tune_foreign(job: &ForeignJob, request: &TuneRequest) -> Result<ForeignSummary, TuneError> {
    if let Some(p) = &request.write_fmu {
        return Err(TuneError::Fmu {
            path: p.clone(),
            message: "a job with an [fmu] table tunes a foreign FMU, which the tuner does not \
                      repackage; the tuned values are in tuned.toml (set them as the FMU's \
                      start values)"
                .into(),
        });
    }
    let out = &request.options.dir;
    std::fs::create_dir_all(out).map_err(|e| TuneError::io(out, e))?;
    let _lock = DirLock::acquire(out).map_err(|e| match e {
        LockError::Busy(dir) => TuneError::from(Refusal::InUse { dir }),
        LockError::Io(dir, e) => TuneError::io(&dir, format!("cannot lock: {e}")),
    })?;
    let hash = foreign_job_hash(job);
    let done = reported(out, &hash);
    let mut options = request.options.clone();
    options.reopen_finished |= !done;
    let policy = ResumePolicy {
        resume: options.resume,
        fresh: options.fresh,
        reopen_finished: options.reopen_finished,
    };
    match checkpoint::survey::<Phase>(&JobFiles::new(out, &hash), out, &hash, policy) {
        Err(TuneError::Refused(r)) => return Err(r.unless_reported(done).into()),
        Err(e) => return Err(e),
        Ok(None) if options.resume && !options.fresh => {
            (request.notify)(&Notice::NothingToResume {
                job: hash.clone(),
                dir: out.clone(),
            })
        }
        Ok(_) => {}
    }
    let fmu = ForeignFmu::bind(job)?;
    let eval = |u: &[f64]| {
        let a = assess(job, &fmu, &natural(job, u));
        let mut detail = serde_json::Map::new();
        let params: serde_json::Map<String, Value> = job
            .params
            .iter()
            .zip(&a.params)
            .map(|(p, v)| (p.name.clone(), json!(v)))
            .collect();
        detail.insert("params".into(), Value::Object(params));
        let cases: serde_json::Map<String, Value> = a
            .cases
            .iter()
            .map(|c| (c.case.clone(), json!(c.cost)))
            .collect();
        detail.insert("cases".into(), Value::Object(cases));
        detail.insert("failures".into(), a.failures.into());
        PointCost {
            cost: a.cost,
            detail,
        }
    };
    let start = start_point(job, &fmu);
    let search = Search {
        dim: job.params.len(),
        start: start.clone(),
        eval: &eval,
        penalty: job.penalty,
    };
    let plan = SearchPlan {
        solver: job.solver.clone(),
        max_evals: job.max_evals,
        seed: job.seed,
        job_hash: hash.clone(),
    };
    let outcome = optimize(&search, &plan, &options)?;
    let before = assess(job, &fmu, &natural(job, &start));
    let best = assess(job, &fmu, &natural(job, &outcome.best_u));
    let validation = assess_validation(job, &fmu, &before.params).zip(assess_validation(
        job,
        &fmu,
        &best.params,
    ));
    let wall_time = request.began.elapsed().as_secs_f64();
    let r = ForeignReport {
        job,
        fmu: &fmu,
        hash: &hash,
        outcome: &outcome,
        before: &before,
        best: &best,
        validation: validation.as_ref(),
        request,
        wall_time,
    };
    let text = serde_json::to_string_pretty(&r.json())
        .map_err(|e| TuneError::Runtime(format!("{REPORT_JSON}: {e}")))?;
    let json_path = out.join(REPORT_JSON);
    match std::fs::remove_file(&json_path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(TuneError::io(&json_path, e))
        }
        _ => {}
    }
    let [md, toml, png] = REPORT_FILES.map(|f| out.join(f));
    write(&md, &r.markdown())?;
    write(&toml, &r.tuned_toml())?;
    let title = format!(
        "quadform tune {} ({} evaluations)",
        hash, outcome.evaluations
    );
    convergence_png(&png, &outcome, &title).map_err(|e| TuneError::io(&png, e))?;
    write(&json_path, &text)?;
    Ok(ForeignSummary {
        job_hash: hash,
        status: outcome.status,
        evaluations: outcome.evaluations,
        wall_time,
        start: before,
        best,
        validation,
        names: job.params.iter().map(|p| p.name.clone()).collect(),
        report_json: text,
    })
}

/// What the reports of a foreign-FMU run are made of.
struct ForeignReport<'a> {
    job: &'a ForeignJob,
    fmu: &'a ForeignFmu,
    hash: &'a str,
    outcome: &'a Outcome,
    before: &'a Assessment,
    best: &'a Assessment,
    validation: Option<&'a (Assessment, Assessment)>,
    request: &'a TuneRequest,
    wall_time: f64,
}

impl ForeignReport<'_> {
    /// The searched variables within [`NEAR_BOUND`] of a bound at the result: (name, bound).
    fn at_bounds(&self) -> Vec<(String, &'static str)> {
        self.job
            .params
            .iter()
            .zip(&self.best.params)
            .filter_map(|(p, &x)| {
                let span = p.bounds[1] - p.bounds[0];
                if x - p.bounds[0] <= NEAR_BOUND * span {
                    Some((p.name.clone(), "lower"))
                } else if p.bounds[1] - x <= NEAR_BOUND * span {
                    Some((p.name.clone(), "upper"))
                } else {
                    None
                }
            })
            .collect()
    }

    fn side(&self, a: &Assessment) -> Value {
        let cases: serde_json::Map<String, Value> = a
            .cases
            .iter()
            .map(|c| {
                let figures: serde_json::Map<String, Value> = self
                    .job
                    .figures
                    .iter()
                    .zip(&c.figures)
                    .map(|(g, v)| (g.name.clone(), json!(v)))
                    .collect();
                let mut e = json!({"cost": c.cost, "figures": figures});
                if let Some(err) = &c.error {
                    e["error"] = json!(err);
                }
                (c.case.clone(), e)
            })
            .collect();
        let params: serde_json::Map<String, Value> = self
            .job
            .params
            .iter()
            .zip(&a.params)
            .map(|(p, v)| (p.name.clone(), json!(v)))
            .collect();
        json!({"params": params, "cost": a.cost, "failures": a.failures, "cases": cases})
    }

    fn json(&self) -> Value {
        let o = self.outcome;
        let (model, guid) = self.fmu.identity();
        let search: serde_json::Map<String, Value> = self
            .job
            .params
            .iter()
            .enumerate()
            .map(|(i, p)| {
                (
                    p.name.clone(),
                    json!({
                        "best": self.best.params[i],
                        "start": self.before.params[i],
                        "lower": p.bounds[0],
                        "upper": p.bounds[1],
                    }),
                )
            })
            .collect();
        let best = best_so_far(&o.costs);
        let history: Vec<Value> = best
            .iter()
            .enumerate()
            .filter(|(i, b)| *i == 0 || **b < best[i - 1])
            .map(|(i, b)| json!([i, b]))
            .collect();
        let versions: serde_json::Map<String, Value> = crate_versions()
            .into_iter()
            .map(|(k, v)| (k, json!(v)))
            .collect();
        let session_evals = o.evaluations - o.resumed_at.unwrap_or(0);
        let at_bounds: Vec<Value> = self
            .at_bounds()
            .into_iter()
            .map(|(n, b)| json!({"param": n, "bound": b}))
            .collect();
        let mut best_side = self.side(self.best);
        best_side["search"] = Value::Object(search);
        best_side["evaluation"] = json!(o.best_index);
        best_side["search_cost"] = json!(o.best_cost);
        let validation = self
            .validation
            .map(|(b, a)| json!({"start": self.side(b), "best": self.side(a)}));
        json!({
            "job_hash": self.hash,
            "kind": "fmu",
            "status": o.status,
            "fmu": {"path": self.fmu.path(), "model_name": model, "guid": guid},
            "experiment": {"stop_time": self.job.stop_time, "step": self.job.step},
            "figures": self.job.figures,
            "cost": {
                "per_case": "sum of weight · figure",
                "aggregate": self.job.aggregate.name(),
                "penalty": self.job.penalty,
            },
            "cases": self.job.cases,
            "best": best_side,
            "start": self.side(self.before),
            "validation": validation,
            "validation_cases": self.job.validation,
            "at_bounds": at_bounds,
            "evaluations": o.evaluations,
            "evaluations_swarm": o.swarm_evaluations,
            "evaluations_polish": o.evaluations - o.swarm_evaluations,
            "resumed_at": o.resumed_at,
            "history": history,
            "seed": self.job.seed,
            "solver": self.job.solver,
            "max_evals": self.job.max_evals,
            "job": self.job.to_toml(),
            "versions": versions,
            "threads": self.request.threads,
            "search_time_s": o.elapsed,
            "evaluations_per_second": if o.elapsed > 0.0 { session_evals as f64 / o.elapsed } else { 0.0 },
            "wall_time_s": self.wall_time,
            "command": self.request.command,
            "files": {"trace": o.trace, "checkpoint": o.checkpoint},
        })
    }

    fn markdown(&self) -> String {
        let (model, guid) = self.fmu.identity();
        let o = self.outcome;
        let mut s = String::new();
        let _ = writeln!(s, "# Tuning report: FMU {model} (job {})\n", self.hash);
        let _ = writeln!(
            s,
            "FMU `{}` (GUID {guid}); each case runs 0–{} s with a communication step of {} s. \
             Status: {}; {} evaluations ({} swarm, {} polish); {:.1} s wall time, {} threads.\n",
            self.fmu.path().display(),
            self.job.stop_time,
            self.job.step,
            match o.status {
                SearchStatus::Finished => "finished",
                SearchStatus::Stopped => "stopped by the time limit (--resume continues)",
                SearchStatus::Running => "running",
            },
            o.evaluations,
            o.swarm_evaluations,
            o.evaluations - o.swarm_evaluations,
            self.wall_time,
            self.request.threads
        );
        let _ = writeln!(s, "Reproduce with: `{}`\n", self.request.command);
        let _ = writeln!(s, "## Cost\n");
        let _ = writeln!(
            s,
            "Per case Σ weight · figure; over the cases, the {}. A failed run costs {:e}.\n",
            self.job.aggregate.name(),
            self.job.penalty
        );
        let _ = writeln!(s, "| figure | of | variable | weight |\n|---|---|---|---|");
        for g in &self.job.figures {
            let _ = writeln!(
                s,
                "| {} | {} | `{}` | {} |",
                g.name,
                g.of.name(),
                g.variable,
                g.weight
            );
        }
        let _ = writeln!(s, "\n## Parameters\n");
        let _ = writeln!(
            s,
            "| variable | lower | upper | start | tuned |\n|---|---|---|---|---|"
        );
        for (i, p) in self.job.params.iter().enumerate() {
            let _ = writeln!(
                s,
                "| `{}` | {} | {} | {:.6} | {:.6} |",
                p.name, p.bounds[0], p.bounds[1], self.before.params[i], self.best.params[i]
            );
        }
        let near = self.at_bounds();
        if !near.is_empty() {
            let list: Vec<String> = near.iter().map(|(n, b)| format!("`{n}` ({b})")).collect();
            let _ = writeln!(
                s,
                "\nWithin 1 % of a search bound: {} — widen the bound or state why it is \
                 physical.",
                list.join(", ")
            );
        }
        let _ = writeln!(s, "\n## Cases\n");
        self.cases_table(&mut s, self.before, self.best);
        if let Some((b, a)) = self.validation {
            let _ = writeln!(
                s,
                "\n## Validation (held-out cases, never seen by the search)\n"
            );
            self.cases_table(&mut s, b, a);
        }
        s
    }

    /// The cases of `before` and `after`, their figures and the cost over them.
    fn cases_table(&self, s: &mut String, before: &Assessment, after: &Assessment) {
        let mut head = "| case | start cost | tuned cost |".to_string();
        let mut rule = "|---|---|---|".to_string();
        for g in &self.job.figures {
            let _ = write!(head, " {} (start → tuned) |", g.name);
            rule.push_str("---|");
        }
        let _ = writeln!(s, "{head}\n{rule}");
        for (b, a) in before.cases.iter().zip(&after.cases) {
            let _ = write!(s, "| {} | {:.6} | {:.6} |", a.case, b.cost, a.cost);
            for i in 0..self.job.figures.len() {
                let f = |c: &super::CaseOutcome| {
                    c.figures
                        .get(i)
                        .map_or("failed".into(), |v| format!("{v:.6}"))
                };
                let _ = write!(s, " {} → {} |", f(b), f(a));
            }
            let _ = writeln!(s);
        }
        let _ = writeln!(
            s,
            "\nCost over the cases: {:.6} → {:.6}.",
            before.cost, after.cost
        );
    }

    /// The tuned values by FMU variable name.
    fn tuned_toml(&self) -> String {
        let (model, _) = self.fmu.identity();
        let mut s = format!(
            "# Tuned values of {model} ({}), job {}: the FMU's start values to set.\n",
            self.fmu.path().display(),
            self.hash
        );
        let t: toml::Table = self
            .job
            .params
            .iter()
            .zip(&self.best.params)
            .map(|(p, &v)| (p.name.clone(), toml::Value::Float(v)))
            .collect();
        s.push_str(&toml::to_string(&t).unwrap_or_default());
        s
    }
}
