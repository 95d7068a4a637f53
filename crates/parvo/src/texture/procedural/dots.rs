//! A grid of round dots (balls in solid space), edge-antialiased, fading to
//! their coverage as the cells shrink under the footprint.

use super::footprint::{smoothstep, Footprint, Space};
use super::params::{check_finite, check_mapping, check_range};
use super::ramp::two_tone;
use crate::error::Result;
use crate::texture::context::TextureEvalContext;
use glam::{Vec3, Vec4};
use std::f32::consts::PI;

/// A dot of `radius` (in cells) centred in every unit cell (a ball in every
/// unit cube in solid space).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dots {
    /// Coordinates read (default `uv`).
    pub space: Space,
    /// Cells per texture unit (default 8).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Dot radius in cell units, in [0, 0.5] (default 0.3).
    pub radius: f32,
    /// Dot colour, linear RGB (default 0.8 grey).
    pub color: [f32; 3],
    /// Background colour, linear RGB (default 0.2 grey).
    pub background: [f32; 3],
}

impl Default for Dots {
    fn default() -> Self {
        Dots {
            space: Space::Uv,
            scale: 8.0,
            offset: [0.0; 3],
            radius: 0.3,
            color: [0.8; 3],
            background: [0.2; 3],
        }
    }
}

impl Dots {
    pub(super) fn validate(&self) -> Result<()> {
        check_mapping("dots", self.scale, &self.offset)?;
        check_range("dots", "radius", self.radius, 0.0, 0.5)?;
        check_finite("dots", "color", &self.color)?;
        check_finite("dots", "background", &self.background)
    }

    /// Area (volume) fraction of a cell inside the dot.
    fn coverage_mean(&self) -> f32 {
        match self.space {
            Space::Uv => PI * self.radius * self.radius,
            Space::Solid => 4.0 / 3.0 * PI * self.radius.powi(3),
        }
    }

    #[inline]
    pub(super) fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let mut local = fp.p - fp.p.floor() - Vec3::splat(0.5);
        if self.space == Space::Uv {
            local.z = 0.0;
        }
        let d = local.length() - self.radius;
        let w = fp.width();
        // Edge: linear coverage ramp over one footprint width; then fade to
        // the mean coverage as cells shrink to a pixel.
        let edge = if w > 1e-6 {
            (0.5 - d / w).clamp(0.0, 1.0)
        } else if d < 0.0 {
            1.0
        } else {
            0.0
        };
        let c = edge + (self.coverage_mean() - edge) * smoothstep(0.25, 1.0, w);
        two_tone(self.background, self.color, c)
    }
}
