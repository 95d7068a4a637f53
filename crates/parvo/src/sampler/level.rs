//! One level of a pyramid as the filters see it: its samples and its size.

/// One level: its samples and its size, as integers and as floats.
#[derive(Clone, Copy)]
pub(super) struct Level<'a, S> {
    /// The samples (empty for a level read through the texture cache).
    pub(super) data: &'a [S],
    /// The level's index in its pyramid.
    pub(super) d: u32,
    pub(super) w: i32,
    pub(super) h: i32,
    /// w - 1 when w is a power of two (repeat by masking), else -1.
    pub(super) mask_w: i32,
    /// h - 1 when h is a power of two, else -1.
    pub(super) mask_h: i32,
    pub(super) fw: f32,
    pub(super) fh: f32,
}

impl<'a, S: Copy> Level<'a, S> {
    pub(super) fn new(data: &'a [S], d: usize, w: u32, h: u32) -> Level<'a, S> {
        Level {
            data,
            d: d as u32,
            w: w as i32,
            h: h as i32,
            mask_w: pow2_mask(w),
            mask_h: pow2_mask(h),
            fw: w as f32,
            fh: h as f32,
        }
    }

    pub(super) const EMPTY: Level<'a, S> = Level {
        data: &[],
        d: 0,
        w: 1,
        h: 1,
        mask_w: 0,
        mask_h: 0,
        fw: 1.0,
        fh: 1.0,
    };
}

/// n - 1 for a power of two n, else -1.
fn pow2_mask(n: u32) -> i32 {
    if n.is_power_of_two() {
        n as i32 - 1
    } else {
        -1
    }
}
