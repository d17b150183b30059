pub fn run(_f: &crate::cli::PaperArgs) -> crate::error::CliResult<()> {
    Ok(())
}
