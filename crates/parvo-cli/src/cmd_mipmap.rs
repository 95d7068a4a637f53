//! `parvo mipmap INPUT -o DIR [--kernel box|kaiser|lanczos] [--linear]`

use crate::CliResult;
use std::path::PathBuf;

/// Arguments of `parvo mipmap`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The input image (PNG, JPEG, EXR, HDR).
    pub input: PathBuf,
    /// Output folder for level-00.png, level-01.png, ...
    #[arg(short, long)]
    pub output: PathBuf,
}

pub fn run(args: Args) -> CliResult {
    let _ = args;
    Err(crate::CliError::Msg("mipmap: not built yet".into()))
}
