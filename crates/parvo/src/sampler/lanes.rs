//! Lane helpers of the AVX2 path (`simd`, `simd_tiles`): eight lookups'
//! RGBA as four registers of two `Vec4`s each ([`pairs`]), the border
//! colour in that layout, and the lanes of an integer register.

use glam::Vec4;
use std::arch::x86_64::*;

/// The border colour in both halves of a register (two `Vec4`s, see [`pairs`]).
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn border_pair(border: Vec4) -> __m256 {
    _mm256_setr_ps(
        border.x, border.y, border.z, border.w, border.x, border.y, border.z, border.w,
    )
}

/// Eight texels `c` (pairs), with the border colour `bc` ([`border_pair`])
/// in the lanes that are not `inside`.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn with_border(mut c: [__m256; 4], bc: __m256, inside: __m256i) -> [__m256; 4] {
    let inside = pairs(_mm256_castsi256_ps(inside));
    for (ch, m) in c.iter_mut().zip(inside) {
        *ch = _mm256_blendv_ps(bc, *ch, m);
    }
    c
}

/// The lanes of `x` spread to pairs: register `k` (0..4) holds lane 2k in
/// its low four entries and lane 2k + 1 in its high four, the layout of two
/// `Vec4`s.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn pairs(x: __m256) -> [__m256; 4] {
    let idx = |k: i32| {
        _mm256_setr_epi32(
            2 * k,
            2 * k,
            2 * k,
            2 * k,
            2 * k + 1,
            2 * k + 1,
            2 * k + 1,
            2 * k + 1,
        )
    };
    [
        _mm256_permutevar8x32_ps(x, idx(0)),
        _mm256_permutevar8x32_ps(x, idx(1)),
        _mm256_permutevar8x32_ps(x, idx(2)),
        _mm256_permutevar8x32_ps(x, idx(3)),
    ]
}

/// The lanes of an integer register.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn lanes_i32(x: __m256i) -> [i32; 8] {
    let mut a = [0i32; 8];
    // SAFETY: `a` holds 8 i32s.
    unsafe { _mm256_storeu_si256(a.as_mut_ptr() as *mut __m256i, x) };
    a
}

/// Eight texels in memory as pairs (see [`pairs`]): texels 2k and 2k + 1
/// are one 32-byte load.
#[inline]
#[target_feature(enable = "avx2")]
pub(super) fn load_pairs(c: &[Vec4; 8]) -> [__m256; 4] {
    // SAFETY: `c` holds 8 Vec4s, 32 floats.
    std::array::from_fn(|k| unsafe { _mm256_loadu_ps((c.as_ptr() as *const f32).add(8 * k)) })
}
