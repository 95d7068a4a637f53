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
//!
//! # Where is what
//!
//! - here: [`MipPyramid`], [`MipOptions`] and the building loop;
//! - `kernels`: [`MipKernel`] and the taps along one axis (box, the odd-side
//!   rule, Kaiser, Lanczos, the wrap rule);
//! - `reduce`: one level from the one above (general and fast paths);
//! - `samples`: decoding stored samples to linear and encoding them back;
//! - `coverage`: alpha coverage.
//!
//! The sampler's 16-bit copy of 8-bit colour pyramids is the sampler's
//! (`crate::sampler`); the pyramid only keeps it.

mod coverage;
mod kernels;
mod reduce;
mod samples;

pub use kernels::MipKernel;

use crate::error::{Error, Result};
use crate::image::{Image, SampleFormat};
use crate::sampling::Wrap;
use coverage::{alpha_coverage, scale_alpha_to_coverage};
use reduce::reduce;
use std::any::Any;
use std::sync::{Arc, OnceLock};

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
/// premultiplied linear RGBA in 16 bits per channel
/// ([`Linear16`](crate::sampler::formats::Linear16)).
///
/// A pyramid opened from a tiled file through a [`TextureCache`]
/// ([`MipPyramid::open_cached`]) holds no levels: the sampler reads its
/// tiles through the cache. [`MipPyramid::levels`] then reads every level
/// whole, once, for the uses that need them (see there).
#[derive(Clone)]
pub struct MipPyramid {
    levels: Vec<Image>,
    /// The file, for a pyramid read through a texture cache.
    tiled: Option<Arc<dyn ExternalLevels>>,
    derived: OnceLock<Derived>,
    /// The `area` filter's prefix sums, made only for pyramids it samples.
    area: OnceLock<Derived>,
}

/// What the sampler derives from the levels (its 16-bit copy), made once
/// and shared by clones. Opaque here, so that the pyramid does not depend on
/// the sampler; the sampler's side is `crate::sampler::formats`.
type Derived = Option<Arc<dyn Any + Send + Sync>>;

impl PartialEq for MipPyramid {
    /// Pyramids are equal when their levels are (the sampling copy follows from them).
    fn eq(&self, other: &MipPyramid) -> bool {
        self.levels() == other.levels()
    }
}

impl std::fmt::Debug for MipPyramid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MipPyramid")
            .field("levels", &self.levels)
            .finish_non_exhaustive()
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
            tiled: None,
            derived: OnceLock::new(),
            area: OnceLock::new(),
        }
    }

    /// What `make` derives from the levels, made on the first call and kept:
    /// later calls return the kept value, whatever their `make` (None if it
    /// is not a `T`, or if `make` gave None).
    pub(crate) fn derived<T: Any + Send + Sync>(
        &self,
        make: impl FnOnce(&[Image]) -> Option<T>,
    ) -> Option<&T> {
        self.derived
            .get_or_init(|| make(&self.levels).map(|v| Arc::new(v) as Arc<dyn Any + Send + Sync>))
            .as_deref()
            .and_then(|d| d.downcast_ref())
    }

    /// Like [`MipPyramid::derived`], for the second thing the sampler
    /// derives: the `area` filter's tables, made only when that filter is used.
    pub(crate) fn derived_area<T: Any + Send + Sync>(
        &self,
        make: impl FnOnce() -> Option<T>,
    ) -> Option<&T> {
        self.area
            .get_or_init(|| make().map(|v| Arc::new(v) as Arc<dyn Any + Send + Sync>))
            .as_deref()
            .and_then(|d| d.downcast_ref())
    }

    /// Whether the `area` filter's tables have been made (see `derived_area`).
    pub(crate) fn area_tables_made(&self) -> Option<&(dyn Any + Send + Sync)> {
        self.area.get().and_then(|d| d.as_deref())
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
    ///
    /// A pyramid read through a texture cache reads them all, whole, on the
    /// first call, outside the cache's cap (the sampler never needs them;
    /// the `area` filter's tables, alpha checks, contact sheets and the like
    /// do). If that fails (the file's level 0 over its size limit, or a tile
    /// that cannot be read), each level is a black one of its size when it
    /// fits in the limit, or a single 1x1 level, and the error is kept for
    /// [`MipPyramid::take_error`] (the renderer fails with it).
    pub fn levels(&self) -> &[Image] {
        match &self.tiled {
            Some(t) => t.whole(),
            None => &self.levels,
        }
    }

    /// [`MipPyramid::levels`], or the error met reading them.
    pub fn try_levels(&self) -> Result<&[Image]> {
        let levels = self.levels();
        match self.take_error() {
            Some(e) => Err(e),
            None => Ok(levels),
        }
    }

    /// Level 0 (for a pyramid read through a texture cache, see
    /// [`MipPyramid::levels`]).
    pub fn base(&self) -> &Image {
        &self.levels()[0]
    }

    /// Level 0's width in texels (without reading a cached pyramid's levels).
    pub fn width(&self) -> u32 {
        match &self.tiled {
            Some(t) => t.header().0,
            None => self.levels[0].width(),
        }
    }

    /// Level 0's height in texels.
    pub fn height(&self) -> u32 {
        match &self.tiled {
            Some(t) => t.header().1,
            None => self.levels[0].height(),
        }
    }

    /// Samples per texel.
    pub fn channels(&self) -> u8 {
        match &self.tiled {
            Some(t) => t.header().2,
            None => self.levels[0].channels(),
        }
    }

    /// The sample format (a cached pyramid's is 32-bit float).
    pub fn format(&self) -> SampleFormat {
        match &self.tiled {
            Some(_) => SampleFormat::F32,
            None => self.levels[0].format(),
        }
    }

    /// The colour space (a cached pyramid's is linear).
    pub fn color_space(&self) -> crate::color::ColorSpace {
        match &self.tiled {
            Some(_) => crate::color::ColorSpace::Linear,
            None => self.levels[0].color_space(),
        }
    }

    /// Number of levels.
    pub fn level_count(&self) -> usize {
        match &self.tiled {
            Some(t) => t.sizes().len(),
            None => self.levels.len(),
        }
    }

    /// The size of each level, level 0 first.
    pub fn sizes(&self) -> Vec<(u32, u32)> {
        match &self.tiled {
            Some(t) => t.sizes(),
            None => self
                .levels
                .iter()
                .map(|l| (l.width(), l.height()))
                .collect(),
        }
    }

    /// Bytes of texel storage held in memory: all levels, or for a pyramid
    /// read through a texture cache, its resident tiles (and its whole
    /// levels, once read).
    pub fn byte_size(&self) -> usize {
        match &self.tiled {
            Some(t) => t.byte_size(),
            None => self.levels.iter().map(Image::byte_size).sum(),
        }
    }

    /// Whether the pyramid is read through a texture cache.
    pub fn is_cached(&self) -> bool {
        self.tiled.is_some()
    }

    /// For a UDIM set: the warning about lookups in tiles with no file since
    /// the last call (the renderer collects them in `Rendered::warnings`).
    pub fn take_warning(&self) -> Option<String> {
        self.tiled.as_ref().and_then(|t| t.take_warning())
    }

    /// The files a pyramid read through a texture cache reads: its file, or
    /// a UDIM set's tiles (empty for a pyramid in memory).
    pub fn source_files(&self) -> Vec<std::path::PathBuf> {
        self.tiled.as_ref().map_or_else(Vec::new, |t| t.files())
    }

    /// The file of a pyramid read through a texture cache.
    pub fn cached_path(&self) -> Option<&std::path::Path> {
        self.tiled.as_ref().map(|t| t.path())
    }

    /// For a pyramid read through a texture cache: the first error met
    /// reading its tiles since the last call (a render that met one fails
    /// with it). Always None for a pyramid in memory.
    pub fn take_error(&self) -> Option<Error> {
        self.tiled.as_ref().and_then(|t| t.take_error())
    }

    /// The levels kept outside, for a pyramid read through a texture cache.
    pub(crate) fn external(&self) -> Option<&dyn ExternalLevels> {
        self.tiled.as_deref()
    }

    /// A pyramid whose levels are `external`'s.
    pub(crate) fn from_external(external: Arc<dyn ExternalLevels>) -> MipPyramid {
        MipPyramid {
            levels: Vec::new(),
            tiled: Some(external),
            derived: OnceLock::new(),
            area: OnceLock::new(),
        }
    }
}

/// Levels kept outside the pyramid: a tiled file read through a texture
/// cache (`crate::tiled`, which implements this; the sampler finds its
/// tiles through `as_any`).
pub(crate) trait ExternalLevels: Send + Sync {
    /// Level 0's size and channels.
    fn header(&self) -> (u32, u32, u8);
    /// Every level's size, level 0 first.
    fn sizes(&self) -> Vec<(u32, u32)>;
    /// Every level, read whole on the first call (see [`MipPyramid::levels`]).
    fn whole(&self) -> &[Image];
    /// Bytes held in memory.
    fn byte_size(&self) -> usize;
    /// The first error met reading the levels, taken.
    fn take_error(&self) -> Option<Error>;
    /// A warning about the lookups since the last call, taken.
    fn take_warning(&self) -> Option<String> {
        None
    }
    /// The file (a UDIM set's pattern).
    fn path(&self) -> &std::path::Path;
    /// The files read (a UDIM set's tiles).
    fn files(&self) -> Vec<std::path::PathBuf> {
        vec![self.path().to_path_buf()]
    }
    /// The implementation, for the sampler.
    fn as_any(&self) -> &dyn Any;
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
        let mut next = reduce(prev, w, h, options.kernel, options.wrap, allow_fast);
        if let Some((t, target)) = coverage {
            scale_alpha_to_coverage(&mut next, t, target);
        }
        levels.push(next);
    }
    Ok(MipPyramid::with_levels(levels))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::color::ColorSpace;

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
}
