//! The `area` filter's prefix tables: per line of texels (every row and
//! every column of every level), twice the antiderivative of the line's
//! linear reconstruction at each texel centre (see `area`).

use glam::{DVec4, Vec4};

/// One entry of a prefix table: 2 Q_i of a line, per channel, in the
/// format's stored units.
pub(super) trait Cell: Copy + Send + Sync + 'static {
    const ZERO: Self;
    /// `self + v`, for a `v` of integers when the cells are exact.
    fn plus(self, v: Vec4) -> Self;
    /// The value.
    fn get(self) -> DVec4;
    /// `b - a`, for a and b of the same line.
    fn diff(a: Self, b: Self) -> Vec4;
    /// `b - a + k last`, computed exactly before the conversion to f32 (a
    /// chord across k periods of a repeated line, `last` its last cell).
    fn wrapped_diff(a: Self, b: Self, last: Self, k: i32) -> Vec4;
}

/// Exact cells for integer texels (the 16-bit copy): sums of at most
/// 2 x 32768 texels of at most 2^15 fit in 31 bits.
impl Cell for [u32; 4] {
    const ZERO: Self = [0; 4];
    #[inline(always)]
    fn plus(self, v: Vec4) -> Self {
        let v = v.to_array();
        std::array::from_fn(|k| self[k].wrapping_add(v[k] as u32))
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
        let d = |k: usize| b[k].wrapping_sub(a[k]) as i32 as f32;
        Vec4::new(d(0), d(1), d(2), d(3))
    }
    #[inline(always)]
    fn wrapped_diff(a: Self, b: Self, last: Self, k: i32) -> Vec4 {
        let d = |c: usize| (b[c] as i64 - a[c] as i64 + k as i64 * last[c] as i64) as f32;
        Vec4::new(d(0), d(1), d(2), d(3))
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
    fn wrapped_diff(a: Self, b: Self, last: Self, k: i32) -> Vec4 {
        (DVec4::from_array(b) - DVec4::from_array(a) + DVec4::from_array(last) * k as f64).as_vec4()
    }
}

/// Prefix tables of every level, along rows and along columns.
pub(super) struct Tables<C> {
    /// Start of each level's cells in `rows` and `cols`.
    pub(super) offsets: Vec<usize>,
    /// Level d, row j, texel i at `offsets[d] + j w + i`.
    pub(super) rows: Vec<C>,
    /// Level d, column i, texel k at `offsets[d] + i h + k`.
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
