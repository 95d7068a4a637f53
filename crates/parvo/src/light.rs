//! Light sources of the extended Blinn-Phong model: point, directional and
//! spot lights with the lecture's colours `s_amb`, `s_diff`, `s_spec` and
//! attenuation `d = 1 / (kc + kl·dist + kq·dist²)`.

use glam::Vec3;

/// Where a light is and where it shines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    /// A point light at `position`, shining in all directions.
    Point {
        /// World position.
        position: Vec3,
    },
    /// A light at infinity; `direction` points *towards* the light
    /// (OpenGL's w = 0 convention). Attenuation and spot factor are 1.
    Directional {
        /// Direction towards the light (normalised when prepared).
        direction: Vec3,
    },
    /// A point light restricted to a cone around `direction`.
    Spot {
        /// World position.
        position: Vec3,
        /// The cone axis, pointing away from the light (normalised when prepared).
        direction: Vec3,
        /// Half-angle of the cone in degrees; 180 = no cone.
        cutoff_deg: f32,
        /// Spot exponent: c_spot = cos(angle)^exponent inside the cone.
        exponent: f32,
    },
}

/// A light source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Position, direction and cone.
    pub kind: LightKind,
    /// Ambient colour `s_amb`.
    pub s_amb: Vec3,
    /// Diffuse colour `s_diff`.
    pub s_diff: Vec3,
    /// Specular colour `s_spec`.
    pub s_spec: Vec3,
    /// Constant attenuation.
    pub kc: f32,
    /// Linear attenuation.
    pub kl: f32,
    /// Quadratic attenuation.
    pub kq: f32,
    /// A texture projected through the light's own frustum (the lecture's
    /// mode 7, "Modulation einer Lichtquelle"); spot lights only.
    pub projector: Option<Projector>,
    /// Shadow mapping: `None` (the default) casts no shadows.
    pub shadow: Option<Shadow>,
}

/// A light's shadow map: a depth map from the light (perspective for spot
/// lights and projectors, six faces of a cube for point lights,
/// orthographic over the scene's bounds for directional lights), looked up
/// with a bias and a filtered edge (docs/scene-format.md, "Shadows").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shadow {
    /// Texels per side of the map (of each cube face).
    pub map_size: u32,
    /// Constant depth bias, world units.
    pub bias: f32,
    /// Slope-scaled bias, in map texels: the bias grows by
    /// `slope_bias · texel size · tan θ` (θ between normal and light).
    pub slope_bias: f32,
    /// Percentage-closer filter radius in texels: the depth comparisons of
    /// the texels within `pcf` of the lookup, weighted by a tent
    /// `(1 − |dx|/pcf)(1 − |dy|/pcf)`; 0 compares the nearest texel only.
    pub pcf: f32,
}

impl Default for Shadow {
    fn default() -> Self {
        Shadow {
            map_size: 1024,
            bias: 0.005,
            slope_bias: 1.5,
            pcf: 1.5,
        }
    }
}

/// A slide projector: the light's colours are multiplied by the texture
/// seen through a perspective frustum from the light's position along its
/// spot direction, `L ~ C_tex(F_invmap(L))`. Outside the frustum, and
/// behind the light, the light is off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Projector {
    /// Index into the scene's textures.
    pub texture: usize,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f32,
    /// Width over height of the projected image.
    pub aspect: f32,
    /// Up direction of the projected image.
    pub up: Vec3,
    /// Sampler replacing the texture's own.
    pub sampler: Option<crate::sampler::Sampler>,
}

impl Default for Light {
    fn default() -> Self {
        Light {
            kind: LightKind::Point {
                position: Vec3::ZERO,
            },
            s_amb: Vec3::ZERO,
            s_diff: Vec3::ONE,
            s_spec: Vec3::ONE,
            kc: 1.0,
            kl: 0.0,
            kq: 0.0,
            projector: None,
            shadow: None,
        }
    }
}

/// An exponent `x^e` evaluated exactly by repeated squaring when `e` is a
/// small whole number (all the usual shininess values), else by `powf`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exponent {
    /// A whole exponent.
    Int(u32),
    /// Any other exponent.
    Real(f32),
}

impl Exponent {
    /// The exponent `e`.
    pub fn new(e: f32) -> Exponent {
        if (0.0..=65536.0).contains(&e) && e.fract() == 0.0 {
            Exponent::Int(e as u32)
        } else {
            Exponent::Real(e)
        }
    }

    /// `x^e` for `x >= 0`.
    #[inline(always)]
    pub fn pow(self, x: f32) -> f32 {
        match self {
            Exponent::Int(mut n) => {
                let mut base = x;
                let mut acc = 1.0f32;
                while n > 0 {
                    if n & 1 == 1 {
                        acc *= base;
                    }
                    base *= base;
                    n >>= 1;
                }
                acc
            }
            Exponent::Real(e) => x.powf(e),
        }
    }
}

/// A light with everything the per-pixel loop needs precomputed (f32).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedLight {
    /// Positional (point or spot) or directional.
    pub positional: bool,
    /// Position (positional lights).
    pub position: Vec3,
    /// Normalised direction towards the light (directional lights).
    pub to_light: Vec3,
    /// Whether there is a cone (spot light with cutoff < 180°).
    pub has_cone: bool,
    /// Normalised cone axis.
    pub spot_dir: Vec3,
    /// cos(cutoff).
    pub cos_cutoff: f32,
    /// Spot exponent.
    pub spot_exp: Exponent,
    /// Ambient colour.
    pub s_amb: Vec3,
    /// Diffuse colour.
    pub s_diff: Vec3,
    /// Specular colour.
    pub s_spec: Vec3,
    /// Attenuation coefficients.
    pub kc: f32,
    /// Linear attenuation.
    pub kl: f32,
    /// Quadratic attenuation.
    pub kq: f32,
    /// The projected texture, if any.
    pub projector: Option<PreparedProjector>,
    /// Whether the light casts shadows (its diffuse and specular terms are
    /// scaled by the shadow map's visibility).
    pub shadowed: bool,
}

/// A projector ready for lookups: rows 0, 1 and 3 of its
/// `clip_from_world = perspective · lookAt(position, position + dir, up)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PreparedProjector {
    /// Index into the scene's textures.
    pub texture: usize,
    /// Sampler replacing the texture's own.
    pub sampler: Option<crate::sampler::Sampler>,
    /// Rows x, y and w of `clip_from_world`.
    pub rows: [glam::Vec4; 3],
}

impl PreparedProjector {
    /// Texture coordinates `(s, t)` of world point `p` with their screen
    /// derivatives from `dpdx`, `dpdy`: `s = (1 + x/w)/2`, `t = (1 − y/w)/2`
    /// (the image's top row towards `up`). `None` behind the projector.
    #[inline]
    pub fn coords(&self, p: Vec3, dpdx: Vec3, dpdy: Vec3) -> Option<crate::sampler::TexCoord2D> {
        let [rx, ry, rw] = self.rows;
        let h = p.extend(1.0);
        let (x, y, w) = (rx.dot(h), ry.dot(h), rw.dot(h));
        // Behind the projector (or NaN).
        if w.is_nan() || w <= 0.0 {
            return None;
        }
        let inv = 1.0 / w;
        let (sx, sy) = (x * inv, y * inv);
        // d(x/w)/dp = (rx − (x/w) rw) / w
        let gs = (rx.truncate() - sx * rw.truncate()) * (0.5 * inv);
        let gt = (ry.truncate() - sy * rw.truncate()) * (-0.5 * inv);
        Some(crate::sampler::TexCoord2D {
            u: 0.5 + 0.5 * sx,
            v: 0.5 - 0.5 * sy,
            dudx: gs.dot(dpdx),
            dvdx: gt.dot(dpdx),
            dudy: gs.dot(dpdy),
            dvdy: gt.dot(dpdy),
        })
    }
}

impl Light {
    /// The light moved by `m` (an asset's placement or up-axis turn):
    /// positions by `m`, a spot's direction and a projector's up by `m`, a
    /// directional light's direction by its inverse transpose, directions
    /// renormalised.
    pub(crate) fn transformed(&self, m: &glam::DMat4) -> Light {
        let dir = |d: Vec3, by: &glam::DMat4| {
            by.transform_vector3(d.as_dvec3())
                .normalize_or_zero()
                .as_vec3()
        };
        let at = |p: Vec3| m.transform_point3(p.as_dvec3()).as_vec3();
        let mut l = *self;
        l.kind = match self.kind {
            LightKind::Point { position } => LightKind::Point {
                position: at(position),
            },
            LightKind::Directional { direction } => LightKind::Directional {
                direction: dir(direction, &m.inverse().transpose()),
            },
            LightKind::Spot {
                position,
                direction,
                cutoff_deg,
                exponent,
            } => LightKind::Spot {
                position: at(position),
                direction: dir(direction, m),
                cutoff_deg,
                exponent,
            },
        };
        if let Some(pr) = &mut l.projector {
            pr.up = dir(pr.up, m);
        }
        l
    }

    /// The light prepared for shading.
    pub fn prepare(&self) -> PreparedLight {
        let mut p = PreparedLight {
            positional: true,
            position: Vec3::ZERO,
            to_light: Vec3::Y,
            has_cone: false,
            spot_dir: Vec3::NEG_Z,
            cos_cutoff: -1.0,
            spot_exp: Exponent::Int(0),
            s_amb: self.s_amb,
            s_diff: self.s_diff,
            s_spec: self.s_spec,
            kc: self.kc,
            kl: self.kl,
            kq: self.kq,
            projector: None,
            shadowed: self.shadow.is_some(),
        };
        match self.kind {
            LightKind::Point { position } => p.position = position,
            LightKind::Directional { direction } => {
                p.positional = false;
                p.to_light = direction.normalize_or_zero();
            }
            LightKind::Spot {
                position,
                direction,
                cutoff_deg,
                exponent,
            } => {
                p.position = position;
                if cutoff_deg < 180.0 {
                    p.has_cone = true;
                    p.spot_dir = direction.normalize_or_zero();
                    p.cos_cutoff = (cutoff_deg as f64).to_radians().cos() as f32;
                    p.spot_exp = Exponent::new(exponent);
                }
                if let Some(pr) = &self.projector {
                    let eye = position.as_dvec3();
                    let dir = direction.as_dvec3();
                    let view = crate::math::look_at(eye, eye + dir, pr.up.as_dvec3());
                    let proj = crate::math::perspective(
                        pr.fov_y_deg as f64,
                        pr.aspect as f64,
                        0.01,
                        100.0,
                    );
                    let m = (proj * view).transpose();
                    p.projector = Some(PreparedProjector {
                        texture: pr.texture,
                        sampler: pr.sampler,
                        rows: [m.x_axis, m.y_axis, m.w_axis].map(|r| r.as_vec4()),
                    });
                }
            }
        }
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integer_exponents_are_exact_products() {
        let e = Exponent::new(5.0);
        assert_eq!(e, Exponent::Int(5));
        assert_eq!(e.pow(0.5), 0.03125);
        assert_eq!(Exponent::new(0.0).pow(0.0), 1.0);
        assert_eq!(Exponent::new(2.5), Exponent::Real(2.5));
    }
}
