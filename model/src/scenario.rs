//! The one configuration tree (design §1–8): TOML in, JSON out, defaults as the design document gives them.
//!
//! Partial tables are completed from the defaults key by key (a `[pid.z]` table that sets only
//! `kp` keeps z's own defaults for everything else), unknown keys are rejected, and every
//! error names the dotted key, the value and what is allowed.

use serde::{Deserialize, Serialize};

use crate::alias;
use crate::allocation::AllocConfig;
use crate::channel::{Channel, PerChannel};
use crate::control::config::{ControlConfig, ControllerKind, CtrlTiming};
use crate::control::fuzzy_pid::{default_fuzzy, FuzzyConfig, KiLaw};
use crate::control::pid::{default_pid, PidConfig};
use crate::control::registry::Law;
use crate::disturbance::DisturbanceConfig;
use crate::error::{check_range, ConfigError};
use crate::formation::FormationConfig;
use crate::keypath::{self, Leaves, PathError};
use crate::params::PlantParams;
use crate::reference::ReferenceConfig;

/// Integration settings (`[sim]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Physics step of the fixed-step RK4, s (default 0.001).
    pub dt: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self { dt: 0.001 }
    }
}

/// A complete, self-contained description of one simulation run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Seed of every random process (default 1).
    pub seed: u64,
    /// Simulated time, s (default 60).
    pub duration: f64,
    /// Law on every channel unless `ctrl.channel.<ch>` overrides: `fuzzy` (default) or `pid`.
    pub controller: ControllerKind,
    /// Integral-gain law of the fuzzy PID: `paper` (Eq. 8, default) or `zti`.
    pub ki_law: KiLaw,
    pub sim: SimConfig,
    pub plant: PlantParams,
    pub ctrl: CtrlTiming,
    pub alloc: AllocConfig,
    /// Fixed-gain PID per channel, and the output clamp, integrator bound and derivative
    /// filter every channel uses (PID or fuzzy).
    pub pid: PerChannel<PidConfig>,
    /// Fuzzy gain-scheduling per channel.
    pub fuzzy: PerChannel<FuzzyConfig>,
    pub formation: FormationConfig,
    pub reference: ReferenceConfig,
    pub disturbance: DisturbanceConfig,
}

impl Default for Scenario {
    fn default() -> Self {
        let plant = PlantParams::default();
        let g = plant.g;
        Self {
            seed: 1,
            duration: 60.0,
            controller: ControllerKind::Fuzzy,
            ki_law: KiLaw::Paper,
            sim: SimConfig::default(),
            plant,
            ctrl: CtrlTiming::default(),
            alloc: AllocConfig::default(),
            pid: PerChannel::from_fn(|ch| default_pid(ch, g)),
            fuzzy: PerChannel::from_fn(default_fuzzy),
            formation: FormationConfig::default(),
            reference: ReferenceConfig::default(),
            disturbance: DisturbanceConfig::default(),
        }
    }
}

type Table = toml::map::Map<String, toml::Value>;

impl Scenario {
    /// Checks every field; the error's `field` is the full dotted key.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.duration.is_finite() && self.duration > 0.0 && self.duration <= 1e6) {
            return Err(ConfigError::new(
                "duration",
                self.duration,
                "must be in (0, 1e6] s",
            ));
        }
        check_range("sim.dt", self.sim.dt, 1e-5, 0.1, "s")?;
        ControlConfig::validate_timing(self.ctrl.period, self.ctrl.max_tilt)?;
        let ratio = self.ctrl.period / self.sim.dt;
        if (ratio - ratio.round()).abs() > 1e-9 * ratio.max(1.0) || ratio.round() < 1.0 {
            return Err(ConfigError::new(
                "ctrl.period",
                self.ctrl.period,
                format!("must be an integer multiple of sim.dt = {}", self.sim.dt),
            ));
        }
        self.plant.validate().map_err(|e| e.within("plant"))?;
        let cfg = self.control_config();
        for ch in Channel::ALL {
            Law::validate(&cfg, ch)?;
        }
        self.formation
            .validate(self.ctrl.period)
            .map_err(|e| e.within("formation"))?;
        self.reference
            .validate()
            .map_err(|e| e.within("reference"))?;
        self.disturbance
            .validate()
            .map_err(|e| e.within("disturbance"))?;
        Ok(())
    }

    /// Controller settings as the cascade needs them.
    pub fn control_config(&self) -> ControlConfig {
        ControlConfig {
            controller: self.controller,
            ki_law: self.ki_law,
            period: self.ctrl.period,
            max_tilt: self.ctrl.max_tilt,
            overrides: self.ctrl.channel.clone(),
            pid: self.pid.clone(),
            fuzzy: self.fuzzy.clone(),
            alloc: self.alloc.clone(),
        }
    }

    /// Control period in physics steps.
    pub fn control_ratio(&self) -> u64 {
        (self.ctrl.period / self.sim.dt).round() as u64
    }

    /// Parses TOML, completing it from the defaults, and validates the result.
    pub fn from_toml_str(text: &str) -> Result<Scenario, ConfigError> {
        let user: Table = toml::from_str(text)
            .map_err(|e| ConfigError::new("config", e.message().trim(), "must be valid TOML"))?;
        Scenario::from_table_over(&Scenario::default(), user)
    }

    /// Applies a partial TOML table on top of `base`, then validates. Old key names
    /// ([`alias::ALIASES`]) are read as their keys.
    pub fn from_table_over(base: &Scenario, mut user: Table) -> Result<Scenario, ConfigError> {
        alias::resolve(&mut user)?;
        let mut tree = base.keyed_table();
        let mut leaves = Vec::new();
        merge(&mut tree, user, &mut leaves)?;
        let s = from_tree(&tree, base, &leaves)?;
        s.validate()?;
        Ok(s)
    }

    /// This scenario as a TOML table.
    pub fn to_table(&self) -> Table {
        match toml::Table::try_from(self) {
            Ok(t) => t,
            Err(e) => unreachable!("a Scenario always serialises to TOML: {e}"),
        }
    }

    /// [`Scenario::to_table`] with every key present, also those the serialised form leaves
    /// out while default (`fuzzy.<ch>.out_mf`): the tree keys are read from and written into.
    fn keyed_table(&self) -> Table {
        let mut tree = self.to_table();
        if let Some(toml::Value::Table(fuzzy)) = tree.get_mut("fuzzy") {
            for ch in Channel::ALL {
                if let Some(toml::Value::Table(t)) = fuzzy.get_mut(&ch.to_string()) {
                    if !t.contains_key("out_mf") {
                        if let Ok(v) = toml::Value::try_from(self.fuzzy.get(ch).out_mf) {
                            t.insert("out_mf".into(), v);
                        }
                    }
                }
            }
        }
        tree
    }

    /// The scenario as TOML text.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.to_table()).unwrap_or_default()
    }

    /// Sets one dotted key (array elements as `key[i]`) from text: a TOML value (`2.5`,
    /// `true`, `"pid"`, `[1, 2]`) or a bare word taken as a string. Validates the result.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), ConfigError> {
        self.set_value(key, keypath::parse_value(value))
    }

    /// Sets one dotted key (or an old name of one, [`alias::ALIASES`]) to a TOML value and
    /// validates the result.
    pub fn set_value(&mut self, key: &str, value: toml::Value) -> Result<(), ConfigError> {
        *self = self.with_settings(&[(key.to_string(), value)])?;
        Ok(())
    }

    /// Applies several dotted keys at once (each a TOML value, arrays indexed as `key[i]`) and
    /// validates the result once, so their order never matters. A key given twice, or given
    /// together with its old name ([`alias::ALIASES`]), is an error.
    pub fn with_settings(
        &self,
        settings: &[(String, toml::Value)],
    ) -> Result<Scenario, ConfigError> {
        for (n, (key, value)) in settings.iter().enumerate() {
            if settings[..n].iter().any(|(k, _)| k == key) {
                return Err(ConfigError::new(key.as_str(), value, "is given twice"));
            }
        }
        let settings = alias::resolve_settings(settings)?;
        let mut tree = self.keyed_table();
        let mut keys: Vec<String> = Vec::with_capacity(settings.len());
        for (key, value) in settings {
            set_path(&mut tree, &key, value)?;
            keys.push(key);
        }
        let s = from_tree(&tree, self, &keys)?;
        s.validate()?;
        Ok(s)
    }

    /// Every scalar setting as (dotted key, value), array elements of numeric arrays as
    /// `key[i]`: the FMU's parameter list. Arrays of arrays (waypoints, offsets, rule
    /// tables) are not scalar and are left to the TOML `config` string.
    pub fn scalar_settings(&self) -> Vec<(String, toml::Value)> {
        keypath::flatten(&self.to_table(), Leaves::Scalars)
    }

    /// The value at a dotted key, if it exists; under an old name ([`alias::ALIASES`]), the
    /// key's value in the old name's unit.
    pub fn get(&self, key: &str) -> Option<toml::Value> {
        let tree = self.keyed_table();
        match alias::alias(key) {
            Some(a) => keypath::get(&tree, a.key).and_then(|v| a.from_key(v)),
            None => keypath::get(&tree, key).cloned(),
        }
    }
}

/// The scenario as TOML with a comment line documenting every key.
pub fn commented_toml(s: &Scenario) -> String {
    crate::docs::commented(&s.to_toml())
}

/// Merges `user` into `base` key by key; arrays and scalars replace. Records the dotted keys
/// of every replaced leaf in `leaves` (to name the culprit of a later error).
fn merge(base: &mut Table, user: Table, leaves: &mut Vec<String>) -> Result<(), ConfigError> {
    keypath::merge_with(base, user, "", &mut |path, old, v| {
        let v = match old {
            Some(b) => coerce(b, v, path)?,
            None => v,
        };
        leaves.push(path.to_string());
        Ok(v)
    })
}

/// Integer where a float is expected is fine; any other change of kind is an error.
fn coerce(old: &toml::Value, new: toml::Value, path: &str) -> Result<toml::Value, ConfigError> {
    use toml::Value as V;
    match (old, new) {
        (V::Float(_), V::Integer(i)) => Ok(V::Float(i as f64)),
        (V::Table(_), n @ V::Table(_)) => Ok(n),
        (o, n) if std::mem::discriminant(o) == std::mem::discriminant(&n) => Ok(n),
        (o, n) => Err(ConfigError::new(
            path,
            n.to_string(),
            format!("must be {}", keypath::type_name(o)),
        )),
    }
}

/// Deserialises a merged tree; on failure finds which changed key is to blame.
fn from_tree(tree: &Table, base: &Scenario, leaves: &[String]) -> Result<Scenario, ConfigError> {
    match tree.clone().try_into::<Scenario>() {
        Ok(s) => Ok(s),
        Err(whole) => {
            let base_tree = base.keyed_table();
            for leaf in leaves {
                let mut t = base_tree.clone();
                if let Some(v) = keypath::get(tree, leaf) {
                    if set_path(&mut t, leaf, v.clone()).is_err() {
                        continue;
                    }
                    if let Err(e) = t.try_into::<Scenario>() {
                        return Err(ConfigError::new(
                            leaf.as_str(),
                            v.to_string(),
                            clean(e.message()),
                        ));
                    }
                }
            }
            Err(ConfigError::new("config", "", clean(whole.message())))
        }
    }
}

fn clean(msg: &str) -> String {
    msg.trim().replace('\n', " ")
}

/// Writes one dotted key of a scenario tree, coercing the value to the kind it replaces.
fn set_path(tree: &mut Table, key: &str, value: toml::Value) -> Result<(), ConfigError> {
    let shown = value.to_string();
    keypath::set_with(
        tree,
        key,
        value,
        |old, v| match old {
            Some(old) => coerce(old, v, key),
            None => Ok(v),
        },
        |e| match e {
            PathError::Index { len, .. } => {
                ConfigError::new(key, &shown, format!("index must be below {len}"))
            }
            PathError::Syntax | PathError::Missing => ConfigError::new(
                key,
                &shown,
                "is not a configuration key (see `quadform config show`)",
            ),
        },
    )
}
