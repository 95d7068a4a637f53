//! `parvo compare A B [--mask ...] [--heatmap OUT.png]`

use crate::CliResult;
use std::path::PathBuf;

/// Arguments of `parvo compare`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// First image.
    pub a: PathBuf,
    /// Second image (the reference).
    pub b: PathBuf,
}

pub fn run(args: Args) -> CliResult {
    let _ = args;
    Err(crate::CliError::Msg("compare: not built yet".into()))
}
