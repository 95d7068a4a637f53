//! Baking a height map into a tangent-space normal map
//! (`docs/normal-maps.md`).
//!
//! With `h(x, y)` the height of texel column `x`, row `y` (row 0 at the top,
//! v = 0), in the image's values (0..1 for 8- and 16-bit images), and `s`
//! the strength:
//!
//! ```text
//! dh/dx = (h(x+1, y) − h(x−1, y)) / 2          central differences, texel units
//! dh/dy = (h(x, y+1) − h(x, y−1)) / 2
//! n     = normalize(−s dh/dx, +s dh/dy, 1)     OpenGL: +Y up the image
//! rgb   = n / 2 + 1/2, 8-bit, linear           DirectX: g = 1 − g (−Y)
//! ```
//!
//! The tangent-space y axis points *up* the image (towards row 0), so the
//! slope along it is `−dh/dy`; written with `u` right and `v` up,
//! `n = normalize(−s ∂h/∂u, −s ∂h/∂v, 1)`. `s` is how many texels tall a
//! height step of 1 stands.
//!
//! At the border the neighbours follow the wrap mode: `Repeat` reads the
//! opposite side, `MirroredRepeat` the mirrored texel (the continuation is
//! symmetric), both over a distance of 2; `ClampToEdge` reads the edge
//! texel itself and divides by the true distance (1), a one-sided
//! difference, so a linear ramp keeps its slope up to the border.

use crate::color::ColorSpace;
use crate::error::{Error, Result};
use crate::image::{Image, TexelData};
use crate::material::GreenAxis;
use crate::sampler::Wrap;

/// Bakes `height` into a tangent-space normal map: RGB, 8 bits a sample,
/// linear (the codes are `round(255 (n/2 + 1/2))`), same size as `height`.
/// The height is the Rec. 709 luminance of each texel as
/// [`Image::texel`] returns it (for a grey image: its value; load height
/// maps as linear data). `green` picks the OpenGL (+Y) or DirectX (−Y)
/// convention; `wrap` (u, v) how the border is differenced.
///
/// Errors: [`Error::Parameter`] for a strength that is not finite or a
/// height that is not finite (naming the texel);
/// [`Error::Unsupported`] for [`Wrap::ClampToBorder`] (no height outside).
///
/// ```
/// use parvo::{bake_normal_map, ColorSpace, GreenAxis, Image, SampleFormat, TexelData, Wrap};
///
/// // A ramp rising by 1/4 per texel to the right: dh/dx = 1/4, so with
/// // strength 4, n = normalize(-1, 0, 1).
/// let ramp = Image::from_fn(8, 2, 1, SampleFormat::F32, ColorSpace::Linear, |x, _| {
///     [x as f32 / 4.0; 4]
/// })
/// .unwrap();
/// let n = bake_normal_map(&ramp, 4.0, GreenAxis::Gl, [Wrap::ClampToEdge; 2]).unwrap();
/// let TexelData::U8(rgb) = n.data() else { unreachable!() };
/// let c = 0.5 - 0.5 / 2f32.sqrt(); // (−1/√2) / 2 + 1/2
/// assert_eq!(&rgb[..3], &[(255.0 * c + 0.5) as u8, 128, (255.0 * (1.0 - c) + 0.5) as u8]);
/// ```
pub fn bake_normal_map(
    height: &Image,
    strength: f32,
    green: GreenAxis,
    wrap: [Wrap; 2],
) -> Result<Image> {
    if !strength.is_finite() {
        return Err(Error::Parameter(format!(
            "normal map strength {strength}: expected a finite number"
        )));
    }
    if wrap.contains(&Wrap::ClampToBorder) {
        return Err(Error::Unsupported(
            "clamp-to-border has no height beyond the border: use repeat, mirror or clamp".into(),
        ));
    }
    let (w, h) = (height.width(), height.height());
    let mut heights = Vec::with_capacity(w as usize * h as usize);
    for y in 0..h {
        for x in 0..w {
            let t = height.texel(x, y);
            let v = 0.2126 * t.x + 0.7152 * t.y + 0.0722 * t.z;
            if !v.is_finite() {
                return Err(Error::Parameter(format!(
                    "height map texel ({x}, {y}) is {v}: expected a finite height"
                )));
            }
            heights.push(v);
        }
    }
    let at = |x: u32, y: u32| heights[y as usize * w as usize + x as usize] as f64;
    let s = strength as f64;
    let mut rgb = Vec::with_capacity(heights.len() * 3);
    for y in 0..h {
        let (y0, y1, dy) = neighbours(y, h, wrap[1]);
        for x in 0..w {
            let (x0, x1, dx) = neighbours(x, w, wrap[0]);
            let dhdx = (at(x1, y) - at(x0, y)) / dx;
            let dhdy = (at(x, y1) - at(x, y0)) / dy;
            // +Y up the image: the slope along it is −dh/dy.
            let n = glam::DVec3::new(-s * dhdx, s * dhdy, 1.0).normalize();
            let g = match green {
                GreenAxis::Gl => n.y,
                GreenAxis::Dx => -n.y,
            };
            for c in [n.x, g, n.z] {
                rgb.push((255.0 * (0.5 * c + 0.5) + 0.5).floor().clamp(0.0, 255.0) as u8);
            }
        }
    }
    Image::new(w, h, 3, ColorSpace::Linear, TexelData::U8(rgb))
}

/// The texels before and after `i` on an axis of `n` under `wrap`, and
/// the distance between the heights they stand for.
fn neighbours(i: u32, n: u32, wrap: Wrap) -> (u32, u32, f64) {
    let last = n - 1;
    match wrap {
        Wrap::Repeat => (
            if i == 0 { last } else { i - 1 },
            if i == last { 0 } else { i + 1 },
            2.0,
        ),
        // GL_MIRRORED_REPEAT: texel −1 is texel 0, texel n is texel n − 1.
        Wrap::MirroredRepeat => (i.saturating_sub(1), (i + 1).min(last), 2.0),
        _ => {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(last));
            (a, b, (b - a).max(1) as f64)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image::SampleFormat;

    fn rgb(img: &Image) -> &[u8] {
        match img.data() {
            TexelData::U8(d) => d,
            _ => panic!("expected 8-bit"),
        }
    }

    #[test]
    fn neighbours_follow_the_wrap_mode() {
        assert_eq!(neighbours(0, 4, Wrap::Repeat), (3, 1, 2.0));
        assert_eq!(neighbours(3, 4, Wrap::Repeat), (2, 0, 2.0));
        assert_eq!(neighbours(0, 4, Wrap::MirroredRepeat), (0, 1, 2.0));
        assert_eq!(neighbours(0, 4, Wrap::ClampToEdge), (0, 1, 1.0));
        assert_eq!(neighbours(2, 4, Wrap::ClampToEdge), (1, 3, 2.0));
        assert_eq!(neighbours(0, 1, Wrap::ClampToEdge), (0, 0, 1.0));
    }

    #[test]
    fn one_texel_images_are_flat() {
        let img = Image::from_fn(1, 1, 1, SampleFormat::U8, ColorSpace::Linear, |_, _| {
            [0.3; 4]
        })
        .unwrap();
        for wrap in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
            let n = bake_normal_map(&img, 10.0, GreenAxis::Gl, [wrap; 2]).unwrap();
            assert_eq!(rgb(&n), &[128, 128, 255]);
        }
    }
}
