//! The AVX2 path's texel reads of a texture read through the texture cache:
//! the corners of eight bilinear taps (and eight texels for `nearest`)
//! through the batch's tile cursor, in the layout of [`super::lanes::pairs`].

use super::lanes::{border_pair, lanes_i32, load_pairs, with_border};
use super::tiles::{Table, TileCursor};
use glam::Vec4;
use std::arch::x86_64::*;

/// Texels (x, y) of levels `d`, one per lane, read through the batch's tile
/// cursor, as pairs.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn tile_texels8(cursor: &TileCursor, d: __m256i, x: __m256i, y: __m256i) -> [__m256; 4] {
    let (d, x, y) = (lanes_i32(d), lanes_i32(x), lanes_i32(y));
    let c: [Vec4; 8] =
        std::array::from_fn(|i| cursor.texel(d[i] as u32, x[i] as usize, y[i] as usize));
    load_pairs(&c)
}

/// The four corners of eight bilinear taps on levels `d` at columns xa, xb
/// and rows ya, yb (`[xa, xb, ya, yb]`, wrapped into the levels), read
/// through the batch's tile cursor, with the border colour where a corner
/// is outside (`inside` is 0) if `bordered`; as `simd::corners` gives them.
///
/// For halves, the lanes whose taps lie in one tile the cursor holds are
/// read eight at a time ([`tile_gather8`]); the others (and, for floats,
/// every lane) one by one: a tap whose four texels share a tile, its right
/// column next to its left one, is one tile lookup and one load a row (of
/// 32 bytes, or of 16 converted from halves if `HALF`: F16C's conversion is
/// exact, as the scalar one); others look up each corner.
///
/// # Safety
/// With `HALF`, the CPU must have F16C (this is compiled with it).
#[inline(never)]
#[target_feature(enable = "avx2,f16c")]
pub(super) unsafe fn tile_corners8<const HALF: bool>(
    cursor: &TileCursor,
    d: __m256i,
    at: [__m256i; 4],
    bordered: bool,
    border: Vec4,
    inside: [__m256i; 4],
) -> [[__m256; 4]; 4] {
    // Taps wholly outside a border axis read nothing (their corners are
    // the border colour).
    let any_inside = if bordered {
        let m = |r: __m256i| _mm256_movemask_ps(_mm256_castsi256_ps(r));
        inside.iter().fold(0, |a, &r| a | m(r))
    } else {
        0xff
    };
    let (mut c, rest) = if HALF {
        // SAFETY: this function has AVX2 and F16C; the table is the
        // cursor's, read before it enters any tile.
        unsafe { tile_gather8(&cursor.table(), d, at) }
    } else {
        ([[_mm256_setzero_ps(); 4]; 4], 0xff)
    };
    let rest = rest & any_inside as u32;
    if rest != 0 {
        let d = lanes_i32(d);
        let [xa, xb, ya, yb] = at.map(|r| lanes_i32(r));
        for i in 0..8 {
            if rest & (1 << i) == 0 {
                continue;
            }
            let (l, x0, x1) = (d[i] as u32, xa[i] as usize, xb[i] as usize);
            let (y0, y1) = (ya[i] as usize, yb[i] as usize);
            let rows = if x1 == x0 + 1 {
                cursor.rows_at(l, x0, y0, y1)
            } else {
                None
            };
            // Its two rows: the (left, right) texels of row a and of row b.
            // SAFETY: the pointers are to texels x0 and x0 + 1 of two rows
            // of a tile the cursor holds, read before its next call
            // (`rows_at`); `q` holds four Vec4s.
            let (row_a, row_b) = unsafe {
                if let Some((pa, pb)) = rows {
                    if HALF {
                        (
                            _mm256_cvtph_ps(_mm_loadu_si128(pa as *const __m128i)),
                            _mm256_cvtph_ps(_mm_loadu_si128(pb as *const __m128i)),
                        )
                    } else {
                        (
                            _mm256_loadu_ps(pa as *const f32),
                            _mm256_loadu_ps(pb as *const f32),
                        )
                    }
                } else {
                    let q = cursor.quad(l, x0, x1, y0, y1);
                    let q = q.as_ptr() as *const f32;
                    (_mm256_loadu_ps(q), _mm256_loadu_ps(q.add(8)))
                }
            };
            // Lane i is half i % 2 of register i / 2 of each corner, as
            // `pairs` lays them out.
            let lo = |r: __m256| _mm256_castps256_ps128(r);
            let hi = |r: __m256| _mm256_extractf128_ps::<1>(r);
            let put = |r: &mut __m256, v: __m128| {
                *r = if i % 2 == 0 {
                    _mm256_insertf128_ps::<0>(*r, v)
                } else {
                    _mm256_insertf128_ps::<1>(*r, v)
                }
            };
            let k = i / 2;
            put(&mut c[0][k], lo(row_a));
            put(&mut c[1][k], hi(row_a));
            put(&mut c[2][k], lo(row_b));
            put(&mut c[3][k], hi(row_b));
        }
    }
    if bordered {
        let bc = border_pair(border);
        for (corner, inside) in c.iter_mut().zip(inside) {
            *corner = with_border(*corner, bc, inside);
        }
    }
    c
}

/// [`tile_corners8`] for halves, for the lanes whose tap lies in one tile
/// that the cursor holds: the lookups of the cursor's table ([`Table`])
/// eight lanes at a time, and each corner's texels by two 64-bit gathers,
/// as the flat path's `fetch8`. Returns the corners and the mask of the
/// other lanes (bit i for lane i), whose corners are zero: they read
/// nothing.
///
/// # Safety
/// The CPU must have AVX2 and F16C; `t` must be a cursor's table, used
/// before the cursor enters another tile.
#[inline]
#[target_feature(enable = "avx2,f16c")]
pub(super) unsafe fn tile_gather8(
    t: &Table,
    d: __m256i,
    at: [__m256i; 4],
) -> ([[__m256; 4]; 4], u32) {
    let [xa, xb, ya, yb] = at;
    let (sx, sy) = (
        _mm_cvtsi32_si128(t.shift_x as i32),
        _mm_cvtsi32_si128(t.shift_y as i32),
    );
    let tx = _mm256_srl_epi32(xa, sx);
    let ty = _mm256_srl_epi32(ya, sy);
    // Lanes whose four texels lie in one tile.
    let same = _mm256_and_si256(
        _mm256_cmpeq_epi32(tx, _mm256_srl_epi32(xb, sx)),
        _mm256_cmpeq_epi32(ty, _mm256_srl_epi32(yb, sy)),
    );
    // Lanes 0 to 3 and 4 to 7 widened to 64 bits.
    let halves = |x: __m256i| {
        [
            _mm256_cvtepu32_epi64(_mm256_castsi256_si128(x)),
            _mm256_cvtepu32_epi64(_mm256_extracti128_si256::<1>(x)),
        ]
    };
    // Most often all eight taps (of neighbouring pixels) lie in one tile:
    // its entry is read once, and the texel gathers wait for no gather of
    // the table.
    let lane0 = |v: __m256i| _mm256_permutevar8x32_epi32(v, _mm256_setzero_si256());
    let one_tile = _mm256_and_si256(
        _mm256_and_si256(same, _mm256_cmpeq_epi32(d, lane0(d))),
        _mm256_and_si256(
            _mm256_cmpeq_epi32(tx, lane0(tx)),
            _mm256_cmpeq_epi32(ty, lane0(ty)),
        ),
    );
    let (good, bases, row) = if _mm256_movemask_epi8(one_tile) == -1 {
        let (d0, tx0, ty0) = (
            _mm256_cvtsi256_si32(d) as u64,
            _mm256_cvtsi256_si32(tx) as u64,
            _mm256_cvtsi256_si32(ty) as u64,
        );
        let key = d0 << 58 | ty0 << 29 | tx0;
        let way = ((tx0 ^ ty0.wrapping_mul(5) ^ d0.wrapping_mul(3)) % 16) as usize;
        // SAFETY: `way` is below 16, and each table has 16 entries (of 8
        // bytes: the row length is the low half of entry `way`).
        let (held, base, row) =
            unsafe { (*t.keys.add(way), *t.bases.add(way), *t.rows.add(2 * way)) };
        if held as u64 != key {
            return ([[_mm256_setzero_ps(); 4]; 4], 0xff);
        }
        let all = _mm256_set1_epi64x(-1);
        (
            [all; 2],
            [_mm256_set1_epi64x(base); 2],
            _mm256_set1_epi32(row),
        )
    } else {
        // The entry (tx ^ 5 ty ^ 3 d) mod 16 and the key of each lane's tile.
        let five_ty = _mm256_add_epi32(_mm256_slli_epi32::<2>(ty), ty);
        let three_d = _mm256_add_epi32(_mm256_slli_epi32::<1>(d), d);
        let way = _mm256_and_si256(
            _mm256_xor_si256(_mm256_xor_si256(tx, five_ty), three_d),
            _mm256_set1_epi32(15),
        );
        let ways = [
            _mm256_castsi256_si128(way),
            _mm256_extracti128_si256::<1>(way),
        ];
        let (d64, ty64, tx64) = (halves(d), halves(ty), halves(tx));
        // Per half (lanes 0-3, 4-7), 64-bit lanes: all ones where the
        // lane's tile is held and its tap lies in it.
        let same64 = halves(same);
        let mut good = [_mm256_setzero_si256(); 2];
        let mut bases = [_mm256_setzero_si256(); 2];
        for h in 0..2 {
            let key = _mm256_or_si256(
                _mm256_or_si256(
                    _mm256_slli_epi64::<58>(d64[h]),
                    _mm256_slli_epi64::<29>(ty64[h]),
                ),
                tx64[h],
            );
            // SAFETY: every way is below 16, and each table has 16 entries.
            let held = unsafe { _mm256_i32gather_epi64::<8>(t.keys, ways[h]) };
            // `same64` is 0 or 0xffffffff per 64-bit lane.
            let in_one = _mm256_cmpeq_epi64(same64[h], _mm256_set1_epi64x(0xffff_ffff));
            good[h] = _mm256_and_si256(_mm256_cmpeq_epi64(held, key), in_one);
            // SAFETY: as above.
            bases[h] = unsafe { _mm256_i32gather_epi64::<8>(t.bases, ways[h]) };
        }
        // SAFETY: as above (the low 32 bits of each 8-byte entry).
        let row = unsafe { _mm256_i32gather_epi32::<8>(t.rows, way) };
        (good, bases, row)
    };
    let mask = |g: __m256i| _mm256_movemask_pd(_mm256_castsi256_pd(g)) as u32;
    let rest = !(mask(good[0]) | mask(good[1]) << 4) & 0xff;
    if rest == 0xff {
        return ([[_mm256_setzero_ps(); 4]; 4], rest);
    }
    let one = _mm256_set1_epi32(1);
    let adjacent = _mm256_cmpeq_epi32(xb, _mm256_add_epi32(xa, one));
    if (_mm256_movemask_ps(_mm256_castsi256_ps(adjacent)) as u32 | rest) == 0xff {
        // Each lane's right texels next to its left ones: a 16-byte load a
        // row and lane, as the flat path's `bilinear_rows`.
        // SAFETY: the lanes not in `rest` have their tile's address in
        // `bases` (its key matched) and their taps in it.
        let c = unsafe { tile_rows8(t, bases, row, rest, xa, ya, yb) };
        return (c, rest);
    }
    let mx = _mm256_set1_epi32((1 << t.shift_x) - 1);
    let my = _mm256_set1_epi32((1 << t.shift_y) - 1);
    let corner = |x: __m256i, y: __m256i| {
        // Byte offset in the tile: ((y mod th) row + x mod tw) 8.
        let texel = _mm256_add_epi32(
            _mm256_mullo_epi32(_mm256_and_si256(y, my), row),
            _mm256_and_si256(x, mx),
        );
        let off = halves(_mm256_slli_epi32::<3>(texel));
        let g = |h: usize| {
            let addr = _mm256_add_epi64(bases[h], off[h]);
            // SAFETY: only the lanes of `good` are read, and each of their
            // addresses is a texel of a tile the cursor holds (its key
            // matched), inside it (the position lies in the level and the
            // tile covers its part of it).
            unsafe {
                _mm256_mask_i64gather_epi64::<1>(
                    _mm256_setzero_si256(),
                    std::ptr::null(),
                    addr,
                    good[h],
                )
            }
        };
        let (lo, hi) = (g(0), g(1));
        [
            _mm256_cvtph_ps(_mm256_castsi256_si128(lo)),
            _mm256_cvtph_ps(_mm256_extracti128_si256::<1>(lo)),
            _mm256_cvtph_ps(_mm256_castsi256_si128(hi)),
            _mm256_cvtph_ps(_mm256_extracti128_si256::<1>(hi)),
        ]
    };
    (
        [
            corner(xa, ya),
            corner(xb, ya),
            corner(xa, yb),
            corner(xb, yb),
        ],
        rest,
    )
}

/// The corners of eight taps on tiles of halves (the first texel of lane
/// i's tile at 64-bit lane i % 4 of `bases[i / 4]`, `row` texels a row)
/// whose right texels are next to their left ones: one 16-byte load (two
/// texels) a lane and row, converted by F16C, in the layout of
/// [`super::lanes::pairs`]. The lanes in `skip` read nothing (zero).
///
/// # Safety
/// The CPU must have AVX2 and F16C; for every lane not in `skip`, texels
/// (xa, ya), (xa + 1, ya), (xa, yb) and (xa + 1, yb) must lie in its tile.
#[inline]
#[target_feature(enable = "avx2,f16c")]
unsafe fn tile_rows8(
    t: &Table,
    bases: [__m256i; 2],
    row: __m256i,
    skip: u32,
    xa: __m256i,
    ya: __m256i,
    yb: __m256i,
) -> [[__m256; 4]; 4] {
    let mx = _mm256_set1_epi32((1 << t.shift_x) - 1);
    let my = _mm256_set1_epi32((1 << t.shift_y) - 1);
    let x = _mm256_and_si256(xa, mx);
    // The address of each lane's left texel in rows a and b.
    let addr = |y: __m256i| {
        let texel = _mm256_add_epi32(_mm256_mullo_epi32(_mm256_and_si256(y, my), row), x);
        let off = _mm256_slli_epi32::<3>(texel);
        let halves = [
            _mm256_castsi256_si128(off),
            _mm256_extracti128_si256::<1>(off),
        ];
        let mut a = [0u64; 8];
        for (h, o) in halves.into_iter().enumerate() {
            let p = _mm256_add_epi64(bases[h], _mm256_cvtepu32_epi64(o));
            // SAFETY: `a` holds 8 u64s.
            unsafe { _mm256_storeu_si256(a.as_mut_ptr().add(4 * h) as *mut __m256i, p) };
        }
        a
    };
    let (pa, pb) = (addr(ya), addr(yb));
    let load = |p: &[u64; 8], i: usize| {
        if skip & (1 << i) != 0 {
            return _mm256_setzero_ps();
        }
        // SAFETY: the lane's left texel, whose right neighbour is in the
        // same row of its tile (the caller's promise).
        unsafe { _mm256_cvtph_ps(_mm_loadu_si128(p[i] as *const __m128i)) }
    };
    let mut c = [[_mm256_setzero_ps(); 4]; 4];
    // k picks lanes 2k and 2k + 1 and column k of all four corners.
    #[allow(clippy::needless_range_loop)]
    for k in 0..4 {
        let (a0, a1) = (load(&pa, 2 * k), load(&pa, 2 * k + 1));
        let (b0, b1) = (load(&pb, 2 * k), load(&pb, 2 * k + 1));
        c[0][k] = _mm256_permute2f128_ps::<0x20>(a0, a1);
        c[1][k] = _mm256_permute2f128_ps::<0x31>(a0, a1);
        c[2][k] = _mm256_permute2f128_ps::<0x20>(b0, b1);
        c[3][k] = _mm256_permute2f128_ps::<0x31>(b0, b1);
    }
    c
}
