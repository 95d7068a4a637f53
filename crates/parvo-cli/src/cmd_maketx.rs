//! `parvo maketx IN -o OUT.exr [--tile 64] [--kernel box|kaiser|lanczos]
//! [--wrap repeat|mirror|clamp] [--linear] [--format half|float]
//! [--alpha-coverage T]`
//!
//! Builds the pyramid with the library (the same levels as `parvo mipmap`
//! and the renderer's, for the same options) and writes it as a tiled,
//! mip-mapped OpenEXR file that OpenImageIO and the OpenEXR tools read as a
//! texture (docs/textures-tiled.md). One line per level on stdout.

use crate::cmd_mipmap::{mip_options, refuse_to_overwrite, KernelArg, WrapArg};
use crate::{CliError, CliResult};
use parvo::{ColorSpace, Image, LoadOptions, MipPyramid, TxFormat, TxOptions};
use std::io::Write;
use std::path::PathBuf;

/// Sample type of the file.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum FormatArg {
    /// 16-bit float (relative error at most 2^-11).
    #[default]
    Half,
    /// 32-bit float (float input stored exactly).
    Float,
}

/// Arguments of `parvo maketx`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The input image (PNG, JPEG, EXR, HDR).
    pub input: PathBuf,
    /// The texture file to write (.exr: tiled, mip-mapped OpenEXR).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Tile side in texels, a power of two from 8 to 4096.
    #[arg(long, default_value_t = 64)]
    pub tile: u32,
    /// Reduction kernel.
    #[arg(long, value_enum, default_value_t = KernelArg::Box)]
    pub kernel: KernelArg,
    /// Wrap mode, both axes: the sinc kernels' taps beyond the border, and
    /// the file's `wrapmodes` attribute.
    #[arg(long, value_enum, default_value_t = WrapArg::Repeat)]
    pub wrap: WrapArg,
    /// Treat the samples as linear data (heights, normals, masks): written
    /// as they are, not decoded from sRGB.
    #[arg(long)]
    pub linear: bool,
    /// Sample type of the file.
    #[arg(long, value_enum, default_value_t = FormatArg::Half)]
    pub format: FormatArg,
    /// Keep the fraction of texels with alpha >= T the same on every level.
    #[arg(long, value_name = "T")]
    pub alpha_coverage: Option<f32>,
    /// Largest decoded input size accepted, in bytes.
    #[arg(long, default_value_t = LoadOptions::DEFAULT_MAX_BYTES)]
    pub max_bytes: u64,
}

pub fn run(args: Args) -> CliResult {
    let ext = args
        .output
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if ext.as_deref() != Some("exr") {
        return Err(CliError::Msg(format!(
            "{}: parvo maketx writes tiled OpenEXR; name the output .exr \
             (tiled TIFF .tx is not written, see docs/textures-tiled.md)",
            args.output.display()
        )));
    }
    refuse_to_overwrite(&args.input, std::slice::from_ref(&args.output))?;
    let mip = mip_options(args.kernel, args.wrap, args.alpha_coverage);
    let options = TxOptions {
        tile: args.tile,
        format: match args.format {
            FormatArg::Half => TxFormat::Half,
            FormatArg::Float => TxFormat::Float,
        },
        mip,
    };
    options
        .check()
        .map_err(|e| CliError::Msg(format!("--tile: {e}")))?;
    let load = LoadOptions {
        color_space: args.linear.then_some(ColorSpace::Linear),
        max_bytes: args.max_bytes,
    };
    let base = Image::open(&args.input, &load)?;
    let pyramid = MipPyramid::build(base, &mip)?;
    pyramid.write_tx(&args.output, &options)?;
    // A closed stdout (`parvo maketx ... | head -1`) is not an error.
    let mut stdout = std::io::stdout().lock();
    let _ = writeln!(
        stdout,
        "{}: {} levels, {t}x{t} tiles, {}",
        args.output.display(),
        pyramid.level_count(),
        match options.format {
            TxFormat::Half => "half",
            TxFormat::Float => "float",
        },
        t = options.tile
    );
    for (d, level) in pyramid.levels().iter().enumerate() {
        let _ = writeln!(
            stdout,
            "level {d:2}: {:>5} x {:<5}",
            level.width(),
            level.height()
        );
    }
    Ok(())
}
