//! Texel formats: how stored samples become premultiplied linear RGBA, and
//! the 16-bit linear copy ([`Linear16`]) that 8-bit colour textures are
//! filtered from.

use super::level::Level;
use super::tiles::TileCursor;
use crate::color::{premultiplied as assemble, srgb8_decode_table, ColorSpace};
use crate::image::{Image, SampleFormat, TexelData};
use crate::mipmap::MipPyramid;
use glam::Vec4;
use rayon::prelude::*;

/// A way of turning stored samples into premultiplied linear RGBA.
pub(super) trait Format: Copy {
    type S: Copy + Send + Sync + 'static;
    /// The 16-bit copy the AVX2 path samples: only [`Lin16`] has one.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    fn linear16(&self) -> Option<&Linear16> {
        None
    }
    /// The tile cursor the AVX2 path reads: only [`Tiles`] has one.
    #[cfg(target_arch = "x86_64")]
    fn tiles(&self) -> Option<&TileCursor> {
        None
    }
    /// Stored units per 1.0: `fetch` returns values times `SCALE`, filters
    /// work on them, and results are divided by it at the end (a power of
    /// two, so that this is exact).
    const SCALE: f32 = 1.0;
    /// Texel `texel` (`y * w + x`) of level `l`, premultiplied.
    fn fetch(self, l: &Level<'_, Self::S>, texel: usize) -> Vec4;
    /// The texels (xa, ya), (xb, ya), (xa, yb), (xb, yb) of level `l`, all
    /// inside it: a bilinear tap's four.
    #[inline(always)]
    fn fetch_quad(
        self,
        l: &Level<'_, Self::S>,
        xa: usize,
        xb: usize,
        ya: usize,
        yb: usize,
    ) -> [Vec4; 4] {
        let w = l.w as usize;
        let (ra, rb) = (ya * w, yb * w);
        [
            self.fetch(l, ra + xa),
            self.fetch(l, ra + xb),
            self.fetch(l, rb + xa),
            self.fetch(l, rb + xb),
        ]
    }
}

/// A format whose samples are an image's own
/// ([`Pyramid::new`](super::view::Pyramid::new) views the levels of a
/// [`MipPyramid`] through it).
pub(super) trait Stored: Format {
    fn slice(data: &TexelData) -> &[Self::S];
}

/// The 16-bit linear premultiplied RGBA copy of an 8-bit RGB or RGBA
/// pyramid ([`Linear16`]): what 8-bit colour textures are filtered from.
#[derive(Clone, Copy)]
pub(super) struct Lin16<'a>(pub(super) &'a Linear16);

/// A [`Lin16`] texel as premultiplied linear RGBA in units of 2^-15 (the
/// stored integers, see [`Linear16`]).
#[inline(always)]
fn unpack16(t: u64) -> Vec4 {
    // SSE2 (every x86-64 has it): widen the four 16-bit channels in place
    // and convert them together.
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of the x86-64 baseline.
        unsafe {
            let v = _mm_cvtsi64_si128(t as i64);
            Vec4::from(_mm_cvtepi32_ps(_mm_unpacklo_epi16(v, _mm_setzero_si128())))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let c = |k: u32| ((t >> k) as u32 & 0xffff) as i32 as f32;
        Vec4::new(c(0), c(16), c(32), c(48))
    }
}

impl Format for Lin16<'_> {
    type S = u64;
    const SCALE: f32 = Linear16::ONE as f32;
    fn linear16(&self) -> Option<&Linear16> {
        Some(self.0)
    }
    #[inline(always)]
    fn fetch(self, l: &Level<'_, u64>, texel: usize) -> Vec4 {
        // SAFETY: as for `decode_texel`: the level holds w * h texels and the
        // index was wrapped into it.
        debug_assert!(texel < l.data.len());
        unpack16(unsafe { *l.data.get_unchecked(texel) })
    }
}

#[inline(always)]
fn is_alpha<const C: usize>(k: usize) -> bool {
    (C == 2 && k == 1) || (C == 4 && k == 3)
}

/// Texel `texel` of an image of `C` samples a texel, each sample decoded by
/// `decode(k, sample)` (`k` its channel), as premultiplied RGBA.
#[inline(always)]
fn decode_texel<T: Copy, const C: usize>(
    data: &[T],
    texel: usize,
    decode: impl Fn(usize, T) -> f32,
) -> Vec4 {
    // SAFETY: `Pyramid::new` keeps only levels whose slice holds w * h * C
    // samples, and every index reaching here was wrapped into 0..w, 0..h.
    debug_assert!(texel * C + C <= data.len());
    let b = unsafe { data.get_unchecked(texel * C..texel * C + C) };
    let mut s = [0.0; 4];
    for k in 0..C {
        s[k] = decode(k, b[k]);
    }
    assemble::<C>(s)
}

/// 8-bit texels of `C` channels; colour samples go through the sRGB decode
/// table if `SRGB`, every other sample is v / 255.
#[derive(Clone, Copy)]
pub(super) struct U8<const C: usize, const SRGB: bool> {
    lut: &'static [f32; 256],
}

impl<const C: usize, const SRGB: bool> U8<C, SRGB> {
    pub(super) fn new() -> Self {
        U8 {
            lut: srgb8_decode_table(),
        }
    }
}

impl<const C: usize, const SRGB: bool> Stored for U8<C, SRGB> {
    fn slice(data: &TexelData) -> &[u8] {
        match data {
            TexelData::U8(d) => d,
            _ => &[],
        }
    }
}

impl<const C: usize, const SRGB: bool> Format for U8<C, SRGB> {
    type S = u8;
    #[inline(always)]
    fn fetch(self, l: &Level<'_, u8>, texel: usize) -> Vec4 {
        decode_texel::<u8, C>(l.data, texel, |k, b| {
            if SRGB && !is_alpha::<C>(k) {
                self.lut[b as usize]
            } else {
                b as f32 * (1.0 / 255.0)
            }
        })
    }
}

/// 16-bit and float samples: 16-bit ones normalised to [0, 1], floats as they are.
trait WideSample: Copy + Send + Sync + 'static {
    fn slice(data: &TexelData) -> &[Self];
    fn unit(self) -> f32;
}

impl WideSample for u16 {
    fn slice(data: &TexelData) -> &[u16] {
        match data {
            TexelData::U16(d) => d,
            _ => &[],
        }
    }
    #[inline(always)]
    fn unit(self) -> f32 {
        self as f32 * (1.0 / 65535.0)
    }
}

impl WideSample for f32 {
    fn slice(data: &TexelData) -> &[f32] {
        match data {
            TexelData::F32(d) => d,
            _ => &[],
        }
    }
    #[inline(always)]
    fn unit(self) -> f32 {
        self
    }
}

/// 16-bit or float texels of `C` channels, sRGB-decoded per sample if `SRGB`.
#[derive(Clone, Copy)]
pub(super) struct Wide<T, const C: usize, const SRGB: bool>(std::marker::PhantomData<T>);

impl<T, const C: usize, const SRGB: bool> Wide<T, C, SRGB> {
    pub(super) const NEW: Self = Wide(std::marker::PhantomData);
}

impl<T: WideSample, const C: usize, const SRGB: bool> Stored for Wide<T, C, SRGB> {
    fn slice(data: &TexelData) -> &[T] {
        T::slice(data)
    }
}

impl<T: WideSample, const C: usize, const SRGB: bool> Format for Wide<T, C, SRGB> {
    type S = T;
    #[inline(always)]
    fn fetch(self, l: &Level<'_, T>, texel: usize) -> Vec4 {
        decode_texel::<T, C>(l.data, texel, |k, b| {
            let f = b.unit();
            if SRGB && !is_alpha::<C>(k) {
                crate::color::srgb_to_linear(f)
            } else {
                f
            }
        })
    }
}

/// Texels read through a [`TileCursor`].
#[derive(Clone, Copy)]
pub(super) struct Tiles<'a>(pub(super) &'a TileCursor);

impl Format for Tiles<'_> {
    /// The levels hold no samples (see [`Level::data`]).
    type S = f32;
    #[cfg(target_arch = "x86_64")]
    fn tiles(&self) -> Option<&TileCursor> {
        Some(self.0)
    }
    #[inline(always)]
    fn fetch(self, l: &Level<'_, f32>, texel: usize) -> Vec4 {
        let w = l.w as usize;
        let (x, y) = if l.mask_w >= 0 {
            (texel & l.mask_w as usize, texel >> w.trailing_zeros())
        } else {
            (texel % w, texel / w)
        };
        self.0.texel(l.d, x, y)
    }

    #[inline(always)]
    fn fetch_quad(
        self,
        l: &Level<'_, f32>,
        xa: usize,
        xb: usize,
        ya: usize,
        yb: usize,
    ) -> [Vec4; 4] {
        self.0.quad(l.d, xa, xb, ya, yb)
    }
}

// ---------------------------------------------------------------------------
// The 16-bit linear copy

/// The sampler's copy of an 8-bit RGB or RGBA pyramid: every texel as
/// premultiplied linear RGBA, each channel `round(32768 c)` (see
/// [`Linear16::ONE`]) in 16 bits of one `u64` (red in the low 16 bits, alpha
/// in the high 16), all levels in one array.
///
/// Decoding the 8-bit sRGB codes once, here, instead of at every texel fetch
/// makes a bilinear tap four loads (one per corner) instead of sixteen table
/// lookups, and lets the AVX2 path load both texels of a row at once. The
/// unit is a power of two, so the filters can work on the stored integers
/// and scale only their result, exactly as if each texel had been scaled.
/// The rounding is at most 2^-16 per channel, far below half a step of the
/// 8-bit output (every 8-bit code survives the round trip exactly: tested).
#[derive(Debug)]
pub struct Linear16 {
    texels: Vec<u64>,
    /// (offset into `texels`, width, height) per level.
    levels: Vec<(usize, u32, u32)>,
}

impl Linear16 {
    /// The stored value of 1.0 (2^15, so that 1.0 fits in 16 bits and
    /// scaling by it is exact).
    pub const ONE: u32 = 1 << 15;

    /// The copy of `levels` (8-bit, 3 or 4 channels, like level 0), or None
    /// when they are not that, or hold more than 2^31 texels in all.
    fn new(levels: &[Image]) -> Option<Linear16> {
        let base = levels.first()?;
        let c = base.channels() as usize;
        if base.format() != SampleFormat::U8 || !(c == 3 || c == 4) {
            return None;
        }
        let srgb = base.color_space() == ColorSpace::Srgb;
        let lut = srgb8_decode_table();
        let mut offsets = Vec::with_capacity(levels.len());
        let mut total = 0usize;
        for l in levels {
            let texels = l.width() as usize * l.height() as usize;
            let ok = l.channels() == base.channels()
                && l.color_space() == base.color_space()
                && matches!(l.data(), TexelData::U8(d) if d.len() == texels * c);
            if !ok {
                return None;
            }
            offsets.push((total, l.width(), l.height()));
            total = total.checked_add(texels)?;
        }
        if total > i32::MAX as usize {
            return None;
        }
        // round(ONE c) of each code's linear value, computed in f64 from the
        // decode table (the values the 8-bit path filters).
        let colour: [f64; 256] = std::array::from_fn(|v| {
            if srgb {
                lut[v] as f64
            } else {
                v as f64 / 255.0
            }
        });
        let q = |x: f64| (x * Linear16::ONE as f64).round() as u64;
        let colour16: [u64; 256] = std::array::from_fn(|v| q(colour[v]));
        let mut texels = vec![0u64; total];
        for (l, &(at, w, h)) in levels.iter().zip(&offsets) {
            let TexelData::U8(d) = l.data() else {
                return None;
            };
            let out = &mut texels[at..at + w as usize * h as usize];
            let rows = out
                .par_chunks_mut(w as usize)
                .zip(d.par_chunks(w as usize * c));
            rows.for_each(|(o, src)| {
                for (t, b) in o.iter_mut().zip(src.chunks_exact(c)) {
                    *t = if c == 3 {
                        colour16[b[0] as usize]
                            | colour16[b[1] as usize] << 16
                            | colour16[b[2] as usize] << 32
                            | (Linear16::ONE as u64) << 48
                    } else {
                        let a = b[3] as f64 / 255.0;
                        q(colour[b[0] as usize] * a)
                            | q(colour[b[1] as usize] * a) << 16
                            | q(colour[b[2] as usize] * a) << 32
                            | q(a) << 48
                    };
                }
            });
        }
        Some(Linear16 {
            texels,
            levels: offsets,
        })
    }

    /// All texels, level after level.
    pub fn texels(&self) -> &[u64] {
        &self.texels
    }

    /// (offset into [`Linear16::texels`], width, height) of each level.
    pub fn levels(&self) -> &[(usize, u32, u32)] {
        &self.levels
    }

    /// Level `d`'s texels, row after row.
    pub fn level(&self, d: usize) -> &[u64] {
        let (at, w, h) = self.levels[d];
        &self.texels[at..at + w as usize * h as usize]
    }

    /// Bytes of storage.
    pub fn byte_size(&self) -> usize {
        self.texels.len() * 8
    }
}

impl MipPyramid {
    /// The sampler's 16-bit linear copy of an 8-bit RGB or RGBA pyramid
    /// (see [`Linear16`]), made on the first call; None for other formats.
    pub fn linear16(&self) -> Option<&Linear16> {
        self.derived(Linear16::new)
    }

    /// Makes whatever the sampler derives from the levels now (the
    /// [`Linear16`] copy), so that the first lookups do not pay for it.
    pub fn prepare_sampling(&self) {
        let _ = self.linear16();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::{linear_to_srgb8, unorm8};
    use crate::mipmap::MipOptions;
    use crate::sampling::{Filter, Sampler, TexCoord2D};

    /// The sRGB curve of SCENES.md in f64, independent of the decode table.
    fn srgb_to_linear_f64(code: u8) -> f64 {
        let c = code as f64 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    }

    fn unpack(t: u64) -> [u64; 4] {
        [t & 0xffff, t >> 16 & 0xffff, t >> 32 & 0xffff, t >> 48]
    }

    #[test]
    fn texels_are_premultiplied_linear_in_units_of_2_to_the_minus_15() {
        // Two RGBA texels: (128, 64, 255, 128) and (10, 200, 0, 255).
        let bytes = vec![128, 64, 255, 128, 10, 200, 0, 255];
        let img = Image::new(2, 1, 4, ColorSpace::Srgb, TexelData::U8(bytes)).unwrap();
        let p = MipPyramid::build(img, &MipOptions::default()).unwrap();
        let l = p.linear16().expect("8-bit RGBA has a copy");
        assert_eq!(l.levels(), &[(0, 2, 1), (2, 1, 1)]);
        let q = |x: f64| (x * 32768.0).round() as u64;
        let a = 128.0 / 255.0;
        assert_eq!(
            unpack(l.level(0)[0]),
            [
                q(srgb_to_linear_f64(128) * a),
                q(srgb_to_linear_f64(64) * a),
                q(a), // code 255 is exactly 1
                q(a)
            ]
        );
        assert_eq!(
            unpack(l.level(0)[1]),
            [
                q(srgb_to_linear_f64(10)),
                q(srgb_to_linear_f64(200)),
                0,
                32768
            ]
        );
        // Level 1 is the copy of the stored 8-bit level 1.
        let TexelData::U8(d) = p.levels()[1].data() else {
            panic!("8-bit level")
        };
        let a1 = d[3] as f64 / 255.0;
        assert_eq!(unpack(l.level(1)[0])[3], q(a1));
        assert_eq!(unpack(l.level(1)[0])[0], q(srgb_to_linear_f64(d[0]) * a1));
    }

    #[test]
    fn every_8_bit_code_survives_the_copy_exactly() {
        // 256 texels, one per code, in sRGB and in linear, RGB and opaque RGBA.
        for cs in [ColorSpace::Srgb, ColorSpace::Linear] {
            for c in [3u8, 4] {
                let bytes: Vec<u8> = (0..=255u8)
                    .flat_map(|v| {
                        let mut t = vec![v, 255 - v, v / 2];
                        if c == 4 {
                            t.push(255);
                        }
                        t
                    })
                    .collect();
                let img = Image::new(256, 1, c, cs, TexelData::U8(bytes)).unwrap();
                let p = MipPyramid::single(img);
                let s = Sampler::new(Filter::Nearest);
                for v in 0..=255u8 {
                    let got = s.sample(&p, TexCoord2D::point((v as f32 + 0.5) / 256.0, 0.5));
                    let encode = |x: f32| match cs {
                        ColorSpace::Srgb => linear_to_srgb8(x),
                        ColorSpace::Linear => unorm8(x),
                    };
                    assert_eq!(
                        [encode(got.x), encode(got.y), encode(got.z)],
                        [v, 255 - v, v / 2],
                        "{cs:?} {c} channels, code {v}"
                    );
                    assert_eq!(got.w, 1.0);
                }
            }
        }
    }

    #[test]
    fn only_8_bit_colour_pyramids_have_a_copy() {
        let grey = Image::new(2, 2, 1, ColorSpace::Srgb, TexelData::U8(vec![0; 4])).unwrap();
        assert!(MipPyramid::single(grey).linear16().is_none());
        let wide = Image::new(1, 1, 3, ColorSpace::Linear, TexelData::U16(vec![0; 3])).unwrap();
        assert!(MipPyramid::single(wide).linear16().is_none());
        let rgb = Image::new(4, 2, 3, ColorSpace::Srgb, TexelData::U8(vec![7; 24])).unwrap();
        let p = MipPyramid::build(rgb, &MipOptions::default()).unwrap();
        let l = p.linear16().unwrap();
        assert_eq!(l.levels(), &[(0, 4, 2), (8, 2, 1), (10, 1, 1)]);
        assert_eq!(l.texels().len(), 11);
        assert_eq!(l.byte_size(), 88);
        // Clones share the copy; equality ignores it.
        let c = p.clone();
        assert!(std::ptr::eq(c.linear16().unwrap(), l));
        assert_eq!(c, p);
    }
}
