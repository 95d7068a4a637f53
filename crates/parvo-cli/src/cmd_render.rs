//! `parvo render SCENE -o OUT.png|OUT.exr [...]`, and the default scene.

use crate::CliResult;
use std::path::PathBuf;

/// Arguments of `parvo render`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The scene file (TOML).
    pub scene: PathBuf,
    /// Output image (.png or .exr).
    #[arg(short, long)]
    pub output: PathBuf,
}

pub fn run(args: Args) -> CliResult {
    let _ = args;
    Err(crate::CliError::Msg("render: not built yet".into()))
}

pub fn run_default() -> CliResult {
    Err(crate::CliError::Msg("render: not built yet".into()))
}
