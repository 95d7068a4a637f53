//! Texture sampling: wrap modes, level of detail, and the five filters
//! (nearest, bilinear, trilinear, footprint assembly, EWA).
//!
//! Conventions are OpenGL's (SCENES.md): texel (i, j) of an `n x m` level has
//! its centre at ((i + 0.5)/n, (j + 0.5)/m); row 0 is v = 0. All filtering
//! happens in linear space on premultiplied alpha; results are premultiplied.
//!
//! The footprint of a pixel is the parallelogram spanned by the two columns
//! of the Jacobian, a = (du/dx, dv/dx) and b = (du/dy, dv/dy), measured in
//! texels of level 0.
//!
//! - `trilinear`: the lecture's square bounding region of the footprint,
//!   side rho = max(|a|, |b|); level lambda = log2(rho) (+ bias, clamped),
//!   bilinear on levels floor(lambda) and floor(lambda) + 1, blended by the
//!   fraction. lambda <= 0 is magnification: bilinear on level 0.
//! - `fpa` (footprint assembly, Schilling et al. 1996): the parallelogram is
//!   covered by N = min(ceil(major / minor), max_aniso) square trilinear
//!   probes spaced evenly along its major axis; each probe's level is chosen
//!   from the probe's own square, log2(max(major / N, minor)), where minor is
//!   the parallelogram's width across the major axis (area / major). The
//!   probes are bilinear on level floor(lod) and, for the blend, on the
//!   next level, where texels are twice as large and half as many probes
//!   (ceil(N/2)) keep the same spacing in texels.
//! - `ewa` (Heckbert 1989): a Gaussian over the elliptical footprint. Its
//!   covariance is the target filter's: the pixel's box mapped through the
//!   Jacobian (J diag(1/12, 1/12) J^T, so it matches a box pixel filter in
//!   its second moment) plus the bilinear reconstruction (1/6 texel^2 per
//!   axis); the axis ratio is capped at `max_aniso` by widening the minor
//!   axis. It is evaluated on the texels of the two levels around the one
//!   where the minor standard deviation is one texel, blended like
//!   trilinear; on each level the variance the level's box prefilter already
//!   applied ((1 - 4^-d)/12) is subtracted, with a floor of 1/4 texel^2 so
//!   that the grid resolves the Gaussian. Weights are exp(-Q/2) - exp(-9/2),
//!   cut off at three standard deviations (Q = 9) where they reach zero.
//!   Footprints smaller than a texel (major variance < 1/4) are
//!   magnification: bilinear.

use crate::color::srgb8_decode_table;
use crate::image::TexelData;
use crate::mipmap::{Linear16, MipPyramid};
use glam::Vec4;

#[cfg(target_arch = "x86_64")]
mod simd;

/// What happens outside [0, 1] along one axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    /// Tile the texture (GL_REPEAT).
    #[default]
    Repeat,
    /// Tile with every other copy mirrored (GL_MIRRORED_REPEAT).
    MirroredRepeat,
    /// Repeat the edge texels (GL_CLAMP_TO_EDGE).
    ClampToEdge,
    /// Outside is the sampler's border colour (GL_CLAMP_TO_BORDER).
    ClampToBorder,
}

/// The texture filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    /// The nearest texel of level 0 (GL_NEAREST).
    Nearest,
    /// Bilinear on level 0, no mip-maps (GL_LINEAR).
    Bilinear,
    /// Bilinear on the two nearest levels of the footprint's square bound, blended
    /// (GL_LINEAR_MIPMAP_LINEAR).
    #[default]
    Trilinear,
    /// Footprint assembly: several trilinear probes along the footprint's major axis.
    Fpa,
    /// Elliptical weighted average (Heckbert 1989) with a Gaussian filter.
    Ewa,
}

impl Filter {
    /// All filters, cheapest first.
    pub const ALL: [Filter; 5] = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Fpa,
        Filter::Ewa,
    ];

    /// The filter's name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
            Filter::Trilinear => "trilinear",
            Filter::Fpa => "fpa",
            Filter::Ewa => "ewa",
        }
    }

    /// The filter called `name` (see [`Filter::name`]).
    pub fn from_name(name: &str) -> Option<Filter> {
        Filter::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Whether the filter reads mip levels (and so needs a pyramid).
    pub fn uses_mipmaps(self) -> bool {
        matches!(self, Filter::Trilinear | Filter::Fpa | Filter::Ewa)
    }
}

impl Wrap {
    /// All wrap modes.
    pub const ALL: [Wrap; 4] = [
        Wrap::Repeat,
        Wrap::MirroredRepeat,
        Wrap::ClampToEdge,
        Wrap::ClampToBorder,
    ];

    /// The mode's name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Repeat => "repeat",
            Wrap::MirroredRepeat => "mirror",
            Wrap::ClampToEdge => "clamp",
            Wrap::ClampToBorder => "border",
        }
    }

    /// The mode called `name` (see [`Wrap::name`]).
    pub fn from_name(name: &str) -> Option<Wrap> {
        Wrap::ALL.into_iter().find(|w| w.name() == name)
    }

    /// Wraps texel index `i` into `0..n`, or `None` outside a clamp-to-border axis.
    #[inline(always)]
    pub fn texel_index(self, i: i32, n: i32) -> Option<i32> {
        match self {
            Wrap::Repeat => Some(if n & (n - 1) == 0 {
                i & (n - 1)
            } else {
                i.rem_euclid(n)
            }),
            Wrap::MirroredRepeat => {
                let k = (i as i64).rem_euclid(2 * n as i64) as i32;
                Some(if k < n { k } else { 2 * n - 1 - k })
            }
            Wrap::ClampToEdge => Some(i.clamp(0, n - 1)),
            Wrap::ClampToBorder => (0..n).contains(&i).then_some(i),
        }
    }
}

/// A texture coordinate with its screen-space derivatives, in normalised
/// texture units (u, v in [0, 1] over the texture).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct TexCoord2D {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
    /// du/dx.
    pub dudx: f32,
    /// dv/dx.
    pub dvdx: f32,
    /// du/dy.
    pub dudy: f32,
    /// dv/dy.
    pub dvdy: f32,
}

impl TexCoord2D {
    /// A coordinate with no footprint (magnification everywhere).
    pub fn point(u: f32, v: f32) -> TexCoord2D {
        TexCoord2D {
            u,
            v,
            ..Default::default()
        }
    }
}

/// How a texture is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampler {
    /// The filter.
    pub filter: Filter,
    /// Wrap mode along u.
    pub wrap_u: Wrap,
    /// Wrap mode along v.
    pub wrap_v: Wrap,
    /// Colour outside the texture for [`Wrap::ClampToBorder`] (linear, straight alpha).
    pub border: Vec4,
    /// Maximum anisotropy for `fpa` and `ewa` (the probe count / axis ratio cap), at least 1.
    pub max_aniso: f32,
    /// Added to the computed level of detail.
    pub lod_bias: f32,
    /// Lowest level of detail used.
    pub min_lod: f32,
    /// Highest level of detail used.
    pub max_lod: f32,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler {
            filter: Filter::Trilinear,
            wrap_u: Wrap::Repeat,
            wrap_v: Wrap::Repeat,
            border: Vec4::ZERO,
            max_aniso: 16.0,
            lod_bias: 0.0,
            min_lod: 0.0,
            max_lod: 1000.0,
        }
    }
}

/// Where a lookup landed in the pyramid, for visual debugging and tests.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct LookupInfo {
    /// The level of detail used (0 for nearest and bilinear and on magnification).
    pub lod: f32,
    /// Number of probes (fpa), or the footprint's capped axis ratio (ewa); 1 otherwise.
    pub probes: f32,
}

impl Sampler {
    /// A sampler with `filter` and otherwise default settings.
    pub fn new(filter: Filter) -> Sampler {
        Sampler {
            filter,
            ..Default::default()
        }
    }

    /// The same sampler with wrap mode `wrap` on both axes.
    pub fn with_wrap(mut self, wrap: Wrap) -> Sampler {
        self.wrap_u = wrap;
        self.wrap_v = wrap;
        self
    }

    /// Samples `texture` at `tc`: linear RGBA with premultiplied alpha.
    pub fn sample(&self, texture: &MipPyramid, tc: TexCoord2D) -> Vec4 {
        let mut out = [Vec4::ZERO];
        self.sample_batch(texture, &[tc], &mut out);
        out[0]
    }

    /// Samples many coordinates in one call: `out[i] = sample(texture, coords[i])`
    /// for `i < min(coords.len(), out.len())`. The texel format is dispatched
    /// once per call, so batches are much faster than single samples.
    ///
    /// On x86-64 CPUs with AVX2, 8-bit RGB and RGBA textures are filtered
    /// (trilinear, fpa) eight taps at a time; the results are
    /// bit-identical to the portable path's.
    pub fn sample_batch(&self, texture: &MipPyramid, coords: &[TexCoord2D], out: &mut [Vec4]) {
        self.sample_batch_with(texture, coords, out, true);
    }

    /// [`Sampler::sample_batch`], with the SIMD path allowed or not.
    fn sample_batch_with(
        &self,
        texture: &MipPyramid,
        coords: &[TexCoord2D],
        out: &mut [Vec4],
        simd: bool,
    ) {
        let s = self.sanitized();
        dispatch(texture, |pyr| pyr.sample_batch(&s, coords, out, simd));
    }

    /// Like [`Sampler::sample`], also telling which level and how many probes were used.
    pub fn sample_with_info(&self, texture: &MipPyramid, tc: TexCoord2D) -> (Vec4, LookupInfo) {
        let mut res = (Vec4::ZERO, LookupInfo::default());
        let s = self.sanitized();
        dispatch(texture, |pyr| res = pyr.sample(&s, tc));
        res
    }

    /// The level of detail trilinear filtering uses for `tc` on `texture`
    /// (before clamping to the pyramid's levels; <= 0 means magnification).
    pub fn trilinear_lod(&self, texture: &MipPyramid, tc: TexCoord2D) -> f32 {
        let base = texture.base();
        let fp = Footprint::new(base.width() as f32, base.height() as f32, &tc);
        self.sanitized().clamp_lod(0.5 * fast_log2(fp.rho2()))
    }

    /// `max_aniso` clamped to [1, MAX_ANISO_LIMIT] (NaN counts as 1).
    #[inline]
    fn aniso_cap(&self) -> f32 {
        if self.max_aniso >= 1.0 {
            self.max_aniso.min(MAX_ANISO_LIMIT)
        } else {
            1.0
        }
    }

    /// The sampler with NaN level-of-detail settings replaced by their
    /// defaults, so that the hot paths can clamp with plain comparisons.
    fn sanitized(&self) -> Sampler {
        let d = Sampler::default();
        let or = |x: f32, def: f32| if x.is_nan() { def } else { x };
        Sampler {
            lod_bias: or(self.lod_bias, d.lod_bias),
            min_lod: or(self.min_lod, d.min_lod),
            max_lod: or(self.max_lod, d.max_lod),
            ..*self
        }
    }

    /// lod + bias clamped to [min_lod, max_lod]; never NaN on a sanitized
    /// sampler (a NaN lod falls to min_lod).
    #[inline(always)]
    fn clamp_lod(&self, lod: f32) -> f32 {
        let l = lod + self.lod_bias;
        let l = if l > self.min_lod { l } else { self.min_lod };
        if l < self.max_lod {
            l
        } else {
            self.max_lod
        }
    }
}

// ---------------------------------------------------------------------------
// Texel formats

/// A way of turning stored samples into premultiplied linear RGBA.
trait Format: Copy {
    type S: Copy + 'static;
    /// The 16-bit copy the AVX2 path samples: only [`Lin16`] has one.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    fn linear16(&self) -> Option<&Linear16> {
        None
    }
    /// Stored units per 1.0: `fetch` returns values times `SCALE`, filters
    /// work on them, and results are divided by it at the end (a power of
    /// two, so that this is exact).
    const SCALE: f32 = 1.0;
    fn fetch(self, data: &[Self::S], texel: usize) -> Vec4;
}

/// A format whose samples are an image's own ([`Pyramid::new`] views the
/// levels of a [`MipPyramid`] through it).
trait Stored: Format {
    fn slice(data: &TexelData) -> &[Self::S];
}

/// The 16-bit linear premultiplied RGBA copy of an 8-bit RGB or RGBA
/// pyramid ([`crate::mipmap::Linear16`]): what 8-bit colour textures are
/// filtered from.
#[derive(Clone, Copy)]
struct Lin16<'a>(&'a Linear16);

/// A [`Lin16`] texel as premultiplied linear RGBA in units of 2^-15 (the
/// stored integers, see [`crate::mipmap::Linear16`]).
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
    fn fetch(self, data: &[u64], texel: usize) -> Vec4 {
        // SAFETY: as for `U8::fetch`: the level holds w * h texels and the
        // index was wrapped into it.
        debug_assert!(texel < data.len());
        unpack16(unsafe { *data.get_unchecked(texel) })
    }
}

/// Assembles premultiplied RGBA from `C` decoded samples; `alpha` is the last
/// sample when `C` is 2 or 4.
#[inline(always)]
fn assemble<const C: usize>(s: [f32; 4]) -> Vec4 {
    match C {
        1 => Vec4::new(s[0], s[0], s[0], 1.0),
        2 => {
            let c = s[0] * s[1];
            Vec4::new(c, c, c, s[1])
        }
        3 => Vec4::new(s[0], s[1], s[2], 1.0),
        _ => Vec4::new(s[0] * s[3], s[1] * s[3], s[2] * s[3], s[3]),
    }
}

#[inline(always)]
fn is_alpha<const C: usize>(k: usize) -> bool {
    (C == 2 && k == 1) || (C == 4 && k == 3)
}

/// 8-bit texels of `C` channels; colour samples go through the sRGB decode
/// table if `SRGB`, every other sample is v / 255.
#[derive(Clone, Copy)]
struct U8<const C: usize, const SRGB: bool> {
    lut: &'static [f32; 256],
}

impl<const C: usize, const SRGB: bool> U8<C, SRGB> {
    fn new() -> Self {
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
    fn fetch(self, data: &[u8], texel: usize) -> Vec4 {
        // SAFETY: `Pyramid::new` keeps only levels whose slice holds w * h * C
        // samples, and every index reaching here was wrapped into 0..w, 0..h.
        debug_assert!(texel * C + C <= data.len());
        let b = unsafe { data.get_unchecked(texel * C..texel * C + C) };
        let mut s = [0.0; 4];
        for k in 0..C {
            s[k] = if SRGB && !is_alpha::<C>(k) {
                self.lut[b[k] as usize]
            } else {
                b[k] as f32 * (1.0 / 255.0)
            };
        }
        assemble::<C>(s)
    }
}

/// 16-bit and float samples: 16-bit ones normalised to [0, 1], floats as they are.
trait WideSample: Copy + 'static {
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
struct Wide<T, const C: usize, const SRGB: bool>(std::marker::PhantomData<T>);

impl<T, const C: usize, const SRGB: bool> Wide<T, C, SRGB> {
    const NEW: Self = Wide(std::marker::PhantomData);
}

impl<T: WideSample, const C: usize, const SRGB: bool> Stored for Wide<T, C, SRGB> {
    fn slice(data: &TexelData) -> &[T] {
        T::slice(data)
    }
}

impl<T: WideSample, const C: usize, const SRGB: bool> Format for Wide<T, C, SRGB> {
    type S = T;
    #[inline(always)]
    fn fetch(self, data: &[T], texel: usize) -> Vec4 {
        // SAFETY: `Pyramid::new` keeps only levels whose slice holds w * h * C
        // samples, and every index reaching here was wrapped into 0..w, 0..h.
        debug_assert!(texel * C + C <= data.len());
        let b = unsafe { data.get_unchecked(texel * C..texel * C + C) };
        let mut s = [0.0; 4];
        for k in 0..C {
            let f = b[k].unit();
            s[k] = if SRGB && !is_alpha::<C>(k) {
                crate::color::srgb_to_linear(f)
            } else {
                f
            };
        }
        assemble::<C>(s)
    }
}

/// Calls `f` with a [`Pyramid`] view of `texture` specialised to its texel format.
fn dispatch(texture: &MipPyramid, f: impl FnOnce(&dyn SampleOne)) {
    use crate::color::ColorSpace::{Linear, Srgb};
    use crate::image::SampleFormat;
    let base = texture.base();
    let srgb = base.color_space() == Srgb;
    macro_rules! go {
        ($fmt:expr) => {
            f(&Pyramid::new(texture, $fmt))
        };
    }
    if let Some(l16) = texture.linear16() {
        return f(&Pyramid::from_linear16(l16));
    }
    match (base.format(), base.channels(), base.color_space()) {
        (SampleFormat::U8, 1, Srgb) => go!(U8::<1, true>::new()),
        (SampleFormat::U8, 2, Srgb) => go!(U8::<2, true>::new()),
        (SampleFormat::U8, 3, Srgb) => go!(U8::<3, true>::new()),
        (SampleFormat::U8, 4, Srgb) => go!(U8::<4, true>::new()),
        (SampleFormat::U8, 1, Linear) => go!(U8::<1, false>::new()),
        (SampleFormat::U8, 2, Linear) => go!(U8::<2, false>::new()),
        (SampleFormat::U8, 3, Linear) => go!(U8::<3, false>::new()),
        (SampleFormat::U8, _, Linear) => go!(U8::<4, false>::new()),
        (SampleFormat::U16, 1, _) if srgb => go!(Wide::<u16, 1, true>::NEW),
        (SampleFormat::U16, 2, _) if srgb => go!(Wide::<u16, 2, true>::NEW),
        (SampleFormat::U16, 3, _) if srgb => go!(Wide::<u16, 3, true>::NEW),
        (SampleFormat::U16, _, _) if srgb => go!(Wide::<u16, 4, true>::NEW),
        (SampleFormat::U16, 1, _) => go!(Wide::<u16, 1, false>::NEW),
        (SampleFormat::U16, 2, _) => go!(Wide::<u16, 2, false>::NEW),
        (SampleFormat::U16, 3, _) => go!(Wide::<u16, 3, false>::NEW),
        (SampleFormat::U16, _, _) => go!(Wide::<u16, 4, false>::NEW),
        (SampleFormat::F32, 1, _) if srgb => go!(Wide::<f32, 1, true>::NEW),
        (SampleFormat::F32, 2, _) if srgb => go!(Wide::<f32, 2, true>::NEW),
        (SampleFormat::F32, 3, _) if srgb => go!(Wide::<f32, 3, true>::NEW),
        (SampleFormat::F32, _, _) if srgb => go!(Wide::<f32, 4, true>::NEW),
        (SampleFormat::F32, 1, _) => go!(Wide::<f32, 1, false>::NEW),
        (SampleFormat::F32, 2, _) => go!(Wide::<f32, 2, false>::NEW),
        (SampleFormat::F32, 3, _) => go!(Wide::<f32, 3, false>::NEW),
        (SampleFormat::F32, _, _) => go!(Wide::<f32, 4, false>::NEW),
        (SampleFormat::U8, _, Srgb) => go!(U8::<4, true>::new()),
    }
}

/// Object-safe face of [`Pyramid`], so that `dispatch` can hand out any specialisation.
trait SampleOne {
    fn sample(&self, sampler: &Sampler, tc: TexCoord2D) -> (Vec4, LookupInfo);
    fn sample_batch(&self, sampler: &Sampler, coords: &[TexCoord2D], out: &mut [Vec4], simd: bool);
}

// ---------------------------------------------------------------------------
// Footprints

/// The Jacobian of (u, v) in texels of level 0: a = d/dx, b = d/dy.
#[derive(Clone, Copy, Debug)]
struct Footprint {
    ax: f32,
    ay: f32,
    bx: f32,
    by: f32,
}

impl Footprint {
    #[inline]
    fn new(w: f32, h: f32, tc: &TexCoord2D) -> Footprint {
        let clean = |d: f32| if d.is_finite() { d } else { 0.0 };
        Footprint {
            ax: clean(tc.dudx) * w,
            ay: clean(tc.dvdx) * h,
            bx: clean(tc.dudy) * w,
            by: clean(tc.dvdy) * h,
        }
    }

    /// Squared side of the lecture's square bounding region (GL's rho^2).
    #[inline]
    fn rho2(&self) -> f32 {
        let la = self.ax * self.ax + self.ay * self.ay;
        let lb = self.bx * self.bx + self.by * self.by;
        la.max(lb)
    }
}

// ---------------------------------------------------------------------------
// The specialised pyramid view

const MAX_LEVELS: usize = 33;

#[derive(Clone, Copy)]
struct Level<'a, S> {
    data: &'a [S],
    w: i32,
    h: i32,
    /// w - 1 when w is a power of two (repeat by masking), else -1.
    mask_w: i32,
    /// h - 1 when h is a power of two, else -1.
    mask_h: i32,
    fw: f32,
    fh: f32,
}

struct Pyramid<'a, F: Format> {
    fmt: F,
    levels: [Level<'a, F::S>; MAX_LEVELS],
    n: usize,
}

impl<'a, S: Copy> Level<'a, S> {
    fn new(data: &'a [S], w: u32, h: u32) -> Level<'a, S> {
        Level {
            data,
            w: w as i32,
            h: h as i32,
            mask_w: pow2_mask(w),
            mask_h: pow2_mask(h),
            fw: w as f32,
            fh: h as f32,
        }
    }

    const EMPTY: Level<'a, S> = Level {
        data: &[],
        w: 1,
        h: 1,
        mask_w: 0,
        mask_h: 0,
        fw: 1.0,
        fh: 1.0,
    };
}

impl<'a> Pyramid<'a, Lin16<'a>> {
    fn from_linear16(l16: &'a Linear16) -> Self {
        let mut levels = [Level::EMPTY; MAX_LEVELS];
        let n = l16.levels().len().min(MAX_LEVELS);
        for (d, slot) in levels[..n].iter_mut().enumerate() {
            let (_, w, h) = l16.levels()[d];
            *slot = Level::new(l16.level(d), w, h);
        }
        Pyramid {
            fmt: Lin16(l16),
            levels,
            n,
        }
    }
}

impl<'a, F: Stored> Pyramid<'a, F> {
    fn new(texture: &'a MipPyramid, fmt: F) -> Self {
        let mut levels = [Level::EMPTY; MAX_LEVELS];
        let mut n = 0;
        let base = texture.base();
        for (slot, img) in levels.iter_mut().zip(texture.levels()) {
            let data = F::slice(img.data());
            // Only levels that match level 0's layout; the unchecked fetches rely on it.
            let texels = img.width() as usize * img.height() as usize;
            if img.channels() != base.channels()
                || img.color_space() != base.color_space()
                || data.len() != texels * base.channels() as usize
            {
                break;
            }
            *slot = Level::new(data, img.width(), img.height());
            n += 1;
        }
        Pyramid { fmt, levels, n }
    }
}

impl<'a, F: Format> Pyramid<'a, F> {
    /// One texel of `lvl` after wrapping, premultiplied.
    #[inline(always)]
    fn texel(&self, lvl: &Level<'a, F::S>, s: &Sampler, border: Vec4, i: i32, j: i32) -> Vec4 {
        match (
            s.wrap_u.texel_index(i, lvl.w),
            s.wrap_v.texel_index(j, lvl.h),
        ) {
            (Some(x), Some(y)) => self
                .fmt
                .fetch(lvl.data, y as usize * lvl.w as usize + x as usize),
            _ => border,
        }
    }

    #[inline(always)]
    fn nearest(&self, s: &Sampler, border: Vec4, u: f32, v: f32) -> Vec4 {
        let l = &self.levels[0];
        let i = floor_frac(u * l.fw).0;
        let j = floor_frac(v * l.fh).0;
        self.texel(l, s, border, i, j)
    }

    /// GL_LINEAR on level `d`.
    #[inline(always)]
    fn bilinear<const REP: bool>(
        &self,
        d: usize,
        s: &Sampler,
        border: Vec4,
        u: f32,
        v: f32,
    ) -> Vec4 {
        self.bilinear_on::<REP>(&self.levels[d], s, border, u, v)
    }

    /// GL_LINEAR on level `l`.
    #[inline(always)]
    fn bilinear_on<const REP: bool>(
        &self,
        l: &Level<'a, F::S>,
        s: &Sampler,
        border: Vec4,
        u: f32,
        v: f32,
    ) -> Vec4 {
        let x = u * l.fw - 0.5;
        let y = v * l.fh - 0.5;
        let (x0, fx) = floor_frac(x);
        let (y0, fy) = floor_frac(y);
        let (t00, t10, t01, t11);
        if REP {
            // Fast path: all four indices wrap without a border.
            let xa = repeat(x0, l.w, l.mask_w);
            let xb = repeat(x0.wrapping_add(1), l.w, l.mask_w);
            let ya = repeat(y0, l.h, l.mask_h) * l.w as usize;
            let yb = repeat(y0.wrapping_add(1), l.h, l.mask_h) * l.w as usize;
            t00 = self.fmt.fetch(l.data, ya + xa);
            t10 = self.fmt.fetch(l.data, ya + xb);
            t01 = self.fmt.fetch(l.data, yb + xa);
            t11 = self.fmt.fetch(l.data, yb + xb);
        } else {
            t00 = self.texel(l, s, border, x0, y0);
            t10 = self.texel(l, s, border, x0.wrapping_add(1), y0);
            t01 = self.texel(l, s, border, x0, y0.wrapping_add(1));
            t11 = self.texel(l, s, border, x0.wrapping_add(1), y0.wrapping_add(1));
        }
        let a = t00 + (t10 - t00) * fx;
        let b = t01 + (t11 - t01) * fx;
        a + (b - a) * fy
    }

    /// Bilinear on the two levels around `lod` (already clamped), blended.
    #[inline(always)]
    fn trilinear_at<const REP: bool>(
        &self,
        lod: f32,
        s: &Sampler,
        border: Vec4,
        u: f32,
        v: f32,
    ) -> Vec4 {
        if lod <= 0.0 {
            return self.bilinear::<REP>(0, s, border, u, v);
        }
        let top = (self.n - 1) as f32;
        if lod >= top {
            return self.bilinear::<REP>(self.n - 1, s, border, u, v);
        }
        let (d0, t) = floor_frac(lod);
        let d0 = d0 as usize;
        // 0 < lod < n - 1 <= MAX_LEVELS - 1, so d0 + 1 < MAX_LEVELS.
        debug_assert!(d0 + 1 < self.n);
        // SAFETY: d0 + 1 < n <= MAX_LEVELS, the array's length.
        let (la, lb) = unsafe {
            (
                self.levels.get_unchecked(d0),
                self.levels.get_unchecked(d0 + 1),
            )
        };
        let c0 = self.bilinear_on::<REP>(la, s, border, u, v);
        if t == 0.0 {
            return c0;
        }
        let c1 = self.bilinear_on::<REP>(lb, s, border, u, v);
        c0 + (c1 - c0) * t
    }

    #[inline(always)]
    fn trilinear<const REP: bool>(
        &self,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> (Vec4, LookupInfo) {
        let fp = Footprint::new(self.levels[0].fw, self.levels[0].fh, tc);
        let lod = s.clamp_lod(0.5 * fast_log2(fp.rho2()));
        let info = LookupInfo {
            lod: lod.clamp(0.0, (self.n - 1) as f32),
            probes: 1.0,
        };
        (self.trilinear_at::<REP>(lod, s, border, tc.u, tc.v), info)
    }

    fn fpa<const REP: bool>(
        &self,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> (Vec4, LookupInfo) {
        let la2 = fp.ax * fp.ax + fp.ay * fp.ay;
        let lb2 = fp.bx * fp.bx + fp.by * fp.by;
        // Major axis in (u, v) units and in texels.
        let (major2, mu, mv) = if la2 >= lb2 {
            (la2, tc.dudx, tc.dvdx)
        } else {
            (lb2, tc.dudy, tc.dvdy)
        };
        let major = major2.sqrt();
        let area = (fp.ax * fp.by - fp.ay * fp.bx).abs();
        let minor = if major > 0.0 { area / major } else { 0.0 };
        let max_aniso = s.aniso_cap();
        let ratio = if minor > 0.0 {
            major / minor
        } else {
            f32::INFINITY
        };
        // A hair of tolerance so that rounding does not turn a square into two probes.
        let n = (ratio * (1.0 - 1e-5)).ceil().clamp(1.0, max_aniso.floor());
        let probe = (major / n).max(minor);
        let lod = s.clamp_lod(fast_log2(probe));
        let info = LookupInfo {
            lod: lod.max(0.0),
            probes: n,
        };
        if n <= 1.0 {
            return (self.trilinear_at::<REP>(lod, s, border, tc.u, tc.v), info);
        }
        let count = n as usize;
        if lod <= 0.0 {
            return (
                self.probe_line::<REP>(0, count, mu, mv, s, border, tc),
                info,
            );
        }
        let top = self.n - 1;
        if lod >= top as f32 {
            return (
                self.probe_line::<REP>(top, count, mu, mv, s, border, tc),
                info,
            );
        }
        let (d0, t) = floor_frac(lod);
        let d0 = d0 as usize;
        let c0 = self.probe_line::<REP>(d0, count, mu, mv, s, border, tc);
        if t == 0.0 {
            return (c0, info);
        }
        // The next level's texels are twice as large: half the probes keep
        // the same spacing in its texels.
        let c1 = self.probe_line::<REP>(d0 + 1, count.div_ceil(2), mu, mv, s, border, tc);
        (c0 + (c1 - c0) * t, info)
    }

    /// Mean of `count` bilinear probes on level `d`, evenly spaced along the
    /// axis (mu, mv) through the lookup's centre.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn probe_line<const REP: bool>(
        &self,
        d: usize,
        count: usize,
        mu: f32,
        mv: f32,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> Vec4 {
        let inv = 1.0 / count as f32;
        let l = &self.levels[d];
        let mut sum = Vec4::ZERO;
        for i in 0..count {
            let t = (i as f32 + 0.5) * inv - 0.5;
            sum += self.bilinear_on::<REP>(l, s, border, tc.u + mu * t, tc.v + mv * t);
        }
        sum * inv
    }

    fn ewa<const REP: bool>(
        &self,
        fp: &Footprint,
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> (Vec4, LookupInfo) {
        // Covariance of the pixel's box filter mapped to level-0 texels:
        // Sigma = J diag(1/12, 1/12) J^T.
        const PIXEL_VAR: f32 = 1.0 / 12.0;
        let sxx = PIXEL_VAR * (fp.ax * fp.ax + fp.bx * fp.bx);
        let sxy = PIXEL_VAR * (fp.ax * fp.ay + fp.bx * fp.by);
        let syy = PIXEL_VAR * (fp.ay * fp.ay + fp.by * fp.by);
        // Eigen-decomposition of the symmetric 2x2 covariance.
        let tr = sxx + syy;
        let disc = ((sxx - syy) * (sxx - syy) * 0.25 + sxy * sxy).sqrt();
        let l_major = (0.5 * tr + disc).max(0.0);
        let mut l_minor = (0.5 * tr - disc).max(0.0);
        let (ex, ey) = if sxy.abs() > 1e-20 * tr.max(1e-30) {
            let (x, y) = (l_major - syy, sxy);
            let len = (x * x + y * y).sqrt();
            (x / len, y / len)
        } else if sxx >= syy {
            (1.0, 0.0)
        } else {
            (0.0, 1.0)
        };
        // Cap the axis ratio (of standard deviations) by widening the minor axis.
        let max_aniso = s.aniso_cap();
        let cap = l_major / (max_aniso * max_aniso);
        if l_minor < cap {
            l_minor = cap;
        }
        let ratio = if l_minor > 0.0 {
            (l_major / l_minor).sqrt()
        } else {
            1.0
        };
        // The target filter adds the bilinear reconstruction (1/6 texel^2 per axis).
        let l_major = l_major + RECON_VAR;
        let l_minor = l_minor + RECON_VAR;
        // Level where the minor standard deviation is EWA_MINOR_SIGMA texels.
        let lod = s.clamp_lod(0.5 * fast_log2(l_minor / (EWA_MINOR_SIGMA * EWA_MINOR_SIGMA)));
        let info = LookupInfo {
            lod: lod.max(0.0),
            probes: ratio,
        };
        if l_major.is_nan() || l_major <= EWA_MAGNIFY_VAR {
            // The whole footprint is smaller than a texel (sigma < 1/2):
            // magnification, where GL's bilinear is the reference.
            return (self.bilinear::<REP>(0, s, border, tc.u, tc.v), info);
        }
        let top = (self.n - 1) as f32;
        let lod = lod.clamp(0.0, top);
        let d0 = lod.floor();
        let t = lod - d0;
        let d0 = d0 as usize;
        let cov = [l_major, l_minor, ex, ey];
        let c0 = self.ewa_level::<REP>(d0, cov, s, border, tc);
        if t == 0.0 || d0 + 1 >= self.n {
            return (c0, info);
        }
        let c1 = self.ewa_level::<REP>(d0 + 1, cov, s, border, tc);
        (c0 + (c1 - c0) * t, info)
    }

    /// Gaussian-weighted sum over the texels of level `d`; `cov` holds the
    /// footprint's eigenvalues (level-0 texels^2) and major direction.
    fn ewa_level<const REP: bool>(
        &self,
        d: usize,
        cov: [f32; 4],
        s: &Sampler,
        border: Vec4,
        tc: &TexCoord2D,
    ) -> Vec4 {
        let l = &self.levels[d];
        let base = &self.levels[0];
        // Scale from level-0 texels to level-d texels, per axis.
        let kx = l.fw / base.fw;
        let ky = l.fh / base.fh;
        let [lmaj, lmin, ex, ey] = cov;
        // The target covariance, in level-d texels, less what the level's own
        // box prefilter already did (1/12 texel^2 per axis), kept wide enough
        // to be resolved by the texel grid.
        let min_var = EWA_MIN_VAR;
        // A level-d texel averages 2^d x 2^d texels of level 0: variance
        // (4^d - 1)/12 level-0 texel^2, (1 - 4^-d)/12 of its own.
        let mip_var = MIP_VAR * (1.0 - kx * ky);
        let r2 = EWA_R2;
        let s00 = ((lmaj * ex * ex + lmin * ey * ey) * kx * kx - mip_var).max(min_var);
        let s01 = (lmaj - lmin) * ex * ey * kx * ky;
        let s11 = ((lmaj * ey * ey + lmin * ex * ex) * ky * ky - mip_var).max(min_var);
        let mut det = s00 * s11 - s01 * s01;
        if det.is_nan() || det <= 0.0 {
            return self.bilinear::<REP>(d, s, border, tc.u, tc.v);
        }
        // Bound the work: the truncated ellipse covers pi R2 sqrt(det) texels.
        // Only a pyramid cut short (max_lod, or no levels) gets here with a
        // larger one; shrink it, trading blur for bounded time.
        let (mut s00, mut s01, mut s11) = (s00, s01, s11);
        let texels = std::f32::consts::PI * r2 * det.sqrt();
        if texels > EWA_MAX_TEXELS {
            let k = EWA_MAX_TEXELS / texels;
            s00 *= k;
            s01 *= k;
            s11 *= k;
            det *= k * k;
        }
        // Inverse covariance: the quadratic form Q(x) = x^T Sigma^-1 x.
        let qa = s11 / det;
        let qb = -2.0 * s01 / det;
        let qc = s00 / det;
        let cx = tc.u * l.fw - 0.5;
        let cy = tc.v * l.fh - 0.5;
        let hy = (r2 * s11).sqrt();
        let y0 = (cy - hy).ceil() as i32;
        let y1 = (cy + hy).floor() as i32;
        // Weights fall smoothly to zero at the cut-off.
        let tail = gauss(r2);
        let mut sum = Vec4::ZERO;
        let mut wsum = 0.0f32;
        for j in y0..=y1 {
            let dy = j as f32 - cy;
            // Solve qa dx^2 + qb dy dx + qc dy^2 <= r2 for dx.
            let bq = qb * dy;
            let cq = qc * dy * dy - r2;
            let disc = bq * bq - 4.0 * qa * cq;
            if disc < 0.0 {
                continue;
            }
            let sq = disc.sqrt();
            let xa = cx + (-bq - sq) / (2.0 * qa);
            let xb = cx + (-bq + sq) / (2.0 * qa);
            let i0 = xa.ceil() as i32;
            let i1 = xb.floor() as i32;
            for i in i0..=i1 {
                let dx = i as f32 - cx;
                let q = qa * dx * dx + qb * dx * dy + qc * dy * dy;
                let w = gauss(q) - tail;
                sum += self.texel(l, s, border, i, j) * w;
                wsum += w;
            }
        }
        if wsum > 0.0 {
            sum / wsum
        } else {
            self.bilinear::<REP>(d, s, border, tc.u, tc.v)
        }
    }
}

/// log2(x) for x > 0 from the exponent bits and a polynomial in the mantissa
/// (max error 2.2e-5, exact at powers of two, monotonic); -inf for 0,
/// NaN for NaN. Avoids a libm call per lookup.
#[inline(always)]
fn fast_log2(x: f32) -> f32 {
    if x.is_nan() || x <= 0.0 || x == f32::INFINITY {
        return if x == 0.0 {
            f32::NEG_INFINITY
        } else {
            x.log2()
        };
    }
    let bits = x.to_bits();
    let e = ((bits >> 23) & 0xff) as i32 - 127;
    if e == -127 {
        return x.log2(); // subnormal
    }
    // m in [1, 2); log2(m) = log2(1 + t) by a least-squares quintic with
    // p(0) = 0 and p(1) = 1.
    let m = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    let t = m - 1.0;
    let p = t
        * (1.441_740_3
            + t * (-0.707_770_2 + t * (0.412_344_2 + t * (-0.190_319_03 + t * 0.044_004_69))));
    e as f32 + p
}

/// n - 1 for a power of two n, else -1.
fn pow2_mask(n: u32) -> i32 {
    if n.is_power_of_two() {
        n as i32 - 1
    } else {
        -1
    }
}

/// `Wrap::Repeat` on an axis of `n` texels with its `pow2_mask`.
#[inline(always)]
fn repeat(i: i32, n: i32, mask: i32) -> usize {
    if mask >= 0 {
        (i & mask) as usize
    } else {
        i.rem_euclid(n) as usize
    }
}

/// Non-finite coordinates sample at 0 (their footprints are cleaned in `Footprint::new`).
#[inline(always)]
fn sanitize(tc: &TexCoord2D) -> TexCoord2D {
    let mut tc = *tc;
    if !tc.u.is_finite() {
        tc.u = 0.0;
    }
    if !tc.v.is_finite() {
        tc.v = 0.0;
    }
    tc
}

/// floor(x) as an integer and the fraction x - floor(x), without a libm call
/// (baseline x86-64 has no rounding instruction). Saturates beyond i32.
#[inline(always)]
fn floor_frac(x: f32) -> (i32, f32) {
    let i = trunc_i32(x);
    let i = i.wrapping_sub(((i as f32) > x) as i32);
    (i, x - i as f32)
}

/// x truncated toward zero; out of range or NaN gives i32::MIN (x86's
/// "integer indefinite") or saturates elsewhere. Either is safe: indices
/// are wrapped or clamped afterwards.
#[inline(always)]
fn trunc_i32(x: f32) -> i32 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: SSE is part of the x86-64 baseline; cvttss2si is defined
        // for every input.
        unsafe { std::arch::x86_64::_mm_cvttss_si32(std::arch::x86_64::_mm_set_ss(x)) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        x as i32
    }
}

/// Variance of GL's bilinear reconstruction filter (a tent), texel^2 per axis.
const RECON_VAR: f32 = 1.0 / 6.0;
/// Variance of a box over many texels, in units of its width^2.
const MIP_VAR: f32 = 1.0 / 12.0;
/// EWA picks the level where the footprint's minor standard deviation is this many texels.
const EWA_MINOR_SIGMA: f32 = 1.0;
/// Below this major variance (level-0 texel^2), EWA is magnification: bilinear.
const EWA_MAGNIFY_VAR: f32 = 0.25;
/// EWA truncates its Gaussian at Q = r^2 = this (3 standard deviations).
const EWA_R2: f32 = 9.0;
/// Smallest Gaussian variance EWA applies on a level (texel^2).
const EWA_MIN_VAR: f32 = 0.25;

/// Most texels one EWA level may visit (see `ewa_level`).
const EWA_MAX_TEXELS: f32 = 4096.0;

/// Largest anisotropy honoured, whatever the sampler asks for: bounds the
/// work of one lookup.
pub const MAX_ANISO_LIMIT: f32 = 64.0;

/// exp(-q/2), for q in [0, 4] (and beyond), accurate to about 1e-6 relative.
#[inline(always)]
fn gauss(q: f32) -> f32 {
    (-0.5 * q).exp()
}

impl<F: Format> SampleOne for Pyramid<'_, F> {
    fn sample_batch(&self, s: &Sampler, coords: &[TexCoord2D], out: &mut [Vec4], simd: bool) {
        self.sample_batch_stored(s, coords, out, simd);
        if F::SCALE != 1.0 {
            let len = coords.len().min(out.len());
            for o in &mut out[..len] {
                *o *= 1.0 / F::SCALE;
            }
        }
    }

    fn sample(&self, s: &Sampler, tc: TexCoord2D) -> (Vec4, LookupInfo) {
        let (c, info) = if s.wrap_u == Wrap::Repeat && s.wrap_v == Wrap::Repeat {
            self.one::<true>(s, tc)
        } else {
            self.one::<false>(s, tc)
        };
        (c * (1.0 / F::SCALE), info)
    }
}

impl<F: Format> Pyramid<'_, F> {
    /// The sampler's border colour, premultiplied, in stored units.
    fn border(s: &Sampler) -> Vec4 {
        let b = s.border;
        Vec4::new(b.x * b.w, b.y * b.w, b.z * b.w, b.w) * F::SCALE
    }

    /// [`SampleOne::sample_batch`] in stored units.
    fn sample_batch_stored(
        &self,
        s: &Sampler,
        coords: &[TexCoord2D],
        out: &mut [Vec4],
        simd: bool,
    ) {
        #[cfg(target_arch = "x86_64")]
        if simd && self.sample_batch_simd(s, coords, out) {
            return;
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = simd;
        if s.wrap_u == Wrap::Repeat && s.wrap_v == Wrap::Repeat {
            self.batch::<true>(s, coords, out)
        } else {
            self.batch::<false>(s, coords, out)
        }
    }

    /// The AVX2 path, if it handles this format and filter (see `simd`).
    #[cfg(target_arch = "x86_64")]
    fn sample_batch_simd(&self, s: &Sampler, coords: &[TexCoord2D], out: &mut [Vec4]) -> bool {
        let Some(l16) = self.fmt.linear16() else {
            return false;
        };
        let levels = &l16.levels()[..self.n];
        simd::sample_lin16(l16.texels(), levels, s, Self::border(s), coords, out)
    }

    fn batch<const REP: bool>(&self, s: &Sampler, coords: &[TexCoord2D], out: &mut [Vec4]) {
        // One loop per filter, so that each inlines its own path.
        let border = Self::border(s);
        let pairs = out.iter_mut().zip(coords.iter().map(sanitize));
        match s.filter {
            Filter::Nearest => pairs.for_each(|(o, tc)| *o = self.nearest(s, border, tc.u, tc.v)),
            Filter::Bilinear => {
                pairs.for_each(|(o, tc)| *o = self.bilinear::<REP>(0, s, border, tc.u, tc.v))
            }
            Filter::Trilinear => pairs.for_each(|(o, tc)| {
                let fp = Footprint::new(self.levels[0].fw, self.levels[0].fh, &tc);
                let lod = s.clamp_lod(0.5 * fast_log2(fp.rho2()));
                *o = self.trilinear_at::<REP>(lod, s, border, tc.u, tc.v)
            }),
            Filter::Fpa => pairs.for_each(|(o, tc)| {
                let fp = Footprint::new(self.levels[0].fw, self.levels[0].fh, &tc);
                *o = self.fpa::<REP>(&fp, s, border, &tc).0
            }),
            Filter::Ewa => pairs.for_each(|(o, tc)| {
                let fp = Footprint::new(self.levels[0].fw, self.levels[0].fh, &tc);
                *o = self.ewa::<REP>(&fp, s, border, &tc).0
            }),
        }
    }

    #[inline]
    fn one<const REP: bool>(&self, s: &Sampler, tc: TexCoord2D) -> (Vec4, LookupInfo) {
        let tc = sanitize(&tc);
        let border = Self::border(s);
        let one = LookupInfo {
            lod: 0.0,
            probes: 1.0,
        };
        match s.filter {
            Filter::Nearest => (self.nearest(s, border, tc.u, tc.v), one),
            Filter::Bilinear => (self.bilinear::<REP>(0, s, border, tc.u, tc.v), one),
            Filter::Trilinear => self.trilinear::<REP>(s, border, &tc),
            Filter::Fpa => {
                let fp = Footprint::new(self.levels[0].fw, self.levels[0].fh, &tc);
                self.fpa::<REP>(&fp, s, border, &tc)
            }
            Filter::Ewa => {
                let fp = Footprint::new(self.levels[0].fw, self.levels[0].fh, &tc);
                self.ewa::<REP>(&fp, s, border, &tc)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::ColorSpace;
    use crate::image::Image;
    use proptest::prelude::*;

    /// An f32 linear RGBA image from a function of the texel.
    fn image_fn(w: u32, h: u32, f: impl Fn(u32, u32) -> [f32; 4]) -> Image {
        let mut d = Vec::with_capacity((w * h * 4) as usize);
        for y in 0..h {
            for x in 0..w {
                d.extend_from_slice(&f(x, y));
            }
        }
        Image::new(w, h, 4, ColorSpace::Linear, TexelData::F32(d)).unwrap()
    }

    /// An independent, plain 2x2 box pyramid for power-of-two f32 images.
    fn box_pyramid(base: Image) -> MipPyramid {
        let mut levels = vec![base];
        loop {
            let prev = levels.last().unwrap();
            let (w, h) = (prev.width(), prev.height());
            if w == 1 && h == 1 {
                break;
            }
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let next = image_fn(nw, nh, |x, y| {
                let mut acc = [0.0f32; 4];
                let xs = if w > 1 { [2 * x, 2 * x + 1] } else { [0, 0] };
                let ys = if h > 1 { [2 * y, 2 * y + 1] } else { [0, 0] };
                for &yy in &ys {
                    for &xx in &xs {
                        let t = prev.texel(xx, yy);
                        for k in 0..4 {
                            acc[k] += 0.25 * t[k];
                        }
                    }
                }
                acc
            });
            levels.push(next);
        }
        MipPyramid::from_levels(levels).unwrap()
    }

    fn grey(v: f32) -> [f32; 4] {
        [v, v, v, 1.0]
    }

    /// 3x3 image whose texel (x, y) has red = x + 3 y (linear, exact in f32).
    fn three_by_three() -> MipPyramid {
        MipPyramid::single(image_fn(3, 3, |x, y| [(x + 3 * y) as f32, 0.0, 0.0, 1.0]))
    }

    /// An sRGB8 pyramid (RGB or RGBA) and the same texels decoded to linear f32.
    fn srgb8_and_f32_twins(channels: u8) -> (MipPyramid, MipPyramid) {
        let n = 64u32;
        let mut levels8 = Vec::new();
        let mut levels32 = Vec::new();
        let mut size = n;
        let mut seed = 7u32;
        loop {
            let mut d = Vec::new();
            for _ in 0..size * size * channels as u32 {
                seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                d.push((seed >> 24) as u8);
            }
            let lut = srgb8_decode_table();
            let f: Vec<f32> = d
                .iter()
                .enumerate()
                .map(|(i, &b)| {
                    if channels == 4 && i % 4 == 3 {
                        b as f32 / 255.0
                    } else {
                        lut[b as usize]
                    }
                })
                .collect();
            levels8.push(
                Image::new(size, size, channels, ColorSpace::Srgb, TexelData::U8(d)).unwrap(),
            );
            levels32.push(
                Image::new(size, size, channels, ColorSpace::Linear, TexelData::F32(f)).unwrap(),
            );
            if size == 1 {
                break;
            }
            size /= 2;
        }
        (
            MipPyramid::from_levels(levels8).unwrap(),
            MipPyramid::from_levels(levels32).unwrap(),
        )
    }

    #[test]
    fn srgb8_textures_filter_like_their_decoded_f32_twins() {
        for channels in [3u8, 4] {
            let (t8, t32) = srgb8_and_f32_twins(channels);
            let coords: Vec<TexCoord2D> = (0..203)
                .map(|k| {
                    let k = k as f32;
                    let s = (0.37 * k).sin().abs() * 0.3 + 0.001;
                    TexCoord2D {
                        u: 0.013 * k - 1.3,
                        v: 0.71 - 0.029 * k,
                        dudx: s * (0.1 * k).cos(),
                        dvdx: s * (0.1 * k).sin() * 0.2,
                        dudy: -0.05 * s * (0.3 * k).sin(),
                        dvdy: 0.08 * s,
                    }
                })
                .collect();
            for f in [Filter::Trilinear, Filter::Fpa] {
                let sampler = Sampler::new(f);
                let mut fast = vec![Vec4::ZERO; coords.len()];
                let mut reference = vec![Vec4::ZERO; coords.len()];
                sampler.sample_batch(&t8, &coords, &mut fast);
                sampler.sample_batch(&t32, &coords, &mut reference);
                for (k, (a, b)) in fast.iter().zip(&reference).enumerate() {
                    assert!(
                        (*a - *b).abs().max_element() < 2e-5,
                        "{f:?} C={channels} #{k}: {a} vs {b}"
                    );
                    // One-at-a-time agrees with the batch.
                    let one = sampler.sample(&t8, coords[k]);
                    assert!(
                        (one - *a).abs().max_element() < 2e-5,
                        "{f:?} single vs batch #{k}"
                    );
                }
            }
        }
    }

    /// A pyramid of random 8-bit texels with GL's level sizes for `w x h`.
    fn random_u8_pyramid(w: u32, h: u32, channels: u8, cs: ColorSpace, seed: u64) -> MipPyramid {
        let mut x = seed;
        let levels = MipPyramid::level_sizes(w, h)
            .into_iter()
            .map(|(lw, lh)| {
                let d = (0..lw * lh * channels as u32)
                    .map(|_| {
                        x ^= x << 13;
                        x ^= x >> 7;
                        x ^= x << 17;
                        (x >> 56) as u8
                    })
                    .collect();
                Image::new(lw, lh, channels, cs, TexelData::U8(d)).unwrap()
            })
            .collect();
        MipPyramid::from_levels(levels).unwrap()
    }

    #[test]
    fn simd_and_scalar_paths_agree_bit_for_bit() {
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as f32 / (1u64 << 24) as f32
        };
        let specials = [
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e30,
            -1e30,
            0.0,
            1e-40,
        ];
        let mut coords = Vec::new();
        for k in 0..1500 {
            let size = (rnd() * 16.0 - 12.0).exp2();
            let aniso = 1.0 + 20.0 * rnd() * rnd();
            let a = rnd() * std::f32::consts::TAU;
            let (c, s) = (a.cos(), a.sin());
            let mut tc = TexCoord2D {
                u: rnd() * 8.0 - 4.0,
                v: rnd() * 8.0 - 4.0,
                dudx: size * aniso * c,
                dvdx: size * aniso * s * (0.5 + rnd()),
                dudy: -size * s,
                dvdy: size * c,
            };
            match k % 10 {
                // Texel centres, edges and exact powers of two.
                0 => {
                    tc.u = (rnd() * 64.0).floor() / 64.0;
                    tc.dudx = 2f32.powi(-((k % 12) as i32));
                    tc.dvdx = 0.0;
                    tc.dudy = 0.0;
                    tc.dvdy = 0.0;
                }
                1 => {
                    tc.u = specials[k / 10 % specials.len()];
                    tc.dvdy = specials[k / 70 % specials.len()];
                }
                2 => tc = TexCoord2D::point(tc.u * 1e6, tc.v * 1e-6),
                _ => {}
            }
            coords.push(tc);
        }
        let textures = [
            (64, 64, 3, ColorSpace::Srgb),
            (64, 64, 4, ColorSpace::Srgb),
            (37, 23, 3, ColorSpace::Srgb),
            (23, 37, 4, ColorSpace::Linear),
            (100, 3, 3, ColorSpace::Linear),
            (1, 1, 3, ColorSpace::Srgb),
            (3, 1, 4, ColorSpace::Srgb),
        ];
        let mut checked = 0;
        for (i, &(w, h, ch, cs)) in textures.iter().enumerate() {
            let tex = random_u8_pyramid(w, h, ch, cs, 11 + i as u64);
            for f in [
                Filter::Nearest,
                Filter::Bilinear,
                Filter::Trilinear,
                Filter::Fpa,
            ] {
                for wu in Wrap::ALL {
                    for (j, wv) in Wrap::ALL.into_iter().enumerate() {
                        let mut s = Sampler::new(f);
                        s.wrap_u = wu;
                        s.wrap_v = wv;
                        s.border = Vec4::new(0.25, 0.5, 1.0, 0.75);
                        s.max_aniso = [16.0, 4.5, 64.0, 1.0][j];
                        s.lod_bias = [0.0, 0.0, -0.7, 1.3][j];
                        s.min_lod = [0.0, 0.5, -1.0, 0.0][j];
                        s.max_lod = [1000.0, 3.25, 1000.0, 2.0][j];
                        let mut fast = vec![Vec4::ZERO; coords.len()];
                        let mut slow = vec![Vec4::ZERO; coords.len()];
                        s.sample_batch(&tex, &coords, &mut fast);
                        s.sample_batch_with(&tex, &coords, &mut slow, false);
                        for (k, (a, b)) in fast.iter().zip(&slow).enumerate() {
                            let (a, b) = (
                                a.to_array().map(f32::to_bits),
                                b.to_array().map(f32::to_bits),
                            );
                            assert_eq!(
                                a, b,
                                "{w}x{h}x{ch} {f:?} {wu:?}/{wv:?} #{k} {:?}",
                                coords[k]
                            );
                        }
                        // Batches of every length agree too (padding, flushes).
                        for len in [1usize, 7, 9, 64] {
                            let mut part = vec![Vec4::ZERO; len];
                            s.sample_batch(&tex, &coords[100..100 + len], &mut part);
                            let bits = |v: &[Vec4]| {
                                v.iter()
                                    .map(|c| c.to_array().map(f32::to_bits))
                                    .collect::<Vec<_>>()
                            };
                            assert_eq!(bits(&part), bits(&slow[100..100 + len]));
                        }
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, textures.len() * 4 * 16);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_simd_path_runs_where_avx2_is_available() {
        let tex = random_u8_pyramid(64, 32, 3, ColorSpace::Srgb, 5);
        let s = Sampler::new(Filter::Trilinear).sanitized();
        let mut out = [Vec4::ZERO; 4];
        let coords = [TexCoord2D::point(0.3, 0.7); 4];
        let pyr = Pyramid::from_linear16(tex.linear16().expect("8-bit RGB has a copy"));
        let ran = pyr.sample_batch_simd(&s, &coords, &mut out);
        assert_eq!(ran, simd::enabled());
        assert_eq!(simd::enabled(), is_x86_feature_detected!("avx2"));
        // Formats it does not handle fall back.
        let grey = random_u8_pyramid(8, 8, 1, ColorSpace::Srgb, 5);
        assert!(grey.linear16().is_none());
        let pyr = Pyramid::new(&grey, U8::<1, true>::new());
        assert!(!pyr.sample_batch_simd(&s, &coords, &mut out));
        let mut ewa = s;
        ewa.filter = Filter::Ewa;
        let pyr = Pyramid::from_linear16(tex.linear16().expect("8-bit RGB has a copy"));
        assert!(!pyr.sample_batch_simd(&ewa, &coords, &mut out));
    }

    #[test]
    fn fast_log2_is_close_exact_at_powers_of_two_and_monotonic() {
        let mut prev = f32::NEG_INFINITY;
        for i in 0..200_000 {
            let x = (i as f32 * 1e-4 - 10.0).exp2();
            let (a, b) = (fast_log2(x), x.log2());
            assert!((a - b).abs() < 5e-5, "{x}: {a} vs {b}");
            assert!(a >= prev, "not monotonic at {x}");
            prev = a;
        }
        for k in -20..20 {
            assert_eq!(fast_log2((k as f32).exp2()), k as f32);
        }
        assert_eq!(fast_log2(0.0), f32::NEG_INFINITY);
    }

    #[test]
    fn wrap_indices_on_a_3_texel_axis() {
        let n = 3;
        let r: Vec<_> = (-4..7).map(|i| Wrap::Repeat.texel_index(i, n)).collect();
        assert_eq!(r, [2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0].map(Some));
        let m: Vec<_> = (-4..7)
            .map(|i| Wrap::MirroredRepeat.texel_index(i, n))
            .collect();
        // ... 2 1 0 | 0 1 2 | 2 1 0 | 0 ...
        assert_eq!(m, [2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0].map(Some));
        let c: Vec<_> = (-2..5)
            .map(|i| Wrap::ClampToEdge.texel_index(i, n))
            .collect();
        assert_eq!(c, [0, 0, 0, 1, 2, 2, 2].map(Some));
        let b: Vec<_> = (-2..5)
            .map(|i| Wrap::ClampToBorder.texel_index(i, n))
            .collect();
        assert_eq!(b, [None, None, Some(0), Some(1), Some(2), None, None]);
        // Power-of-two fast path agrees with the general rule.
        for i in -20..20 {
            assert_eq!(Wrap::Repeat.texel_index(i, 4), Some(i.rem_euclid(4)));
        }
    }

    #[test]
    fn each_wrap_mode_at_the_edges_of_a_3x3_image() {
        let tex = three_by_three();
        let red = |s: Sampler, u: f32, v: f32| s.sample(&tex, TexCoord2D::point(u, v)).x;
        let bil = Sampler::new(Filter::Bilinear);
        // u = 0 lies halfway between texel column -1 and column 0; v at row 1's centre.
        let v = 1.5 / 3.0;
        // Repeat: column -1 is column 2: (5 + 3) / 2.
        assert_eq!(red(bil.with_wrap(Wrap::Repeat), 0.0, v), 4.0);
        // Mirror: column -1 is column 0.
        assert_eq!(red(bil.with_wrap(Wrap::MirroredRepeat), 0.0, v), 3.0);
        // Clamp: column 0.
        assert_eq!(red(bil.with_wrap(Wrap::ClampToEdge), 0.0, v), 3.0);
        // Border (red 10, alpha 1): (10 + 3) / 2.
        let mut b = bil.with_wrap(Wrap::ClampToBorder);
        b.border = Vec4::new(10.0, 0.0, 0.0, 1.0);
        assert_eq!(red(b, 0.0, v), 6.5);
        // The far edge u = 1: between column 2 and column 3.
        assert_eq!(red(bil.with_wrap(Wrap::Repeat), 1.0, v), 4.0); // (5 + 3) / 2
        assert_eq!(red(bil.with_wrap(Wrap::MirroredRepeat), 1.0, v), 5.0);
        assert_eq!(red(bil.with_wrap(Wrap::ClampToEdge), 1.0, v), 5.0);
        assert_eq!(red(b, 1.0, v), 7.5);
        // Corners: u = v = 0 with repeat averages texels (2,2), (0,2), (2,0), (0,0).
        assert_eq!(red(bil, 0.0, 0.0), (8.0 + 6.0 + 2.0 + 0.0) / 4.0);
        // Nearest picks floor(u * 3) after wrapping.
        let near = Sampler::new(Filter::Nearest);
        assert_eq!(red(near, -0.1, 0.0), 2.0);
        assert_eq!(red(near.with_wrap(Wrap::MirroredRepeat), -0.1, 0.0), 0.0);
        assert_eq!(red(near.with_wrap(Wrap::ClampToEdge), 1.7, 0.9), 8.0);
        let mut nb = near.with_wrap(Wrap::ClampToBorder);
        nb.border = Vec4::new(0.25, 0.0, 0.0, 0.5);
        // Border is premultiplied on output.
        assert_eq!(
            nb.sample(&tex, TexCoord2D::point(1.2, 0.5)),
            Vec4::new(0.125, 0.0, 0.0, 0.5)
        );
    }

    #[test]
    fn bilinear_uses_gl_texel_centres() {
        let tex = three_by_three();
        let s = Sampler::new(Filter::Bilinear);
        // Texel centre (1,1) -> exactly texel value 4.
        assert_eq!(
            s.sample(&tex, TexCoord2D::point(1.5 / 3.0, 1.5 / 3.0)).x,
            4.0
        );
        // A quarter of the way from centre (0,0) to centre (1,0) -> 0.25.
        let r = s.sample(&tex, TexCoord2D::point(0.75 / 3.0, 0.5 / 3.0)).x;
        assert!((r - 0.25).abs() < 1e-6, "{r}");
    }

    #[test]
    fn alpha_is_premultiplied_before_filtering() {
        // Transparent red next to opaque green: halfway, colour is half green, no red.
        let tex = MipPyramid::single(image_fn(2, 1, |x, _| {
            if x == 0 {
                [1.0, 0.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0, 1.0]
            }
        }));
        let s = Sampler::new(Filter::Bilinear).with_wrap(Wrap::ClampToEdge);
        let c = s.sample(&tex, TexCoord2D::point(0.5, 0.5));
        assert_eq!(c, Vec4::new(0.0, 0.5, 0.0, 0.5));
    }

    #[test]
    fn srgb8_textures_are_decoded_before_filtering() {
        // Codes 0 and 255 average to linear 0.5, not to code 128 (0.2158 linear).
        let img = Image::new(
            2,
            1,
            3,
            ColorSpace::Srgb,
            TexelData::U8(vec![0, 0, 0, 255, 255, 255]),
        )
        .unwrap();
        let tex = MipPyramid::single(img);
        let s = Sampler::new(Filter::Bilinear).with_wrap(Wrap::ClampToEdge);
        let c = s.sample(&tex, TexCoord2D::point(0.5, 0.5));
        assert_eq!(c, Vec4::new(0.5, 0.5, 0.5, 1.0));
        // Same bytes declared linear: 0.5 too, by a different route (255/255 / 2).
        let img = Image::new(2, 1, 1, ColorSpace::Linear, TexelData::U8(vec![0, 51])).unwrap();
        let c = Sampler::new(Filter::Bilinear)
            .with_wrap(Wrap::ClampToEdge)
            .sample(&MipPyramid::single(img), TexCoord2D::point(0.5, 0.5));
        assert!((c.x - 0.1).abs() < 1e-7 && c.w == 1.0);
    }

    #[test]
    fn sixteen_bit_textures_are_normalised_and_decoded() {
        let s = Sampler::new(Filter::Bilinear).with_wrap(Wrap::ClampToEdge);
        let at = TexCoord2D::point(0.5, 0.5);
        let lin = Image::new(2, 1, 1, ColorSpace::Linear, TexelData::U16(vec![0, 65535])).unwrap();
        assert_eq!(
            s.sample(&MipPyramid::single(lin), at),
            Vec4::new(0.5, 0.5, 0.5, 1.0)
        );
        // sRGB 16-bit: code 65535 decodes to 1, 0 to 0; grey + alpha premultiplies.
        let la = Image::new(
            1,
            1,
            2,
            ColorSpace::Srgb,
            TexelData::U16(vec![32768, 32768]),
        )
        .unwrap();
        let c = s.sample(&MipPyramid::single(la), at);
        let g = crate::color::srgb_to_linear(32768.0 / 65535.0) * (32768.0 / 65535.0);
        assert!(
            (c - Vec4::new(g, g, g, 32768.0 / 65535.0))
                .abs()
                .max_element()
                < 1e-6,
            "{c}"
        );
    }

    fn checker(n: u32, check: u32) -> MipPyramid {
        box_pyramid(image_fn(n, n, |x, y| {
            grey((x / check + y / check).is_multiple_of(2) as u32 as f32)
        }))
    }

    #[test]
    fn trilinear_at_an_integer_lod_equals_bilinear_on_that_level() {
        let tex = box_pyramid(image_fn(64, 64, |x, y| {
            grey(((x * 7 + y * 13) % 17) as f32 / 16.0)
        }));
        for d in 0..6u32 {
            let scale = (1u32 << d) as f32 / 64.0; // rho = 2^d texels
            for k in 0..20 {
                let u = 0.013 + 0.047 * k as f32;
                let v = 0.71 - 0.031 * k as f32;
                let tc = TexCoord2D {
                    u,
                    v,
                    dudx: scale,
                    dvdy: scale,
                    ..Default::default()
                };
                let tri = Sampler::new(Filter::Trilinear).sample(&tex, tc);
                let level = MipPyramid::single(tex.levels()[d as usize].clone());
                let bil = Sampler::new(Filter::Bilinear).sample(&level, TexCoord2D::point(u, v));
                assert!(
                    (tri - bil).abs().max_element() < 1e-6,
                    "level {d}: {tri} vs {bil}"
                );
            }
        }
    }

    #[test]
    fn fpa_with_an_isotropic_footprint_equals_trilinear() {
        let tex = checker(128, 4);
        for k in 0..50 {
            let s = 0.5 + 0.37 * k as f32; // texels
            let (c, sn) = ((k as f32 * 0.3).cos(), (k as f32 * 0.3).sin());
            let tc = TexCoord2D {
                u: 0.1 + 0.017 * k as f32,
                v: 0.3 + 0.011 * k as f32,
                dudx: s * c / 128.0,
                dvdx: s * sn / 128.0,
                dudy: -s * sn / 128.0,
                dvdy: s * c / 128.0,
            };
            let fpa = Sampler::new(Filter::Fpa).sample(&tex, tc);
            let tri = Sampler::new(Filter::Trilinear).sample(&tex, tc);
            assert!(
                (fpa - tri).abs().max_element() < 1e-5,
                "k {k}: {fpa} vs {tri}"
            );
        }
    }

    /// Box average of the bilinear level-0 texture over the pixel's
    /// parallelogram, by a dense stratified sum.
    fn box_truth(tex: &MipPyramid, tc: &TexCoord2D) -> f32 {
        let n = 48;
        let bil = Sampler::new(Filter::Bilinear);
        let mut acc = 0.0;
        for i in 0..n {
            for j in 0..n {
                let sx = (i as f32 + 0.5) / n as f32 - 0.5;
                let sy = (j as f32 + 0.5) / n as f32 - 0.5;
                let p = TexCoord2D::point(
                    tc.u + sx * tc.dudx + sy * tc.dudy,
                    tc.v + sx * tc.dvdx + sy * tc.dvdy,
                );
                acc += bil.sample(tex, p).x;
            }
        }
        acc / (n * n) as f32
    }

    #[test]
    fn fpa_and_ewa_approach_the_box_average_of_a_long_footprint_better_than_trilinear() {
        let n = 256u32;
        let tex = checker(n, 4);
        let texel = 1.0 / n as f32;
        let mut err = [0.0f64; 3];
        let filters = [Filter::Trilinear, Filter::Fpa, Filter::Ewa];
        for k in 0..200 {
            let angle = 0.2 + 0.013 * k as f32;
            let (c, s) = (angle.cos(), angle.sin());
            // 12 texels along the major axis, 1.5 across: aniso 8.
            let tc = TexCoord2D {
                u: 0.123 + 0.0371 * k as f32,
                v: 0.437 + 0.0173 * k as f32,
                dudx: 12.0 * c * texel,
                dvdx: 12.0 * s * texel,
                dudy: -1.5 * s * texel,
                dvdy: 1.5 * c * texel,
            };
            let truth = box_truth(&tex, &tc);
            for (e, f) in err.iter_mut().zip(filters) {
                let got = Sampler::new(f).sample(&tex, tc).x;
                *e += ((got - truth) as f64).powi(2);
            }
        }
        let [tri, fpa, ewa] = err.map(|e| (e / 200.0).sqrt());
        assert!(fpa < 0.6 * tri, "fpa rms {fpa} vs trilinear {tri}");
        assert!(ewa < 0.6 * tri, "ewa rms {ewa} vs trilinear {tri}");
    }

    #[test]
    fn lookup_info_reports_levels_and_probes() {
        let tex = checker(256, 4);
        let t = 1.0 / 256.0;
        let tc = TexCoord2D {
            u: 0.3,
            v: 0.3,
            dudx: 32.0 * t,
            dvdy: 4.0 * t,
            ..Default::default()
        };
        let (_, tri) = Sampler::new(Filter::Trilinear).sample_with_info(&tex, tc);
        assert_eq!(tri.lod, 5.0);
        let (_, fpa) = Sampler::new(Filter::Fpa).sample_with_info(&tex, tc);
        assert_eq!((fpa.lod, fpa.probes), (2.0, 8.0));
        let mut capped = Sampler::new(Filter::Fpa);
        capped.max_aniso = 4.0;
        let (_, fpa4) = capped.sample_with_info(&tex, tc);
        assert_eq!((fpa4.lod, fpa4.probes), (3.0, 4.0));
    }

    #[test]
    fn garbage_coordinates_do_not_panic() {
        let tex = checker(16, 2);
        let bad = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, -1e30, 0.0];
        for f in Filter::ALL {
            for w in Wrap::ALL {
                let mut s = Sampler::new(f).with_wrap(w);
                s.max_aniso = f32::NAN;
                for &a in &bad {
                    for &b in &bad {
                        let tc = TexCoord2D {
                            u: a,
                            v: 0.5,
                            dudx: b,
                            dvdx: a,
                            dudy: 0.01,
                            dvdy: b,
                        };
                        let c = s.sample(&tex, tc);
                        assert!(c.is_finite(), "{f:?} {w:?} {tc:?} -> {c}");
                    }
                }
            }
        }
    }

    fn arb_footprint() -> impl Strategy<Value = TexCoord2D> {
        (
            -3.0f32..3.0,
            -3.0f32..3.0,
            prop::array::uniform4(-0.5f32..0.5),
            -12.0f32..0.0,
        )
            .prop_map(|(u, v, d, e)| {
                let s = e.exp2();
                TexCoord2D {
                    u,
                    v,
                    dudx: d[0] * s,
                    dvdx: d[1] * s,
                    dudy: d[2] * s,
                    dvdy: d[3] * s,
                }
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        #[test]
        fn a_constant_texture_samples_to_its_constant(tc in arb_footprint(), c in 0.0f32..1.0) {
            let tex = box_pyramid(image_fn(32, 16, |_, _| [c, 0.5 * c, 1.0 - c, 1.0]));
            let want = Vec4::new(c, 0.5 * c, 1.0 - c, 1.0);
            for f in Filter::ALL {
                for w in [Wrap::Repeat, Wrap::MirroredRepeat, Wrap::ClampToEdge] {
                    let got = Sampler::new(f).with_wrap(w).sample(&tex, tc);
                    prop_assert!((got - want).abs().max_element() < 2e-5, "{:?} {:?}: {} vs {}", f, w, got, want);
                }
            }
        }

        #[test]
        fn the_level_never_decreases_as_the_footprint_grows(tc in arb_footprint(), k in 1.0f32..8.0) {
            let tex = checker(64, 2);
            let bigger = TexCoord2D { dudx: tc.dudx * k, dvdx: tc.dvdx * k, dudy: tc.dudy * k, dvdy: tc.dvdy * k, ..tc };
            for f in [Filter::Trilinear, Filter::Fpa, Filter::Ewa] {
                let s = Sampler::new(f);
                let (_, a) = s.sample_with_info(&tex, tc);
                let (_, b) = s.sample_with_info(&tex, bigger);
                prop_assert!(b.lod >= a.lod - 1e-5, "{:?}: {} then {}", f, a.lod, b.lod);
            }
        }
    }
}
