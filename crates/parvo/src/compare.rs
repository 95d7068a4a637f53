//! Image comparison: PSNR (sRGB and linear), SSIM, maximum error and error
//! heat maps on 8-bit RGB(A) buffers, over a pixel mask.
//!
//! The definitions follow the PSNR protocol of the benchmark scenes
//! (`SCENES.md`):
//!
//! - `psnr_srgb` = 10 log10(1 / MSE) with MSE the mean of (a − b)² over the
//!   R, G and B samples of the masked pixels, on the sRGB-encoded values
//!   v / 255 (peak 1);
//! - `psnr_linear` is the same on `srgb_to_linear(v / 255)` (peak 1);
//! - alpha is ignored; identical images give `f64::INFINITY`.
//!
//! SSIM is the definition of Wang, Bovik, Sheikh and Simoncelli (2004),
//! "Image quality assessment: from error visibility to structural
//! similarity": per window, `((2 μa μb + C1)(2 σab + C2)) / ((μa² + μb² + C1)(σa² + σb² + C2))`
//! with `C1 = (0.01 L)²`, `C2 = (0.03 L)²`, `L = 1`, on the sRGB-encoded values
//! v / 255 of each of R, G and B separately. The default window is their
//! circular-symmetric Gaussian, 11 × 11, σ = 1.5, normalised to sum 1
//! ([`SsimWindow::Gaussian11`]); an 8 × 8 uniform window is also available
//! ([`SsimWindow::Box8`]). Moments are population (weighted) moments, as in
//! the authors' reference code. The result is the mean of the SSIM map over
//! every window position (stride 1) that lies entirely inside the image and
//! inside the mask, averaged over the three channels. With [`Mask::All`]
//! this is what scikit-image's `structural_similarity(a, b, channel_axis=2,
//! data_range=1, gaussian_weights=True, sigma=1.5,
//! use_sample_covariance=False)` computes (checked to 1e-15 on 1080p
//! images).
//!
//! Masks: [`Mask::Covered`] keeps the pixels whose four corners all cast
//! rays that hit a scene's triangles, computed for any W × H with the inverse
//! of the scene camera's `P · V`. With plane_grazing's camera and plane it is
//! the mask of `SCENES.md` (1,334,400 pixels, rows 385..1079, at
//! 1920 × 1080), optionally cut to a band ([`Band`]).

use crate::camera::Camera;
use crate::color::{heat_ramp, ColorSpace};
use crate::error::{Error, Result};
use crate::image::{Image, TexelData};
use glam::{DVec3, DVec4};
use rayon::prelude::*;
use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

// ---------------------------------------------------------------- inputs

/// A borrowed 8-bit RGB or RGBA image: `width × height` pixels of
/// `channels` (3 or 4) bytes, row-major, row 0 = top. Alpha is ignored by
/// every metric.
#[derive(Clone, Copy, Debug)]
pub struct Rgb8View<'a> {
    width: u32,
    height: u32,
    channels: u8,
    data: &'a [u8],
}

impl<'a> Rgb8View<'a> {
    /// A view of `data`; checks the channel count (3 or 4) and the length.
    pub fn new(width: u32, height: u32, channels: u8, data: &'a [u8]) -> Result<Self> {
        if channels != 3 && channels != 4 {
            return Err(Error::Parameter(format!(
                "{channels} channels: comparison expects RGB (3) or RGBA (4)"
            )));
        }
        crate::image::check_layout(width, height, channels, data.len(), "bytes")?;
        Ok(Rgb8View {
            width,
            height,
            channels,
            data,
        })
    }

    /// A view of an 8-bit RGB or RGBA [`Image`]; other images must be
    /// converted first with [`image_to_rgb8`].
    pub fn from_image(image: &'a Image) -> Result<Self> {
        match image.data() {
            TexelData::U8(d) if image.channels() >= 3 => {
                Rgb8View::new(image.width(), image.height(), image.channels(), d)
            }
            _ => Err(Error::Parameter(format!(
                "{}-channel {:?} image: comparison views need 8-bit RGB(A); convert with image_to_rgb8",
                image.channels(),
                image.format()
            ))),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Bytes per pixel (3 or 4).
    pub fn channels(&self) -> u8 {
        self.channels
    }

    /// The R, G, B bytes of row `y`, pixel by pixel (`channels` apart).
    fn row(&self, y: u32) -> &'a [u8] {
        let stride = self.width as usize * self.channels as usize;
        let start = y as usize * stride;
        &self.data[start..start + stride]
    }
}

/// Converts any [`Image`] to 8-bit RGB (3 channels, row 0 first), the form
/// the comparison metrics work on.
///
/// Integer samples keep their stored code values (U16 is rescaled to 8 bits
/// with rounding), whatever the colour space; F32 samples are encoded to
/// 8 bits the way a PNG would be written: with the sRGB curve when the image
/// is linear, with `floor(255 c + 0.5)` when it is already sRGB-encoded.
/// Grey is replicated to R, G and B; alpha is dropped.
pub fn image_to_rgb8(image: &Image) -> Vec<u8> {
    let c = image.channels() as usize;
    let n = image.width() as usize * image.height() as usize;
    let to8: Box<dyn Fn(usize) -> u8 + '_> = match image.data() {
        TexelData::U8(d) => Box::new(move |i| d[i]),
        TexelData::U16(d) => Box::new(move |i| ((d[i] as u32 * 255 + 32767) / 65535) as u8),
        TexelData::F32(d) => match image.color_space() {
            ColorSpace::Linear => Box::new(move |i| crate::color::linear_to_srgb8(d[i])),
            ColorSpace::Srgb => Box::new(move |i| crate::color::unorm8(d[i])),
        },
    };
    let mut out = Vec::with_capacity(n * 3);
    for p in 0..n {
        let base = p * c;
        match c {
            1 | 2 => {
                let g = to8(base);
                out.extend_from_slice(&[g, g, g]);
            }
            _ => out.extend_from_slice(&[to8(base), to8(base + 1), to8(base + 2)]),
        }
    }
    out
}

// ---------------------------------------------------------------- masks

/// A depth band of the `plane_grazing` mask (rows as fractions of the image
/// height H, as `SCENES.md` states them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Band {
    /// Rows from the first masked row to 0.42 H − 1 (385..453 at 1080).
    Far,
    /// Rows 0.42 H to 0.60 H − 1 (454..647 at 1080).
    Mid,
    /// Rows 0.60 H to H − 1 (648..1079 at 1080).
    Near,
}

impl Band {
    /// All bands, far to near.
    pub const ALL: [Band; 3] = [Band::Far, Band::Mid, Band::Near];

    /// The band's name: `far`, `mid` or `near`.
    pub fn name(self) -> &'static str {
        match self {
            Band::Far => "far",
            Band::Mid => "mid",
            Band::Near => "near",
        }
    }

    /// The rows `[start, end)` that the band allows at height `h` (before
    /// intersecting with the plane mask). A row j belongs to the band whose
    /// fractions bracket it: `0.42 H ≤ j < 0.60 H` is mid, and so on; the
    /// bounds are computed in integers, `ceil(42 H / 100)` and `ceil(60 H / 100)`.
    pub fn row_range(self, h: u32) -> (u32, u32) {
        let split = |percent: u64| (percent * h as u64).div_ceil(100) as u32;
        match self {
            Band::Far => (0, split(42)),
            Band::Mid => (split(42), split(60)),
            Band::Near => (split(60), h),
        }
    }
}

impl FromStr for Band {
    type Err = Error;
    fn from_str(s: &str) -> Result<Band> {
        match s {
            "far" => Ok(Band::Far),
            "mid" => Ok(Band::Mid),
            "near" => Ok(Band::Near),
            _ => Err(Error::Parameter(format!(
                "band {s:?}: expected far, mid or near"
            ))),
        }
    }
}

/// What a coverage mask is computed from: a camera and the world-space
/// triangles it looks at (a scene's camera and geometry, see
/// `Scene::coverage`).
#[derive(Clone, Debug, PartialEq)]
pub struct Coverage {
    /// The camera (its projection takes the image's aspect `W/H`).
    pub camera: Camera,
    /// The triangles, world space.
    pub triangles: Vec<[DVec3; 3]>,
}

/// Which pixels a comparison covers.
#[derive(Clone, Debug, PartialEq, Default)]
pub enum Mask {
    /// Every pixel.
    #[default]
    All,
    /// Rows `start..=end` (inclusive, counted from the top, as `SCENES.md`
    /// writes row ranges); rows past the image are ignored.
    Rows(u32, u32),
    /// Pixels whose four film corners all cast rays that hit the coverage's
    /// triangles, for any W × H: with plane_grazing's camera and plane this is
    /// the mask of `SCENES.md`. Optionally restricted to one depth band.
    Covered {
        /// The mask's name in reports (`plane_grazing`, `scene:PATH`).
        name: String,
        /// The camera and triangles.
        coverage: Arc<Coverage>,
        /// The band, or `None` for the whole mask.
        band: Option<Band>,
    },
}

impl Mask {
    /// The mask's pixels for a `width × height` image.
    pub fn resolve(&self, width: u32, height: u32) -> Result<PixelMask> {
        if width == 0 || height == 0 {
            return Err(Error::Parameter(format!(
                "mask size {width}x{height}: both sides must be at least 1"
            )));
        }
        let n = width as usize * height as usize;
        let bits = match self {
            Mask::All => vec![true; n],
            &Mask::Rows(start, end) => {
                if start > end {
                    return Err(Error::Parameter(format!(
                        "row mask {start}..{end}: start is after end"
                    )));
                }
                let mut bits = vec![false; n];
                let end = end.min(height - 1);
                if start <= end {
                    bits[start as usize * width as usize..(end as usize + 1) * width as usize]
                        .fill(true);
                }
                bits
            }
            Mask::Covered { coverage, band, .. } => {
                let mut bits = coverage_mask(coverage, width, height);
                if let Some(band) = band {
                    let (lo, hi) = band.row_range(height);
                    for (y, row) in bits.chunks_mut(width as usize).enumerate() {
                        if (y as u32) < lo || (y as u32) >= hi {
                            row.fill(false);
                        }
                    }
                }
                bits
            }
        };
        Ok(PixelMask {
            width,
            height,
            bits,
        })
    }
}

impl fmt::Display for Mask {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Mask::All => write!(f, "all"),
            Mask::Rows(s, e) => write!(f, "rows:{s}..{e}"),
            Mask::Covered {
                name, band: None, ..
            } => write!(f, "{name}"),
            Mask::Covered {
                name,
                band: Some(b),
                ..
            } => write!(f, "{name}:{}", b.name()),
        }
    }
}

impl FromStr for Mask {
    type Err = Error;
    /// `all` or `rows:START..END` (inclusive; `START..=END` is accepted too).
    /// Coverage masks need a scene: see [`Mask::Covered`] and
    /// [`Mask::split_band`].
    fn from_str(s: &str) -> Result<Mask> {
        let bad = || {
            Error::Parameter(format!(
                "mask {s:?}: expected all, plane_grazing, plane_grazing:far|mid|near, \
                 scene:FILE[:far|mid|near] or rows:START..END"
            ))
        };
        if s == "all" {
            return Ok(Mask::All);
        }
        if let Some(r) = s.strip_prefix("rows:") {
            let (a, b) = r.split_once("..").ok_or_else(bad)?;
            let b = b.strip_prefix('=').unwrap_or(b);
            let start: u32 = a.trim().parse().map_err(|_| bad())?;
            let end: u32 = b.trim().parse().map_err(|_| bad())?;
            if start > end {
                return Err(Error::Parameter(format!(
                    "mask {s:?}: start row is after end row"
                )));
            }
            return Ok(Mask::Rows(start, end));
        }
        Err(bad())
    }
}

impl Mask {
    /// Splits a coverage mask's name from its band suffix:
    /// `plane_grazing:far` gives `("plane_grazing", Some(Band::Far))`; a
    /// suffix that is not a band stays part of the name (`scene:a.toml`).
    pub fn split_band(s: &str) -> (&str, Option<Band>) {
        if let Some((name, b)) = s.rsplit_once(':') {
            if let Ok(band) = b.parse() {
                return (name, Some(band));
            }
        }
        (s, None)
    }
}

/// A resolved mask: one flag per pixel, row-major, row 0 = top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PixelMask {
    width: u32,
    height: u32,
    bits: Vec<bool>,
}

impl PixelMask {
    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Whether pixel (x, y) is in the mask.
    pub fn contains(&self, x: u32, y: u32) -> bool {
        x < self.width && y < self.height && self.bits[self.index(x, y)]
    }

    /// Number of pixels in the mask.
    pub fn count(&self) -> u64 {
        self.bits.iter().filter(|&&b| b).count() as u64
    }

    /// The first and last rows (inclusive) that hold a masked pixel, if any.
    pub fn row_span(&self) -> Option<(u32, u32)> {
        let w = self.width as usize;
        let has = |y: &usize| self.bits[y * w..(y + 1) * w].iter().any(|&b| b);
        let first = (0..self.height as usize).find(has)?;
        let last = (0..self.height as usize).rev().find(has)?;
        Some((first as u32, last as u32))
    }

    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    fn row(&self, y: u32) -> &[bool] {
        let w = self.width as usize;
        &self.bits[y as usize * w..(y as usize + 1) * w]
    }
}

/// Whether the ray `origin + t dir`, `t >= 0`, hits the triangle (edges
/// included, with a relative tolerance of 1e-12 so that a ray through an
/// edge shared by two triangles hits at least one).
fn ray_hits(origin: DVec3, dir: DVec3, [a, b, c]: &[DVec3; 3]) -> bool {
    // Möller–Trumbore.
    const EPS: f64 = 1e-12;
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() <= f64::MIN_POSITIVE || !det.is_finite() {
        return false;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    let t = e2.dot(q) * inv;
    u >= -EPS && v >= -EPS && u + v <= 1.0 + EPS && t >= 0.0
}

/// The coverage mask for `width × height`: pixels whose four film corners
/// all cast rays (from the near plane) that hit a triangle.
fn coverage_mask(coverage: &Coverage, width: u32, height: u32) -> Vec<bool> {
    let aspect = width as f64 / height as f64;
    let cam = &coverage.camera;
    let world_from_clip = (cam.projection(aspect) * cam.view()).inverse();
    let (w, h) = (width as usize, height as usize);
    let corner_hits = |px: usize, py: usize| -> bool {
        let ndc_x = 2.0 * px as f64 / width as f64 - 1.0;
        let ndc_y = 1.0 - 2.0 * py as f64 / height as f64;
        let unproject = |z: f64| {
            let p = world_from_clip * DVec4::new(ndc_x, ndc_y, z, 1.0);
            p.truncate() / p.w
        };
        let near = unproject(-1.0);
        let dir = unproject(1.0) - near;
        coverage.triangles.iter().any(|t| ray_hits(near, dir, t))
    };
    let corners: Vec<Vec<bool>> = (0..=h)
        .into_par_iter()
        .map(|py| (0..=w).map(|px| corner_hits(px, py)).collect())
        .collect();
    let mut bits = vec![false; w * h];
    for (y, row) in bits.chunks_mut(w).enumerate() {
        let (top, bottom) = (&corners[y], &corners[y + 1]);
        for (x, b) in row.iter_mut().enumerate() {
            *b = top[x] && top[x + 1] && bottom[x] && bottom[x + 1];
        }
    }
    bits
}

// ---------------------------------------------------------------- metrics

/// The error statistics of one comparison (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorStats {
    /// Mean squared error of the sRGB-encoded values v / 255 over R, G, B.
    pub mse_srgb: f64,
    /// Mean squared error of the linear values srgb_to_linear(v / 255).
    pub mse_linear: f64,
    /// `10 log10(1 / mse_srgb)` in dB; infinite for identical images.
    pub psnr_srgb: f64,
    /// `10 log10(1 / mse_linear)` in dB; infinite for identical images.
    pub psnr_linear: f64,
    /// The largest |a − b| over R, G, B of the masked pixels, in 8-bit codes.
    pub max_error: u8,
    /// Number of masked pixels.
    pub pixels: u64,
    /// Number of masked pixels where R, G or B differ.
    pub differing: u64,
}

/// PSNR in dB of a mean squared error with peak 1: `10 log10(1 / mse)`.
pub fn psnr_from_mse(mse: f64) -> f64 {
    if mse <= 0.0 {
        f64::INFINITY
    } else {
        -10.0 * mse.log10()
    }
}

fn linear_table() -> [f64; 256] {
    let mut t = [0.0; 256];
    for (i, v) in t.iter_mut().enumerate() {
        let c = i as f64 / 255.0;
        *v = if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        };
    }
    t
}

fn check_pair(a: &Rgb8View, b: &Rgb8View, mask: &PixelMask) -> Result<()> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Parameter(format!(
            "image sizes differ: {}x{} and {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    if (mask.width, mask.height) != (a.width, a.height) {
        return Err(Error::Parameter(format!(
            "mask is {}x{}, images are {}x{}",
            mask.width, mask.height, a.width, a.height
        )));
    }
    Ok(())
}

/// PSNRs, MSEs and the maximum error of `a` against `b` over `mask`.
///
/// Errors if the sizes differ or the mask selects no pixel. Deterministic:
/// the sRGB sum is exact (integers) and the linear sum is added row by row
/// in order.
///
/// ```
/// use parvo::{error_stats, Mask, Rgb8View};
/// // One pixel of two off by one code in R, G and B: MSE = (1/255)² / 2.
/// let a = [0, 0, 0, 100, 100, 100];
/// let b = [0, 0, 0, 101, 101, 101];
/// let (va, vb) = (Rgb8View::new(2, 1, 3, &a)?, Rgb8View::new(2, 1, 3, &b)?);
/// let s = error_stats(&va, &vb, &Mask::All)?;
/// assert!((s.psnr_srgb - 10.0 * (2.0 * 255.0f64 * 255.0).log10()).abs() < 1e-9);
/// assert_eq!((s.max_error, s.pixels), (1, 2));
/// # Ok::<(), parvo::Error>(())
/// ```
pub fn error_stats(a: &Rgb8View, b: &Rgb8View, mask: &Mask) -> Result<ErrorStats> {
    let mask = mask.resolve(a.width, a.height)?;
    error_stats_masked(a, b, &mask)
}

/// [`error_stats`] with an already resolved mask.
pub fn error_stats_masked(a: &Rgb8View, b: &Rgb8View, mask: &PixelMask) -> Result<ErrorStats> {
    check_pair(a, b, mask)?;
    let lin = linear_table();
    let (ca, cb) = (a.channels as usize, b.channels as usize);
    // Per row: (sum of squared code differences, sum of squared linear
    // differences, max, count, differing count).
    let rows: Vec<(u64, f64, u8, u64, u64)> = (0..a.height)
        .into_par_iter()
        .map(|y| {
            let (ra, rb, rm) = (a.row(y), b.row(y), mask.row(y));
            let mut acc = (0u64, 0.0f64, 0u8, 0u64, 0u64);
            for (x, &m) in rm.iter().enumerate() {
                if !m {
                    continue;
                }
                acc.3 += 1;
                let mut differs = false;
                for k in 0..3 {
                    let (va, vb) = (ra[x * ca + k], rb[x * cb + k]);
                    let d = va.abs_diff(vb);
                    acc.0 += d as u64 * d as u64;
                    let dl = lin[va as usize] - lin[vb as usize];
                    acc.1 += dl * dl;
                    acc.2 = acc.2.max(d);
                    differs |= d != 0;
                }
                acc.4 += differs as u64;
            }
            acc
        })
        .collect();
    let (mut sq8, mut sql, mut max_error, mut pixels, mut differing) =
        (0u64, 0.0f64, 0u8, 0u64, 0u64);
    for r in rows {
        sq8 += r.0;
        sql += r.1;
        max_error = max_error.max(r.2);
        pixels += r.3;
        differing += r.4;
    }
    if pixels == 0 {
        return Err(Error::Parameter(
            "the mask selects no pixel of the images".into(),
        ));
    }
    let samples = 3.0 * pixels as f64;
    let mse_srgb = sq8 as f64 / (255.0 * 255.0) / samples;
    let mse_linear = sql / samples;
    Ok(ErrorStats {
        mse_srgb,
        mse_linear,
        psnr_srgb: psnr_from_mse(mse_srgb),
        psnr_linear: psnr_from_mse(mse_linear),
        max_error,
        pixels,
        differing,
    })
}

/// PSNR in dB on the sRGB-encoded values v / 255 (peak 1) over `mask`.
pub fn psnr_srgb(a: &Rgb8View, b: &Rgb8View, mask: &Mask) -> Result<f64> {
    Ok(error_stats(a, b, mask)?.psnr_srgb)
}

/// PSNR in dB on the linear values srgb_to_linear(v / 255) (peak 1) over `mask`.
pub fn psnr_linear(a: &Rgb8View, b: &Rgb8View, mask: &Mask) -> Result<f64> {
    Ok(error_stats(a, b, mask)?.psnr_linear)
}

/// The largest |a − b| over R, G, B of the masked pixels, in 8-bit codes.
pub fn max_abs_error(a: &Rgb8View, b: &Rgb8View, mask: &Mask) -> Result<u8> {
    Ok(error_stats(a, b, mask)?.max_error)
}

// ---------------------------------------------------------------- SSIM

/// The SSIM window (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum SsimWindow {
    /// 11 × 11 circular-symmetric Gaussian, σ = 1.5, normalised (Wang et al.).
    #[default]
    Gaussian11,
    /// 8 × 8 uniform window.
    Box8,
}

impl SsimWindow {
    /// The separable 1D weights (sum 1).
    fn weights(self) -> Vec<f64> {
        match self {
            SsimWindow::Gaussian11 => {
                let w: Vec<f64> = (0..11)
                    .map(|k| {
                        let d = k as f64 - 5.0;
                        (-d * d / (2.0 * 1.5 * 1.5)).exp()
                    })
                    .collect();
                let s: f64 = w.iter().sum();
                w.into_iter().map(|v| v / s).collect()
            }
            SsimWindow::Box8 => vec![1.0 / 8.0; 8],
        }
    }

    /// Side length in pixels.
    pub fn size(self) -> u32 {
        match self {
            SsimWindow::Gaussian11 => 11,
            SsimWindow::Box8 => 8,
        }
    }
}

/// SSIM constants for a peak of L = 1.
const SSIM_C1: f64 = 0.01 * 0.01;
const SSIM_C2: f64 = 0.03 * 0.03;

/// Mean SSIM of `a` against `b` (see the module docs for the exact
/// definition) over the windows that lie entirely in `mask`.
///
/// Errors if the sizes differ or no window fits in the mask (e.g. an image
/// smaller than the window).
pub fn ssim(a: &Rgb8View, b: &Rgb8View, mask: &Mask, window: SsimWindow) -> Result<f64> {
    let mask = mask.resolve(a.width, a.height)?;
    ssim_masked(a, b, &mask, window)
}

/// [`ssim`] with an already resolved mask.
pub fn ssim_masked(
    a: &Rgb8View,
    b: &Rgb8View,
    mask: &PixelMask,
    window: SsimWindow,
) -> Result<f64> {
    check_pair(a, b, mask)?;
    let n = window.size() as usize;
    let (w, h) = (a.width as usize, a.height as usize);
    if w < n || h < n {
        return Err(Error::Parameter(format!(
            "SSIM needs images of at least {n}x{n} pixels, got {w}x{h}"
        )));
    }
    let (ow, oh) = (w - n + 1, h - n + 1);
    // Windows entirely in the mask, from a summed-area table of the mask.
    let mut sat = vec![0u32; (w + 1) * (h + 1)];
    for y in 0..h {
        let mut run = 0u32;
        for x in 0..w {
            run += mask.bits[y * w + x] as u32;
            sat[(y + 1) * (w + 1) + x + 1] = sat[y * (w + 1) + x + 1] + run;
        }
    }
    let full = (n * n) as u32;
    let window_in_mask = |x: usize, y: usize| {
        let s = |xx: usize, yy: usize| sat[yy * (w + 1) + xx];
        s(x + n, y + n) + s(x, y) - s(x + n, y) - s(x, y + n) == full
    };
    let weights = window.weights();
    let mut total = 0.0f64;
    let mut windows = 0u64;
    for k in 0..3 {
        // Horizontal pass: for every row, the weighted sums of a, b, a², b², ab.
        let horizontal: Vec<[Vec<f64>; 5]> = (0..h)
            .into_par_iter()
            .map(|y| {
                let (ra, rb) = (a.row(y as u32), b.row(y as u32));
                let (ca, cb) = (a.channels as usize, b.channels as usize);
                let xa: Vec<f64> = (0..w).map(|x| ra[x * ca + k] as f64 / 255.0).collect();
                let xb: Vec<f64> = (0..w).map(|x| rb[x * cb + k] as f64 / 255.0).collect();
                let mut out: [Vec<f64>; 5] = std::array::from_fn(|_| vec![0.0; ow]);
                for x in 0..ow {
                    let mut s = [0.0f64; 5];
                    for (t, &wt) in weights.iter().enumerate() {
                        let (p, q) = (xa[x + t], xb[x + t]);
                        s[0] += wt * p;
                        s[1] += wt * q;
                        s[2] += wt * p * p;
                        s[3] += wt * q * q;
                        s[4] += wt * p * q;
                    }
                    for (o, v) in out.iter_mut().zip(s) {
                        o[x] = v;
                    }
                }
                out
            })
            .collect();
        // Vertical pass and the SSIM map, summed per output row.
        let rows: Vec<(f64, u64)> = (0..oh)
            .into_par_iter()
            .map(|y| {
                let mut sum = 0.0;
                let mut count = 0u64;
                for x in 0..ow {
                    if !window_in_mask(x, y) {
                        continue;
                    }
                    let mut s = [0.0f64; 5];
                    for (t, &wt) in weights.iter().enumerate() {
                        let hrow = &horizontal[y + t];
                        for (acc, q) in s.iter_mut().zip(hrow.iter()) {
                            *acc += wt * q[x];
                        }
                    }
                    let (mu_a, mu_b) = (s[0], s[1]);
                    let var_a = s[2] - mu_a * mu_a;
                    let var_b = s[3] - mu_b * mu_b;
                    let cov = s[4] - mu_a * mu_b;
                    sum += ((2.0 * mu_a * mu_b + SSIM_C1) * (2.0 * cov + SSIM_C2))
                        / ((mu_a * mu_a + mu_b * mu_b + SSIM_C1) * (var_a + var_b + SSIM_C2));
                    count += 1;
                }
                (sum, count)
            })
            .collect();
        for (s, c) in rows {
            total += s;
            windows += c;
        }
    }
    if windows == 0 {
        return Err(Error::Parameter(format!(
            "no {n}x{n} SSIM window lies entirely inside the mask"
        )));
    }
    Ok(total / windows as f64)
}

// ---------------------------------------------------------------- summary

/// Everything `parvo compare` reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// PSNRs, MSEs, maximum error and pixel count.
    pub stats: ErrorStats,
    /// Mean SSIM, or `None` when no SSIM window fits in the mask.
    pub ssim: Option<f64>,
}

/// All metrics of `a` against `b` over `mask` (SSIM with `window`).
pub fn compare(a: &Rgb8View, b: &Rgb8View, mask: &Mask, window: SsimWindow) -> Result<Comparison> {
    let mask = mask.resolve(a.width, a.height)?;
    let stats = error_stats_masked(a, b, &mask)?;
    let ssim = ssim_masked(a, b, &mask, window).ok();
    Ok(Comparison { stats, ssim })
}

// ---------------------------------------------------------------- heat map

/// How [`error_heatmap`] maps errors to colours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatmapOptions {
    /// The error (in 8-bit codes) shown at the top of the ramp; larger
    /// errors saturate. `None` uses the largest masked error of the pair.
    pub full_scale: Option<f64>,
    /// Colour of the pixels outside the mask (sRGB bytes).
    pub outside: [u8; 3],
}

impl Default for HeatmapOptions {
    fn default() -> Self {
        HeatmapOptions {
            full_scale: None,
            outside: [64, 64, 64],
        }
    }
}

/// The error heat map of `a` against `b`: each pixel's magnitude is the
/// largest |a − b| over R, G, B (8-bit codes), divided by the full scale and
/// mapped through [`heat_ramp`](crate::color::heat_ramp). Pixels outside `mask` get
/// `options.outside`. Returns an 8-bit sRGB RGB image and the full scale
/// used (in codes; 0 for identical images, which map to the ramp's start).
pub fn error_heatmap(
    a: &Rgb8View,
    b: &Rgb8View,
    mask: &Mask,
    options: &HeatmapOptions,
) -> Result<(Image, f64)> {
    let mask = mask.resolve(a.width, a.height)?;
    check_pair(a, b, &mask)?;
    let (ca, cb) = (a.channels as usize, b.channels as usize);
    let w = a.width as usize;
    let magnitude = |x: usize, y: u32| -> u8 {
        let (ra, rb) = (a.row(y), b.row(y));
        (0..3)
            .map(|k| ra[x * ca + k].abs_diff(rb[x * cb + k]))
            .max()
            .unwrap_or(0)
    };
    let full_scale = match options.full_scale {
        Some(s) if s.is_finite() && s > 0.0 => s,
        Some(s) => {
            return Err(Error::Parameter(format!(
                "heat-map full scale {s}: expected a positive number of codes"
            )))
        }
        None => (0..a.height)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| mask.bits[mask.index(x as u32, y)])
            .map(|(x, y)| magnitude(x, y))
            .max()
            .unwrap_or(0) as f64,
    };
    let mut out = Vec::with_capacity(w * a.height as usize * 3);
    for y in 0..a.height {
        for x in 0..w {
            let c = if mask.bits[mask.index(x as u32, y)] {
                let t = if full_scale > 0.0 {
                    (magnitude(x, y) as f64 / full_scale) as f32
                } else {
                    0.0
                };
                heat_ramp(t)
            } else {
                options.outside
            };
            out.extend_from_slice(&c);
        }
    }
    let image = Image::new(a.width, a.height, 3, ColorSpace::Srgb, TexelData::U8(out))?;
    Ok((image, full_scale))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn view(w: u32, h: u32, d: &[u8]) -> Rgb8View<'_> {
        Rgb8View::new(w, h, 3, d).unwrap()
    }

    #[test]
    fn band_rows_at_1080() {
        assert_eq!(Band::Far.row_range(1080), (0, 454));
        assert_eq!(Band::Mid.row_range(1080), (454, 648));
        assert_eq!(Band::Near.row_range(1080), (648, 1080));
    }

    #[test]
    fn rows_mask_is_inclusive_and_clipped() {
        let m = Mask::Rows(1, 2).resolve(3, 4).unwrap();
        assert_eq!(m.count(), 6);
        assert_eq!(m.row_span(), Some((1, 2)));
        let m = Mask::Rows(3, 100).resolve(3, 4).unwrap();
        assert_eq!(m.row_span(), Some((3, 3)));
        assert_eq!(Mask::Rows(9, 10).resolve(3, 4).unwrap().count(), 0);
    }

    #[test]
    fn rgba_alpha_is_ignored() {
        let a = [10, 20, 30, 0, 1, 2, 3, 255];
        let b = [10, 20, 30, 255, 1, 2, 3, 0];
        let va = Rgb8View::new(2, 1, 4, &a).unwrap();
        let vb = Rgb8View::new(2, 1, 4, &b).unwrap();
        assert_eq!(psnr_srgb(&va, &vb, &Mask::All).unwrap(), f64::INFINITY);
    }

    #[test]
    fn mixed_rgb_and_rgba() {
        let a = [10, 20, 30];
        let b = [10, 20, 31, 7];
        let s = error_stats(
            &view(1, 1, &a),
            &Rgb8View::new(1, 1, 4, &b).unwrap(),
            &Mask::All,
        )
        .unwrap();
        assert_eq!(s.max_error, 1);
    }
}
