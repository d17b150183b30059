//! `quadform paper`: the paper study of SPEC §9.

pub mod figures;
pub mod published;
pub mod report;
pub mod study;

use anyhow::Context;

use crate::cli::{Levels, PaperArgs};
use crate::error::{CliError, CliResult};
use crate::presets;

/// Runs the study, prints the tables (or JSON) and writes the report, traces and plots.
pub fn run(args: &PaperArgs) -> CliResult<()> {
    let preset = args.preset.unwrap_or_else(presets::default_preset);
    let mut base = presets::preset(preset)?;
    base.set("duration", &format!("{:?}", args.duration))?;
    let seeds: Vec<u64> = (0..args.seeds).map(|i| args.seed + i).collect();
    let (levels, scale) = match args.levels {
        Levels::Realistic => ("realistic", None),
        Levels::Paper => ("paper", Some(presets::paper_noise_scales())),
    };
    let specs = study::grid(&base, &seeds, scale)?;
    let traces_dir = args.out.join("traces");
    std::fs::create_dir_all(&traces_dir)
        .with_context(|| format!("creating {}", traces_dir.display()))?;
    let every = crate::trace::interval_steps(0.01, base.sim.dt)?;
    let results = study::run_all(&specs, every, Some(&traces_dir), args.json)?;
    let aggs = report::aggregate(&results)?;
    let name = presets::preset_name(preset);
    let json = report::json_report(&aggs, args.seeds, args.seed, name, levels);
    let md = report::markdown(&aggs, args.seeds, args.seed, name, levels);
    let write = |file: &str, text: &str| -> CliResult<()> {
        let p = args.out.join(file);
        std::fs::write(&p, text)
            .with_context(|| format!("writing {}", p.display()))
            .map_err(CliError::from)
    };
    write(
        "report.json",
        &serde_json::to_string_pretty(&json).context("encoding JSON")?,
    )?;
    write("report.md", &md)?;
    for scen in study::SCENARIOS {
        let label = match scen {
            "nominal" => "Nominal",
            "noise" => "External noise",
            _ => "Noise and wind",
        };
        figures::scenario_figures(&args.out, &results, scen, label)?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json).context("encoding JSON")?
        );
    } else {
        print!("{md}");
        println!(
            "Wrote {}/report.md, report.json, traces/ and plots.",
            args.out.display()
        );
    }
    Ok(())
}
