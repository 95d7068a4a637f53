//! The asset types: a loaded model ([`Asset`]) of parts with one material
//! each, the load options and limits, and the model formats.

use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::geometry::MeshData;
use crate::light::Light;
use crate::material::Material;
use crate::texture::Texture;
use glam::{DVec3, Vec4};
use std::path::{Path, PathBuf};

/// How assets are loaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AssetOptions {
    /// OBJ faces without normals in a file without smoothing groups (`s`):
    /// neighbouring faces are smoothed together where their normals differ
    /// by less than this angle (degrees); sharper edges stay creased.
    pub smooth_angle_deg: f64,
    /// Largest model file (and glTF buffer) read, bytes.
    pub max_file_bytes: u64,
    /// Largest decoded texture, bytes.
    pub max_texture_bytes: u64,
    /// Largest number of triangles over the whole asset.
    pub max_triangles: usize,
    /// The model's up axis: [`UpAxis::Z`] turns a Z-up model (CAD, many
    /// OBJ and STL exporters) to parvo's Y-up world at load. glTF is Y-up
    /// by its specification, so the default is right for it.
    pub up: UpAxis,
}

/// Which axis of a model file points up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum UpAxis {
    /// +Y up (glTF, most OBJ exporters): kept as it is.
    #[default]
    Y,
    /// +Z up, −Y the front: turned by −90° about +X, `(x, y, z) → (x, z, −y)`
    /// (+Z becomes +Y, the front −Y becomes +Z, glTF's front).
    Z,
}

impl UpAxis {
    /// `y` or `z`.
    pub fn from_name(s: &str) -> Option<UpAxis> {
        match s {
            "y" => Some(UpAxis::Y),
            "z" => Some(UpAxis::Z),
            _ => None,
        }
    }
}

impl Default for AssetOptions {
    fn default() -> Self {
        AssetOptions {
            smooth_angle_deg: 60.0,
            max_file_bytes: 2 << 30,
            max_texture_bytes: crate::io::LoadOptions::DEFAULT_MAX_BYTES,
            max_triangles: 50_000_000,
            up: UpAxis::Y,
        }
    }
}

impl AssetOptions {
    /// Refuses more than [`AssetOptions::max_triangles`] triangles so far
    /// in the model at `path`.
    pub(crate) fn check_triangles(&self, path: &Path, triangles: usize) -> Result<()> {
        if triangles > self.max_triangles {
            return Err(Error::Limits(format!(
                "{}: more than {} triangles (AssetOptions::max_triangles)",
                path.display(),
                self.max_triangles
            )));
        }
        Ok(())
    }
}

/// One mesh of an asset with one material, in the asset's own space (glTF
/// node transforms already applied).
#[derive(Clone, Debug, PartialEq)]
pub struct AssetPart {
    /// Object, group or node name (unique within the asset).
    pub name: String,
    /// Positions, unit normals (always present), uvs (zero when the file has
    /// none) and triangles.
    pub mesh: MeshData,
    /// glTF TANGENT per vertex (empty: computed by the renderer when needed).
    pub tangents: Vec<Vec4>,
    /// Index into [`Asset::materials`].
    pub material: usize,
}

/// A loaded model: parts, materials, textures, and the lights and cameras
/// the file defines.
#[derive(Clone, Debug, Default)]
pub struct Asset {
    /// The model file.
    pub path: PathBuf,
    /// Meshes with one material each.
    pub parts: Vec<AssetPart>,
    /// Materials, referenced by [`AssetPart::material`].
    pub materials: Vec<Material>,
    /// Material names, parallel to `materials`.
    pub material_names: Vec<String>,
    /// Textures, referenced by the materials' layers.
    pub textures: Vec<Texture>,
    /// Texture names (file names, or glTF image names), parallel to `textures`.
    pub texture_names: Vec<String>,
    /// Lights of the file (glTF KHR_lights_punctual), in asset space.
    pub lights: Vec<Light>,
    /// Perspective cameras of the file (glTF), in asset space.
    pub cameras: Vec<Camera>,
    /// Problems that did not stop loading, each naming file and place.
    pub warnings: Vec<String>,
    /// Every file read (the model, MTL libraries, buffers, textures).
    pub input_files: Vec<PathBuf>,
}

/// The model formats parvo reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AssetFormat {
    /// Wavefront OBJ (with MTL libraries).
    Obj,
    /// glTF 2.0, JSON (`.gltf`) or binary (`.glb`).
    Gltf,
}

impl AssetFormat {
    /// The format of `path` by its extension (`.obj`, `.gltf`, `.glb`, any case).
    pub fn of(path: &Path) -> Option<AssetFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Some(AssetFormat::Obj),
            "gltf" | "glb" => Some(AssetFormat::Gltf),
            _ => None,
        }
    }
}

impl Asset {
    /// Vertices over all parts.
    pub fn vertex_count(&self) -> usize {
        self.parts.iter().map(|p| p.mesh.positions.len()).sum()
    }

    /// Triangles over all parts.
    pub fn triangle_count(&self) -> usize {
        self.parts.iter().map(|p| p.mesh.indices.len()).sum()
    }

    /// The axis-aligned box around every vertex used by a triangle, `[min, max]`
    /// (`None` without triangles).
    pub fn bounds(&self) -> Option<[DVec3; 2]> {
        let mut lo = DVec3::splat(f64::INFINITY);
        let mut hi = DVec3::splat(f64::NEG_INFINITY);
        let mut any = false;
        for p in &self.parts {
            for t in &p.mesh.indices {
                for &i in t {
                    let v = p.mesh.positions[i as usize];
                    lo = lo.min(v);
                    hi = hi.max(v);
                    any = true;
                }
            }
        }
        any.then_some([lo, hi])
    }
}
