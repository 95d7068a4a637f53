//! The texture cache: the tiles of tiled, mip-mapped texture files, read on
//! first touch and kept up to a memory cap (OpenImageIO's ImageCache model).
//!
//! # How it works
//!
//! - **Per file, one slot per tile** (all levels): the decoded tile (straight
//!   alpha linear float, the sampler's working format for these files) or
//!   nothing. A thread that wants a tile locks only that tile's slot, so
//!   threads contend only when they want the same tile at the same moment;
//!   the first of them reads it, the others wait for it and share it
//!   (every tile is decoded once while it stays resident).
//! - **Each thread keeps the tiles it touches** (the sampler's tile
//!   cursor, up to 16 recent tiles a file, for one lookup batch or, in the
//!   renderer, for a screen tile's batches: [`crate::Cursors`]): resident
//!   tiles are then read with no lock and no atomic operation at all.
//! - **Eviction by CLOCK** over the resident tiles of all files: a tile
//!   found resident is marked used; when loading a tile takes the resident
//!   bytes over the cap, a hand sweeps the tiles, clearing marks and
//!   evicting the first unmarked tile whose slot is free, until the bytes
//!   fit. Only loading takes the cache's lock. An evicted tile's memory is
//!   freed when the last cursor holding it lets it go, so the cap can be
//!   exceeded by at most the tiles the cursors hold (a few per thread).
//! - **Results never depend on the cache**: a tile's samples are the same
//!   whenever it is read, so every cap and thread count gives the same bytes.
//! - **Errors**: a tile that cannot be read or decoded mid-render becomes a
//!   zero tile (kept, so that it is not read again) and the file's first
//!   error is kept; the render then fails with it ([`crate::render`]), and so
//!   does a Python lookup.

use super::read::{TileData, TiledFile};
use crate::color::premultiplied;
use crate::error::{Error, Result};
use glam::Vec4;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering::Relaxed};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock, Weak};

/// A texture cache with a memory cap. Cheap to clone (a handle); textures
/// opened through it share its cap. [`TextureCache::global`] is the one the
/// renderer and the scene loader use unless told otherwise.
#[derive(Clone)]
pub struct TextureCache {
    shared: Arc<Shared>,
}

struct Shared {
    capacity: AtomicU64,
    resident: AtomicU64,
    peak: AtomicU64,
    evictions: AtomicU64,
    ring: Mutex<Ring>,
    files: Mutex<Vec<Weak<CachedFile>>>,
    /// `--auto-tx`: the folder untiled inputs are converted into, if any.
    auto_tx: Mutex<Option<PathBuf>>,
}

/// The resident tiles in CLOCK order, and the hand.
#[derive(Default)]
struct Ring {
    entries: Vec<RingEntry>,
    hand: usize,
}

struct RingEntry {
    file: Weak<CachedFile>,
    tile: usize,
    bytes: u64,
}

/// What a cache has done, in total and per file (like OpenImageIO's
/// statistics). `hits` counts the lookups of the shared cache that found
/// their tile resident; reads of the tiles a tile cursor already holds
/// are not counted (they are most texel reads, and counting them would
/// slow them down).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CacheStats {
    /// The memory cap in bytes.
    pub capacity_bytes: u64,
    /// Shared-cache lookups that found the tile resident.
    pub hits: u64,
    /// Shared-cache lookups that had to read the tile.
    pub misses: u64,
    /// Tiles read and decoded.
    pub tiles_read: u64,
    /// Bytes read from the files (compressed chunks).
    pub bytes_read: u64,
    /// Tiles evicted to keep within the cap.
    pub evictions: u64,
    /// Bytes of decoded tiles resident now.
    pub resident_bytes: u64,
    /// Most bytes of decoded tiles resident at once.
    pub peak_resident_bytes: u64,
    /// The open files, in the order they were opened.
    pub files: Vec<FileStats>,
}

/// One file's share of [`CacheStats`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FileStats {
    /// The file.
    pub path: PathBuf,
    /// Tiles in the file (all levels).
    pub tiles: u64,
    /// See [`CacheStats::hits`].
    pub hits: u64,
    /// See [`CacheStats::misses`].
    pub misses: u64,
    /// Tiles read and decoded.
    pub tiles_read: u64,
    /// Bytes read from the file.
    pub bytes_read: u64,
    /// Bytes of this file's tiles resident now.
    pub resident_bytes: u64,
}

impl TextureCache {
    /// The default cap: 1 GiB, OpenImageIO's default.
    pub const DEFAULT_CAPACITY: u64 = 1 << 30;

    /// A new cache holding at most `capacity_bytes` of decoded tiles (at
    /// least one tile is always kept while in use).
    pub fn new(capacity_bytes: u64) -> TextureCache {
        TextureCache {
            shared: Arc::new(Shared {
                capacity: AtomicU64::new(capacity_bytes),
                resident: AtomicU64::new(0),
                peak: AtomicU64::new(0),
                evictions: AtomicU64::new(0),
                ring: Mutex::new(Ring::default()),
                files: Mutex::new(Vec::new()),
                auto_tx: Mutex::new(None),
            }),
        }
    }

    /// The process's cache, with [`TextureCache::DEFAULT_CAPACITY`] until
    /// [`TextureCache::set_capacity`] changes it (`parvo render
    /// --texture-cache-mib`).
    pub fn global() -> &'static TextureCache {
        static GLOBAL: OnceLock<TextureCache> = OnceLock::new();
        GLOBAL.get_or_init(|| TextureCache::new(TextureCache::DEFAULT_CAPACITY))
    }

    /// The memory cap in bytes.
    pub fn capacity(&self) -> u64 {
        self.shared.capacity.load(Relaxed)
    }

    /// Changes the cap; tiles over a lower cap are evicted on the next load.
    pub fn set_capacity(&self, bytes: u64) {
        self.shared.capacity.store(bytes, Relaxed);
    }

    /// Converts untiled inputs opened through this cache
    /// ([`MipPyramid::open_cached`](crate::MipPyramid::open_cached)) into
    /// tiled, mip-mapped files in `dir`, once (see `tiled::auto`); None: off
    /// (the default).
    pub fn set_auto_tx(&self, dir: Option<PathBuf>) {
        *lock(&self.shared.auto_tx) = dir;
    }

    /// The `--auto-tx` folder, if set.
    pub fn auto_tx(&self) -> Option<PathBuf> {
        lock(&self.shared.auto_tx).clone()
    }

    /// The statistics so far. The counts are those of the files open now
    /// (summed over `files`; a closed file's counts go with it), except
    /// `evictions` and `peak_resident_bytes`, which are the cache's own.
    pub fn stats(&self) -> CacheStats {
        let s = &self.shared;
        let files: Vec<FileStats> = lock(&s.files)
            .iter()
            .filter_map(Weak::upgrade)
            .map(|f| f.stats())
            .collect();
        let sum = |g: fn(&FileStats) -> u64| files.iter().map(g).sum();
        CacheStats {
            capacity_bytes: self.capacity(),
            hits: sum(|f| f.hits),
            misses: sum(|f| f.misses),
            tiles_read: sum(|f| f.tiles_read),
            bytes_read: sum(|f| f.bytes_read),
            evictions: s.evictions.load(Relaxed),
            resident_bytes: s.resident.load(Relaxed),
            peak_resident_bytes: s.peak.load(Relaxed),
            files,
        }
    }

    /// Sets the statistics' counters (hits, misses, reads, evictions, peak)
    /// back to zero; resident tiles stay.
    pub fn reset_stats(&self) {
        let s = &self.shared;
        s.evictions.store(0, Relaxed);
        s.peak.store(s.resident.load(Relaxed), Relaxed);
        for f in lock(&s.files).iter().filter_map(Weak::upgrade) {
            for c in [&f.hits, &f.misses, &f.tiles_read, &f.bytes_read] {
                c.store(0, Relaxed);
            }
        }
    }

    /// Opens a tiled file through this cache (its header and offset table
    /// are read now, its tiles on first touch).
    pub(crate) fn open(&self, file: TiledFile) -> Arc<CachedFile> {
        let slots = (0..file.tile_count()).map(|_| Slot::default()).collect();
        let f = Arc::new(CachedFile {
            file,
            cache: self.clone(),
            slots,
            error: Mutex::new(None),
            hits: AtomicU64::new(0),
            misses: AtomicU64::new(0),
            tiles_read: AtomicU64::new(0),
            bytes_read: AtomicU64::new(0),
            resident: AtomicU64::new(0),
        });
        let mut files = lock(&self.shared.files);
        files.retain(|w| w.strong_count() > 0);
        files.push(Arc::downgrade(&f));
        drop(files);
        f
    }

    /// Accounts a newly resident tile, evicting others (CLOCK) while the
    /// resident bytes exceed the cap.
    fn admit(&self, file: &Arc<CachedFile>, tile: usize, bytes: u64) {
        let s = &self.shared;
        let mut ring = lock(&s.ring);
        ring.entries.push(RingEntry {
            file: Arc::downgrade(file),
            tile,
            bytes,
        });
        let now = s.resident.fetch_add(bytes, Relaxed) + bytes;
        file.resident.fetch_add(bytes, Relaxed);
        s.peak.fetch_max(now, Relaxed);
        // Two sweeps clear every mark; a third finds what the first two left.
        let mut budget = 3 * ring.entries.len();
        // Files whose last handle this loop may hold: dropped after the lock
        // is released (dropping one takes it).
        let mut owners = Vec::new();
        while s.resident.load(Relaxed) > s.capacity.load(Relaxed)
            && !ring.entries.is_empty()
            && budget > 0
        {
            budget -= 1;
            if ring.hand >= ring.entries.len() {
                ring.hand = 0;
            }
            let at = ring.hand;
            let (tile, bytes) = (ring.entries[at].tile, ring.entries[at].bytes);
            let Some(owner) = ring.entries[at].file.upgrade() else {
                // A closed file: its bytes left the count when it was dropped.
                ring.entries.swap_remove(at);
                continue;
            };
            let slot = &owner.slots[tile];
            let evicted = if slot.used.swap(false, Relaxed) {
                false
            } else if let Ok(mut held) = slot.tile.try_lock() {
                // (A slot being filled or read now is skipped: no waiting
                // here, and no lock-order cycle with a reader waiting for
                // this lock.)
                if held.take().is_some() {
                    s.resident.fetch_sub(bytes, Relaxed);
                    owner.resident.fetch_sub(bytes, Relaxed);
                    s.evictions.fetch_add(1, Relaxed);
                }
                true
            } else {
                false
            };
            if evicted {
                ring.entries.swap_remove(at);
            } else {
                ring.hand += 1;
            }
            owners.push(owner);
        }
        drop(ring);
        drop(owners);
    }
}

impl Default for TextureCache {
    /// A cache with [`TextureCache::DEFAULT_CAPACITY`].
    fn default() -> Self {
        TextureCache::new(TextureCache::DEFAULT_CAPACITY)
    }
}

impl std::fmt::Debug for TextureCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TextureCache")
            .field("capacity", &self.capacity())
            .field("resident", &self.shared.resident.load(Relaxed))
            .finish_non_exhaustive()
    }
}

/// A lock whose holder cannot leave the data half-changed (every critical
/// section here is a few assignments): poisoning is ignored.
pub(crate) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

/// A decoded tile: `w x h` texels as premultiplied linear RGBA, the values
/// the sampler filters (each texel's straight-alpha samples through
/// [`premultiplied`], as a float level in memory is sampled).
#[derive(Debug)]
pub(crate) struct Tile {
    pub(crate) w: u32,
    pub(crate) texels: Texels,
}

/// A tile's texels, in the form [`CachedFile::half_texels`] says.
#[derive(Debug)]
pub(crate) enum Texels {
    /// Floats, RGBA.
    Float(Box<[Vec4]>),
    /// Halves, RGBA, the bits of red in the low 16 bits of each `u64`
    /// (exactly the floats, see [`CachedFile::half_texels`]).
    Half(Box<[u64]>),
}

impl Tile {
    /// The first texel's first byte.
    pub(crate) fn as_ptr(&self) -> *const u8 {
        match &self.texels {
            Texels::Float(t) => t.as_ptr() as *const u8,
            Texels::Half(t) => t.as_ptr() as *const u8,
        }
    }

    /// Bytes of memory the tile holds.
    fn bytes(&self) -> u64 {
        let texels = match &self.texels {
            Texels::Float(t) => std::mem::size_of_val(&**t),
            Texels::Half(t) => std::mem::size_of_val(&**t),
        };
        (texels + std::mem::size_of::<Tile>()) as u64
    }
}

/// `samples` (texels of `c` straight-alpha samples) as premultiplied RGBA,
/// as halves if `half` (the samples are halves and `c` is 1 or 3).
fn texels(samples: &[f32], c: usize, half: bool) -> Texels {
    fn each<const C: usize>(samples: &[f32], half: bool) -> Texels {
        let rgba = samples.chunks_exact(C).map(|t| {
            let mut s = [0.0; 4];
            s[..C].copy_from_slice(t);
            premultiplied::<C>(s)
        });
        if half {
            let bits = |v: Vec4| {
                let h = v
                    .to_array()
                    .map(|x| half::f16::from_f32(x).to_bits() as u64);
                h[0] | h[1] << 16 | h[2] << 32 | h[3] << 48
            };
            Texels::Half(rgba.map(bits).collect())
        } else {
            Texels::Float(rgba.collect())
        }
    }
    match c {
        1 => each::<1>(samples, half),
        2 => each::<2>(samples, half),
        3 => each::<3>(samples, half),
        _ => each::<4>(samples, half),
    }
}

#[derive(Default)]
struct Slot {
    tile: Mutex<Option<Arc<Tile>>>,
    /// CLOCK's mark: set when the tile is found resident.
    used: AtomicBool,
}

/// A kept error (errors are not `Clone`): its kind and message.
enum Kept {
    Limits(String),
    Decoding(String),
}

/// A tiled file opened through a [`TextureCache`].
pub(crate) struct CachedFile {
    pub(crate) file: TiledFile,
    cache: TextureCache,
    slots: Box<[Slot]>,
    error: Mutex<Option<Kept>>,
    hits: AtomicU64,
    misses: AtomicU64,
    tiles_read: AtomicU64,
    bytes_read: AtomicU64,
    resident: AtomicU64,
}

impl CachedFile {
    /// The file's path.
    pub(crate) fn path(&self) -> &Path {
        &self.file.path
    }

    /// Whether the tiles' texels are halves: the file's samples are halves
    /// and it has no alpha, so that its premultiplied RGBA are its samples,
    /// exactly halves (half the memory of floats, and the same values).
    /// With alpha, colour is divided by it on reading and multiplied again
    /// by the sampler, which halves do not hold exactly.
    pub(crate) fn half_texels(&self) -> bool {
        let info = &self.file.info;
        info.format == super::TxFormat::Half && matches!(info.channels, 1 | 3)
    }

    /// Tile `(tx, ty)` of level `l`: resident, or read now. A tile that
    /// cannot be read is a zero tile (and the file's error is kept).
    pub(crate) fn tile(self: &Arc<Self>, l: usize, tx: u32, ty: u32) -> Arc<Tile> {
        let lv = &self.file.levels[l];
        let i = lv.first + (ty * lv.nx + tx) as usize;
        let slot = &self.slots[i];
        let mut held = lock(&slot.tile);
        if let Some(t) = held.as_ref() {
            self.hits.fetch_add(1, Relaxed);
            slot.used.store(true, Relaxed);
            return t.clone();
        }
        self.misses.fetch_add(1, Relaxed);
        let tile = match self.file.read_tile(l, tx, ty) {
            Ok(TileData {
                w,
                samples,
                file_bytes,
            }) => {
                self.tiles_read.fetch_add(1, Relaxed);
                self.bytes_read.fetch_add(file_bytes, Relaxed);
                let c = self.file.info.channels as usize;
                let texels = texels(&samples, c, self.half_texels());
                Tile { w, texels }
            }
            Err(e) => {
                self.keep_error(&e);
                let (w, h) = self.file.tile_size(l, tx, ty);
                let n = w as usize * h as usize;
                let texels = match self.half_texels() {
                    true => Texels::Half(vec![0; n].into_boxed_slice()),
                    false => Texels::Float(vec![Vec4::ZERO; n].into_boxed_slice()),
                };
                Tile { w, texels }
            }
        };
        let bytes = tile.bytes();
        let tile = Arc::new(tile);
        *held = Some(tile.clone());
        slot.used.store(true, Relaxed);
        drop(held);
        self.cache.admit(self, i, bytes);
        tile
    }

    /// Keeps `e` as the file's error unless one is kept already.
    pub(crate) fn keep_error(&self, e: &Error) {
        lock(&self.error).get_or_insert_with(|| match e {
            Error::Limits(m) => Kept::Limits(m.clone()),
            e => Kept::Decoding(strip_path(&e.to_string(), self.path())),
        });
    }

    /// Bytes of this file's tiles resident now.
    pub(crate) fn resident_bytes(&self) -> u64 {
        self.resident.load(Relaxed)
    }

    /// The first error met reading a tile, as an error of the file; taken
    /// (the next call gives None unless another tile fails).
    pub(crate) fn take_error(&self) -> Option<Error> {
        lock(&self.error).take().map(|k| match k {
            Kept::Limits(m) => Error::Limits(m),
            Kept::Decoding(m) => Error::decoding(self.path(), m),
        })
    }

    fn stats(&self) -> FileStats {
        FileStats {
            path: self.file.path.clone(),
            tiles: self.slots.len() as u64,
            hits: self.hits.load(Relaxed),
            misses: self.misses.load(Relaxed),
            tiles_read: self.tiles_read.load(Relaxed),
            bytes_read: self.bytes_read.load(Relaxed),
            resident_bytes: self.resident.load(Relaxed),
        }
    }

    /// Every level, whole, read through [`super::read_levels`] (not through
    /// the cache: for the uses that need whole levels).
    pub(crate) fn read_all(&self, load: &crate::io::LoadOptions) -> Result<Vec<crate::Image>> {
        super::read_levels(&self.file, load)
    }
}

/// A decoding message without its leading "PATH: cannot decode: " (the
/// error made from it names the file again).
fn strip_path(message: &str, path: &Path) -> String {
    let prefix = format!("{}: cannot decode: ", path.display());
    message.strip_prefix(&prefix).unwrap_or(message).to_string()
}

impl Drop for CachedFile {
    fn drop(&mut self) {
        let s = &self.cache.shared;
        s.resident.fetch_sub(self.resident.load(Relaxed), Relaxed);
        lock(&s.ring).entries.retain(|e| e.file.strong_count() > 0);
    }
}

/// A pyramid's levels in a tiled file read through a texture cache (what
/// [`crate::MipPyramid::open_cached`] makes), and the levels read whole
/// once something asks for them.
pub(crate) struct TiledSource {
    pub(crate) file: Arc<CachedFile>,
    load: crate::io::LoadOptions,
    whole: OnceLock<Vec<crate::Image>>,
}

impl TiledSource {
    pub(crate) fn new(file: Arc<CachedFile>, load: crate::io::LoadOptions) -> TiledSource {
        TiledSource {
            file,
            load,
            whole: OnceLock::new(),
        }
    }
}

impl crate::mipmap::ExternalLevels for TiledSource {
    fn header(&self) -> (u32, u32, u8) {
        let i = &self.file.file.info;
        (i.width, i.height, i.channels)
    }

    fn sizes(&self) -> Vec<(u32, u32)> {
        self.file.file.levels.iter().map(|l| (l.w, l.h)).collect()
    }

    fn whole(&self) -> &[crate::Image] {
        use crate::image::{Image, TexelData};
        self.whole
            .get_or_init(|| match self.file.read_all(&self.load) {
                Ok(levels) => levels,
                Err(e) => {
                    // Black levels of the file's sizes (one 1x1 level if they
                    // would not fit the limit); the error fails the render.
                    self.file.keep_error(&e);
                    let info = &self.file.file.info;
                    let c = info.channels;
                    let sizes = if info.loaded_bytes() <= self.load.max_bytes {
                        info.level_sizes.clone()
                    } else {
                        vec![(1, 1)]
                    };
                    sizes
                        .into_iter()
                        .filter_map(|(w, h)| {
                            let n = w as usize * h as usize * c as usize;
                            let data = TexelData::F32(vec![0.0; n]);
                            Image::new(w, h, c, crate::color::ColorSpace::Linear, data).ok()
                        })
                        .collect()
                }
            })
    }

    fn byte_size(&self) -> usize {
        let whole: usize = self
            .whole
            .get()
            .map_or(0, |l| l.iter().map(crate::Image::byte_size).sum());
        self.file.resident_bytes() as usize + whole
    }

    fn take_error(&self) -> Option<Error> {
        self.file.take_error()
    }

    fn path(&self) -> &Path {
        self.file.path()
    }

    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
}
