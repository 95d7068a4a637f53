//! `parvo mipmap INPUT [-o DIR] [--sheet OUT.png] [--kernel box|kaiser|lanczos]
//! [--linear] [--wrap repeat|mirror|clamp] [--alpha-coverage T]`
//!
//! Builds the pyramid with the library and writes DIR/level-00.png,
//! level-01.png, ... (`.exr` for float input), one line per level, and/or
//! the whole pyramid on one image ([`sheet::contact_sheet`]: level 0 on
//! the left, the smaller levels stacked to its right).

mod sheet;

use crate::{CliError, CliResult};
use parvo::{
    ColorSpace, Image, LoadOptions, MipKernel, MipOptions, MipPyramid, SampleFormat, Wrap,
};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Reduction kernel on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum KernelArg {
    /// The lecture's 2x2 box (polyphase 3-tap box on odd sizes).
    #[default]
    Box,
    /// Kaiser-windowed sinc (alpha 4, 3 lobes).
    Kaiser,
    /// Lanczos-3.
    Lanczos,
}

/// Wrap mode for the sinc kernels' taps beyond the border.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum WrapArg {
    /// Tile (GL_REPEAT).
    #[default]
    Repeat,
    /// Tile mirrored (GL_MIRRORED_REPEAT).
    Mirror,
    /// Repeat the edge texels (GL_CLAMP_TO_EDGE).
    Clamp,
}

/// Arguments of `parvo mipmap`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The input image (PNG, JPEG, EXR, HDR).
    pub input: PathBuf,
    /// Output folder for level-00.png, level-01.png, ... (created if missing).
    #[arg(short, long, required_unless_present = "sheet")]
    pub output: Option<PathBuf>,
    /// Also (or only) write the whole pyramid on one image (.png or .exr):
    /// level 0 on the left, levels 1, 2, ... stacked top to bottom to its
    /// right, uncovered texels black (transparent with alpha).
    #[arg(long, value_name = "OUT")]
    pub sheet: Option<PathBuf>,
    /// Reduction kernel.
    #[arg(long, value_enum, default_value_t = KernelArg::Box)]
    pub kernel: KernelArg,
    /// Treat the samples as linear data (heights, normals, masks) instead of
    /// the default rule (integer images sRGB, float images linear).
    #[arg(long)]
    pub linear: bool,
    /// Wrap mode for the sinc kernels' taps beyond the border, both axes (the
    /// box never reads beyond the border).
    #[arg(long, value_enum, default_value_t = WrapArg::Repeat)]
    pub wrap: WrapArg,
    /// Keep the fraction of texels with alpha >= T the same on every level.
    #[arg(long, value_name = "T")]
    pub alpha_coverage: Option<f32>,
    /// Largest decoded input size accepted, in bytes.
    #[arg(long, default_value_t = LoadOptions::DEFAULT_MAX_BYTES)]
    pub max_bytes: u64,
}

/// The pyramid options of the command line's `--kernel`, `--wrap` (both
/// axes) and `--alpha-coverage` (`parvo mipmap` and `parvo maketx`).
pub fn mip_options(kernel: KernelArg, wrap: WrapArg, alpha_coverage: Option<f32>) -> MipOptions {
    let wrap = match wrap {
        WrapArg::Repeat => Wrap::Repeat,
        WrapArg::Mirror => Wrap::MirroredRepeat,
        WrapArg::Clamp => Wrap::ClampToEdge,
    };
    MipOptions {
        kernel: match kernel {
            KernelArg::Box => MipKernel::Box,
            KernelArg::Kaiser => MipKernel::Kaiser,
            KernelArg::Lanczos => MipKernel::Lanczos,
        },
        wrap: [wrap; 2],
        alpha_coverage,
    }
}

pub fn run(args: Args) -> CliResult {
    if let Some(t) = args.alpha_coverage {
        if !(t > 0.0 && t <= 1.0) {
            return Err(CliError::Msg(format!(
                "--alpha-coverage {t}: expected a threshold in (0, 1]"
            )));
        }
    }
    let load = LoadOptions {
        color_space: args.linear.then_some(ColorSpace::Linear),
        max_bytes: args.max_bytes,
    };
    let base = Image::open(&args.input, &load)?;
    let ext = match base.format() {
        SampleFormat::F32 => "exr",
        _ => "png",
    };
    let sizes = MipPyramid::level_sizes(base.width(), base.height());
    let mut paths: Vec<PathBuf> = match &args.output {
        Some(dir) => (0..sizes.len())
            .map(|d| dir.join(format!("level-{d:02}.{ext}")))
            .collect(),
        None => Vec::new(),
    };
    if let Some(sheet) = &args.sheet {
        paths.push(sheet.clone());
    }
    refuse_to_overwrite(&args.input, &paths)?;

    let options = mip_options(args.kernel, args.wrap, args.alpha_coverage);
    if let Some(dir) = &args.output {
        std::fs::create_dir_all(dir).map_err(|e| parvo::Error::io(dir, e))?;
    }
    let pyramid = MipPyramid::build(base, &options)?;
    // A closed stdout (`parvo mipmap ... | head -1`) must not stop the writing.
    let mut stdout = std::io::stdout().lock();
    if args.output.is_some() {
        for (d, (level, path)) in pyramid.levels().iter().zip(&paths).enumerate() {
            level.save(path)?;
            let _ = writeln!(
                stdout,
                "level {d:2}: {:>5} x {:<5} {}",
                level.width(),
                level.height(),
                path.display()
            );
        }
    }
    if let Some(path) = &args.sheet {
        let sheet = sheet::contact_sheet(&pyramid)?;
        sheet.save(path)?;
        let _ = writeln!(
            stdout,
            "sheet   : {:>5} x {:<5} {} ({} levels)",
            sheet.width(),
            sheet.height(),
            path.display(),
            pyramid.level_count()
        );
    }
    Ok(())
}

/// Fails if any output path is the input file itself (compared by canonical
/// path, so `./a/../in.png` and symbolic links are caught).
pub(crate) fn refuse_to_overwrite(input: &Path, outputs: &[PathBuf]) -> CliResult {
    let input_canonical = input
        .canonicalize()
        .map_err(|e| parvo::Error::io(input, e))?;
    for out in outputs {
        if let Ok(c) = out.canonicalize() {
            if c == input_canonical {
                return Err(CliError::Msg(format!(
                    "{}: refusing to overwrite the input {}; choose another output folder",
                    out.display(),
                    input.display()
                )));
            }
        }
    }
    Ok(())
}
