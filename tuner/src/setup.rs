//! One validated [`Scenario`] from what a command is given, in one place: a preset, then a
//! scenario file, then typed overrides, then dotted-key settings applied together as one patch
//! (design §16).

use std::path::Path;

use quadform_model::control::ControllerKind;
use quadform_model::disturbance::DisturbanceKind;
use quadform_model::keypath;
use quadform_model::reference::ReferenceKind;
use quadform_model::{Preset, Scenario};

use crate::error::{Error, Result};

/// Settings a command sets by name; `None` keeps the file's (or preset's) value.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Overrides {
    pub disturbance: Option<DisturbanceKind>,
    pub controller: Option<ControllerKind>,
    pub reference: Option<ReferenceKind>,
    pub seed: Option<u64>,
    /// Simulated time, s.
    pub duration: Option<f64>,
}

impl Overrides {
    /// Sets the named fields on `s` (the caller validates).
    pub fn apply(&self, s: &mut Scenario) {
        if let Some(k) = self.disturbance {
            s.disturbance.kind = k;
        }
        if let Some(c) = self.controller {
            s.controller = c;
        }
        if let Some(r) = self.reference {
            s.reference.kind = r;
        }
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        if let Some(d) = self.duration {
            s.duration = d;
        }
    }
}

/// Reads a scenario TOML completed from the preset's values.
pub fn load_config(path: &Path, preset: Preset) -> Result<Scenario> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Input(format!("reading {}: {e}", path.display())))?;
    let base = preset.scenario()?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| {
        Error::Input(format!(
            "{}: not valid TOML: {}",
            path.display(),
            e.message().trim()
        ))
    })?;
    Ok(Scenario::from_table_over(&base, table)?)
}

/// Builds the scenario of a command: `preset`, then the file `config`, then `overrides`, then
/// `settings` (dotted key, value as TOML text or a bare word) validated together, so their
/// order never matters.
pub fn scenario(
    preset: Preset,
    config: Option<&Path>,
    overrides: &Overrides,
    settings: &[(String, String)],
) -> Result<Scenario> {
    let mut s = match config {
        Some(p) => load_config(p, preset)?,
        None => preset.scenario()?,
    };
    if *overrides != Overrides::default() {
        overrides.apply(&mut s);
        s.validate()?;
    }
    if settings.is_empty() {
        return Ok(s);
    }
    let patch: Vec<(String, toml::Value)> = settings
        .iter()
        .map(|(k, v)| (k.clone(), keypath::parse_value(v)))
        .collect();
    Ok(s.with_settings(&patch)?)
}
