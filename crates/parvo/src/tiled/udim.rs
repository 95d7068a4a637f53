//! UDIM texture sets: `albedo.<UDIM>.exr` names the tiles `albedo.1001.exr`,
//! `albedo.1002.exr`, ..., tile `1001 + u + 10 v` covering the texture
//! coordinates [u, u + 1) x [v, v + 1) (u from 0 to 9, v from 0 to 899),
//! the convention of Mari, Substance and OpenImageIO.
//!
//! - The folder is listed when the set is opened: the tiles are the files
//!   whose names are the pattern with a four-digit number from 1001 to
//!   9999 in place of `<UDIM>`. The lowest tile is opened then (its errors
//!   are the scene's, and its size is the set's `width()`/`height()`); each
//!   other tile is opened on the first lookup that falls in it, through the
//!   texture cache like any texture file (tiled files lazily, others
//!   decoded and built).
//! - A lookup at (u, v) samples its tile at (u - floor(u), v - floor(v))
//!   with the same filter and derivatives, and both wrap modes clamp to the
//!   tile's edge (a tile's texels never blend with the opposite edge, nor
//!   with the next tile: as in the renderers that read UDIMs, filters stop at
//!   tile borders).
//! - **Missing tiles**: a lookup in a tile with no file (or outside the
//!   UDIM range, or whose file cannot be opened) gives the sampler's border
//!   colour (transparent black by default), and the render gets one warning
//!   per set naming the missing tiles (`Rendered::warnings`). A tile file
//!   that exists but fails to open is also an error of the render.

use super::cache::lock;
use super::TextureCache;
use crate::error::{Error, Result};
use crate::image::Image;
use crate::io::LoadOptions;
use crate::mipmap::{MipOptions, MipPyramid};
use crate::sampling::{Sampler, TexCoord2D, Wrap};
use glam::Vec4;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, OnceLock};

/// The placeholder in a file name.
pub const UDIM_TOKEN: &str = "<UDIM>";

/// Lookups sampled per call into a tile (a stack buffer).
const RUN: usize = 64;

struct UdimTile {
    path: PathBuf,
    pyramid: OnceLock<Option<Arc<MipPyramid>>>,
}

/// A UDIM set: its tiles by number, opened on first touch.
pub(crate) struct UdimSet {
    pattern: PathBuf,
    tiles: BTreeMap<u32, UdimTile>,
    first: Arc<MipPyramid>,
    load: LoadOptions,
    mip: MipOptions,
    cache: TextureCache,
    missing: Mutex<BTreeSet<u32>>,
    error: Mutex<Option<Error>>,
}

/// The UDIM tile of (u, v), if inside the range.
#[inline]
fn tile_of(u: f32, v: f32) -> Option<(u32, f32, f32)> {
    let (fu, fv) = (u.floor(), v.floor());
    if (0.0..10.0).contains(&fu) && (0.0..900.0).contains(&fv) {
        Some((1001 + fu as u32 + 10 * fv as u32, fu, fv))
    } else {
        None
    }
}

/// The sampler of a tile's lookups (clamped at the tile's edges) and the
/// colour of a missing tile's (the border, premultiplied).
fn tile_sampler(s: &Sampler) -> (Sampler, Vec4) {
    let inner = Sampler {
        wrap_u: Wrap::ClampToEdge,
        wrap_v: Wrap::ClampToEdge,
        ..*s
    };
    let b = s.border;
    (inner, Vec4::new(b.x * b.w, b.y * b.w, b.z * b.w, b.w))
}

impl UdimSet {
    /// Lists the tiles of `pattern` (a path with [`UDIM_TOKEN`] in its file
    /// name) and opens the lowest.
    pub(crate) fn open(
        pattern: &Path,
        load: &LoadOptions,
        mip: &MipOptions,
        cache: &TextureCache,
    ) -> Result<UdimSet> {
        let name = pattern
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let Some((prefix, suffix)) = name.split_once(UDIM_TOKEN) else {
            return Err(Error::Parameter(format!(
                "{}: a UDIM set's file name holds {UDIM_TOKEN}",
                pattern.display()
            )));
        };
        let dir = match pattern.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let entries = std::fs::read_dir(&dir).map_err(|e| Error::io(&dir, e))?;
        let mut tiles = BTreeMap::new();
        for entry in entries.flatten() {
            let file = entry.file_name().to_string_lossy().into_owned();
            let number = file
                .strip_prefix(prefix)
                .and_then(|r| r.strip_suffix(suffix))
                .filter(|d| d.len() == 4 && d.bytes().all(|b| b.is_ascii_digit()))
                .and_then(|d| d.parse::<u32>().ok())
                .filter(|n| (1001..=9999).contains(n));
            if let Some(n) = number {
                tiles.insert(
                    n,
                    UdimTile {
                        path: entry.path(),
                        pyramid: OnceLock::new(),
                    },
                );
            }
        }
        let Some((&low, tile)) = tiles.iter().next() else {
            return Err(Error::decoding(
                pattern,
                format!(
                    "no UDIM tile: no file in {} is named {prefix}NNNN{suffix} (NNNN from 1001)",
                    dir.display()
                ),
            ));
        };
        let first = Arc::new(MipPyramid::open_cached(&tile.path, load, mip, cache)?);
        let _ = tiles[&low].pyramid.set(Some(first.clone()));
        Ok(UdimSet {
            pattern: pattern.to_path_buf(),
            tiles,
            first,
            load: *load,
            mip: *mip,
            cache: cache.clone(),
            missing: Mutex::new(BTreeSet::new()),
            error: Mutex::new(None),
        })
    }

    /// The tiles' files, by number.
    pub(crate) fn files(&self) -> Vec<PathBuf> {
        self.tiles.values().map(|t| t.path.clone()).collect()
    }

    /// Tile `n`, opened now if it is not yet; None if it has no file or
    /// cannot be opened (its error kept).
    fn tile(&self, n: u32) -> Option<&Arc<MipPyramid>> {
        let Some(t) = self.tiles.get(&n) else {
            lock(&self.missing).insert(n);
            return None;
        };
        t.pyramid
            .get_or_init(|| {
                match MipPyramid::open_cached(&t.path, &self.load, &self.mip, &self.cache) {
                    Ok(p) => {
                        p.prepare_sampling();
                        Some(Arc::new(p))
                    }
                    Err(e) => {
                        lock(&self.error).get_or_insert(e);
                        None
                    }
                }
            })
            .as_ref()
    }

    /// Samples `coords` into `out`, tile by tile (runs of lookups in one
    /// tile go to it together).
    pub(crate) fn sample_batch(&self, s: &Sampler, coords: &[TexCoord2D], out: &mut [Vec4]) {
        let (inner, border) = tile_sampler(s);
        let n = coords.len().min(out.len());
        let mut i = 0;
        while i < n {
            let here = tile_of(coords[i].u, coords[i].v);
            let mut local = [TexCoord2D::default(); RUN];
            let mut k = 0;
            while i + k < n && k < RUN {
                let c = coords[i + k];
                let t = tile_of(c.u, c.v);
                if t.map(|t| t.0) != here.map(|t| t.0) {
                    break;
                }
                if let Some((_, fu, fv)) = t {
                    local[k] = TexCoord2D {
                        u: c.u - fu,
                        v: c.v - fv,
                        ..c
                    };
                }
                k += 1;
            }
            let dst = &mut out[i..i + k];
            match here.and_then(|(id, _, _)| self.tile(id)) {
                Some(p) => inner.sample_batch(p, &local[..k], dst),
                None => dst.fill(border),
            }
            i += k;
        }
    }

    /// Where one lookup goes: its tile, the tile's sampler and the local
    /// coordinates, or (a missing tile) the colour it gives.
    pub(crate) fn locate(
        &self,
        s: &Sampler,
        tc: TexCoord2D,
    ) -> std::result::Result<(&MipPyramid, Sampler, TexCoord2D), Vec4> {
        let (inner, border) = tile_sampler(s);
        match tile_of(tc.u, tc.v).and_then(|(id, fu, fv)| Some((self.tile(id)?, fu, fv))) {
            Some((p, fu, fv)) => Ok((
                p,
                inner,
                TexCoord2D {
                    u: tc.u - fu,
                    v: tc.v - fv,
                    ..tc
                },
            )),
            None => Err(border),
        }
    }

    /// The warning for the missing tiles looked up since the last call.
    pub(crate) fn take_warning(&self) -> Option<String> {
        let mut m = lock(&self.missing);
        if m.is_empty() {
            return None;
        }
        let list: Vec<String> = m.iter().map(u32::to_string).collect();
        m.clear();
        Some(format!(
            "{}: lookups in UDIM tiles with no file ({}) gave the border colour",
            self.pattern.display(),
            list.join(", ")
        ))
    }
}

impl crate::mipmap::ExternalLevels for UdimSet {
    fn header(&self) -> (u32, u32, u8) {
        let f = &self.first;
        (f.width(), f.height(), f.channels())
    }

    fn sizes(&self) -> Vec<(u32, u32)> {
        self.first.sizes()
    }

    /// The lowest tile's levels.
    fn whole(&self) -> &[Image] {
        self.first.levels()
    }

    fn byte_size(&self) -> usize {
        self.tiles
            .values()
            .filter_map(|t| t.pyramid.get().and_then(|p| p.as_ref()))
            .map(|p| p.byte_size())
            .sum()
    }

    fn take_error(&self) -> Option<Error> {
        if let Some(e) = lock(&self.error).take() {
            return Some(e);
        }
        self.tiles
            .values()
            .filter_map(|t| t.pyramid.get().and_then(|p| p.as_ref()))
            .find_map(|p| p.take_error())
    }

    fn take_warning(&self) -> Option<String> {
        UdimSet::take_warning(self)
    }

    fn path(&self) -> &Path {
        &self.pattern
    }

    fn files(&self) -> Vec<PathBuf> {
        UdimSet::files(self)
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
