//! The set-up triangles as the setup's parallel chunks left them: never
//! concatenated, each chunk binned by itself, the frame's bins gathered
//! from the chunks a tile row at a time in parallel.
//!
//! A set-up triangle's id is its chunk's index times [`SETUP_CHUNK`] plus
//! its place in the chunk, so ids keep the order of the triangles (depth
//! ties, fragment order and material runs resolve as with consecutive
//! ids) without a pass that renumbers them. Concatenating the chunks'
//! arrays wrote every triangle's records a second time into fresh pages,
//! and at 1.3 M triangles a frame the kernel's page faults were a large
//! part of the setup.

use crate::raster::{self, Bins, Homogeneous, Plane, RasterTri, TileTris, SUBPIXEL, TILE_SIZE};
use glam::{DMat4, DVec3, DVec4, Vec3};
use rayon::prelude::*;

/// Triangles of a mesh set up by one task: ids are `chunk << CHUNK_BITS |
/// place`.
pub(super) const CHUNK_BITS: u32 = 10;
pub(super) const SETUP_CHUNK: usize = 1 << CHUNK_BITS;
/// Bin entries name a piece by `chunk << PIECE_BITS | place`: a triangle
/// is at most `MAX_POLY - 2` pieces.
const PIECE_BITS: u32 = 13;
const _: () = assert!(SETUP_CHUNK * (crate::raster::clip::MAX_POLY - 2) <= 1 << PIECE_BITS);
/// The most chunks a frame can have (536 M triangles): bin entries are
/// 32 bits.
pub(super) const MAX_CHUNKS: usize = 1 << (32 - PIECE_BITS);

/// A vertex after the vertex stage, 32 bytes: what every triangle that
/// uses it needs (the clip-space position itself is made again for the few
/// triangles that are clipped); kept for the tiles, which make the
/// shading planes from its screen position.
#[derive(Clone, Copy, Debug)]
pub(super) struct PostVertex {
    /// [`Homogeneous::screen`] of the clip-space position.
    pub(super) screen: DVec3,
    /// [`raster::snap`] of the clip-space position if the vertex is inside
    /// every clip plane and that fits in `i32`, else [`OUTSIDE`].
    pub(super) snap: [i32; 2],
}

/// The [`PostVertex::snap`] of a vertex outside a clip plane (the
/// triangles that use it are clipped).
pub(super) const OUTSIDE: [i32; 2] = [i32::MIN; 2];

impl PostVertex {
    pub(super) fn new(clip_from_world: DMat4, p: Vec3, width: u32, height: u32) -> PostVertex {
        let clip = clip_of(clip_from_world, p);
        let mut snap = OUTSIDE;
        if raster::clip::inside(clip) {
            let s = raster::snap(clip, width, height);
            if let (Ok(x), Ok(y)) = (i32::try_from(s[0]), i32::try_from(s[1])) {
                snap = [x, y];
            }
        }
        PostVertex {
            screen: Homogeneous::screen(clip, width, height),
            snap,
        }
    }
}

/// The clip-space position of world-space point `p`.
#[inline]
pub(super) fn clip_of(clip_from_world: DMat4, p: Vec3) -> DVec4 {
    clip_from_world * DVec4::new(p.x as f64, p.y as f64, p.z as f64, 1.0)
}

/// `clip_of(clip_from_world, p).z`, alone: the same products and sums in
/// the same order (glam's `DMat4 * DVec4`, column by column).
#[inline]
pub(super) fn clip_z(clip_from_world: DMat4, p: Vec3) -> f64 {
    let m = clip_from_world;
    m.x_axis.z * p.x as f64 + m.y_axis.z * p.y as f64 + m.z_axis.z * p.z as f64 + m.w_axis.z * 1.0
}

/// Where a set-up triangle came from: its object and its triangle in the
/// object's mesh (displaced, if the material displaces).
#[derive(Clone, Copy, Debug)]
pub(super) struct TriRef {
    pub(super) object: u32,
    pub(super) tri: u32,
}

/// The triangles of one setup task: one object's, of one material.
pub(super) struct Chunk {
    pub(super) object: u32,
    pub(super) material: u32,
    pub(super) transparent: bool,
    /// Triangles that snapped to something (see `Triangles::snapped`).
    pub(super) snapped: usize,
    /// Per set-up triangle, its index in the mesh and its window depth
    /// plane.
    pub(super) tris: Vec<u32>,
    pub(super) depth: Vec<Plane>,
    /// The pieces, [`RasterTri::tri`] their triangle's id.
    pub(super) rasters: Vec<RasterTri>,
    /// The pieces binned: the tiles `[x0, x1) x [y0, y1)` (in tiles) their
    /// boxes touch, and per tile of that window (row-major) its bin
    /// entries, `entries[at[k]..at[k + 1]]`.
    window: [u32; 4],
    at: Vec<u32>,
    entries: Vec<u32>,
}

impl Chunk {
    /// An empty chunk of object `object` (of `material`), with room for
    /// `room` triangles.
    pub(super) fn new(object: usize, material: usize, transparent: bool, room: usize) -> Chunk {
        Chunk {
            object: object as u32,
            material: material as u32,
            transparent,
            snapped: 0,
            // Room for every triangle: pages never written are never
            // faulted in, and growing by doubling would copy them.
            tris: Vec::with_capacity(room),
            depth: Vec::with_capacity(room),
            rasters: Vec::with_capacity(room),
            window: [0; 4],
            at: Vec::new(),
            entries: Vec::new(),
        }
    }

    /// The id of the next triangle set up in chunk `index`.
    #[inline]
    pub(super) fn next_id(&self, index: usize) -> u32 {
        ((index << CHUNK_BITS) | self.tris.len()) as u32
    }

    /// Bins the pieces (of chunk `index`) into the tiles of a
    /// `tiles_x x tiles_y` frame their bounding boxes touch, in order.
    pub(super) fn bin(&mut self, index: usize, tiles_x: u32, tiles_y: u32) {
        let rect = |t: &RasterTri| tile_span(t, tiles_x, tiles_y);
        let mut w = [u32::MAX, u32::MAX, 0, 0];
        for t in &self.rasters {
            let r = rect(t);
            if r[0] < r[2] && r[1] < r[3] {
                w = [
                    w[0].min(r[0]),
                    w[1].min(r[1]),
                    w[2].max(r[2]),
                    w[3].max(r[3]),
                ];
            }
        }
        if w[0] >= w[2] || w[1] >= w[3] {
            return;
        }
        self.window = w;
        let ww = (w[2] - w[0]) as usize;
        let tiles = ww * (w[3] - w[1]) as usize;
        // A counting sort by tile, stable: each tile's entries in order.
        let mut at = vec![0u32; tiles + 1];
        for t in &self.rasters {
            let r = rect(t);
            for ty in r[1]..r[3] {
                let row = (ty - w[1]) as usize * ww;
                for tx in r[0]..r[2] {
                    at[row + (tx - w[0]) as usize + 1] += 1;
                }
            }
        }
        for k in 0..tiles {
            at[k + 1] += at[k];
        }
        let mut next = at.clone();
        self.entries = vec![0; at[tiles] as usize];
        for (p, t) in self.rasters.iter().enumerate() {
            let r = rect(t);
            let piece = ((index << PIECE_BITS) | p) as u32;
            for ty in r[1]..r[3] {
                let row = (ty - w[1]) as usize * ww;
                for tx in r[0]..r[2] {
                    let k = row + (tx - w[0]) as usize;
                    self.entries[next[k] as usize] = piece;
                    next[k] += 1;
                }
            }
        }
        self.at = at;
    }

    /// This chunk's entries of tile (`tx`, `ty`) (none outside its window).
    #[inline]
    fn tile(&self, tx: u32, ty: u32) -> &[u32] {
        let w = self.window;
        if tx < w[0] || tx >= w[2] || ty < w[1] || ty >= w[3] {
            return &[];
        }
        let k = (ty - w[1]) as usize * (w[2] - w[0]) as usize + (tx - w[0]) as usize;
        &self.entries[self.at[k] as usize..self.at[k + 1] as usize]
    }
}

/// The tiles `[x0, x1) x [y0, y1)` of a `tiles_x x tiles_y` frame that
/// piece `t`'s bounding box touches (as [`Bins::new`] bins it).
#[inline]
fn tile_span(t: &RasterTri, tiles_x: u32, tiles_y: u32) -> [u32; 4] {
    let tile_fixed = TILE_SIZE as i64 * SUBPIXEL;
    let [x0, y0, x1, y1] = t.bounds();
    let tx0 = x0.div_euclid(tile_fixed).max(0);
    let ty0 = y0.div_euclid(tile_fixed).max(0);
    let tx1 = x1.div_euclid(tile_fixed).min(tiles_x as i64 - 1);
    let ty1 = y1.div_euclid(tile_fixed).min(tiles_y as i64 - 1);
    if tx0 > tx1 || ty0 > ty1 {
        return [0; 4];
    }
    [tx0 as u32, ty0 as u32, tx1 as u32 + 1, ty1 as u32 + 1]
}

/// The frame's set-up triangles, chunk by chunk.
pub(super) struct TriStore {
    chunks: Vec<Chunk>,
    /// Per object, its vertices after the vertex stage.
    post: Vec<Vec<PostVertex>>,
    /// Per chunk, its material (compact: looked up per run of ids).
    materials: Vec<u32>,
}

impl TriStore {
    pub(super) fn new(chunks: Vec<Chunk>, post: Vec<Vec<PostVertex>>) -> TriStore {
        let materials = chunks.iter().map(|c| c.material).collect();
        TriStore {
            chunks,
            post,
            materials,
        }
    }

    /// The [`Homogeneous::screen`] position of object `o`'s vertex `v`.
    #[inline]
    pub(super) fn screen(&self, o: usize, v: usize) -> DVec3 {
        self.post[o][v].screen
    }

    /// The number of chunks (`id >> CHUNK_BITS` is below it).
    pub(super) fn chunk_count(&self) -> usize {
        self.chunks.len()
    }

    /// The material of triangle `id`.
    #[inline(always)]
    pub(super) fn material(&self, id: u32) -> u32 {
        self.materials[(id >> CHUNK_BITS) as usize]
    }

    /// Where triangle `id` came from.
    #[inline]
    pub(super) fn tri_ref(&self, id: u32) -> TriRef {
        let c = &self.chunks[(id >> CHUNK_BITS) as usize];
        TriRef {
            object: c.object,
            tri: c.tris[id as usize & (SETUP_CHUNK - 1)],
        }
    }

    /// The bins of the opaque (or the `transparent`) pieces of a
    /// `width x height` frame: per tile the chunks' entries in chunk order,
    /// the order in which [`Bins::new`] would bin the concatenated pieces.
    /// A tile row at a time, in parallel; each bin allocated once at its
    /// size.
    pub(super) fn bins(&self, transparent: bool, width: u32, height: u32) -> Bins {
        let tiles_x = width.div_ceil(TILE_SIZE);
        let tiles_y = height.div_ceil(TILE_SIZE);
        let rows: Vec<Vec<Vec<u32>>> = (0..tiles_y)
            .into_par_iter()
            .map(|ty| {
                let mine: Vec<&Chunk> = self
                    .chunks
                    .iter()
                    .filter(|c| c.transparent == transparent)
                    .filter(|c| c.window[1] <= ty && ty < c.window[3])
                    .collect();
                (0..tiles_x)
                    .map(|tx| {
                        let n = mine.iter().map(|c| c.tile(tx, ty).len()).sum();
                        let mut bin = Vec::with_capacity(n);
                        for c in &mine {
                            bin.extend_from_slice(c.tile(tx, ty));
                        }
                        bin
                    })
                    .collect()
            })
            .collect();
        Bins {
            tiles_x,
            tiles_y,
            bins: rows.into_iter().flatten().collect(),
        }
    }
}

impl TileTris for TriStore {
    #[inline(always)]
    fn raster(&self, r: u32) -> &RasterTri {
        &self.chunks[(r >> PIECE_BITS) as usize].rasters[r as usize & ((1 << PIECE_BITS) - 1)]
    }

    #[inline(always)]
    fn depth_plane(&self, tri: u32) -> &Plane {
        &self.chunks[(tri >> CHUNK_BITS) as usize].depth[tri as usize & (SETUP_CHUNK - 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The chunks' own binning, gathered per tile, against `Bins::new` of
    /// all their pieces concatenated in chunk order: the same entries in
    /// the same order, per tile, for opaque and transparent chunks apart
    /// (pieces partly or wholly off the frame, of every size, chunks of
    /// different lengths, an empty one).
    #[test]
    fn chunk_bins_gather_to_the_bins_of_the_concatenated_pieces() {
        let (width, height) = (300u32, 170u32);
        let mut x = 0x243f_6a88_85a3_08d3u64;
        let mut rnd = move |n: i64| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x % n as u64) as i64
        };
        let lengths = [700usize, 0, 1024, 35, 300, 1];
        let mut chunks = Vec::new();
        for (index, &len) in lengths.iter().enumerate() {
            let transparent = index % 3 == 2;
            let mut c = Chunk::new(index, 0, transparent, len);
            while c.rasters.len() < len {
                // Sizes from under a pixel to beyond the frame.
                let size = [3 * SUBPIXEL, 40 * SUBPIXEL, 400 * SUBPIXEL][rnd(3) as usize];
                let (cx, cy) = (
                    rnd(420 * SUBPIXEL) - 60 * SUBPIXEL,
                    rnd(260 * SUBPIXEL) - 45 * SUBPIXEL,
                );
                let v = [0, 1, 2].map(|_| [cx + rnd(size), cy + rnd(size)]);
                if let Some(t) = RasterTri::new(v, false, c.next_id(index)) {
                    c.rasters.push(t);
                }
            }
            c.bin(index, width.div_ceil(TILE_SIZE), height.div_ceil(TILE_SIZE));
            chunks.push(c);
        }
        let store = TriStore::new(chunks, Vec::new());
        let mut entries = 0;
        for transparent in [false, true] {
            let mut all = Vec::new();
            let mut ids = Vec::new();
            for (index, c) in store.chunks.iter().enumerate() {
                if c.transparent == transparent {
                    for (p, t) in c.rasters.iter().enumerate() {
                        all.push(*t);
                        ids.push(((index << PIECE_BITS) | p) as u32);
                    }
                }
            }
            let want = Bins::new(&all, width, height);
            let got = store.bins(transparent, width, height);
            assert_eq!((got.tiles_x, got.tiles_y), (want.tiles_x, want.tiles_y));
            for (k, (g, w)) in got.bins.iter().zip(&want.bins).enumerate() {
                let w: Vec<u32> = w.iter().map(|&i| ids[i as usize]).collect();
                assert_eq!(g, &w, "tile {k}, transparent {transparent}");
                entries += g.len();
            }
        }
        // Most pieces land in a tile, many in several.
        assert!(entries > 2000, "{entries}");
    }
}
