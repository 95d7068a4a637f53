//! Per-thread buffers of the tile loop, reused across tiles: the batch of
//! samples being shaded, the visibility and fragment buffers, the texel and
//! lighting lanes; and the runs of equal triangle ids in them.

use super::planes::TriCache;
use crate::raster::{Fragment, NO_TRIANGLE, TILE_SIZE};
use crate::sampler::{Cursors, TexCoord2D};
use crate::shading::{SpanLighting, SPAN};
use crate::texture::TextureEvalContext;
use glam::{DVec2, Vec3, Vec4};

/// One batch of up to [`SPAN`] samples of one material, anywhere in the tile.
pub(super) struct Batch {
    pub(super) len: usize,
    /// Whether the samples are consecutive pixels of one row (`x` steps by
    /// one, `y` is the same), as [`super::shade::shade_run`] makes them.
    pub(super) row: bool,
    pub(super) ids: [u32; SPAN],
    pub(super) x: [f64; SPAN],
    pub(super) y: [f64; SPAN],
    /// Linear colour and coverage (alpha) per sample.
    pub(super) out: [Vec4; SPAN],
}

impl Default for Batch {
    fn default() -> Self {
        Batch {
            len: 0,
            row: false,
            ids: [0; SPAN],
            x: [0.0; SPAN],
            y: [0.0; SPAN],
            out: [Vec4::ZERO; SPAN],
        }
    }
}

/// Per-thread buffers, reused across tiles.
#[derive(Default)]
pub(super) struct Scratch {
    pub(super) depth: Vec<f32>,
    pub(super) ids: Vec<u32>,
    pub(super) accum: Vec<Vec3>,
    /// This sample position's colour per pixel of the tile.
    pub(super) color: Vec<Vec3>,
    /// With a transparent background: the sums of the samples' coverage
    /// per pixel (`accum` is then premultiplied), and this sample
    /// position's coverage (beside `color`).
    pub(super) accum_a: Vec<f32>,
    pub(super) color_a: Vec<f32>,
    /// This peeling pass's fragments (see [`super::composite`]).
    pub(super) frags: Vec<Fragment>,
    /// Per sample, `max_fragments` slots, their count, the key after which
    /// the next pass looks, and the front-to-back sums (colour, `T`).
    pub(super) slots: Vec<Fragment>,
    pub(super) counts: Vec<u32>,
    pub(super) after: Vec<u64>,
    pub(super) front: Vec<Vec4>,
    pub(super) frag_rgba: Vec<Vec4>,
    pub(super) order: Vec<u32>,
    pub(super) batch: Box<Batch>,
    /// The texture cache's tile cursors of this tile's lookups (cleared
    /// after each tile, freeing the tiles they hold).
    pub(super) cursors: Cursors,
    /// The samples' texture coordinates: `coords[k].u` in [0, 2], the even
    /// integer `uv_base[k].x` that completes it (see [`super::interp`]).
    pub(super) coords: Vec<TexCoord2D>,
    pub(super) uv_base: Vec<DVec2>,
    pub(super) ctxs: Vec<TextureEvalContext>,
    pub(super) tex: Vec<Vec<Vec4>>,
    pub(super) w: Vec<f32>,
    pub(super) light: Box<SpanLighting>,
    /// The shading planes of the triangles this tile shows.
    pub(super) tris: TriCache,
}

/// The end of the run of `v` in `ids` from `from`: the first index at or
/// after `from` whose id is not `v`, or `ids.len()`. Eight ids at a time
/// (a branch-free comparison that vectorises), then one at a time.
#[inline(always)]
pub(super) fn run_end(ids: &[u32], from: usize, v: u32) -> usize {
    let mut i = from;
    while let Some(c) = ids.get(i..i + 8) {
        if c.iter().fold(0, |m, &id| m | (id ^ v)) != 0 {
            break;
        }
        i += 8;
    }
    while i < ids.len() && ids[i] == v {
        i += 1;
    }
    i
}

/// The samples of a tile where the background (`ids` = [`NO_TRIANGLE`])
/// has at least one fragment of `frags` in front of it.
/// A tile holds at most `TILE_SIZE²` samples, so the marks live on the stack
/// (this runs once per sample position of every tile with fragments).
pub(super) fn fragments_over_background(frags: &[Fragment], ids: &[u32]) -> u64 {
    const WORDS: usize = (TILE_SIZE as usize * TILE_SIZE as usize).div_ceil(64);
    debug_assert!(ids.len() <= WORDS * 64);
    let mut seen = [0u64; WORDS];
    let mut count = 0;
    for f in frags {
        let at = f.at as usize;
        if ids.get(at) == Some(&NO_TRIANGLE) && seen[at / 64] & (1 << (at % 64)) == 0 {
            seen[at / 64] |= 1 << (at % 64);
            count += 1;
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fragments_over_the_background_are_counted_once_per_sample() {
        let f = |at| Fragment { at, z: 0.5, tri: 0 };
        let ids = [NO_TRIANGLE, 3, NO_TRIANGLE, NO_TRIANGLE];
        // Two fragments on sample 0, one on the opaque sample 1, one on 3.
        let frags = [f(0), f(1), f(0), f(3)];
        assert_eq!(fragments_over_background(&frags, &ids), 2);
        assert_eq!(fragments_over_background(&[], &ids), 0);
    }

    #[test]
    fn run_end_finds_the_first_other_id() {
        // Runs longer and shorter than the eight-id step, and a run that
        // reaches the end.
        let mut ids = vec![7u32; 21];
        ids[13] = 2;
        ids[14] = 2;
        assert_eq!(run_end(&ids, 0, 7), 13);
        assert_eq!(run_end(&ids, 1, 7), 13);
        assert_eq!(run_end(&ids, 13, 2), 15);
        assert_eq!(run_end(&ids, 15, 7), 21);
        assert_eq!(run_end(&ids, 3, 2), 3, "no run at `from`");
        assert_eq!(run_end(&ids, 21, 7), 21, "from the end");
    }
}
