//! A model on a stage as a scene: the asset's parts as objects, seen by a
//! camera framed on it ([`orbit_cameras`]) and lit by the studio rig
//! ([`light_rig`]).

use super::resolved::{Object, Scene};
use crate::assets::{light_rig, orbit_cameras, Asset, Orbit, StageOptions};
use crate::camera::Camera;
use crate::geometry::Mesh;
use crate::light::Shadow;
use crate::material::Material;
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

    /// The cameras of a turntable of `frames` frames starting at `orbit`
    /// (azimuth steps of 360° / frames), all at the distance that frames
    /// the model from every one of them (the turntable does not breathe);
    /// one frame is the camera of [`Asset::stage`]. Empty for an asset
    /// without triangles.
    pub fn turntable_cameras(
        &self,
        orbit: Orbit,
        frames: u32,
        options: &StageOptions,
    ) -> Vec<Camera> {
        let Some(bounds) = self.bounds() else {
            return Vec::new();
        };
        let orbits: Vec<Orbit> = (0..frames.max(1))
            .map(|i| Orbit {
                azimuth_deg: orbit.azimuth_deg + 360.0 * i as f64 / frames.max(1) as f64,
                ..orbit
            })
            .collect();
        let aspect = options.width.max(1) as f64 / options.height.max(1) as f64;
        orbit_cameras(bounds, &orbits, options.fov_y_deg, aspect, options.margin)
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
            texture_cache_bytes: None,
        }
    }
}

impl Scene {
    /// A grey square ground plane (material `ground`) at the bottom of
    /// `bounds` (a model's box, y up), six times the box's larger
    /// horizontal side: it catches the model's shadow.
    pub fn add_ground(&mut self, bounds: [DVec3; 2]) {
        use glam::Vec2;
        let [lo, hi] = bounds;
        let c = ((lo + hi) / 2.0).as_vec3();
        let h = (3.0 * (hi.x - lo.x).max(hi.z - lo.z).max(1e-9)) as f32;
        let y = lo.y as f32;
        let mesh = Mesh {
            positions: vec![
                Vec3::new(c.x - h, y, c.z - h),
                Vec3::new(c.x - h, y, c.z + h),
                Vec3::new(c.x + h, y, c.z + h),
                Vec3::new(c.x + h, y, c.z - h),
            ],
            normals: vec![Vec3::Y; 4],
            uvs: vec![Vec2::ZERO; 4],
            indices: vec![[0, 1, 2], [0, 2, 3]],
            ..Default::default()
        };
        self.materials.push(Material {
            m_amb: Vec3::splat(0.6),
            m_diff: Vec3::splat(0.6),
            m_spec: Vec3::splat(0.05),
            ..Default::default()
        });
        self.material_names.push("ground".into());
        self.objects.push(Object {
            name: "ground".into(),
            mesh,
            material: self.materials.len() - 1,
        });
    }

    /// The first light (the rig's key light) casts a soft shadow: a 2048²
    /// map, PCF radius 2.5 texels, the depth bias scaled to the model's
    /// `bounds`.
    pub fn add_key_shadow(&mut self, bounds: [DVec3; 2]) {
        let radius = ((bounds[1] - bounds[0]).length() / 2.0).max(1e-9) as f32;
        if let Some(key) = self.lights.first_mut() {
            key.shadow = Some(Shadow {
                map_size: 2048,
                bias: 0.002 * radius,
                slope_bias: 1.5,
                pcf: 2.5,
            });
        }
    }
}
