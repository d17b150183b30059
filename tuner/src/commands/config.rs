//! `quadform config show | check`.

use quadform_model::Named;
use std::path::Path;

use quadform_model::scenario::commented_toml;

use crate::cli::{ConfigCommand, PresetName};
use crate::error::CliResult;
use crate::{plan, presets};

pub fn run(cmd: &ConfigCommand) -> CliResult<()> {
    match cmd {
        ConfigCommand::Show { preset } => show(*preset),
        ConfigCommand::Check { file } => check(file),
    }
}

fn show(preset: Option<PresetName>) -> CliResult<()> {
    let p = preset.unwrap_or_else(presets::default_preset);
    let s = presets::preset(p)?;
    println!(
        "# quadform scenario, preset `{}`. Every key is optional: a file that sets a few keys\n\
         # is completed from these values (`quadform config check FILE` validates one).\n",
        presets::preset_name(p)
    );
    print!("{}", commented_toml(&s));
    Ok(())
}

fn check(file: &Path) -> CliResult<()> {
    let s = plan::load_config(file, presets::default_preset())?;
    println!(
        "{}: valid ({} vehicles, controller {}, {} s)",
        file.display(),
        s.formation.count(),
        s.controller.name(),
        s.duration
    );
    Ok(())
}
