//! The tiled rasterizer: homogeneous triangle setup, clipping, fixed-point
//! edge functions with a top-left fill rule, binning to tiles and the
//! per-tile depth (visibility) pass.
//!
//! Coverage is computed on clipped, snapped triangles (8 sub-pixel bits,
//! exact 64-bit edge functions, so shared edges give neither cracks nor
//! double hits). Attributes are *not* interpolated along clipped edges:
//! every triangle keeps the homogeneous plane equations of its original
//! three vertices (Olano & Greer 1997), `attr/w = a·X + b·Y + c` and
//! `1/w = a_q·X + b_q·Y + c_q` in pixel coordinates, which are exact
//! everywhere on the triangle, even for triangles that cross the near plane.

pub mod clip;

use glam::{DVec3, DVec4};
#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

/// Sub-pixel precision of the snapped vertex coordinates (bits).
pub const SUBPIXEL_BITS: u32 = 8;
/// One pixel in fixed-point units.
pub const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
/// Tile side in pixels.
pub const TILE_SIZE: u32 = 64;

/// A linear function of the film position: `a·X + b·Y + c`, with `X, Y` in
/// pixels (pixel (i, j)'s centre is (i + 0.5, j + 0.5)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Plane {
    /// d/dX.
    pub a: f64,
    /// d/dY.
    pub b: f64,
    /// Value at (0, 0).
    pub c: f64,
}

impl Plane {
    /// The value at `(x, y)`.
    #[inline(always)]
    pub fn at(&self, x: f64, y: f64) -> f64 {
        self.a * x + self.b * y + self.c
    }

    /// This plane times `s`.
    pub fn scaled(&self, s: f64) -> Plane {
        Plane {
            a: self.a * s,
            b: self.b * s,
            c: self.c * s,
        }
    }
}

/// The homogeneous interpolation setup of one triangle: the functions
/// `k_i(X, Y) = λ_i / w` whose sum is `1/w` and with which any vertex
/// attribute `f` gives `f/w = Σ k_i f_i`.
#[derive(Clone, Copy, Debug)]
pub struct Homogeneous {
    r: [DVec3; 3],
}

impl Homogeneous {
    /// Sets up the clip-space triangle `clip` for a `width x height` image.
    /// `None` if the triangle is degenerate (zero area, or its plane
    /// passes through the eye).
    pub fn new(clip: &[DVec4; 3], width: u32, height: u32) -> Option<Homogeneous> {
        Homogeneous::from_screen(&clip.map(|p| Homogeneous::screen(p, width, height)))
    }

    /// The homogeneous screen position `(X w, Y w, w)` of clip-space point
    /// `p` in a `width x height` image (what [`Homogeneous::from_screen`]
    /// takes, a vertex at a time).
    #[inline]
    pub fn screen(p: DVec4, width: u32, height: u32) -> DVec3 {
        let (hw, hh) = (width as f64 / 2.0, height as f64 / 2.0);
        DVec3::new(hw * (p.x + p.w), hh * (p.w - p.y), p.w)
    }

    /// [`Homogeneous::new`] from the vertices' [`Homogeneous::screen`]
    /// positions.
    #[inline]
    pub fn from_screen(c: &[DVec3; 3]) -> Option<Homogeneous> {
        let r0 = c[1].cross(c[2]);
        if !Homogeneous::solvable(c, r0) {
            return None;
        }
        let r1 = c[2].cross(c[0]);
        let r2 = c[0].cross(c[1]);
        let inv = 1.0 / c[0].dot(r0);
        Some(Homogeneous {
            r: [r0 * inv, r1 * inv, r2 * inv],
        })
    }

    /// [`Homogeneous::from_screen`] of a triangle for which
    /// [`Homogeneous::exists`] is true (its test not made again).
    #[inline]
    pub fn from_screen_existing(c: &[DVec3; 3]) -> Homogeneous {
        debug_assert!(Homogeneous::exists(c));
        let r0 = c[1].cross(c[2]);
        let r1 = c[2].cross(c[0]);
        let r2 = c[0].cross(c[1]);
        let inv = 1.0 / c[0].dot(r0);
        Homogeneous {
            r: [r0 * inv, r1 * inv, r2 * inv],
        }
    }

    /// Whether [`Homogeneous::from_screen`] gives a setup (without making it).
    #[inline]
    pub fn exists(c: &[DVec3; 3]) -> bool {
        Homogeneous::solvable(c, c[1].cross(c[2]))
    }

    /// The test of [`Homogeneous::from_screen`], with `r0 = c1 x c2`: the
    /// determinant finite and not tiny against the vertices' lengths.
    #[inline(always)]
    fn solvable(c: &[DVec3; 3], r0: DVec3) -> bool {
        let det = c[0].dot(r0);
        let scale = c[0].length() * c[1].length() * c[2].length();
        let degenerate = !det.is_finite() || det.abs() <= 1e-14 * scale || scale == 0.0;
        !degenerate
    }

    /// The plane of `f/w` for vertex values `f`.
    #[inline]
    pub fn plane(&self, f: [f64; 3]) -> Plane {
        let v = self.r[0] * f[0] + self.r[1] * f[1] + self.r[2] * f[2];
        Plane {
            a: v.x,
            b: v.y,
            c: v.z,
        }
    }

    /// The plane of `1/w`.
    #[inline]
    pub fn q(&self) -> Plane {
        self.plane([1.0; 3])
    }
}

/// A snapped triangle to rasterize: one piece of a (clipped) scene triangle,
/// wound so that all three edge functions are positive inside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RasterTri {
    /// Vertices in fixed point (1/256 pixel).
    pub v: [[i64; 2]; 3],
    /// Per-edge bias: 0 for top and left edges, −1 otherwise (top-left rule).
    pub bias: [i64; 3],
    /// Index of the scene triangle (its interpolation planes).
    pub tri: u32,
}

impl RasterTri {
    /// A snapped triangle from fixed-point vertices. `None` if it has zero
    /// area, or if it is back-facing (clockwise in NDC) and `cull_back` is set.
    pub fn new(mut v: [[i64; 2]; 3], cull_back: bool, tri: u32) -> Option<RasterTri> {
        let area =
            (v[1][0] - v[0][0]) * (v[2][1] - v[0][1]) - (v[1][1] - v[0][1]) * (v[2][0] - v[0][0]);
        if area == 0 {
            return None;
        }
        // With y down, positive area is clockwise in NDC: a back face.
        if area > 0 && cull_back {
            return None;
        }
        if area < 0 {
            v.swap(1, 2);
        }
        let mut bias = [0i64; 3];
        for (k, b) in bias.iter_mut().enumerate() {
            let (a, e) = (v[k], v[(k + 1) % 3]);
            let (dx, dy) = (e[0] - a[0], e[1] - a[1]);
            let top_left = dy < 0 || (dy == 0 && dx > 0);
            *b = if top_left { 0 } else { -1 };
        }
        Some(RasterTri { v, bias, tri })
    }

    /// Whether the bounding box holds a sample of a `width x height`
    /// image (pixel `(i, j)`'s samples at `(i, j) · 256 + offsets[k]`), the
    /// test [`rasterize_tile`] makes per tile before it walks the rows: a
    /// triangle for which it is false covers no sample anywhere.
    pub fn boxes_a_sample(&self, offsets: &[[i64; 2]], width: u32, height: u32) -> bool {
        let [bx0, by0, bx1, by1] = self.bounds();
        let ceil_px = |a: i64| -((-a) >> SUBPIXEL_BITS);
        offsets.iter().any(|o| {
            let px0 = ceil_px(bx0 - o[0]).max(0);
            let py0 = ceil_px(by0 - o[1]).max(0);
            let px1 = ((bx1 - o[0]) >> SUBPIXEL_BITS).min(width as i64 - 1);
            let py1 = ((by1 - o[1]) >> SUBPIXEL_BITS).min(height as i64 - 1);
            px0 <= px1 && py0 <= py1
        })
    }

    /// Fixed-point bounding box `[x0, y0, x1, y1]` (inclusive).
    #[inline]
    pub fn bounds(&self) -> [i64; 4] {
        let xs = [self.v[0][0], self.v[1][0], self.v[2][0]];
        let ys = [self.v[0][1], self.v[1][1], self.v[2][1]];
        [
            xs[0].min(xs[1]).min(xs[2]),
            ys[0].min(ys[1]).min(ys[2]),
            xs[0].max(xs[1]).max(xs[2]),
            ys[0].max(ys[1]).max(ys[2]),
        ]
    }
}

/// The fixed-point screen position of clip-space point `p` in a
/// `width x height` image (1/256 pixel, rounded; y down).
#[inline]
pub fn snap(p: DVec4, width: u32, height: u32) -> [i64; 2] {
    snap_ndc(p.x / p.w, p.y / p.w, width, height)
}

/// [`snap`] of a point whose NDC `x = p.x / p.w` and `y = p.y / p.w` are
/// given (divided elsewhere, e.g. four points at a time).
#[inline]
pub fn snap_ndc(x: f64, y: f64, width: u32, height: u32) -> [i64; 2] {
    let (hw, hh) = (width as f64 / 2.0, height as f64 / 2.0);
    let x = hw * (x + 1.0);
    let y = hh * (1.0 - y);
    [
        round_to_int(x * SUBPIXEL as f64),
        round_to_int(y * SUBPIXEL as f64),
    ]
}

/// `v.round() as i64` (halves away from zero, saturating, NaN to 0)
/// without the library call that `f64::round` is without SSE4.1: below
/// 2^52 the truncation and the fraction `v - trunc(v)` are exact.
#[inline(always)]
fn round_to_int(v: f64) -> i64 {
    const EXACT: f64 = (1u64 << 52) as f64;
    // Also NaN.
    let exact = v.abs() < EXACT;
    if !exact {
        return v.round() as i64;
    }
    let t = v as i64;
    let f = v - t as f64;
    // Without branches: the fraction's sign and size are data, and a
    // mispredicted branch per coordinate cost more than the rest of a
    // vertex's snap.
    t + (f >= 0.5) as i64 - (f <= -0.5) as i64
}

/// Snaps a clipped polygon to fixed point and splits it into a fan of
/// [`RasterTri`]s (the fan's inner edges are shared, so the fill rule
/// covers every pixel of the polygon exactly once).
pub fn snap_polygon(
    poly: &clip::Polygon,
    width: u32,
    height: u32,
    cull_back: bool,
    tri: u32,
    out: &mut Vec<RasterTri>,
) {
    let mut s = [[0i64; 2]; clip::MAX_POLY];
    for (k, p) in poly.v[..poly.len].iter().enumerate() {
        s[k] = snap(*p, width, height);
    }
    for k in 1..poly.len - 1 {
        if let Some(t) = RasterTri::new([s[0], s[k], s[k + 1]], cull_back, tri) {
            out.push(t);
        }
    }
}

/// Triangles sorted into the tiles their bounding boxes touch, in
/// submission order (so depth ties resolve the same way everywhere).
#[derive(Clone, Debug, Default)]
pub struct Bins {
    /// Tiles per row.
    pub tiles_x: u32,
    /// Tile rows.
    pub tiles_y: u32,
    /// For each tile (row-major), indices into the [`RasterTri`] list.
    pub bins: Vec<Vec<u32>>,
}

impl Bins {
    /// Bins `tris` for a `width x height` image.
    pub fn new(tris: &[RasterTri], width: u32, height: u32) -> Bins {
        let tiles_x = width.div_ceil(TILE_SIZE);
        let tiles_y = height.div_ceil(TILE_SIZE);
        let mut bins = vec![Vec::new(); (tiles_x * tiles_y) as usize];
        let tile_fixed = TILE_SIZE as i64 * SUBPIXEL;
        for (i, t) in tris.iter().enumerate() {
            let [x0, y0, x1, y1] = t.bounds();
            let tx0 = (x0.div_euclid(tile_fixed)).max(0);
            let ty0 = (y0.div_euclid(tile_fixed)).max(0);
            let tx1 = (x1.div_euclid(tile_fixed)).min(tiles_x as i64 - 1);
            let ty1 = (y1.div_euclid(tile_fixed)).min(tiles_y as i64 - 1);
            for ty in ty0..=ty1 {
                for tx in tx0..=tx1 {
                    bins[(ty * tiles_x as i64 + tx) as usize].push(i as u32);
                }
            }
        }
        Bins {
            tiles_x,
            tiles_y,
            bins,
        }
    }
}

/// A rectangle of pixels `[x0, x1) x [y0, y1)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Rect {
    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1 - self.x0
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1 - self.y0
    }
}

/// The "no triangle" id of the visibility buffer.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// Where the tile passes find the triangles a bin names and their depth
/// planes: two slices ([`SliceTris`]), or the renderer's own store (its
/// setup's chunks, never concatenated).
pub trait TileTris {
    /// The snapped triangle bin entry `r` names.
    fn raster(&self, r: u32) -> &RasterTri;
    /// The window depth plane of scene triangle `tri` ([`RasterTri::tri`]).
    fn depth_plane(&self, tri: u32) -> &Plane;
}

/// Bin entries index `tris`, scene triangles index `depth_planes`.
#[derive(Clone, Copy, Debug)]
pub struct SliceTris<'a> {
    /// The snapped triangles.
    pub tris: &'a [RasterTri],
    /// Per scene triangle, its window depth plane.
    pub depth_planes: &'a [Plane],
}

impl TileTris for SliceTris<'_> {
    #[inline(always)]
    fn raster(&self, r: u32) -> &RasterTri {
        &self.tris[r as usize]
    }

    #[inline(always)]
    fn depth_plane(&self, tri: u32) -> &Plane {
        &self.depth_planes[tri as usize]
    }
}

/// The visibility pass of one tile for one sample position: for every pixel
/// of `rect`, the nearest triangle (depth test LESS against `depth`) of
/// `bin` covering the sample at `(i, j) + offset/256`; `src` holds the
/// triangles the bin names and their window depth (`z_ndc/2 + 1/2`) planes
/// ([`SliceTris`] for slices).
///
/// `depth` and `ids` are `rect.width() * rect.height()`, row-major; the
/// caller clears them (1.0 and [`NO_TRIANGLE`]).
pub fn rasterize_tile<S: TileTris>(
    rect: Rect,
    src: &S,
    bin: &[u32],
    offset: [i64; 2],
    depth: &mut [f32],
    ids: &mut [u32],
) {
    debug_assert_eq!(depth.len(), rect.width() as usize * rect.height() as usize);
    let avx2 = crate::cpu::avx2();
    walk_tile(rect, src, bin, offset, |sp| {
        let d = &mut depth[sp.at..sp.at + sp.len];
        let ids = &mut ids[sp.at..sp.at + sp.len];
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: the CPU has AVX2 (checked by `cpu::avx2`).
            unsafe { depth_span_avx2(&sp, d, ids) };
            return;
        }
        let _ = avx2;
        depth_span(&sp, 0, d, ids);
    });
}

/// The depth test (LESS) of span `sp`'s samples `i0..` on `depth`, `ids`
/// (the span's samples from `i0` on).
#[inline(always)]
fn depth_span(sp: &Span, i0: usize, depth: &mut [f32], ids: &mut [u32]) {
    for (i, (d, id)) in depth.iter_mut().zip(ids).enumerate() {
        let z = sp.z(i0 + i);
        if z < *d {
            *d = z;
            *id = sp.tri;
        }
    }
}

/// [`depth_span`] eight samples at a time: the same depth `z_row + za j`
/// (no fused multiply-add) and the same ordered comparison (false for NaN).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn depth_span_avx2(sp: &Span, depth: &mut [f32], ids: &mut [u32]) {
    let n = depth.len().min(ids.len());
    let (z_row, za) = (_mm256_set1_ps(sp.z_row), _mm256_set1_ps(sp.za));
    let tri = _mm256_set1_epi32(sp.tri as i32);
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let mut i = 0;
    while i + 8 <= n {
        let j = _mm256_add_epi32(_mm256_set1_epi32(sp.j0 + i as i32), lane);
        let z = _mm256_add_ps(z_row, _mm256_mul_ps(za, _mm256_cvtepi32_ps(j)));
        // SAFETY: i + 8 <= n, within `depth` and `ids`.
        unsafe {
            let d = _mm256_loadu_ps(depth.as_ptr().add(i));
            let nearer = _mm256_cmp_ps::<_CMP_LT_OQ>(z, d);
            _mm256_storeu_ps(depth.as_mut_ptr().add(i), _mm256_blendv_ps(d, z, nearer));
            let id = _mm256_loadu_si256(ids.as_ptr().add(i) as *const __m256i);
            let id = _mm256_blendv_epi8(id, tri, _mm256_castps_si256(nearer));
            _mm256_storeu_si256(ids.as_mut_ptr().add(i) as *mut __m256i, id);
        }
        i += 8;
    }
    depth_span(sp, i, &mut depth[i..n], &mut ids[i..n]);
}

/// One covered sample of a triangle that is not opaque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment {
    /// Sample index in the tile (row-major).
    pub at: u32,
    /// Window depth.
    pub z: f32,
    /// Scene triangle.
    pub tri: u32,
}

/// The fragment pass of one tile (an A-buffer): every sample of the
/// triangles of `bin` in front of `depth` (which is not changed) is
/// appended to `out`, in no particular order.
pub fn rasterize_fragments<S: TileTris>(
    rect: Rect,
    src: &S,
    bin: &[u32],
    offset: [i64; 2],
    depth: &[f32],
    out: &mut Vec<Fragment>,
) {
    walk_tile(rect, src, bin, offset, |sp| {
        for i in 0..sp.len {
            let (at, z) = (sp.at + i, sp.z(i));
            if z < depth[at] {
                out.push(Fragment {
                    at: at as u32,
                    z,
                    tri: sp.tri,
                });
            }
        }
    });
}

/// The order of fragments within a sample, front to back: window depth
/// (its bits, as the compositing sorts), then triangle; plus 1, so that 0
/// is before every fragment.
#[inline(always)]
pub fn fragment_key(z: f32, tri: u32) -> u64 {
    ((z.to_bits() as u64) << 32 | tri as u64) + 1
}

/// One pass of a bounded A-buffer (depth peeling `cap` layers at a time):
/// of the fragments in front of `depth` whose [`fragment_key`] is above
/// `after[at]`, the `cap` nearest of each sample are kept, in
/// `slots[at * cap..][..counts[at]]` (`counts` is set here). Which ones are
/// kept depends only on their keys, not on the order the triangles come in.
#[allow(clippy::too_many_arguments)]
pub fn rasterize_fragments_peel<S: TileTris>(
    rect: Rect,
    src: &S,
    bin: &[u32],
    offset: [i64; 2],
    depth: &[f32],
    after: &[u64],
    cap: usize,
    slots: &mut [Fragment],
    counts: &mut [u32],
) {
    counts.fill(0);
    walk_tile(rect, src, bin, offset, |sp| {
        for i in 0..sp.len {
            let (at, z) = (sp.at + i, sp.z(i));
            let key = fragment_key(z, sp.tri);
            // The depth test as `rasterize_fragments` (false for NaN).
            let in_front = z < depth[at];
            if !in_front || key <= after[at] {
                continue;
            }
            let f = Fragment {
                at: at as u32,
                z,
                tri: sp.tri,
            };
            let mine = &mut slots[at * cap..(at + 1) * cap];
            let c = counts[at] as usize;
            if c < cap {
                mine[c] = f;
                counts[at] += 1;
            } else {
                // Full: replace the farthest kept one if this one is nearer.
                let (far, far_key) = mine
                    .iter()
                    .enumerate()
                    .map(|(k, g)| (k, fragment_key(g.z, g.tri)))
                    .max_by_key(|&(_, k)| k)
                    .expect("cap >= 1");
                if key < far_key {
                    mine[far] = f;
                }
            }
        }
    });
}

/// The covered samples of one triangle on one row of a tile.
#[derive(Clone, Copy, Debug)]
struct Span {
    /// Index of the first sample in the tile (row-major).
    at: usize,
    /// Covered samples.
    len: usize,
    /// Column of the first sample relative to the row's depth origin.
    j0: i32,
    /// Window depth at the row's origin (its first column in the box).
    z_row: f32,
    /// Window depth step per column.
    za: f32,
    /// Scene triangle.
    tri: u32,
}

impl Span {
    /// Window depth of the span's sample `i`: `z_row + za * j` with `j`
    /// the column relative to the origin (exact in f32, `j < 2^24`).
    #[inline(always)]
    fn z(&self, i: usize) -> f32 {
        self.z_row + self.za * (self.j0 + i as i32) as f32
    }
}

/// Narrows the columns `[lo, hi]` to those `j` with `e + step * j >= 0`
/// (exact integer arithmetic; the set is an interval).
#[inline(always)]
fn edge_span(e: i64, step: i64, lo: &mut i64, hi: &mut i64) {
    if step > 0 {
        // j >= ceil(-e / step) = -floor(e / step).
        *lo = (*lo).max(-floor_div(e, step));
    } else if step < 0 {
        // j <= floor(e / -step).
        *hi = (*hi).min(floor_div(e, -step));
    } else if e < 0 {
        *hi = -1;
    }
}

/// `floor(a / d)` for `d > 0`, exactly. A 64-bit integer division costs
/// tens of cycles, three per row and triangle; below 2^52 the operands are
/// exact in f64, and the truncated, correctly rounded quotient is within one
/// of the floor (`f64::floor` would be a library call without SSE4.1),
/// which integer steps correct.
#[inline(always)]
fn floor_div(a: i64, d: i64) -> i64 {
    debug_assert!(d > 0);
    const EXACT: i64 = 1 << 52;
    if !(-EXACT..EXACT).contains(&a) || d >= EXACT {
        return a.div_euclid(d);
    }
    // The correctly rounded quotient is monotonic in `a / d` and exact at
    // integers, so its truncation is the floor or one above it (above when
    // the quotient rounds up to an integer, or is negative and not one):
    // one step down corrects it. Without branches, since which case it is
    // is data (a mispredicted branch per edge and row was a large part of
    // the walk at small triangles). |q d| <= |a| + d < 2^53: no overflow.
    let q = (a as f64 / d as f64) as i64;
    q - (q * d > a) as i64
}

/// Triangles' boxes at most this many columns wide are walked by testing
/// each column (see [`walk_tile`]).
const NARROW: i64 = 4;

/// Calls `visit` with the covered span of every row of `rect` for every
/// triangle of `bin` (top-left rule), in bin order.
///
/// A row's span comes from the three edge functions at its first column
/// (`e + step·j >= 0` solved for the column `j` with exact integer
/// division), the same samples a walk testing every column finds, since
/// the intersection of the three half-planes with a row is an interval.
/// Boxes at most [`NARROW`] columns wide test their columns one by one
/// instead (the same predicate, without the divisions).
#[inline(always)]
fn walk_tile<S: TileTris>(
    rect: Rect,
    src: &S,
    bin: &[u32],
    offset: [i64; 2],
    mut visit: impl FnMut(Span),
) {
    let stride = rect.width() as usize;
    let (sx, sy) = (
        offset[0] as f64 / SUBPIXEL as f64,
        offset[1] as f64 / SUBPIXEL as f64,
    );
    for &ri in bin {
        let t = src.raster(ri);
        let [bx0, by0, bx1, by1] = t.bounds();
        // Pixels whose sample lies inside the bounding box.
        let ceil_px = |a: i64| -((-a) >> SUBPIXEL_BITS);
        let px0 = ceil_px(bx0 - offset[0]).max(rect.x0 as i64);
        let py0 = ceil_px(by0 - offset[1]).max(rect.y0 as i64);
        let px1 = ((bx1 - offset[0]) >> SUBPIXEL_BITS).min(rect.x1 as i64 - 1);
        let py1 = ((by1 - offset[1]) >> SUBPIXEL_BITS).min(rect.y1 as i64 - 1);
        if px0 > px1 || py0 > py1 {
            continue;
        }
        // Edge functions at the first sample, and their steps.
        let p = [px0 * SUBPIXEL + offset[0], py0 * SUBPIXEL + offset[1]];
        let mut e_row = [0i64; 3];
        let mut step_x = [0i64; 3];
        let mut step_y = [0i64; 3];
        for k in 0..3 {
            let a = t.v[k];
            let b = t.v[(k + 1) % 3];
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            e_row[k] = dx * (p[1] - a[1]) - dy * (p[0] - a[0]) + t.bias[k];
            step_x[k] = -dy * SUBPIXEL;
            step_y[k] = dx * SUBPIXEL;
        }
        let zp = src.depth_plane(t.tri);
        let za = zp.a as f32;
        for y in py0..=py1 {
            let row = (y as u32 - rect.y0) as usize * stride;
            let (mut lo, mut hi) = (0, px1 - px0);
            if hi < NARROW {
                // A few columns (small triangles): a sample is covered if
                // every edge function is >= 0 there, what `edge_span` solves
                // for, tested column by column without its divisions.
                let inside = |j: i64| (0..3).all(|k| e_row[k] + step_x[k] * j >= 0);
                match (0..=hi).find(|&j| inside(j)) {
                    Some(first) => {
                        lo = first;
                        while hi > lo && !inside(hi) {
                            hi -= 1;
                        }
                    }
                    None => hi = -1,
                }
            } else {
                for k in 0..3 {
                    edge_span(e_row[k], step_x[k], &mut lo, &mut hi);
                }
            }
            if lo <= hi {
                let x = px0 + lo;
                visit(Span {
                    at: row + (x - rect.x0 as i64) as usize,
                    len: (hi - lo + 1) as usize,
                    j0: lo as i32,
                    z_row: zp.at(px0 as f64 + sx, y as f64 + sy) as f32,
                    za,
                    tri: t.tri,
                });
            }
            e_row[0] += step_y[0];
            e_row[1] += step_y[1];
            e_row[2] += step_y[2];
        }
    }
}

#[cfg(test)]
mod tests;
