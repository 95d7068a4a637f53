//! The output image as the tiles write it: one shared buffer that every
//! tile fills with the rows of its own rectangle, box-filtered (the sum of
//! the samples over `spp`) and encoded.

use crate::color::{encode_srgb8_row, encode_unorm8_row};
use crate::output::Encoding;
use crate::raster::Rect;
use glam::Vec3;

/// The output image's samples, written by all tiles at once.
#[derive(Clone, Copy)]
pub(super) struct SharedPtr<T>(pub(super) *mut T);

// SAFETY: the pointer is only used by `write_rows`, where every tile writes
// only the rows of its own rectangle; tiles are disjoint, so no two threads
// ever touch the same element, and the buffer outlives the parallel loop.
unsafe impl<T> Send for SharedPtr<T> {}
unsafe impl<T> Sync for SharedPtr<T> {}

/// The output buffer, by sample type.
pub(super) enum Target {
    U8(SharedPtr<u8>),
    F32(SharedPtr<f32>),
}

/// The `rect.width() * 3` samples of row `row` of `rect` in a `width`-wide
/// RGB image.
///
/// # Safety
/// `ptr` must point to a `width x height x 3` buffer containing `rect`, and
/// no other thread may access this row of `rect` at the same time.
unsafe fn row_slice<'a, T>(ptr: SharedPtr<T>, width: u32, rect: Rect, row: u32) -> &'a mut [T] {
    let start = ((rect.y0 + row) as usize * width as usize + rect.x0 as usize) * 3;
    // SAFETY: in bounds by the caller's contract; exclusive because tiles are disjoint.
    unsafe { std::slice::from_raw_parts_mut(ptr.0.add(start), rect.width() as usize * 3) }
}

/// Box filter and encode: writes `accum` (the sums of `spp` samples per
/// pixel of `rect`, row-major) divided by `spp` into the rows of `rect` of
/// the `width`-wide image `target`.
///
/// # Safety
/// `target` must point to a `width x height x 3` buffer containing `rect`,
/// and no other thread may access the rows of `rect` at the same time.
pub(super) unsafe fn write_rows(
    target: &Target,
    width: u32,
    encoding: Encoding,
    spp: u32,
    rect: Rect,
    accum: &[Vec3],
) {
    let (tw, th) = (rect.width() as usize, rect.height() as usize);
    let inv = 1.0 / spp as f32;
    for row in 0..th {
        let acc = vec3_floats(&accum[row * tw..(row + 1) * tw]);
        match *target {
            Target::U8(ptr) => {
                // SAFETY: this tile owns this row of `rect` (tiles are disjoint).
                let out = unsafe { row_slice(ptr, width, rect, row as u32) };
                match encoding {
                    Encoding::Srgb => encode_srgb8_row(acc, inv, out),
                    Encoding::Linear => encode_unorm8_row(acc, inv, out),
                }
            }
            Target::F32(ptr) => {
                // SAFETY: as above.
                let out = unsafe { row_slice(ptr, width, rect, row as u32) };
                // `+ 0.0`: a sum that starts at +0 is never -0, so adding +0
                // makes the written-then-added sum exactly the sum from 0.
                for (o, &c) in out.iter_mut().zip(acc) {
                    *o = (c + 0.0) * inv;
                }
            }
        }
    }
}

// `vec3_floats` relies on this layout.
const _: () = assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4);

/// The channels of `v` as one flat slice (x, y, z, x, ...).
fn vec3_floats(v: &[Vec3]) -> &[f32] {
    // SAFETY: glam's `Vec3` is `#[repr(C)] { x, y, z: f32 }` (12 bytes,
    // align 4, checked above), so `v` is `3 * v.len()` consecutive f32s,
    // borrowed for the same lifetime.
    unsafe { std::slice::from_raw_parts(v.as_ptr() as *const f32, v.len() * 3) }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: u32, y0: u32, x1: u32, y1: u32) -> Rect {
        Rect { x0, y0, x1, y1 }
    }

    #[test]
    fn rows_of_the_rect_are_averaged_and_minus_zero_is_written_as_zero() {
        // A 3 x 2 image; the rect is columns 1..3 of row 1.
        let mut out = vec![9.0f32; 3 * 2 * 3];
        let target = Target::F32(SharedPtr(out.as_mut_ptr()));
        let rect = rect(1, 1, 3, 2);
        let accum = [Vec3::new(1.0, 2.0, 3.0), Vec3::new(-0.0, 4.0, 6.0)];
        // SAFETY: `out` is 3 x 2 x 3 and contains `rect`; one thread.
        unsafe { write_rows(&target, 3, Encoding::Linear, 2, rect, &accum) };
        assert_eq!(out[..12], [9.0; 12]);
        assert_eq!(out[12..], [0.5, 1.0, 1.5, 0.0, 2.0, 3.0]);
        assert_eq!(out[15].to_bits(), 0, "+0, not -0");
    }

    #[test]
    fn eight_bit_rows_are_encoded() {
        let mut out = vec![7u8; 2 * 3];
        let target = Target::U8(SharedPtr(out.as_mut_ptr()));
        let rect = rect(1, 0, 2, 1);
        // Linear codes: round(255 * sum / spp); sRGB: 1 stays 255.
        // SAFETY: `out` is 2 x 1 x 3 and contains `rect`; one thread.
        unsafe {
            write_rows(
                &target,
                2,
                Encoding::Linear,
                4,
                rect,
                &[Vec3::new(0.0, 2.0, 4.0)],
            )
        };
        assert_eq!(out, [7, 7, 7, 0, 128, 255]);
    }
}
