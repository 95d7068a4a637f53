//! Texels of a tiled file read through the texture cache
//! ([`crate::TextureCache`]): the cursor that keeps a lookup batch's tiles
//! (the format `formats::Tiles` reads through it).
//!
//! The texels are the tiles' premultiplied linear RGBA, made when a tile is
//! read as `Wide<f32, C, false>` decodes a texel of a float level in memory,
//! so a texture read through the cache samples to exactly the values of the
//! same file loaded whole ([`crate::MipPyramid::open`]), whatever the
//! cache's size. The AVX2 path (`simd`) reads them through the same cursor.
//!
//! The cursor is a small direct-mapped table of the last tiles the batch
//! touched (level and tile coordinates, a pointer to the samples, and the
//! tile's handle that keeps them alive). A texel read is a shift or a
//! division, a compare and a load; only a tile the cursor does not hold
//! goes to the shared cache.

use crate::tiled::{CachedFile, Tile};
use glam::Vec4;
use std::cell::{Cell, RefCell};
use std::sync::Arc;

/// Entries of a cursor: enough for the two levels of a trilinear probe
/// across tile corners, and the probes of a footprint along a few tiles.
const WAYS: usize = 16;

/// A key no tile has (levels are below 64).
const NO_TILE: u64 = u64::MAX;

/// A cursor's entries for the AVX2 path, which looks tiles up eight lanes
/// at a time: entry `way` of a tile `(d, tx, ty)` is
/// `(tx ^ 5 ty ^ 3 d) mod 16`, and it holds that tile when `keys[way]` is
/// `d << 58 | ty << 29 | tx`; then `bases[way]` is the address of its first
/// texel and the low 32 bits of `rows[way]` its row length (each an array
/// of 16 `i64`). Valid while the cursor enters no tile.
#[cfg(target_arch = "x86_64")]
pub(super) struct Table {
    pub(super) shift_x: u32,
    pub(super) shift_y: u32,
    pub(super) keys: *const i64,
    pub(super) bases: *const i64,
    pub(super) rows: *const i32,
}

/// The tiles of one file that a batch (or the batches of a [`Cursors`])
/// looked up last. Not shared between threads.
pub(super) struct TileCursor {
    file: Arc<CachedFile>,
    /// log2 of the tile sides.
    shift_x: u32,
    shift_y: u32,
    /// log2 of a texel's bytes: 3 for halves, 4 for floats.
    texel_shift: u32,
    /// Per entry: the key `level << 58 | ty << 29 | tx`, the tile's first
    /// byte and its row length in texels (arrays of their own, so that the
    /// AVX2 path gathers them: see [`TileCursor::table`]).
    keys: [Cell<u64>; WAYS],
    bases: [Cell<*const u8>; WAYS],
    rows: [Cell<usize>; WAYS],
    /// The tiles the entries point into, kept alive while they are entered.
    held: RefCell<[Option<Arc<Tile>>; WAYS]>,
}

impl TileCursor {
    pub(super) fn new(file: &Arc<CachedFile>) -> TileCursor {
        let info = &file.file.info;
        TileCursor {
            file: file.clone(),
            shift_x: info.tile_width.trailing_zeros(),
            shift_y: info.tile_height.trailing_zeros(),
            texel_shift: if file.half_texels() { 3 } else { 4 },
            keys: std::array::from_fn(|_| Cell::new(NO_TILE)),
            bases: std::array::from_fn(|_| Cell::new(std::ptr::null())),
            rows: std::array::from_fn(|_| Cell::new(0)),
            held: RefCell::new(std::array::from_fn(|_| None)),
        }
    }

    /// The (width, height) of each level of the file.
    pub(super) fn level_sizes(&self) -> impl ExactSizeIterator<Item = (u32, u32)> + '_ {
        self.file.file.levels.iter().map(|l| (l.w, l.h))
    }

    /// The entries as the AVX2 path reads them (see [`Table`]).
    #[cfg(target_arch = "x86_64")]
    pub(super) fn table(&self) -> Table {
        Table {
            shift_x: self.shift_x,
            shift_y: self.shift_y,
            keys: self.keys.as_ptr() as *const i64,
            bases: self.bases.as_ptr() as *const i64,
            rows: self.rows.as_ptr() as *const i32,
        }
    }

    /// Whether the texels are halves (else floats; see
    /// [`CachedFile::half_texels`]).
    #[inline(always)]
    pub(super) fn half(&self) -> bool {
        self.texel_shift == 3
    }

    /// Texel (x, y) of level `d` (inside the level).
    #[inline(always)]
    pub(super) fn texel(&self, d: u32, x: usize, y: usize) -> Vec4 {
        // SAFETY: `at` gives a texel of a tile the cursor holds.
        unsafe { self.load(self.at(d, x, y)) }
    }

    /// The texel at `p`, a texel of a tile the cursor holds.
    ///
    /// # Safety
    /// `p` must be such a texel, given since the cursor's last change.
    #[inline(always)]
    pub(super) unsafe fn load(&self, p: *const u8) -> Vec4 {
        if self.half() {
            let t = unsafe { *(p as *const u64) };
            let h = |k: u32| half::f16::from_bits((t >> k) as u16).to_f32();
            Vec4::new(h(0), h(16), h(32), h(48))
        } else {
            unsafe { *(p as *const Vec4) }
        }
    }

    /// Where texel (x, y) of level `d` (inside the level) is, valid until
    /// the cursor enters another tile into the same entry: read it before
    /// the next call.
    #[inline(always)]
    fn at(&self, d: u32, x: usize, y: usize) -> *const u8 {
        let (base, row) = self.tile_of(d, x >> self.shift_x, y >> self.shift_y);
        self.within(base, row, x, y)
    }

    /// The entered tile (tx, ty) of level `d`: its first texel and row length.
    #[inline(always)]
    fn tile_of(&self, d: u32, tx: usize, ty: usize) -> (*const u8, usize) {
        let key = (d as u64) << 58 | (ty as u64) << 29 | tx as u64;
        let way = (tx ^ ty.wrapping_mul(5) ^ (d as usize).wrapping_mul(3)) % WAYS;
        if self.keys[way].get() != key {
            self.enter(way, key, d, tx as u32, ty as u32);
        }
        (self.bases[way].get(), self.rows[way].get())
    }

    /// Texel (x, y) of the level in its tile (`base`, `row`) just given by
    /// `tile_of`.
    #[inline(always)]
    fn within(&self, base: *const u8, row: usize, x: usize, y: usize) -> *const u8 {
        let lx = x & ((1 << self.shift_x) - 1);
        let ly = y & ((1 << self.shift_y) - 1);
        // SAFETY: `base` points to the texels of the tile held in `held`
        // for the entry `tile_of` just gave, alive until that entry is
        // replaced; (lx, ly) lies inside the tile because (x, y) lies inside
        // the level and the tile covers its texels of it, and the tile has
        // `row` texels a row.
        unsafe { base.add((ly * row + lx) << self.texel_shift) }
    }

    /// Where texels (x, ya) and (x, yb) of level `d` are, when x + 1 lies in
    /// the level and all four texels (x, ya), (x + 1, ya), (x, yb), (x + 1,
    /// yb) lie in one tile (so that each row's two are adjacent in memory);
    /// None otherwise. Read them before the cursor's next call.
    #[inline(always)]
    pub(super) fn rows_at(
        &self,
        d: u32,
        x: usize,
        ya: usize,
        yb: usize,
    ) -> Option<(*const u8, *const u8)> {
        let tx = x >> self.shift_x;
        let ty = ya >> self.shift_y;
        if (x + 1) >> self.shift_x != tx || yb >> self.shift_y != ty {
            return None;
        }
        let (base, row) = self.tile_of(d, tx, ty);
        Some((self.within(base, row, x, ya), self.within(base, row, x, yb)))
    }

    /// Texels (xa, ya), (xb, ya), (xa, yb), (xb, yb) of level `d` (all
    /// inside it): one tile lookup when all four lie in one tile (most
    /// bilinear taps).
    #[inline(always)]
    pub(super) fn quad(&self, d: u32, xa: usize, xb: usize, ya: usize, yb: usize) -> [Vec4; 4] {
        let (ta, tb) = (xa >> self.shift_x, xb >> self.shift_x);
        let (ua, ub) = (ya >> self.shift_y, yb >> self.shift_y);
        if ta == tb && ua == ub {
            let (base, row) = self.tile_of(d, ta, ua);
            // SAFETY: `within` gives texels of the tile just entered.
            [(xa, ya), (xb, ya), (xa, yb), (xb, yb)]
                .map(|(x, y)| unsafe { self.load(self.within(base, row, x, y)) })
        } else {
            [(xa, ya), (xb, ya), (xa, yb), (xb, yb)].map(|(x, y)| self.texel(d, x, y))
        }
    }

    /// Puts tile (tx, ty) of level `d` into entry `way`.
    #[cold]
    fn enter(&self, way: usize, key: u64, d: u32, tx: u32, ty: u32) {
        let tile = self.file.tile(d as usize, tx, ty);
        self.bases[way].set(tile.as_ptr());
        self.rows[way].set(tile.w as usize);
        self.keys[way].set(key);
        self.held.borrow_mut()[way] = Some(tile);
    }
}

/// Tile cursors kept from one lookup batch to the next: a renderer's thread
/// makes one and passes it to every batch of a screen tile
/// ([`crate::Sampler::sample_batch_in`]), so that a batch starts with the
/// tiles the batches before it entered instead of looking each up in the
/// shared cache again. It holds up to [`Cursors::FILES`] files' cursors
/// (the least recently used is dropped for a new one), each with up to 16
/// tiles alive: clear it (or drop it) when the batches that share it are
/// done, so that evicted tiles are freed. Results are the same with or
/// without it.
#[derive(Default)]
pub struct Cursors {
    /// Most recently used first.
    held: RefCell<Vec<TileCursor>>,
}

impl Cursors {
    /// Files whose cursors are kept at once.
    pub const FILES: usize = 8;

    /// Drops every cursor, and so the tiles they hold.
    pub fn clear(&mut self) {
        self.held.get_mut().clear();
    }

    /// Calls `f` with the cursor of `file`, made if it is not held.
    pub(super) fn with<R>(&self, file: &Arc<CachedFile>, f: impl FnOnce(&TileCursor) -> R) -> R {
        let mut held = self.held.borrow_mut();
        match held.iter().position(|c| Arc::ptr_eq(&c.file, file)) {
            Some(0) => {}
            Some(i) => held[..=i].rotate_right(1),
            None => {
                if held.len() == Self::FILES {
                    held.pop();
                }
                held.insert(0, TileCursor::new(file));
            }
        }
        f(&held[0])
    }
}

impl std::fmt::Debug for Cursors {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let n = self.held.try_borrow().map_or(0, |h| h.len());
        f.debug_struct("Cursors").field("files", &n).finish()
    }
}
