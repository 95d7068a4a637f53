//! Writing a pyramid as a tiled, mip-mapped OpenEXR file.

use super::{channel_names, kernel_name, wrap_name, TxFormat, TxOptions};
use crate::color::{srgb8_to_linear, srgb_to_linear, ColorSpace};
use crate::error::{Error, Result};
use crate::image::{Image, TexelData};
use crate::mipmap::MipPyramid;
use exr::math::RoundingMode;
use exr::prelude::{
    AnyChannel, AnyChannels, AttributeValue, Blocks, Compression, Encoding, FlatSamples, Layer,
    LayerAttributes, Levels, LineOrder, Text, Vec2, WritableImage,
};
use half::f16;
use rayon::prelude::*;
use std::io::Cursor;
use std::path::Path;

/// Largest finite half.
const HALF_MAX: f32 = 65504.0;

pub(super) fn write_tx(pyramid: &MipPyramid, path: &Path, options: &TxOptions) -> Result<()> {
    options
        .check()
        .map_err(|e| Error::Parameter(format!("{}: {e}", path.display())))?;
    let base = pyramid.base();
    let sizes = MipPyramid::level_sizes(base.width(), base.height());
    let stored = pyramid.levels().iter().map(|l| (l.width(), l.height()));
    if !stored.eq(sizes.iter().copied()) {
        return Err(Error::Parameter(format!(
            "{}: the pyramid's levels are not the round-down chain of a {}x{} image \
             (MipPyramid::level_sizes)",
            path.display(),
            base.width(),
            base.height()
        )));
    }
    let names = channel_names(base.channels());
    // planes[level][channel], made level by level in parallel.
    let planes: Vec<Vec<FlatSamples>> = pyramid
        .levels()
        .par_iter()
        .map(|level| level_planes(level, options.format))
        .collect();
    let mut per_channel: Vec<Vec<FlatSamples>> = names.iter().map(|_| Vec::new()).collect();
    for level in planes {
        for (k, plane) in level.into_iter().enumerate() {
            per_channel[k].push(plane);
        }
    }
    let channels = AnyChannels::sort(
        names
            .iter()
            .zip(per_channel)
            .map(|(&name, level_data)| {
                AnyChannel::new(
                    name,
                    Levels::Mip {
                        rounding_mode: RoundingMode::Down,
                        level_data,
                    },
                )
            })
            .collect(),
    );
    let wrap = options.mip.wrap.map(wrap_name).join(",");
    let software = format!("parvo maketx ({} kernel)", kernel_name(options.mip.kernel));
    let mut attributes = LayerAttributes {
        software_name: Some(Text::from(software.as_str())),
        wrap_mode_name: Some(Text::from(wrap.as_str())),
        ..LayerAttributes::default()
    };
    // One custom attribute only: exr keeps them in a HashMap, whose order
    // (and so the file's bytes) would vary from run to run with several.
    attributes.other.insert(
        Text::from("textureformat"),
        AttributeValue::Text(Text::from("Plain Texture")),
    );
    let tile = options.tile as usize;
    let encoding = Encoding {
        compression: Compression::ZIP16,
        blocks: Blocks::Tiles(Vec2(tile, tile)),
        line_order: LineOrder::Increasing,
    };
    let size = Vec2(base.width() as usize, base.height() as usize);
    let layer = Layer::new(size, attributes, encoding, channels);
    let mut out = Cursor::new(Vec::new());
    exr::prelude::Image::from_layer(layer)
        .write()
        .to_buffered(&mut out)
        .map_err(|e| Error::encoding(path, format!("OpenEXR: {e}")))?;
    crate::io::write_atomically(path, &out.into_inner())
}

/// One level's samples as planes (one per channel, our order), linear,
/// colour premultiplied by alpha, in the file's sample type.
fn level_planes(level: &Image, format: TxFormat) -> Vec<FlatSamples> {
    let linear = linear_samples(level);
    let c = level.channels() as usize;
    let alpha = c.is_multiple_of(2).then_some(c - 1);
    (0..c)
        .map(|k| {
            let plane = linear.chunks_exact(c).map(|t| match alpha {
                Some(a) if k != a => t[k] * t[a],
                _ => t[k],
            });
            match format {
                TxFormat::Half => FlatSamples::F16(
                    plane
                        .map(|v| f16::from_f32(v.clamp(-HALF_MAX, HALF_MAX)))
                        .collect(),
                ),
                TxFormat::Float => FlatSamples::F32(plane.collect()),
            }
        })
        .collect()
}

/// The level's samples decoded to linear (colour through the sRGB curve if
/// the level is sRGB; alpha and linear data normalised as stored), straight
/// alpha, interleaved.
pub(crate) fn linear_samples(level: &Image) -> Vec<f32> {
    let c = level.channels() as usize;
    let alpha = c.is_multiple_of(2).then_some(c - 1);
    let srgb = level.color_space() == ColorSpace::Srgb;
    let colour = |i: usize| srgb && Some(i % c) != alpha;
    match level.data() {
        TexelData::U8(d) => d
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                if colour(i) {
                    srgb8_to_linear(v)
                } else {
                    v as f32 / 255.0
                }
            })
            .collect(),
        TexelData::U16(d) => d
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let f = v as f32 / 65535.0;
                if colour(i) {
                    srgb_to_linear(f)
                } else {
                    f
                }
            })
            .collect(),
        TexelData::F32(d) => d
            .iter()
            .enumerate()
            .map(|(i, &v)| if colour(i) { srgb_to_linear(v) } else { v })
            .collect(),
    }
}
