//! `quadform calibrate`: the noise scales of the paper-level noise (design §7), by bisection on
//! the PID's formation z steady-state error (the paper's Tables 7 and 9).

use quadform_model::{Named, Preset};

use crate::cli::exit::CliResult;
use crate::cli::CalibrateArgs;
use quadform_tuner::study::calibrate::{calibrate, paper_targets, Search};

pub fn run(args: &CalibrateArgs) -> CliResult<()> {
    let base = Preset::Paper.scenario()?;
    let search = Search {
        iterations: args.iterations,
        max_scale: args.max_scale,
    };
    for target in paper_targets() {
        let c = calibrate(&base, &target, search, |line| eprintln!("{line}"))?;
        let fmt =
            |v: Option<f64>| v.map_or("lost or grounded".to_string(), |v| format!("{v:.4} m"));
        let [(lo, at_lo), (hi, at_hi)] = c.bracket;
        crate::outln!(
            "{}-paper: noise_scale = {} gives PID formation z SSE {:.4} m (target {} m; \
             final bracket [{lo}: {}, {hi}: {}])",
            target.kind.name(),
            c.scale,
            c.sse,
            target.sse,
            fmt(at_lo),
            fmt(at_hi)
        )?;
    }
    Ok(())
}
