//! Reading a tiled OpenEXR file: its header checked, then every tile of
//! every level decoded (in parallel, in batches) into the levels.

use super::{channel_names, TiledInfo, TiledLevels, TxFormat};
use crate::color::ColorSpace;
use crate::error::{Error, Result};
use crate::image::{Image, TexelData};
use crate::io::LoadOptions;
use exr::block::chunk::{Chunk, CompressedBlock, TileCoordinates};
use exr::block::reader::{ChunksReader, Reader};
use exr::block::UncompressedBlock;
use exr::meta::attribute::{LevelMode, SampleType};
use exr::meta::header::Header;
use exr::meta::BlockDescription;
use exr::prelude::f16;
use rayon::prelude::*;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

/// OpenEXR's magic number, the first four bytes of every file.
const MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// Largest tile side read (the format allows any; parvo's cache needs powers of two).
const MAX_TILE_SIDE: usize = 1 << 16;

/// Tiles decoded at once: bounds the decoded-but-not-placed data.
const BATCH: usize = 256;

/// An open tiled OpenEXR file, its header read and checked.
pub(crate) struct TiledFile {
    pub(crate) info: TiledInfo,
    reader: Reader<BufReader<File>>,
    /// For each of our channels, its index in the file's (sorted) channel list.
    order: Vec<usize>,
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

impl TiledFile {
    /// Opens `path` if it is a tiled OpenEXR file (`Ok(None)` for any other
    /// file, and for one whose header does not parse: the image decoder
    /// then reports it), checking its header.
    pub(crate) fn open(path: &Path) -> Result<Option<TiledFile>> {
        let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
        let mut magic = [0u8; 4];
        if file.read_exact(&mut magic).is_err() || magic != MAGIC {
            return Ok(None);
        }
        let file = File::open(path).map_err(|e| Error::io(path, e))?;
        let Ok(reader) = guarded(|| exr::block::read(BufReader::new(file), false)) else {
            return Ok(None);
        };
        let headers = reader.headers();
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
        Ok(Some(TiledFile {
            info,
            reader,
            order,
        }))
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

/// Decodes every stored level of a tiled, mip-mapped file as linear float
/// images (straight alpha). Level 0 is checked against `load.max_bytes`
/// before anything is allocated.
pub(crate) fn read_levels(file: TiledFile, path: &Path, load: &LoadOptions) -> Result<Vec<Image>> {
    let TiledFile {
        info,
        reader,
        order,
    } = file;
    match info.levels {
        TiledLevels::MipMap => {}
        TiledLevels::Single => {}
        TiledLevels::MipMapRoundUp => {
            return Err(bad(
                path,
                "mip levels rounded up (OpenEXR ROUND_UP): parvo's levels round down \
                 (remake the file with `parvo maketx` or maketx's defaults)",
            ))
        }
        TiledLevels::RipMap => {
            return Err(bad(
                path,
                "a rip-mapped OpenEXR file: parvo reads mip-mapped textures only \
                 (remake the file with `parvo maketx`)",
            ))
        }
    }
    let c = info.channels as usize;
    let bytes = info.width as u64 * info.height as u64 * c as u64 * 4;
    if bytes > load.max_bytes {
        return Err(Error::Limits(format!(
            "{}: a {}x{} texture with {c} channels of 4 bytes (float) needs {bytes} bytes, \
             more than the limit of {} bytes (raise it: `parvo render --max-texture-mib`, \
             LoadOptions::max_bytes)",
            path.display(),
            info.width,
            info.height,
            load.max_bytes
        )));
    }
    // Which of our channels each file channel fills.
    let mut ours = vec![usize::MAX; order.len()];
    for (k, &f) in order.iter().enumerate() {
        ours[f] = k;
    }
    let sizes = &info.level_sizes;
    let tiles_of = |(w, h): (u32, u32)| {
        (
            (w as usize).div_ceil(info.tile_width as usize),
            (h as usize).div_ceil(info.tile_height as usize),
        )
    };
    // The tiles in the order OpenEXR stores them (level, row, column): names
    // a chunk that cannot be read.
    let expected: Vec<(usize, usize, usize)> = sizes
        .iter()
        .enumerate()
        .flat_map(|(l, &s)| {
            let (nx, ny) = tiles_of(s);
            (0..ny).flat_map(move |y| (0..nx).map(move |x| (l, x, y)))
        })
        .collect();
    let mut chunks = guarded(|| reader.all_chunks(false))
        .map_err(|e| bad(path, format!("offset table: {e}")))?;
    let meta = chunks.meta_data().clone();
    let header = &meta.headers[0];
    let total = chunks.len();
    if total != expected.len() {
        return Err(bad(
            path,
            format!(
                "{total} tiles declared, {} expected for {} levels of {}x{} tiles",
                expected.len(),
                sizes.len(),
                info.tile_width,
                info.tile_height
            ),
        ));
    }
    let mut data: Vec<Vec<f32>> = sizes
        .iter()
        .map(|&(w, h)| vec![0.0; w as usize * h as usize * c])
        .collect();
    let mut seen: Vec<Vec<bool>> = sizes
        .iter()
        .map(|&s| {
            let (nx, ny) = tiles_of(s);
            vec![false; nx * ny]
        })
        .collect();
    let mut next = 0usize;
    while next < total {
        // Read a batch of compressed tiles (in file order), then decode it in parallel.
        let mut batch: Vec<(TileCoordinates, Chunk)> = Vec::with_capacity(BATCH);
        while batch.len() < BATCH && next < total {
            let (l, x, y) = expected[next];
            let chunk = chunks
                .next()
                .map_or_else(|| Err("missing".to_string()), |c| guarded(|| c))
                .map_err(|e| {
                    bad(
                        path,
                        format!(
                            "tile {} of {total} (level {l}, tile ({x}, {y}) in increasing \
                             order) cannot be read: the file is truncated or corrupt ({e})",
                            next + 1
                        ),
                    )
                })?;
            let coordinates = match &chunk.compressed_block {
                CompressedBlock::Tile(t) => t.coordinates,
                _ => return Err(bad(path, format!("block {} is not a tile", next + 1))),
            };
            batch.push((coordinates, chunk));
            next += 1;
        }
        let decoded: Vec<Result<(TileCoordinates, UncompressedBlock)>> = batch
            .into_par_iter()
            .map(|(at, chunk)| {
                guarded(|| UncompressedBlock::decompress_chunk(chunk, &meta, false))
                    .map(|b| (at, b))
                    .map_err(|e| {
                        bad(
                            path,
                            format!(
                                "level {}, tile ({}, {}) cannot be decoded: corrupt data ({e})",
                                at.level_index.x(),
                                at.tile_index.x(),
                                at.tile_index.y()
                            ),
                        )
                    })
            })
            .collect();
        for result in decoded {
            let (at, block) = result?;
            let (l, tx, ty) = (at.level_index.x(), at.tile_index.x(), at.tile_index.y());
            let place = format!("level {l}, tile ({tx}, {ty})");
            if at.level_index.y() != l || l >= sizes.len() {
                return Err(bad(path, format!("{place}: no such level")));
            }
            let (nx, ny) = tiles_of(sizes[l]);
            if tx >= nx || ty >= ny {
                return Err(bad(
                    path,
                    format!("{place}: outside the level's {nx}x{ny} tiles"),
                ));
            }
            if std::mem::replace(&mut seen[l][ty * nx + tx], true) {
                return Err(bad(path, format!("{place}: stored twice")));
            }
            let w = sizes[l].0 as usize;
            let level = &mut data[l];
            for line in block.lines(&header.channels) {
                let loc = line.location;
                let k = ours[loc.channel];
                let start = (loc.position.y() * w + loc.position.x()) * c + k;
                let dst = level[start..].iter_mut().step_by(c).take(loc.sample_count);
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
        }
    }
    for (l, level) in seen.iter().enumerate() {
        if let Some(i) = level.iter().position(|&s| !s) {
            let nx = tiles_of(sizes[l]).0;
            return Err(bad(
                path,
                format!("level {l}, tile ({}, {}) is missing", i % nx, i / nx),
            ));
        }
    }
    data.into_iter()
        .zip(sizes)
        .map(|(mut samples, &(w, h))| {
            if c.is_multiple_of(2) {
                unpremultiply(&mut samples, c);
            }
            Image::new(w, h, c as u8, ColorSpace::Linear, TexelData::F32(samples))
                .map_err(|e| bad(path, e))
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
