//! Texels of a tiled file read through the texture cache
//! ([`crate::TextureCache`]): the format [`Tiles`] and the cursor that
//! keeps a lookup batch's tiles.
//!
//! The samples are the tiles' straight-alpha linear floats, decoded as
//! `Wide<f32, C, false>` decodes a float level in memory, so a texture read
//! through the cache samples to exactly the values of the same file loaded
//! whole ([`crate::MipPyramid::open`]), whatever the cache's size.
//!
//! The cursor is a small direct-mapped table of the last tiles the batch
//! touched (level and tile coordinates, a pointer to the samples, and the
//! tile's handle that keeps them alive). A texel read is a shift or a
//! division, a compare and a load; only a tile the cursor does not hold
//! goes to the shared cache.

use super::formats::{assemble, Format};
use super::level::Level;
use crate::tiled::{CachedFile, Tile};
use glam::Vec4;
use std::cell::{Cell, RefCell};
use std::sync::Arc;

/// Entries of a cursor: enough for the two levels of a trilinear probe
/// across tile corners, and the probes of a footprint along a few tiles.
const WAYS: usize = 16;

/// A key no tile has (levels are below 64).
const NO_TILE: u64 = u64::MAX;

/// One batch's tiles of one file. Not shared between threads (each batch
/// makes its own).
pub(super) struct TileCursor<'a> {
    file: &'a Arc<CachedFile>,
    /// log2 of the tile sides.
    shift_x: u32,
    shift_y: u32,
    /// Per entry: the key `level << 58 | ty << 29 | tx`, the tile's first
    /// sample and its row length in texels.
    keys: [Cell<u64>; WAYS],
    rows: [Cell<(*const f32, usize)>; WAYS],
    /// The tiles the entries point into, kept alive while they are entered.
    held: RefCell<[Option<Arc<Tile>>; WAYS]>,
}

impl<'a> TileCursor<'a> {
    pub(super) fn new(file: &'a Arc<CachedFile>) -> TileCursor<'a> {
        let info = &file.file.info;
        TileCursor {
            file,
            shift_x: info.tile_width.trailing_zeros(),
            shift_y: info.tile_height.trailing_zeros(),
            keys: std::array::from_fn(|_| Cell::new(NO_TILE)),
            rows: std::array::from_fn(|_| Cell::new((std::ptr::null(), 0))),
            held: RefCell::new(std::array::from_fn(|_| None)),
        }
    }

    /// The `C` samples of texel (x, y) of level `d` (inside the level).
    #[inline(always)]
    fn texel<const C: usize>(&self, d: u32, x: usize, y: usize) -> [f32; C] {
        let (base, row) = self.tile_of(d, x >> self.shift_x, y >> self.shift_y);
        self.read::<C>(base, row, x, y)
    }

    /// The entered tile (tx, ty) of level `d`: its first sample and row length.
    #[inline(always)]
    fn tile_of(&self, d: u32, tx: usize, ty: usize) -> (*const f32, usize) {
        let key = (d as u64) << 58 | (ty as u64) << 29 | tx as u64;
        let way = (tx ^ ty.wrapping_mul(5) ^ (d as usize).wrapping_mul(3)) % WAYS;
        if self.keys[way].get() != key {
            self.enter(way, key, d, tx as u32, ty as u32);
        }
        self.rows[way].get()
    }

    /// Texel (x, y) of the level, from its tile (`base`, `row`) just given
    /// by `tile_of`.
    #[inline(always)]
    fn read<const C: usize>(&self, base: *const f32, row: usize, x: usize, y: usize) -> [f32; C] {
        let lx = x & ((1 << self.shift_x) - 1);
        let ly = y & ((1 << self.shift_y) - 1);
        // SAFETY: `base` points to the samples of the tile held in `held`
        // for the entry `tile_of` just gave (and nothing has entered another
        // tile since: the cursor is not Sync and `read` follows `tile_of`
        // directly), alive until that entry is replaced; (lx, ly) lies
        // inside the tile because (x, y) lies inside the level and the tile
        // covers its texels of it, and the tile has `row` texels of C
        // samples a row.
        unsafe { *(base.add((ly * row + lx) * C) as *const [f32; C]) }
    }

    /// Texels (xa, ya), (xb, ya), (xa, yb), (xb, yb) of level `d`: one tile
    /// lookup when all four lie in one tile (most bilinear taps).
    #[inline(always)]
    fn quad<const C: usize>(
        &self,
        d: u32,
        xa: usize,
        xb: usize,
        ya: usize,
        yb: usize,
    ) -> [[f32; C]; 4] {
        let (ta, tb) = (xa >> self.shift_x, xb >> self.shift_x);
        let (ua, ub) = (ya >> self.shift_y, yb >> self.shift_y);
        if ta == tb && ua == ub {
            let (base, row) = self.tile_of(d, ta, ua);
            [
                self.read::<C>(base, row, xa, ya),
                self.read::<C>(base, row, xb, ya),
                self.read::<C>(base, row, xa, yb),
                self.read::<C>(base, row, xb, yb),
            ]
        } else {
            [
                self.texel::<C>(d, xa, ya),
                self.texel::<C>(d, xb, ya),
                self.texel::<C>(d, xa, yb),
                self.texel::<C>(d, xb, yb),
            ]
        }
    }

    /// Puts tile (tx, ty) of level `d` into entry `way`.
    #[cold]
    fn enter(&self, way: usize, key: u64, d: u32, tx: u32, ty: u32) {
        let tile = self.file.tile(d as usize, tx, ty);
        self.rows[way].set((tile.samples.as_ptr(), tile.w as usize));
        self.keys[way].set(key);
        self.held.borrow_mut()[way] = Some(tile);
    }
}

/// Texels of `C` channels read through a [`TileCursor`].
#[derive(Clone, Copy)]
pub(super) struct Tiles<'a, const C: usize>(pub(super) &'a TileCursor<'a>);

impl<const C: usize> Format for Tiles<'_, C> {
    /// The levels hold no samples (see [`Level::data`]).
    type S = f32;
    #[inline(always)]
    fn fetch(self, l: &Level<'_, f32>, texel: usize) -> Vec4 {
        let w = l.w as usize;
        let (x, y) = if l.mask_w >= 0 {
            (texel & l.mask_w as usize, texel >> w.trailing_zeros())
        } else {
            (texel % w, texel / w)
        };
        texel4::<C>(self.0.texel::<C>(l.d, x, y))
    }

    #[inline(always)]
    fn fetch_quad(
        self,
        l: &Level<'_, f32>,
        xa: usize,
        xb: usize,
        ya: usize,
        yb: usize,
    ) -> [Vec4; 4] {
        self.0.quad::<C>(l.d, xa, xb, ya, yb).map(texel4::<C>)
    }
}

/// A texel's `C` straight-alpha samples as premultiplied RGBA (as
/// `Wide<f32, C, false>` decodes them).
#[inline(always)]
fn texel4<const C: usize>(t: [f32; C]) -> Vec4 {
    let mut s = [0.0; 4];
    s[..C].copy_from_slice(&t);
    assemble::<C>(s)
}
