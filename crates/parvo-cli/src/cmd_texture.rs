//! `parvo texture KIND --size N -o OUT.png [--set key=value ...] [--seed S] [--tileable]`

use crate::CliResult;
use std::path::PathBuf;

/// Arguments of `parvo texture`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The procedural texture kind.
    pub kind: String,
    /// Output image.
    #[arg(short, long)]
    pub output: PathBuf,
}

pub fn run(args: Args) -> CliResult {
    let _ = args;
    Err(crate::CliError::Msg("texture: not built yet".into()))
}
