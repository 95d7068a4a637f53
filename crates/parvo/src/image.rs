//! Texel storage: compact images of 1 to 4 channels in 8-bit, 16-bit or
//! float samples, with their colour space. Decoded to linear float only where
//! filtering needs it.

use crate::color::{srgb8_to_linear, srgb_to_linear, ColorSpace};
use crate::error::{Error, Result};
use glam::Vec4;

/// The sample type of an image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SampleFormat {
    /// 8-bit unsigned normalised.
    U8,
    /// 16-bit unsigned normalised.
    U16,
    /// 32-bit float.
    F32,
}

impl SampleFormat {
    /// Bytes per sample.
    pub fn bytes(self) -> usize {
        match self {
            SampleFormat::U8 => 1,
            SampleFormat::U16 => 2,
            SampleFormat::F32 => 4,
        }
    }
}

/// The samples of an image, row-major, channels interleaved, row 0 first.
#[derive(Clone, Debug, PartialEq)]
pub enum TexelData {
    /// 8-bit samples.
    U8(Vec<u8>),
    /// 16-bit samples.
    U16(Vec<u16>),
    /// Float samples.
    F32(Vec<f32>),
}

impl TexelData {
    /// Number of samples.
    pub fn len(&self) -> usize {
        match self {
            TexelData::U8(d) => d.len(),
            TexelData::U16(d) => d.len(),
            TexelData::F32(d) => d.len(),
        }
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The sample format.
    pub fn format(&self) -> SampleFormat {
        match self {
            TexelData::U8(_) => SampleFormat::U8,
            TexelData::U16(_) => SampleFormat::U16,
            TexelData::F32(_) => SampleFormat::F32,
        }
    }
}

/// A 2D image: `width x height` texels of `channels` samples each.
///
/// Channel meaning: 1 = grey, 2 = grey + alpha, 3 = RGB, 4 = RGBA. Row 0 is
/// the first row in memory; as a texture it is the row at v = 0.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    width: u32,
    height: u32,
    channels: u8,
    color_space: ColorSpace,
    data: TexelData,
}

impl Image {
    /// An image from its samples; checks sizes and channel count.
    pub fn new(
        width: u32,
        height: u32,
        channels: u8,
        color_space: ColorSpace,
        data: TexelData,
    ) -> Result<Image> {
        if !(1..=4).contains(&channels) {
            return Err(Error::Parameter(format!(
                "{channels} channels: expected 1 to 4"
            )));
        }
        check_layout(width, height, channels, data.len(), "samples")?;
        Ok(Image {
            width,
            height,
            channels,
            color_space,
            data,
        })
    }

    /// An image whose stored (encoded) samples are `f(x, y)[0..channels]`,
    /// normalised to [0, 1] for the integer formats: they are quantised with
    /// round-to-nearest, `floor(max * v + 0.5)`, clamped; float samples are
    /// stored as they are. No colour conversion is applied.
    pub fn from_fn(
        width: u32,
        height: u32,
        channels: u8,
        format: SampleFormat,
        color_space: ColorSpace,
        f: impl Fn(u32, u32) -> [f32; 4],
    ) -> Result<Image> {
        if !(1..=4).contains(&channels) || width == 0 || height == 0 {
            // Let `new` produce the error message.
            return Image::new(
                width,
                height,
                channels,
                color_space,
                TexelData::U8(Vec::new()),
            );
        }
        let c = channels as usize;
        let n = (width as usize)
            .checked_mul(height as usize)
            .and_then(|n| n.checked_mul(c))
            .ok_or_else(|| Error::Limits(format!("image size {width}x{height} overflows")))?;
        let mut values = Vec::with_capacity(n);
        for y in 0..height {
            for x in 0..width {
                values.extend_from_slice(&f(x, y)[..c]);
            }
        }
        let quantise = |v: f32, max: f32| {
            let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
            (max * v + 0.5).floor()
        };
        let data = match format {
            SampleFormat::U8 => {
                TexelData::U8(values.iter().map(|&v| quantise(v, 255.0) as u8).collect())
            }
            SampleFormat::U16 => TexelData::U16(
                values
                    .iter()
                    .map(|&v| quantise(v, 65535.0) as u16)
                    .collect(),
            ),
            SampleFormat::F32 => TexelData::F32(values),
        };
        Image::new(width, height, channels, color_space, data)
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Channels per texel (1 to 4).
    pub fn channels(&self) -> u8 {
        self.channels
    }

    /// Colour space of the colour channels.
    pub fn color_space(&self) -> ColorSpace {
        self.color_space
    }

    /// Declares the colour space without touching the samples (e.g. a PNG
    /// that holds heights or normals is linear data).
    pub fn with_color_space(mut self, color_space: ColorSpace) -> Image {
        self.color_space = color_space;
        self
    }

    /// Sample format.
    pub fn format(&self) -> SampleFormat {
        self.data.format()
    }

    /// The samples.
    pub fn data(&self) -> &TexelData {
        &self.data
    }

    /// The samples, mutable (same length; used by the pyramid builder).
    pub(crate) fn data_mut(&mut self) -> &mut TexelData {
        &mut self.data
    }

    /// Consumes the image, returning its samples.
    pub fn into_data(self) -> TexelData {
        self.data
    }

    /// Whether the image has an alpha channel.
    pub fn has_alpha(&self) -> bool {
        self.channels == 2 || self.channels == 4
    }

    /// The image without its alpha channel (grey + alpha becomes grey, RGBA
    /// becomes RGB; the colour samples are kept as stored); an image
    /// without alpha is returned as it is.
    pub fn without_alpha(&self) -> Image {
        if !self.has_alpha() {
            return self.clone();
        }
        let c = self.channels as usize;
        fn drop_last<T: Copy>(v: &[T], c: usize) -> Vec<T> {
            v.chunks_exact(c)
                .flat_map(|t| t[..c - 1].iter().copied())
                .collect()
        }
        let data = match &self.data {
            TexelData::U8(v) => TexelData::U8(drop_last(v, c)),
            TexelData::U16(v) => TexelData::U16(drop_last(v, c)),
            TexelData::F32(v) => TexelData::F32(drop_last(v, c)),
        };
        Image {
            width: self.width,
            height: self.height,
            channels: self.channels - 1,
            color_space: self.color_space,
            data,
        }
    }

    /// Bytes of sample storage.
    pub fn byte_size(&self) -> usize {
        self.data.len() * self.format().bytes()
    }

    /// Texel (x, y) as linear RGBA with straight (not premultiplied) alpha.
    /// Grey is replicated to RGB; a missing alpha is 1.
    ///
    /// This is the slow, general accessor; the sampler has its own fast paths.
    pub fn texel(&self, x: u32, y: u32) -> Vec4 {
        debug_assert!(x < self.width && y < self.height);
        let c = self.channels as usize;
        let base = (y as usize * self.width as usize + x as usize) * c;
        let mut s = [0.0f32; 4];
        let srgb = self.color_space == ColorSpace::Srgb;
        let is_alpha = |k: usize| (c == 2 && k == 1) || (c == 4 && k == 3);
        for (k, v) in s.iter_mut().enumerate().take(c) {
            *v = match &self.data {
                TexelData::U8(d) => {
                    if srgb && !is_alpha(k) {
                        srgb8_to_linear(d[base + k])
                    } else {
                        d[base + k] as f32 / 255.0
                    }
                }
                TexelData::U16(d) => {
                    let f = d[base + k] as f32 / 65535.0;
                    if srgb && !is_alpha(k) {
                        srgb_to_linear(f)
                    } else {
                        f
                    }
                }
                TexelData::F32(d) => {
                    let f = d[base + k];
                    if srgb && !is_alpha(k) {
                        srgb_to_linear(f)
                    } else {
                        f
                    }
                }
            };
        }
        match c {
            1 => Vec4::new(s[0], s[0], s[0], 1.0),
            2 => Vec4::new(s[0], s[0], s[0], s[1]),
            3 => Vec4::new(s[0], s[1], s[2], 1.0),
            _ => Vec4::new(s[0], s[1], s[2], s[3]),
        }
    }
}

/// Checks that a `width x height` image of `channels` samples a texel has
/// sides of at least 1 and exactly `len` samples (`unit` names them in the
/// message).
pub(crate) fn check_layout(
    width: u32,
    height: u32,
    channels: u8,
    len: usize,
    unit: &str,
) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::Parameter(format!(
            "image size {width}x{height}: both sides must be at least 1"
        )));
    }
    let expected = (width as usize)
        .checked_mul(height as usize)
        .and_then(|n| n.checked_mul(channels as usize))
        .ok_or_else(|| Error::Limits(format!("image size {width}x{height} overflows")))?;
    if len != expected {
        return Err(Error::Parameter(format!(
            "{width}x{height}x{channels} image needs {expected} {unit}, got {len}"
        )));
    }
    Ok(())
}
