//! Wood: the lecture's procedure as written ([`LectureWood`]) and natural,
//! noise-perturbed growth rings ([`Wood`]), both filtered over the footprint.

use super::footprint::{fractal_at, parallelogram_filter, turbulence, Footprint, Space};
use super::params::{check_finite, check_fractal, check_mapping, check_positive};
use super::ramp::{opaque, two_tone, Ramp, Stop, Stops};
use super::waves::filtered_pulse2;
use crate::error::Result;
use crate::texture::context::TextureEvalContext;
use glam::{Vec3, Vec4};

const WOOD_LIGHT: [f32; 3] = [0.73, 0.48, 0.24];
const WOOD_DARK: [f32; 3] = [0.26, 0.10, 0.024];

/// The distance `r` of `p` from the z axis (the rings' centre line) and its
/// gradient `(x / r, y / r, 0)`, zero on the axis.
fn radial(p: Vec3) -> (f32, Vec3) {
    let (x, y) = (p.x, p.y);
    let r = (x * x + y * y).sqrt();
    let dr = if r > 0.0 {
        Vec3::new(x / r, y / r, 0.0)
    } else {
        Vec3::ZERO
    };
    (r, dr)
}

/// The lecture's wood procedure, literally:
///
/// ```text
/// radius := sqrt(x*x + y*y)
/// grain  := round(radius) mod 80
/// if grain < 40 then light else dark
/// ```
///
/// with `(x, y, _) = scale * p + offset` in texture space (solid space: the
/// rings are cylinders around the z axis; uv space: circles around uv (0, 0)).
/// With `scale = 1` the rings are 80 texture units apart (light for radius in
/// `[80k - 0.5, 80k + 39.5)`), as in the lecture, where x, y are in pixel-like
/// units: use e.g. `scale = 400` to see several rings over uv [0, 1].
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LectureWood {
    /// Coordinates read (default `solid`).
    pub space: Space,
    /// Multiplies the texture-space point (default 1).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// `(r_light, g_light, b_light)`, linear RGB.
    pub light: [f32; 3],
    /// `(r_dark, g_dark, b_dark)`, linear RGB.
    pub dark: [f32; 3],
}

impl Default for LectureWood {
    fn default() -> Self {
        LectureWood {
            space: Space::Solid,
            scale: 1.0,
            offset: [0.0; 3],
            light: WOOD_LIGHT,
            dark: WOOD_DARK,
        }
    }
}

impl LectureWood {
    pub(super) fn validate(&self) -> Result<()> {
        check_mapping("lecture_wood", self.scale, &self.offset)?;
        check_finite("lecture_wood", "light", &self.light)?;
        check_finite("lecture_wood", "dark", &self.dark)
    }

    /// The fraction of the footprint that is light (exactly 1 or 0 for a point).
    #[inline]
    fn light_fraction(&self, ctx: &TextureEvalContext) -> f32 {
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let (radius, dr) = radial(fp.p);
        // Radial changes of the footprint edges, grad r . dpdx and grad r . dpdy.
        let (a, b) = if radius > 0.0 {
            fp.edge_changes(dr)
        } else {
            (fp.dpdx.truncate().length(), fp.dpdy.truncate().length())
        };
        if a > 1e-6 {
            // light <=> frac((radius + 0.5) / 80) < 1/2: a pulse train in radius.
            filtered_pulse2((radius + 0.5) / 80.0, 0.5, a / 80.0, b / 80.0)
        } else {
            // The procedure as written (Pascal's round: half away from zero).
            let grain = (radius.round() as i64).rem_euclid(80);
            if grain < 40 {
                1.0
            } else {
                0.0
            }
        }
    }

    #[inline]
    pub(super) fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let l = self.light_fraction(ctx);
        two_tone(self.dark, self.light, l)
    }
}

/// Natural wood: growth rings around the z axis (solid space; around uv (0, 0)
/// in uv space), perturbed by turbulence,
/// `R = ring_frequency (sqrt(x^2 + y^2) + turbulence T(noise_scale (x, y, z / stretch)))`,
/// coloured by the ring profile `ramp(frac(R))`.
#[derive(Clone, Debug, PartialEq, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Wood {
    /// Coordinates read (default `solid`).
    pub space: Space,
    /// Multiplies the texture-space point (default 1).
    pub scale: f32,
    /// Added after scaling (default 0).
    pub offset: [f32; 3],
    /// Rings per unit of radius (default 8).
    pub ring_frequency: f32,
    /// Amplitude of the radius perturbation, in radius units (default 0.06).
    pub turbulence: f32,
    /// Frequency of the perturbing turbulence (default 3).
    pub noise_scale: f32,
    /// Elongation of the noise along the trunk axis z (default 4).
    pub stretch: f32,
    /// Turbulence octaves, 1 to 32 (default 4).
    pub octaves: u32,
    /// Turbulence amplitude ratio between octaves (default 0.5).
    pub gain: f32,
    /// Seed (default 0).
    pub seed: u32,
    /// Earlywood (start of a ring), linear RGB.
    pub light: [f32; 3],
    /// Latewood (end of a ring), linear RGB.
    pub dark: [f32; 3],
    /// Optional ring profile over [0, 1) replacing the light-to-dark default
    /// (light at 0, 35 % towards dark at 0.7, dark at 0.95 and 1).
    pub ramp: Option<Ramp>,
}

impl Default for Wood {
    fn default() -> Self {
        Wood {
            space: Space::Solid,
            scale: 1.0,
            offset: [0.0; 3],
            ring_frequency: 8.0,
            turbulence: 0.06,
            noise_scale: 3.0,
            stretch: 4.0,
            octaves: 4,
            gain: 0.5,
            seed: 0,
            light: WOOD_LIGHT,
            dark: WOOD_DARK,
            ramp: None,
        }
    }
}

impl Wood {
    pub(super) fn validate(&self) -> Result<()> {
        check_mapping("wood", self.scale, &self.offset)?;
        check_finite("wood", "ring_frequency", &[self.ring_frequency])?;
        check_finite("wood", "turbulence", &[self.turbulence])?;
        check_positive("wood", "noise_scale", self.noise_scale)?;
        check_positive("wood", "stretch", self.stretch)?;
        check_fractal("wood", self.octaves, 2.0, self.gain)?;
        check_finite("wood", "light", &self.light)?;
        check_finite("wood", "dark", &self.dark)?;
        if let Some(r) = &self.ramp {
            r.validate("wood", "ramp")?;
        }
        Ok(())
    }

    /// The ring profile: `ramp`, or the default built from `light` and `dark`.
    pub fn profile(&self) -> Ramp {
        match &self.ramp {
            Some(r) => r.clone(),
            None => Ramp(self.default_profile().to_vec()),
        }
    }

    fn default_profile(&self) -> [Stop; 4] {
        let (l, d) = (Vec3::from(self.light), Vec3::from(self.dark));
        [
            Stop::new(0.0, self.light),
            Stop::new(0.7, l.lerp(d, 0.35).into()),
            Stop::new(0.95, self.dark),
            Stop::new(1.0, self.dark),
        ]
    }

    /// The ring coordinate `R` and its gradient with respect to the pattern coordinates.
    #[inline]
    fn rings(&self, fp: &Footprint) -> (f32, Vec3) {
        let (r, dr) = radial(fp.p);
        let (t, dt) = if self.turbulence != 0.0 {
            let fr = turbulence(self.octaves, self.gain, self.seed);
            let stretch = Vec3::new(1.0, 1.0, 1.0 / self.stretch);
            fractal_at(&fr, fp, self.noise_scale, stretch, 0)
        } else {
            (0.0, Vec3::ZERO)
        };
        (
            self.ring_frequency * (r + self.turbulence * t),
            self.ring_frequency * (dr + self.turbulence * dt),
        )
    }

    #[inline]
    pub(super) fn eval(&self, ctx: &TextureEvalContext) -> Vec4 {
        let fp = Footprint::new(ctx, self.space, self.scale, self.offset);
        let (ring, grad) = self.rings(&fp);
        // Filter the periodic ring profile over the footprint's extent in R;
        // rings finer than the footprint average to the profile's mean colour.
        let (a, b) = fp.edge_changes(grad);
        let default;
        let profile = Stops(match &self.ramp {
            Some(r) => &r.0,
            None => {
                default = self.default_profile();
                &default
            }
        });
        opaque(parallelogram_filter(ring, a, b, |x, w| {
            profile.periodic_box(x, w)
        }))
    }
}
