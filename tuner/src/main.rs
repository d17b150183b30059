use clap::Parser;
use quadform_tuner::cli::{Cli, Command};
use quadform_tuner::commands;
use quadform_tuner::error::CliResult;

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
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(e.exit_code());
    }
}
