//! `parvo info FILE`: size, channels, bit depth, colour space, mip level
//! count and memory, from the file's header (the texels are not decoded and
//! the pyramid is not built: its size follows from the level sizes).

use crate::CliResult;
use parvo::{
    ColorSpace, Image, LoadOptions, MipPyramid, SampleFormat, TiledInfo, TiledLevels, TxFormat,
};
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `parvo info`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The image to describe.
    pub file: PathBuf,
    /// Describe the samples as linear data instead of the default rule.
    #[arg(long)]
    pub linear: bool,
}

pub fn run(args: Args) -> CliResult {
    let options = LoadOptions {
        color_space: args.linear.then_some(ColorSpace::Linear),
        ..Default::default()
    };
    let info = Image::probe(&args.file, &options)?;
    // A tiled OpenEXR header that parvo cannot use as a texture is reported, not fatal.
    let tiled = TiledInfo::probe(&args.file);
    let channels = match info.channels {
        1 => "grey",
        2 => "grey + alpha",
        3 => "RGB",
        _ => "RGBA",
    };
    let depth = match info.format {
        SampleFormat::U8 => "8-bit unsigned normalised",
        SampleFormat::U16 => "16-bit unsigned normalised",
        SampleFormat::F32 => "32-bit float",
    };
    let space = match info.color_space {
        ColorSpace::Srgb => "sRGB",
        ColorSpace::Linear => "linear",
    };
    let levels = MipPyramid::level_sizes(info.width, info.height).len();
    let base = info.byte_size();
    let pyramid = MipPyramid::byte_size_for(info.width, info.height, info.channels, info.format);
    // The `area` filter's prefix tables (MipPyramid::area_tables_byte_size).
    let texels: u64 = MipPyramid::level_sizes(info.width, info.height)
        .iter()
        .map(|&(w, h)| w as u64 * h as u64)
        .sum();
    let exact = info.format == SampleFormat::U8
        && info.channels >= 3
        && info.width.max(info.height) <= 32768;
    let area = texels * if exact { 32 } else { 64 };
    let mut lines = vec![
        format!("file:         {}", args.file.display()),
        format!("size:         {} x {}", info.width, info.height),
        format!("channels:     {} ({channels})", info.channels),
        format!("bit depth:    {depth}"),
        format!("colour space: {space}"),
        format!("mip levels:   {levels}"),
        format!("memory:       {} (level 0 only)", bytes(base)),
        format!(
            "              {} (with the pyramid, +{:.1} %)",
            bytes(pyramid),
            (pyramid - base) as f64 / base as f64 * 100.0
        ),
        format!(
            "              +{} for the area filter's prefix tables (only if sampled with it)",
            bytes(area)
        ),
    ];
    match &tiled {
        Ok(Some(t)) => lines.extend(tiled_lines(t)),
        Ok(None) => {}
        Err(e) => lines.push(format!("tiled:        not usable as a texture: {e}")),
    }
    // Printing to a closed pipe (`parvo info X | head -1`) is not an error.
    let mut stdout = std::io::stdout().lock();
    for line in lines {
        if writeln!(stdout, "{line}").is_err() {
            break;
        }
    }
    Ok(())
}

/// The lines of a tiled OpenEXR file: its tiles and stored levels.
fn tiled_lines(t: &TiledInfo) -> Vec<String> {
    let layout = match t.levels {
        TiledLevels::Single => "one level (the pyramid is built on loading)",
        TiledLevels::MipMap => "mip-mapped, sizes rounded down (the stored levels are used)",
        TiledLevels::MipMapRoundUp => "mip-mapped, sizes rounded up (not read by parvo)",
        TiledLevels::RipMap => "rip-mapped (not read by parvo)",
    };
    let format = match t.format {
        TxFormat::Half => "half",
        TxFormat::Float => "float",
    };
    let mut lines = vec![
        format!(
            "tiled:        {} x {} tiles, {format}, {}",
            t.tile_width, t.tile_height, t.compression
        ),
        format!("stored:       {layout}"),
    ];
    if let Some(w) = &t.wrap_modes {
        lines.push(format!("wrap modes:   {w}"));
    }
    if t.levels == TiledLevels::MipMap {
        lines.push(format!(
            "stored levels: {} ({} as float once loaded)",
            t.level_sizes.len(),
            bytes(t.loaded_bytes())
        ));
        for (d, (w, h)) in t.level_sizes.iter().enumerate() {
            lines.push(format!("  level {d:2}: {w:>5} x {h:<5}"));
        }
    }
    lines
}

/// `1234567` -> `"1234567 bytes (1.18 MiB)"`.
fn bytes(n: u64) -> String {
    format!("{n} bytes ({:.2} MiB)", n as f64 / (1u64 << 20) as f64)
}
