//! A model on a stage as a scene: the asset's parts as objects, seen by a
//! camera framed on it ([`orbit_cameras`]) and lit by the studio rig
//! ([`light_rig`]).

use super::resolved::{Object, Scene};
use crate::assets::{light_rig, orbit_cameras, Asset, StageOptions};
use crate::camera::Camera;
use crate::output::ImageSettings;
use crate::shading::ShadingMode;
use glam::{DMat4, DVec3, Vec3};

impl Asset {
    /// A scene showing the whole asset from `options.orbit`: the camera of
    /// [`orbit_cameras`], the rig of [`light_rig`], Phong shading, global
    /// ambient 0.2, no back-face culling. The asset's own lights are not
    /// used (add them from [`Asset::lights`] if wanted).
    pub fn stage(&self, options: &StageOptions) -> Scene {
        let bounds = self.bounds().unwrap_or([DVec3::splat(-1.0), DVec3::ONE]);
        let aspect = options.width.max(1) as f64 / options.height.max(1) as f64;
        let camera = orbit_cameras(
            bounds,
            &[options.orbit],
            options.fov_y_deg,
            aspect,
            options.margin,
        )[0];
        self.scene_with_camera(camera, options)
    }

    /// Like [`Asset::stage`], with a given camera (one frame of a turntable,
    /// or a camera of the file); the rig follows the camera.
    pub fn scene_with_camera(&self, camera: Camera, options: &StageOptions) -> Scene {
        let objects = self
            .place(&DMat4::IDENTITY)
            .into_iter()
            .map(|(name, mesh, material)| Object {
                name,
                mesh,
                material,
            })
            .collect();
        Scene {
            path: self.path.clone(),
            camera,
            image: ImageSettings {
                width: options.width,
                height: options.height,
                background: options.background,
                spp: options.spp,
                ..ImageSettings::default()
            },
            a_glob: Vec3::splat(0.2),
            shading: ShadingMode::Phong,
            cull_backfaces: false,
            textures: self.textures.clone(),
            texture_names: self.texture_names.clone(),
            materials: self.materials.clone(),
            material_names: self.material_names.clone(),
            objects,
            lights: light_rig(&camera),
            input_files: self.input_files.clone(),
            warnings: self.warnings.clone(),
        }
    }
}
