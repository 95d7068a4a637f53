//! KHR_lights_punctual: directional, point and spot lights of the nodes as
//! the lecture's lights (point and spot fall off as 1/d²: `kq = 1`), the
//! spot cone's smooth step matched by a `cos^e` exponent.

use super::loader::Loader;
use crate::light::{Light, LightKind};
use ::gltf as gl;
use glam::{DMat4, DVec3, Vec3};

impl Loader<'_> {
    /// Adds the light of a node at `world`, or warns why not.
    pub(super) fn light(&mut self, light: &gl::khr_lights_punctual::Light, world: &DMat4) {
        let [r, g, b] = light.color();
        let s = Vec3::new(r, g, b) * light.intensity();
        let position = world.transform_point3(DVec3::ZERO).as_vec3();
        let fwd = world
            .transform_vector3(DVec3::NEG_Z)
            .normalize_or_zero()
            .as_vec3();
        let point = |kind| Light {
            kind,
            s_amb: Vec3::ZERO,
            s_diff: s,
            s_spec: s,
            kc: 0.0,
            kl: 0.0,
            kq: 1.0,
            projector: None,
            shadow: None,
        };
        let l = match light.kind() {
            gl::khr_lights_punctual::Kind::Directional => Light {
                kind: LightKind::Directional { direction: -fwd },
                s_amb: Vec3::ZERO,
                s_diff: s,
                s_spec: s,
                ..Light::default()
            },
            gl::khr_lights_punctual::Kind::Point => point(LightKind::Point { position }),
            gl::khr_lights_punctual::Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => point(LightKind::Spot {
                position,
                direction: fwd,
                cutoff_deg: outer_cone_angle.to_degrees().clamp(0.0, 90.0),
                exponent: spot_exponent(inner_cone_angle, outer_cone_angle),
            }),
        };
        if light.range().is_some() {
            self.warn(format!(
                "{}: KHR_lights_punctual `range` is ignored (the falloff stays 1/d²)",
                self.path.display()
            ));
        }
        if fwd == Vec3::ZERO {
            self.warn(format!(
                "{}: lights[{}]: degenerate direction; skipped",
                self.path.display(),
                light.index()
            ));
        } else {
            self.asset.lights.push(l);
        }
    }
}

/// The spot exponent for a glTF cone: 0 for a hard edge (inner = outer),
/// else the `e` with `cos(mid)^e = 1/2` at the middle angle between the
/// inner and outer cone, so the lecture's `cos^e` falloff halves where
/// glTF's smooth step does.
fn spot_exponent(inner: f32, outer: f32) -> f32 {
    let (inner, outer) = (inner.max(0.0) as f64, outer.max(0.0) as f64);
    if outer - inner < 1e-6 {
        return 0.0;
    }
    let mid = (inner + outer) / 2.0;
    let e = (0.5f64).ln() / mid.cos().ln();
    if e.is_finite() {
        e.clamp(0.0, 128.0) as f32
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spot_exponent_halves_at_the_middle_angle() {
        let e = spot_exponent(0.0, 0.5);
        assert!(((0.25f64).cos().powf(e as f64) - 0.5).abs() < 1e-5);
        assert_eq!(spot_exponent(0.3, 0.3), 0.0);
    }
}
