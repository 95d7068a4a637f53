//! The checkerboard, box-filtered in closed form.

use super::footprint::{Footprint, Space};
use super::params::{check_finite, check_mapping};
use super::ramp::two_tone;
use super::waves::filtered_square_wave;
use crate::error::Result;
use crate::texture::context::TextureEvalContext;
use glam::Vec4;

/// Two-colour checkerboard: `color_a` where `floor(x) + floor(y) (+ floor(z))`
/// is even, `color_b` where it is odd.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Checker {
    /// Coordinates read (default `uv`; `solid` checks in 3D).
    pub space: Space,
    /// Squares per texture unit (default 8).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Colour of the even squares, linear RGB (default 0.8 grey).
    pub color_a: [f32; 3],
    /// Colour of the odd squares, linear RGB (default 0.2 grey).
    pub color_b: [f32; 3],
}

impl Default for Checker {
    fn default() -> Self {
        Checker {
            space: Space::Uv,
            scale: 8.0,
            offset: [0.0; 3],
            color_a: [0.8; 3],
            color_b: [0.2; 3],
        }
    }
}

impl Checker {
    pub(super) fn validate(&self) -> Result<()> {
        check_mapping("checker", self.scale, &self.offset)?;
        check_finite("checker", "color_a", &self.color_a)?;
        check_finite("checker", "color_b", &self.color_b)
    }

    #[inline]
    pub(super) fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        // Box-filter the product of square waves s(x) s(y) (s(z)): the average of
        // a separable function over a box is the product of the 1D averages.
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let w = fp.box_width();
        let mut s = filtered_square_wave(fp.p.x, w.x) * filtered_square_wave(fp.p.y, w.y);
        if self.space == Space::Solid {
            s *= filtered_square_wave(fp.p.z, w.z);
        }
        two_tone(self.color_b, self.color_a, 0.5 + 0.5 * s)
    }
}
