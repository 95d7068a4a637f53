//! Sampling settings: the value types that say how a texture is read: wrap
//! modes, filters, a texture coordinate with its derivatives, and the
//! sampler's settings.
//!
//! A leaf that both the pyramid (wrap modes for its kernels' taps) and the
//! sampler import; it imports neither. The sampler re-exports its types.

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
    /// Bilinear on the two levels around GL's level of detail log2(rho),
    /// rho = the length of the footprint's longer edge vector, blended
    /// (GL_LINEAR_MIPMAP_LINEAR).
    #[default]
    Trilinear,
    /// Footprint assembly: several trilinear probes along the footprint's major axis.
    Fpa,
    /// Elliptical weighted average (Heckbert 1989) with a Gaussian filter.
    Ewa,
    /// The box-weighted integral of the bilinear texture over the
    /// footprint parallelogram, from per-line prefix sums.
    Area,
}

impl Filter {
    /// All filters, cheapest first.
    pub const ALL: [Filter; 6] = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Fpa,
        Filter::Ewa,
        Filter::Area,
    ];

    /// The filter's name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Filter::Nearest => "nearest",
            Filter::Bilinear => "bilinear",
            Filter::Trilinear => "trilinear",
            Filter::Fpa => "fpa",
            Filter::Ewa => "ewa",
            Filter::Area => "area",
        }
    }

    /// The filter called `name` (see [`Filter::name`]).
    pub fn from_name(name: &str) -> Option<Filter> {
        Filter::ALL.into_iter().find(|f| f.name() == name)
    }

    /// Whether the filter reads mip levels (and so needs a pyramid).
    pub fn uses_mipmaps(self) -> bool {
        matches!(
            self,
            Filter::Trilinear | Filter::Fpa | Filter::Ewa | Filter::Area
        )
    }
}

impl Wrap {
    /// All wrap modes.
    pub const ALL: [Wrap; 4] = [
        Wrap::Repeat,
        Wrap::MirroredRepeat,
        Wrap::ClampToEdge,
        Wrap::ClampToBorder,
    ];

    /// The mode's name as used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Wrap::Repeat => "repeat",
            Wrap::MirroredRepeat => "mirror",
            Wrap::ClampToEdge => "clamp",
            Wrap::ClampToBorder => "border",
        }
    }

    /// The mode called `name` (see [`Wrap::name`]).
    pub fn from_name(name: &str) -> Option<Wrap> {
        Wrap::ALL.into_iter().find(|w| w.name() == name)
    }

    /// Wraps texel index `i` into `0..n`, or `None` outside a clamp-to-border axis.
    #[inline(always)]
    pub fn texel_index(self, i: i32, n: i32) -> Option<i32> {
        match self {
            Wrap::Repeat => Some(if n & (n - 1) == 0 {
                i & (n - 1)
            } else {
                i.rem_euclid(n)
            }),
            Wrap::MirroredRepeat => {
                let k = (i as i64).rem_euclid(2 * n as i64) as i32;
                Some(if k < n { k } else { 2 * n - 1 - k })
            }
            Wrap::ClampToEdge => Some(i.clamp(0, n - 1)),
            Wrap::ClampToBorder => (0..n).contains(&i).then_some(i),
        }
    }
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
    /// Maximum anisotropy for `fpa` and `ewa` (the probe count / axis ratio cap), at least 1.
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

    /// The same sampler with wrap mode `wrap` on both axes.
    pub fn with_wrap(mut self, wrap: Wrap) -> Sampler {
        self.wrap_u = wrap;
        self.wrap_v = wrap;
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_indices_on_a_3_texel_axis() {
        let n = 3;
        let r: Vec<_> = (-4..7).map(|i| Wrap::Repeat.texel_index(i, n)).collect();
        assert_eq!(r, [2, 0, 1, 2, 0, 1, 2, 0, 1, 2, 0].map(Some));
        let m: Vec<_> = (-4..7)
            .map(|i| Wrap::MirroredRepeat.texel_index(i, n))
            .collect();
        // ... 2 1 0 | 0 1 2 | 2 1 0 | 0 ...
        assert_eq!(m, [2, 2, 1, 0, 0, 1, 2, 2, 1, 0, 0].map(Some));
        let c: Vec<_> = (-2..5)
            .map(|i| Wrap::ClampToEdge.texel_index(i, n))
            .collect();
        assert_eq!(c, [0, 0, 0, 1, 2, 2, 2].map(Some));
        let b: Vec<_> = (-2..5)
            .map(|i| Wrap::ClampToBorder.texel_index(i, n))
            .collect();
        assert_eq!(b, [None, None, Some(0), Some(1), Some(2), None, None]);
        // Power-of-two fast path agrees with the general rule.
        for i in -20..20 {
            assert_eq!(Wrap::Repeat.texel_index(i, 4), Some(i.rem_euclid(4)));
        }
    }
}
