//! Assets: models written by other tools, OBJ/MTL and glTF 2.0 (`.gltf`
//! with `.bin` files or data URIs, and `.glb`), loaded into meshes, the
//! Blinn-Phong [`Material`]s of the renderer and decoded textures. The
//! mapping rules (what `Tr` means, how metallic-roughness becomes a specular
//! colour and a shininess, how glTF lights become `kc`, `kl`, `kq`) are in
//! `docs/assets.md`.
//!
//! Problems that leave a usable model (a missing texture, an unknown MTL
//! statement, a point primitive) are collected in [`Asset::warnings`], each
//! naming the file and the place; everything else is an [`Error`] naming
//! the file and the line, or the glTF element (`meshes[0].primitives[1]`).

mod gltf;
mod obj;
mod stage;

pub use stage::{light_rig, orbit_cameras, Orbit, StageOptions};

use crate::camera::Camera;
use crate::error::{Error, Result};
use crate::geometry::{Mesh, MeshData};
use crate::image::Image;
use crate::light::Light;
use crate::material::Material;
use crate::mipmap::{MipOptions, MipPyramid};
use crate::sampler::{Filter, Sampler, Wrap};
use crate::texture::Texture;
use glam::{DMat4, DVec3, Vec4};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub(crate) use obj::load_geometry as load_obj_geometry;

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
}

impl Default for AssetOptions {
    fn default() -> Self {
        AssetOptions {
            smooth_angle_deg: 60.0,
            max_file_bytes: 2 << 30,
            max_texture_bytes: crate::io::LoadOptions::DEFAULT_MAX_BYTES,
            max_triangles: 50_000_000,
        }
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
    /// Loads an OBJ, glTF or GLB file (chosen by the extension).
    pub fn load(path: &Path, options: &AssetOptions) -> Result<Asset> {
        let format = AssetFormat::of(path).ok_or_else(|| {
            Error::Unsupported(format!(
                "{}: not a model file (expected .obj, .gltf or .glb)",
                path.display()
            ))
        })?;
        let mut asset = match format {
            AssetFormat::Obj => obj::load(path, options)?,
            AssetFormat::Gltf => gltf::load(path, options)?,
        };
        asset.path = path.to_path_buf();
        if asset.parts.iter().all(|p| p.mesh.indices.is_empty()) {
            return Err(Error::scene(
                path,
                None,
                "the model has no triangles (nothing to render)",
            ));
        }
        for p in &asset.parts {
            p.mesh
                .validate()
                .map_err(|e| Error::scene(path, Some(p.name.clone()), e))?;
        }
        Ok(asset)
    }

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

    /// Every part placed in the world by `world_from_asset`.
    pub fn place(&self, world_from_asset: &DMat4) -> Vec<(String, Mesh, usize)> {
        self.parts
            .iter()
            .map(|p| (p.name.clone(), place_part(p, world_from_asset), p.material))
            .collect()
    }
}

/// A part's mesh in the world: positions by `m`, normals by its inverse
/// transpose, tangents by `m` (their sign flips with a mirroring `m`), and
/// the winding reversed when `m` mirrors, so front faces stay front faces.
pub(crate) fn place_part(p: &AssetPart, m: &DMat4) -> Mesh {
    let mut data = p.mesh.clone();
    let mut tangents = p.tangents.clone();
    transform_mesh(&mut data, &mut tangents, m);
    Mesh {
        positions: data.positions.iter().map(|v| v.as_vec3()).collect(),
        normals: data.normals.iter().map(|v| v.as_vec3()).collect(),
        uvs: if data.uvs.is_empty() {
            vec![glam::Vec2::ZERO; data.positions.len()]
        } else {
            data.uvs.iter().map(|v| v.as_vec2()).collect()
        },
        indices: data.indices,
        tangents,
    }
}

/// Applies `m` to a mesh in place (see [`place_part`]).
pub(crate) fn transform_mesh(data: &mut MeshData, tangents: &mut [Vec4], m: &DMat4) {
    if *m == DMat4::IDENTITY {
        return;
    }
    let normal_m = m.inverse().transpose();
    for p in &mut data.positions {
        *p = m.transform_point3(*p);
    }
    for n in &mut data.normals {
        *n = normal_m.transform_vector3(*n).normalize_or_zero();
    }
    let mirror = m.determinant() < 0.0;
    for t in tangents.iter_mut() {
        let v = m
            .transform_vector3(t.truncate().as_dvec3())
            .normalize_or_zero();
        let w = if mirror { -t.w } else { t.w };
        *t = v.as_vec3().extend(w);
    }
    if mirror {
        for t in &mut data.indices {
            t.swap(1, 2);
        }
    }
}

/// The normal of triangle (a, b, c), counter-clockwise, twice its area long.
pub(crate) fn face_normal(a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    (b - a).cross(c - a)
}

/// A decoded image as a texture: its pyramid (built with `wrap`, and with
/// alpha-coverage preservation for cut-outs) and a sampler.
pub(crate) fn image_texture(
    image: Image,
    wrap: [Wrap; 2],
    filter: Filter,
    alpha_coverage: Option<f32>,
) -> Result<Texture> {
    let alpha_coverage = alpha_coverage.filter(|_| image.has_alpha());
    let pyramid = MipPyramid::build(
        image,
        &MipOptions {
            wrap,
            alpha_coverage,
            ..MipOptions::default()
        },
    )?;
    pyramid.prepare_sampling();
    Ok(Texture::Image {
        pyramid: Arc::new(pyramid),
        sampler: Sampler {
            filter,
            wrap_u: wrap[0],
            wrap_v: wrap[1],
            ..Sampler::default()
        },
    })
}

/// The file name of `path` for texture names and messages.
pub(crate) fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// Reads a whole file, refusing files larger than `max_bytes` before reading.
pub(crate) fn read_file(path: &Path, max_bytes: u64) -> Result<Vec<u8>> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if !meta.is_file() {
        return Err(Error::io(
            path,
            std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file"),
        ));
    }
    if meta.len() > max_bytes {
        return Err(Error::Limits(format!(
            "{}: {} bytes, more than the limit of {max_bytes} bytes (AssetOptions::max_file_bytes)",
            path.display(),
            meta.len()
        )));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}
