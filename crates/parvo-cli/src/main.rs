//! The `parvo` command-line tool: arguments -> library -> files and exit codes.

use clap::{Parser, Subcommand};
use std::process::ExitCode;

mod arg_values;
mod cmd_batch;
mod cmd_compare;
mod cmd_info;
mod cmd_maketx;
mod cmd_mipmap;
mod cmd_normalmap;
mod cmd_render;
mod cmd_serve;
mod cmd_texture;
mod mask;
mod outpath;
mod sniff;

/// parvo: a fast, deterministic CPU renderer and texture toolkit.
///
/// With no command, renders the default showcase scene to showcase.png in
/// the current folder (and says where on stderr).
///
/// Exit codes: 0 success, 1 bad input (a file, a scene field, a limit, an
/// output that cannot be written), 2 a usage error (an unknown option or a
/// bad option value).
#[derive(Parser, Debug)]
#[command(name = "parvo", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Build a mip pyramid and write each level as an image.
    Mipmap(cmd_mipmap::Args),
    /// Write a tiled, mip-mapped OpenEXR texture (as OpenImageIO's maketx).
    Maketx(cmd_maketx::Args),
    /// Print an image's size, channels, bit depth, colour space and memory.
    Info(cmd_info::Args),
    /// Render a scene file (or a model) to PNG or EXR.
    Render(cmd_render::Args),
    /// Bake a procedural texture to an image.
    Texture(cmd_texture::Args),
    /// Compare two images: PSNR (sRGB and linear), SSIM, max error, heat map.
    Compare(cmd_compare::Args),
    /// Bake a height map into a tangent-space normal map.
    Normalmap(cmd_normalmap::Args),
    /// Render a jobs file (TOML, docs/batch.md) into a folder, on all cores.
    Batch(cmd_batch::Args),
    /// Serve the web explorer: pick a scene, change filters, inspect pixels.
    Serve(cmd_serve::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // `PARVO_SIMD=0` selects the portable paths (bit-identical, for A/B timing).
    parvo::set_simd(std::env::var("PARVO_SIMD").map_or(true, |v| v != "0"));
    let result = match cli.command {
        Some(Command::Mipmap(a)) => cmd_mipmap::run(a),
        Some(Command::Maketx(a)) => cmd_maketx::run(a),
        Some(Command::Info(a)) => cmd_info::run(a),
        Some(Command::Render(a)) => cmd_render::run(a),
        Some(Command::Texture(a)) => cmd_texture::run(a),
        Some(Command::Compare(a)) => cmd_compare::run(a),
        Some(Command::Normalmap(a)) => cmd_normalmap::run(a),
        Some(Command::Batch(a)) => cmd_batch::run(a),
        Some(Command::Serve(a)) => cmd_serve::run(a),
        None => cmd_render::run_default(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("parvo: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Errors of the CLI: the library's, or the CLI's own.
#[derive(Debug)]
pub enum CliError {
    /// From the library.
    Lib(parvo::Error),
    /// A message of the CLI's own.
    Msg(String),
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CliError::Lib(e) => write!(f, "{e}"),
            CliError::Msg(m) => write!(f, "{m}"),
        }
    }
}

impl From<parvo::Error> for CliError {
    fn from(e: parvo::Error) -> Self {
        CliError::Lib(e)
    }
}

/// Result of a subcommand.
pub type CliResult = Result<(), CliError>;
