//! `quadform config show | check`.

use std::path::Path;

use quadform_model::scenario::commented_toml;
use quadform_model::{Named, Preset};

use crate::cli::exit::CliResult;
use crate::cli::ConfigCommand;
use quadform_tuner::setup;

pub fn run(cmd: &ConfigCommand) -> CliResult<()> {
    match cmd {
        ConfigCommand::Show { preset } => show(preset.unwrap_or(Preset::DEFAULT)),
        ConfigCommand::Check { file } => check(file),
    }
}

fn show(p: Preset) -> CliResult<()> {
    let s = p.scenario()?;
    crate::outln!(
        "# quadform scenario, preset `{}`. Every key is optional: a file that sets a few keys\n\
         # is completed from these values (`quadform config check FILE` validates one).\n",
        p.name()
    )?;
    crate::out!("{}", commented_toml(&s))?;
    Ok(())
}

fn check(file: &Path) -> CliResult<()> {
    let s = setup::load_config(file, Preset::DEFAULT)?;
    crate::outln!(
        "{}: valid ({} vehicles, controller {}, {} s)",
        file.display(),
        s.formation.count(),
        s.controller.name(),
        s.duration
    )?;
    Ok(())
}
