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
        PostVertex::of_clip(clip, [clip.x / clip.w, clip.y / clip.w], width, height)
    }

    /// The vertex at clip-space position `clip`, whose NDC `x`, `y` are
    /// `ndc` (`clip.x / clip.w`, `clip.y / clip.w`).
    #[inline(always)]
    fn of_clip(clip: DVec4, ndc: [f64; 2], width: u32, height: u32) -> PostVertex {
        let mut snap = OUTSIDE;
        if raster::clip::inside(clip) {
            let s = raster::snap_ndc(ndc[0], ndc[1], width, height);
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

/// The vertex stage of `positions`: [`PostVertex::new`] of each, in
/// parallel blocks (each thread first touches the pages it writes).
pub(super) fn post_vertices(
    clip_from_world: DMat4,
    positions: &[Vec3],
    width: u32,
    height: u32,
) -> Vec<PostVertex> {
    const BLOCK: usize = 4096;
    let n = positions.len();
    let mut out = Vec::with_capacity(n);
    out.spare_capacity_mut()[..n]
        .par_chunks_mut(BLOCK)
        .zip(positions.par_chunks(BLOCK))
        .for_each(|(o, p)| post_block(clip_from_world, p, width, height, o));
    // SAFETY: `post_block` wrote each of the first `n` elements.
    unsafe { out.set_len(n) };
    out
}

/// Writes [`PostVertex::new`] of `p[k]` to `out[k]`, every `k` (the two
/// are the same length): four at a time with AVX2, where the CPU has it.
fn post_block(
    m: DMat4,
    p: &[Vec3],
    width: u32,
    height: u32,
    out: &mut [std::mem::MaybeUninit<PostVertex>],
) {
    debug_assert_eq!(p.len(), out.len());
    let mut done = 0;
    #[cfg(target_arch = "x86_64")]
    if crate::cpu::avx2() {
        // SAFETY: the CPU has AVX2 (checked by `cpu::avx2`).
        done = unsafe { post_block_avx2(m, p, width, height, out) };
    }
    for (o, &p) in out[done..].iter_mut().zip(&p[done..]) {
        o.write(PostVertex::new(m, p, width, height));
    }
}

/// [`post_block`]'s clip-space positions and their two divisions, four
/// vertices at a time (the same products and sums in the same order as
/// glam's `DMat4 * DVec4`, no fused multiply-add); the rest per vertex by
/// the same [`PostVertex::of_clip`]. Returns how many vertices it wrote
/// (a multiple of four).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn post_block_avx2(
    m: DMat4,
    p: &[Vec3],
    width: u32,
    height: u32,
    out: &mut [std::mem::MaybeUninit<PostVertex>],
) -> usize {
    use std::arch::x86_64::*;
    let n = p.len().min(out.len()) / 4 * 4;
    let axes = [m.x_axis, m.y_axis, m.z_axis, m.w_axis];
    let col = |c: usize| axes.map(|a| _mm256_set1_pd(a[c]));
    let rows = [col(0), col(1), col(2), col(3)];
    let one = _mm256_set1_pd(1.0);
    for k in (0..n).step_by(4) {
        let q = &p[k..k + 4];
        let lane = |f: fn(&Vec3) -> f32| {
            _mm256_setr_pd(
                f(&q[0]) as f64,
                f(&q[1]) as f64,
                f(&q[2]) as f64,
                f(&q[3]) as f64,
            )
        };
        let (x, y, z) = (lane(|v| v.x), lane(|v| v.y), lane(|v| v.z));
        let c = rows.map(|r| {
            let s = _mm256_mul_pd(r[0], x);
            let s = _mm256_add_pd(s, _mm256_mul_pd(r[1], y));
            let s = _mm256_add_pd(s, _mm256_mul_pd(r[2], z));
            _mm256_add_pd(s, _mm256_mul_pd(r[3], one))
        });
        let nx = _mm256_div_pd(c[0], c[3]);
        let ny = _mm256_div_pd(c[1], c[3]);
        let mut v = [[0.0f64; 4]; 6];
        for (dst, src) in v.iter_mut().zip([c[0], c[1], c[2], c[3], nx, ny]) {
            // SAFETY: `dst` holds four doubles.
            unsafe { _mm256_storeu_pd(dst.as_mut_ptr(), src) };
        }
        for j in 0..4 {
            let clip = DVec4::new(v[0][j], v[1][j], v[2][j], v[3][j]);
            out[k + j].write(PostVertex::of_clip(clip, [v[4][j], v[5][j]], width, height));
        }
    }
    n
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
        // Each piece's tiles, found once for the three passes.
        let spans: Vec<[u32; 4]> = self
            .rasters
            .iter()
            .map(|t| tile_span(t, tiles_x, tiles_y))
            .collect();
        let mut w = [u32::MAX, u32::MAX, 0, 0];
        for r in &spans {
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
        for r in &spans {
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
        for (p, r) in spans.iter().enumerate() {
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
    use crate::math::xorshift::XorShift;

    /// The vertex stage by blocks (four vertices at a time with AVX2)
    /// against `PostVertex::new` vertex by vertex, bit for bit: points in
    /// view, beside it, behind the eye, on the eye plane, huge, NaN and
    /// infinite, more than one block and a tail that is not four long.
    #[test]
    fn vertex_stage_blocks_match_vertex_by_vertex() {
        #[cfg(target_arch = "x86_64")]
        if !crate::cpu::avx2() {
            eprintln!("note: no AVX2 here, the block path is the per-vertex one");
        }
        let view = DMat4::look_at_rh(DVec3::new(0.0, 3.0, 9.0), DVec3::ZERO, DVec3::Y);
        let m = DMat4::perspective_rh_gl(0.8, 16.0 / 9.0, 0.1, 100.0) * view;
        let mut rng = XorShift::new(0x9e37_79b9_7f4a_7c15);
        let mut rnd = move || rng.unit_f64();
        let special = [
            0.0,
            9.0,
            3.0,
            1e30,
            -1e30,
            f32::NAN,
            f32::INFINITY,
            f32::MIN_POSITIVE,
        ];
        let mut p: Vec<Vec3> = (0..9003)
            .map(|k| {
                let scale = [2.0, 20.0, 2000.0][k % 3];
                let mut c = || ((rnd() - 0.5) * scale) as f32;
                let mut v = Vec3::new(c(), c(), c());
                if k % 17 == 0 {
                    v[k % 3] = special[k / 17 % special.len()];
                }
                v
            })
            .collect();
        // On the eye's plane (w = 0) and at the eye.
        p.extend([Vec3::new(1.0, 3.0, 9.0), Vec3::new(0.0, 3.0, 9.0)]);
        for (w, h) in [(1920, 1080), (7, 5)] {
            let got = post_vertices(m, &p, w, h);
            assert_eq!(got.len(), p.len());
            for (k, (g, &q)) in got.iter().zip(&p).enumerate() {
                let e = PostVertex::new(m, q, w, h);
                assert_eq!(g.snap, e.snap, "vertex {k} {q}");
                let bits = |v: DVec3| v.to_array().map(f64::to_bits);
                assert_eq!(bits(g.screen), bits(e.screen), "vertex {k} {q}");
            }
        }
    }

    /// The chunks' own binning, gathered per tile, against `Bins::new` of
    /// all their pieces concatenated in chunk order: the same entries in
    /// the same order, per tile, for opaque and transparent chunks apart
    /// (pieces partly or wholly off the frame, of every size, chunks of
    /// different lengths, an empty one).
    #[test]
    fn chunk_bins_gather_to_the_bins_of_the_concatenated_pieces() {
        let (width, height) = (300u32, 170u32);
        let mut rng = XorShift::new(0x243f_6a88_85a3_08d3);
        let mut rnd = move |n: i64| rng.below(n);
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
