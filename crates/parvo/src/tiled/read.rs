//! Reading a tiled OpenEXR file: its header and offset table checked, then
//! any tile read on its own (a positioned read of its chunk, decompressed
//! and converted to straight-alpha linear float), for the texture cache or
//! for all levels at once.

use super::{channel_names, TiledInfo, TiledLevels, TxFormat};
use crate::color::ColorSpace;
use crate::error::{Error, Result};
use crate::image::{Image, TexelData};
use crate::io::LoadOptions;
use exr::block::chunk::{Chunk, CompressedBlock};
use exr::block::UncompressedBlock;
use exr::meta::attribute::{LevelMode, SampleType};
use exr::meta::header::Header;
use exr::meta::{BlockDescription, MetaData};
use exr::prelude::f16;
use rayon::prelude::*;
use std::cell::Cell;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::rc::Rc;

/// OpenEXR's magic number, the first four bytes of every file.
const MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// Largest tile side read (the format allows any; parvo's cache needs powers of two).
const MAX_TILE_SIDE: usize = 1 << 16;

/// Bytes before a single-part tile chunk's data: tile x, tile y, level x,
/// level y and the data's size, five little-endian `i32`s.
const CHUNK_HEAD: usize = 20;

/// The tiles of one stored level.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct LevelTiles {
    /// Level size in texels.
    pub(crate) w: u32,
    pub(crate) h: u32,
    /// Tiles across and down.
    pub(crate) nx: u32,
    pub(crate) ny: u32,
    /// Index of the level's first tile among all of the file's tiles.
    pub(crate) first: usize,
}

/// One decoded tile: straight-alpha linear float samples, `w x h` texels of
/// the file's channels in our order, rows `w` texels apart (edge tiles are
/// smaller than the file's tile size).
#[derive(Debug)]
pub(crate) struct TileData {
    pub(crate) w: u32,
    pub(crate) samples: Box<[f32]>,
    /// Bytes of the compressed chunk read from the file.
    pub(crate) file_bytes: u64,
}

/// An open tiled OpenEXR file: its header read and checked, and the offset
/// of every tile's chunk, so that any tile can be read on its own (reads
/// take `&self`: they are positioned, and may run on many threads at once).
pub(crate) struct TiledFile {
    pub(crate) info: TiledInfo,
    pub(crate) path: PathBuf,
    file: File,
    meta: MetaData,
    /// Which of our channels each of the file's (sorted) channels fills.
    ours: Vec<usize>,
    /// The stored levels' tiles (one level unless the file is a mip-map).
    pub(crate) levels: Vec<LevelTiles>,
    /// Each tile's chunk offset, in the order of `levels` (level, row, column).
    offsets: Vec<u64>,
}

fn bad(path: &Path, message: impl std::fmt::Display) -> Error {
    Error::decoding(path, message.to_string())
}

/// Runs a call into the OpenEXR decoder: its errors and its panics (an
/// `assert!` met on corrupt data) become messages.
fn guarded<T>(f: impl FnOnce() -> exr::error::Result<T>) -> std::result::Result<T, String> {
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)) {
        Ok(Ok(v)) => Ok(v),
        Ok(Err(e)) => Err(e.to_string()),
        Err(_) => Err("the OpenEXR decoder failed on it".into()),
    }
}

/// A reader that counts the bytes it hands out: where the header ended
/// (the exr crate reads the header without reading ahead of it).
struct Counted<R> {
    inner: R,
    at: Rc<Cell<u64>>,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.at.set(self.at.get() + n as u64);
        Ok(n)
    }
}

impl<R: std::io::Seek> std::io::Seek for Counted<R> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        let p = self.inner.seek(pos)?;
        self.at.set(p);
        Ok(p)
    }
}

/// Reads exactly `buf.len()` bytes at `offset` (a positioned read: no shared
/// file position, so concurrent reads need no lock).
fn read_at(file: &File, offset: u64, buf: &mut [u8]) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        std::os::unix::fs::FileExt::read_exact_at(file, buf, offset)
    }
    #[cfg(windows)]
    {
        let mut done = 0;
        while done < buf.len() {
            let n = std::os::windows::fs::FileExt::seek_read(
                file,
                &mut buf[done..],
                offset + done as u64,
            )?;
            if n == 0 {
                return Err(std::io::ErrorKind::UnexpectedEof.into());
            }
            done += n;
        }
        Ok(())
    }
    #[cfg(not(any(unix, windows)))]
    {
        use std::io::{Seek, SeekFrom};
        let mut f = file.try_clone()?;
        f.seek(SeekFrom::Start(offset))?;
        f.read_exact(buf)
    }
}

impl TiledFile {
    /// Opens `path` if it is a tiled OpenEXR file (`Ok(None)` for any other
    /// file, and for one whose header does not parse: the image decoder
    /// then reports it), checking its header and its offset table (every
    /// tile's chunk must start after the table and before the end of the
    /// file: a truncated file is refused here, naming its first missing tile).
    pub(crate) fn open(path: &Path) -> Result<Option<TiledFile>> {
        let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
        let mut magic = [0u8; 4];
        if file.read_exact(&mut magic).is_err() || magic != MAGIC {
            return Ok(None);
        }
        let file = File::open(path).map_err(|e| Error::io(path, e))?;
        let file_len = file.metadata().map_err(|e| Error::io(path, e))?.len();
        let at = Rc::new(Cell::new(0u64));
        let counted = Counted {
            inner: file.try_clone().map_err(|e| Error::io(path, e))?,
            at: at.clone(),
        };
        let Ok(reader) = guarded(|| exr::block::read(counted, false)) else {
            return Ok(None);
        };
        let table_at = at.get();
        let meta = reader.into_meta_data();
        let headers = &meta.headers;
        let Some(header) = headers.first() else {
            return Ok(None);
        };
        let BlockDescription::Tiles(tiles) = header.blocks else {
            return Ok(None);
        };
        if headers.len() > 1 {
            return Err(bad(
                path,
                format!(
                    "a tiled OpenEXR file of {} parts: parvo reads single-part texture files",
                    headers.len()
                ),
            ));
        }
        if header.deep {
            return Err(bad(path, "deep OpenEXR data: not a texture"));
        }
        let (tw, th) = (tiles.tile_size.x(), tiles.tile_size.y());
        for side in [tw, th] {
            if !side.is_power_of_two() || side > MAX_TILE_SIDE {
                return Err(bad(
                    path,
                    format!(
                        "tile size {tw}x{th}: tile sides must be powers of two \
                         up to {MAX_TILE_SIDE}"
                    ),
                ));
            }
        }
        let (order, format) = channel_order(path, header)?;
        let (w, h) = (header.layer_size.x(), header.layer_size.y());
        let (Ok(width), Ok(height)) = (u32::try_from(w), u32::try_from(h)) else {
            return Err(bad(path, format!("image size {w}x{h} is too large")));
        };
        if width == 0 || height == 0 {
            return Err(bad(path, format!("image size {w}x{h}: empty")));
        }
        let levels = match (tiles.level_mode, tiles.rounding_mode) {
            (LevelMode::Singular, _) => TiledLevels::Single,
            (LevelMode::MipMap, exr::math::RoundingMode::Down) => TiledLevels::MipMap,
            (LevelMode::MipMap, exr::math::RoundingMode::Up) => TiledLevels::MipMapRoundUp,
            (LevelMode::RipMap, _) => TiledLevels::RipMap,
        };
        let level_sizes = match levels {
            TiledLevels::MipMap => crate::mipmap::MipPyramid::level_sizes(width, height),
            _ => vec![(width, height)],
        };
        let wrap_modes = header
            .own_attributes
            .wrap_mode_name
            .as_ref()
            .map(|t| t.to_string());
        let info = TiledInfo {
            width,
            height,
            channels: order.len() as u8,
            tile_width: tw as u32,
            tile_height: th as u32,
            levels,
            level_sizes,
            format,
            wrap_modes,
            compression: header.compression.to_string(),
        };
        // Which of our channels each file channel fills.
        let mut ours = vec![usize::MAX; order.len()];
        for (k, &f) in order.iter().enumerate() {
            ours[f] = k;
        }
        let mut first = 0usize;
        let tile_levels: Vec<LevelTiles> = info
            .level_sizes
            .iter()
            .map(|&(w, h)| {
                let nx = w.div_ceil(tw as u32);
                let ny = h.div_ceil(th as u32);
                let l = LevelTiles {
                    w,
                    h,
                    nx,
                    ny,
                    first,
                };
                first += nx as usize * ny as usize;
                l
            })
            .collect();
        let mut f = TiledFile {
            info,
            path: path.to_path_buf(),
            file,
            meta,
            ours,
            levels: tile_levels,
            offsets: Vec::new(),
        };
        if f.info.levels == TiledLevels::MipMap {
            f.read_offsets(table_at, first, file_len)?;
        }
        Ok(Some(f))
    }

    /// Reads and checks the offset table at `table_at`: `count` chunk
    /// offsets, each past the table and room for a chunk's head before the
    /// end of the file.
    fn read_offsets(&mut self, table_at: u64, count: usize, file_len: u64) -> Result<()> {
        let path = &self.path;
        let header = &self.meta.headers[0];
        if header.chunk_count != count {
            return Err(bad(
                path,
                format!(
                    "{} tiles declared, {count} expected for {} levels of {}x{} tiles",
                    header.chunk_count,
                    self.levels.len(),
                    self.info.tile_width,
                    self.info.tile_height
                ),
            ));
        }
        let table_end = table_at + 8 * count as u64;
        if table_end > file_len {
            return Err(bad(
                path,
                format!("offset table of {count} tiles: the file is truncated"),
            ));
        }
        let mut raw = vec![0u8; 8 * count];
        read_at(&self.file, table_at, &mut raw).map_err(|e| Error::io(path, e))?;
        let offsets: Vec<u64> = raw
            .chunks_exact(8)
            .map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
            .collect();
        // The table's order is the file's increasing-y block order; ours is
        // (level, row, column): map one to the other through the header.
        let mut ordered = vec![u64::MAX; count];
        for (k, tile) in header.blocks_increasing_y_order().enumerate() {
            let l = tile.location.level_index.x();
            let (tx, ty) = (tile.location.tile_index.x(), tile.location.tile_index.y());
            let Some(lv) = self.levels.get(l) else {
                return Err(bad(path, format!("offset table: level {l} is not stored")));
            };
            if let Some(slot) = ordered.get_mut(lv.first + ty * lv.nx as usize + tx) {
                *slot = offsets[k];
            }
        }
        for (i, &o) in ordered.iter().enumerate() {
            if o == u64::MAX || o < table_end || o.saturating_add(CHUNK_HEAD as u64) > file_len {
                let (l, tx, ty) = self.tile_of(i);
                return Err(bad(
                    path,
                    format!(
                        "level {l}, tile ({tx}, {ty}) cannot be read: its offset {o} is outside \
                         the file's {file_len} bytes (the file is truncated or corrupt)"
                    ),
                ));
            }
        }
        self.offsets = ordered;
        Ok(())
    }

    /// Level and tile coordinates of tile index `i`.
    pub(crate) fn tile_of(&self, i: usize) -> (usize, u32, u32) {
        let l = self
            .levels
            .iter()
            .rposition(|lv| lv.first <= i)
            .unwrap_or(0);
        let lv = &self.levels[l];
        let k = (i - lv.first) as u32;
        (l, k % lv.nx.max(1), k / lv.nx.max(1))
    }

    /// Texels across and down of tile (tx, ty) of level `l` (edge tiles
    /// are cut at the level's border). The tile must exist.
    pub(crate) fn tile_size(&self, l: usize, tx: u32, ty: u32) -> (u32, u32) {
        let lv = &self.levels[l];
        let (t_w, t_h) = (self.info.tile_width, self.info.tile_height);
        (t_w.min(lv.w - tx * t_w), t_h.min(lv.h - ty * t_h))
    }

    /// Number of tiles of all stored levels.
    pub(crate) fn tile_count(&self) -> usize {
        self.offsets.len()
    }

    /// Reads and decodes tile `(tx, ty)` of level `l`. Errors name the file,
    /// the level and the tile.
    pub(crate) fn read_tile(&self, l: usize, tx: u32, ty: u32) -> Result<TileData> {
        let path = &self.path;
        let place = format!("level {l}, tile ({tx}, {ty})");
        let Some(lv) = self.levels.get(l).filter(|lv| tx < lv.nx && ty < lv.ny) else {
            return Err(bad(path, format!("{place}: no such tile")));
        };
        let offset = self.offsets[lv.first + (ty * lv.nx + tx) as usize];
        let header = &self.meta.headers[0];
        let corrupt = |what: String| {
            bad(
                path,
                format!("{place} cannot be read: {what} (the file is truncated or corrupt)"),
            )
        };
        let mut head = [0u8; CHUNK_HEAD];
        read_at(&self.file, offset, &mut head).map_err(|e| corrupt(e.to_string()))?;
        let size = i32::from_le_bytes(head[16..20].try_into().expect("4 bytes"));
        let max = header.max_block_byte_size();
        let size = usize::try_from(size)
            .ok()
            .filter(|&s| s <= max)
            .ok_or_else(|| corrupt(format!("a tile of {size} bytes (at most {max})")))?;
        let mut buf = vec![0u8; CHUNK_HEAD + size];
        read_at(&self.file, offset, &mut buf).map_err(|e| corrupt(e.to_string()))?;
        let chunk = guarded(|| Chunk::read(&mut &buf[..], &self.meta)).map_err(corrupt)?;
        let at = match &chunk.compressed_block {
            CompressedBlock::Tile(t) => t.coordinates,
            _ => return Err(corrupt("not a tile".into())),
        };
        let found = (at.level_index.x(), at.tile_index.x(), at.tile_index.y());
        if found != (l, tx as usize, ty as usize) || at.level_index.y() != l {
            return Err(corrupt(format!(
                "its chunk holds level {}, tile ({}, {})",
                found.0, found.1, found.2
            )));
        }
        let block = guarded(|| UncompressedBlock::decompress_chunk(chunk, &self.meta, false))
            .map_err(|e| {
                bad(
                    path,
                    format!("{place} cannot be decoded: corrupt data ({e})"),
                )
            })?;
        let (t_w, t_h) = (self.info.tile_width, self.info.tile_height);
        let (w, h) = self.tile_size(l, tx, ty);
        let c = self.ours.len();
        let mut samples = vec![0.0f32; w as usize * h as usize * c];
        let (x0, y0) = ((tx * t_w) as usize, (ty * t_h) as usize);
        for line in block.lines(&header.channels) {
            let loc = line.location;
            let (px, py) = (loc.position.x(), loc.position.y());
            if px < x0
                || py < y0
                || px - x0 + loc.sample_count > w as usize
                || py - y0 >= h as usize
            {
                return Err(corrupt("a line outside the tile".into()));
            }
            let k = self.ours[loc.channel];
            let start = ((py - y0) * w as usize + (px - x0)) * c + k;
            let dst = samples[start..]
                .iter_mut()
                .step_by(c)
                .take(loc.sample_count);
            let read = match header.channels.list[loc.channel].sample_type {
                SampleType::F16 => line
                    .read_samples::<f16>()
                    .zip(dst)
                    .try_for_each(|(v, d)| v.map(|v| *d = v.to_f32())),
                _ => line
                    .read_samples::<f32>()
                    .zip(dst)
                    .try_for_each(|(v, d)| v.map(|v| *d = v)),
            };
            read.map_err(|e| bad(path, format!("{place}: {e}")))?;
        }
        if c.is_multiple_of(2) {
            unpremultiply(&mut samples, c);
        }
        Ok(TileData {
            w,
            samples: samples.into_boxed_slice(),
            file_bytes: buf.len() as u64,
        })
    }

    /// Refuses the layouts parvo does not read as a pyramid.
    pub(crate) fn check_layout(&self) -> Result<()> {
        match self.info.levels {
            TiledLevels::MipMap | TiledLevels::Single => Ok(()),
            TiledLevels::MipMapRoundUp => Err(bad(
                &self.path,
                "mip levels rounded up (OpenEXR ROUND_UP): parvo's levels round down \
                 (remake the file with `parvo maketx` or maketx's defaults)",
            )),
            TiledLevels::RipMap => Err(bad(
                &self.path,
                "a rip-mapped OpenEXR file: parvo reads mip-mapped textures only \
                 (remake the file with `parvo maketx`)",
            )),
        }
    }

    /// Bytes of level 0 as 32-bit float, checked against `load.max_bytes`.
    pub(crate) fn check_size(&self, load: &LoadOptions) -> Result<()> {
        let info = &self.info;
        let c = info.channels as u64;
        let bytes = info.width as u64 * info.height as u64 * c * 4;
        if bytes > load.max_bytes {
            return Err(Error::Limits(format!(
                "{}: a {}x{} texture with {c} channels of 4 bytes (float) needs {bytes} bytes, \
                 more than the limit of {} bytes (raise it: `parvo render --max-texture-mib`, \
                 LoadOptions::max_bytes)",
                self.path.display(),
                info.width,
                info.height,
                load.max_bytes
            )));
        }
        Ok(())
    }
}

/// Maps the file's channels to ours (Y, Y A, R G B or R G B A) and finds
/// the sample type; anything else is an error naming the channels.
fn channel_order(path: &Path, header: &Header) -> Result<(Vec<usize>, TxFormat)> {
    let list = &header.channels.list;
    let names: Vec<String> = list.iter().map(|c| c.name.to_string()).collect();
    let wanted = (1..=4u8)
        .map(channel_names)
        .find(|want| want.len() == names.len() && want.iter().all(|w| names.iter().any(|n| n == w)))
        .ok_or_else(|| {
            bad(
                path,
                format!(
                    "channels {}: parvo reads textures of channels Y, Y A, R G B or R G B A",
                    names.join(" ")
                ),
            )
        })?;
    let order: Vec<usize> = wanted
        .iter()
        .map(|w| names.iter().position(|n| n == w).expect("found above"))
        .collect();
    let mut format = TxFormat::Half;
    for c in list {
        if c.sampling.x() != 1 || c.sampling.y() != 1 {
            return Err(bad(
                path,
                format!("channel {}: subsampled channels are not supported", c.name),
            ));
        }
        match c.sample_type {
            SampleType::F16 => {}
            SampleType::F32 => format = TxFormat::Float,
            SampleType::U32 => {
                return Err(bad(
                    path,
                    format!(
                        "channel {}: 32-bit integer samples; textures are half or float",
                        c.name
                    ),
                ))
            }
        }
    }
    Ok((order, format))
}

/// Decodes every stored level of a tiled file as linear float images
/// (straight alpha), tiles in parallel. Level 0 is checked against
/// `load.max_bytes` before anything is allocated.
pub(crate) fn read_levels(file: &TiledFile, load: &LoadOptions) -> Result<Vec<Image>> {
    file.check_layout()?;
    file.check_size(load)?;
    let c = file.info.channels as usize;
    let (t_w, t_h) = (file.info.tile_width, file.info.tile_height);
    file.levels
        .iter()
        .enumerate()
        .map(|(l, lv)| {
            let w = lv.w as usize;
            let mut data = vec![0.0f32; w * lv.h as usize * c];
            // One band of tile rows at a time, its tiles decoded in parallel.
            let band = w * t_h as usize * c;
            data.par_chunks_mut(band)
                .enumerate()
                .try_for_each(|(ty, rows)| -> Result<()> {
                    for tx in 0..lv.nx {
                        let tile = file.read_tile(l, tx, ty as u32)?;
                        let x0 = (tx * t_w) as usize * c;
                        let tw = tile.w as usize * c;
                        for (y, src) in tile.samples.chunks_exact(tw).enumerate() {
                            rows[y * w * c + x0..][..tw].copy_from_slice(src);
                        }
                    }
                    Ok(())
                })?;
            Image::new(
                lv.w,
                lv.h,
                c as u8,
                ColorSpace::Linear,
                TexelData::F32(data),
            )
            .map_err(|e| bad(&file.path, e))
        })
        .collect()
}

/// Divides colour by alpha (alpha 0 gives colour 0, the pyramid's rule).
fn unpremultiply(samples: &mut [f32], c: usize) {
    for t in samples.chunks_exact_mut(c) {
        let a = t[c - 1];
        for v in &mut t[..c - 1] {
            *v = if a > 0.0 { *v / a } else { 0.0 };
        }
    }
}
