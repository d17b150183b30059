//! Raw command-line settings become one validated [`Scenario`], in one place.

use std::path::Path;

use anyhow::Context;
use quadform_model::Scenario;

use crate::cli::PresetName;
use crate::error::{CliError, CliResult};
use crate::presets;

/// Reads a scenario TOML completed from the preset's values.
pub fn load_config(path: &Path, preset: PresetName) -> CliResult<Scenario> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {}", path.display()))
        .map_err(|e| CliError::usage(format!("{e:#}")))?;
    let base = presets::preset(preset)?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| {
        CliError::usage(format!(
            "{}: not valid TOML: {}",
            path.display(),
            e.message().trim()
        ))
    })?;
    Ok(Scenario::from_table_over(&base, table)?)
}

/// Applies one `KEY=VALUE` setting.
pub fn apply_set(s: &mut Scenario, kv: &str) -> CliResult<()> {
    let (k, v) = kv.split_once('=').ok_or_else(|| {
        CliError::usage(format!(
            "--set {kv}: expected KEY=VALUE, e.g. --set fuzzy.z.kp_max=2.5"
        ))
    })?;
    s.set(k.trim(), v.trim())?;
    Ok(())
}

/// Builds the scenario of a command: preset, then file, then named flags, then `--set`s.
pub fn scenario(
    config: Option<&Path>,
    preset: Option<PresetName>,
    flags: &[(&str, String)],
    sets: &[String],
) -> CliResult<Scenario> {
    let preset = preset.unwrap_or_else(presets::default_preset);
    let mut s = match config {
        Some(p) => load_config(p, preset)?,
        None => presets::preset(preset)?,
    };
    for (k, v) in flags {
        s.set(k, v)?;
    }
    for kv in sets {
        apply_set(&mut s, kv)?;
    }
    Ok(s)
}
