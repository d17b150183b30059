pub fn run(_f: &crate::cli::FisCommand) -> crate::error::CliResult<()> {
    Ok(())
}
