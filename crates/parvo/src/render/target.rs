//! The output image as the tiles write it: one shared buffer (the crop
//! window, the whole frame unless cropped) that every tile fills with the
//! rows of its own rectangle inside the window, box-filtered (the sum of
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

/// The `part.width() * c` samples of frame row `y` of `part` in the image
/// of `c` channels that holds the frame's pixels `window`.
///
/// # Safety
/// `ptr` must point to a `window.width() x window.height() x c` buffer,
/// `part` must lie inside `window` and `y` inside `part`, and no other
/// thread may access this row of `part` at the same time.
unsafe fn row_slice<'a, T>(
    ptr: SharedPtr<T>,
    window: Rect,
    c: usize,
    part: Rect,
    y: u32,
) -> &'a mut [T] {
    debug_assert!(part.x0 >= window.x0 && part.x1 <= window.x1);
    debug_assert!(y >= part.y0 && y < part.y1 && part.y1 <= window.y1);
    let (row, col) = ((y - window.y0) as usize, (part.x0 - window.x0) as usize);
    let start = (row * window.width() as usize + col) * c;
    // SAFETY: in bounds by the caller's contract; exclusive because tiles are disjoint.
    unsafe { std::slice::from_raw_parts_mut(ptr.0.add(start), part.width() as usize * c) }
}

/// The samples of `part`'s row `y` in per-pixel values laid out over `tile`.
fn tile_row<T>(v: &[T], tile: Rect, part: Rect, y: u32) -> &[T] {
    let at = (y - tile.y0) as usize * tile.width() as usize + (part.x0 - tile.x0) as usize;
    &v[at..at + part.width() as usize]
}

/// Box filter and encode: writes the `part` of `accum` (the sums of `spp`
/// samples per pixel of `tile`, row-major) divided by `spp` into the image
/// `target`, which holds the frame's pixels `window`; with `alpha` (the
/// sums of the samples' coverage, and `accum` premultiplied by it) the
/// image is RGBA.
///
/// # Safety
/// `target` must point to a `window.width() x window.height() x c` buffer
/// (`c` = 4 with `alpha`, else 3), `part` must lie inside `window` and
/// `tile`, and no other thread may access the rows of `part` at the same
/// time.
pub(super) unsafe fn write_rows(
    target: &Target,
    window: Rect,
    encoding: Encoding,
    spp: u32,
    (tile, part): (Rect, Rect),
    accum: &[Vec3],
    alpha: Option<&[f32]>,
) {
    debug_assert!(part.x0 >= tile.x0 && part.x1 <= tile.x1);
    debug_assert!(part.y0 >= tile.y0 && part.y1 <= tile.y1);
    if part.x0 >= part.x1 || part.y0 >= part.y1 {
        return;
    }
    if let Some(alpha) = alpha {
        // SAFETY: the caller's contract, with four channels.
        unsafe { write_rows_rgba(target, window, encoding, spp, (tile, part), accum, alpha) };
        return;
    }
    let inv = 1.0 / spp as f32;
    for y in part.y0..part.y1 {
        let acc = vec3_floats(tile_row(accum, tile, part, y));
        match *target {
            Target::U8(ptr) => {
                // SAFETY: this tile owns this row of `part` (tiles are disjoint).
                let out = unsafe { row_slice(ptr, window, 3, part, y) };
                match encoding {
                    Encoding::Srgb => encode_srgb8_row(acc, inv, out),
                    Encoding::Linear => encode_unorm8_row(acc, inv, out),
                }
            }
            Target::F32(ptr) => {
                // SAFETY: as above.
                let out = unsafe { row_slice(ptr, window, 3, part, y) };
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
    window: Rect,
    encoding: Encoding,
    spp: u32,
    (tile, part): (Rect, Rect),
    accum: &[Vec3],
    alpha: &[f32],
) {
    let inv = 1.0 / spp as f32;
    for y in part.y0..part.y1 {
        let acc = tile_row(accum, tile, part, y);
        let acc_a = tile_row(alpha, tile, part, y);
        match *target {
            Target::U8(ptr) => {
                // SAFETY: this tile owns this row of `part` (tiles are disjoint).
                let out = unsafe { row_slice(ptr, window, 4, part, y) };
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
                let out = unsafe { row_slice(ptr, window, 4, part, y) };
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
        let window = super::Rect {
            x0: 0,
            y0: 0,
            x1: 3,
            y1: 2,
        };
        // SAFETY: `out` is 3 x 2 x 3 and contains `rect`; one thread.
        unsafe {
            write_rows(
                &target,
                window,
                Encoding::Linear,
                2,
                (rect, rect),
                &accum,
                None,
            )
        };
        assert_eq!(out[..12], [9.0; 12]);
        assert_eq!(out[12..], [0.5, 1.0, 1.5, 0.0, 2.0, 3.0]);
        assert_eq!(out[15].to_bits(), 0, "+0, not -0");
    }

    #[test]
    fn the_part_of_a_tile_inside_the_window_goes_to_the_window_image() {
        // A 3 x 2 tile at (2, 4) of the frame, the window (3, 5)..(6, 7):
        // the tile's pixels (3, 5) and (4, 5) are its row 1, columns 1, 2,
        // and the window's row 0, columns 0, 1.
        let tile = rect(2, 4, 5, 6);
        let window = rect(3, 5, 6, 7);
        let part = rect(3, 5, 5, 6);
        let accum: Vec<Vec3> = (0..6).map(|i| Vec3::splat(i as f32)).collect();
        let mut out = vec![9.0f32; 3 * 2 * 3];
        let target = Target::F32(SharedPtr(out.as_mut_ptr()));
        // SAFETY: `out` is the 3 x 2 x 3 window, `part` inside it and the tile; one thread.
        unsafe {
            write_rows(
                &target,
                window,
                Encoding::Linear,
                1,
                (tile, part),
                &accum,
                None,
            )
        };
        assert_eq!(out[..9], [4.0, 4.0, 4.0, 5.0, 5.0, 5.0, 9.0, 9.0, 9.0]);
        assert_eq!(out[9..], [9.0; 9]);
    }

    #[test]
    fn eight_bit_rows_are_encoded() {
        let mut out = vec![7u8; 2 * 3];
        let target = Target::U8(SharedPtr(out.as_mut_ptr()));
        let r = rect(1, 0, 2, 1);
        // Linear codes: round(255 * sum / spp); sRGB: 1 stays 255.
        // SAFETY: `out` is 2 x 1 x 3 and contains `r`; one thread.
        unsafe {
            write_rows(
                &target,
                rect(0, 0, 2, 1),
                Encoding::Linear,
                4,
                (r, r),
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
        unsafe {
            write_rows(
                &t8,
                rect,
                Encoding::Linear,
                4,
                (rect, rect),
                &accum,
                Some(&alpha),
            )
        };
        assert_eq!(out8, [128, 255, 0, 128, 0, 0, 0, 0]);
        let mut out32 = vec![7f32; 8];
        let t32 = Target::F32(SharedPtr(out32.as_mut_ptr()));
        // SAFETY: `out32` is 2 x 1 x 4 and contains `rect`; one thread.
        unsafe {
            write_rows(
                &t32,
                rect,
                Encoding::Linear,
                4,
                (rect, rect),
                &accum,
                Some(&alpha),
            )
        };
        assert_eq!(out32, [0.25, 0.5, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0]);
    }
}
