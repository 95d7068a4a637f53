//! The camera: where the eye is and how it projects (`gluLookAt` and
//! `gluPerspective`, SCENES.md's conventions).

use crate::math::{look_at, perspective};
use glam::{DMat4, DVec3};

/// A perspective camera: `gluLookAt(eye, target, up)` and
/// `gluPerspective(fov_y, aspect = W/H, near, far)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: DVec3,
    /// Point looked at.
    pub target: DVec3,
    /// Up direction.
    pub up: DVec3,
    /// Vertical field of view in degrees.
    pub fov_y_deg: f64,
    /// Near plane distance.
    pub near: f64,
    /// Far plane distance.
    pub far: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: DVec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: 100.0,
        }
    }
}

impl Camera {
    /// `camera_from_world` (gluLookAt).
    pub fn view(&self) -> DMat4 {
        look_at(self.eye, self.target, self.up)
    }

    /// `clip_from_camera` (gluPerspective) for `aspect = width / height`.
    pub fn projection(&self, aspect: f64) -> DMat4 {
        perspective(self.fov_y_deg, aspect, self.near, self.far)
    }
}
