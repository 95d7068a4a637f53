//! Tiled, mip-mapped texture files: OpenEXR in the layout of OpenImageIO's
//! `maketx` (one part, tiles of 64x64 by default, every level stored, level
//! sizes rounded down), written by `parvo maketx` and read back with their
//! stored levels as the pyramid.
//!
//! # The file
//!
//! - **Levels**: the chain of [`MipPyramid::level_sizes`] (`max(1, floor(w /
//!   2^d))`, OpenEXR's `ROUND_DOWN` mip-map mode), each level exactly the
//!   in-memory pyramid's of the same [`MipOptions`] once converted to the
//!   file's samples.
//! - **Samples**: linear light, as OpenEXR requires. 8 and 16-bit sRGB input
//!   is decoded to linear (exactly as the sampler decodes it); `--linear`
//!   data is written as it is (codes divided by 255 or 65535). Half
//!   ([`TxFormat::Half`], round to nearest, clamped to ±65504) or 32-bit
//!   float.
//! - **Channels**: `Y`, `Y A`, `R G B` or `R G B A`. Colour is stored
//!   premultiplied by alpha (OpenEXR's associated alpha, what OpenImageIO
//!   writes and expects); it is divided again on reading (alpha 0 gives
//!   colour 0, the pyramid's rule).
//! - **Attributes**: `wrapmodes` (OpenImageIO's names: `periodic`, `mirror`,
//!   `clamp`, `black`, u then v), `textureformat = "Plain Texture"`, and
//!   `software = "parvo maketx (box kernel)"` (or `kaiser`, `lanczos`).
//!   Compression: ZIP (16 lines), lossless.
//!
//! # Reading
//!
//! [`MipPyramid::open`] uses the stored levels of a tiled, mip-mapped file
//! (ours or OpenImageIO's) instead of building them; any other image (a
//! scan-line or single-level tiled OpenEXR included) is decoded and its
//! pyramid built. Checked before anything is allocated: one part, flat
//! (not deep) data, channels as above in half or float, tile sides powers
//! of two, mip levels rounded down (rip maps and rounded-up levels are
//! refused), level 0 within [`LoadOptions::max_bytes`] as 32-bit float.
//! Then every tile of every level must be present exactly once and decode:
//! a truncated or corrupt tile is an error that names the file, the level
//! and the tile.
//!
//! [`MipPyramid::open`] decodes the whole pyramid into memory;
//! [`MipPyramid::open_cached`] reads the header and the offset table only,
//! and the sampler then reads tiles on first touch through a bounded
//! [`TextureCache`] (see `cache`). Scenes and models load their textures
//! the second way, through [`TextureCache::global`].

mod auto;
mod cache;
mod read;
mod udim;
mod write;

use crate::error::{Error, Result};
use crate::io::LoadOptions;
use crate::mipmap::{MipKernel, MipOptions, MipPyramid};
use crate::sampling::Wrap;
use std::path::Path;

pub use cache::{CacheStats, FileStats, TextureCache};
pub(crate) use cache::{CachedFile, Tile, TiledSource};
pub(crate) use read::{read_levels, TiledFile};
pub(crate) use udim::UdimSet;
pub use udim::UDIM_TOKEN;

/// The sample type of a tiled texture file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum TxFormat {
    /// 16-bit float (OpenEXR `HALF`): 10 mantissa bits, relative error at
    /// most 2^-11, largest value 65504. `maketx`'s usual choice for colour.
    #[default]
    Half,
    /// 32-bit float (OpenEXR `FLOAT`): float pyramids stored exactly.
    Float,
}

/// How [`MipPyramid::write_tx`] writes a tiled texture file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TxOptions {
    /// Tile side in texels: a power of two from [`TxOptions::MIN_TILE`] to
    /// [`TxOptions::MAX_TILE`] (`maketx`'s default is 64).
    pub tile: u32,
    /// The file's sample type.
    pub format: TxFormat,
    /// How the levels were built: recorded in the file (`wrapmodes`,
    /// `software`); the writer does not rebuild them.
    pub mip: MipOptions,
}

impl TxOptions {
    /// Smallest tile side written.
    pub const MIN_TILE: u32 = 8;
    /// Largest tile side written.
    pub const MAX_TILE: u32 = 4096;

    /// Checks the tile size.
    pub fn check(&self) -> Result<()> {
        let t = self.tile;
        if !t.is_power_of_two() || !(Self::MIN_TILE..=Self::MAX_TILE).contains(&t) {
            return Err(Error::Parameter(format!(
                "tile size {t}: expected a power of two from {} to {}",
                Self::MIN_TILE,
                Self::MAX_TILE
            )));
        }
        Ok(())
    }
}

impl Default for TxOptions {
    fn default() -> Self {
        TxOptions {
            tile: 64,
            format: TxFormat::Half,
            mip: MipOptions::default(),
        }
    }
}

/// How the levels of a tiled OpenEXR file are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TiledLevels {
    /// One level: an ordinary image that happens to be tiled (its pyramid
    /// is built on loading).
    Single,
    /// A mip-map with level sizes rounded down: the stored levels are the
    /// pyramid.
    MipMap,
    /// A mip-map with level sizes rounded up (refused on loading).
    MipMapRoundUp,
    /// A rip-map (refused on loading).
    RipMap,
}

/// What a tiled OpenEXR file holds, read from its header.
#[derive(Clone, Debug, PartialEq)]
pub struct TiledInfo {
    /// Width of level 0 in texels.
    pub width: u32,
    /// Height of level 0 in texels.
    pub height: u32,
    /// Channels per texel once loaded (1 = Y, 2 = Y A, 3 = R G B, 4 = R G B A).
    pub channels: u8,
    /// Tile width in texels.
    pub tile_width: u32,
    /// Tile height in texels.
    pub tile_height: u32,
    /// How the levels are laid out.
    pub levels: TiledLevels,
    /// The stored level sizes, level 0 first (for a mip-map rounded down:
    /// [`MipPyramid::level_sizes`]; only level 0 for the other layouts).
    pub level_sizes: Vec<(u32, u32)>,
    /// Half if every channel is half, else float.
    pub format: TxFormat,
    /// The `wrapmodes` attribute (e.g. `periodic,periodic`), if any.
    pub wrap_modes: Option<String>,
    /// The compression method, as OpenEXR names it.
    pub compression: String,
}

impl TiledInfo {
    /// Reads a file's header: `Ok(None)` if it is not a tiled OpenEXR file
    /// (another format, or scan lines), the layout if it is one that parvo
    /// reads, an error naming the file if it is a tiled OpenEXR file with a
    /// bad or unsupported header (several parts, deep data, other channels,
    /// a tile side that is not a power of two).
    pub fn probe(path: &Path) -> Result<Option<TiledInfo>> {
        Ok(TiledFile::open(path)?.map(|f| f.info))
    }

    /// Bytes of the stored levels once loaded as 32-bit float.
    pub fn loaded_bytes(&self) -> u64 {
        self.level_sizes
            .iter()
            .map(|&(w, h)| w as u64 * h as u64 * self.channels as u64 * 4)
            .sum()
    }
}

impl MipPyramid {
    /// Loads a texture file as a pyramid: the stored levels of a tiled,
    /// mip-mapped OpenEXR file (see `parvo maketx`; their samples are
    /// linear, whatever `load.color_space` says, and `mip` is not used), or
    /// any other image decoded with `load` and its pyramid built with `mip`.
    /// Errors name the file (and, for a tiled file, the level and tile).
    pub fn open(path: &Path, load: &LoadOptions, mip: &MipOptions) -> Result<MipPyramid> {
        if let Some(file) = TiledFile::open(path)? {
            if file.info.levels != TiledLevels::Single {
                let levels = read_levels(&file, load)?;
                return MipPyramid::from_levels(levels);
            }
        }
        let image = crate::image::Image::open(path, load)?;
        MipPyramid::build(image, mip)
    }

    /// Like [`MipPyramid::open`], but a tiled, mip-mapped OpenEXR file is
    /// read lazily, tile by tile, through `cache`: only its header and offset
    /// table are read now (a truncated file is refused here), and its size
    /// is not limited by `load.max_bytes` (the cache's cap bounds its
    /// memory; `max_bytes` limits reading its levels whole, see
    /// [`MipPyramid::levels`]). A tile that cannot be read later is an error
    /// of the render that meets it ([`MipPyramid::take_error`]). A file
    /// name with `<UDIM>` in it opens a UDIM set (see `tiled::udim`). With
    /// the cache's `auto_tx` folder set, any other file is converted once
    /// into a tiled file there (see `tiled::auto`); else it loads as with
    /// [`MipPyramid::open`].
    pub fn open_cached(
        path: &Path,
        load: &LoadOptions,
        mip: &MipOptions,
        cache: &TextureCache,
    ) -> Result<MipPyramid> {
        if path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().contains(UDIM_TOKEN))
        {
            let set = UdimSet::open(path, load, mip, cache)?;
            return Ok(MipPyramid::from_external(std::sync::Arc::new(set)));
        }
        if let Some(file) = TiledFile::open(path)? {
            if file.info.levels != TiledLevels::Single {
                return open_tiled(file, load, cache);
            }
        }
        if let Some(dir) = cache.auto_tx() {
            return open_tiled(auto::convert(path, load, mip, &dir)?, load, cache);
        }
        let image = crate::image::Image::open(path, load)?;
        MipPyramid::build(image, mip)
    }

    /// Writes the pyramid as a tiled, mip-mapped OpenEXR file (the format of
    /// the module documentation), atomically. The levels must be the
    /// round-down chain of [`MipPyramid::level_sizes`] (as built).
    pub fn write_tx(&self, path: &Path, options: &TxOptions) -> Result<()> {
        write::write_tx(self, path, options)
    }
}

/// A tiled file with stored levels, through `cache`.
fn open_tiled(file: TiledFile, load: &LoadOptions, cache: &TextureCache) -> Result<MipPyramid> {
    file.check_layout()?;
    // Tile coordinates must fit the sampler's tile keys (29 bits): always
    // true of a file whose offset table fits in it, checked all the same.
    if file.levels.iter().all(|l| l.nx < 1 << 29 && l.ny < 1 << 29) {
        let source = TiledSource::new(cache.open(file), *load);
        return Ok(MipPyramid::from_external(std::sync::Arc::new(source)));
    }
    MipPyramid::from_levels(read_levels(&file, load)?)
}

/// OpenImageIO's name of a wrap mode.
pub(crate) fn wrap_name(wrap: Wrap) -> &'static str {
    match wrap {
        Wrap::Repeat => "periodic",
        Wrap::MirroredRepeat => "mirror",
        Wrap::ClampToEdge => "clamp",
        Wrap::ClampToBorder => "black",
    }
}

/// The name recorded for a reduction kernel.
pub(crate) fn kernel_name(kernel: MipKernel) -> &'static str {
    match kernel {
        MipKernel::Box => "box",
        MipKernel::Kaiser => "kaiser",
        MipKernel::Lanczos => "lanczos",
    }
}

/// The file's channel names of `channels` (1 to 4) in our order.
pub(crate) fn channel_names(channels: u8) -> &'static [&'static str] {
    match channels {
        1 => &["Y"],
        2 => &["Y", "A"],
        3 => &["R", "G", "B"],
        _ => &["R", "G", "B", "A"],
    }
}

#[cfg(test)]
mod tests;
