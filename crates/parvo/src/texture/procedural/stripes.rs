//! Parallel stripes, box-filtered in closed form over the footprint.

use super::footprint::{Footprint, Space};
use super::params::{check_finite, check_mapping, check_range};
use super::ramp::two_tone;
use super::waves::filtered_pulse2;
use crate::error::Result;
use crate::texture::context::TextureEvalContext;
use glam::{Vec3, Vec4};

/// Parallel stripes: `color_a` where `frac(s) < width`, `color_b` elsewhere,
/// with `s = x cos(angle) + y sin(angle)`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Stripes {
    /// Coordinates read (default `uv`).
    pub space: Space,
    /// Stripe periods per texture unit (default 8).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Direction across the stripes, degrees from the x (u) axis (default 0:
    /// stripes parallel to v).
    pub angle: f32,
    /// Fraction of each period in `color_a`, in [0, 1] (default 0.5).
    pub width: f32,
    /// Stripe colour, linear RGB (default 0.8 grey).
    pub color_a: [f32; 3],
    /// Gap colour, linear RGB (default 0.2 grey).
    pub color_b: [f32; 3],
}

impl Default for Stripes {
    fn default() -> Self {
        Stripes {
            space: Space::Uv,
            scale: 8.0,
            offset: [0.0; 3],
            angle: 0.0,
            width: 0.5,
            color_a: [0.8; 3],
            color_b: [0.2; 3],
        }
    }
}

impl Stripes {
    pub(super) fn validate(&self) -> Result<()> {
        check_mapping("stripes", self.scale, &self.offset)?;
        check_finite("stripes", "angle", &[self.angle])?;
        check_range("stripes", "width", self.width, 0.0, 1.0)?;
        check_finite("stripes", "color_a", &self.color_a)?;
        check_finite("stripes", "color_b", &self.color_b)
    }

    #[inline]
    pub(super) fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let (sin, cos) = self.angle.to_radians().sin_cos();
        let g = Vec3::new(cos, sin, 0.0);
        let s = g.dot(fp.p);
        let (a, b) = fp.edge_changes(g);
        let c = filtered_pulse2(s, self.width, a, b);
        two_tone(self.color_b, self.color_a, c)
    }
}
