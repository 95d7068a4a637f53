//! parvo (*multum in parvo*): a fast, deterministic CPU renderer and texture
//! toolkit that implements the classic texture-mapping pipeline: mip-mapping,
//! footprint assembly, EWA, bump and displacement mapping, procedural
//! textures and the extended Blinn-Phong model.
//!
//! The library never prints and never exits; every failure is an [`Error`].
#![warn(missing_docs)]

mod color;
mod error;
mod image;
mod mipmap;
mod sampler;
mod texture;

pub use color::{
    linear_to_srgb, linear_to_srgb8, srgb8_to_linear, srgb_to_linear, unorm8, ColorSpace,
};
pub use error::{Error, Result};
pub use image::{Image, SampleFormat, TexelData};
pub use mipmap::{MipKernel, MipOptions, MipPyramid};
pub use sampler::{Filter, Sampler, TexCoord2D, Wrap};
pub use texture::TextureEvalContext;

pub use glam;
