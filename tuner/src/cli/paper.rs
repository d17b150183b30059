//! `quadform paper`: the paper study (design §9).

use anyhow::Context;
use quadform_model::Preset;

use crate::cli::exit::CliResult;
use crate::cli::PaperArgs;
use quadform_tuner::study::{self, StudyOptions};

pub fn run(args: &PaperArgs) -> CliResult<()> {
    let opts = StudyOptions {
        preset: args.preset.unwrap_or(Preset::DEFAULT),
        seeds: args.seeds,
        seed: args.seed,
        levels: args.levels,
        duration: args.duration,
        out: args.out.clone(),
        quiet: args.json,
    };
    let report = study::run(&opts)?;
    if args.json {
        crate::outln!(
            "{}",
            serde_json::to_string_pretty(&report.json).context("encoding JSON")?
        )?;
    } else {
        crate::out!("{}", report.markdown)?;
        crate::outln!(
            "Wrote {}/report.md, report.json, traces/ and plots.",
            args.out.display()
        )?;
    }
    Ok(())
}
