//! Loading a scene file: the bounded read, the TOML parse into the
//! document of [`super::desc`], and the resolution of its sections in
//! order (camera, image, shading; textures, materials, objects, lights).

use super::desc::{dv3, fv3, BackgroundDesc, EncodingName, SceneFile, ShadingName};
use super::limits::SceneLimits;
use super::resolved::Scene;
use super::resolver::{location, Resolver};
use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::output::{Encoding, ImageSettings};
use crate::shading::ShadingMode;
use glam::Vec3;
use std::collections::BTreeMap;
use std::path::Path;

impl Scene {
    /// Loads a scene file; relative texture and mesh paths are relative to its folder.
    pub fn load(path: &Path) -> Result<Scene> {
        Scene::load_with_limits(path, &SceneLimits::default())
    }

    /// [`Scene::load`] with other limits than [`SceneLimits::default`].
    pub fn load_with_limits(path: &Path, limits: &SceneLimits) -> Result<Scene> {
        let text = read_scene_file(path, limits.max_scene_bytes)?;
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut s = Scene::from_toml(&text, path, &base, limits)?;
        s.input_files.insert(0, path.to_path_buf());
        Ok(s)
    }

    /// Parses scene text. `path` names the scene in errors; relative file
    /// references are resolved against `base_dir`.
    pub fn from_toml(
        text: &str,
        path: &Path,
        base_dir: &Path,
        limits: &SceneLimits,
    ) -> Result<Scene> {
        let file: SceneFile = toml::from_str(text).map_err(|e| {
            let location = e.span().map(|s| location(text, s.start));
            Error::scene(path, location, e.message().trim().to_string())
        })?;
        Resolver {
            text,
            path,
            base: base_dir,
            limits,
        }
        .resolve(file)
    }
}

/// Reads a scene file as UTF-8 text: a regular file of at most `max_bytes`
/// (so a device or a FIFO named as a scene cannot make the read endless).
fn read_scene_file(path: &Path, max_bytes: u64) -> Result<String> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"),
        ));
    }
    let mut bytes = Vec::new();
    file.take(max_bytes.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > max_bytes {
        return Err(Error::Limits(format!(
            "{}: a scene file over {max_bytes} bytes (raise SceneLimits::max_scene_bytes)",
            path.display()
        )));
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::scene(
            path,
            None,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

impl Resolver<'_> {
    /// The scene of the document `file`.
    pub(super) fn resolve(&self, file: SceneFile) -> Result<Scene> {
        let mut scene = Scene {
            path: self.path.to_path_buf(),
            ..Default::default()
        };

        // Camera
        let c = &file.camera;
        scene.camera = Camera {
            eye: dv3(&c.eye),
            target: dv3(&c.target),
            up: dv3(&c.up),
            fov_y_deg: c.fov_y.0,
            near: c.near.0,
            far: c.far.0,
        };
        let cam = &scene.camera;
        if !(cam.fov_y_deg > 0.0 && cam.fov_y_deg < 180.0) {
            return Err(self.err(None, "camera.fov_y", "expected degrees in (0, 180)"));
        }
        if !(cam.near > 0.0 && cam.far > cam.near) {
            return Err(self.err(None, "camera.near", "expected 0 < near < far"));
        }
        let fwd = cam.target - cam.eye;
        if fwd.length() == 0.0
            || fwd.cross(cam.up).length() <= 1e-12 * fwd.length() * cam.up.length()
        {
            return Err(self.err(
                None,
                "camera.up",
                "eye, target and up must span a frame (target ≠ eye, up not along the view direction)",
            ));
        }

        // Image
        let i = &file.image;
        scene.image = ImageSettings {
            width: i.width,
            height: i.height,
            background: match &i.background {
                BackgroundDesc::Color(c) => fv3(c),
                BackgroundDesc::Transparent => Vec3::ZERO,
            },
            transparent: i.background == BackgroundDesc::Transparent,
            encoding: match i.encoding {
                EncodingName::Srgb => Encoding::Srgb,
                EncodingName::Linear => Encoding::Linear,
            },
            spp: i.spp,
        };
        self.limits
            .render
            .check(&scene.image)
            .map_err(|e| match e {
                Error::Parameter(m) => self.err(None, "image", m),
                Error::Limits(m) => Error::Limits(format!("{}: image: {m}", self.path.display())),
                other => other,
            })?;
        scene.a_glob = fv3(&file.ambient.a_glob);
        scene.shading = match file.shading {
            ShadingName::Flat => ShadingMode::Flat,
            ShadingName::Gouraud => ShadingMode::Gouraud,
            ShadingName::GouraudSeparate => ShadingMode::GouraudSeparate,
            ShadingName::Phong => ShadingMode::Phong,
        };
        scene.cull_backfaces = file.cull_backfaces;
        if let Some(c) = &file.texture_cache {
            let mib = c.get_ref().max_mib;
            if !(1..=Scene::MAX_TEXTURE_CACHE_MIB).contains(&mib) {
                return Err(self.err(
                    Some(c.span().start),
                    "texture_cache.max_mib",
                    format!(
                        "{mib}: expected 1 to {} (MiB)",
                        Scene::MAX_TEXTURE_CACHE_MIB
                    ),
                ));
            }
            scene.texture_cache_bytes = Some(mib << 20);
        }

        // Textures
        let mut tex_index = BTreeMap::new();
        for (name, t) in &file.textures {
            let start = t.span().start;
            let tex = self.texture(name, t.get_ref(), start, &mut scene.input_files)?;
            tex_index.insert(name.clone(), scene.textures.len());
            scene.textures.push(tex);
            scene.texture_names.push(name.clone());
        }

        // Materials
        let mut mat_index = BTreeMap::new();
        for (name, m) in &file.materials {
            let mat = self.material(
                name,
                m.get_ref(),
                m.span().start,
                &tex_index,
                &scene.textures,
            )?;
            mat_index.insert(name.clone(), scene.materials.len());
            scene.materials.push(mat);
            scene.material_names.push(name.clone());
        }

        scene.preserve_alpha_coverage()?;

        // Objects
        for (k, o) in file.objects.iter().enumerate() {
            if o.get_ref().file.is_some() {
                self.asset_object(k, o.get_ref(), o.span().start, &mat_index, &mut scene)?;
                continue;
            }
            let obj = self.object(
                k,
                o.get_ref(),
                o.span().start,
                &mat_index,
                &mut scene.input_files,
            )?;
            scene.objects.push(obj);
        }

        // Lights
        for (k, l) in file.lights.iter().enumerate() {
            scene.lights.push(self.light(
                k,
                l.get_ref(),
                l.span().start,
                &tex_index,
                &scene.textures,
            )?);
        }
        scene.ignore_unused_alpha()?;
        Ok(scene)
    }
}
