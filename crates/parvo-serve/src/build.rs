//! From a loaded scene or model and a request's settings to the scene to
//! render: the CLI's overrides (size, spp, filter, anisotropy), and the
//! explorer's (LOD bias, shading, layers, orbit, zoom).

use crate::params::RenderParams;
use parvo::glam::DVec3;
use parvo::{orbit_cameras, Asset, Camera, Orbit, Scene, SceneLimits, StageOptions};

/// A scene file or a model, as loaded once and cached.
pub enum Loaded {
    /// A scene file.
    Scene(Scene),
    /// A model, put on stage per request.
    Model(Asset),
}

impl Loaded {
    /// The scene to render for `p`.
    pub fn scene_for(&self, p: &RenderParams) -> Result<Scene, parvo::Error> {
        let mut scene = match self {
            Loaded::Scene(s) => {
                let mut s = s.clone();
                if p.view.is_some() || p.zoom.is_some() {
                    let (az, el) = p.view.unwrap_or((0.0, 0.0));
                    s.camera = orbit_scene_camera(s.camera, az, el, p.zoom.unwrap_or(1.0));
                }
                s
            }
            Loaded::Model(a) => {
                let d = StageOptions::default();
                let (az, el) = p
                    .view
                    .unwrap_or((Orbit::ISO.azimuth_deg, Orbit::ISO.elevation_deg));
                let stage = StageOptions {
                    orbit: Orbit {
                        azimuth_deg: az,
                        elevation_deg: el,
                    },
                    width: p.width.unwrap_or(d.width),
                    height: p.height.unwrap_or(d.height),
                    spp: p.spp.unwrap_or(d.spp),
                    ..d
                };
                let bounds = a
                    .bounds()
                    .ok_or_else(|| parvo::Error::Parameter("the model has no triangles".into()))?;
                let aspect = stage.width as f64 / stage.height as f64;
                let mut cam = orbit_cameras(
                    bounds,
                    &[stage.orbit],
                    stage.fov_y_deg,
                    aspect,
                    stage.margin,
                )[0];
                if let Some(z) = p.zoom {
                    cam.eye = cam.target + (cam.eye - cam.target) / z;
                }
                a.scene_with_camera(cam, &stage)
            }
        };
        parvo::RenderSettings {
            width: p.width,
            height: p.height,
            spp: p.spp,
            filter: p.filter,
            max_aniso: p.max_aniso,
            ..Default::default()
        }
        .apply(&mut scene);
        if let Some(b) = p.lod_bias {
            for t in &mut scene.textures {
                if let Some(s) = t.sampler_mut() {
                    s.lod_bias = b;
                }
            }
            for m in &mut scene.materials {
                for l in &mut m.layers {
                    if let Some(s) = &mut l.sampler {
                        s.lod_bias = b;
                    }
                }
            }
        }
        if let Some(s) = p.shading {
            scene.shading = s;
        }
        if let Some(keep) = &p.layers {
            for m in &mut scene.materials {
                m.layers.retain(|l| keep.contains(&l.mode));
            }
        }
        SceneLimits::default().render.check(&scene.image)?;
        Ok(scene)
    }
}

/// The scene's camera turned about its target: `az` degrees about its up,
/// then `el` degrees up (the result kept within ±89° of the up axis), the
/// distance divided by `zoom`.
pub fn orbit_scene_camera(c: Camera, az: f64, el: f64, zoom: f64) -> Camera {
    let up = c.up.normalize_or(DVec3::Y);
    let off = c.eye - c.target;
    let dist = off.length();
    if dist.is_nan() || dist <= 0.0 {
        return c;
    }
    let dir = off / dist;
    // The direction as azimuth (about `up`) and elevation (from the plane
    // normal to `up`), in a frame whose reference is the camera's own.
    let el0 = dir.dot(up).clamp(-1.0, 1.0).asin();
    let flat = (dir - up * dir.dot(up)).normalize_or(up.any_orthonormal_vector());
    let side = up.cross(flat);
    let a = az.to_radians();
    let e = (el0 + el.to_radians()).clamp(-89f64.to_radians(), 89f64.to_radians());
    let h = flat * a.cos() + side * a.sin();
    let new_dir = h * e.cos() + up * e.sin();
    Camera {
        eye: c.target + new_dir * (dist / zoom),
        ..c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orbiting_keeps_the_distance_and_zero_is_the_scene_camera() {
        let c = Camera {
            eye: DVec3::new(0.0, 2.0, 5.0),
            ..Camera::default()
        };
        let same = orbit_scene_camera(c, 0.0, 0.0, 1.0);
        assert!((same.eye - c.eye).length() < 1e-9);
        let o = orbit_scene_camera(c, 90.0, 10.0, 2.0);
        assert!(((o.eye - o.target).length() - c.eye.length() / 2.0).abs() < 1e-9);
        assert!(o.eye.x.abs() > 1.0);
        let top = orbit_scene_camera(c, 0.0, 500.0, 1.0);
        assert!(top.eye.y < c.eye.length());
    }
}
