//! Textures of the loaders: a decoded image made a mip-mapped texture with
//! its sampler, and the load options of colour and data images.

use crate::color::ColorSpace;
use crate::error::Result;
use crate::image::Image;
use crate::io::LoadOptions;
use crate::mipmap::{MipOptions, MipPyramid};
use crate::sampler::{Filter, Sampler, Wrap};
use crate::texture::Texture;
use std::sync::Arc;

/// How a texture image is decoded: linear for data (`linear`: heights,
/// normals, masks), sRGB for colour, at most `max_bytes` decoded.
pub(super) fn texture_load_options(linear: bool, max_bytes: u64) -> LoadOptions {
    LoadOptions {
        color_space: Some(if linear {
            ColorSpace::Linear
        } else {
            ColorSpace::Srgb
        }),
        max_bytes,
    }
}

/// A texture file as a texture: a tiled, mip-mapped OpenEXR file brings its
/// levels (`parvo maketx`), any other image gets its pyramid built with `wrap`.
pub(super) fn file_texture(
    file: &std::path::Path,
    load: &LoadOptions,
    wrap: [Wrap; 2],
    filter: Filter,
) -> Result<Texture> {
    let mip = MipOptions {
        wrap,
        ..MipOptions::default()
    };
    let pyramid = MipPyramid::open_cached(file, load, &mip, crate::TextureCache::global())?;
    Ok(sampled(pyramid, wrap, filter))
}

/// A decoded image as a texture: its pyramid (built with `wrap`, and with
/// alpha-coverage preservation for cut-outs) and a sampler.
pub(super) fn image_texture(
    image: Image,
    wrap: [Wrap; 2],
    filter: Filter,
    alpha_coverage: Option<f32>,
) -> Result<Texture> {
    let alpha_coverage = alpha_coverage.filter(|_| image.has_alpha());
    let pyramid = MipPyramid::build(
        image,
        &MipOptions {
            wrap,
            alpha_coverage,
            ..MipOptions::default()
        },
    )?;
    Ok(sampled(pyramid, wrap, filter))
}

/// `pyramid` prepared for sampling, with a sampler of `filter` and `wrap`.
fn sampled(pyramid: MipPyramid, wrap: [Wrap; 2], filter: Filter) -> Texture {
    pyramid.prepare_sampling();
    Texture::Image {
        pyramid: Arc::new(pyramid),
        sampler: Sampler {
            filter,
            wrap_u: wrap[0],
            wrap_v: wrap[1],
            ..Sampler::default()
        },
    }
}
