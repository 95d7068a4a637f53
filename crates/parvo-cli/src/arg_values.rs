//! Value parsers for command-line options: a bad value is a usage error
//! (exit code 2, from clap) that says what the option expects.

use clap::builder::{PossibleValue, PossibleValuesParser};
use parvo::{DebugView, Filter, PngCompression, RenderLimits, TextureCache};

/// Most worker threads `--threads` accepts.
pub const MAX_THREADS: u64 = 1024;
/// Most frames `--turntable` writes.
pub const MAX_FRAMES: u64 = 100_000;
/// Most renders `--repeat` runs.
pub const MAX_REPEAT: u64 = 100_000;
/// Largest `--max-texture-mib` (1 TiB).
pub const MAX_TEXTURE_MIB: u64 = 1 << 20;

/// A whole number from `lo` to `hi`; `what` names the kind of value.
fn whole(s: &str, what: &str, lo: u64, hi: u64) -> Result<u64, String> {
    let expected = format!("expected a whole number from {lo} to {hi}");
    match s.trim().parse::<u64>() {
        Ok(n) if (lo..=hi).contains(&n) => Ok(n),
        Ok(_) => Err(format!("{s} is out of range: {expected}")),
        Err(_) => Err(format!("{s} is not {what}: {expected}")),
    }
}

/// `--width`, `--height`: 1 to the largest image side.
pub fn size(s: &str) -> Result<u32, String> {
    let max = RenderLimits::default().max_side as u64;
    whole(s, "a size", 1, max).map(|n| n as u32)
}

/// `--spp`: 1 to the most samples per pixel.
pub fn spp(s: &str) -> Result<u32, String> {
    let max = RenderLimits::default().max_spp as u64;
    whole(s, "a sample count", 1, max).map(|n| n as u32)
}

/// `--crop`: `X0,Y0,X1,Y1` (checked against the frame at render time).
pub fn crop(s: &str) -> Result<parvo::Crop, String> {
    s.parse().map_err(|e: parvo::Error| e.to_string())
}

/// `--background`: `transparent`, or a linear RGB colour `R,G,B`.
pub use parvo::Background;

/// `--background`.
pub fn background(s: &str) -> Result<Background, String> {
    let expected = "expected `transparent` or a linear RGB colour R,G,B (e.g. 0.1,0.1,0.1)";
    if s.trim() == "transparent" {
        return Ok(Background::Transparent);
    }
    let parts: Vec<Option<f32>> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>().ok().filter(|v| v.is_finite()))
        .collect();
    match parts[..] {
        [Some(r), Some(g), Some(b)] => Ok(Background::Color([r, g, b])),
        _ => Err(format!("{s}: {expected}")),
    }
}

/// `--up`: the model's up axis.
pub fn up_values() -> PossibleValuesParser {
    PossibleValuesParser::new([
        PossibleValue::new("y").help("Y up (glTF, most OBJ exporters)"),
        PossibleValue::new("z").help("Z up (CAD, many OBJ and STL exporters)"),
    ])
}

/// `--threads`.
pub fn threads(s: &str) -> Result<usize, String> {
    whole(s, "a thread count", 1, MAX_THREADS).map(|n| n as usize)
}

/// `--repeat`.
pub fn repeat(s: &str) -> Result<u32, String> {
    whole(s, "a count", 1, MAX_REPEAT).map(|n| n as u32)
}

/// `--turntable`.
pub fn frames(s: &str) -> Result<u32, String> {
    whole(s, "a frame count", 1, MAX_FRAMES).map(|n| n as u32)
}

/// `--max-texture-mib`.
pub fn mib(s: &str) -> Result<u64, String> {
    whole(s, "a size in MiB", 1, MAX_TEXTURE_MIB)
}

/// `--texture-cache-mib`: 1 MiB to 1 TiB.
pub fn cache_mib(s: &str) -> Result<u64, String> {
    whole(s, "a size in MiB", 1, MAX_TEXTURE_MIB)
}

/// `--max-aniso`: a number from 1 to 1024.
pub fn max_aniso(s: &str) -> Result<f32, String> {
    let expected = "expected a number from 1 to 1024";
    match s.trim().parse::<f32>() {
        Ok(a) if (1.0..=1024.0).contains(&a) => Ok(a),
        Ok(a) if a.is_finite() => Err(format!("{s} is out of range: {expected}")),
        _ => Err(format!("{s} is not a ratio: {expected}")),
    }
}

/// What each filter does, one line each, for `--help`.
fn filter_legend(f: Filter) -> &'static str {
    match f {
        Filter::Nearest => "the nearest texel of level 0 (blocky, aliases when minified)",
        Filter::Bilinear => "4 texels of level 0 (smooth up close, aliases when minified)",
        Filter::Trilinear => {
            "bilinear on the two nearest mip levels (the scenes' and models' default)"
        }
        Filter::Fpa => "footprint assembly: up to --max-aniso trilinear probes along the footprint",
        Filter::Ewa => "elliptical weighted average: a Gaussian over the footprint ellipse",
        Filter::Area => "the exact box integral over the footprint, from prefix sums",
    }
}

/// What each debug view shows, one line each (docs/debugging.md).
fn debug_legend(d: DebugView) -> &'static str {
    match d {
        DebugView::Off => "the shaded image (default)",
        DebugView::MipLevel => {
            "the mip level read: grey 0, blue 1, cyan 2, green 3, yellow 4, orange 5, red 6, purple 7+"
        }
        DebugView::Anisotropy => {
            "the footprint's axis ratio: black 1 (round), purple 2, orange 4-8, pale yellow 16+"
        }
        DebugView::Uv => "the texture coordinates: red = fract(u), green = fract(v)",
        DebugView::Normals => "the shading normal in world space: n / 2 + 1/2 as RGB",
    }
}

/// `--filter`: the library's filter names, each with its legend.
pub fn filter_values() -> PossibleValuesParser {
    PossibleValuesParser::new(
        Filter::ALL
            .into_iter()
            .map(|f| PossibleValue::new(f.name()).help(filter_legend(f))),
    )
}

/// `--debug`: the library's debug views, each with its legend.
pub fn debug_values() -> PossibleValuesParser {
    PossibleValuesParser::new(
        DebugView::ALL
            .into_iter()
            .map(|d| PossibleValue::new(d.name()).help(debug_legend(d))),
    )
}

/// `--png-compression`: the library's levels.
pub fn png_compression_values() -> PossibleValuesParser {
    PossibleValuesParser::new(PngCompression::ALL.into_iter().map(|c| c.name()))
}

/// `--texture-cache-mib` of the commands that render many scenes in one
/// process (`parvo serve`, `parvo batch`): one cap for the one cache.
#[derive(clap::Args, Debug)]
pub struct SharedCacheCap {
    /// Memory cap of the texture cache that every scene shares, in MiB
    /// (tiled, mip-mapped files are read through it tile by tile;
    /// docs/textures-tiled.md). Scenes' own `[texture_cache] max_mib` is
    /// not applied here: one scene's cap would change the others'.
    #[arg(long, value_name = "MIB", default_value_t = TextureCache::DEFAULT_CAPACITY >> 20, value_parser = cache_mib)]
    pub texture_cache_mib: u64,
}

impl SharedCacheCap {
    /// Sets the process's cache to this cap.
    pub fn apply(&self) {
        TextureCache::global().set_capacity(self.texture_cache_mib.saturating_mul(1 << 20));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_say_what_is_wrong() {
        assert_eq!(size("64"), Ok(64));
        assert_eq!(size("32768"), Ok(32768));
        assert_eq!(
            size("-5").unwrap_err(),
            "-5 is not a size: expected a whole number from 1 to 32768"
        );
        assert_eq!(
            size("0").unwrap_err(),
            "0 is out of range: expected a whole number from 1 to 32768"
        );
        assert!(size("32769").unwrap_err().contains("out of range"));
        assert!(size("1.5").unwrap_err().contains("not a size"));
        assert!(size("99999999999999999999999").is_err());
    }

    #[test]
    fn other_counts_have_their_ranges() {
        assert_eq!(spp("4096"), Ok(4096));
        assert!(spp("4097").unwrap_err().contains("1 to 4096"));
        assert!(threads("0").is_err());
        assert_eq!(threads("2"), Ok(2));
        assert!(repeat("0").is_err());
        assert!(frames("0").is_err());
        assert_eq!(mib("1"), Ok(1));
        assert_eq!(max_aniso("16"), Ok(16.0));
        assert!(max_aniso("0.5").unwrap_err().contains("out of range"));
        assert!(max_aniso("nan").unwrap_err().contains("not a ratio"));
        assert!(max_aniso("inf").is_err());
    }
}
