//! `quadform fis export | eval | surface`: a channel's fuzzy inference system as MATLAB
//! `.fis` / FuzzyLite `.fll`, evaluated on a grid, or drawn as a control surface.

use quadform_model::Named;
use std::path::{Path, PathBuf};

use anyhow::Context;
use quadform_model::fuzzy::{fis, fll, FuzzySystem, Mamdani};
use quadform_model::Channel;

use quadform_model::fuzzy::FisFormat;
use quadform_model::Preset;

use crate::cli::exit::{CliError, CliResult};
use crate::cli::FisCommand;
use quadform_tuner::setup;

pub fn run(cmd: &FisCommand) -> CliResult<()> {
    match cmd {
        FisCommand::Export {
            channel,
            format,
            config,
            out,
        } => {
            let m = channel_system(config.as_deref(), *channel)?.to_mamdani();
            let text = match format {
                FisFormat::Fis => fis::to_string(&m),
                FisFormat::Fll => fll::to_string(&m),
            };
            write_out(out.as_ref(), text.as_bytes())
        }
        FisCommand::Eval {
            channel,
            file,
            grid,
            config,
            out,
        } => {
            let points = read_grid(grid)?;
            let mut csv_out = csv::Writer::from_writer(Vec::new());
            let eval: Box<dyn Fn(f64, f64) -> CliResult<[f64; 3]>> = match (channel, file) {
                (Some(ch), _) => {
                    let sys = channel_system(config.as_deref(), *ch)?;
                    Box::new(move |e, de| Ok(sys.eval(e, de)))
                }
                (None, Some(path)) => {
                    let m = load_fis(path)?;
                    if m.inputs.len() != 2 || m.outputs.len() != 3 {
                        return Err(CliError::usage(format!(
                            "{}: expected 2 inputs and 3 outputs (e, de → kp, kd, alpha), found {} and {}",
                            path.display(),
                            m.inputs.len(),
                            m.outputs.len()
                        )));
                    }
                    Box::new(move |e, de| {
                        let v = m
                            .eval(&[e, de])
                            .map_err(|e| CliError::Runtime(anyhow::anyhow!(e)))?;
                        Ok([v[0], v[1], v[2]])
                    })
                }
                (None, None) => return Err(CliError::usage("fis eval needs --channel or --file")),
            };
            csv_out
                .write_record(["e", "de", "kp", "kd", "alpha"])
                .context("writing CSV")?;
            for (e, de) in points {
                let [kp, kd, alpha] = eval(e, de)?;
                csv_out
                    .write_record([e, de, kp, kd, alpha].map(|v| v.to_string()))
                    .context("writing CSV")?;
            }
            let bytes = csv_out.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
            write_out(out.as_ref(), &bytes)
        }
        FisCommand::Surface {
            channel,
            out,
            config,
        } => {
            let sys = channel_system(config.as_deref(), *channel)?;
            quadform_plot::surface::fis_surface(out, &sys, channel.name())
                .map_err(|e| CliError::Runtime(e.into()))?;
            eprintln!("wrote {}", out.display());
            Ok(())
        }
    }
}

/// The fuzzy system of `ch` in the scenario (defaults, or a TOML file).
fn channel_system(config: Option<&Path>, ch: Channel) -> CliResult<FuzzySystem> {
    let s = match config {
        Some(p) => setup::load_config(p, Preset::DEFAULT)?,
        None => Preset::DEFAULT.scenario()?,
    };
    let f = s.fuzzy.get(ch);
    FuzzySystem::new(&f.e_mf, &f.de_mf, &f.rules)
        .and_then(|sys| sys.with_outputs(&f.out_mf))
        .map_err(|e| CliError::Config(e.within(&format!("fuzzy.{ch}"))))
}

/// Reads a `.fis` or `.fll` file; the format follows the extension.
pub fn load_fis(path: &Path) -> CliResult<Mamdani> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {}", path.display()))
        .map_err(|e| CliError::usage(format!("{e:#}")))?;
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let parsed = match ext.as_str() {
        "fis" => fis::parse(&text),
        "fll" => fll::parse(&text),
        _ => {
            return Err(CliError::usage(format!(
                "{}: expected a .fis or .fll file",
                path.display()
            )))
        }
    };
    parsed.map_err(|e| CliError::usage(format!("{}: {e}", path.display())))
}

/// Reads the `e,de` grid (a header row is optional).
fn read_grid(path: &Path) -> CliResult<Vec<(f64, f64)>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("reading {}", path.display()))
        .map_err(|e| CliError::usage(format!("{e:#}")))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut out = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| CliError::usage(format!("{}: {e}", path.display())))?;
        if rec.len() < 2 {
            return Err(CliError::usage(format!(
                "{}:{}: expected two columns e,de",
                path.display(),
                i + 1
            )));
        }
        let (a, b) = (rec[0].parse::<f64>(), rec[1].parse::<f64>());
        match (a, b) {
            (Ok(e), Ok(de)) => out.push((e, de)),
            _ if i == 0 => continue, // header
            _ => {
                return Err(CliError::usage(format!(
                    "{}:{}: expected two numbers e,de, found `{}`",
                    path.display(),
                    i + 1,
                    rec.iter().collect::<Vec<_>>().join(",")
                )))
            }
        }
    }
    Ok(out)
}

fn write_out(out: Option<&PathBuf>, bytes: &[u8]) -> CliResult<()> {
    match out {
        Some(p) => {
            quadform_output::write(p, bytes).with_context(|| format!("writing {}", p.display()))?
        }
        None => crate::cli::exit::emit(format_args!("{}", String::from_utf8_lossy(bytes)))?,
    }
    Ok(())
}
