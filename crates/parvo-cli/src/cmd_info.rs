//! `parvo info FILE`

use crate::CliResult;
use std::path::PathBuf;

/// Arguments of `parvo info`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The image to describe.
    pub file: PathBuf,
}

pub fn run(args: Args) -> CliResult {
    let _ = args;
    Err(crate::CliError::Msg("info: not built yet".into()))
}
