//! Worley cellular noise through a colour ramp, fading to the mean distance
//! as the cells shrink under the footprint.

use super::footprint::{smoothstep, tiling, Footprint, Space};
use super::params::{check_finite, check_positive};
use super::ramp::{opaque, Ramp};
use crate::error::Result;
use crate::noise;
use crate::texture::context::TextureEvalContext;
use glam::Vec4;

/// Which cellular distance a [`Cellular`] texture shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellFeature {
    /// Distance to the nearest feature point.
    #[default]
    F1,
    /// Distance to the second-nearest feature point.
    F2,
    /// `F2 - F1`: cell borders.
    F2MinusF1,
}

/// Worley cellular noise (one feature point per cell) through a colour ramp.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Cellular {
    /// Coordinates read (default `uv`).
    pub space: Space,
    /// Cells per texture unit (default 8).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// `f1` (default), `f2` or `f2_minus_f1`.
    pub feature: CellFeature,
    /// Seed (default 0).
    pub seed: u32,
    /// Uv space only: tile over the unit square (rounds `scale` to an integer >= 1).
    pub tileable: bool,
    /// Colour ramp over the distance (default white at 0 to black at 1).
    pub ramp: Ramp,
}

impl Default for Cellular {
    fn default() -> Self {
        Cellular {
            space: Space::Uv,
            scale: 8.0,
            offset: [0.0; 3],
            feature: CellFeature::F1,
            seed: 0,
            tileable: false,
            ramp: Ramp::two([1.0; 3], [0.0; 3]),
        }
    }
}

impl Cellular {
    pub(super) fn validate(&self) -> Result<()> {
        check_positive("cellular", "scale", self.scale)?;
        check_finite("cellular", "offset", &self.offset)?;
        self.ramp.validate("cellular", "ramp")
    }

    #[inline]
    pub(super) fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let (scale, period) = tiling(self.tileable, self.space, self.scale);
        let fp = Footprint::new(ctx, self.space, scale, self.offset);
        let ((f1, f2), (m1, m2)) = match self.space {
            Space::Uv => (
                noise::worley2(fp.p.truncate(), period, self.seed),
                (noise::WORLEY2_F1_MEAN, noise::WORLEY2_F2_MEAN),
            ),
            Space::Solid => (
                noise::worley3(fp.p, self.seed),
                (noise::WORLEY3_F1_MEAN, noise::WORLEY3_F2_MEAN),
            ),
        };
        let (v, mean) = match self.feature {
            CellFeature::F1 => (f1, m1),
            CellFeature::F2 => (f2, m2),
            CellFeature::F2MinusF1 => (f2 - f1, m2 - m1),
        };
        // Cells smaller than the footprint fade to the ramp at the mean distance.
        let v = v + (mean - v) * smoothstep(0.25, 1.0, fp.width());
        opaque(self.ramp.eval(v))
    }
}
