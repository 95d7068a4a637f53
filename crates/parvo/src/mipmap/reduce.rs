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

/// The general path: decode each row to linear premultiplied float, filter
/// horizontally into a buffer of `h x ow` texels, then vertically, divide by
/// alpha and encode.
fn reduce_generic<S: Sample>(
    src: &Image,
    ow: u32,
    oh: u32,
    kernel: MipKernel,
    wrap: [Wrap; 2],
) -> TexelData {
    let (w, h) = (src.width() as usize, src.height() as usize);
    let c = src.channels() as usize;
    let alpha = alpha_index(c);
    let srgb = src.color_space() == ColorSpace::Srgb;
    let sinc = kernel != MipKernel::Box;
    let taps_x = Taps::new(kernel, w as u32, ow, wrap[0]);
    let taps_y = Taps::new(kernel, h as u32, oh, wrap[1]);
    let (ow, oh) = (ow as usize, oh as usize);
    let data = S::slice(src.data());

    // Horizontal pass.
    let mut inter = vec![0.0f32; h * ow * c];
    inter.par_chunks_mut(ow * c).enumerate().for_each_init(
        || vec![0.0f32; w * c],
        |row, (y, out)| {
            let texels = &data[y * w * c..(y + 1) * w * c];
            match (c, srgb) {
                (1, false) => decode_row::<S, 1, false>(texels, row),
                (1, true) => decode_row::<S, 1, true>(texels, row),
                (2, false) => decode_row::<S, 2, false>(texels, row),
                (2, true) => decode_row::<S, 2, true>(texels, row),
                (3, false) => decode_row::<S, 3, false>(texels, row),
                (3, true) => decode_row::<S, 3, true>(texels, row),
                (_, false) => decode_row::<S, 4, false>(texels, row),
                (_, true) => decode_row::<S, 4, true>(texels, row),
            }
            match c {
                1 => filter_row::<1>(&taps_x, row, out),
                2 => filter_row::<2>(&taps_x, row, out),
                3 => filter_row::<3>(&taps_x, row, out),
                _ => filter_row::<4>(&taps_x, row, out),
            }
        },
    );

    // Vertical pass, un-premultiply, encode.
    let mut out = vec![S::encode(0.0, false); oh * ow * c];
    out.par_chunks_mut(ow * c).enumerate().for_each_init(
        || vec![0.0f32; ow * c],
        |acc, (y, dst)| {
            acc.fill(0.0);
            let (index, weight) = taps_y.of(y);
            for (&j, &wt) in index.iter().zip(weight) {
                let row = &inter[j as usize * ow * c..(j as usize + 1) * ow * c];
                for (a, &v) in acc.iter_mut().zip(row) {
                    *a += wt * v;
                }
            }
            for (d, t) in dst.chunks_exact_mut(c).zip(acc.chunks_exact(c)) {
                finish_texel(d, t, alpha, srgb, sinc);
            }
        },
    );
    S::wrap(out)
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

/// One row of the horizontal pass, `C` channels a texel (a constant, so the
/// channel loop unrolls).
fn filter_row<const C: usize>(taps: &Taps, row: &[f32], out: &mut [f32]) {
    for (x, o) in out.chunks_exact_mut(C).enumerate() {
        let (index, weight) = taps.of(x);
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
