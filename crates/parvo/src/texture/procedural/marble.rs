//! Marble: a colour ramp over a turbulence-perturbed sine, its veins fading
//! to the ramp's mean where they alias.

use super::footprint::{fractal_at, smoothstep, tile_count, turbulence, Footprint, Space};
use super::params::{check_finite, check_fractal, check_mapping, check_positive};
use super::ramp::{opaque, Ramp, Stop};
use crate::error::Result;
use crate::texture::context::TextureEvalContext;
use glam::{Vec3, Vec4};
use std::f32::consts::TAU;

/// Marble: `t = 0.5 + 0.5 sin(2 pi frequency x + amplitude T(noise_scale p))`
/// with `T` the turbulence, coloured by `ramp(t)`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Marble {
    /// Coordinates read (default `solid`).
    pub space: Space,
    /// Multiplies the texture-space point (default 1).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Vein periods per unit along x (default 2).
    pub frequency: f32,
    /// Phase perturbation by the turbulence, radians (default 6).
    pub amplitude: f32,
    /// Frequency of the turbulence (default 2).
    pub noise_scale: f32,
    /// Turbulence octaves, 1 to 32 (default 6).
    pub octaves: u32,
    /// Turbulence amplitude ratio between octaves (default 0.5).
    pub gain: f32,
    /// Seed (default 0).
    pub seed: u32,
    /// Uv space only: tile over the unit square (rounds `scale`,
    /// `frequency` and `noise_scale` to integers >= 1).
    pub tileable: bool,
    /// Colour ramp over t in [0, 1] (default dark grey vein to white).
    pub ramp: Ramp,
}

impl Default for Marble {
    fn default() -> Self {
        Marble {
            space: Space::Solid,
            scale: 1.0,
            offset: [0.0; 3],
            frequency: 2.0,
            amplitude: 6.0,
            noise_scale: 2.0,
            octaves: 6,
            gain: 0.5,
            seed: 0,
            tileable: false,
            ramp: Ramp(vec![
                Stop::new(0.0, [0.05, 0.05, 0.06]),
                Stop::new(0.35, [0.45, 0.45, 0.47]),
                Stop::new(0.7, [0.85, 0.85, 0.83]),
                Stop::new(1.0, [0.95, 0.95, 0.93]),
            ]),
        }
    }
}

/// Veins fade to the mean colour over this range of periods per footprint.
const VEIN_FADE: (f32, f32) = (0.25, 0.75);

impl Marble {
    pub(super) fn validate(&self) -> Result<()> {
        check_mapping("marble", self.scale, &self.offset)?;
        check_finite("marble", "frequency", &[self.frequency])?;
        check_finite("marble", "amplitude", &[self.amplitude])?;
        check_positive("marble", "noise_scale", self.noise_scale)?;
        check_fractal("marble", self.octaves, 2.0, self.gain)?;
        self.ramp.validate("marble", "ramp")
    }

    #[inline]
    pub(super) fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let tiled = self.tileable && self.space == Space::Uv;
        let (scale, frequency, noise_scale) = if tiled {
            (
                tile_count(self.scale),
                self.frequency.round(),
                tile_count(self.noise_scale),
            )
        } else {
            (self.scale, self.frequency, self.noise_scale)
        };
        let fp = Footprint::new(ctx, self.space, scale, self.offset);
        let fr = turbulence(self.octaves, self.gain, self.seed);
        let period = if tiled {
            (scale * noise_scale) as u32
        } else {
            0
        };
        let (t, dt) = fractal_at(&fr, &fp, noise_scale, Vec3::ONE, period);
        let phase = TAU * frequency * fp.p.x + self.amplitude * t;
        let dphase = Vec3::new(TAU * frequency, 0.0, 0.0) + self.amplitude * dt;
        let c = self.ramp.eval(0.5 + 0.5 * phase.sin());
        // Vein periods per footprint; fade to the mean colour where they alias.
        let periods = fp.extent(dphase) / TAU;
        let fade = smoothstep(VEIN_FADE.0, VEIN_FADE.1, periods);
        if fade > 0.0 {
            opaque(c.lerp(self.ramp.sine_mean(), fade))
        } else {
            opaque(c)
        }
    }
}
