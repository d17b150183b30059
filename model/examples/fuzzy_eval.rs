//! Evaluates the fuzzy system of design §3.1 on `e,de` rows from stdin (CSV, header optional) and
//! prints `e,de,kp,kd,alpha` (shortest round-trip floats), so other tools can compare.
//!
//! The paper system by default. Options change both inputs' membership functions:
//! `--centers c1,c2,c3,c4,c5`, `--width W`, `--overlap O`, `--shift S`; `--out-centers
//! c1,c2,c3,c4,c5` moves the output term centers of all three outputs.
//!
//! ```sh
//! printf 'e,de\n0.5,-1\n' | cargo run -q -p quadform-model --example fuzzy_eval
//! ```

use std::error::Error;
use std::io::{self, BufRead, BufWriter, Write};

use quadform_model::fuzzy::{FuzzySystem, InputMf, OutputMfs, RuleSet};

fn five(flag: &str, value: &str) -> Result<[f64; 5], Box<dyn Error>> {
    let c: Vec<f64> = value
        .split(',')
        .map(|s| s.trim().parse())
        .collect::<Result<_, _>>()?;
    c.try_into()
        .map_err(|_| format!("{flag} needs five comma-separated numbers").into())
}

fn parse_args() -> Result<(InputMf, OutputMfs), Box<dyn Error>> {
    let mut mf = InputMf::default();
    let mut out = OutputMfs::default();
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let value = args.next().ok_or_else(|| format!("{flag} needs a value"))?;
        match flag.as_str() {
            "--centers" => mf.centers = five(&flag, &value)?,
            "--out-centers" => {
                let c = five(&flag, &value)?;
                out = OutputMfs {
                    kp: c,
                    kd: c,
                    alpha: c,
                };
            }
            "--width" => mf.width = value.parse()?,
            "--overlap" => mf.overlap = value.parse()?,
            "--shift" => mf.shift = value.parse()?,
            _ => return Err(format!("unknown option {flag}").into()),
        }
    }
    Ok((mf, out))
}

fn main() -> Result<(), Box<dyn Error>> {
    let (mf, out) = parse_args()?;
    let sys = FuzzySystem::new(&mf, &mf, &RuleSet::default())?.with_outputs(&out)?;
    let stdin = io::stdin();
    let mut out = BufWriter::new(io::stdout().lock());
    writeln!(out, "e,de,kp,kd,alpha")?;
    for (n, line) in stdin.lock().lines().enumerate() {
        let line = line?;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let parsed = match fields[..] {
            [e, de] => e
                .parse::<f64>()
                .and_then(|e| de.parse::<f64>().map(|de| (e, de)))
                .ok(),
            _ => None,
        };
        let Some((e, de)) = parsed else {
            if n == 0 {
                continue; // a header
            }
            return Err(format!(
                "line {}: expected `e,de` (two numbers), found `{line}`",
                n + 1
            )
            .into());
        };
        let [kp, kd, alpha] = sys.eval(e, de);
        writeln!(out, "{e},{de},{kp},{kd},{alpha}")?;
    }
    out.flush()?;
    Ok(())
}
