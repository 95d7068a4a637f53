//! The output image as the tiles write it: one shared buffer that every
//! tile fills with the rows of its own rectangle, box-filtered (the sum of
//! the samples over `spp`) and encoded; RGB, or RGBA with a transparent
//! background (straight colour in 8 bit, premultiplied in float).

use crate::color::{encode_srgb8_row, encode_unorm8_row, linear_to_srgb8, unorm8};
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

/// The `rect.width() * c` samples of row `row` of `rect` in a `width`-wide
/// image of `c` channels.
///
/// # Safety
/// `ptr` must point to a `width x height x c` buffer containing `rect`, and
/// no other thread may access this row of `rect` at the same time.
unsafe fn row_slice<'a, T>(
    ptr: SharedPtr<T>,
    width: u32,
    c: usize,
    rect: Rect,
    row: u32,
) -> &'a mut [T] {
    let start = ((rect.y0 + row) as usize * width as usize + rect.x0 as usize) * c;
    // SAFETY: in bounds by the caller's contract; exclusive because tiles are disjoint.
    unsafe { std::slice::from_raw_parts_mut(ptr.0.add(start), rect.width() as usize * c) }
}

/// Box filter and encode: writes `accum` (the sums of `spp` samples per
/// pixel of `rect`, row-major) divided by `spp` into the rows of `rect` of
/// the `width`-wide image `target`; with `alpha` (the sums of the samples'
/// coverage, and `accum` premultiplied by it) the image is RGBA.
///
/// # Safety
/// `target` must point to a `width x height x c` buffer containing `rect`
/// (`c` = 4 with `alpha`, else 3), and no other thread may access the rows
/// of `rect` at the same time.
pub(super) unsafe fn write_rows(
    target: &Target,
    width: u32,
    encoding: Encoding,
    spp: u32,
    rect: Rect,
    accum: &[Vec3],
    alpha: Option<&[f32]>,
) {
    if let Some(alpha) = alpha {
        // SAFETY: the caller's contract, with four channels.
        unsafe { write_rows_rgba(target, width, encoding, spp, rect, accum, alpha) };
        return;
    }
    let (tw, th) = (rect.width() as usize, rect.height() as usize);
    let inv = 1.0 / spp as f32;
    for row in 0..th {
        let acc = vec3_floats(&accum[row * tw..(row + 1) * tw]);
        match *target {
            Target::U8(ptr) => {
                // SAFETY: this tile owns this row of `rect` (tiles are disjoint).
                let out = unsafe { row_slice(ptr, width, 3, rect, row as u32) };
                match encoding {
                    Encoding::Srgb => encode_srgb8_row(acc, inv, out),
                    Encoding::Linear => encode_unorm8_row(acc, inv, out),
                }
            }
            Target::F32(ptr) => {
                // SAFETY: as above.
                let out = unsafe { row_slice(ptr, width, 3, rect, row as u32) };
                // `+ 0.0`: a sum that starts at +0 is never -0, so adding +0
                // makes the written-then-added sum exactly the sum from 0.
                for (o, &c) in out.iter_mut().zip(acc) {
                    *o = (c + 0.0) * inv;
                }
            }
        }
    }
}

/// [`write_rows`] with coverage: pixel coverage `a = Σ alpha / spp`, and
/// the premultiplied colour `Σ accum / spp`. Float output keeps it
/// premultiplied (the EXR convention); 8-bit output divides it by `a`
/// (straight colour, the PNG convention; 0 where nothing is covered) before
/// encoding, and alpha is `floor(255 a + 0.5)`.
///
/// # Safety
/// As [`write_rows`], with four channels.
unsafe fn write_rows_rgba(
    target: &Target,
    width: u32,
    encoding: Encoding,
    spp: u32,
    rect: Rect,
    accum: &[Vec3],
    alpha: &[f32],
) {
    let (tw, th) = (rect.width() as usize, rect.height() as usize);
    let inv = 1.0 / spp as f32;
    for row in 0..th {
        let acc = &accum[row * tw..(row + 1) * tw];
        let acc_a = &alpha[row * tw..(row + 1) * tw];
        match *target {
            Target::U8(ptr) => {
                // SAFETY: this tile owns this row of `rect` (tiles are disjoint).
                let out = unsafe { row_slice(ptr, width, 4, rect, row as u32) };
                for ((o, &c), &a) in out.chunks_exact_mut(4).zip(acc).zip(acc_a) {
                    let a = (a * inv).clamp(0.0, 1.0);
                    let straight = if a > 0.0 { c * inv / a } else { Vec3::ZERO };
                    for ch in 0..3 {
                        o[ch] = match encoding {
                            Encoding::Srgb => linear_to_srgb8(straight[ch]),
                            Encoding::Linear => unorm8(straight[ch]),
                        };
                    }
                    o[3] = unorm8(a);
                }
            }
            Target::F32(ptr) => {
                // SAFETY: as above.
                let out = unsafe { row_slice(ptr, width, 4, rect, row as u32) };
                for ((o, &c), &a) in out.chunks_exact_mut(4).zip(acc).zip(acc_a) {
                    o[0] = (c.x + 0.0) * inv;
                    o[1] = (c.y + 0.0) * inv;
                    o[2] = (c.z + 0.0) * inv;
                    o[3] = (a + 0.0) * inv;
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
        unsafe { write_rows(&target, 3, Encoding::Linear, 2, rect, &accum, None) };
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
                None,
            )
        };
        assert_eq!(out, [7, 7, 7, 0, 128, 255]);
    }

    #[test]
    fn coverage_rows_are_straight_in_8_bit_and_premultiplied_in_float() {
        // Two pixels of 4 samples: half covered by (0.5, 1, 0) premultiplied
        // sums (i.e. straight (0.5, 1, 0) times 2 covered samples), and
        // nothing.
        let accum = [Vec3::new(1.0, 2.0, 0.0), Vec3::ZERO];
        let alpha = [2.0, 0.0];
        let rect = rect(0, 0, 2, 1);
        let mut out8 = vec![7u8; 8];
        let t8 = Target::U8(SharedPtr(out8.as_mut_ptr()));
        // SAFETY: `out8` is 2 x 1 x 4 and contains `rect`; one thread.
        unsafe { write_rows(&t8, 2, Encoding::Linear, 4, rect, &accum, Some(&alpha)) };
        assert_eq!(out8, [128, 255, 0, 128, 0, 0, 0, 0]);
        let mut out32 = vec![7f32; 8];
        let t32 = Target::F32(SharedPtr(out32.as_mut_ptr()));
        // SAFETY: `out32` is 2 x 1 x 4 and contains `rect`; one thread.
        unsafe { write_rows(&t32, 2, Encoding::Linear, 4, rect, &accum, Some(&alpha)) };
        assert_eq!(out32, [0.25, 0.5, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0]);
    }
}
