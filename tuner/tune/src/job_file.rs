//! The tuning job's TOML file (design §18): a job file merged over the built-in defaults
//! ([`DEFAULT_JOB`]), read with serde into a typed file form (unknown keys refused), then
//! checked into one [`Job`]. Every error names the dotted key, the value and what is allowed.
//!
//! Merging: the file's tables merge key by key over the defaults, except `[params]`, which
//! when present replaces the default free set; with `controller = "pid"` and no `[params]`,
//! [`DEFAULT_PID_PARAMS`] is the free set. A value serde rejects is named by its path
//! (`training.seeds[1]`, through `serde_path_to_error`) and shown as written (looked up in the
//! merged table); ranges come from one table, [`crate::job::RANGES`], used both to word type
//! errors and to check values; the wording of errors is `job_wording.rs`'s.

use std::collections::BTreeMap;

use quadform_model::control::{ControllerKind, KiLaw};
use quadform_model::{alias, keypath, ConfigError, Named, Scenario};
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::constraint::{self, Constraint};
use crate::job::{Backend, CostSettings, Job, RunSet, SolverSettings, RANGES};
use crate::job_wording::{check, group_keys, rejected, shown, unknown_group_key};
use crate::space::{CenterMode, Group, GroupSpec, Param};
use crate::structure;
use crate::uncertainty::UncertaintySettings;
use quadform_model::preset::Preset;

/// The built-in job: `quadform tune` alone runs it.
pub const DEFAULT_JOB: &str = include_str!("default_job.toml");

/// The free set used when `controller = "pid"` and the job file has no `[params]` table: the box
/// of the `tuned` preset's PID job (model/presets/jobs/pid.toml), wide enough that its result
/// presses against no upper bound (only `z.ki` sits near its physical lower bound, 0).
pub const DEFAULT_PID_PARAMS: &str = r#"
[params.xy]
kp = [0.2, 8.0]
ki = [0.0, 3.0]
kd = [0.3, 8.0]

[params.z]
kp = [0.3, 30.0]
ki = [0.0, 6.0]
kd = [0.5, 16.0]
"#;

/// Keys the tuner sets per run; a `[base]` patch may not contain them.
const RESERVED_BASE: [&str; 3] = ["seed", "duration", "controller"];

/// The job file after merging, typed but not yet checked (the file's layout, key for key).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JobFile {
    controller: ControllerKind,
    seed: u64,
    max_evals: u64,
    /// s; 0 = none.
    time_limit: f64,
    backend: Backend,
    #[serde(default = "paper", skip_serializing_if = "is_paper")]
    preset: Preset,
    base: Table,
    cost: CostSettings,
    training: RunSet,
    validation: RunSet,
    solver: SolverSettings,
    params: BTreeMap<String, GroupFile>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    constraints: Vec<Constraint>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    objectives: Vec<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    uncertainty: Option<UncertaintySettings>,
}

fn paper() -> Preset {
    Preset::Paper
}

fn is_paper(p: &Preset) -> bool {
    *p == Preset::Paper
}

/// One `[params.<group>]` table as written: every key any controller or Ki law accepts.
#[derive(Debug, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GroupFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    kp_min: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kp_span: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kd_min: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kd_span: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    alpha_max_frac: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    alpha_min_frac: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    alpha_min: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    alpha_span: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    e_max: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    de_max: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kp: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ki: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    kd: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    e_centers: Option<CenterMode>,
    #[serde(skip_serializing_if = "Option::is_none")]
    de_centers: Option<CenterMode>,
    #[serde(skip_serializing_if = "Option::is_none")]
    center_extent: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    center_split: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    out_centers: Option<CenterMode>,
    #[serde(skip_serializing_if = "Option::is_none")]
    out_extent: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    out_split: Option<[f64; 2]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    rules: Option<Vec<String>>,
}

/// The group keys that are not parameter bounds (fuzzy controller only).
pub(crate) const CENTER_KEYS: [&str; 4] =
    ["e_centers", "de_centers", "center_extent", "center_split"];

/// The group keys of the fuzzy system's structure (fuzzy controller only; `crate::structure`).
pub(crate) const STRUCTURE_KEYS: [&str; 4] = ["out_centers", "out_extent", "out_split", "rules"];

impl GroupFile {
    fn bound(&mut self, p: Param) -> &mut Option<[f64; 2]> {
        match p {
            Param::KpMin => &mut self.kp_min,
            Param::KpSpan => &mut self.kp_span,
            Param::KdMin => &mut self.kd_min,
            Param::KdSpan => &mut self.kd_span,
            Param::AlphaMaxFrac => &mut self.alpha_max_frac,
            Param::AlphaMinFrac => &mut self.alpha_min_frac,
            Param::AlphaMin => &mut self.alpha_min,
            Param::AlphaSpan => &mut self.alpha_span,
            Param::EMax => &mut self.e_max,
            Param::DeMax => &mut self.de_max,
            Param::Kp => &mut self.kp,
            Param::Ki => &mut self.ki,
            Param::Kd => &mut self.kd,
        }
    }

    /// The keys this table sets, in alphabetical order.
    fn keys(&mut self) -> Vec<&'static str> {
        let mut keys: Vec<&str> = Param::CHOICES
            .iter()
            .filter(|c| self.bound(c.value).is_some())
            .map(|c| c.name)
            .collect();
        let centers = [
            self.e_centers.is_some(),
            self.de_centers.is_some(),
            self.center_extent.is_some(),
            self.center_split.is_some(),
        ];
        keys.extend(
            CENTER_KEYS
                .iter()
                .zip(centers)
                .filter(|c| c.1)
                .map(|c| *c.0),
        );
        let structure = [
            self.out_centers.is_some(),
            self.out_extent.is_some(),
            self.out_split.is_some(),
            self.rules.is_some(),
        ];
        keys.extend(
            STRUCTURE_KEYS
                .iter()
                .zip(structure)
                .filter(|c| c.1)
                .map(|c| *c.0),
        );
        keys.sort_unstable();
        keys
    }

    /// The file form of `spec` (center settings only for the fuzzy controller).
    fn of(spec: &GroupSpec, controller: ControllerKind) -> GroupFile {
        let mut g = GroupFile::default();
        for &(p, b) in &spec.params {
            *g.bound(p) = Some(b);
        }
        if controller == ControllerKind::Fuzzy {
            g.e_centers = Some(spec.e_centers);
            g.de_centers = Some(spec.de_centers);
            g.center_extent = Some(spec.center_extent);
            g.center_split = Some(spec.center_split);
            if spec.out_centers != CenterMode::Fixed {
                g.out_centers = Some(spec.out_centers);
                g.out_extent = Some(spec.out_extent);
                g.out_split = Some(spec.out_split);
            }
            if !spec.rules.is_empty() {
                g.rules = Some(spec.rules.iter().map(|o| o.name().to_string()).collect());
            }
        }
        g
    }
}

fn builtin(text: &str) -> Table {
    match toml::from_str(text) {
        Ok(t) => t,
        Err(e) => unreachable!("the built-in job tables parse: {e}"),
    }
}

impl Job {
    /// The built-in default job.
    pub fn default_job() -> Job {
        match Job::from_toml_str("") {
            Ok(j) => j,
            Err(e) => unreachable!("the built-in job is valid: {e}"),
        }
    }

    /// Reads a job file's text merged over the defaults.
    pub fn from_toml_str(text: &str) -> Result<Job, ConfigError> {
        let user: Table = toml::from_str(text)
            .map_err(|e| ConfigError::new("job", e.message().trim(), "must be valid TOML"))?;
        Job::from_table(user)
    }

    /// Reads a job table merged over the defaults.
    pub fn from_table(user: Table) -> Result<Job, ConfigError> {
        let mut merged = builtin(DEFAULT_JOB);
        let user_has_params = user.contains_key("params");
        if user_has_params {
            merged.remove("params");
        }
        keypath::merge(&mut merged, user);
        // The pid controller gets its own default free set unless the file names one.
        let controller_is_pid =
            matches!(merged.get("controller"), Some(Value::String(s)) if s == "pid");
        if controller_is_pid && !user_has_params {
            merged.insert(
                "params".into(),
                builtin(DEFAULT_PID_PARAMS)["params"].clone(),
            );
        }
        read(&merged)
    }

    /// Sets the controller and, unless the job file named its own free set (`user_params`),
    /// the controller's default free parameters.
    pub fn with_controller(
        self,
        controller: ControllerKind,
        user_params: bool,
    ) -> Result<Job, ConfigError> {
        if controller == self.controller {
            return Ok(self);
        }
        let mut table = self.to_table();
        table.insert("controller".into(), Value::String(controller.name().into()));
        if !user_params {
            let src = match controller {
                ControllerKind::Pid => DEFAULT_PID_PARAMS,
                ControllerKind::Fuzzy => DEFAULT_JOB,
            };
            table.insert("params".into(), builtin(src)["params"].clone());
        }
        read(&table)
    }

    /// The job as a TOML table in the job-file layout (round-trips through [`Job::from_table`]).
    pub fn to_table(&self) -> Table {
        let file = JobFile {
            controller: self.controller,
            seed: self.seed,
            max_evals: self.max_evals,
            time_limit: self.time_limit.unwrap_or(0.0),
            backend: self.backend.clone(),
            preset: self.preset,
            base: self.base.clone(),
            cost: self.cost.clone(),
            training: self.training.clone(),
            validation: self.validation.clone(),
            solver: self.solver.clone(),
            params: self
                .params
                .iter()
                .map(|g| (g.group.name().into(), GroupFile::of(g, self.controller)))
                .collect(),
            constraints: self.constraints.clone(),
            objectives: self.objectives.clone(),
            uncertainty: self.uncertainty.clone(),
        };
        match Table::try_from(file) {
            Ok(t) => t,
            Err(e) => unreachable!("a job always serialises to TOML: {e}"),
        }
    }

    /// The job as job-file TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_table()).unwrap_or_default()
    }
}

/// Reads and checks a complete (merged) job table.
fn read(merged: &Table) -> Result<Job, ConfigError> {
    let file: JobFile = serde_path_to_error::deserialize(Value::Table(merged.clone()))
        .map_err(|e| rejected(merged, &e))?;
    for (key, range) in RANGES.iter() {
        check(merged, key, *range)?;
    }
    file.check(merged)
}

impl JobFile {
    /// The checks beyond types and ranges, then the job.
    fn check(self, raw: &Table) -> Result<Job, ConfigError> {
        for k in RESERVED_BASE {
            if let Some(v) = self.base.get(k) {
                return Err(ConfigError::new(
                    format!("base.{k}"),
                    v,
                    "is set per run by the tuner (use the training and validation seeds and \
                     durations, or the job's controller)",
                ));
            }
        }
        if let Some(v) = keypath::get(&self.base, "disturbance.kind") {
            return Err(ConfigError::new(
                "base.disturbance.kind",
                v,
                "is set per run by the tuner (use training.scenarios)",
            ));
        }
        let preset = self.preset.scenario().map_err(|e| e.within("preset"))?;
        let base =
            Scenario::from_table_over(&preset, self.base.clone()).map_err(|e| e.within("base"))?;
        // The patch as the job holds and writes it: old key names (in degrees) under their
        // rad keys, as the scenario reads them.
        let mut patch = self.base;
        alias::resolve(&mut patch).map_err(|e| e.within("base"))?;
        check_runs(raw, "training", &self.training)?;
        check_runs(raw, "validation", &self.validation)?;
        if self.max_evals < self.solver.particles as u64 {
            return Err(ConfigError::new(
                "max_evals",
                self.max_evals,
                format!(
                    "must be >= solver.particles = {} (one swarm initialisation)",
                    self.solver.particles
                ),
            ));
        }
        let mut groups: Vec<(String, GroupFile)> = self.params.into_iter().collect();
        groups.sort_by_key(|(n, _)| Group::from_name(n).map_or(usize::MAX, |g| g as usize));
        let mut params = Vec::new();
        for (name, g) in groups {
            params.push(group_spec(raw, self.controller, base.ki_law, &name, g)?);
        }
        let job = Job {
            controller: self.controller,
            seed: self.seed,
            max_evals: self.max_evals,
            time_limit: (self.time_limit > 0.0).then_some(self.time_limit),
            backend: self.backend,
            preset: self.preset,
            base: patch,
            cost: self.cost,
            training: self.training,
            validation: self.validation,
            solver: self.solver,
            params,
            constraints: self.constraints,
            objectives: self.objectives,
            uncertainty: self.uncertainty,
        };
        if let Some(u) = &job.uncertainty {
            u.validate(&base)?;
        }
        check_objectives(&job, &base)?;
        constraint::validate(&job.constraints, &base, &job.training.scenarios)?;
        if !job.constraints.is_empty() && job.backend != Backend::Native {
            return Err(ConfigError::new(
                "constraints",
                format!("({} entries)", job.constraints.len()),
                "need backend = \"native\" (an FMU's outputs give no run report)",
            ));
        }
        if job.space(&base)?.dim() == 0 {
            return Err(ConfigError::new(
                "params",
                "(none free)",
                "must make at least one parameter free",
            ));
        }
        Ok(job)
    }
}

/// Two or three distinct objectives, each the cost or a run-report figure; not with the `fmu:`
/// backend (whose runs give no run report).
fn check_objectives(job: &Job, base: &Scenario) -> Result<(), ConfigError> {
    let o = &job.objectives;
    if o.is_empty() {
        return Ok(());
    }
    let shown = format!("{o:?}");
    if !(2..=3).contains(&o.len()) {
        return Err(ConfigError::new(
            "objectives",
            shown,
            "must list two or three objectives (or be left out for one)",
        ));
    }
    for (i, name) in o.iter().enumerate() {
        let field = format!("objectives[{i}]");
        if o[..i].iter().any(|p| {
            p == name || (crate::front::is_cost(job, p) && crate::front::is_cost(job, name))
        }) {
            return Err(ConfigError::new(
                &field,
                format!("{name:?}"),
                "is listed twice",
            ));
        }
        if !crate::front::is_cost(job, name) {
            quadform_model::report::check_figure(base, name).map_err(|e| {
                ConfigError::new(
                    &field,
                    format!("{name:?}"),
                    format!(
                        "must be \"cost\" (or \"{}\") or a number of `quadform simulate --json` \
                         by dotted path: {}",
                        job.cost.metric.name(),
                        e.allowed
                    ),
                )
            })?;
        }
    }
    if job.backend != Backend::Native {
        return Err(ConfigError::new(
            "objectives",
            shown,
            "need backend = \"native\" (an FMU's outputs give no run report)",
        ));
    }
    Ok(())
}

fn check_runs(raw: &Table, name: &str, set: &RunSet) -> Result<(), ConfigError> {
    if set.scenarios.is_empty() {
        return Err(ConfigError::new(
            format!("{name}.scenarios"),
            "[]",
            "must list at least one case",
        ));
    }
    for (i, k) in set.scenarios.iter().enumerate() {
        if set.scenarios[..i].contains(k) {
            let field = format!("{name}.scenarios[{i}]");
            return Err(ConfigError::new(
                &field,
                shown(raw, &field),
                "is listed twice",
            ));
        }
    }
    if set.seeds.is_empty() {
        return Err(ConfigError::new(
            format!("{name}.seeds"),
            "[]",
            "must list at least one seed",
        ));
    }
    Ok(())
}

/// Checks the bounds of `[params.<name>]` and builds its free set.
fn group_spec(
    raw: &Table,
    controller: ControllerKind,
    law: KiLaw,
    name: &str,
    mut g: GroupFile,
) -> Result<GroupSpec, ConfigError> {
    let prefix = format!("params.{name}");
    let group = Group::from_name(name).ok_or_else(|| {
        ConfigError::new(
            &prefix,
            "(table)",
            "unknown group; allowed: xy, z, attitude",
        )
    })?;
    let bounds = |key: &str, b: [f64; 2], lo_lim: f64, hi_lim: f64, allowed: &str| {
        let field = format!("{prefix}.{key}");
        let [lo, hi] = b;
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(ConfigError::new(
                &field,
                shown(raw, &field),
                "must be [lower, upper] with lower < upper (omit the key to keep the value fixed)",
            ));
        }
        if lo < lo_lim || hi > hi_lim {
            return Err(ConfigError::new(&field, shown(raw, &field), allowed));
        }
        Ok(b)
    };
    let mut params = Vec::new();
    for &p in Param::free_set(controller, law) {
        if let Some(b) = g.bound(p).take() {
            let (lo, hi, allowed) = p.limits();
            params.push((p, bounds(p.name(), b, lo, hi, allowed)?));
        }
    }
    let mut spec = GroupSpec {
        group,
        params,
        e_centers: CenterMode::Fixed,
        de_centers: CenterMode::Fixed,
        center_extent: [1.0, 2.0],
        center_split: [0.2, 0.8],
        out_centers: CenterMode::Fixed,
        out_extent: structure::OUT_EXTENT,
        out_split: structure::OUT_SPLIT,
        rules: Vec::new(),
    };
    if controller == ControllerKind::Fuzzy {
        spec.e_centers = g.e_centers.take().unwrap_or(spec.e_centers);
        spec.de_centers = g.de_centers.take().unwrap_or(spec.de_centers);
        if let Some(b) = g.center_extent.take() {
            let allowed = "must be within (0, 2]";
            spec.center_extent = bounds("center_extent", b, f64::MIN_POSITIVE, 2.0, allowed)?;
        }
        if let Some(b) = g.center_split.take() {
            let allowed = "must be within [0.05, 0.95]";
            spec.center_split = bounds("center_split", b, 0.05, 0.95, allowed)?;
        }
        spec.out_centers = g.out_centers.take().unwrap_or(spec.out_centers);
        if let Some(b) = g.out_extent.take() {
            let allowed = "must be within (0, 3] (the output universe is [-3, 3])";
            spec.out_extent = bounds("out_extent", b, f64::MIN_POSITIVE, 3.0, allowed)?;
        }
        if let Some(b) = g.out_split.take() {
            let allowed = "must be within [0.05, 0.95]";
            spec.out_split = bounds("out_split", b, 0.05, 0.95, allowed)?;
        }
        if let Some(list) = g.rules.take() {
            spec.rules = structure::read_rules(&format!("{prefix}.rules"), &list)?;
        }
    }
    // What is left was not read: keys of another controller or Ki law.
    if let Some(k) = g.keys().first() {
        let field = format!("{prefix}.{k}");
        return Err(ConfigError::new(
            &field,
            shown(raw, &field),
            unknown_group_key(group_keys((controller, law))),
        ));
    }
    Ok(spec)
}
