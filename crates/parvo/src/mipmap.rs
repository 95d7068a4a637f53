//! Mip pyramids: built once, in linear space, down to 1x1.
//!
//! Lecture: C_mip^0[i,j] = C[i,j];
//! C_mip^d[i,j] = 1/4 (C^{d-1}[2i,2j] + C^{d-1}[2i+1,2j] + C^{d-1}[2i,2j+1] + C^{d-1}[2i+1,2j+1]).
//!
//! # Rules
//!
//! - **Level sizes** (as OpenGL): level `d` is `max(1, floor(w / 2^d)) x
//!   max(1, floor(h / 2^d))`, down to 1x1. A side that has reached 1 stays 1
//!   (1x37 -> 1x18 -> 1x9 -> 1x4 -> 1x2 -> 1x1).
//! - **Linear space**: each level is made from the one above, decoded to
//!   linear (sRGB codes through [`srgb8_decode_table`]), filtered, and stored
//!   again in the sample format, channels and colour space of level 0 (8 bit
//!   with the exact round-to-nearest [`linear_to_srgb8`] or [`unorm8`],
//!   16 bit rounded to nearest, float as is).
//! - **Alpha**: colour is filtered premultiplied by alpha and divided by the
//!   filtered alpha before it is stored (alpha 0 gives colour 0), so
//!   transparent texels do not darken or tint their neighbours.
//! - **Box kernel** ([`MipKernel::Box`]), separable in x and y. An even side
//!   uses the lecture's weights (1/2, 1/2) per axis, so an even level is
//!   exactly 1/4 (a + b + c + d). An odd side n = 2m + 1 gives m texels,
//!   output i reading input texels 2i, 2i+1, 2i+2 with weights
//!   ((m - i), m, (i + 1)) / (2m + 1): the polyphase box, which uses every
//!   input texel with total weight m / (2m + 1) and so keeps the mean
//!   exactly. A side of 1 is copied. The box never reads beyond the border,
//!   so `wrap` does not affect it.
//! - **Windowed sinc** ([`MipKernel::Kaiser`], [`MipKernel::Lanczos`]):
//!   output texel i has its centre at input position
//!   (i + 1/2) n_in / n_out − 1/2 (exactly 2i + 1/2 for even sides), and the
//!   kernel is stretched by
//!   the reduction factor s = n_in / n_out. Lanczos-3: sinc(x) sinc(x/3),
//!   |x| < 3. Kaiser: sinc(x) I0(alpha sqrt(1 - (x/3)^2)) / I0(alpha), |x| < 3,
//!   with alpha = 4 (the parameters of NVIDIA Texture Tools). Weights are
//!   normalised to sum 1; taps beyond the border follow `options.wrap`
//!   (clamp-to-border is treated as clamp-to-edge: the border colour is the
//!   sampler's, not the image's). These kernels may overshoot: results are
//!   clamped to the storage range (integer formats to [0, 1], float colour
//!   to >= 0, alpha to [0, 1]). The box is a convex combination and is
//!   never clamped, so float data passes through exactly.
//! - **Alpha coverage** (`options.alpha_coverage = Some(t)`): after each level
//!   is built, its alpha is multiplied by the factor s (then clamped and
//!   stored) for which the fraction of texels with `alpha >= t` is closest to
//!   level 0's; s is found by bisection, as in NVIDIA Texture Tools (I.
//!   Castaño, "Computing alpha mipmaps", 2010). The next level is made from
//!   the scaled one.
//! - **Determinism**: rows are filtered in parallel with rayon, but each
//!   texel is computed by the same operations in the same order whatever the
//!   thread count, so the bytes never depend on it.

use crate::color::{
    linear_to_srgb, linear_to_srgb8, srgb8_decode_table, srgb_to_linear, unorm8, ColorSpace,
};
use crate::error::{Error, Result};
use crate::image::{Image, SampleFormat, TexelData};
use crate::sampler::Wrap;
use rayon::prelude::*;
use std::sync::{Arc, OnceLock};

/// The reduction kernel used to build each level from the one above.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MipKernel {
    /// The lecture's 2x2 box (3-tap box on odd sizes).
    #[default]
    Box,
    /// A Kaiser-windowed sinc: sharper than the box.
    Kaiser,
    /// Lanczos-3: sharper still, may ring.
    Lanczos,
}

/// How a pyramid is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MipOptions {
    /// Reduction kernel.
    pub kernel: MipKernel,
    /// Wrap modes (u, v) used for kernel taps beyond the border.
    pub wrap: [Wrap; 2],
    /// If set, each level's alpha is rescaled so that the fraction of texels
    /// passing `alpha >= threshold` matches level 0 (cut-outs stay solid).
    pub alpha_coverage: Option<f32>,
}

impl Default for MipOptions {
    fn default() -> Self {
        MipOptions {
            kernel: MipKernel::Box,
            wrap: [Wrap::Repeat; 2],
            alpha_coverage: None,
        }
    }
}

/// An image and its chain of reduced levels, level 0 first, down to 1x1.
/// Every level has the sample format, channels and colour space of level 0.
///
/// 8-bit RGB and RGBA pyramids also carry, made on first use (or by
/// [`MipPyramid::prepare_sampling`]), the sampler's copy of their levels:
/// premultiplied linear RGBA in 16 bits per channel ([`Linear16`]).
#[derive(Clone)]
pub struct MipPyramid {
    levels: Vec<Image>,
    linear16: OnceLock<Option<Arc<Linear16>>>,
}

impl PartialEq for MipPyramid {
    /// Pyramids are equal when their levels are (the sampling copy follows from them).
    fn eq(&self, other: &MipPyramid) -> bool {
        self.levels == other.levels
    }
}

impl std::fmt::Debug for MipPyramid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MipPyramid")
            .field("levels", &self.levels)
            .finish_non_exhaustive()
    }
}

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
    /// A pyramid with only level 0 (for `nearest` and `bilinear`).
    pub fn single(base: Image) -> MipPyramid {
        MipPyramid::with_levels(vec![base])
    }

    fn with_levels(levels: Vec<Image>) -> MipPyramid {
        MipPyramid {
            levels,
            linear16: OnceLock::new(),
        }
    }

    /// The sampler's 16-bit linear copy of an 8-bit RGB or RGBA pyramid
    /// (see [`Linear16`]), made on the first call; None for other formats.
    pub fn linear16(&self) -> Option<&Linear16> {
        self.linear16
            .get_or_init(|| Linear16::new(&self.levels).map(Arc::new))
            .as_deref()
    }

    /// Makes whatever the sampler derives from the levels now (the
    /// [`Linear16`] copy), so that the first lookups do not pay for it.
    pub fn prepare_sampling(&self) {
        let _ = self.linear16();
    }

    /// A pyramid from levels made elsewhere. Level `d` must be
    /// `max(1, floor(w / 2^d)) x max(1, floor(h / 2^d))`.
    pub fn from_levels(levels: Vec<Image>) -> Result<MipPyramid> {
        if levels.is_empty() {
            return Err(crate::Error::Parameter(
                "a pyramid needs at least one level".into(),
            ));
        }
        Ok(MipPyramid::with_levels(levels))
    }

    /// Builds the full chain from `base`, following the rules of the module
    /// documentation. Fails only on an invalid `alpha_coverage` threshold
    /// (it must be in (0, 1]).
    pub fn build(base: Image, options: &MipOptions) -> Result<MipPyramid> {
        build_with(base, options, true)
    }

    /// The level sizes of a `width x height` image, level 0 first, down to 1x1.
    pub fn level_sizes(width: u32, height: u32) -> Vec<(u32, u32)> {
        let (mut w, mut h) = (width.max(1), height.max(1));
        let mut sizes = vec![(w, h)];
        while w > 1 || h > 1 {
            w = (w / 2).max(1);
            h = (h / 2).max(1);
            sizes.push((w, h));
        }
        sizes
    }

    /// Bytes of texel storage of a full pyramid of `width x height` texels
    /// of `channels` samples in `format`, computed from the level sizes.
    pub fn byte_size_for(width: u32, height: u32, channels: u8, format: SampleFormat) -> u64 {
        MipPyramid::level_sizes(width, height)
            .iter()
            .map(|&(w, h)| w as u64 * h as u64 * channels as u64 * format.bytes() as u64)
            .sum()
    }

    /// All levels, level 0 first.
    pub fn levels(&self) -> &[Image] {
        &self.levels
    }

    /// Level 0.
    pub fn base(&self) -> &Image {
        &self.levels[0]
    }

    /// Number of levels.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Bytes of texel storage, all levels.
    pub fn byte_size(&self) -> usize {
        self.levels.iter().map(Image::byte_size).sum()
    }
}

/// [`MipPyramid::build`], with the 8-bit sRGB fast path optional (tests check
/// that it gives the same bytes as the general path).
fn build_with(base: Image, options: &MipOptions, allow_fast: bool) -> Result<MipPyramid> {
    if let Some(t) = options.alpha_coverage {
        if !(t > 0.0 && t <= 1.0) {
            return Err(Error::Parameter(format!(
                "alpha coverage threshold {t}: expected a value in (0, 1]"
            )));
        }
    }
    let sizes = MipPyramid::level_sizes(base.width(), base.height());
    let coverage = match options.alpha_coverage {
        Some(t) if base.has_alpha() => Some((t, alpha_coverage(&base, t, 1.0))),
        _ => None,
    };
    let mut levels = Vec::with_capacity(sizes.len());
    levels.push(base);
    for &(w, h) in &sizes[1..] {
        let prev = levels.last().expect("level 0 is present");
        let mut next = reduce(prev, w, h, options, allow_fast);
        if let Some((t, target)) = coverage {
            scale_alpha_to_coverage(&mut next, t, target);
        }
        levels.push(next);
    }
    Ok(MipPyramid::with_levels(levels))
}

// ---------------------------------------------------------------------------
// Samples: decode to linear, encode back
// ---------------------------------------------------------------------------

/// The 65536 linear values of the 16-bit sRGB codes, computed in f64.
fn srgb16_decode_table() -> &'static [f32] {
    static TABLE: OnceLock<Vec<f32>> = OnceLock::new();
    TABLE.get_or_init(|| {
        (0..=u16::MAX)
            .map(|i| {
                let c = i as f64 / 65535.0;
                (if c <= 0.04045 {
                    c / 12.92
                } else {
                    ((c + 0.055) / 1.055).powf(2.4)
                }) as f32
            })
            .collect()
    })
}

/// `1/255 * a` for each 8-bit alpha code, as `a as f32 / 255.0`.
fn alpha8_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut t = [0.0f32; 256];
        for (i, v) in t.iter_mut().enumerate() {
            *v = i as f32 / 255.0;
        }
        t
    })
}

#[inline]
fn unorm16(c: f32) -> u16 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (65535.0 * c + 0.5) as u16
}

/// A storage sample type: decoding to linear and encoding back.
trait Sample: Copy + Send + Sync {
    /// Linear value; `srgb` = this is a colour sample of an sRGB image.
    fn decode(self, srgb: bool) -> f32;
    /// Back to storage; integer formats clamp to [0, 1].
    fn encode(v: f32, srgb: bool) -> Self;
    /// The stored value normalised to [0, 1] (integers) or as is (float).
    fn unorm(self) -> f32;
    /// The data of an image of this type.
    fn slice(data: &TexelData) -> &[Self];
    /// Wraps samples as texel data.
    fn wrap(v: Vec<Self>) -> TexelData;
}

impl Sample for u8 {
    #[inline]
    fn decode(self, srgb: bool) -> f32 {
        if srgb {
            srgb8_decode_table()[self as usize]
        } else {
            alpha8_table()[self as usize]
        }
    }
    #[inline]
    fn encode(v: f32, srgb: bool) -> Self {
        if srgb {
            linear_to_srgb8(v)
        } else {
            unorm8(v)
        }
    }
    #[inline]
    fn unorm(self) -> f32 {
        self as f32 / 255.0
    }
    fn slice(data: &TexelData) -> &[Self] {
        match data {
            TexelData::U8(d) => d,
            _ => &[],
        }
    }
    fn wrap(v: Vec<Self>) -> TexelData {
        TexelData::U8(v)
    }
}

impl Sample for u16 {
    #[inline]
    fn decode(self, srgb: bool) -> f32 {
        if srgb {
            srgb16_decode_table()[self as usize]
        } else {
            self as f32 / 65535.0
        }
    }
    #[inline]
    fn encode(v: f32, srgb: bool) -> Self {
        if srgb {
            unorm16(linear_to_srgb(v))
        } else {
            unorm16(v)
        }
    }
    #[inline]
    fn unorm(self) -> f32 {
        self as f32 / 65535.0
    }
    fn slice(data: &TexelData) -> &[Self] {
        match data {
            TexelData::U16(d) => d,
            _ => &[],
        }
    }
    fn wrap(v: Vec<Self>) -> TexelData {
        TexelData::U16(v)
    }
}

impl Sample for f32 {
    #[inline]
    fn decode(self, srgb: bool) -> f32 {
        if srgb {
            srgb_to_linear(self)
        } else {
            self
        }
    }
    #[inline]
    fn encode(v: f32, srgb: bool) -> Self {
        if srgb {
            linear_to_srgb(v)
        } else {
            v
        }
    }
    #[inline]
    fn unorm(self) -> f32 {
        self
    }
    fn slice(data: &TexelData) -> &[Self] {
        match data {
            TexelData::F32(d) => d,
            _ => &[],
        }
    }
    fn wrap(v: Vec<Self>) -> TexelData {
        TexelData::F32(v)
    }
}

/// The index of the alpha sample within a texel, if any.
fn alpha_index(channels: usize) -> Option<usize> {
    match channels {
        2 => Some(1),
        4 => Some(3),
        _ => None,
    }
}

// ---------------------------------------------------------------------------
// Filter taps along one axis
// ---------------------------------------------------------------------------

/// For each output texel, `n` (input index, weight) pairs, flattened.
struct Taps {
    n: usize,
    index: Vec<u32>,
    weight: Vec<f32>,
}

impl Taps {
    fn new(kernel: MipKernel, n_in: u32, n_out: u32, wrap: Wrap) -> Taps {
        if n_in == 1 || n_in == n_out {
            return Taps {
                n: 1,
                index: (0..n_out).collect(),
                weight: vec![1.0; n_out as usize],
            };
        }
        match kernel {
            MipKernel::Box => Taps::box_filter(n_in, n_out),
            MipKernel::Kaiser => Taps::windowed_sinc(n_in, n_out, wrap, kaiser),
            MipKernel::Lanczos => Taps::windowed_sinc(n_in, n_out, wrap, lanczos3),
        }
    }

    /// Even: (2i, 2i+1) with 1/2 each. Odd 2m+1: (2i, 2i+1, 2i+2) with
    /// ((m - i), m, (i + 1)) / (2m + 1).
    fn box_filter(n_in: u32, n_out: u32) -> Taps {
        if n_in.is_multiple_of(2) {
            debug_assert_eq!(n_out, n_in / 2);
            return Taps {
                n: 2,
                index: (0..n_in).collect(),
                weight: vec![0.5; n_in as usize],
            };
        }
        let m = n_in / 2;
        debug_assert_eq!(n_out, m);
        let d = (2 * m + 1) as f32;
        let mut index = Vec::with_capacity(3 * m as usize);
        let mut weight = Vec::with_capacity(3 * m as usize);
        for i in 0..m {
            index.extend_from_slice(&[2 * i, 2 * i + 1, 2 * i + 2]);
            weight.extend_from_slice(&[(m - i) as f32 / d, m as f32 / d, (i + 1) as f32 / d]);
        }
        Taps {
            n: 3,
            index,
            weight,
        }
    }

    fn windowed_sinc(n_in: u32, n_out: u32, wrap: Wrap, k: fn(f64) -> f64) -> Taps {
        let s = n_in as f64 / n_out as f64;
        let support = SINC_RADIUS * s;
        let lists: Vec<Vec<(u32, f64)>> = (0..n_out)
            .map(|i| {
                let centre = (i as f64 + 0.5) * s - 0.5;
                let lo = (centre - support).floor() as i64;
                let hi = (centre + support).ceil() as i64;
                let mut taps: Vec<(u32, f64)> = (lo..=hi)
                    .map(|j| (wrap_index(j, n_in, wrap), k((j as f64 - centre) / s)))
                    .filter(|&(_, w)| w != 0.0)
                    .collect();
                let sum: f64 = taps.iter().map(|t| t.1).sum();
                for t in &mut taps {
                    t.1 /= sum;
                }
                taps
            })
            .collect();
        let n = lists.iter().map(Vec::len).max().unwrap_or(1);
        let mut index = Vec::with_capacity(n * n_out as usize);
        let mut weight = Vec::with_capacity(n * n_out as usize);
        for list in &lists {
            for t in 0..n {
                let (j, w) = list.get(t).copied().unwrap_or((list[0].0, 0.0));
                index.push(j);
                weight.push(w as f32);
            }
        }
        Taps { n, index, weight }
    }

    #[inline]
    fn of(&self, i: usize) -> (&[u32], &[f32]) {
        let r = i * self.n..(i + 1) * self.n;
        (&self.index[r.clone()], &self.weight[r])
    }
}

/// Half-width of the windowed sincs, in output texels.
const SINC_RADIUS: f64 = 3.0;
/// Kaiser window parameter (NVIDIA Texture Tools' default).
const KAISER_ALPHA: f64 = 4.0;

fn sinc(x: f64) -> f64 {
    if x.abs() < 1e-9 {
        1.0
    } else {
        let px = std::f64::consts::PI * x;
        px.sin() / px
    }
}

fn lanczos3(x: f64) -> f64 {
    if x.abs() >= SINC_RADIUS {
        0.0
    } else {
        sinc(x) * sinc(x / SINC_RADIUS)
    }
}

/// Modified Bessel function of the first kind, order 0 (power series).
fn bessel_i0(x: f64) -> f64 {
    let (mut sum, mut term) = (1.0, 1.0);
    let q = x * x / 4.0;
    for k in 1..64 {
        term *= q / (k * k) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

fn kaiser(x: f64) -> f64 {
    let t = x / SINC_RADIUS;
    if t.abs() >= 1.0 {
        0.0
    } else {
        sinc(x) * bessel_i0(KAISER_ALPHA * (1.0 - t * t).sqrt()) / bessel_i0(KAISER_ALPHA)
    }
}

/// An index beyond [0, n) mapped back by the wrap mode (clamp-to-border as
/// clamp-to-edge).
fn wrap_index(j: i64, n: u32, wrap: Wrap) -> u32 {
    let n = n as i64;
    (match wrap {
        Wrap::Repeat => j.rem_euclid(n),
        Wrap::MirroredRepeat => {
            let k = j.rem_euclid(2 * n);
            if k < n {
                k
            } else {
                2 * n - 1 - k
            }
        }
        Wrap::ClampToEdge | Wrap::ClampToBorder => j.clamp(0, n - 1),
    }) as u32
}

// ---------------------------------------------------------------------------
// One level from the one above
// ---------------------------------------------------------------------------

fn reduce(src: &Image, ow: u32, oh: u32, options: &MipOptions, allow_fast: bool) -> Image {
    let (w, h, c) = (src.width(), src.height(), src.channels());
    let fast = allow_fast
        && options.kernel == MipKernel::Box
        && src.color_space() == ColorSpace::Srgb
        && (c == 3 || c == 4)
        && w % 2 == 0
        && h % 2 == 0;
    let data = match src.data() {
        TexelData::U8(d) if fast => TexelData::U8(reduce_srgb8_box2x2(d, w, c, ow, oh)),
        TexelData::U8(_) => reduce_generic::<u8>(src, ow, oh, options),
        TexelData::U16(_) => reduce_generic::<u16>(src, ow, oh, options),
        TexelData::F32(_) => reduce_generic::<f32>(src, ow, oh, options),
    };
    Image::new(ow, oh, c, src.color_space(), data).expect("level sizes are consistent")
}

/// The general path: decode each row to linear premultiplied float, filter
/// horizontally into a buffer of `h x ow` texels, then vertically, divide by
/// alpha and encode.
fn reduce_generic<S: Sample>(src: &Image, ow: u32, oh: u32, options: &MipOptions) -> TexelData {
    let (w, h) = (src.width() as usize, src.height() as usize);
    let c = src.channels() as usize;
    let alpha = alpha_index(c);
    let srgb = src.color_space() == ColorSpace::Srgb;
    let sinc = options.kernel != MipKernel::Box;
    let taps_x = Taps::new(options.kernel, w as u32, ow, options.wrap[0]);
    let taps_y = Taps::new(options.kernel, h as u32, oh, options.wrap[1]);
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

// ---------------------------------------------------------------------------
// Alpha coverage
// ---------------------------------------------------------------------------

/// The fraction of texels of `img` whose alpha, scaled by `scale` and stored
/// again, is at least `t`.
fn alpha_coverage(img: &Image, t: f32, scale: f32) -> f64 {
    let Some(ka) = alpha_index(img.channels() as usize) else {
        return 1.0;
    };
    let c = img.channels() as usize;
    let n = (img.width() as usize * img.height() as usize) as f64;
    let count = match img.data() {
        TexelData::U8(d) => count_histogram(&histogram(d, c, ka, 256), t, scale, 255.0),
        TexelData::U16(d) => count_histogram(&histogram(d, c, ka, 65536), t, scale, 65535.0),
        TexelData::F32(d) => d
            .iter()
            .skip(ka)
            .step_by(c)
            .filter(|&&a| scale_f32(a, scale) >= t)
            .count(),
    };
    count as f64 / n
}

fn histogram<S: Sample + Into<u32>>(d: &[S], c: usize, ka: usize, bins: usize) -> Vec<usize> {
    let mut hist = vec![0usize; bins];
    for &a in d.iter().skip(ka).step_by(c) {
        hist[a.into() as usize] += 1;
    }
    hist
}

/// An integer alpha code scaled and requantised, back as a normalised value.
#[inline]
fn scale_code(code: usize, scale: f32, max: f32) -> f32 {
    let v = (code as f32 / max * scale).clamp(0.0, 1.0);
    (max * v + 0.5).floor() / max
}

#[inline]
fn scale_f32(a: f32, scale: f32) -> f32 {
    (a * scale).clamp(0.0, 1.0)
}

fn count_histogram(hist: &[usize], t: f32, scale: f32, max: f32) -> usize {
    hist.iter()
        .enumerate()
        .filter(|&(code, &n)| n > 0 && scale_code(code, scale, max) >= t)
        .map(|(_, &n)| n)
        .sum()
}

/// Bisection on the alpha scale so the level's coverage matches `target`.
fn scale_alpha_to_coverage(img: &mut Image, t: f32, target: f64) {
    let Some(ka) = alpha_index(img.channels() as usize) else {
        return;
    };
    let c = img.channels() as usize;
    let min_positive = match img.data() {
        TexelData::U8(d) => d
            .iter()
            .skip(ka)
            .step_by(c)
            .filter(|&&a| a > 0)
            .min()
            .map(|&a| a.unorm()),
        TexelData::U16(d) => d
            .iter()
            .skip(ka)
            .step_by(c)
            .filter(|&&a| a > 0)
            .min()
            .map(|&a| a.unorm()),
        TexelData::F32(d) => d
            .iter()
            .skip(ka)
            .step_by(c)
            .copied()
            .filter(|&a| a > 0.0)
            .min_by(f32::total_cmp),
    };
    let Some(min_positive) = min_positive else {
        return; // Fully transparent: no scale changes anything.
    };
    // At `hi`, every texel with a non-zero alpha passes.
    let (mut lo, mut hi) = (0.0f32, (t / min_positive * 1.01).max(1.0));
    let (mut best, mut best_err) = (1.0f32, (alpha_coverage(img, t, 1.0) - target).abs());
    let mut scale = 1.0f32;
    for _ in 0..32 {
        let cov = alpha_coverage(img, t, scale);
        let err = (cov - target).abs();
        if err < best_err {
            (best, best_err) = (scale, err);
        }
        if cov < target {
            lo = scale;
        } else if cov > target {
            hi = scale;
        } else {
            break;
        }
        scale = 0.5 * (lo + hi);
    }
    if best == 1.0 {
        return;
    }
    match img.data_mut() {
        TexelData::U8(d) => {
            for a in d.iter_mut().skip(ka).step_by(c) {
                *a = (scale_code(*a as usize, best, 255.0) * 255.0).round() as u8;
            }
        }
        TexelData::U16(d) => {
            for a in d.iter_mut().skip(ka).step_by(c) {
                *a = (scale_code(*a as usize, best, 65535.0) * 65535.0).round() as u16;
            }
        }
        TexelData::F32(d) => {
            for a in d.iter_mut().skip(ka).step_by(c) {
                *a = scale_f32(*a, best);
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Contact sheet: the whole pyramid on one image
// ---------------------------------------------------------------------------

/// The contact sheet's size and each level's top-left corner.
struct SheetLayout {
    width: u32,
    height: u32,
    places: Vec<(u32, u32)>,
}

impl MipPyramid {
    /// Level 0 at (0, 0); levels 1, 2, ... stacked top to bottom in a column
    /// at x = width of level 0. Fails if a side would not fit in a `u32`.
    fn sheet_layout(&self) -> Result<SheetLayout> {
        let too_big = || Error::Limits("contact sheet: a side exceeds 2^32 - 1 texels".into());
        let base = self.base();
        let column_x = base.width();
        let column_w = self.levels.get(1).map_or(0, Image::width);
        let width = column_x.checked_add(column_w).ok_or_else(too_big)?;
        let mut places = vec![(0, 0)];
        let mut y = 0u32;
        for level in &self.levels[1..] {
            places.push((column_x, y));
            y = y.checked_add(level.height()).ok_or_else(too_big)?;
        }
        Ok(SheetLayout {
            width,
            height: base.height().max(y),
            places,
        })
    }

    /// The size of the [contact sheet](MipPyramid::contact_sheet):
    /// `w0 + w1` wide (just `w0` for a 1-level pyramid) and as tall as the
    /// taller of level 0 and the column of levels 1, 2, ...: for a
    /// `2^n x 2^n` image `1.5 * 2^n x 2^n`, the column being `2^n - 1`
    /// high; for a wide image the column can be the taller (8x2: 12x3).
    /// Fails with [`Error::Limits`] if a side would not fit in a `u32`.
    pub fn contact_sheet_size(&self) -> Result<(u32, u32)> {
        self.sheet_layout().map(|l| (l.width, l.height))
    }

    /// Where each level sits on the [contact sheet](MipPyramid::contact_sheet):
    /// its top-left texel, level 0 first. Level 0 is at (0, 0); levels 1,
    /// 2, ... are stacked top to bottom in a column to its right, at x =
    /// width of level 0, each directly below the one before.
    pub fn contact_sheet_places(&self) -> Result<Vec<(u32, u32)>> {
        self.sheet_layout().map(|l| l.places)
    }

    /// The whole pyramid on one image, in the classic layout: level 0 on
    /// the left, the smaller levels stacked top to bottom to its right
    /// ([`contact_sheet_size`](MipPyramid::contact_sheet_size),
    /// [`contact_sheet_places`](MipPyramid::contact_sheet_places)).
    ///
    /// The sheet has the sample format, channels and colour space of the
    /// pyramid, and every level's samples are copied exactly (no
    /// resampling); texels that no level covers are 0 (black, and
    /// transparent where there is alpha). The sheet's size is checked
    /// against [`Image::new`]'s limits before anything is allocated.
    pub fn contact_sheet(&self) -> Result<Image> {
        let SheetLayout {
            width,
            height,
            places,
        } = self.sheet_layout()?;
        let base = self.base();
        let c = base.channels() as usize;
        let len = (width as u64)
            .checked_mul(height as u64)
            .and_then(|n| n.checked_mul(c as u64))
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| {
                Error::Limits(format!(
                    "contact sheet of {width}x{height} texels overflows"
                ))
            })?;
        fn paste<T: Copy + Default>(
            len: usize,
            sheet_w: usize,
            c: usize,
            levels: &[Image],
            places: &[(u32, u32)],
            slice: fn(&TexelData) -> &[T],
        ) -> Vec<T> {
            let mut out = vec![T::default(); len];
            for (level, &(x0, y0)) in levels.iter().zip(places) {
                let src = slice(level.data());
                let row = level.width() as usize * c;
                for (y, src_row) in src.chunks_exact(row.max(1)).enumerate() {
                    let start = ((y0 as usize + y) * sheet_w + x0 as usize) * c;
                    out[start..start + row].copy_from_slice(src_row);
                }
            }
            out
        }
        let w = width as usize;
        let data = match base.data() {
            TexelData::U8(_) => TexelData::U8(paste(len, w, c, &self.levels, &places, |d| {
                <u8 as Sample>::slice(d)
            })),
            TexelData::U16(_) => TexelData::U16(paste(len, w, c, &self.levels, &places, |d| {
                <u16 as Sample>::slice(d)
            })),
            TexelData::F32(_) => TexelData::F32(paste(len, w, c, &self.levels, &places, |d| {
                <f32 as Sample>::slice(d)
            })),
        };
        Image::new(width, height, base.channels(), base.color_space(), data)
    }
}

#[cfg(test)]
mod contact_sheet_tests {
    use super::*;

    /// Level d holds the value 10 d + (x + 3 y) / 100 in channel 0 and
    /// d / 10 in channel 1 (float, so every value survives exactly).
    fn tagged_pyramid(sizes: &[(u32, u32)], channels: u8) -> MipPyramid {
        let levels = sizes
            .iter()
            .enumerate()
            .map(|(d, &(w, h))| {
                Image::from_fn(
                    w,
                    h,
                    channels,
                    SampleFormat::F32,
                    ColorSpace::Linear,
                    |x, y| {
                        let v = 10.0 * d as f32 + (x + 3 * y) as f32 / 100.0;
                        [v, d as f32 / 10.0, 0.5, 1.0]
                    },
                )
                .unwrap()
            })
            .collect();
        MipPyramid::from_levels(levels).unwrap()
    }

    #[test]
    fn an_8x8_sheet_is_12x8_with_each_level_in_its_place() {
        let sizes = MipPyramid::level_sizes(8, 8);
        assert_eq!(sizes, [(8, 8), (4, 4), (2, 2), (1, 1)]);
        let p = tagged_pyramid(&sizes, 2);
        let (w, h) = p.contact_sheet_size().unwrap();
        let places = p.contact_sheet_places().unwrap();
        // By hand: 8 + 4 wide; the column is 4 + 2 + 1 = 7 high, level 0 is 8.
        assert_eq!((w, h), (12, 8));
        assert_eq!(places, [(0, 0), (8, 0), (8, 4), (8, 6)]);
        let sheet = p.contact_sheet().unwrap();
        assert_eq!(
            (sheet.width(), sheet.height(), sheet.channels()),
            (12, 8, 2)
        );
        assert_eq!(sheet.format(), SampleFormat::F32);
        assert_eq!(sheet.color_space(), ColorSpace::Linear);
        let TexelData::F32(d) = sheet.data() else {
            panic!("float sheet expected")
        };
        let at = |x: usize, y: usize, k: usize| d[(y * 12 + x) * 2 + k];
        // Every texel of every level, at its place.
        for (level, &(x0, y0)) in p.levels().iter().zip(&places) {
            let TexelData::F32(src) = level.data() else {
                unreachable!()
            };
            for y in 0..level.height() as usize {
                for x in 0..level.width() as usize {
                    for k in 0..2 {
                        let want = src[(y * level.width() as usize + x) * 2 + k];
                        assert_eq!(at(x0 as usize + x, y0 as usize + y, k), want);
                    }
                }
            }
        }
        // Spot values computed by hand: level 1 texel (3, 2) = 10 + 9/100,
        // level 2 texel (1, 1) = 20 + 4/100, the 1x1 level = 30.
        assert_eq!(at(11, 2, 0), 10.0 + 9.0 / 100.0);
        assert_eq!(at(9, 5, 0), 20.0 + 4.0 / 100.0);
        assert_eq!((at(8, 6, 0), at(8, 6, 1)), (30.0, 0.3));
        // Uncovered texels are 0: right of the 1x1 level, and the last row
        // of the column.
        for (x, y) in [(9, 6), (11, 6), (8, 7), (11, 7)] {
            assert_eq!((at(x, y, 0), at(x, y, 1)), (0.0, 0.0), "({x}, {y})");
        }
    }

    #[test]
    fn a_wide_pyramid_makes_the_column_taller_than_level_0() {
        // 8x2 -> 4x1 -> 2x1 -> 1x1: the column is 3 high, level 0 only 2.
        let p = tagged_pyramid(&MipPyramid::level_sizes(8, 2), 1);
        let (w, h) = p.contact_sheet_size().unwrap();
        let places = p.contact_sheet_places().unwrap();
        assert_eq!((w, h), (12, 3));
        assert_eq!(places, [(0, 0), (8, 0), (8, 1), (8, 2)]);
        let sheet = p.contact_sheet().unwrap();
        let TexelData::F32(d) = sheet.data() else {
            panic!("float sheet expected")
        };
        assert_eq!(d.len(), 12 * 3);
        assert_eq!(d[0], 0.0); // level 0 (0, 0)
        assert_eq!(d[7 + 12], (7 + 3) as f32 / 100.0); // level 0 (7, 1)
        assert_eq!(d[2 * 12], 0.0); // below level 0: uncovered
        assert_eq!(d[11], 10.0 + 3.0 / 100.0); // level 1 (3, 0)
        assert_eq!(d[9 + 12], 20.0 + 1.0 / 100.0); // level 2 (1, 0)
        assert_eq!(d[8 + 2 * 12], 30.0); // level 3
    }

    #[test]
    fn a_built_8bit_pyramid_keeps_its_codes_and_a_single_level_is_itself() {
        let img = Image::from_fn(6, 4, 3, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
            [x as f32 / 5.0, y as f32 / 3.0, 0.25, 1.0]
        })
        .unwrap();
        let p = MipPyramid::build(img.clone(), &MipOptions::default()).unwrap();
        // 6x4 -> 3x2 -> 1x1: 9 wide, max(4, 2 + 1) high.
        let sheet = p.contact_sheet().unwrap();
        assert_eq!((sheet.width(), sheet.height()), (9, 4));
        assert_eq!(sheet.color_space(), ColorSpace::Srgb);
        let (TexelData::U8(d), TexelData::U8(l1), TexelData::U8(l2)) =
            (sheet.data(), p.levels()[1].data(), p.levels()[2].data())
        else {
            panic!("8-bit sheet expected")
        };
        for y in 0..2 {
            assert_eq!(&d[(y * 9 + 6) * 3..(y * 9 + 9) * 3], &l1[y * 9..y * 9 + 9]);
        }
        assert_eq!(&d[(2 * 9 + 6) * 3..(2 * 9 + 7) * 3], &l2[..]);
        assert_eq!(&d[(3 * 9 + 6) * 3..(3 * 9 + 9) * 3], &[0u8; 9]);
        let single = MipPyramid::single(img.clone()).contact_sheet().unwrap();
        assert_eq!(single, img);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hash(x: u32, y: u32, k: u32) -> u32 {
        let mut h =
            x.wrapping_mul(0x9E37_79B1) ^ y.wrapping_mul(0x85EB_CA77) ^ k.wrapping_mul(0xC2B2_AE3D);
        h ^= h >> 15;
        h = h.wrapping_mul(0x2C1B_3C6D);
        h ^= h >> 12;
        h
    }

    fn noise_rgba8(w: u32, h: u32, c: u8, transparent_every: u32) -> Image {
        Image::from_fn(w, h, c, SampleFormat::U8, ColorSpace::Srgb, |x, y| {
            let mut v = [0.0; 4];
            for (k, s) in v.iter_mut().enumerate() {
                *s = (hash(x, y, k as u32) & 255) as f32 / 255.0;
            }
            // Mostly opaque, some partly and some fully transparent texels.
            let r = hash(x, y, 9) % transparent_every;
            v[3] = match r {
                0 => 0.0,
                1 => v[3],
                _ => 1.0,
            };
            v
        })
        .unwrap()
    }

    #[test]
    fn fast_path_gives_the_same_bytes_as_the_general_path() {
        for (c, w, h) in [(4u8, 64u32, 32u32), (3, 32, 64), (4, 2, 2)] {
            let img = noise_rgba8(w, h, c, 4);
            let fast = build_with(img.clone(), &MipOptions::default(), true).unwrap();
            let slow = build_with(img, &MipOptions::default(), false).unwrap();
            assert_eq!(fast, slow, "{c} channels, {w}x{h}");
        }
    }

    #[test]
    fn same_bytes_on_one_and_many_threads() {
        let img = noise_rgba8(96, 70, 4, 3);
        for kernel in [MipKernel::Box, MipKernel::Kaiser, MipKernel::Lanczos] {
            let options = MipOptions {
                kernel,
                ..Default::default()
            };
            let one = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .build()
                .unwrap()
                .install(|| MipPyramid::build(img.clone(), &options).unwrap());
            let four = rayon::ThreadPoolBuilder::new()
                .num_threads(4)
                .build()
                .unwrap()
                .install(|| MipPyramid::build(img.clone(), &options).unwrap());
            assert_eq!(one, four, "{kernel:?}");
        }
    }

    #[test]
    fn box_taps_for_odd_sizes_use_every_texel_equally() {
        let taps = Taps::box_filter(7, 3);
        let mut total = [0.0f32; 7];
        for i in 0..3 {
            let (index, weight) = taps.of(i);
            assert!((weight.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            for (&j, &w) in index.iter().zip(weight) {
                total[j as usize] += w;
            }
        }
        for t in total {
            assert!((t - 3.0 / 7.0).abs() < 1e-6, "{total:?}");
        }
    }

    #[test]
    fn sinc_taps_are_normalised_and_wrap() {
        for kernel in [MipKernel::Kaiser, MipKernel::Lanczos] {
            for wrap in [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge] {
                for (n_in, n_out) in [(16, 8), (9, 4), (3, 1), (2, 1)] {
                    let taps = Taps::new(kernel, n_in, n_out, wrap);
                    for i in 0..n_out as usize {
                        let (index, weight) = taps.of(i);
                        assert!((weight.iter().sum::<f32>() - 1.0).abs() < 1e-5);
                        assert!(index.iter().all(|&j| j < n_in));
                    }
                }
            }
        }
        assert_eq!(wrap_index(-1, 4, Wrap::Repeat), 3);
        assert_eq!(wrap_index(-1, 4, Wrap::MirroredRepeat), 0);
        assert_eq!(wrap_index(4, 4, Wrap::MirroredRepeat), 3);
        assert_eq!(wrap_index(9, 4, Wrap::MirroredRepeat), 1);
        assert_eq!(wrap_index(-5, 4, Wrap::ClampToEdge), 0);
        assert_eq!(wrap_index(7, 4, Wrap::ClampToBorder), 3);
    }

    #[test]
    fn kaiser_and_lanczos_are_one_at_zero_and_zero_at_integers() {
        for k in [kaiser as fn(f64) -> f64, lanczos3] {
            assert!((k(0.0) - 1.0).abs() < 1e-12);
            for x in [1.0, 2.0, -1.0, -2.0, 3.0, 4.0] {
                assert!(k(x).abs() < 1e-12, "{x}");
            }
        }
        assert!((bessel_i0(1.0) - 1.266_065_877_752_008_4).abs() < 1e-12);
    }
}

#[cfg(test)]
mod linear16_tests {
    use super::*;
    use crate::sampler::{Filter, Sampler, TexCoord2D};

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
