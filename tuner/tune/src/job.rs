//! The tuning job (SPEC §11): a TOML file merged over the built-in defaults
//! ([`DEFAULT_JOB`]), read into one validated [`Job`]. Every error names the dotted key, the
//! value and what is allowed.

use quadform_model::Named;
use std::collections::BTreeSet;
use std::path::PathBuf;

use quadform_model::control::ControllerKind;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::{Channel, ConfigError, Scenario};
use serde::Serialize;

/// The built-in job: `quadform tune` alone runs it.
pub const DEFAULT_JOB: &str = include_str!("default_job.toml");

/// The free set used when `controller = "pid"` and the job file has no `[params]` table.
pub const DEFAULT_PID_PARAMS: &str = r#"
[params.xy]
kp = [0.2, 4.0]
ki = [0.0, 1.5]
kd = [0.3, 4.0]

[params.z]
kp = [0.3, 10.0]
ki = [0.0, 2.0]
kd = [0.5, 8.0]
"#;

type Table = toml::Table;
type Value = toml::Value;

/// Where candidates are simulated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Backend {
    /// In process, through `quadform_model::Simulation`.
    Native,
    /// Through a QuadFormation.fmu loaded by the FMI importer.
    Fmu(PathBuf),
}

impl Serialize for Backend {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Backend::Native => s.serialize_str("native"),
            Backend::Fmu(p) => s.serialize_str(&format!("fmu:{}", p.display())),
        }
    }
}

/// The per-run figure of merit, averaged over vehicles and axes x, y, z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Metric {
    /// The formation RMSE (mean of the per-vehicle RMSEs), m.
    Rmse,
    /// ∫₀ᵀ |e| dt, m·s.
    Iae,
    /// ∫₀ᵀ e² dt, m²·s.
    Ise,
    /// ∫₀ᵀ t |e| dt, m·s².
    Itae,
}

impl Metric {
    pub fn name(self) -> &'static str {
        match self {
            Metric::Rmse => "rmse",
            Metric::Iae => "iae",
            Metric::Ise => "ise",
            Metric::Itae => "itae",
        }
    }
}

/// How scenario costs combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Aggregation {
    Mean,
    Max,
}

/// `[cost]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CostSettings {
    /// Per-run figure (default rmse).
    pub metric: Metric,
    /// Mean (default) or max of the baseline-normalised scenario costs.
    pub aggregate: Aggregation,
    /// Normalised cost of a diverged, crashed or invalid run (default 1000; > 0, finite).
    pub penalty: f64,
}

/// `[training]` or `[validation]`: the runs a cost is measured on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSet {
    /// Disturbance cases, in order.
    pub scenarios: Vec<DisturbanceKind>,
    /// Noise seeds; `nominal` runs once with the first.
    pub seeds: Vec<u64>,
    /// Simulated time per run, s (0, 3600].
    pub duration: f64,
}

impl RunSet {
    /// The (case, seed) pairs of this set, in evaluation order.
    pub fn runs(&self) -> Vec<(DisturbanceKind, u64)> {
        let mut out = Vec::new();
        for &k in &self.scenarios {
            if k == DisturbanceKind::Nominal {
                out.push((k, self.seeds[0]));
            } else {
                out.extend(self.seeds.iter().map(|&s| (k, s)));
            }
        }
        out
    }
}

/// `[solver]`: particle swarm then Nelder–Mead on the normalised box.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolverSettings {
    /// Swarm size (default 12; [2, 1000]).
    pub particles: usize,
    /// Share of `max_evals` for the swarm (default 0.75; [0, 1]).
    pub pso_fraction: f64,
    /// Inertia weight (default 1/(2 ln 2)); ≥ 0.
    pub inertia: f64,
    /// Cognitive weight (default 0.5 + ln 2); ≥ 0.
    pub cognitive: f64,
    /// Social weight (default 0.5 + ln 2); ≥ 0.
    pub social: f64,
    /// Initial simplex edge, normalised units (default 0.1; (0, 0.5]).
    pub nm_step: f64,
    /// Nelder–Mead stops when the standard deviation of its simplex costs falls below this
    /// (default 1e-6; ≥ 0).
    pub nm_tolerance: f64,
    /// Nelder–Mead starts (default 1; [0, 100]); 0 = swarm only.
    pub starts: usize,
    /// Minimum max-norm distance between starts, normalised units (default 0.1; [0, 1]).
    pub separation: f64,
    /// Weight of the squared distance outside the box in the polish (default 10; ≥ 0).
    pub bounds_weight: f64,
}

/// A channel group whose channels share one set of values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Group {
    /// x and y.
    Xy,
    /// z.
    Z,
    /// roll, pitch and yaw.
    Attitude,
}

impl Group {
    pub const ALL: [Group; 3] = [Group::Xy, Group::Z, Group::Attitude];

    pub fn name(self) -> &'static str {
        match self {
            Group::Xy => "xy",
            Group::Z => "z",
            Group::Attitude => "attitude",
        }
    }

    pub fn channels(self) -> &'static [Channel] {
        match self {
            Group::Xy => &[Channel::X, Channel::Y],
            Group::Z => &[Channel::Z],
            Group::Attitude => &[Channel::Roll, Channel::Pitch, Channel::Yaw],
        }
    }

    fn parse(s: &str) -> Option<Group> {
        Group::ALL.into_iter().find(|g| g.name() == s)
    }
}

/// One searchable quantity of a group (in the reparameterised form of SPEC §11).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    KpMin,
    KpSpan,
    KdMin,
    KdSpan,
    /// α_max as a fraction of 0.5·kd_min²/kp_max (paper Ki law).
    AlphaMaxFrac,
    /// α_min as a fraction of α_max (paper Ki law).
    AlphaMinFrac,
    /// α_min (zti Ki law).
    AlphaMin,
    /// α_max − α_min (zti Ki law).
    AlphaSpan,
    EMax,
    DeMax,
    /// Fixed-gain PID.
    Kp,
    Ki,
    Kd,
}

impl Param {
    pub fn name(self) -> &'static str {
        match self {
            Param::KpMin => "kp_min",
            Param::KpSpan => "kp_span",
            Param::KdMin => "kd_min",
            Param::KdSpan => "kd_span",
            Param::AlphaMaxFrac => "alpha_max_frac",
            Param::AlphaMinFrac => "alpha_min_frac",
            Param::AlphaMin => "alpha_min",
            Param::AlphaSpan => "alpha_span",
            Param::EMax => "e_max",
            Param::DeMax => "de_max",
            Param::Kp => "kp",
            Param::Ki => "ki",
            Param::Kd => "kd",
        }
    }

    /// The range every bound of this parameter must lie in.
    fn limits(self) -> (f64, f64, &'static str) {
        match self {
            Param::KpMin | Param::KdMin | Param::EMax | Param::DeMax => {
                (f64::MIN_POSITIVE, 1e6, "must be within (0, 1e6]")
            }
            Param::AlphaMin => (f64::MIN_POSITIVE, 1e6, "must be within (0, 1e6]"),
            Param::KpSpan
            | Param::KdSpan
            | Param::AlphaSpan
            | Param::Kp
            | Param::Ki
            | Param::Kd => (0.0, 1e6, "must be within [0, 1e6]"),
            Param::AlphaMaxFrac => (
                0.0,
                0.99,
                "must be within [0, 0.99] (the bound itself is excluded)",
            ),
            Param::AlphaMinFrac => (0.0, 1.0, "must be within [0, 1]"),
        }
    }
}

const FUZZY_PAPER: [Param; 8] = [
    Param::KpMin,
    Param::KpSpan,
    Param::KdMin,
    Param::KdSpan,
    Param::AlphaMaxFrac,
    Param::AlphaMinFrac,
    Param::EMax,
    Param::DeMax,
];
const FUZZY_ZTI: [Param; 8] = [
    Param::KpMin,
    Param::KpSpan,
    Param::KdMin,
    Param::KdSpan,
    Param::AlphaMin,
    Param::AlphaSpan,
    Param::EMax,
    Param::DeMax,
];
const PID: [Param; 3] = [Param::Kp, Param::Ki, Param::Kd];

/// How a group's input membership-function centers are searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CenterMode {
    /// Not searched.
    Fixed,
    /// c = [−s, −f·s, 0, f·s, s]: extent s, split f (2 dimensions).
    Symmetric,
    /// c1 = −s_l, c5 = s_r, c3 = c1 + f_mid (c5 − c1), c2 = c1 + f_low (c3 − c1),
    /// c4 = c3 + f_high (c5 − c3) (5 dimensions).
    Free,
}

impl CenterMode {
    fn parse(s: &str) -> Option<CenterMode> {
        match s {
            "fixed" => Some(CenterMode::Fixed),
            "symmetric" => Some(CenterMode::Symmetric),
            "free" => Some(CenterMode::Free),
            _ => None,
        }
    }
}

/// One `[params.<group>]` table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupSpec {
    pub group: Group,
    /// Free parameters with their [lower, upper] bounds, in canonical order.
    pub params: Vec<(Param, [f64; 2])>,
    /// Error-input MF centers.
    pub e_centers: CenterMode,
    /// Error-rate-input MF centers.
    pub de_centers: CenterMode,
    /// Bounds of the center extents (default [1, 2]; within (0, 2]).
    pub center_extent: [f64; 2],
    /// Bounds of the center split fractions (default [0.2, 0.8]; within [0.05, 0.95]).
    pub center_split: [f64; 2],
}

/// A validated tuning job.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Job {
    pub controller: ControllerKind,
    /// Seed of the search.
    pub seed: u64,
    /// Evaluation budget (≥ solver.particles).
    pub max_evals: u64,
    /// Wall-time limit of the search, s (`None` = none); not part of the job's identity.
    #[serde(skip)]
    pub time_limit: Option<f64>,
    pub backend: Backend,
    /// Scenario patch over the paper preset.
    pub base: Table,
    pub cost: CostSettings,
    pub training: RunSet,
    pub validation: RunSet,
    pub solver: SolverSettings,
    pub params: Vec<GroupSpec>,
}

/// Keys the tuner sets per run; a `[base]` patch may not contain them.
const RESERVED_BASE: [&str; 3] = ["seed", "duration", "controller"];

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
        let mut merged: Table = match toml::from_str(DEFAULT_JOB) {
            Ok(t) => t,
            Err(e) => unreachable!("the built-in job parses: {e}"),
        };
        let user_has_params = user.contains_key("params");
        if user_has_params {
            merged.remove("params");
        }
        for (k, v) in user {
            match (merged.get_mut(&k), v) {
                (Some(Value::Table(dst)), Value::Table(src)) if k != "params" => {
                    for (kk, vv) in src {
                        dst.insert(kk, vv);
                    }
                }
                (_, v) => {
                    merged.insert(k, v);
                }
            }
        }
        // The pid controller gets its own default free set unless the file names one.
        let controller_is_pid =
            matches!(merged.get("controller"), Some(Value::String(s)) if s == "pid");
        if controller_is_pid && !user_has_params {
            let pid: Table = match toml::from_str(DEFAULT_PID_PARAMS) {
                Ok(t) => t,
                Err(e) => unreachable!("the built-in pid free set parses: {e}"),
            };
            merged.insert("params".into(), pid["params"].clone());
        }
        parse_job(&merged)
    }

    /// Sets the controller and, unless the job file named its own free set, the controller's
    /// default free parameters (the `--controller` flag).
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
            let t: Table = match toml::from_str(src) {
                Ok(t) => t,
                Err(e) => unreachable!("the built-in free set parses: {e}"),
            };
            table.insert("params".into(), t["params"].clone());
        }
        parse_job(&table)
    }

    /// The scenario every run starts from: the paper preset with `[base]` applied.
    pub fn base_scenario(&self) -> Result<Scenario, ConfigError> {
        Scenario::from_table_over(&Scenario::default(), self.base.clone())
            .map_err(|e| e.within("base"))
    }

    /// The job as a TOML table in the job-file layout (round-trips through [`Job::from_table`]).
    pub fn to_table(&self) -> Table {
        let mut t = Table::new();
        t.insert(
            "controller".into(),
            Value::String(self.controller.name().into()),
        );
        t.insert("seed".into(), Value::Integer(self.seed as i64));
        t.insert("max_evals".into(), Value::Integer(self.max_evals as i64));
        t.insert(
            "time_limit".into(),
            Value::Float(self.time_limit.unwrap_or(0.0)),
        );
        let backend = match &self.backend {
            Backend::Native => "native".to_string(),
            Backend::Fmu(p) => format!("fmu:{}", p.display()),
        };
        t.insert("backend".into(), Value::String(backend));
        t.insert("base".into(), Value::Table(self.base.clone()));
        let mut c = Table::new();
        c.insert(
            "metric".into(),
            Value::String(self.cost.metric.name().into()),
        );
        let agg = match self.cost.aggregate {
            Aggregation::Mean => "mean",
            Aggregation::Max => "max",
        };
        c.insert("aggregate".into(), Value::String(agg.into()));
        c.insert("penalty".into(), Value::Float(self.cost.penalty));
        t.insert("cost".into(), Value::Table(c));
        for (name, set) in [
            ("training", &self.training),
            ("validation", &self.validation),
        ] {
            let mut s = Table::new();
            s.insert(
                "scenarios".into(),
                Value::Array(
                    set.scenarios
                        .iter()
                        .map(|k| Value::String(k.name().into()))
                        .collect(),
                ),
            );
            s.insert(
                "seeds".into(),
                Value::Array(
                    set.seeds
                        .iter()
                        .map(|&x| Value::Integer(x as i64))
                        .collect(),
                ),
            );
            s.insert("duration".into(), Value::Float(set.duration));
            t.insert(name.into(), Value::Table(s));
        }
        let so = &self.solver;
        let mut s = Table::new();
        s.insert("particles".into(), Value::Integer(so.particles as i64));
        s.insert("pso_fraction".into(), Value::Float(so.pso_fraction));
        s.insert("inertia".into(), Value::Float(so.inertia));
        s.insert("cognitive".into(), Value::Float(so.cognitive));
        s.insert("social".into(), Value::Float(so.social));
        s.insert("nm_step".into(), Value::Float(so.nm_step));
        s.insert("nm_tolerance".into(), Value::Float(so.nm_tolerance));
        s.insert("starts".into(), Value::Integer(so.starts as i64));
        s.insert("separation".into(), Value::Float(so.separation));
        s.insert("bounds_weight".into(), Value::Float(so.bounds_weight));
        t.insert("solver".into(), Value::Table(s));
        let mut p = Table::new();
        for g in &self.params {
            let mut gt = Table::new();
            for (param, [lo, hi]) in &g.params {
                gt.insert(
                    param.name().into(),
                    Value::Array(vec![Value::Float(*lo), Value::Float(*hi)]),
                );
            }
            if self.controller == ControllerKind::Fuzzy {
                for (key, mode) in [("e_centers", g.e_centers), ("de_centers", g.de_centers)] {
                    let m = match mode {
                        CenterMode::Fixed => "fixed",
                        CenterMode::Symmetric => "symmetric",
                        CenterMode::Free => "free",
                    };
                    gt.insert(key.into(), Value::String(m.into()));
                }
                for (key, [lo, hi]) in [
                    ("center_extent", g.center_extent),
                    ("center_split", g.center_split),
                ] {
                    gt.insert(
                        key.into(),
                        Value::Array(vec![Value::Float(lo), Value::Float(hi)]),
                    );
                }
            }
            p.insert(g.group.name().into(), Value::Table(gt));
        }
        t.insert("params".into(), Value::Table(p));
        t
    }

    /// The job as job-file TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_table()).unwrap_or_default()
    }
}

/// Reads one table, remembering which keys were used so unknown ones can be reported.
struct Reader<'a> {
    prefix: String,
    table: &'a Table,
    used: BTreeSet<String>,
}

impl<'a> Reader<'a> {
    fn new(prefix: &str, table: &'a Table) -> Self {
        Reader {
            prefix: prefix.to_string(),
            table,
            used: BTreeSet::new(),
        }
    }

    fn field(&self, key: &str) -> String {
        if self.prefix.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.prefix)
        }
    }

    fn get(&mut self, key: &str) -> Option<&'a Value> {
        self.used.insert(key.to_string());
        self.table.get(key)
    }

    fn required(&mut self, key: &str) -> Result<&'a Value, ConfigError> {
        let f = self.field(key);
        self.get(key)
            .ok_or_else(|| ConfigError::new(f, "(missing)", "is required"))
    }

    fn f64(&mut self, key: &str) -> Result<f64, ConfigError> {
        let f = self.field(key);
        match self.required(key)? {
            Value::Float(x) => Ok(*x),
            Value::Integer(i) => Ok(*i as f64),
            v => Err(ConfigError::new(f, v, "must be a number")),
        }
    }

    fn f64_in(&mut self, key: &str, lo: f64, hi: f64) -> Result<f64, ConfigError> {
        let x = self.f64(key)?;
        quadform_model::error::check_range(&self.field(key), x, lo, hi, "")?;
        Ok(x)
    }

    fn u64_in(&mut self, key: &str, lo: u64, hi: u64) -> Result<u64, ConfigError> {
        let f = self.field(key);
        match self.required(key)? {
            Value::Integer(i) if *i >= lo as i64 && (*i as u64) <= hi => Ok(*i as u64),
            v => Err(ConfigError::new(
                f,
                v,
                format!("must be an integer in [{lo}, {hi}]"),
            )),
        }
    }

    fn string(&mut self, key: &str) -> Result<&'a str, ConfigError> {
        let f = self.field(key);
        match self.required(key)? {
            Value::String(s) => Ok(s.as_str()),
            v => Err(ConfigError::new(f, v, "must be a string")),
        }
    }

    fn array(&mut self, key: &str) -> Result<&'a [Value], ConfigError> {
        let f = self.field(key);
        match self.required(key)? {
            Value::Array(a) => Ok(a.as_slice()),
            v => Err(ConfigError::new(f, v, "must be an array")),
        }
    }

    fn table(&mut self, key: &str) -> Result<&'a Table, ConfigError> {
        let f = self.field(key);
        match self.required(key)? {
            Value::Table(t) => Ok(t),
            v => Err(ConfigError::new(f, v, "must be a table")),
        }
    }

    fn bounds(
        &mut self,
        key: &str,
        lo_lim: f64,
        hi_lim: f64,
        allowed: &str,
    ) -> Result<[f64; 2], ConfigError> {
        let f = self.field(key);
        let a = self.array(key)?;
        let num = |v: &Value| match v {
            Value::Float(x) => Some(*x),
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        let shown = Value::Array(a.to_vec());
        let pair = match a {
            [l, h] => num(l).zip(num(h)),
            _ => None,
        };
        let Some((lo, hi)) = pair else {
            return Err(ConfigError::new(
                f,
                shown,
                "must be [lower, upper] (two numbers)",
            ));
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(ConfigError::new(
                f,
                shown,
                "must be [lower, upper] with lower < upper (omit the key to keep the value fixed)",
            ));
        }
        if lo < lo_lim || hi > hi_lim {
            return Err(ConfigError::new(f, shown, allowed));
        }
        Ok([lo, hi])
    }

    /// Fails on the first key that was never read.
    fn finish(self, allowed: &[&str]) -> Result<(), ConfigError> {
        for k in self.table.keys() {
            if !self.used.contains(k) {
                return Err(ConfigError::new(
                    self.field(k),
                    self.table[k].clone(),
                    format!("unknown key; allowed: {}", allowed.join(", ")),
                ));
            }
        }
        Ok(())
    }
}

fn parse_kind(field: &str, v: &Value) -> Result<DisturbanceKind, ConfigError> {
    let allowed = "must be one of \"nominal\", \"noise\", \"wind\", \"wind-strong\"";
    let Value::String(s) = v else {
        return Err(ConfigError::new(field, v, allowed));
    };
    [
        DisturbanceKind::Nominal,
        DisturbanceKind::Noise,
        DisturbanceKind::Wind,
        DisturbanceKind::WindStrong,
    ]
    .into_iter()
    .find(|k| k.name() == s)
    .ok_or_else(|| ConfigError::new(field, v, allowed))
}

fn parse_runset(
    name: &str,
    t: &Table,
    fallback: Option<&[DisturbanceKind]>,
) -> Result<RunSet, ConfigError> {
    let mut r = Reader::new(name, t);
    let scenarios = match (r.table.contains_key("scenarios"), fallback) {
        (false, Some(f)) => f.to_vec(),
        _ => {
            let field = r.field("scenarios");
            let a = r.array("scenarios")?;
            if a.is_empty() {
                return Err(ConfigError::new(field, "[]", "must list at least one case"));
            }
            let mut out = Vec::new();
            for (i, v) in a.iter().enumerate() {
                let k = parse_kind(&format!("{field}[{i}]"), v)?;
                if out.contains(&k) {
                    return Err(ConfigError::new(
                        format!("{field}[{i}]"),
                        v,
                        "is listed twice",
                    ));
                }
                out.push(k);
            }
            out
        }
    };
    let field = r.field("seeds");
    let a = r.array("seeds")?;
    if a.is_empty() {
        return Err(ConfigError::new(field, "[]", "must list at least one seed"));
    }
    let mut seeds = Vec::new();
    for (i, v) in a.iter().enumerate() {
        match v {
            Value::Integer(s) if *s >= 0 => seeds.push(*s as u64),
            _ => {
                return Err(ConfigError::new(
                    format!("{field}[{i}]"),
                    v,
                    "must be an integer >= 0",
                ))
            }
        }
    }
    let duration = r.f64_in("duration", 1e-3, 3600.0)?;
    r.finish(&["scenarios", "seeds", "duration"])?;
    Ok(RunSet {
        scenarios,
        seeds,
        duration,
    })
}

fn parse_group(
    controller: ControllerKind,
    zti: bool,
    name: &str,
    t: &Table,
) -> Result<GroupSpec, ConfigError> {
    let prefix = format!("params.{name}");
    let group = Group::parse(name).ok_or_else(|| {
        ConfigError::new(
            &prefix,
            "(table)",
            "unknown group; allowed: xy, z, attitude",
        )
    })?;
    let mut r = Reader::new(&prefix, t);
    let allowed_params: &[Param] = match (controller, zti) {
        (ControllerKind::Pid, _) => &PID,
        (ControllerKind::Fuzzy, false) => &FUZZY_PAPER,
        (ControllerKind::Fuzzy, true) => &FUZZY_ZTI,
    };
    let mut params = Vec::new();
    for &p in allowed_params {
        if r.table.contains_key(p.name()) {
            let (lo, hi, allowed) = p.limits();
            params.push((p, r.bounds(p.name(), lo, hi, allowed)?));
        }
    }
    let mut allowed: Vec<&str> = allowed_params.iter().map(|p| p.name()).collect();
    let (mut e_centers, mut de_centers) = (CenterMode::Fixed, CenterMode::Fixed);
    let (mut center_extent, mut center_split) = ([1.0, 2.0], [0.2, 0.8]);
    if controller == ControllerKind::Fuzzy {
        for (key, slot) in [
            ("e_centers", &mut e_centers),
            ("de_centers", &mut de_centers),
        ] {
            if r.table.contains_key(key) {
                let f = r.field(key);
                let s = r.string(key)?;
                *slot = CenterMode::parse(s).ok_or_else(|| {
                    ConfigError::new(f, s, "must be \"fixed\", \"symmetric\" or \"free\"")
                })?;
            }
        }
        if r.table.contains_key("center_extent") {
            center_extent = r.bounds(
                "center_extent",
                f64::MIN_POSITIVE,
                2.0,
                "must be within (0, 2]",
            )?;
        }
        if r.table.contains_key("center_split") {
            center_split = r.bounds("center_split", 0.05, 0.95, "must be within [0.05, 0.95]")?;
        }
        allowed.extend(["e_centers", "de_centers", "center_extent", "center_split"]);
    }
    r.finish(&allowed)?;
    Ok(GroupSpec {
        group,
        params,
        e_centers,
        de_centers,
        center_extent,
        center_split,
    })
}

fn parse_job(t: &Table) -> Result<Job, ConfigError> {
    let mut r = Reader::new("", t);
    let controller = match r.string("controller")? {
        "fuzzy" => ControllerKind::Fuzzy,
        "pid" => ControllerKind::Pid,
        s => {
            return Err(ConfigError::new(
                "controller",
                s,
                "must be \"fuzzy\" or \"pid\"",
            ))
        }
    };
    let seed = r.u64_in("seed", 0, i64::MAX as u64)?;
    let max_evals = r.u64_in("max_evals", 1, 10_000_000)?;
    let time_limit = r.f64_in("time_limit", 0.0, 1e9)?;
    let time_limit = (time_limit > 0.0).then_some(time_limit);
    let backend = match r.string("backend")? {
        "native" => Backend::Native,
        s if s.starts_with("fmu:") && s.len() > 4 => Backend::Fmu(PathBuf::from(&s[4..])),
        s => {
            return Err(ConfigError::new(
                "backend",
                s,
                "must be \"native\" or \"fmu:PATH\"",
            ))
        }
    };
    let base = r.table("base")?.clone();
    for k in RESERVED_BASE {
        if base.contains_key(k) {
            return Err(ConfigError::new(
                format!("base.{k}"),
                &base[k],
                "is set per run by the tuner (use training/validation seeds and duration, or --controller)",
            ));
        }
    }
    if let Some(Value::Table(d)) = base.get("disturbance") {
        if let Some(v) = d.get("kind") {
            return Err(ConfigError::new(
                "base.disturbance.kind",
                v,
                "is set per run by the tuner (use training.scenarios)",
            ));
        }
    }
    let base_scenario = Scenario::from_table_over(&Scenario::default(), base.clone())
        .map_err(|e| e.within("base"))?;
    let zti = base_scenario.ki_law == quadform_model::control::KiLaw::Zti;

    let mut c = Reader::new("cost", r.table("cost")?);
    let metric = match c.string("metric")? {
        "rmse" => Metric::Rmse,
        "iae" => Metric::Iae,
        "ise" => Metric::Ise,
        "itae" => Metric::Itae,
        s => {
            return Err(ConfigError::new(
                "cost.metric",
                s,
                "must be \"rmse\", \"iae\", \"ise\" or \"itae\"",
            ))
        }
    };
    let aggregate = match c.string("aggregate")? {
        "mean" => Aggregation::Mean,
        "max" => Aggregation::Max,
        s => {
            return Err(ConfigError::new(
                "cost.aggregate",
                s,
                "must be \"mean\" or \"max\"",
            ))
        }
    };
    let penalty = c.f64_in("penalty", 1.0, 1e12)?;
    c.finish(&["metric", "aggregate", "penalty"])?;

    let training = parse_runset("training", r.table("training")?, None)?;
    let validation = parse_runset(
        "validation",
        r.table("validation")?,
        Some(&training.scenarios),
    )?;

    let mut s = Reader::new("solver", r.table("solver")?);
    let solver = SolverSettings {
        particles: s.u64_in("particles", 2, 1000)? as usize,
        pso_fraction: s.f64_in("pso_fraction", 0.0, 1.0)?,
        inertia: s.f64_in("inertia", 0.0, 10.0)?,
        cognitive: s.f64_in("cognitive", 0.0, 10.0)?,
        social: s.f64_in("social", 0.0, 10.0)?,
        nm_step: s.f64_in("nm_step", 1e-6, 0.5)?,
        nm_tolerance: s.f64_in("nm_tolerance", 0.0, 1e6)?,
        starts: s.u64_in("starts", 0, 100)? as usize,
        separation: s.f64_in("separation", 0.0, 1.0)?,
        bounds_weight: s.f64_in("bounds_weight", 0.0, 1e12)?,
    };
    s.finish(&[
        "particles",
        "pso_fraction",
        "inertia",
        "cognitive",
        "social",
        "nm_step",
        "nm_tolerance",
        "starts",
        "separation",
        "bounds_weight",
    ])?;
    if max_evals < solver.particles as u64 {
        return Err(ConfigError::new(
            "max_evals",
            max_evals,
            format!(
                "must be >= solver.particles = {} (one swarm initialisation)",
                solver.particles
            ),
        ));
    }

    let pt = r.table("params")?;
    let mut params = Vec::new();
    let mut names: Vec<&String> = pt.keys().collect();
    names.sort_by_key(|n| Group::parse(n).map_or(usize::MAX, |g| g as usize));
    for name in names {
        let gt = match &pt[name] {
            Value::Table(gt) => gt,
            v => {
                return Err(ConfigError::new(
                    format!("params.{name}"),
                    v,
                    "must be a table",
                ))
            }
        };
        params.push(parse_group(controller, zti, name, gt)?);
    }
    r.finish(&[
        "controller",
        "seed",
        "max_evals",
        "time_limit",
        "backend",
        "base",
        "cost",
        "training",
        "validation",
        "solver",
        "params",
    ])?;
    let job = Job {
        controller,
        seed,
        max_evals,
        time_limit,
        backend,
        base,
        cost: CostSettings {
            metric,
            aggregate,
            penalty,
        },
        training,
        validation,
        solver,
        params,
    };
    if crate::space::Space::new(&job, &base_scenario)?.dim() == 0 {
        return Err(ConfigError::new(
            "params",
            "(none free)",
            "must make at least one parameter free",
        ));
    }
    Ok(job)
}
