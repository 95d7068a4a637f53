//! The scene ready to render ([`Scene`], its [`Object`]s) and the edits
//! made to it after loading: sampler settings, alpha coverage of cut-outs.

use crate::camera::Camera;
use crate::compare::Coverage;
use crate::error::Result;
use crate::geometry::Mesh;
use crate::light::Light;
use crate::material::{AlphaMode, Material, TextureMode};
use crate::mipmap::{MipOptions, MipPyramid};
use crate::output::ImageSettings;
use crate::sampler::{Filter, Sampler};
use crate::shading::ShadingMode;
use crate::texture::Texture;
use glam::Vec3;
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;

/// One object of a scene: a world-space mesh and its material.
#[derive(Clone, Debug)]
pub struct Object {
    /// Name (from the file, or `objects[i]`).
    pub name: String,
    /// The mesh in world space.
    pub mesh: Mesh,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A scene ready to render: everything resolved and decoded.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// The scene file (empty for scenes built in code).
    pub path: PathBuf,
    /// The camera.
    pub camera: Camera,
    /// Image size, background, encoding, samples per pixel.
    pub image: ImageSettings,
    /// Global ambient `a_glob`.
    pub a_glob: Vec3,
    /// Where lighting is evaluated.
    pub shading: ShadingMode,
    /// Skip triangles facing away from the camera.
    pub cull_backfaces: bool,
    /// Textures, referenced by index.
    pub textures: Vec<Texture>,
    /// Texture names, parallel to `textures`.
    pub texture_names: Vec<String>,
    /// Materials, referenced by index.
    pub materials: Vec<Material>,
    /// Material names, parallel to `materials`.
    pub material_names: Vec<String>,
    /// Objects.
    pub objects: Vec<Object>,
    /// Lights.
    pub lights: Vec<Light>,
    /// Files read while loading (the scene, textures, meshes).
    pub input_files: Vec<PathBuf>,
    /// Problems that did not stop loading (a missing texture of an asset),
    /// each naming the file and the place.
    pub warnings: Vec<String>,
    /// The texture cache's cap the scene asks for (`[texture_cache]
    /// max_mib`), bytes; None: the process's cache as it is. Applied by
    /// [`Scene::apply_texture_cache`].
    pub texture_cache_bytes: Option<u64>,
}

impl Scene {
    /// The largest `[texture_cache] max_mib`: 1 TiB, like `parvo render
    /// --texture-cache-mib`.
    pub const MAX_TEXTURE_CACHE_MIB: u64 = 1 << 20;

    /// Sets the process's texture cache ([`TextureCache::global`], which
    /// every scene's tiled textures are read through) to the cap the scene
    /// asks for, if it asks for one; returns the cap now in force. The
    /// cache is one a process (as OpenImageIO's texture system is to a
    /// renderer), so the cap stays for the scenes rendered after: front
    /// ends that render one scene at a time call this once it is loaded
    /// (`parvo render`, unless `--texture-cache-mib` is given; Python's
    /// `load_scene`). Loading reads no tile, so the cap holds for the whole
    /// render. `parvo batch` and `parvo serve`, whose scenes share the
    /// cache at once, do not: they keep the cap they were given.
    ///
    /// [`TextureCache::global`]: crate::TextureCache::global
    pub fn apply_texture_cache(&self) -> u64 {
        let cache = crate::TextureCache::global();
        if let Some(bytes) = self.texture_cache_bytes {
            cache.set_capacity(bytes);
        }
        cache.capacity()
    }

    /// Points every material layer that does not use its texture's alpha
    /// (the colour layers of an opaque material, a bump layer reading a
    /// colour channel, ...) at a copy of the texture without alpha, so that
    /// texels of alpha 0 keep their colour instead of turning black (texels
    /// are stored premultiplied). Done by [`Scene::load`] and
    /// [`Asset::load`](crate::Asset::load); call it after building or
    /// editing a scene in code. Textures with alpha 1 everywhere are left
    /// as they are.
    pub fn ignore_unused_alpha(&mut self) -> Result<()> {
        crate::material::ignore_unused_alpha(
            &mut self.materials,
            &mut self.textures,
            &mut self.texture_names,
        )
    }

    /// The camera and every object's triangles in world space: what a
    /// coverage mask ([`crate::Mask::Covered`]) is computed from.
    pub fn coverage(&self) -> Coverage {
        let triangles = self
            .objects
            .iter()
            .flat_map(|o| {
                o.mesh
                    .indices
                    .iter()
                    .map(|t| t.map(|i| o.mesh.positions[i as usize].as_dvec3()))
            })
            .collect();
        Coverage {
            camera: self.camera,
            triangles,
        }
    }

    /// Replaces every texture's filter, including per-layer overrides.
    pub fn set_filter(&mut self, filter: Filter) {
        self.for_each_sampler(|s| s.filter = filter);
    }

    /// Replaces every texture's maximum anisotropy.
    pub fn set_max_aniso(&mut self, max_aniso: f32) {
        self.for_each_sampler(|s| s.max_aniso = max_aniso);
    }

    /// Calls `f` on every sampler: the textures', then the per-layer overrides.
    fn for_each_sampler(&mut self, mut f: impl FnMut(&mut Sampler)) {
        for t in &mut self.textures {
            if let Some(s) = t.sampler_mut() {
                f(s);
            }
        }
        for m in &mut self.materials {
            for l in &mut m.layers {
                if let Some(s) = &mut l.sampler {
                    f(s);
                }
            }
        }
    }

    /// Rebuilds the pyramids of textures that cut out surfaces (`alpha`
    /// layers of [`AlphaMode::Mask`] materials) so that each level keeps the
    /// fraction of texels passing the cutoff: cut-outs stay solid in the
    /// distance instead of fading away. Loaders call it once materials are set.
    pub fn preserve_alpha_coverage(&mut self) -> Result<()> {
        let mut want: BTreeMap<usize, f32> = BTreeMap::new();
        for m in &self.materials {
            if let AlphaMode::Mask { cutoff } = m.alpha_mode {
                for l in m.layers.iter().filter(|l| l.mode == TextureMode::Alpha) {
                    want.entry(l.texture).or_insert(cutoff);
                }
            }
        }
        for (ti, cutoff) in want {
            if let Some(Texture::Image { pyramid, sampler }) = self.textures.get_mut(ti) {
                // A file read through the texture cache keeps its stored
                // levels (their alpha is the file's, e.g. maketx's).
                if pyramid.is_cached() || pyramid.channels() % 2 != 0 {
                    continue;
                }
                let rebuilt = MipPyramid::build(
                    pyramid.base().clone(),
                    &MipOptions {
                        wrap: [sampler.wrap_u, sampler.wrap_v],
                        alpha_coverage: Some(cutoff),
                        ..MipOptions::default()
                    },
                )?;
                rebuilt.prepare_sampling();
                *pyramid = Arc::new(rebuilt);
            }
        }
        Ok(())
    }

    /// Number of triangles over all objects.
    pub fn triangle_count(&self) -> usize {
        self.objects.iter().map(|o| o.mesh.triangle_count()).sum()
    }
}
