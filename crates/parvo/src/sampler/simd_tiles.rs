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
/// A tap whose four texels share a tile, its right column next to its left
/// one (most taps), is one tile lookup and one load a row (of 32 bytes, or
/// of 16 converted from halves if `HALF`: F16C's conversion is exact, as
/// the scalar one); others look up each corner.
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
    if HALF {
        // SAFETY: this function has AVX2 and F16C; the table is the
        // cursor's, read before it enters any tile.
        if let Some(mut c) = unsafe { tile_gather8(&cursor.table(), d, at) } {
            if bordered {
                let bc = border_pair(border);
                for (corner, inside) in c.iter_mut().zip(inside) {
                    *corner = with_border(*corner, bc, inside);
                }
            }
            return c;
        }
    }
    let d = lanes_i32(d);
    let [xa, xb, ya, yb] = at.map(|r| lanes_i32(r));
    // Taps wholly outside a border axis read nothing (their corners are
    // the border colour).
    let any_inside = if bordered {
        let m = |r: __m256i| _mm256_movemask_ps(_mm256_castsi256_ps(r));
        inside.iter().fold(0, |a, &r| a | m(r))
    } else {
        0xff
    };
    // Per lane, its two rows: (left, right) texels of row a and of row b.
    let mut row_a = [_mm256_setzero_ps(); 8];
    let mut row_b = row_a;
    for i in 0..8 {
        if any_inside & (1 << i) == 0 {
            continue;
        }
        let (l, x0, x1) = (d[i] as u32, xa[i] as usize, xb[i] as usize);
        let (y0, y1) = (ya[i] as usize, yb[i] as usize);
        let rows = if x1 == x0 + 1 {
            cursor.rows_at(l, x0, y0, y1)
        } else {
            None
        };
        // SAFETY: the pointers are to texels x0 and x0 + 1 of two rows of a
        // tile the cursor holds, read before its next call (`rows_at`);
        // `q` holds four Vec4s.
        unsafe {
            if let Some((pa, pb)) = rows {
                if HALF {
                    row_a[i] = _mm256_cvtph_ps(_mm_loadu_si128(pa as *const __m128i));
                    row_b[i] = _mm256_cvtph_ps(_mm_loadu_si128(pb as *const __m128i));
                } else {
                    row_a[i] = _mm256_loadu_ps(pa as *const f32);
                    row_b[i] = _mm256_loadu_ps(pb as *const f32);
                }
            } else {
                let q = cursor.quad(l, x0, x1, y0, y1);
                let q = q.as_ptr() as *const f32;
                row_a[i] = _mm256_loadu_ps(q);
                row_b[i] = _mm256_loadu_ps(q.add(8));
            }
        }
    }
    // Lanes 2k and 2k + 1 of a corner in one register, as `pairs` lays out.
    let low = |r: &[__m256; 8], k: usize| _mm256_permute2f128_ps::<0x20>(r[2 * k], r[2 * k + 1]);
    let high = |r: &[__m256; 8], k: usize| _mm256_permute2f128_ps::<0x31>(r[2 * k], r[2 * k + 1]);
    let mut c: [[__m256; 4]; 4] = [
        std::array::from_fn(|k| low(&row_a, k)),
        std::array::from_fn(|k| high(&row_a, k)),
        std::array::from_fn(|k| low(&row_b, k)),
        std::array::from_fn(|k| high(&row_b, k)),
    ];
    if bordered {
        let bc = border_pair(border);
        for (corner, inside) in c.iter_mut().zip(inside) {
            *corner = with_border(*corner, bc, inside);
        }
    }
    c
}

/// [`tile_corners8`] for halves when every lane's tap lies in one tile that
/// the cursor holds (None, touching nothing, otherwise): the lookups of the
/// cursor's table ([`Table`]) eight lanes at a time, and each corner's
/// texels by two 64-bit gathers, as the flat path's `fetch8`.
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
) -> Option<[[__m256; 4]; 4]> {
    let [xa, xb, ya, yb] = at;
    let (sx, sy) = (
        _mm_cvtsi32_si128(t.shift_x as i32),
        _mm_cvtsi32_si128(t.shift_y as i32),
    );
    let tx = _mm256_srl_epi32(xa, sx);
    let ty = _mm256_srl_epi32(ya, sy);
    let same = _mm256_and_si256(
        _mm256_cmpeq_epi32(tx, _mm256_srl_epi32(xb, sx)),
        _mm256_cmpeq_epi32(ty, _mm256_srl_epi32(yb, sy)),
    );
    if _mm256_movemask_epi8(same) != -1 {
        return None;
    }
    // The entry (tx ^ 5 ty ^ 3 d) mod 16 and the key of each lane's tile.
    let five_ty = _mm256_add_epi32(_mm256_slli_epi32::<2>(ty), ty);
    let three_d = _mm256_add_epi32(_mm256_slli_epi32::<1>(d), d);
    let way = _mm256_and_si256(
        _mm256_xor_si256(_mm256_xor_si256(tx, five_ty), three_d),
        _mm256_set1_epi32(15),
    );
    let halves = |x: __m256i| {
        [
            _mm256_cvtepu32_epi64(_mm256_castsi256_si128(x)),
            _mm256_cvtepu32_epi64(_mm256_extracti128_si256::<1>(x)),
        ]
    };
    let ways = [
        _mm256_castsi256_si128(way),
        _mm256_extracti128_si256::<1>(way),
    ];
    let (d64, ty64, tx64) = (halves(d), halves(ty), halves(tx));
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
        if _mm256_movemask_epi8(_mm256_cmpeq_epi64(held, key)) != -1 {
            return None;
        }
        // SAFETY: as above.
        bases[h] = unsafe { _mm256_i32gather_epi64::<8>(t.bases, ways[h]) };
    }
    // SAFETY: as above (the low 32 bits of each 8-byte entry).
    let row = unsafe { _mm256_i32gather_epi32::<8>(t.rows, way) };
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
            // SAFETY: each address is a texel of a tile the cursor holds
            // (its key matched), inside it (the position lies in the level
            // and the tile covers its part of it).
            unsafe { _mm256_i64gather_epi64::<1>(std::ptr::null(), addr) }
        };
        let (lo, hi) = (g(0), g(1));
        [
            _mm256_cvtph_ps(_mm256_castsi256_si128(lo)),
            _mm256_cvtph_ps(_mm256_extracti128_si256::<1>(lo)),
            _mm256_cvtph_ps(_mm256_castsi256_si128(hi)),
            _mm256_cvtph_ps(_mm256_extracti128_si256::<1>(hi)),
        ]
    };
    Some([
        corner(xa, ya),
        corner(xb, ya),
        corner(xa, yb),
        corner(xb, yb),
    ])
}
