//! AVX2 path for 8-bit RGB and RGBA textures, on their 16-bit linear copy
//! ([`Linear16`](super::formats::Linear16)): nearest, bilinear, trilinear and
//! footprint assembly, eight lookups (or bilinear taps) at a time.
//!
//! Trilinear runs eight lookups per step: the level of detail of each lane,
//! then bilinear on the two levels and the blend. Footprint assembly first
//! computes the probe count and level of eight lookups, then lays out each
//! lookup's probe lines as taps (a tap is a level and a position); the taps
//! of many lookups are evaluated eight at a time, and the lines are combined
//! in the scalar path's order with the same `Vec4` operations.
//!
//! A texel is one 64-bit gather lane (all levels lie in one array, so a
//! 32-bit index reaches any of them); the four 16-bit channels are widened in
//! place, so the arithmetic runs on two lookups' RGBA per register, the
//! layout `[Vec4; 8]` has in memory, and the results are stored as they are.
//! Every step performs the scalar path's operations in the same order,
//! without fused multiply-adds, so the results are bit-identical to it
//! (`simd_and_scalar_paths_agree_bit_for_bit` checks it).
//!
//! Chosen at run time by [`crate::cpu`] (AVX2 detected once); the caller can
//! turn it off with [`crate::set_simd`] (the CLI does for `PARVO_SIMD=0`).

use super::lanes::{border_pair, pairs, with_border};
use super::lod::fast_log2;
use super::simd_tiles::{tile_corners8, tile_texels8};
use super::tiles::TileCursor;
use crate::sampling::{coords8, Filter, Sampler, TexCoord2D, Wrap};
use glam::Vec4;
use std::arch::x86_64::*;

/// Most levels the path handles (level tables are two 8-lane registers).
const MAX_LEVELS: usize = 16;
/// Largest level side the path handles (keeps the f64 wrap arithmetic exact).
const MAX_SIDE: i32 = 1 << 20;

/// Whether the AVX2 path may run (the crate's one detector, [`crate::cpu`]).
pub(super) fn enabled() -> bool {
    crate::cpu::avx2()
}

/// Samples `coords` into `out` with the AVX2 path if it handles this case
/// (every filter but EWA and area, at most 16 levels of sides up to 2^20); returns false,
/// touching nothing, otherwise. `levels` are (offset into `all`, width,
/// height).
pub(super) fn sample_lin16(
    all: &[u64],
    levels: &[(usize, u32, u32)],
    s: &Sampler,
    border: Vec4,
    coords: &[TexCoord2D],
    out: &mut [Vec4],
) -> bool {
    if all.len() > i32::MAX as usize
        || levels
            .iter()
            .any(|&(at, w, h)| at + (w as usize * h as usize) > all.len())
    {
        return false;
    }
    let texels = Texels::Flat(all.as_ptr() as *const i64);
    let sizes = levels.iter().map(|&(at, w, h)| (at, w, h));
    sample(texels, sizes, s, border, coords, out)
}

/// [`sample_lin16`] for a texture read through the texture cache: the
/// texels of `cursor`'s tiles (premultiplied linear RGBA, floats or halves;
/// halves need F16C too).
pub(super) fn sample_tiles(
    cursor: &TileCursor,
    s: &Sampler,
    border: Vec4,
    coords: &[TexCoord2D],
    out: &mut [Vec4],
) -> bool {
    if cursor.half() && !crate::cpu::avx2_f16c() {
        return false;
    }
    let sizes = cursor.level_sizes().map(|(w, h)| (0, w, h));
    sample(Texels::Tiles(cursor), sizes, s, border, coords, out)
}

/// The AVX2 path on `texels`, whose levels have the (offset, width,
/// height) `levels`, if it handles this case (see [`sample_lin16`]).
fn sample(
    texels: Texels<'_>,
    levels: impl ExactSizeIterator<Item = (usize, u32, u32)>,
    s: &Sampler,
    border: Vec4,
    coords: &[TexCoord2D],
    out: &mut [Vec4],
) -> bool {
    let n = levels.len();
    if matches!(s.filter, Filter::Ewa | Filter::Area) || n == 0 || n > MAX_LEVELS || !enabled() {
        return false;
    }
    let mut t = Tables {
        w: [1; MAX_LEVELS],
        h: [1; MAX_LEVELS],
        off: [0; MAX_LEVELS],
        texels,
        n,
    };
    for (d, (at, w, h)) in levels.enumerate() {
        if !(1..=MAX_SIDE as u32).contains(&w) || !(1..=MAX_SIDE as u32).contains(&h) {
            return false;
        }
        t.w[d] = w as i32;
        t.h[d] = h as i32;
        t.off[d] = at as i32;
    }
    // SAFETY: `enabled()` checked that the CPU has AVX2; the callers checked
    // that every level lies inside a flat texel array, which has fewer than
    // 2^31 texels.
    unsafe { run(&t, s, border, coords, out) }
    true
}

/// Where the texels are.
#[derive(Clone, Copy)]
enum Texels<'a> {
    /// One array of [`Linear16`](super::formats::Linear16) texels, all
    /// levels; a texel's index is its level's offset plus `y * w + x`.
    Flat(*const i64),
    /// Tiles of the texture cache, read through a batch's cursor by level
    /// and position.
    Tiles(&'a TileCursor),
}

/// Per-level parameters, indexed by level.
struct Tables<'a> {
    w: [i32; MAX_LEVELS],
    h: [i32; MAX_LEVELS],
    /// Index of the level's first texel in a flat texel array (0 for tiles).
    off: [i32; MAX_LEVELS],
    texels: Texels<'a>,
    n: usize,
}

/// The scalar `fpa`'s probe count, level and major axis (same arithmetic,
/// see `Pyramid::fpa`) for eight lookups.
struct FpaLanes {
    n: __m256,
    lod: __m256,
    mu: __m256,
    mv: __m256,
    shape: __m256,
}

/// `Footprint::new` for eight lookups, with the squared lengths of the
/// Jacobian's columns, |a|^2 and |b|^2.
struct Footprint8 {
    ax: __m256,
    ay: __m256,
    bx: __m256,
    by: __m256,
    la2: __m256,
    lb2: __m256,
}

/// The footprints of the derivatives (du/dx, dv/dx, du/dy, dv/dy) of eight
/// coordinates in texels of a `fw x fh` level 0.
#[inline]
#[target_feature(enable = "avx2")]
fn footprint8(fw: f32, fh: f32, derivatives: [__m256; 4]) -> Footprint8 {
    let [dudx, dvdx, dudy, dvdy] = derivatives;
    let (w8, h8) = (_mm256_set1_ps(fw), _mm256_set1_ps(fh));
    let ax = _mm256_mul_ps(finite_or_zero(dudx), w8);
    let ay = _mm256_mul_ps(finite_or_zero(dvdx), h8);
    let bx = _mm256_mul_ps(finite_or_zero(dudy), w8);
    let by = _mm256_mul_ps(finite_or_zero(dvdy), h8);
    let la2 = _mm256_add_ps(_mm256_mul_ps(ax, ax), _mm256_mul_ps(ay, ay));
    let lb2 = _mm256_add_ps(_mm256_mul_ps(bx, bx), _mm256_mul_ps(by, by));
    Footprint8 {
        ax,
        ay,
        bx,
        by,
        la2,
        lb2,
    }
}

#[inline]
#[target_feature(enable = "avx2")]
fn fpa_lanes(s: &Sampler, fw: f32, fh: f32, d: [__m256; 4]) -> FpaLanes {
    let Footprint8 {
        ax,
        ay,
        bx,
        by,
        la2,
        lb2,
    } = footprint8(fw, fh, d);
    let mul = |a, b| _mm256_mul_ps(a, b);
    let add = |a, b| _mm256_add_ps(a, b);
    let abs = |a| _mm256_andnot_ps(_mm256_set1_ps(-0.0), a);
    // The principal direction, as in the scalar `fpa`.
    let sxx = add(mul(ax, ax), mul(bx, bx));
    let sxy = add(mul(ax, ay), mul(bx, by));
    let syy = add(mul(ay, ay), mul(by, by));
    let tr = add(sxx, syy);
    let dxy = _mm256_sub_ps(sxx, syy);
    let disc = _mm256_sqrt_ps(add(mul(mul(dxy, dxy), _mm256_set1_ps(0.25)), mul(sxy, sxy)));
    let l_major = add(mul(_mm256_set1_ps(0.5), tr), disc);
    let zero = _mm256_setzero_ps();
    let l_minor = _mm256_max_ps(_mm256_sub_ps(mul(_mm256_set1_ps(0.5), tr), disc), zero);
    let skew = _mm256_cmp_ps::<_CMP_GT_OQ>(
        abs(sxy),
        mul(
            _mm256_set1_ps(1e-20),
            _mm256_max_ps(tr, _mm256_set1_ps(1e-30)),
        ),
    );
    let x = _mm256_sub_ps(l_major, syy);
    let len = _mm256_sqrt_ps(add(mul(x, x), mul(sxy, sxy)));
    let wide = _mm256_cmp_ps::<_CMP_GE_OQ>(sxx, syy);
    let one = _mm256_set1_ps(1.0);
    let ex = _mm256_blendv_ps(
        _mm256_blendv_ps(zero, one, wide),
        _mm256_div_ps(x, len),
        skew,
    );
    let ey = _mm256_blendv_ps(
        _mm256_blendv_ps(one, zero, wide),
        _mm256_div_ps(sxy, len),
        skew,
    );
    let pa = abs(add(mul(ax, ex), mul(ay, ey)));
    let pb = abs(add(mul(bx, ex), mul(by, ey)));
    let major = add(pa, pb);
    let major = _mm256_and_ps(
        major,
        _mm256_cmp_ps::<_CMP_LT_OQ>(abs(major), _mm256_set1_ps(f32::INFINITY)),
    );
    let mu = _mm256_div_ps(mul(ex, major), _mm256_set1_ps(fw));
    let mv = _mm256_div_ps(mul(ey, major), _mm256_set1_ps(fh));
    let area = abs(_mm256_sub_ps(mul(ax, by), mul(ay, bx)));
    let minor = _mm256_and_ps(
        _mm256_div_ps(area, major),
        _mm256_cmp_ps::<_CMP_GT_OQ>(major, zero),
    );
    let ratio = _mm256_blendv_ps(
        _mm256_set1_ps(f32::INFINITY),
        _mm256_sqrt_ps(_mm256_div_ps(l_major, l_minor)),
        _mm256_cmp_ps::<_CMP_GT_OQ>(l_minor, zero),
    );
    // f32::clamp(x, 1, cap) on a value that is never NaN.
    let x = _mm256_ceil_ps(_mm256_mul_ps(ratio, _mm256_set1_ps(1.0 - 1e-5)));
    let x = _mm256_blendv_ps(x, one, _mm256_cmp_ps::<_CMP_LT_OQ>(x, one));
    let cap = _mm256_set1_ps(s.aniso_cap().floor());
    let n = _mm256_blendv_ps(x, cap, _mm256_cmp_ps::<_CMP_GT_OQ>(x, cap));
    // (major / n).max(minor): the non-NaN one if minor is NaN; one probe
    // is trilinear, at its own level.
    let probe = _mm256_max_ps(minor, _mm256_div_ps(major, n));
    let single = _mm256_cmp_ps::<_CMP_LE_OQ>(n, one);
    let square = _mm256_mul_ps(_mm256_set1_ps(0.5), fast_log2_8(_mm256_max_ps(la2, lb2)));
    let lod = clamp_lod8(s, _mm256_blendv_ps(fast_log2_8(probe), square, single));
    // The trapezoid's plateau (the scalar `fpa`'s `shape`).
    let shape = _mm256_and_ps(
        _mm256_div_ps(_mm256_min_ps(pa, pb), major),
        _mm256_cmp_ps::<_CMP_GT_OQ>(major, zero),
    );
    FpaLanes {
        n,
        lod,
        mu,
        mv,
        shape,
    }
}

/// `Sampler::clamp_lod` per lane (on a sanitized sampler).
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn clamp_lod8(s: &Sampler, lod: __m256) -> __m256 {
    let l = _mm256_add_ps(lod, _mm256_set1_ps(s.lod_bias));
    let min = _mm256_set1_ps(s.min_lod);
    let max = _mm256_set1_ps(s.max_lod);
    let l = _mm256_blendv_ps(min, l, _mm256_cmp_ps::<_CMP_GT_OQ>(l, min));
    _mm256_blendv_ps(max, l, _mm256_cmp_ps::<_CMP_LT_OQ>(l, max))
}

/// `trilinear_at`'s choice of levels per lane for a clamped `lod`: the
/// first level, the blend fraction, and the lanes that blend with the next
/// level (neither magnification nor the top level, and a fraction not 0).
#[inline]
#[target_feature(enable = "avx2")]
fn levels_of(n_levels: usize, lod: __m256) -> (__m256i, __m256, __m256) {
    let top = (n_levels - 1) as i32;
    let (d0, frac) = floor_frac8(lod);
    let low = _mm256_cmp_ps::<_CMP_LE_OQ>(lod, _mm256_setzero_ps());
    let high = _mm256_cmp_ps::<_CMP_GE_OQ>(lod, _mm256_set1_ps(top as f32));
    let between = _mm256_andnot_ps(_mm256_or_ps(low, high), _mm256_set1_ps(f32::from_bits(!0)));
    let d0 = _mm256_blendv_epi8(
        _mm256_and_si256(_mm256_castps_si256(high), _mm256_set1_epi32(top)),
        d0,
        _mm256_castps_si256(between),
    );
    let blend = _mm256_andnot_ps(
        _mm256_cmp_ps::<_CMP_EQ_OQ>(frac, _mm256_setzero_ps()),
        between,
    );
    (d0, frac, blend)
}

/// Plans, evaluates and combines every lookup of the batch.
///
/// # Safety
/// The CPU must support AVX2, and `t` must describe levels inside the texel array.
#[target_feature(enable = "avx2")]
unsafe fn run(t: &Tables, s: &Sampler, border: Vec4, coords: &[TexCoord2D], out: &mut [Vec4]) {
    let lv = LevelRegs::new(t);
    let (fw, fh) = (t.w[0] as f32, t.h[0] as f32);
    match s.filter {
        Filter::Nearest => {
            let l0 = lanes_of(&lv, _mm256_setzero_si256());
            by_eight(coords, out, |lanes| nearest8(t, &l0, s, border, lanes));
        }
        Filter::Bilinear => {
            let l0 = lanes_of(&lv, _mm256_setzero_si256());
            by_eight(coords, out, |lanes| {
                let [u, v, ..] = coords8::load(lanes);
                let (u, v) = (finite_or_zero(u), finite_or_zero(v));
                // SAFETY: `run` has AVX2.
                unsafe { bilinear8(t, &l0, s, border, u, v) }
            });
        }
        Filter::Trilinear => {
            by_eight(coords, out, |lanes| {
                trilinear8(t, &lv, s, border, fw, fh, lanes)
            });
        }
        _ => by_eight(coords, out, |lanes| fpa8(t, &lv, s, border, fw, fh, lanes)),
    }
}

/// Eight `nearest` lookups on level 0 (`l`).
#[inline]
#[target_feature(enable = "avx2")]
fn nearest8(
    t: &Tables,
    l: &Lanes,
    s: &Sampler,
    border: Vec4,
    lanes: &[TexCoord2D; 8],
) -> [__m256; 4] {
    let [u, v, ..] = coords8::load(lanes);
    let (u, v) = (finite_or_zero(u), finite_or_zero(v));
    let (i, _) = floor_frac8(_mm256_mul_ps(u, l.fw));
    let (j, _) = floor_frac8(_mm256_mul_ps(v, l.fh));
    let (x, vx) = wrap8(s.wrap_u, i, l.w, l.pow2_w);
    let (y, vy) = wrap8(s.wrap_v, j, l.h, l.pow2_h);
    let c = match t.texels {
        Texels::Flat(base) => {
            let idx = _mm256_add_epi32(l.off, _mm256_add_epi32(_mm256_mullo_epi32(y, l.w), x));
            fetch8(base, idx)
        }
        Texels::Tiles(cursor) => tile_texels8(cursor, l.d, x, y),
    };
    if s.wrap_u == Wrap::ClampToBorder || s.wrap_v == Wrap::ClampToBorder {
        return with_border(c, border_pair(border), _mm256_and_si256(vx, vy));
    }
    c
}

/// `out[i] = lookup(coords[i])`, eight at a time (the last group padded
/// with copies of the last lookup).
#[inline(always)]
fn by_eight(
    coords: &[TexCoord2D],
    out: &mut [Vec4],
    lookup: impl Fn(&[TexCoord2D; 8]) -> [__m256; 4],
) {
    let len = coords.len().min(out.len());
    let mut k = 0;
    while k + 8 <= len {
        let lanes: &[TexCoord2D; 8] = coords[k..k + 8].try_into().expect("8 lanes");
        let c = lookup(lanes);
        // SAFETY: k + 8 <= len <= out.len().
        unsafe { store8(out.as_mut_ptr().add(k), c) };
        k += 8;
    }
    if k < len {
        // Padded with the last lookup, so that the padding touches no texel
        // (no tile of the texture cache) the batch does not touch anyway.
        let m = len - k;
        let mut lanes = [coords[len - 1]; 8];
        lanes[..m].copy_from_slice(&coords[k..len]);
        let c = lookup(&lanes);
        let mut tmp = [Vec4::ZERO; 8];
        // SAFETY: `tmp` holds 8 Vec4s.
        unsafe { store8(tmp.as_mut_ptr(), c) };
        out[k..len].copy_from_slice(&tmp[..m]);
    }
}

/// Eight footprint-assembly lookups, one per lane: each lane walks its own
/// probe lines (the scalar `fpa` and `probe_line`, per lane), probe `p` of
/// every lane in step `p`, the sums kept in registers.
#[inline]
#[target_feature(enable = "avx2")]
fn fpa8(
    t: &Tables,
    lv: &LevelRegs,
    s: &Sampler,
    border: Vec4,
    fw: f32,
    fh: f32,
    lanes: &[TexCoord2D; 8],
) -> [__m256; 4] {
    let [u, v, dudx, dvdx, dudy, dvdy] = coords8::load(lanes);
    let f = fpa_lanes(s, fw, fh, [dudx, dvdx, dudy, dvdy]);
    // `sanitize`: non-finite centres become 0.
    let (u, v) = (finite_or_zero(u), finite_or_zero(v));
    let (d0, frac, blend) = levels_of(t.n, f.lod);
    // One probe is `trilinear_at` itself: the centre, not a mean.
    let single = _mm256_cmp_ps::<_CMP_LE_OQ>(f.n, _mm256_set1_ps(1.0));
    let any_single = _mm256_movemask_ps(single) != 0;
    let line = |d: __m256i, count: __m256| {
        let l = lanes_of(lv, d);
        let inv = _mm256_div_ps(_mm256_set1_ps(1.0), count);
        let (count_p, inv_p) = (pairs(count), pairs(inv));
        // Steps every lane takes, and steps some lane takes.
        let all = across(count, |a, b| _mm_min_ps(a, b)) as usize;
        let some = across(count, |a, b| _mm_max_ps(a, b)) as usize;
        let mut sum = [_mm256_setzero_ps(); 4];
        let mut first = sum;
        // Weights (the scalar `probe_line`): 1 where the shape is 0.
        let weighted = _mm256_cmp_ps::<_CMP_GT_OQ>(f.shape, _mm256_setzero_ps());
        let any_weighted = _mm256_movemask_ps(weighted) != 0;
        let mut wsum = _mm256_setzero_ps();
        for p in 0..some {
            let i = _mm256_set1_ps(p as f32);
            let tt = _mm256_sub_ps(
                _mm256_mul_ps(_mm256_add_ps(i, _mm256_set1_ps(0.5)), inv),
                _mm256_set1_ps(0.5),
            );
            let w = if any_weighted {
                let tri = _mm256_sub_ps(
                    _mm256_set1_ps(0.5),
                    _mm256_andnot_ps(_mm256_set1_ps(-0.0), tt),
                );
                let w =
                    _mm256_blendv_ps(_mm256_set1_ps(1.0), _mm256_min_ps(f.shape, tri), weighted);
                let active = _mm256_cmp_ps::<_CMP_LT_OQ>(i, count);
                wsum = _mm256_blendv_ps(wsum, _mm256_add_ps(wsum, w), active);
                Some(pairs(w))
            } else {
                None
            };
            let mut pu = _mm256_add_ps(u, _mm256_mul_ps(f.mu, tt));
            let mut pv = _mm256_add_ps(v, _mm256_mul_ps(f.mv, tt));
            if any_single {
                pu = _mm256_blendv_ps(pu, u, single);
                pv = _mm256_blendv_ps(pv, v, single);
            }
            if p >= all {
                // Lanes done with their probes sample their centre (and
                // drop it), not beyond their footprint: no texels (tiles)
                // the lookup does not need.
                let done = _mm256_cmp_ps::<_CMP_GE_OQ>(i, count);
                pu = _mm256_blendv_ps(pu, u, done);
                pv = _mm256_blendv_ps(pv, v, done);
            }
            // SAFETY: this function has AVX2.
            let mut c = unsafe { bilinear8(t, &l, s, border, pu, pv) };
            if any_single && p == 0 {
                first = c;
            }
            if let Some(w) = w {
                for k in 0..4 {
                    c[k] = _mm256_mul_ps(c[k], w[k]);
                }
            }
            if p < all {
                for k in 0..4 {
                    sum[k] = _mm256_add_ps(sum[k], c[k]);
                }
            } else {
                for k in 0..4 {
                    let active = _mm256_cmp_ps::<_CMP_LT_OQ>(i, count_p[k]);
                    sum[k] = _mm256_blendv_ps(sum[k], _mm256_add_ps(sum[k], c[k]), active);
                }
            }
        }
        let mut r = sum;
        let scale = if any_weighted {
            pairs(_mm256_blendv_ps(
                inv,
                _mm256_div_ps(_mm256_set1_ps(1.0), wsum),
                weighted,
            ))
        } else {
            inv_p
        };
        for k in 0..4 {
            r[k] = _mm256_mul_ps(sum[k], scale[k]);
        }
        if any_single {
            let single_p = pairs(single);
            for k in 0..4 {
                r[k] = _mm256_blendv_ps(r[k], first[k], single_p[k]);
            }
        }
        r
    };
    let c0 = line(d0, f.n);
    if _mm256_movemask_ps(blend) == 0 {
        return c0;
    }
    // The same probes on the next level, as in the scalar `fpa`.
    let d1 = _mm256_sub_epi32(d0, _mm256_castps_si256(blend));
    let c1 = line(d1, f.n);
    mix_levels(c0, c1, frac, blend)
}

/// The blend of two levels' results, pairs `c0` and `c1` (see [`pairs`]):
/// `c0 + (c1 - c0) frac` in the lanes of `blend`, `c0` in the others.
#[inline]
#[target_feature(enable = "avx2")]
fn mix_levels(c0: [__m256; 4], c1: [__m256; 4], frac: __m256, blend: __m256) -> [__m256; 4] {
    let (frac, blend) = (pairs(frac), pairs(blend));
    let mut c = c0;
    for k in 0..4 {
        let mixed = _mm256_add_ps(c0[k], _mm256_mul_ps(_mm256_sub_ps(c1[k], c0[k]), frac[k]));
        c[k] = _mm256_blendv_ps(c0[k], mixed, blend[k]);
    }
    c
}

/// `op` (a lane-wise min or max) folded over the eight lanes of `x`: the
/// smallest or the largest lane.
#[inline]
#[target_feature(enable = "avx2")]
fn across(x: __m256, op: impl Fn(__m128, __m128) -> __m128) -> f32 {
    let m = op(_mm256_castps256_ps128(x), _mm256_extractf128_ps::<1>(x));
    let m = op(m, _mm_movehl_ps(m, m));
    // Lane 0 of the lane-wise op is what the scalar one (minss, maxss) gives.
    let m = op(m, _mm_shuffle_ps::<1>(m, m));
    _mm_cvtss_f32(m)
}

/// Stores eight lookups held as pairs (see [`bilinear8`]) to `dst[0..8]`.
///
/// # Safety
/// `dst` must be valid for writing 8 `Vec4`s.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn store8(dst: *mut Vec4, c: [__m256; 4]) {
    let p = dst as *mut f32;
    for (k, reg) in c.iter().enumerate() {
        // SAFETY: the caller's promise; Vec4 is four f32s.
        unsafe { _mm256_storeu_ps(p.add(8 * k), *reg) };
    }
}

/// The level tables in registers: entries 0..8 and 8..16.
struct LevelRegs {
    w: [__m256i; 2],
    h: [__m256i; 2],
    off: [__m256i; 2],
}

impl LevelRegs {
    #[target_feature(enable = "avx2")]
    fn new(t: &Tables) -> LevelRegs {
        // SAFETY: each table has 16 entries; the loads read 0..8 and 8..16.
        let load = |a: &[i32; MAX_LEVELS]| unsafe {
            [
                _mm256_loadu_si256(a.as_ptr() as *const __m256i),
                _mm256_loadu_si256(a.as_ptr().add(8) as *const __m256i),
            ]
        };
        LevelRegs {
            w: load(&t.w),
            h: load(&t.h),
            off: load(&t.off),
        }
    }
}

/// Entry `d` (0..16) of a 16-entry table, per lane.
#[inline]
#[target_feature(enable = "avx2")]
fn lookup16(table: &[__m256i; 2], d: __m256i) -> __m256i {
    let lo = _mm256_permutevar8x32_epi32(table[0], d);
    let hi = _mm256_permutevar8x32_epi32(table[1], d);
    let upper = _mm256_cmpgt_epi32(d, _mm256_set1_epi32(7));
    _mm256_blendv_epi8(lo, hi, upper)
}

/// `floor_frac` per lane: floor(x) and x - floor(x).
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn floor_frac8(x: __m256) -> (__m256i, __m256) {
    let i = _mm256_cvttps_epi32(x);
    let gt = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(_mm256_cvtepi32_ps(i), x));
    // gt is -1 where the truncation rounded up.
    let i = _mm256_add_epi32(i, gt);
    (i, _mm256_sub_ps(x, _mm256_cvtepi32_ps(i)))
}

/// i.rem_euclid(n) per lane, for 1 <= n <= 2^21 (exact in f64).
#[inline]
#[target_feature(enable = "avx2")]
fn rem_euclid8(i: __m256i, n: __m256i) -> __m256i {
    let half = |i: __m128i, n: __m128i| {
        let di = _mm256_cvtepi32_pd(i);
        let dn = _mm256_cvtepi32_pd(n);
        let q = _mm256_floor_pd(_mm256_div_pd(di, dn));
        _mm256_cvtpd_epi32(_mm256_sub_pd(di, _mm256_mul_pd(q, dn)))
    };
    let lo = half(_mm256_castsi256_si128(i), _mm256_castsi256_si128(n));
    let hi = half(
        _mm256_extracti128_si256::<1>(i),
        _mm256_extracti128_si256::<1>(n),
    );
    _mm256_set_m128i(hi, lo)
}

/// `Wrap::texel_index` per lane on axes of `n` texels (`pow2`: every `n` is
/// a power of two): the index (0 where outside a border axis) and a mask of
/// the lanes inside.
#[inline]
#[target_feature(enable = "avx2")]
fn wrap8(mode: Wrap, i: __m256i, n: __m256i, pow2: bool) -> (__m256i, __m256i) {
    let one = _mm256_set1_epi32(1);
    let all = _mm256_set1_epi32(-1);
    let nm1 = _mm256_sub_epi32(n, one);
    match mode {
        Wrap::Repeat => {
            let k = if pow2 {
                _mm256_and_si256(i, nm1)
            } else {
                rem_euclid8(i, n)
            };
            (k, all)
        }
        Wrap::MirroredRepeat => {
            let n2 = _mm256_add_epi32(n, n);
            let n2m1 = _mm256_sub_epi32(n2, one);
            let k = if pow2 {
                _mm256_and_si256(i, n2m1)
            } else {
                rem_euclid8(i, n2)
            };
            let inside = _mm256_cmpgt_epi32(n, k);
            (
                _mm256_blendv_epi8(_mm256_sub_epi32(n2m1, k), k, inside),
                all,
            )
        }
        Wrap::ClampToEdge => (
            _mm256_min_epi32(_mm256_max_epi32(i, _mm256_setzero_si256()), nm1),
            all,
        ),
        Wrap::ClampToBorder => {
            let inside = _mm256_and_si256(
                _mm256_cmpgt_epi32(i, _mm256_set1_epi32(-1)),
                _mm256_cmpgt_epi32(n, i),
            );
            (_mm256_and_si256(i, inside), inside)
        }
    }
}

/// The eight texels at indices `idx` of the texel array, as premultiplied
/// linear RGBA pairs (see [`pairs`]): `unpack16` per lane.
#[inline]
#[target_feature(enable = "avx2")]
fn fetch8(base: *const i64, idx: __m256i) -> [__m256; 4] {
    // SAFETY: every index lies inside a level, inside the texel array
    // (`sample_lin16` checked the levels; indices are wrapped into them).
    let (lo, hi) = unsafe {
        (
            _mm256_i32gather_epi64::<8>(base, _mm256_castsi256_si128(idx)),
            _mm256_i32gather_epi64::<8>(base, _mm256_extracti128_si256::<1>(idx)),
        )
    };
    let widen = |x: __m128i| _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(x));
    [
        widen(_mm256_castsi256_si128(lo)),
        widen(_mm256_extracti128_si256::<1>(lo)),
        widen(_mm256_castsi256_si128(hi)),
        widen(_mm256_extracti128_si256::<1>(hi)),
    ]
}

/// Bilinear on taps whose two texels of a row are adjacent in memory: the
/// texels at `row_a + {0, 1}` and `row_b + {0, 1}` of the texel array, one
/// 16-byte load per lane and row, blended by `fx`, `fy` pair by pair (so
/// that few registers are live at once).
#[inline]
#[target_feature(enable = "avx2")]
fn bilinear_rows(
    base: *const i64,
    row_a: __m256i,
    row_b: __m256i,
    fx: __m256,
    fy: __m256,
) -> [__m256; 4] {
    let (mut at, mut bt) = ([0i32; 8], [0i32; 8]);
    // SAFETY: each array holds 8 i32s.
    unsafe {
        _mm256_storeu_si256(at.as_mut_ptr() as *mut __m256i, row_a);
        _mm256_storeu_si256(bt.as_mut_ptr() as *mut __m256i, row_b);
    }
    let zero = _mm256_setzero_si256();
    // Each 128-bit half is one lane's (left, right) texels; widening its low
    // and high four channels gives the pairs of both.
    let load = |at: &[i32; 8], k: usize| {
        // SAFETY: texel at[i] + 1 of each lane is its right neighbour in the
        // same row of a level (the caller checked), so both texels lie
        // inside the texel array.
        let row = unsafe {
            _mm256_loadu2_m128i(
                base.add(at[2 * k + 1] as usize) as *const __m128i,
                base.add(at[2 * k] as usize) as *const __m128i,
            )
        };
        (
            _mm256_cvtepi32_ps(_mm256_unpacklo_epi16(row, zero)),
            _mm256_cvtepi32_ps(_mm256_unpackhi_epi16(row, zero)),
        )
    };
    let mut res = [_mm256_setzero_ps(); 4];
    for (k, r) in res.iter_mut().enumerate() {
        let (t00, t10) = load(&at, k);
        let (t01, t11) = load(&bt, k);
        let idx = _mm256_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1);
        let idx = _mm256_add_epi32(idx, _mm256_set1_epi32(2 * k as i32));
        let (fx, fy) = (
            _mm256_permutevar8x32_ps(fx, idx),
            _mm256_permutevar8x32_ps(fy, idx),
        );
        *r = lerp2(t00, t10, t01, t11, fx, fy);
    }
    res
}

/// `a = t00 + (t10 - t00) fx; b = t01 + (t11 - t01) fx; a + (b - a) fy`.
#[inline]
#[target_feature(enable = "avx2")]
fn lerp2(t00: __m256, t10: __m256, t01: __m256, t11: __m256, fx: __m256, fy: __m256) -> __m256 {
    let a = _mm256_add_ps(t00, _mm256_mul_ps(_mm256_sub_ps(t10, t00), fx));
    let b = _mm256_add_ps(t01, _mm256_mul_ps(_mm256_sub_ps(t11, t01), fx));
    _mm256_add_ps(a, _mm256_mul_ps(_mm256_sub_ps(b, a), fy))
}

/// The parameters of each lane's level.
struct Lanes {
    /// The levels.
    d: __m256i,
    w: __m256i,
    h: __m256i,
    off: __m256i,
    fw: __m256,
    fh: __m256,
    /// Whether every lane's width (height) is a power of two.
    pow2_w: bool,
    pow2_h: bool,
}

/// The parameters of levels `d` (one per lane).
#[inline]
#[target_feature(enable = "avx2")]
fn lanes_of(lv: &LevelRegs, d: __m256i) -> Lanes {
    let w = lookup16(&lv.w, d);
    let h = lookup16(&lv.h, d);
    let pow2 = |n: __m256i| {
        let nm1 = _mm256_sub_epi32(n, _mm256_set1_epi32(1));
        let zero = _mm256_cmpeq_epi32(_mm256_and_si256(n, nm1), _mm256_setzero_si256());
        _mm256_movemask_epi8(zero) == -1
    };
    Lanes {
        d,
        w,
        h,
        off: lookup16(&lv.off, d),
        fw: _mm256_cvtepi32_ps(w),
        fh: _mm256_cvtepi32_ps(h),
        pow2_w: pow2(w),
        pow2_h: pow2(h),
    }
}

/// `bilinear_on` for eight taps: levels `l`, position (u, v). The result is
/// in pairs (see [`pairs`]).
///
/// Always inlined, which a `target_feature` function cannot be: called, its
/// result went through memory, which cost trilinear a tenth of its time.
///
/// # Safety
/// Only for callers compiled with AVX2.
#[inline(always)]
unsafe fn bilinear8(
    t: &Tables,
    l: &Lanes,
    s: &Sampler,
    border: Vec4,
    u: __m256,
    v: __m256,
) -> [__m256; 4] {
    let (w, h) = (l.w, l.h);
    let half = _mm256_set1_ps(0.5);
    let x = _mm256_sub_ps(_mm256_mul_ps(u, l.fw), half);
    let y = _mm256_sub_ps(_mm256_mul_ps(v, l.fh), half);
    let (x0, fx) = floor_frac8(x);
    let (y0, fy) = floor_frac8(y);
    let one = _mm256_set1_epi32(1);
    let (xa, vxa) = wrap8(s.wrap_u, x0, w, l.pow2_w);
    let (xb, vxb) = wrap8(s.wrap_u, _mm256_add_epi32(x0, one), w, l.pow2_w);
    let (ya, vya) = wrap8(s.wrap_v, y0, h, l.pow2_h);
    let (yb, vyb) = wrap8(s.wrap_v, _mm256_add_epi32(y0, one), h, l.pow2_h);
    let bordered = s.wrap_u == Wrap::ClampToBorder || s.wrap_v == Wrap::ClampToBorder;
    let inside = || {
        [
            _mm256_and_si256(vya, vxa),
            _mm256_and_si256(vya, vxb),
            _mm256_and_si256(vyb, vxa),
            _mm256_and_si256(vyb, vxb),
        ]
    };
    let base = match t.texels {
        Texels::Flat(base) => base,
        Texels::Tiles(cursor) => {
            let at = [xa, xb, ya, yb];
            // SAFETY: `sample_tiles` checked F16C for a cursor of halves.
            let c = unsafe {
                if cursor.half() {
                    tile_corners8::<true>(cursor, l.d, at, bordered, border, inside())
                } else {
                    tile_corners8::<false>(cursor, l.d, at, bordered, border, inside())
                }
            };
            let [t00, t10, t01, t11] = c;
            let (fx, fy) = (pairs(fx), pairs(fy));
            return std::array::from_fn(|k| lerp2(t00[k], t10[k], t01[k], t11[k], fx[k], fy[k]));
        }
    };
    let ra = _mm256_add_epi32(l.off, _mm256_mullo_epi32(ya, w));
    let rb = _mm256_add_epi32(l.off, _mm256_mullo_epi32(yb, w));
    // Where every right neighbour is the next texel in memory (all but the
    // last column, without a border), each row of a tap is one 16-byte load.
    let adjacent = _mm256_cmpeq_epi32(xb, _mm256_add_epi32(xa, one));
    if !bordered && _mm256_movemask_epi8(adjacent) == -1 {
        let (a, b) = (_mm256_add_epi32(ra, xa), _mm256_add_epi32(rb, xa));
        return bilinear_rows(base, a, b, fx, fy);
    }
    let rows = [ra, ra, rb, rb];
    let cols = [xa, xb, xa, xb];
    let [t00, t10, t01, t11] = corners(base, bordered, border, rows, cols, inside());
    let (fx, fy) = (pairs(fx), pairs(fy));
    std::array::from_fn(|k| lerp2(t00[k], t10[k], t01[k], t11[k], fx[k], fy[k]))
}

/// The four corners of eight taps by gathers (texel indices `rows + cols`),
/// the border colour where a corner is outside (`inside` is 0) if
/// `bordered`: the general path of `bilinear8`, out of line.
#[inline(never)]
#[target_feature(enable = "avx2")]
fn corners(
    base: *const i64,
    bordered: bool,
    border: Vec4,
    rows: [__m256i; 4],
    cols: [__m256i; 4],
    inside: [__m256i; 4],
) -> [[__m256; 4]; 4] {
    let bc = border_pair(border);
    std::array::from_fn(|k| {
        let c = fetch8(base, _mm256_add_epi32(rows[k], cols[k]));
        if bordered {
            with_border(c, bc, inside[k])
        } else {
            c
        }
    })
}

/// Lanes of `x` that are not finite replaced by 0.
#[inline]
#[target_feature(enable = "avx2")]
fn finite_or_zero(x: __m256) -> __m256 {
    let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), x);
    let finite = _mm256_cmp_ps::<_CMP_LT_OQ>(abs, _mm256_set1_ps(f32::INFINITY));
    _mm256_and_ps(x, finite)
}

/// `fast_log2` per lane for x >= 0 (lanes of 0, subnormals and infinity
/// take the scalar function).
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn fast_log2_8(x: __m256) -> __m256 {
    let bits = _mm256_castps_si256(x);
    let e = _mm256_sub_epi32(
        _mm256_and_si256(_mm256_srli_epi32::<23>(bits), _mm256_set1_epi32(0xff)),
        _mm256_set1_epi32(127),
    );
    let m = _mm256_castsi256_ps(_mm256_or_si256(
        _mm256_and_si256(bits, _mm256_set1_epi32(0x007f_ffff)),
        _mm256_set1_epi32(0x3f80_0000),
    ));
    let tt = _mm256_sub_ps(m, _mm256_set1_ps(1.0));
    let c = |v: f32| _mm256_set1_ps(v);
    let p = _mm256_add_ps(c(-0.190_319_03), _mm256_mul_ps(tt, c(0.044_004_69)));
    let p = _mm256_add_ps(c(0.412_344_2), _mm256_mul_ps(tt, p));
    let p = _mm256_add_ps(c(-0.707_770_2), _mm256_mul_ps(tt, p));
    let p = _mm256_add_ps(c(1.441_740_3), _mm256_mul_ps(tt, p));
    let p = _mm256_mul_ps(tt, p);
    let r = _mm256_add_ps(_mm256_cvtepi32_ps(e), p);
    let special = _mm256_or_ps(
        _mm256_cmp_ps::<_CMP_LT_OQ>(x, _mm256_set1_ps(f32::MIN_POSITIVE)),
        _mm256_cmp_ps::<_CMP_EQ_OQ>(x, _mm256_set1_ps(f32::INFINITY)),
    );
    if _mm256_movemask_ps(special) == 0 {
        return r;
    }
    fast_log2_8_special(x, r, special)
}

/// [`fast_log2_8`]'s lanes `special` by the scalar function, out of line
/// (rare), so that the common path is small enough to be inlined.
#[cold]
#[inline(never)]
#[target_feature(enable = "avx2")]
fn fast_log2_8_special(x: __m256, r: __m256, special: __m256) -> __m256 {
    let mut xs = [0.0f32; 8];
    let mut rs = [0.0f32; 8];
    // SAFETY: both arrays hold 8 floats.
    unsafe {
        _mm256_storeu_ps(xs.as_mut_ptr(), x);
        _mm256_storeu_ps(rs.as_mut_ptr(), r);
    }
    let mask = _mm256_movemask_ps(special);
    for (i, (r, x)) in rs.iter_mut().zip(xs).enumerate() {
        if mask & (1 << i) != 0 {
            *r = fast_log2(x);
        }
    }
    // SAFETY: as above.
    unsafe { _mm256_loadu_ps(rs.as_ptr()) }
}

/// Eight trilinear lookups.
#[inline]
#[target_feature(enable = "avx2")]
fn trilinear8(
    t: &Tables,
    lv: &LevelRegs,
    s: &Sampler,
    border: Vec4,
    fw: f32,
    fh: f32,
    lanes: &[TexCoord2D; 8],
) -> [__m256; 4] {
    // Transpose the eight coordinates (6 floats each) into registers.
    let [u, v, dudx, dvdx, dudy, dvdy] = coords8::load(lanes);
    let (u, v) = (finite_or_zero(u), finite_or_zero(v));
    let fp = footprint8(fw, fh, [dudx, dvdx, dudy, dvdy]);
    // f32::max of two non-NaN values.
    let rho2 = _mm256_max_ps(fp.la2, fp.lb2);
    let lod = clamp_lod8(s, _mm256_mul_ps(_mm256_set1_ps(0.5), fast_log2_8(rho2)));
    // trilinear_at: magnification, the top level, or two levels.
    let (d0, frac, blend) = levels_of(t.n, lod);
    // SAFETY: this function has AVX2.
    let c0 = unsafe { bilinear8(t, &lanes_of(lv, d0), s, border, u, v) };
    if _mm256_movemask_ps(blend) == 0 {
        return c0;
    }
    let d1 = _mm256_sub_epi32(d0, _mm256_castps_si256(blend));
    // SAFETY: as above.
    let c1 = unsafe { bilinear8(t, &lanes_of(lv, d1), s, border, u, v) };
    mix_levels(c0, c1, frac, blend)
}
