//! The `area` filter's prefix tables: per line of texels (every row and
//! every column of every level), the running sums of its texels,
//! P_0 = 0 and P_{i+1} = P_i + t_i (see `area`). A texel is the difference
//! of two neighbours, t_i = P_{i+1} - P_i, and twice the antiderivative of
//! the line's linear reconstruction at centre i is
//! 2 Q_i = sum_{k < i} (t_k + t_{k+1}) = P_i + P_{i+1} - P_1: everything a
//! chord's end needs lies in three neighbouring cells of one array, so a
//! lookup reads no texel of the level itself.

use glam::{DVec4, Vec4};

/// One entry of a prefix table: a line's P_i, per channel, in the format's
/// stored units.
pub(super) trait Cell: Copy + Send + Sync + 'static {
    const ZERO: Self;
    /// `self + v`, for a `v` of integers when the cells are exact.
    fn plus(self, v: Vec4) -> Self;
    /// The value.
    fn get(self) -> DVec4;
    /// `b - a`, for a <= b of the same line (a texel, or a sum of them).
    fn diff(a: Self, b: Self) -> Vec4;
    /// `(b0 - a0) + (b1 - a1) + 2 k total`, computed exactly before the
    /// conversion to f32: twice a line's integral between two centres
    /// (a0, a1 = P at the first centre and the one after; b0, b1 at the
    /// last) across k whole periods of a repeated line of sum `total`.
    fn span(a0: Self, a1: Self, b0: Self, b1: Self, total: Self, k: i32) -> Vec4;
    /// The cells as exact integers, if they are (see `area_rep`).
    fn exact(cells: &[Self]) -> Option<&[[u32; 4]]>;
}

/// Exact cells for integer texels (the 16-bit copy, at most 2^15 each):
/// a line of at most 32768 of them sums to at most 2^30, so every
/// difference of two cells of a line is exact in i32.
impl Cell for [u32; 4] {
    const ZERO: Self = [0; 4];
    #[inline(always)]
    fn plus(self, v: Vec4) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::*;
            // SAFETY: SSE2 is part of the x86-64 baseline; [u32; 4] and
            // __m128i have the same size (unaligned load and store).
            unsafe {
                let a = _mm_loadu_si128(self.as_ptr() as *const __m128i);
                let b = _mm_cvttps_epi32(__m128::from(v));
                let mut out = [0u32; 4];
                _mm_storeu_si128(out.as_mut_ptr() as *mut __m128i, _mm_add_epi32(a, b));
                out
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let v = v.to_array();
            std::array::from_fn(|k| self[k].wrapping_add(v[k] as u32))
        }
    }
    #[inline(always)]
    fn get(self) -> DVec4 {
        DVec4::new(
            self[0] as f64,
            self[1] as f64,
            self[2] as f64,
            self[3] as f64,
        )
    }
    #[inline(always)]
    fn diff(a: Self, b: Self) -> Vec4 {
        // At most 2^30: a signed conversion holds it.
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::*;
            // SAFETY: SSE2 is part of the x86-64 baseline; unaligned loads
            // of two [u32; 4].
            unsafe {
                let a = _mm_loadu_si128(a.as_ptr() as *const __m128i);
                let b = _mm_loadu_si128(b.as_ptr() as *const __m128i);
                Vec4::from(_mm_cvtepi32_ps(_mm_sub_epi32(b, a)))
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let d = |k: usize| b[k].wrapping_sub(a[k]) as i32 as f32;
            Vec4::new(d(0), d(1), d(2), d(3))
        }
    }
    #[inline(always)]
    fn span(a0: Self, a1: Self, b0: Self, b1: Self, total: Self, k: i32) -> Vec4 {
        if k == 0 {
            return Self::diff(a0, b0) + Self::diff(a1, b1);
        }
        let d = |c: usize| {
            (b0[c] as i64 - a0[c] as i64 + b1[c] as i64 - a1[c] as i64
                + 2 * k as i64 * total[c] as i64) as f32
        };
        Vec4::new(d(0), d(1), d(2), d(3))
    }
    #[inline(always)]
    fn exact(cells: &[Self]) -> Option<&[[u32; 4]]> {
        Some(cells)
    }
}

/// Cells for every other format, in f64.
impl Cell for [f64; 4] {
    const ZERO: Self = [0.0; 4];
    #[inline(always)]
    fn plus(self, v: Vec4) -> Self {
        let v = v.to_array();
        std::array::from_fn(|k| self[k] + v[k] as f64)
    }
    #[inline(always)]
    fn get(self) -> DVec4 {
        DVec4::from_array(self)
    }
    #[inline(always)]
    fn diff(a: Self, b: Self) -> Vec4 {
        (DVec4::from_array(b) - DVec4::from_array(a)).as_vec4()
    }
    #[inline(always)]
    fn span(a0: Self, a1: Self, b0: Self, b1: Self, total: Self, k: i32) -> Vec4 {
        let g = DVec4::from_array;
        ((g(b0) - g(a0)) + (g(b1) - g(a1)) + g(total) * (2.0 * k as f64)).as_vec4()
    }
    #[inline(always)]
    fn exact(_: &[Self]) -> Option<&[[u32; 4]]> {
        None
    }
}

/// Prefix tables of every level, along rows and along columns: a line of
/// n texels has n + 1 cells, P_0 = 0 first.
pub(super) struct Tables<C> {
    /// Start of each level's cells in `rows`.
    pub(super) row_offsets: Vec<usize>,
    /// Start of each level's cells in `cols`.
    pub(super) col_offsets: Vec<usize>,
    /// Level d, row j, P_i at `row_offsets[d] + j (w + 1) + i`.
    pub(super) rows: Vec<C>,
    /// Level d, column i, P_k at `col_offsets[d] + i (h + 1) + k`.
    pub(super) cols: Vec<C>,
}

/// The `area` filter's tables of one pyramid, kept in it
/// ([`MipPyramid::derived_area`](crate::mipmap::MipPyramid)).
pub enum AreaTables {
    /// For the 16-bit copy of 8-bit colour textures: exact integers.
    Exact(Tables<[u32; 4]>),
    /// For every other format.
    Float(Tables<[f64; 4]>),
}

impl AreaTables {
    /// Bytes of storage.
    pub fn byte_size(&self) -> usize {
        match self {
            AreaTables::Exact(t) => (t.rows.len() + t.cols.len()) * 16,
            AreaTables::Float(t) => (t.rows.len() + t.cols.len()) * 32,
        }
    }
}

/// Largest side whose lines the exact cells hold.
pub(super) const EXACT_MAX_SIDE: i32 = 32768;
