//! `quadform`: the command line over the quadform libraries.

mod cli;

use std::io::Write;

use clap::Parser;

use cli::exit::CliError;

fn main() {
    let parsed = cli::Cli::parse();
    match cli::run(&parsed) {
        Ok(()) | Err(CliError::StdoutClosed) => {}
        Err(e) => {
            // A closed standard error cannot be reported anywhere: exit with the code alone.
            let _ = writeln!(std::io::stderr(), "error: {e:#}");
            std::process::exit(e.exit_code());
        }
    }
}
