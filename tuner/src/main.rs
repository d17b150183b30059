use clap::Parser;
use quadform_tuner::cli::{Cli, Command};
use quadform_tuner::commands;
use std::io::Write;

use quadform_tuner::error::{CliError, CliResult};

fn main() {
    let cli = Cli::parse();
    let result: CliResult<()> = match &cli.command {
        Command::Simulate(a) => commands::simulate::run(a),
        Command::Config(c) => commands::config::run(c),
        Command::Fis(f) => commands::fis::run(f),
        Command::Calibrate(a) => commands::calibrate::run(a),
        Command::Paper(a) => commands::paper::run(a),
        Command::Sensitivity(a) => commands::sensitivity::run(a),
        Command::Tune(a) => commands::tune::run(a),
    };
    match result {
        Ok(()) => {}
        Err(CliError::StdoutClosed) => {}
        Err(e) => {
            // A closed standard error cannot be reported anywhere: exit with the code alone.
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
            std::process::exit(e.exit_code());
        }
    }
}
