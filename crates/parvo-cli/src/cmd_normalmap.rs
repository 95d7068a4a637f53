//! `parvo normalmap HEIGHT -o NORMAL.png [--strength S] [--convention gl|dx]
//! [--wrap repeat|clamp]`
//!
//! Loads HEIGHT as linear data (grey values, 0..1 for 8- and 16-bit
//! images), bakes it into a tangent-space normal map with the library's
//! `bake_normal_map` (formula in docs/normal-maps.md) and writes it
//! atomically, never over the input.

use crate::{CliError, CliResult};
use parvo::{bake_normal_map, ColorSpace, GreenAxis, Image, LoadOptions, Wrap};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Green convention on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum ConventionArg {
    /// +Y up the image (OpenGL, Blender, glTF).
    #[default]
    Gl,
    /// −Y, green flipped (DirectX, Unreal).
    Dx,
}

/// How the border is differenced.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum WrapArg {
    /// The map tiles: border texels see the opposite side.
    #[default]
    Repeat,
    /// One-sided differences at the border.
    Clamp,
}

/// Arguments of `parvo normalmap`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The height map (PNG, JPEG, EXR, HDR), read as linear data; colour
    /// images use their Rec. 709 luminance.
    pub input: PathBuf,
    /// The normal map to write (.png: 8-bit RGB; .exr: float).
    #[arg(short, long)]
    pub output: PathBuf,
    /// How many texels tall a height difference of 1 stands:
    /// n = normalize(−S dh/du, −S dh/dv, 1), in texel units.
    #[arg(long, default_value_t = 1.0)]
    pub strength: f32,
    /// Green convention of the output.
    #[arg(long, value_enum, default_value_t = ConventionArg::Gl)]
    pub convention: ConventionArg,
    /// Border handling, both axes.
    #[arg(long, value_enum, default_value_t = WrapArg::Repeat)]
    pub wrap: WrapArg,
    /// Largest decoded input size accepted, in bytes.
    #[arg(long, default_value_t = LoadOptions::DEFAULT_MAX_BYTES)]
    pub max_bytes: u64,
}

pub fn run(args: Args) -> CliResult {
    if !args.strength.is_finite() {
        return Err(CliError::Msg(format!(
            "--strength {}: expected a finite number",
            args.strength
        )));
    }
    refuse_to_overwrite(&args.input, &args.output)?;
    crate::outpath::check_output(&args.output, [])?;
    let load = LoadOptions {
        color_space: Some(ColorSpace::Linear),
        max_bytes: args.max_bytes,
    };
    let height = Image::open(&args.input, &load)?;
    let green = match args.convention {
        ConventionArg::Gl => GreenAxis::Gl,
        ConventionArg::Dx => GreenAxis::Dx,
    };
    let wrap = match args.wrap {
        WrapArg::Repeat => Wrap::Repeat,
        WrapArg::Clamp => Wrap::ClampToEdge,
    };
    let normals = bake_normal_map(&height, args.strength, green, [wrap; 2])
        .map_err(|e| CliError::Msg(format!("{}: {e}", args.input.display())))?;
    normals.save(&args.output)?;
    // A closed stdout must not turn a written file into a failure.
    let _ = writeln!(
        std::io::stdout().lock(),
        "{} x {} normal map ({}, strength {}) -> {}",
        normals.width(),
        normals.height(),
        match green {
            GreenAxis::Gl => "gl",
            GreenAxis::Dx => "dx",
        },
        args.strength,
        args.output.display()
    );
    Ok(())
}

/// Fails if `output` is the input file itself: compared by canonical path
/// (the output's folder canonicalised when the file does not exist yet), so
/// `./a/../in.png` and symbolic links are caught.
fn refuse_to_overwrite(input: &Path, output: &Path) -> CliResult {
    let input_canonical = input
        .canonicalize()
        .map_err(|e| parvo::Error::io(input, e))?;
    let out_canonical = output.canonicalize().ok().or_else(|| {
        let parent = match output.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        Some(parent.canonicalize().ok()?.join(output.file_name()?))
    });
    if out_canonical.as_deref() == Some(input_canonical.as_path()) {
        return Err(CliError::Msg(format!(
            "{}: refusing to overwrite the input {}; choose another output file",
            output.display(),
            input.display()
        )));
    }
    Ok(())
}
