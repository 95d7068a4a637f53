//! One level from the one above: the separable general path and the fast
//! path for even-sized 8-bit sRGB images and the box.

use super::kernels::{MipKernel, Taps};
use super::samples::{alpha8_table, alpha_index, Sample};
use crate::color::{linear_to_srgb8, srgb8_decode_table, unorm8, ColorSpace};
use crate::image::{Image, TexelData};
use crate::sampling::Wrap;
use rayon::prelude::*;

/// Level `ow x oh` from `src` with `kernel` (taps beyond the border follow
/// `wrap`, u and v); `allow_fast`: the 8-bit sRGB box fast path may run.
pub(super) fn reduce(
    src: &Image,
    ow: u32,
    oh: u32,
    kernel: MipKernel,
    wrap: [Wrap; 2],
    allow_fast: bool,
) -> Image {
    let (w, h, c) = (src.width(), src.height(), src.channels());
    let fast = allow_fast
        && kernel == MipKernel::Box
        && src.color_space() == ColorSpace::Srgb
        && (c == 3 || c == 4)
        && w % 2 == 0
        && h % 2 == 0;
    let data = match src.data() {
        TexelData::U8(d) if fast => TexelData::U8(reduce_srgb8_box2x2(d, w, c, ow, oh)),
        TexelData::U8(_) => reduce_generic::<u8>(src, ow, oh, kernel, wrap),
        TexelData::U16(_) => reduce_generic::<u16>(src, ow, oh, kernel, wrap),
        TexelData::F32(_) => reduce_generic::<f32>(src, ow, oh, kernel, wrap),
    };
    Image::new(ow, oh, c, src.color_space(), data).expect("level sizes are consistent")
}

/// Output texels of one block of the general path: [`BLOCK_COLUMNS`]
/// columns at the most, and as many rows as make [`BLOCK_TEXELS`] texels
/// (64 rows of 4096 columns; a narrow level takes more rows a block).
const BLOCK_COLUMNS: u32 = 4096;
const BLOCK_TEXELS: u32 = 64 * BLOCK_COLUMNS;
/// Samples of one parallel task of a block.
const TASK_SAMPLES: usize = 16 * 1024;

/// The general path, block by block of the output: decode the input rows
/// that the block reads (just the columns it reads) to linear premultiplied
/// float, filter them horizontally into a buffer, then vertically, divide by
/// alpha and encode. The tap tables, the decoded texels and the buffer
/// exist for one block at a time, so the memory beyond the two levels is
/// bounded by the block, whatever the shape of the image (a 1 x 2^31 row
/// once took 8 GiB of tables). Each output texel is the same sum in the
/// same order for any block size and thread count.
fn reduce_generic<S: Sample>(
    src: &Image,
    ow: u32,
    oh: u32,
    kernel: MipKernel,
    wrap: [Wrap; 2],
) -> TexelData {
    let (w, h) = (src.width(), src.height());
    let c = src.channels() as usize;
    let data = S::slice(src.data());
    let mut out = vec![S::encode(0.0, false); oh as usize * ow as usize * c];
    let row_len = ow as usize * c;
    let block_rows = BLOCK_TEXELS / ow.min(BLOCK_COLUMNS);
    for y0 in (0..oh).step_by(block_rows as usize) {
        let y1 = (y0 + block_rows).min(oh);
        let taps_y = Taps::range(kernel, h, oh, wrap[1], y0..y1);
        for x0 in (0..ow).step_by(BLOCK_COLUMNS as usize) {
            let x1 = (x0 + BLOCK_COLUMNS).min(ow);
            let taps_x = Taps::range(kernel, w, ow, wrap[0], x0..x1);
            let block = Block {
                data,
                w: w as usize,
                c,
                srgb: src.color_space() == ColorSpace::Srgb,
                sinc: kernel != MipKernel::Box,
                x: x0 as usize..x1 as usize,
            };
            let rows = &mut out[y0 as usize * row_len..y1 as usize * row_len];
            block.reduce(&taps_x, &taps_y, y0 as usize, rows, row_len);
        }
    }
    S::wrap(out)
}

/// One block of output texels: the input `data` (`w` texels of `c`
/// samples a row), the output columns `x`.
struct Block<'a, S> {
    data: &'a [S],
    w: usize,
    c: usize,
    srgb: bool,
    sinc: bool,
    x: std::ops::Range<usize>,
}

impl<S: Sample> Block<'_, S> {
    /// Filters the block into `rows` (output rows from `y0`, `row_len`
    /// samples each; the block's columns only).
    fn reduce(&self, taps_x: &Taps, taps_y: &Taps, y0: usize, rows: &mut [S], row_len: usize) {
        let c = self.c;
        let bw = self.x.len() * c;
        let alpha = alpha_index(c);
        // Tasks of a few thousand samples (a narrow level has many short rows).
        let per_task = (TASK_SAMPLES / bw).max(1);
        // Horizontal pass: one row of the buffer per input row read.
        let mut inter = vec![0.0f32; taps_y.sources().len() * bw];
        inter
            .par_chunks_mut(bw * per_task)
            .zip(taps_y.sources().par_chunks(per_task))
            .for_each(|(out, ys)| {
                let mut row = vec![0.0f32; taps_x.sources().len() * c];
                for (out, &y) in out.chunks_exact_mut(bw).zip(ys) {
                    let texels = &self.data[y as usize * self.w * c..(y as usize + 1) * self.w * c];
                    self.decode(taps_x, texels, &mut row);
                    match c {
                        1 => filter_row::<1>(taps_x, self.x.start, &row, out),
                        2 => filter_row::<2>(taps_x, self.x.start, &row, out),
                        3 => filter_row::<3>(taps_x, self.x.start, &row, out),
                        _ => filter_row::<4>(taps_x, self.x.start, &row, out),
                    }
                }
            });

        // Vertical pass, un-premultiply, encode.
        let (srgb, sinc) = (self.srgb, self.sinc);
        rows.par_chunks_mut(row_len * per_task)
            .enumerate()
            .for_each(|(k, task)| {
                let mut acc = vec![0.0f32; bw];
                for (i, dst) in task.chunks_exact_mut(row_len).enumerate() {
                    acc.fill(0.0);
                    let (index, weight) = taps_y.of(y0 + k * per_task + i);
                    for (&j, &wt) in index.iter().zip(weight) {
                        let row = &inter[j as usize * bw..(j as usize + 1) * bw];
                        for (a, &v) in acc.iter_mut().zip(row) {
                            *a += wt * v;
                        }
                    }
                    let dst = &mut dst[self.x.start * c..self.x.end * c];
                    for (d, t) in dst.chunks_exact_mut(c).zip(acc.chunks_exact(c)) {
                        finish_texel(d, t, alpha, srgb, sinc);
                    }
                }
            });
    }

    /// Decodes the texels of an input row that `taps` reads into `row`.
    fn decode(&self, taps: &Taps, texels: &[S], row: &mut [f32]) {
        let c = self.c;
        if taps.contiguous() {
            let first = taps.sources()[0] as usize;
            self.decode_run(&texels[first * c..(first + taps.sources().len()) * c], row);
        } else {
            for (&j, dst) in taps.sources().iter().zip(row.chunks_exact_mut(c)) {
                let j = j as usize;
                self.decode_run(&texels[j * c..(j + 1) * c], dst);
            }
        }
    }

    fn decode_run(&self, texels: &[S], row: &mut [f32]) {
        match (self.c, self.srgb) {
            (1, false) => decode_row::<S, 1, false>(texels, row),
            (1, true) => decode_row::<S, 1, true>(texels, row),
            (2, false) => decode_row::<S, 2, false>(texels, row),
            (2, true) => decode_row::<S, 2, true>(texels, row),
            (3, false) => decode_row::<S, 3, false>(texels, row),
            (3, true) => decode_row::<S, 3, true>(texels, row),
            (_, false) => decode_row::<S, 4, false>(texels, row),
            (_, true) => decode_row::<S, 4, true>(texels, row),
        }
    }
}

/// Decodes one row to linear, colour premultiplied by alpha (`C` channels,
/// `SRGB` colour: constants, so the loops unroll and the branches go).
fn decode_row<S: Sample, const C: usize, const SRGB: bool>(texels: &[S], row: &mut [f32]) {
    let alpha = alpha_index(C);
    for (dst, s) in row.chunks_exact_mut(C).zip(texels.chunks_exact(C)) {
        let a = alpha.map_or(1.0, |k| s[k].decode(false));
        for k in 0..C {
            dst[k] = if Some(k) == alpha {
                a
            } else {
                s[k].decode(SRGB) * a
            };
        }
    }
}

/// One row of the horizontal pass (outputs from `x0`; `row` holds the
/// decoded inputs that `taps` reads), `C` channels a texel (a constant, so
/// the channel loop unrolls).
fn filter_row<const C: usize>(taps: &Taps, x0: usize, row: &[f32], out: &mut [f32]) {
    for (x, o) in out.chunks_exact_mut(C).enumerate() {
        let (index, weight) = taps.of(x0 + x);
        let mut acc = [0.0f32; C];
        for (&j, &wt) in index.iter().zip(weight) {
            let j = j as usize * C;
            let t: &[f32; C] = row[j..j + C].try_into().expect("C samples");
            for k in 0..C {
                acc[k] += wt * t[k];
            }
        }
        o.copy_from_slice(&acc);
    }
}

/// Stores one filtered, premultiplied texel `t` into `dst`.
#[inline]
fn finish_texel<S: Sample>(dst: &mut [S], t: &[f32], alpha: Option<usize>, srgb: bool, sinc: bool) {
    let clamp_colour = |v: f32| if sinc { v.max(0.0) } else { v };
    match alpha {
        None => {
            for (d, &v) in dst.iter_mut().zip(t) {
                *d = S::encode(clamp_colour(v), srgb);
            }
        }
        Some(ka) => {
            let a = if sinc { t[ka].clamp(0.0, 1.0) } else { t[ka] };
            for k in 0..t.len() {
                dst[k] = if k == ka {
                    S::encode(a, false)
                } else if t[ka] > 0.0 {
                    S::encode(clamp_colour(t[k] / t[ka]), srgb)
                } else {
                    S::encode(0.0, srgb)
                };
            }
        }
    }
}

/// The fast path for even-sized 8-bit sRGB RGB(A) images and the box kernel:
/// the same arithmetic as the general path (so the same bytes), without the
/// intermediate buffer.
fn reduce_srgb8_box2x2(src: &[u8], w: u32, c: u8, ow: u32, oh: u32) -> Vec<u8> {
    let lut = srgb8_decode_table();
    let alut = alpha8_table();
    let (w, c, ow, oh) = (w as usize, c as usize, ow as usize, oh as usize);
    debug_assert_eq!(w, 2 * ow);
    let row_in = w * c;
    let mut out = vec![0u8; ow * oh * c];
    out.par_chunks_mut(ow * c).enumerate().for_each(|(y, dst)| {
        let r0 = &src[2 * y * row_in..(2 * y + 1) * row_in];
        let r1 = &src[(2 * y + 1) * row_in..(2 * y + 2) * row_in];
        let l = |v: u8| lut[v as usize];
        if c == 3 {
            for ((o, p), q) in dst
                .chunks_exact_mut(3)
                .zip(r0.chunks_exact(6))
                .zip(r1.chunks_exact(6))
            {
                for k in 0..3 {
                    let sum = (l(p[k]) + l(p[k + 3])) + (l(q[k]) + l(q[k + 3]));
                    o[k] = linear_to_srgb8(sum * 0.25);
                }
            }
            return;
        }
        for ((o, p), q) in dst
            .chunks_exact_mut(4)
            .zip(r0.chunks_exact(8))
            .zip(r1.chunks_exact(8))
        {
            // Opaque quads skip the weights (they are exactly 1, so the result
            // is the same). Otherwise one formula without branches: with four
            // transparent texels it is 0 / 0 = NaN, which encodes to 0.
            if p[3] & p[7] & q[3] & q[7] == 255 {
                for k in 0..3 {
                    let sum = (l(p[k]) + l(p[k + 4])) + (l(q[k]) + l(q[k + 4]));
                    o[k] = linear_to_srgb8(sum * 0.25);
                }
                o[3] = 255;
                continue;
            }
            let f = [
                alut[p[3] as usize],
                alut[p[7] as usize],
                alut[q[3] as usize],
                alut[q[7] as usize],
            ];
            let a = ((f[0] + f[1]) + (f[2] + f[3])) * 0.25;
            for k in 0..3 {
                let sum =
                    (l(p[k]) * f[0] + l(p[k + 4]) * f[1]) + (l(q[k]) * f[2] + l(q[k + 4]) * f[3]);
                o[k] = linear_to_srgb8((sum * 0.25) / a);
            }
            o[3] = unorm8(a);
        }
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::SampleFormat;

    /// The general path without blocks: every row decoded whole, the taps
    /// of the whole axis (the form before blocks), for comparison.
    fn reduce_whole<S: Sample>(src: &Image, ow: u32, oh: u32, kernel: MipKernel) -> Vec<S> {
        let (w, h, c) = (src.width(), src.height(), src.channels() as usize);
        let srgb = src.color_space() == ColorSpace::Srgb;
        let wrap = Wrap::Repeat;
        let taps_x = Taps::new(kernel, w, ow, wrap);
        let taps_y = Taps::new(kernel, h, oh, wrap);
        assert!(taps_x.contiguous() && taps_y.contiguous() || kernel != MipKernel::Box);
        let data = S::slice(src.data());
        let (w, ow) = (w as usize, ow as usize);
        let mut inter = vec![0.0f32; h as usize * ow * c];
        let mut row = vec![0.0f32; w * c];
        let block = Block {
            data,
            w,
            c,
            srgb,
            sinc: kernel != MipKernel::Box,
            x: 0..ow,
        };
        for y in 0..h as usize {
            block.decode_run(&data[y * w * c..(y + 1) * w * c], &mut row);
            let out = &mut inter[y * ow * c..(y + 1) * ow * c];
            for (x, o) in out.chunks_exact_mut(c).enumerate() {
                let (index, weight) = taps_x.of(x);
                for (&j, &wt) in index.iter().zip(weight) {
                    let j = taps_x.sources()[j as usize] as usize;
                    for k in 0..c {
                        o[k] += wt * row[j * c + k];
                    }
                }
            }
        }
        let mut out = vec![S::encode(0.0, false); oh as usize * ow * c];
        for (y, dst) in out.chunks_exact_mut(ow * c).enumerate() {
            let mut acc = vec![0.0f32; ow * c];
            let (index, weight) = taps_y.of(y);
            for (&j, &wt) in index.iter().zip(weight) {
                let j = taps_y.sources()[j as usize] as usize;
                for (a, &v) in acc.iter_mut().zip(&inter[j * ow * c..(j + 1) * ow * c]) {
                    *a += wt * v;
                }
            }
            for (d, t) in dst.chunks_exact_mut(c).zip(acc.chunks_exact(c)) {
                finish_texel(d, t, alpha_index(c), srgb, kernel != MipKernel::Box);
            }
        }
        out
    }

    #[test]
    fn blocks_give_the_same_samples_as_whole_rows() {
        // Wider than a block of columns and taller than a block of rows,
        // odd and even sides, so that taps cross the blocks' borders.
        // A narrow one takes more rows a block.
        let rows = BLOCK_TEXELS / BLOCK_COLUMNS;
        for (w, h) in [
            (2 * BLOCK_COLUMNS + 7, 2 * rows + 3),
            (4 * BLOCK_COLUMNS + 2, 2),
            (3, 2 * BLOCK_TEXELS + 5),
        ] {
            let img = Image::from_fn(w, h, 2, SampleFormat::U16, ColorSpace::Srgb, |x, y| {
                let v = ((x as u64 * 7919 + y as u64 * 104_729) % 1000) as f32 / 999.0;
                [v, 1.0 - v, 0.0, ((x + y) % 5) as f32 / 4.0]
            })
            .unwrap();
            let (ow, oh) = ((w / 2).max(1), (h / 2).max(1));
            for kernel in [MipKernel::Box, MipKernel::Kaiser, MipKernel::Lanczos] {
                let got = reduce(&img, ow, oh, kernel, [Wrap::Repeat; 2], false);
                let want = reduce_whole::<u16>(&img, ow, oh, kernel);
                assert_eq!(got.data(), &TexelData::U16(want), "{w}x{h} {kernel:?}");
            }
        }
    }
}
