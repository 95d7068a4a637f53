//! What a render produces: the image settings (size, samples per pixel,
//! background, 8-bit encoding), the output pixel format, and the limits that
//! are checked before a frame is allocated.

use crate::error::{Error, Result};
use glam::Vec3;

/// How linear colour becomes output values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Encoding {
    /// 8-bit output is sRGB-encoded (exact IEC 61966-2-1 curve).
    #[default]
    Srgb,
    /// 8-bit output is `floor(255 c + 0.5)` (classic GL, no conversion).
    Linear,
}

/// The sample type of the rendered image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum PixelFormat {
    /// 8-bit RGB, clamped and encoded per [`Encoding`] (PNG).
    #[default]
    U8,
    /// Linear float RGB, not clamped at output (EXR); the lit colour is
    /// still clamped per sample unless `RenderOptions::unclamped_light`.
    F32,
}

/// Image settings of a scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImageSettings {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Colour where no geometry is (linear RGB); unused when
    /// [`ImageSettings::transparent`].
    pub background: Vec3,
    /// A transparent background: the image gets a fourth channel, alpha,
    /// holding each pixel's coverage (the fraction of its samples covered,
    /// transparent surfaces counting by their opacity). 8-bit output holds
    /// straight (unassociated) colour, as PNG expects; float output holds
    /// premultiplied colour, as EXR expects.
    pub transparent: bool,
    /// 8-bit output encoding.
    pub encoding: Encoding,
    /// Samples per pixel (stratified, box filter).
    pub spp: u32,
}

impl Default for ImageSettings {
    fn default() -> Self {
        ImageSettings {
            width: 640,
            height: 360,
            background: Vec3::ZERO,
            transparent: false,
            encoding: Encoding::Srgb,
            spp: 1,
        }
    }
}

/// Limits checked before anything is allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderLimits {
    /// Largest image side.
    pub max_side: u32,
    /// Largest samples per pixel.
    pub max_spp: u32,
    /// Largest frame memory (output image + per-tile buffers, the
    /// A-buffer's fragments, the shadow maps), bytes.
    pub max_bytes: u64,
    /// Fragments of transparent surfaces kept per sample in one A-buffer
    /// pass (at least 1). Where more layers stack up, the tile is
    /// rasterized again for the layers behind (depth peeling): the image
    /// is the same, only slower. The A-buffer's memory, per worker thread,
    /// is `64² · max_fragments · 32` bytes, counted in `max_bytes`.
    pub max_fragments: u32,
}

impl Default for RenderLimits {
    fn default() -> Self {
        RenderLimits {
            max_side: 32768,
            max_spp: 4096,
            max_bytes: 4 << 30,
            max_fragments: 32,
        }
    }
}

impl RenderLimits {
    /// Checks `image` against the limits: `Error::Parameter` for a zero
    /// size, `Error::Limits` for anything too large. The messages name the
    /// setting to change (the `parvo render` flag and the scene field); a
    /// program can raise the limit itself.
    pub fn check(&self, image: &ImageSettings) -> Result<()> {
        let (w, h, spp) = (image.width, image.height, image.spp);
        if w == 0 || h == 0 || spp == 0 {
            return Err(Error::Parameter(format!(
                "image {w}x{h} with {spp} samples per pixel: all must be at least 1"
            )));
        }
        if w > self.max_side || h > self.max_side {
            return Err(Error::Limits(format!(
                "image {w}x{h}: sides are limited to {} pixels \
                 (lower --width/--height or [image] width/height)",
                self.max_side
            )));
        }
        if spp > self.max_spp {
            return Err(Error::Limits(format!(
                "{spp} samples per pixel: limited to {} (lower --spp or [image] spp)",
                self.max_spp
            )));
        }
        let bytes = frame_bytes(image);
        if bytes > self.max_bytes {
            return Err(Error::Limits(format!(
                "image {w}x{h} needs about {} MiB of frame memory, more than the limit of {} MiB \
                 (lower --width/--height or [image] width/height)",
                bytes >> 20,
                self.max_bytes >> 20
            )));
        }
        Ok(())
    }
}

/// A crop window: the pixels `[x0, x1) x [y0, y1)` of the full frame.
///
/// A cropped render is the same camera, the same samples and the same
/// per-pixel results as the full frame's, cut to the window: bands rendered
/// apart and stitched are byte-identical to the unsplit image. Only the
/// window's pixels are allocated and shaded (with the tiles around its
/// border), so a frame larger than memory renders in bands.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Crop {
    /// First column.
    pub x0: u32,
    /// First row.
    pub y0: u32,
    /// One past the last column.
    pub x1: u32,
    /// One past the last row.
    pub y1: u32,
}

impl Crop {
    /// Width in pixels.
    pub fn width(&self) -> u32 {
        self.x1.saturating_sub(self.x0)
    }

    /// Height in pixels.
    pub fn height(&self) -> u32 {
        self.y1.saturating_sub(self.y0)
    }

    /// The whole `width x height` frame.
    pub fn full(width: u32, height: u32) -> Crop {
        Crop {
            x0: 0,
            y0: 0,
            x1: width,
            y1: height,
        }
    }

    /// Row band `i` of `n` of a `width x height` frame: rows
    /// `floor(i h / n) .. floor((i + 1) h / n)`, full width (every band at
    /// least one row when `n <= height`).
    pub fn band(width: u32, height: u32, i: u32, n: u32) -> Crop {
        let n = n.max(1) as u64;
        let row = |k: u64| (k * height as u64 / n) as u32;
        Crop {
            x0: 0,
            y0: row(i as u64),
            x1: width,
            y1: row(i as u64 + 1),
        }
    }

    /// Checks that the window is not empty and lies inside a
    /// `width x height` frame.
    pub fn check(&self, width: u32, height: u32) -> Result<()> {
        if self.x0 >= self.x1 || self.y0 >= self.y1 || self.x1 > width || self.y1 > height {
            return Err(Error::Parameter(format!(
                "crop window {},{},{},{} (X0,Y0,X1,Y1): needs X0 < X1 <= {width} and \
                 Y0 < Y1 <= {height} (the frame's width and height)",
                self.x0, self.y0, self.x1, self.y1
            )));
        }
        Ok(())
    }
}

impl std::str::FromStr for Crop {
    type Err = Error;

    /// `X0,Y0,X1,Y1` (pixels; the end column and row excluded).
    fn from_str(s: &str) -> Result<Crop> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        let bad = || {
            Error::Parameter(format!(
                "crop window {s:?}: expected X0,Y0,X1,Y1 (four whole numbers of pixels, \
                 the end excluded), e.g. 0,0,640,120"
            ))
        };
        if parts.len() != 4 {
            return Err(bad());
        }
        let mut v = [0u32; 4];
        for (o, p) in v.iter_mut().zip(&parts) {
            *o = p.parse().map_err(|_| bad())?;
        }
        Ok(Crop {
            x0: v[0],
            y0: v[1],
            x1: v[2],
            y1: v[3],
        })
    }
}

/// Upper bound of the frame memory: float RGB (RGBA with a transparent
/// background) output, plus the per-tile results before assembly.
pub(crate) fn frame_bytes(image: &ImageSettings) -> u64 {
    let texel = if image.transparent { 16 } else { 12 };
    image.width as u64 * image.height as u64 * texel * 2
}
