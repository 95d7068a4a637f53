//! `--auto-tx`: an untiled texture (PNG, JPEG, plain OpenEXR) converted
//! once into a tiled, mip-mapped file in a cache folder, then read through
//! the texture cache like any `parvo maketx` output.
//!
//! The converted file is named after the input's stem and a hash of what
//! makes it: the input's bytes, the load's colour space, the pyramid's
//! options (kernel, wrap, alpha coverage) and the file layout (64² tiles,
//! half, this converter's version). The same input and settings find the
//! same file in later runs and other processes (it is written atomically,
//! so a reader never sees half of one); a changed input or setting makes
//! another. Nothing is ever removed: the folder is a cache the user may
//! empty at any time.

use super::read::TiledFile;
use super::{TiledLevels, TxFormat, TxOptions};
use crate::error::{Error, Result};
use crate::io::LoadOptions;
use crate::mipmap::{MipOptions, MipPyramid};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Bumped whenever the conversion changes what it writes.
const VERSION: &str = "parvo-auto-tx-1";

/// The layout of converted files: maketx's defaults.
const TILE: u32 = 64;

/// The converted file of `path` in `dir`, made now if it is not there yet;
/// opened and checked.
pub(super) fn convert(
    path: &Path,
    load: &LoadOptions,
    mip: &MipOptions,
    dir: &Path,
) -> Result<TiledFile> {
    let tx = converted_path(path, load, mip, dir)?;
    // Made before (by this or another run): used as it is. A file there that
    // is not a readable tiled mip-map (not ours) is made again.
    if tx.is_file() {
        if let Ok(Some(f)) = TiledFile::open(&tx) {
            if f.info.levels == TiledLevels::MipMap {
                return Ok(f);
            }
        }
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let image = crate::image::Image::open(path, load)?;
    let pyramid = MipPyramid::build(image, mip)?;
    pyramid.write_tx(
        &tx,
        &TxOptions {
            tile: TILE,
            format: TxFormat::Half,
            mip: *mip,
        },
    )?;
    match TiledFile::open(&tx)? {
        Some(f) if f.info.levels == TiledLevels::MipMap => Ok(f),
        _ => Err(Error::decoding(
            &tx,
            "the converted texture does not read back as a tiled mip-map",
        )),
    }
}

/// `dir/STEM-HASH.exr`: HASH is the first 16 bytes (hex) of the SHA-256 of
/// the input's bytes and the settings.
fn converted_path(
    path: &Path,
    load: &LoadOptions,
    mip: &MipOptions,
    dir: &Path,
) -> Result<PathBuf> {
    let mut h = Sha256::new();
    let mut f = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut buf = vec![0u8; 1 << 20];
    loop {
        let n = f.read(&mut buf).map_err(|e| Error::io(path, e))?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    let settings = format!(
        "{VERSION}|{:?}|{:?}|{:?}|{:?}|tile {TILE}|half",
        load.color_space, mip.kernel, mip.wrap, mip.alpha_coverage
    );
    h.update(settings.as_bytes());
    let hex: String = h.finalize()[..16]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "texture".into());
    Ok(dir.join(format!("{stem}-{hex}.exr")))
}
