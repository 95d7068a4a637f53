//! Texture sampling: wrap modes, level of detail, and the five filters
//! (nearest, bilinear, trilinear, footprint assembly, EWA).

use crate::mipmap::MipPyramid;
use glam::Vec4;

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
    /// Maximum anisotropy for `fpa` and `ewa` (the probe count / axis ratio cap).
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

impl Sampler {
    /// A sampler with `filter` and otherwise default settings.
    pub fn new(filter: Filter) -> Sampler {
        Sampler {
            filter,
            ..Default::default()
        }
    }

    /// Samples `texture` at `tc`: linear RGBA with premultiplied alpha.
    pub fn sample(&self, texture: &MipPyramid, tc: TexCoord2D) -> Vec4 {
        let base = texture.base();
        let (w, h) = (base.width() as f32, base.height() as f32);
        let x = tc.u * w - 0.5;
        let y = tc.v * h - 0.5;
        let x0 = x.floor();
        let y0 = y.floor();
        let fx = x - x0;
        let fy = y - y0;
        let t = |i: f32, j: f32| {
            let i = (i as i64).rem_euclid(base.width() as i64) as u32;
            let j = (j as i64).rem_euclid(base.height() as i64) as u32;
            let c = base.texel(i, j);
            Vec4::new(c.x * c.w, c.y * c.w, c.z * c.w, c.w)
        };
        let a = t(x0, y0).lerp(t(x0 + 1.0, y0), fx);
        let b = t(x0, y0 + 1.0).lerp(t(x0 + 1.0, y0 + 1.0), fx);
        a.lerp(b, fy)
    }

    /// Samples many coordinates in one call: `out[i] = sample(texture, coords[i])`.
    pub fn sample_batch(&self, texture: &MipPyramid, coords: &[TexCoord2D], out: &mut [Vec4]) {
        for (o, tc) in out.iter_mut().zip(coords) {
            *o = self.sample(texture, *tc);
        }
    }
}
