//! Mip pyramids: built once, in linear space, down to 1x1.
//!
//! Lecture: C_mip^0[i,j] = C[i,j];
//! C_mip^d[i,j] = 1/4 (C^{d-1}[2i,2j] + C^{d-1}[2i+1,2j] + C^{d-1}[2i,2j+1] + C^{d-1}[2i+1,2j+1]).

use crate::error::Result;
use crate::image::Image;
use crate::sampler::Wrap;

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
#[derive(Clone, Debug, PartialEq)]
pub struct MipPyramid {
    levels: Vec<Image>,
}

impl MipPyramid {
    /// A pyramid with only level 0 (for `nearest` and `bilinear`).
    pub fn single(base: Image) -> MipPyramid {
        MipPyramid { levels: vec![base] }
    }

    /// A pyramid from levels made elsewhere. Level `d` must be
    /// `max(1, floor(w / 2^d)) x max(1, floor(h / 2^d))`.
    pub fn from_levels(levels: Vec<Image>) -> Result<MipPyramid> {
        if levels.is_empty() {
            return Err(crate::Error::Parameter("a pyramid needs at least one level".into()));
        }
        Ok(MipPyramid { levels })
    }

    /// Builds the full chain from `base`.
    pub fn build(base: Image, options: &MipOptions) -> Result<MipPyramid> {
        let _ = options;
        // Filled in by the mip-map construction work.
        Ok(MipPyramid::single(base))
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
