//! `skyhook model FILE` (being built in issue 2).
use std::process::ExitCode;

/// Arguments of `skyhook model`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Vehicle model file (JSON, SI units).
    pub file: std::path::PathBuf,
}

/// Run `skyhook model`.
pub fn run(_args: Args) -> anyhow::Result<ExitCode> {
    anyhow::bail!("`skyhook model` is not built yet")
}
