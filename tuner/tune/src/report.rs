//! What a finished (or time-stopped) tuning job leaves behind: `report.json`, `report.md`,
//! `convergence.png` and `tuned.toml` (the best parameters as a patch over `paper`).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use quadform_model::{Named, Scenario};
use quadform_plot::PlotError;
use serde_json::{json, Value};

use crate::checkpoint::SearchStatus;
use crate::identity::crate_versions;
use crate::job::{Job, RunSet};
use crate::objective::{normalised_cost, Evaluation, ScenarioSummary, SimObjective};
use crate::search::Outcome;
use crate::space::Space;

/// A candidate measured on a run set.
#[derive(Debug, Clone)]
pub struct Assessment {
    pub summaries: Vec<ScenarioSummary>,
    pub eval: Evaluation,
}

/// The baseline PID, the untuned start (`paper`) and the tuned result on one run set.
#[derive(Debug, Clone)]
pub struct Comparison {
    pub set: RunSet,
    pub pid: Assessment,
    pub before: Assessment,
    pub after: Assessment,
}

impl Assessment {
    /// `candidate` measured by `obj`.
    pub fn of(obj: &SimObjective, candidate: &Scenario) -> Assessment {
        let (summaries, eval) = obj.assess(candidate);
        Assessment { summaries, eval }
    }
}

impl Comparison {
    /// The baseline PID (already run by the objective), `before` and `after` on `obj`'s runs.
    pub fn of(obj: &SimObjective, before: &Scenario, after: &Scenario) -> Comparison {
        let mut eval = normalised_cost(
            &obj.baseline_summary,
            &obj.baseline,
            obj.aggregation,
            obj.penalty,
        );
        eval.constraints = obj.baseline_constraints.clone();
        let pid = Assessment {
            summaries: obj.baseline_summary.clone(),
            eval,
        };
        Comparison {
            set: obj.set.clone(),
            pid,
            before: Assessment::of(obj, before),
            after: Assessment::of(obj, after),
        }
    }
}

/// Everything the reports are written from.
pub struct Report<'a> {
    pub job: &'a Job,
    pub job_hash: &'a str,
    pub space: &'a Space,
    /// The search base (paper preset + job base, job controller).
    pub base: &'a Scenario,
    pub outcome: &'a Outcome,
    pub training: Comparison,
    pub validation: Comparison,
    /// The command line that produced it.
    pub command: String,
    pub threads: usize,
    /// Wall time of the whole command (baselines, search, validation), s.
    pub wall_time: f64,
    /// With `[uncertainty]`: the start and the result on the sampled plants.
    pub robust: Option<crate::uncertainty::RobustReport>,
    /// With `objectives`: the front the result was picked from.
    pub front: Option<crate::front::Front>,
}

fn scen_map(a: &Assessment) -> Value {
    let mut m = serde_json::Map::new();
    for (s, (_, c)) in a.summaries.iter().zip(&a.eval.scenarios) {
        m.insert(
            s.scenario.name().into(),
            json!({"x": s.rmse.x, "y": s.rmse.y, "z": s.rmse.z, "cost": c, "failures": s.failures}),
        );
    }
    Value::Object(m)
}

fn side(c: &Comparison) -> Value {
    json!({
        "scenarios": c.set.scenarios.iter().map(|k| k.name()).collect::<Vec<_>>(),
        "seeds": c.set.seeds,
        "duration": c.set.duration,
        "cost": {"pid": c.pid.eval.cost, "before": c.before.eval.cost, "after": c.after.eval.cost},
        "pid": scen_map(&c.pid),
        "before": scen_map(&c.before),
        "after": scen_map(&c.after),
    })
}

/// Best-so-far cost after each evaluation.
pub fn best_so_far(costs: &[f64]) -> Vec<f64> {
    let mut best = f64::INFINITY;
    costs
        .iter()
        .map(|&c| {
            best = best.min(c);
            best
        })
        .collect()
}

fn toml_to_json(v: &toml::Value) -> Value {
    match v {
        toml::Value::Float(f) => json!(f),
        toml::Value::Integer(i) => json!(i),
        toml::Value::String(s) => json!(s),
        toml::Value::Boolean(b) => json!(b),
        toml::Value::Array(a) => Value::Array(a.iter().map(toml_to_json).collect()),
        other => json!(other.to_string()),
    }
}

impl Report<'_> {
    fn best_values(&self) -> BTreeMap<String, toml::Value> {
        self.space.scenario_values(self.base, &self.outcome.best_u)
    }

    /// `report.json`.
    pub fn json(&self) -> Value {
        let o = self.outcome;
        let params: serde_json::Map<String, Value> = self
            .best_values()
            .iter()
            .map(|(k, v)| (k.clone(), toml_to_json(v)))
            .collect();
        let before: serde_json::Map<String, Value> = self
            .space
            .scenario_keys()
            .iter()
            .filter_map(|k| self.base.get(k).map(|v| (k.clone(), toml_to_json(&v))))
            .collect();
        let search: serde_json::Map<String, Value> = self
            .space
            .dims()
            .iter()
            .zip(self.space.natural(&o.best_u))
            .map(|(d, v)| {
                (
                    d.name.clone(),
                    json!({"best": v, "start": d.start, "lower": d.lo, "upper": d.hi}),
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
        let mut report = json!({
            "job_hash": self.job_hash,
            "status": o.status,
            "controller": self.job.controller.name(),
            "best": {
                "params": params,
                "search": search,
                "cost": o.best_cost,
                "evaluation": o.best_index,
                "near_bounds": self.space.near_bounds(&o.best_u),
            },
            "baseline": {
                "preset": self.job.preset.name(),
                "params": before,
                "cost": self.training.before.eval.cost,
            },
            "normalised_by": {"preset": self.job.preset.name(), "controller": "pid"},
            "training": side(&self.training),
            "validation": side(&self.validation),
            "evaluations": o.evaluations,
            "evaluations_swarm": o.swarm_evaluations,
            "evaluations_polish": o.evaluations - o.swarm_evaluations,
            "resumed_at": o.resumed_at,
            "history": history,
            "seed": self.job.seed,
            "cost": self.job.cost,
            "solver": self.job.solver,
            "max_evals": self.job.max_evals,
            "job": self.job.to_toml(),
            "versions": versions,
            "threads": self.threads,
            "search_time_s": o.elapsed,
            "evaluations_per_second": if o.elapsed > 0.0 { session_evals as f64 / o.elapsed } else { 0.0 },
            "wall_time_s": self.wall_time,
            "command": self.command,
            "files": {"trace": o.trace, "checkpoint": o.checkpoint},
        });
        if let Some(r) = &self.robust {
            report["robustness"] = json!(r);
        }
        if let Some(f) = &self.front {
            report["pareto"] = json!({
                "objectives": f.objectives,
                "front_size": f.front.len(),
                "population": f.population.len(),
                "generations": f.generations,
                "pick": f.pick,
                "picked": f.population[f.picked],
                "file": "pareto.json",
            });
        }
        if !self.job.constraints.is_empty() {
            // With constraints, `best.cost` is the merit the search ranked by (design §11).
            report["best"]["objective"] = json!(self.training.after.eval.cost);
            report["best"]["violation"] = json!(self.training.after.eval.violation());
            report["constraints"] = self.constraints_json();
        }
        report
    }

    /// Whether the tuned point meets every constraint on the training and on the validation
    /// runs: on the nominal plant and, with `[uncertainty]`, on every sampled plant of the set.
    pub fn feasibility(&self) -> (bool, bool) {
        let samples = |side: fn(&crate::uncertainty::RobustReport) -> bool| {
            self.robust.as_ref().is_none_or(side)
        };
        (
            self.training.after.eval.feasible() && samples(|r| r.training.after.feasible),
            self.validation.after.eval.feasible() && samples(|r| r.validation.after.feasible),
        )
    }

    /// The constraints section of `report.json`: every constraint's check for the PID, the
    /// start and the result on both run sets (nominal plant), and whether the result is
    /// feasible (there and on the sampled plants).
    fn constraints_json(&self) -> Value {
        let side = |c: &Comparison| {
            json!({
                "pid": c.pid.eval.constraints,
                "before": c.before.eval.constraints,
                "after": c.after.eval.constraints,
                "feasible": c.after.eval.feasible(),
            })
        };
        let (t, v) = self.feasibility();
        json!({
            "job": self.job.constraints,
            "training": side(&self.training),
            "validation": side(&self.validation),
            "feasible": t && v,
            "feasible_in_training_only": t && !v,
        })
    }

    /// The constraints section of `report.md`.
    fn constraints_markdown(&self, s: &mut String) {
        let (t, v) = self.feasibility();
        let verdict = match (t, v) {
            (true, true) => "The tuned point meets every constraint on the training and the held-out validation runs.",
            (true, false) => "**The tuned point is feasible in training but not in validation**: it violates a constraint on the held-out runs.",
            (false, _) => "**No feasible point was found**: the tuned point is the one of least total violation (exit status 3).",
        };
        let _ = writeln!(s, "\n## Constraints\n\n{verdict}\n");
        let _ = writeln!(s, "Value: the figure aggregated over the runs; margin: how far inside the bound (negative = violated).\n");
        let _ = writeln!(
            s,
            "| runs | constraint | PID | {} (before) | tuned (after) | margin (after) | holds |",
            self.job.preset.name()
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|");
        let value = |c: &crate::constraint::ConstraintCheck| match c.value {
            Some(v) => format!("{v:.4}"),
            None => format!("undefined on {} of {} runs", c.undefined, c.runs),
        };
        for (name, c) in [
            ("training", &self.training),
            ("validation", &self.validation),
        ] {
            let e = (
                &c.pid.eval.constraints,
                &c.before.eval.constraints,
                &c.after.eval.constraints,
            );
            for ((p, b), a) in e.0.iter().zip(e.1).zip(e.2) {
                let _ = writeln!(
                    s,
                    "| {name} | `{}` | {} | {} | {} | {} | {} |",
                    a.constraint,
                    value(p),
                    value(b),
                    value(a),
                    a.margin.map_or("-".into(), |m| format!("{m:+.4}")),
                    if a.holds() { "yes" } else { "**no**" }
                );
            }
        }
    }

    /// `tuned.toml`: the job's base patch and the best parameters, as a patch over `paper`.
    pub fn tuned_toml(&self) -> String {
        let mut root = self.job.base.clone();
        // `paper` runs fuzzy; a tuned PID must say so to run as tuned.
        if self.job.controller != Scenario::default().controller {
            root.insert(
                "controller".into(),
                toml::Value::String(self.job.controller.name().into()),
            );
        }
        for (key, value) in self.best_values() {
            let parts: Vec<&str> = key.split('.').collect();
            let mut t = &mut root;
            for p in &parts[..parts.len() - 1] {
                let entry = t
                    .entry(p.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                if !entry.is_table() {
                    *entry = toml::Value::Table(toml::Table::new());
                }
                t = match entry.as_table_mut() {
                    Some(t) => t,
                    None => unreachable!("just made a table"),
                };
            }
            t.insert(parts[parts.len() - 1].to_string(), value);
        }
        let o = self.outcome;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# The `tuned` preset (design §13): the tuner's result for the {} controller,",
            self.job.controller.name()
        );
        let preset = self.job.preset.name();
        let _ = writeln!(
            s,
            "# a patch over the `{preset}` preset: run it with `quadform simulate --preset {preset} --config <this file>`."
        );
        let _ = writeln!(s, "# Reproduce it with:");
        let _ = writeln!(s, "#   {}", self.command);
        let _ = writeln!(
            s,
            "# job {}, {} evaluations, seed {}; cost (mean over scenarios of the RMSE normalised by the `{preset}` preset's PID):",
            self.job_hash, o.evaluations, self.job.seed
        );
        let _ = writeln!(
            s,
            "#   training   {:.4} -> {:.4} (seeds {}, {} s)",
            self.training.before.eval.cost,
            self.training.after.eval.cost,
            seeds_text(&self.training.set.seeds),
            self.training.set.duration
        );
        let _ = writeln!(
            s,
            "#   validation {:.4} -> {:.4} (held-out seeds {}, {} s)",
            self.validation.before.eval.cost,
            self.validation.after.eval.cost,
            seeds_text(&self.validation.set.seeds),
            self.validation.set.duration
        );
        s.push('\n');
        s.push_str(&toml::to_string(&root).unwrap_or_default());
        s
    }

    /// `report.md`.
    pub fn markdown(&self) -> String {
        let o = self.outcome;
        let j = self.job;
        let mut s = String::new();
        let _ = writeln!(s, "# quadform tune: job {}\n", self.job_hash);
        let status = match o.status {
            SearchStatus::Finished => "finished",
            SearchStatus::Stopped => "stopped by the time limit (`--resume` continues it)",
            SearchStatus::Running => "running",
        };
        let agg = j.cost.aggregate.name();
        let _ = writeln!(
            s,
            "Status: {status}. Controller `{}`; cost `{}`, the {agg} over scenarios of each scenario's mean \
             over seeds divided by the `{}`-preset PID's; seed {}.\n",
            j.controller.name(),
            j.cost.metric.name(),
            j.preset.name(),
            j.seed
        );
        let session = o.evaluations - o.resumed_at.unwrap_or(0);
        let _ =
            writeln!(
            s,
            "Evaluations: {} of {} ({} swarm, {} polish), best at evaluation {}{}. Search {:.1} s \
             ({:.2} evaluations/s on {} threads); whole command {:.1} s.\n",
            o.evaluations,
            j.max_evals,
            o.swarm_evaluations,
            o.evaluations - o.swarm_evaluations,
            o.best_index,
            o.resumed_at.map_or(String::new(), |r| format!(", resumed at {r}")),
            o.elapsed,
            if o.elapsed > 0.0 { session as f64 / o.elapsed } else { 0.0 },
            self.threads,
            self.wall_time
        );
        let _ = writeln!(s, "Reproduce: `{}`\n", self.command);
        let _ = writeln!(
            s,
            "## Cost (normalised by the `{}` preset's PID; lower is better)\n",
            j.preset.name()
        );
        let _ = writeln!(
            s,
            "| runs | PID | {} (before) | tuned (after) | change |",
            j.preset.name()
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for (name, c) in [
            ("training", &self.training),
            ("validation (held out)", &self.validation),
        ] {
            let b = c.before.eval.cost;
            let a = c.after.eval.cost;
            let _ = writeln!(
                s,
                "| {name}: seeds {}, {} s | {:.4} | {:.4} | {:.4} | {:+.1} % |",
                seeds_text(&c.set.seeds),
                c.set.duration,
                c.pid.eval.cost,
                b,
                a,
                100.0 * (a - b) / b
            );
        }
        for (name, c) in [
            ("training", &self.training),
            ("validation", &self.validation),
        ] {
            let _ = writeln!(
                s,
                "\n## Formation RMSE (m), {name} seeds {}, {} s (mean over seeds)\n",
                seeds_text(&c.set.seeds),
                c.set.duration
            );
            let p = self.job.preset.name();
            let _ = writeln!(s, "| scenario | PID x | PID y | PID z | {p} x | {p} y | {p} z | tuned x | tuned y | tuned z |");
            let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
            for ((p, b), a) in c
                .pid
                .summaries
                .iter()
                .zip(&c.before.summaries)
                .zip(&c.after.summaries)
            {
                let fail = if a.failures + b.failures > 0 {
                    format!(" ({} / {} failed runs)", b.failures, a.failures)
                } else {
                    String::new()
                };
                let _ = writeln!(
                    s,
                    "| {}{fail} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} |",
                    p.scenario.name(),
                    p.rmse.x,
                    p.rmse.y,
                    p.rmse.z,
                    b.rmse.x,
                    b.rmse.y,
                    b.rmse.z,
                    a.rmse.x,
                    a.rmse.y,
                    a.rmse.z
                );
            }
        }
        if let Some(r) = &self.robust {
            r.markdown(&mut s);
        }
        if let Some(f) = &self.front {
            front_markdown(f, &mut s);
        }
        if !j.constraints.is_empty() {
            self.constraints_markdown(&mut s);
        }
        let _ = writeln!(s, "\n## Parameters\n");
        let _ = writeln!(s, "| key | {} | tuned |", self.job.preset.name());
        let _ = writeln!(s, "|---|---|---|");
        let best = self.best_values();
        for key in self.space.scenario_keys() {
            let before = self.base.get(&key).map_or("-".into(), |v| show(&v));
            let after = best.get(&key).map_or("-".into(), show);
            let _ = writeln!(s, "| `{key}` | {before} | {after} |");
        }
        let _ = writeln!(s, "\n## Search space (reparameterised, design §11)\n");
        let _ = writeln!(s, "| dimension | lower | upper | start | best |");
        let _ = writeln!(s, "|---|---|---|---|---|");
        for (d, v) in self.space.dims().iter().zip(self.space.natural(&o.best_u)) {
            let _ = writeln!(
                s,
                "| `{}` | {} | {} | {:.6} | {:.6} |",
                d.name, d.lo, d.hi, d.start, v
            );
        }
        let near = self.space.near_bounds(&o.best_u);
        let _ = writeln!(
            s,
            "\n## Within 1 % of a bound ({} of {} dimensions; rule cells excluded)\n",
            near.len(),
            self.space.dim()
        );
        if near.is_empty() {
            let _ = writeln!(s, "None: no winner is pressed against its search box.");
        }
        for n in &near {
            let _ = writeln!(
                s,
                "- `{}` = {:.6} at its {} bound (box [{}, {}])",
                n.name, n.value, n.side, n.lower, n.upper
            );
        }
        let _ = writeln!(s, "\n## Versions\n");
        for (k, v) in crate_versions() {
            let _ = writeln!(s, "- {k} {v}");
        }
        let _ = writeln!(
            s,
            "\nFiles: trace `{}`, checkpoint `{}`, convergence plot `convergence.png`, preset patch `tuned.toml`.",
            o.trace.display(),
            o.checkpoint.display()
        );
        s
    }
}

/// The Pareto section of `report.md`: the front sorted by its first objective.
fn front_markdown(f: &crate::front::Front, s: &mut String) {
    let _ = writeln!(
        s,
        "\n## Pareto front ({} feasible non-dominated of {} members, {} generations; picked by {})\n",
        f.front.len(),
        f.population.len(),
        f.generations,
        f.pick
    );
    let head: Vec<String> = f.objectives.iter().map(|o| format!("`{o}`")).collect();
    let _ = writeln!(s, "| | {} |", head.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(head.len()));
    let mut order = f.front.clone();
    order.sort_by(|&a, &b| {
        let key = |i: usize| f.population[i].objectives[0].unwrap_or(f64::INFINITY);
        key(a).total_cmp(&key(b)).then(a.cmp(&b))
    });
    for i in order {
        let cells: Vec<String> = f.population[i]
            .objectives
            .iter()
            .map(|v| v.map_or("-".into(), |x| format!("{x:.6}")))
            .collect();
        let mark = if i == f.picked { "**picked**" } else { "" };
        let _ = writeln!(s, "| {mark} | {} |", cells.join(" | "));
    }
}

fn show(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f:.6}"),
        toml::Value::Array(a) => {
            let parts: Vec<String> = a.iter().map(show).collect();
            format!("[{}]", parts.join(", "))
        }
        other => other.to_string(),
    }
}

/// `1001–1004` for a run of consecutive seeds, else a comma list.
pub fn seeds_text(seeds: &[u64]) -> String {
    let consecutive = seeds.windows(2).all(|w| w[1] == w[0] + 1);
    match (seeds.first(), seeds.last()) {
        (Some(a), Some(b)) if consecutive && seeds.len() > 2 => format!("{a}–{b}"),
        _ => seeds
            .iter()
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// The convergence plot of a search (see [`quadform_plot::convergence`]).
pub fn convergence_png(path: &Path, outcome: &Outcome, title: &str) -> Result<(), PlotError> {
    let best = best_so_far(&outcome.costs);
    quadform_plot::convergence::convergence(
        path,
        &outcome.costs,
        &best,
        outcome.start_cost,
        outcome.swarm_evaluations,
        title,
    )
}
