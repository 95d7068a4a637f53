//! Fractal noise (fBm, turbulence, ridged multifractal) through a colour
//! ramp, band-limited by the footprint.

use super::footprint::{fractal_at, tiling, Footprint, Space};
use super::params::{check_finite, check_fractal, check_positive, check_range};
use super::ramp::{opaque, Ramp};
use crate::error::Result;
use crate::noise::{Basis, Fractal, FractalNoise};
use crate::texture::context::TextureEvalContext;
use glam::{Vec3, Vec4};

fn default_gray_ramp() -> Ramp {
    Ramp::two([0.0; 3], [1.0; 3])
}

/// A fractal noise through a colour ramp. The ramp is read at `0.5 + 0.5 v`
/// for fBm (`v` in [-1, 1]) and at `v` for turbulence and ridged (in [0, 1]).
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Noise {
    /// Coordinates read (default `uv`: 2D noise; `solid`: 3D noise).
    pub space: Space,
    /// Base-octave lattice cells per texture unit (default 4).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// `fbm` (default), `turbulence` or `ridged`.
    pub fractal: Fractal,
    /// `perlin` (default) or `value`.
    pub basis: Basis,
    /// Octaves, 1 to 32 (default 6).
    pub octaves: u32,
    /// Frequency ratio between octaves, > 1 (default 2).
    pub lacunarity: f32,
    /// Amplitude ratio between octaves in [0, 1], `lacunarity^-H` (default 0.5).
    pub gain: f32,
    /// Ridged: ridge offset (default 1).
    pub ridge_offset: f32,
    /// Ridged: gate gain (default 2).
    pub ridge_gain: f32,
    /// Seed (default 0).
    pub seed: u32,
    /// Uv space only: tile over the unit square (rounds `scale` to an integer >= 1).
    pub tileable: bool,
    /// Colour ramp (default black at 0 to white at 1).
    pub ramp: Ramp,
}

impl Default for Noise {
    fn default() -> Self {
        Noise {
            space: Space::Uv,
            scale: 4.0,
            offset: [0.0; 3],
            fractal: Fractal::Fbm,
            basis: Basis::Perlin,
            octaves: 6,
            lacunarity: 2.0,
            gain: 0.5,
            ridge_offset: 1.0,
            ridge_gain: 2.0,
            seed: 0,
            tileable: false,
            ramp: default_gray_ramp(),
        }
    }
}

impl Noise {
    pub(super) fn validate(&self) -> Result<()> {
        check_positive("noise", "scale", self.scale)?;
        check_finite("noise", "offset", &self.offset)?;
        check_fractal("noise", self.octaves, self.lacunarity, self.gain)?;
        check_range("noise", "ridge_offset", self.ridge_offset, 0.01, 4.0)?;
        check_range("noise", "ridge_gain", self.ridge_gain, 0.0, 16.0)?;
        self.ramp.validate("noise", "ramp")
    }

    fn fractal(&self) -> FractalNoise {
        FractalNoise {
            fractal: self.fractal,
            basis: self.basis,
            octaves: self.octaves,
            lacunarity: self.lacunarity,
            gain: self.gain,
            ridge_offset: self.ridge_offset,
            ridge_gain: self.ridge_gain,
            seed: self.seed,
        }
    }

    /// The band-limited fractal value at `ctx`.
    pub fn value(&self, ctx: &TextureEvalContext) -> f32 {
        let (scale, period) = tiling(self.tileable, self.space, self.scale);
        let fp = Footprint::new(ctx, self.space, scale, self.offset);
        fractal_at(&self.fractal(), &fp, 1.0, Vec3::ONE, period).0
    }

    #[inline]
    pub(super) fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let v = self.value(ctx);
        let t = match self.fractal {
            Fractal::Fbm => 0.5 + 0.5 * v,
            Fractal::Turbulence | Fractal::Ridged => v,
        };
        opaque(self.ramp.eval(t))
    }
}
