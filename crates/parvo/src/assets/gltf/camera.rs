//! Perspective cameras of the nodes (orthographic ones are skipped with a
//! warning): eye at the node's origin looking down its −z, up its +y.

use super::loader::Loader;
use crate::camera::Camera;
use ::gltf as gl;
use glam::{DMat4, DVec3};

impl Loader<'_> {
    /// Adds the camera `cam` of a node at `world`, or warns why not.
    pub(super) fn camera(&mut self, cam: &gl::Camera, world: &DMat4) {
        match cam.projection() {
            gl::camera::Projection::Perspective(p) => {
                let eye = world.transform_point3(DVec3::ZERO);
                let fwd = world.transform_vector3(DVec3::NEG_Z).normalize_or_zero();
                let up = world.transform_vector3(DVec3::Y).normalize_or_zero();
                let near = p.znear() as f64;
                let far = p.zfar().map_or(near * 1e5, |f| f as f64);
                let fov = (p.yfov() as f64).to_degrees();
                let ok = fwd != DVec3::ZERO
                    && fwd.cross(up).length() > 1e-9
                    && near > 0.0
                    && far > near
                    && fov > 0.0
                    && fov < 180.0;
                if ok {
                    self.asset.cameras.push(Camera {
                        eye,
                        target: eye + fwd,
                        up,
                        fov_y_deg: fov,
                        near,
                        far,
                    });
                } else {
                    self.warn(format!(
                        "{}: cameras[{}]: degenerate camera skipped",
                        self.path.display(),
                        cam.index()
                    ));
                }
            }
            gl::camera::Projection::Orthographic(_) => self.warn(format!(
                "{}: cameras[{}]: orthographic cameras are not supported; skipped",
                self.path.display(),
                cam.index()
            )),
        }
    }
}
