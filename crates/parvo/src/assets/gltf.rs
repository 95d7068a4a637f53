//! glTF 2.0: `.gltf` (JSON with `.bin` files or data URIs) and `.glb`.
//!
//! The `gltf` crate parses and validates the JSON; the GLB container,
//! buffers, data URIs, accessors and images are read here, so every length
//! and offset is checked against the data actually present (a truncated or
//! lying file is an error naming the element, never a panic) and images are
//! decoded by parvo's own loader. The material rule is in docs/assets.md.

use super::{
    face_normal, file_name, image_texture, read_file, transform_mesh, Asset, AssetOptions,
    AssetPart,
};
use crate::camera::Camera;
use crate::color::ColorSpace;
use crate::error::{Error, Result};
use crate::geometry::MeshData;
use crate::image::{Image, TexelData};
use crate::io::LoadOptions;
use crate::light::{Light, LightKind};
use crate::material::{AlphaMode, Channel, Material, TextureLayer, TextureMode, UvTransform};
use crate::sampler::{Filter, Wrap};
use ::gltf as gl;
use glam::{DMat4, DQuat, DVec2, DVec3, Vec2, Vec3, Vec4};
use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

/// Extensions whose meaning parvo implements (or, for quantization, whose
/// accessor types it reads).
const SUPPORTED: [&str; 5] = [
    "KHR_texture_transform",
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_mesh_quantization",
];

/// Largest number of components read from one accessor.
const MAX_COMPONENTS: usize = 1 << 28;
/// Largest element count of an accessor with no bufferView (zeros + sparse).
const MAX_UNBACKED_ELEMENTS: usize = 1 << 22;

/// Largest side of the textures baked from a metallic-roughness map.
const MAX_BAKE_SIDE: u32 = 1024;

/// Blinn-Phong exponent for a glTF roughness: `2/α² − 2` with `α = r²`
/// (the exponent whose lobe matches GGX's near the peak), within [1, 1024].
pub(crate) fn shininess_of_roughness(r: f32) -> f32 {
    let a = (r.clamp(0.0, 1.0) as f64).powi(2).max(1e-4);
    (2.0 / (a * a) - 2.0).clamp(1.0, 1024.0) as f32
}

/// The specular colour of a glTF surface: Fresnel at normal incidence,
/// `F0 = mix(0.04, base, metallic)`, times the Blinn-Phong normalisation
/// relative to the lecture's unnormalised diffuse term, `(n + 8) / 8`.
pub(crate) fn specular_of(base: Vec3, metallic: f32, n: f32) -> Vec3 {
    let m = metallic.clamp(0.0, 1.0);
    (Vec3::splat(0.04) * (1.0 - m) + base * m) * ((n + 8.0) / 8.0)
}

fn read_u32(b: &[u8], at: usize) -> Option<u32> {
    b.get(at..at + 4)
        .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
}

/// Splits a GLB into its JSON chunk and optional BIN chunk.
fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>)> {
    let bad = |m: String| Error::decoding(path, format!("GLB: {m}"));
    if bytes.len() < 20 {
        return Err(bad(format!(
            "{} bytes: too short for a header",
            bytes.len()
        )));
    }
    let version = read_u32(bytes, 4).unwrap_or(0);
    if version != 2 {
        return Err(bad(format!("version {version}: only glTF 2 is supported")));
    }
    let length = read_u32(bytes, 8).unwrap_or(0) as usize;
    if length > bytes.len() {
        return Err(bad(format!(
            "the header says {length} bytes, the file holds {} (truncated)",
            bytes.len()
        )));
    }
    let bytes = &bytes[..length];
    let chunk = |at: usize| -> Result<Option<(u32, &'a [u8], usize)>> {
        if at + 8 > bytes.len() {
            return Ok(None);
        }
        let len = read_u32(bytes, at).unwrap_or(0) as usize;
        let kind = read_u32(bytes, at + 4).unwrap_or(0);
        let end = (at + 8).checked_add(len).filter(|&e| e <= bytes.len());
        let Some(end) = end else {
            return Err(bad(format!(
                "the chunk at byte {at} claims {len} bytes, past the end of the file"
            )));
        };
        Ok(Some((kind, &bytes[at + 8..end], end.next_multiple_of(4))))
    };
    let Some((kind, json, next)) = chunk(12)? else {
        return Err(bad("no JSON chunk".into()));
    };
    if kind != 0x4E4F_534A {
        return Err(bad(format!(
            "the first chunk has type {kind:#x}, expected JSON"
        )));
    }
    let bin = match chunk(next)? {
        Some((0x004E_4942, data, _)) => Some(data),
        _ => None,
    };
    Ok((json, bin))
}

/// Standard or URL-safe base64, padding and whitespace tolerated.
fn base64_decode(s: &str) -> std::result::Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(s.len() / 4 * 3);
    let mut acc = 0u32;
    let mut bits = 0;
    for (k, c) in s.bytes().enumerate() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            b'=' => break,
            b' ' | b'\n' | b'\r' | b'\t' => continue,
            _ => return Err(format!("invalid base64 character at {k}")),
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Ok(out)
}

fn percent_decode(s: &str) -> String {
    let hex = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut k = 0;
    while k < b.len() {
        if b[k] == b'%' && k + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[k + 1]), hex(b[k + 2])) {
                out.push(h * 16 + l);
                k += 3;
                continue;
            }
        }
        out.push(b[k]);
        k += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

struct Loader<'a> {
    path: &'a Path,
    dir: PathBuf,
    options: &'a AssetOptions,
    doc: &'a gl::Document,
    buffers: Vec<Vec<u8>>,
    asset: Asset,
    images: HashMap<(usize, bool), Option<Image>>,
    textures: HashMap<(usize, bool, [u8; 3], u32), Option<usize>>,
    materials: HashMap<Option<usize>, usize>,
    warned: HashSet<String>,
    triangles: usize,
}

pub(super) fn load(path: &Path, options: &AssetOptions) -> Result<Asset> {
    let bytes = read_file(path, options.max_file_bytes)?;
    let (json, blob) = if bytes.starts_with(b"glTF") {
        split_glb(path, &bytes)?
    } else {
        (&bytes[..], None)
    };
    let invalid = |e: gl::Error| match e {
        gl::Error::Validation(errs) => {
            let list: Vec<String> = errs
                .iter()
                .take(4)
                .map(|(p, e)| format!("{}: {e}", p.as_str()))
                .collect();
            Error::scene(path, None, format!("invalid glTF: {}", list.join("; ")))
        }
        other => Error::scene(path, None, format!("invalid glTF: {other}")),
    };
    let unchecked = gl::Gltf::from_slice_without_validation(json).map_err(invalid)?;
    for e in unchecked.extensions_required() {
        if !SUPPORTED.contains(&e) {
            return Err(Error::Unsupported(format!(
                "{}: the model requires the glTF extension `{e}`, which parvo does not implement",
                path.display()
            )));
        }
    }
    // gltf-json's own validation indexes accessors without checking them:
    // refuse dangling accessor references first.
    let root = unchecked.document.into_json();
    let n_acc = root.accessors.len();
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let dangling = prim
                .attributes
                .values()
                .map(|a| a.value())
                .chain(prim.indices.map(|i| i.value()))
                .find(|&i| i >= n_acc);
            if let Some(i) = dangling {
                return Err(Error::scene(
                    path,
                    Some(format!("meshes[{m}].primitives[{p}]")),
                    format!("accessor {i} does not exist ({n_acc} accessors)"),
                ));
            }
        }
    }
    let document = gl::Document::from_json(root).map_err(invalid)?;
    let doc = &document;
    let mut loader = Loader {
        path,
        dir: path.parent().unwrap_or(Path::new("")).to_path_buf(),
        options,
        doc,
        buffers: Vec::new(),
        asset: Asset {
            input_files: vec![path.to_path_buf()],
            ..Asset::default()
        },
        images: HashMap::new(),
        textures: HashMap::new(),
        materials: HashMap::new(),
        warned: HashSet::new(),
        triangles: 0,
    };
    for e in doc.extensions_used() {
        if !SUPPORTED.contains(&e) {
            loader.warn(format!(
                "{}: extension `{e}` is not implemented; the model renders without it",
                path.display()
            ));
        }
    }
    for b in doc.buffers() {
        let loc = format!("buffers[{}]", b.index());
        let data = match b.source() {
            gl::buffer::Source::Bin => blob.map(<[u8]>::to_vec).ok_or_else(|| {
                loader.err(
                    &loc,
                    "refers to the GLB binary chunk, but the file has none",
                )
            })?,
            gl::buffer::Source::Uri(uri) => loader.uri_bytes(uri, &loc)?,
        };
        if data.len() < b.length() {
            return Err(loader.err(
                &loc,
                format!(
                    "holds {} bytes, but its byteLength is {} (truncated)",
                    data.len(),
                    b.length()
                ),
            ));
        }
        loader.buffers.push(data);
    }
    loader.nodes()?;
    if doc.skins().next().is_some() || doc.animations().next().is_some() {
        loader.warn(format!(
            "{}: skins and animations are ignored; meshes are drawn in their rest pose",
            path.display()
        ));
    }
    Ok(loader.asset)
}

impl Loader<'_> {
    fn err(&self, location: &str, message: impl Into<String>) -> Error {
        Error::scene(self.path, Some(location.to_string()), message)
    }

    fn warn(&mut self, message: String) {
        if self.warned.insert(message.clone()) {
            self.asset.warnings.push(message);
        }
    }

    /// The bytes of a data URI, or of a file relative to the model.
    fn uri_bytes(&mut self, uri: &str, loc: &str) -> Result<Vec<u8>> {
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((_, data)) = rest.split_once(";base64,") else {
                return Err(self.err(loc, "only base64 data URIs are supported"));
            };
            return base64_decode(data).map_err(|e| self.err(loc, format!("data URI: {e}")));
        }
        if uri.contains("://") {
            return Err(self.err(
                loc,
                format!("`{uri}`: only files next to the model and data URIs are read"),
            ));
        }
        let file = self.dir.join(percent_decode(uri));
        self.asset.input_files.push(file.clone());
        read_file(&file, self.options.max_file_bytes)
            .map_err(|e| self.err(loc, format!("cannot read `{}`: {e}", file.display())))
    }

    /// Walks the default scene (or the first, or every root node) with the
    /// world transforms of the node hierarchy.
    fn nodes(&mut self) -> Result<()> {
        let doc = self.doc;
        let roots: Vec<gl::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
            Some(s) => s.nodes().collect(),
            None => {
                let mut child = vec![false; doc.nodes().len()];
                for n in doc.nodes() {
                    for c in n.children() {
                        child[c.index()] = true;
                    }
                }
                doc.nodes().filter(|n| !child[n.index()]).collect()
            }
        };
        let limit = doc.nodes().len();
        let mut stack: Vec<(gl::Node, DMat4, usize)> = roots
            .into_iter()
            .rev()
            .map(|n| (n, DMat4::IDENTITY, 0))
            .collect();
        let mut visits = 0usize;
        while let Some((node, parent, depth)) = stack.pop() {
            visits += 1;
            if depth > limit || visits > limit.saturating_mul(limit).max(1 << 20) {
                return Err(self.err(
                    &format!("nodes[{}]", node.index()),
                    "the node hierarchy has a cycle",
                ));
            }
            let world = parent * node_matrix(&node);
            if !world.is_finite() {
                return Err(self.err(
                    &format!("nodes[{}]", node.index()),
                    "the transform holds NaN or infinite numbers",
                ));
            }
            self.node(&node, &world)?;
            for c in node.children().collect::<Vec<_>>().into_iter().rev() {
                stack.push((c, world, depth + 1));
            }
        }
        Ok(())
    }

    fn node(&mut self, node: &gl::Node, world: &DMat4) -> Result<()> {
        let node_name = node
            .name()
            .map(str::to_string)
            .unwrap_or_else(|| format!("nodes[{}]", node.index()));
        if let Some(mesh) = node.mesh() {
            if world.determinant().abs() < 1e-300 {
                self.warn(format!(
                    "{}: nodes[{}]: a transform that flattens the mesh (scale 0); skipped",
                    self.path.display(),
                    node.index()
                ));
            } else {
                let many = mesh.primitives().len() > 1;
                for prim in mesh.primitives() {
                    let name = if many {
                        format!("{node_name}/{}", prim.index())
                    } else {
                        node_name.clone()
                    };
                    let loc = format!("meshes[{}].primitives[{}]", mesh.index(), prim.index());
                    if let Some(part) = self.primitive(&prim, world, name, &loc)? {
                        self.asset.parts.push(part);
                    }
                }
            }
        }
        if let Some(cam) = node.camera() {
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
        if let Some(light) = node.light() {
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
        Ok(())
    }

    /// Reads an accessor as f64 components (normalised integers mapped as
    /// the glTF spec says), `dims` per element.
    fn read_accessor(&self, acc: &gl::Accessor, loc: &str) -> Result<(Vec<f64>, usize)> {
        let dims = acc.dimensions().multiplicity();
        let count = acc.count();
        let n = count
            .checked_mul(dims)
            .filter(|&n| n <= MAX_COMPONENTS)
            .ok_or_else(|| {
                Error::Limits(format!(
                    "{}: {loc}: {count} elements of {dims} components: more than {MAX_COMPONENTS}",
                    self.path.display()
                ))
            })?;
        let loc = format!("{loc} (accessors[{}])", acc.index());
        let ty = acc.data_type();
        let norm = acc.normalized();
        let mut out = Vec::new();
        if acc.view().is_none() {
            // All zeros (plus sparse values): nothing backs the claimed
            // count, so it is capped before anything is allocated.
            if count > MAX_UNBACKED_ELEMENTS {
                return Err(Error::Limits(format!(
                    "{}: {loc}: {count} elements without a bufferView (sparse or zero): \
                     more than the {MAX_UNBACKED_ELEMENTS} parvo accepts for such accessors",
                    self.path.display()
                )));
            }
            out = vec![0.0f64; n];
        }
        if let Some(view) = acc.view() {
            let elem = ty.size() * dims;
            let stride = view.stride().unwrap_or(elem);
            if stride < elem {
                return Err(self.err(
                    &loc,
                    format!("byteStride {stride} is smaller than an element ({elem} bytes)"),
                ));
            }
            let data = self.view_bytes(&view, &loc)?;
            if count > 0 {
                let need = (count - 1)
                    .checked_mul(stride)
                    .and_then(|v| v.checked_add(elem))
                    .and_then(|v| v.checked_add(acc.offset()));
                if need.is_none_or(|need| need > data.len()) {
                    return Err(self.err(
                        &loc,
                        format!(
                            "{count} elements at offset {} with stride {stride} do not fit in the {} bytes of bufferViews[{}]",
                            acc.offset(),
                            data.len(),
                            view.index()
                        ),
                    ));
                }
            }
            // The view holds every element (checked above): allocate now.
            out = vec![0.0f64; n];
            for i in 0..count {
                let at = acc.offset() + i * stride;
                for c in 0..dims {
                    out[i * dims + c] = component(data, at + c * ty.size(), ty, norm);
                }
            }
        }
        if let Some(sparse) = acc.sparse() {
            let k = sparse.count();
            let idx = sparse.indices();
            let idx_ty = match idx.index_type() {
                gl::accessor::sparse::IndexType::U8 => gl::accessor::DataType::U8,
                gl::accessor::sparse::IndexType::U16 => gl::accessor::DataType::U16,
                gl::accessor::sparse::IndexType::U32 => gl::accessor::DataType::U32,
            };
            let idata = self.view_bytes(&idx.view(), &loc)?;
            let vals = sparse.values();
            let vdata = self.view_bytes(&vals.view(), &loc)?;
            let elem = ty.size() * dims;
            let fits = |data: &[u8], off: usize, size: usize| {
                k.checked_mul(size)
                    .and_then(|v| v.checked_add(off))
                    .is_some_and(|e| e <= data.len())
            };
            if !fits(idata, idx.offset(), idx_ty.size()) || !fits(vdata, vals.offset(), elem) {
                return Err(self.err(
                    &loc,
                    "sparse indices or values do not fit in their buffer views",
                ));
            }
            for j in 0..k {
                let i = component(idata, idx.offset() + j * idx_ty.size(), idx_ty, false) as usize;
                if i >= count {
                    return Err(self.err(
                        &loc,
                        format!("sparse index {i} is out of range (count {count})"),
                    ));
                }
                for c in 0..dims {
                    out[i * dims + c] =
                        component(vdata, vals.offset() + j * elem + c * ty.size(), ty, norm);
                }
            }
        }
        if out.iter().any(|v| !v.is_finite()) {
            return Err(self.err(&loc, "holds NaN or infinite numbers"));
        }
        Ok((out, dims))
    }

    fn view_bytes(&self, view: &gl::buffer::View, loc: &str) -> Result<&[u8]> {
        let buf = &self.buffers[view.buffer().index()];
        view.offset()
            .checked_add(view.length())
            .and_then(|end| buf.get(view.offset()..end))
            .ok_or_else(|| {
                self.err(
                    loc,
                    format!(
                        "bufferViews[{}] (offset {}, length {}) lies outside buffers[{}] ({} bytes)",
                        view.index(),
                        view.offset(),
                        view.length(),
                        view.buffer().index(),
                        buf.len()
                    ),
                )
            })
    }

    fn attribute(
        &self,
        prim: &gl::Primitive,
        semantic: gl::Semantic,
        dims: usize,
        count: Option<usize>,
        loc: &str,
    ) -> Result<Option<Vec<f64>>> {
        let name = semantic.to_string();
        let Some(acc) = prim.get(&semantic) else {
            return Ok(None);
        };
        let loc = format!("{loc}.attributes.{name}");
        let (v, d) = self.read_accessor(&acc, &loc)?;
        if d != dims {
            return Err(self.err(&loc, format!("expected {dims} components, found {d}")));
        }
        if let Some(n) = count {
            if v.len() / dims != n {
                return Err(self.err(
                    &loc,
                    format!("{} elements, but POSITION has {n}", v.len() / dims),
                ));
            }
        }
        Ok(Some(v))
    }

    fn primitive(
        &mut self,
        prim: &gl::Primitive,
        world: &DMat4,
        name: String,
        loc: &str,
    ) -> Result<Option<AssetPart>> {
        use gl::mesh::Mode;
        let mode = prim.mode();
        if matches!(
            mode,
            Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip
        ) {
            self.warn(format!(
                "{}: {loc}: {mode:?} primitives are skipped (only triangles are rendered)",
                self.path.display()
            ));
            return Ok(None);
        }
        let Some(pos) = self.attribute(prim, gl::Semantic::Positions, 3, None, loc)? else {
            return Err(self.err(loc, "no POSITION attribute"));
        };
        let n = pos.len() / 3;
        let normals = self.attribute(prim, gl::Semantic::Normals, 3, Some(n), loc)?;
        let uvs = self.attribute(prim, gl::Semantic::TexCoords(0), 2, Some(n), loc)?;
        let tangents = self.attribute(prim, gl::Semantic::Tangents, 4, Some(n), loc)?;
        if prim.get(&gl::Semantic::Colors(0)).is_some() {
            self.warn(format!(
                "{}: {loc}: vertex colours (COLOR_0) are ignored",
                self.path.display()
            ));
        }
        let list: Vec<u32> = match prim.indices() {
            Some(acc) => {
                let iloc = format!("{loc}.indices");
                let (v, d) = self.read_accessor(&acc, &iloc)?;
                if d != 1 {
                    return Err(self.err(&iloc, "expected scalar indices"));
                }
                let mut out = Vec::with_capacity(v.len());
                for (k, x) in v.into_iter().enumerate() {
                    if x < 0.0 || x >= n as f64 || x.fract() != 0.0 {
                        return Err(self.err(
                            &iloc,
                            format!("index {k} is {x}, but there are {n} vertices"),
                        ));
                    }
                    out.push(x as u32);
                }
                out
            }
            None => (0..n as u32).collect(),
        };
        let mut tris: Vec<[u32; 3]> = Vec::new();
        match mode {
            Mode::Triangles => {
                tris.extend(list.chunks_exact(3).map(|t| [t[0], t[1], t[2]]));
            }
            Mode::TriangleStrip => {
                for i in 0..list.len().saturating_sub(2) {
                    // glTF: p_i = (v_i, v_{i+(1+i%2)}, v_{i+(2−i%2)}).
                    let (a, b) = if i % 2 == 0 { (1, 2) } else { (2, 1) };
                    tris.push([list[i], list[i + a], list[i + b]]);
                }
            }
            Mode::TriangleFan => {
                for i in 1..list.len().saturating_sub(1) {
                    tris.push([list[i], list[i + 1], list[0]]);
                }
            }
            _ => unreachable!("lines and points returned above"),
        }
        self.triangles += tris.len();
        if self.triangles > self.options.max_triangles {
            return Err(Error::Limits(format!(
                "{}: more than {} triangles (AssetOptions::max_triangles)",
                self.path.display(),
                self.options.max_triangles
            )));
        }
        let p3 = |k: usize| DVec3::new(pos[3 * k], pos[3 * k + 1], pos[3 * k + 2]);
        let uv = |k: usize| {
            uvs.as_ref()
                .map_or(DVec2::ZERO, |u| DVec2::new(u[2 * k], u[2 * k + 1]))
        };
        let tan = |k: usize| {
            tangents.as_ref().map(|t| {
                let w = if t[4 * k + 3] < 0.0 { -1.0 } else { 1.0 };
                Vec4::new(t[4 * k] as f32, t[4 * k + 1] as f32, t[4 * k + 2] as f32, w)
            })
        };
        let mut mesh = MeshData::default();
        let mut tvec = Vec::new();
        match &normals {
            Some(nr) => {
                mesh.positions = (0..n).map(p3).collect();
                mesh.normals = (0..n)
                    .map(|k| {
                        DVec3::new(nr[3 * k], nr[3 * k + 1], nr[3 * k + 2]).normalize_or_zero()
                    })
                    .collect();
                mesh.uvs = (0..n).map(uv).collect();
                if tangents.is_some() {
                    tvec = (0..n).filter_map(tan).collect();
                }
                mesh.indices = tris;
            }
            None => {
                // glTF: without normals, flat normals.
                for t in &tris {
                    let f = face_normal(p3(t[0] as usize), p3(t[1] as usize), p3(t[2] as usize))
                        .normalize_or_zero();
                    let base = mesh.positions.len() as u32;
                    for &i in t {
                        mesh.positions.push(p3(i as usize));
                        mesh.normals.push(f);
                        mesh.uvs.push(uv(i as usize));
                        if let Some(t) = tan(i as usize) {
                            tvec.push(t);
                        }
                    }
                    mesh.indices.push([base, base + 1, base + 2]);
                }
            }
        }
        transform_mesh(&mut mesh, &mut tvec, world);
        let material = self.material(prim.material())?;
        Ok(Some(AssetPart {
            name,
            mesh,
            tangents: tvec,
            material,
        }))
    }

    /// The image of `images[index]` decoded (once per colour space), or
    /// `None` with a warning naming it.
    fn image(&mut self, index: usize, linear: bool) -> Option<Image> {
        if let Some(i) = self.images.get(&(index, linear)) {
            return i.clone();
        }
        let img = self.doc.images().nth(index).expect("validated index");
        let loc = format!("images[{index}]");
        let label = match img.source() {
            gl::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                format!("{loc} (`{}`)", percent_decode(uri))
            }
            _ => img.name().map_or(loc.clone(), |n| format!("{loc} (`{n}`)")),
        };
        let bytes: Result<Vec<u8>> = match img.source() {
            gl::image::Source::View { view, .. } => {
                self.view_bytes(&view, &loc).map(<[u8]>::to_vec)
            }
            gl::image::Source::Uri { uri, .. } => self.uri_bytes(uri, &loc),
        };
        let opts = LoadOptions {
            color_space: Some(if linear {
                ColorSpace::Linear
            } else {
                ColorSpace::Srgb
            }),
            max_bytes: self.options.max_texture_bytes,
        };
        let name = PathBuf::from(format!("{}: {label}", self.path.display()));
        let result = bytes.and_then(|b| Image::decode(&b, &name, &opts));
        let out = match result {
            Ok(i) => Some(i),
            Err(e) => {
                self.warn(format!(
                    "{}: texture {label} cannot be loaded ({e}); the material renders without it",
                    self.path.display()
                ));
                None
            }
        };
        self.images.insert((index, linear), out.clone());
        out
    }

    fn sampler_of(tex: &gl::Texture) -> ([Wrap; 2], Filter) {
        use gl::texture::{MagFilter, MinFilter, WrappingMode};
        let s = tex.sampler();
        let wrap = |w: WrappingMode| match w {
            WrappingMode::ClampToEdge => Wrap::ClampToEdge,
            WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            WrappingMode::Repeat => Wrap::Repeat,
        };
        let filter = match (s.min_filter(), s.mag_filter()) {
            (Some(MinFilter::Nearest), _) | (None, Some(MagFilter::Nearest)) => Filter::Nearest,
            (Some(MinFilter::Linear), _) => Filter::Bilinear,
            _ => Filter::Trilinear,
        };
        ([wrap(s.wrap_s()), wrap(s.wrap_t())], filter)
    }

    /// A texture of the scene for `tex`, decoded as colour or data.
    fn texture(&mut self, tex: &gl::Texture, linear: bool, coverage: Option<f32>) -> Option<usize> {
        let (wrap, filter) = Self::sampler_of(tex);
        let image = tex.source().index();
        let code = |w: Wrap| w as u8;
        let key = (
            image,
            linear,
            [code(wrap[0]), code(wrap[1]), filter as u8],
            coverage.map_or(u32::MAX, f32::to_bits),
        );
        if let Some(&t) = self.textures.get(&key) {
            return t;
        }
        let out = self.image(image, linear).and_then(|img| {
            match image_texture(img, wrap, filter, coverage) {
                Ok(t) => Some(t),
                Err(e) => {
                    self.warn(format!("{}: images[{image}]: {e}", self.path.display()));
                    None
                }
            }
        });
        let out = out.map(|t| {
            let img = self.doc.images().nth(image).expect("validated index");
            let name = img
                .name()
                .map(str::to_string)
                .unwrap_or_else(|| match img.source() {
                    gl::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                        file_name(Path::new(&percent_decode(uri)))
                    }
                    _ => format!("images[{image}]"),
                });
            self.asset.textures.push(t);
            self.asset.texture_names.push(if linear {
                format!("{name} (linear)")
            } else {
                name
            });
            self.asset.textures.len() - 1
        });
        self.textures.insert(key, out);
        out
    }

    fn tex_coord_check(&mut self, set: u32, what: &str, mat: &str) {
        if set != 0 {
            self.warn(format!(
                "{}: {mat}.{what}: TEXCOORD_{set} is not supported; TEXCOORD_0 is used",
                self.path.display()
            ));
        }
    }

    /// A layer for `tex` in `mode` with the KHR_texture_transform of its info.
    #[allow(clippy::too_many_arguments)]
    fn layer(
        &mut self,
        tex: &gl::Texture,
        tex_coord: u32,
        transform: Option<(Vec2, f32, Vec2, Option<u32>)>,
        mode: TextureMode,
        linear: bool,
        coverage: Option<f32>,
        what: &str,
        mat: &str,
    ) -> Option<TextureLayer> {
        let t = self.texture(tex, linear, coverage)?;
        let mut layer = TextureLayer::new(t, mode);
        let mut set = tex_coord;
        if let Some((offset, rotation, scale, over)) = transform {
            layer.uv = gltf_uv_transform(offset, rotation, scale);
            set = over.unwrap_or(set);
        }
        self.tex_coord_check(set, what, mat);
        Some(layer)
    }

    /// The Blinn-Phong material of glTF material `m` (docs/assets.md).
    fn material(&mut self, m: gl::Material) -> Result<usize> {
        if let Some(&k) = self.materials.get(&m.index()) {
            return Ok(k);
        }
        let Some(index) = m.index() else {
            let k = self.asset.materials.len();
            self.asset.materials.push(Material {
                m_amb: Vec3::splat(0.8),
                m_diff: Vec3::splat(0.8),
                m_spec: Vec3::ZERO,
                alpha_mode: AlphaMode::Opaque,
                ..Material::default()
            });
            self.asset.material_names.push("default".into());
            self.materials.insert(None, k);
            return Ok(k);
        };
        let loc = format!("materials[{index}]");
        let pbr = m.pbr_metallic_roughness();
        let bc = pbr.base_color_factor();
        let base = Vec3::new(bc[0], bc[1], bc[2]);
        let metallic = pbr.metallic_factor().clamp(0.0, 1.0);
        let roughness = pbr.roughness_factor().clamp(0.0, 1.0);
        let alpha_mode = match m.alpha_mode() {
            gl::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gl::material::AlphaMode::Mask => AlphaMode::Mask {
                cutoff: m.alpha_cutoff().unwrap_or(0.5).clamp(0.0, 1.0),
            },
            gl::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        let coverage = match alpha_mode {
            AlphaMode::Mask { cutoff } => Some(cutoff),
            _ => None,
        };
        let n = shininess_of_roughness(roughness);
        let mut mat = Material {
            m_amb: base,
            m_diff: base * (1.0 - metallic),
            m_spec: specular_of(base, metallic, n),
            m_shi: n,
            m_emi: Vec3::from(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0),
            opacity: bc[3].clamp(0.0, 1.0),
            alpha_mode,
            double_sided: m.double_sided(),
            unlit: m.unlit(),
            ..Material::default()
        };
        if mat.unlit {
            mat.m_diff = base;
        }
        if let Some(info) = pbr.base_color_texture() {
            let tr = info_transform(&info);
            let tex = info.texture();
            if let Some(l) = self.layer(
                &tex,
                info.tex_coord(),
                tr,
                TextureMode::Diffuse,
                false,
                coverage,
                "baseColorTexture",
                &loc,
            ) {
                if alpha_mode != AlphaMode::Opaque && self.asset.textures[l.texture].has_alpha() {
                    let mut a = l.clone();
                    a.mode = TextureMode::Alpha;
                    a.channel = Channel::A;
                    mat.layers.push(l);
                    mat.layers.push(a);
                } else {
                    mat.layers.push(l);
                }
            }
        }
        if !mat.unlit {
            if let Some(info) = pbr.metallic_roughness_texture() {
                let tr = info_transform(&info);
                self.tex_coord_check(
                    tr.and_then(|t| t.3).unwrap_or(info.tex_coord()),
                    "metallicRoughnessTexture",
                    &loc,
                );
                let tex = info.texture();
                if let Some(b) = self.bake_metallic_roughness(&tex, base, metallic, roughness) {
                    let uv = tr.map_or(UvTransform::default(), |(o, r, s, _)| {
                        gltf_uv_transform(o, r, s)
                    });
                    mat.m_diff = base * (1.0 - b.mean_metallic);
                    mat.m_spec = Vec3::ONE;
                    mat.m_shi = b.max_shininess;
                    let mut s = TextureLayer::new(b.specular, TextureMode::Specular);
                    s.uv = uv;
                    let mut h = TextureLayer::new(b.shininess, TextureMode::Shininess);
                    h.uv = uv;
                    h.channel = Channel::R;
                    mat.layers.push(s);
                    mat.layers.push(h);
                }
            }
            if let Some(nt) = m.normal_texture() {
                let tr = value_transform(nt.extension_value("KHR_texture_transform"));
                let tex = nt.texture();
                if let Some(mut l) = self.layer(
                    &tex,
                    nt.tex_coord(),
                    tr,
                    TextureMode::Normal,
                    true,
                    None,
                    "normalTexture",
                    &loc,
                ) {
                    l.factor = nt.scale();
                    mat.layers.push(l);
                }
            }
            if let Some(ot) = m.occlusion_texture() {
                let tr = value_transform(ot.extension_value("KHR_texture_transform"));
                let tex = ot.texture();
                if let Some(mut l) = self.layer(
                    &tex,
                    ot.tex_coord(),
                    tr,
                    TextureMode::Occlusion,
                    true,
                    None,
                    "occlusionTexture",
                    &loc,
                ) {
                    l.factor = ot.strength().clamp(0.0, 1.0);
                    l.channel = Channel::R;
                    mat.layers.push(l);
                }
            }
        }
        if let Some(info) = m.emissive_texture() {
            if mat.m_emi != Vec3::ZERO {
                let tr = info_transform(&info);
                let tex = info.texture();
                if let Some(l) = self.layer(
                    &tex,
                    info.tex_coord(),
                    tr,
                    TextureMode::Emission,
                    false,
                    None,
                    "emissiveTexture",
                    &loc,
                ) {
                    mat.layers.push(l);
                }
            }
        }
        let k = self.asset.materials.len();
        self.asset.materials.push(mat);
        self.asset
            .material_names
            .push(m.name().map_or(loc, str::to_string));
        self.materials.insert(Some(index), k);
        Ok(k)
    }

    /// Bakes a metallic-roughness texture (roughness in G, metalness in B)
    /// into a specular-colour texture `specular_of(base, m, n)` and a
    /// shininess-scale texture `n / n_max` (linear float, at most
    /// [`MAX_BAKE_SIDE`] texels a side, sampled nearest).
    fn bake_metallic_roughness(
        &mut self,
        tex: &gl::Texture,
        base: Vec3,
        metallic: f32,
        roughness: f32,
    ) -> Option<Baked> {
        let (wrap, filter) = Self::sampler_of(tex);
        let index = tex.source().index();
        let img = self.image(index, true)?;
        let (w0, h0) = (img.width(), img.height());
        let (w, h) = (w0.min(MAX_BAKE_SIDE), h0.min(MAX_BAKE_SIDE));
        let mut spec = Vec::with_capacity(w as usize * h as usize * 3);
        let mut shin = Vec::with_capacity(w as usize * h as usize);
        let mut metal_sum = 0.0f64;
        for y in 0..h {
            let sy = (y as u64 * h0 as u64 / h as u64) as u32;
            for x in 0..w {
                let sx = (x as u64 * w0 as u64 / w as u64) as u32;
                let t = img.texel(sx, sy);
                let m = (metallic * t.z).clamp(0.0, 1.0);
                let n = shininess_of_roughness(roughness * t.y);
                spec.extend_from_slice(&specular_of(base, m, n).to_array());
                shin.push(n);
                metal_sum += m as f64;
            }
        }
        let n_max = shin.iter().fold(1.0f32, |a, &b| a.max(b));
        for s in &mut shin {
            *s /= n_max;
        }
        let spec_img = Image::new(w, h, 3, ColorSpace::Linear, TexelData::F32(spec)).ok()?;
        let shin_img = Image::new(w, h, 1, ColorSpace::Linear, TexelData::F32(shin)).ok()?;
        let name = format!("images[{index}]");
        let mut push = |img: Image, what: &str| -> Option<usize> {
            let t = image_texture(img, wrap, filter, None).ok()?;
            self.asset.textures.push(t);
            self.asset.texture_names.push(format!("{name} ({what})"));
            Some(self.asset.textures.len() - 1)
        };
        let specular = push(spec_img, "baked specular")?;
        let shininess = push(shin_img, "baked shininess")?;
        Some(Baked {
            specular,
            shininess,
            mean_metallic: (metal_sum / (w as f64 * h as f64)) as f32,
            max_shininess: n_max,
        })
    }
}

struct Baked {
    specular: usize,
    shininess: usize,
    mean_metallic: f32,
    max_shininess: f32,
}

fn component(data: &[u8], at: usize, ty: gl::accessor::DataType, normalized: bool) -> f64 {
    use gl::accessor::DataType as T;
    let b = |k: usize| data[at + k];
    match ty {
        T::I8 => {
            let v = b(0) as i8 as f64;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        T::U8 => {
            let v = b(0) as f64;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        T::I16 => {
            let v = i16::from_le_bytes([b(0), b(1)]) as f64;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        T::U16 => {
            let v = u16::from_le_bytes([b(0), b(1)]) as f64;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        T::U32 => {
            let v = u32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f64;
            if normalized {
                v / u32::MAX as f64
            } else {
                v
            }
        }
        T::F32 => f32::from_le_bytes([b(0), b(1), b(2), b(3)]) as f64,
    }
}

fn node_matrix(node: &gl::Node) -> DMat4 {
    match node.transform() {
        gl::scene::Transform::Matrix { matrix } => {
            glam::Mat4::from_cols_array_2d(&matrix).as_dmat4()
        }
        gl::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let q = DQuat::from_xyzw(
                rotation[0] as f64,
                rotation[1] as f64,
                rotation[2] as f64,
                rotation[3] as f64,
            );
            let q = if q.length_squared() > 0.0 {
                q.normalize()
            } else {
                DQuat::IDENTITY
            };
            DMat4::from_scale_rotation_translation(
                Vec3::from(scale).as_dvec3(),
                q,
                Vec3::from(translation).as_dvec3(),
            )
        }
    }
}

/// KHR_texture_transform: `uv' = T(offset) · R(rotation) · S(scale) · uv`
/// with glTF's rotation matrix `[cos sin; −sin cos]`.
pub(crate) fn gltf_uv_transform(offset: Vec2, rotation: f32, scale: Vec2) -> UvTransform {
    let (s, c) = (rotation as f64).sin_cos();
    let (s, c) = (s as f32, c as f32);
    UvTransform {
        m: [c * scale.x, s * scale.y, -s * scale.x, c * scale.y],
        offset,
    }
}

fn info_transform(info: &gl::texture::Info) -> Option<(Vec2, f32, Vec2, Option<u32>)> {
    info.texture_transform().map(|t| {
        (
            Vec2::from(t.offset()),
            t.rotation(),
            Vec2::from(t.scale()),
            t.tex_coord(),
        )
    })
}

/// KHR_texture_transform of normal and occlusion textures, from the raw JSON.
fn value_transform(v: Option<&gl::json::Value>) -> Option<(Vec2, f32, Vec2, Option<u32>)> {
    let v = v?;
    let pair = |key: &str, default: f32| -> Vec2 {
        v.get(key)
            .and_then(|a| a.as_array())
            .filter(|a| a.len() == 2)
            .map_or(Vec2::splat(default), |a| {
                Vec2::new(
                    a[0].as_f64().unwrap_or(default as f64) as f32,
                    a[1].as_f64().unwrap_or(default as f64) as f32,
                )
            })
    };
    Some((
        pair("offset", 0.0),
        v.get("rotation").and_then(|r| r.as_f64()).unwrap_or(0.0) as f32,
        pair("scale", 1.0),
        v.get("texCoord").and_then(|t| t.as_u64()).map(|t| t as u32),
    ))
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
    fn base64_round_trip_values() {
        assert_eq!(base64_decode("TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode("TWE=").unwrap(), b"Ma");
        assert_eq!(base64_decode("TQ==").unwrap(), b"M");
        assert!(base64_decode("T*Q=").is_err());
        assert_eq!(percent_decode("my%20file.bin"), "my file.bin");
        assert_eq!(percent_decode("100%"), "100%");
    }

    #[test]
    fn roughness_and_metal_map_to_blinn_phong() {
        // r = 0.5: α = 0.25, n = 2/0.0625 − 2 = 30.
        assert_eq!(shininess_of_roughness(0.5), 30.0);
        assert_eq!(shininess_of_roughness(1.0), 1.0);
        assert_eq!(shininess_of_roughness(0.0), 1024.0);
        // Dielectric: 0.04 · (30 + 8)/8 = 0.19.
        let s = specular_of(Vec3::new(1.0, 0.0, 0.0), 0.0, 30.0);
        assert!((s - Vec3::splat(0.19)).abs().max_element() < 1e-6, "{s}");
        // Metal: the base colour.
        let s = specular_of(Vec3::new(1.0, 0.5, 0.0), 1.0, 8.0);
        assert!(
            (s - Vec3::new(2.0, 1.0, 0.0)).abs().max_element() < 1e-6,
            "{s}"
        );
    }

    #[test]
    fn texture_transform_follows_the_khr_matrix() {
        // Rotation 90°: u' = v·sy, v' = −u·sx (then the offset).
        let t = gltf_uv_transform(
            Vec2::new(0.5, 0.0),
            std::f32::consts::FRAC_PI_2,
            Vec2::new(2.0, 3.0),
        );
        let c = t.apply(crate::sampler::TexCoord2D {
            u: 1.0,
            v: 1.0,
            ..Default::default()
        });
        assert!(
            (c.u - 3.5).abs() < 1e-6 && (c.v + 2.0).abs() < 1e-6,
            "{c:?}"
        );
    }

    #[test]
    fn spot_exponent_halves_at_the_middle_angle() {
        let e = spot_exponent(0.0, 0.5);
        assert!(((0.25f64).cos().powf(e as f64) - 0.5).abs() < 1e-5);
        assert_eq!(spot_exponent(0.3, 0.3), 0.0);
    }

    #[test]
    fn glb_container_errors_name_the_problem() {
        let p = Path::new("x.glb");
        let e = split_glb(p, b"glTF").unwrap_err().to_string();
        assert!(e.contains("x.glb") && e.contains("too short"), "{e}");
        let mut b = b"glTF".to_vec();
        b.extend_from_slice(&2u32.to_le_bytes());
        b.extend_from_slice(&1000u32.to_le_bytes());
        b.extend_from_slice(&[0; 12]);
        let e = split_glb(p, &b).unwrap_err().to_string();
        assert!(e.contains("truncated"), "{e}");
    }
}
