//! Wavefront OBJ and MTL, parsed here rather than with `tobj` because the
//! renderer needs what `tobj` drops: smoothing groups (`s`) for computed
//! normals, the texture options of MTL maps (`-s`, `-o`, `-clamp`, `-bm`,
//! `-imfchan`), and line numbers in every error. (The tests check the
//! counts against `tobj`.)
//!
//! Geometry: `v`, `vt`, `vn`, `f` (any number of corners, triangulated by
//! ear clipping; negative indices count back from the last vertex),
//! `o`/`g` (part names), `s` (smoothing groups), `usemtl`, `mtllib`. Lines,
//! points and free-form geometry are skipped with a warning. Texture `v` is
//! flipped (`v' = 1 − v`): OBJ's v runs up from the bottom row, parvo's
//! texel row 0 is v = 0.

use super::{face_normal, file_name, image_texture, read_file, Asset, AssetOptions, AssetPart};
use crate::color::ColorSpace;
use crate::error::{Error, Result};
use crate::geometry::MeshData;
use crate::image::Image;
use crate::io::LoadOptions;
use crate::material::{AlphaMode, Channel, Material, TextureLayer, TextureMode, UvTransform};
use crate::sampler::{Filter, Wrap};
use glam::{DVec2, DVec3, Vec2, Vec3};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// One corner of a face: position, uv and normal indices (resolved, 0-based;
/// `NONE` when absent).
#[derive(Clone, Copy, Debug)]
struct Corner {
    v: u32,
    vt: u32,
    vn: u32,
}

const NONE: u32 = u32::MAX;

/// Vertices are welded on (position index, uv index, normal bits).
type WeldKey = (u32, u32, [u64; 3]);

struct Face {
    /// Range into the corner list.
    start: usize,
    len: usize,
    smoothing: u32,
    part: usize,
    line: usize,
}

/// A parsed MTL material before its textures are loaded.
#[derive(Default)]
struct MtlMaterial {
    name: String,
    ka: Option<Vec3>,
    kd: Option<Vec3>,
    ks: Option<Vec3>,
    ke: Option<Vec3>,
    ns: Option<f32>,
    d: Option<f32>,
    tr: Option<f32>,
    illum: Option<u32>,
    maps: Vec<MapStatement>,
    /// File and line of `newmtl`, for messages.
    place: String,
    /// The MTL file's folder: map file names are relative to it.
    dir: PathBuf,
}

#[derive(Debug)]
struct MapStatement {
    mode: TextureMode,
    file: String,
    scale: Vec2,
    offset: Vec2,
    clamp: bool,
    bm: f32,
    channel: Channel,
    /// "mtl line N: map_Kd", for messages.
    place: String,
}

fn scene_err(path: &Path, line: usize, message: impl Into<String>) -> Error {
    Error::scene(path, Some(format!("line {line}")), message)
}

/// Finite numbers from `tokens`, at least `min` of them.
fn numbers(path: &Path, line: usize, what: &str, tokens: &[&str], min: usize) -> Result<Vec<f64>> {
    let mut out = Vec::with_capacity(tokens.len());
    for t in tokens {
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => out.push(v),
            Ok(v) => {
                return Err(scene_err(
                    path,
                    line,
                    format!("{what}: expected finite numbers, found {v}"),
                ))
            }
            Err(_) => {
                return Err(scene_err(
                    path,
                    line,
                    format!("{what}: expected a number, found `{t}`"),
                ))
            }
        }
    }
    if out.len() < min {
        return Err(scene_err(
            path,
            line,
            format!(
                "{what}: expected at least {min} numbers, found {}",
                out.len()
            ),
        ));
    }
    Ok(out)
}

/// Logical lines (with `\` continuations joined), numbered from 1, comments removed.
fn logical_lines(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut pending = String::new();
    let mut pending_line = 0;
    for (k, raw) in text.lines().enumerate() {
        let raw = raw.split('#').next().unwrap_or("");
        if pending.is_empty() {
            pending_line = k + 1;
        }
        if let Some(stripped) = raw.trim_end().strip_suffix('\\') {
            pending.push_str(stripped);
            pending.push(' ');
            continue;
        }
        pending.push_str(raw);
        out.push((pending_line, std::mem::take(&mut pending)));
    }
    if !pending.is_empty() {
        out.push((pending_line, pending));
    }
    out
}

/// The keyword and the rest of the line (trimmed).
fn split_keyword(line: &str) -> Option<(&str, &str)> {
    let line = line.trim();
    if line.is_empty() {
        return None;
    }
    Some(match line.find(char::is_whitespace) {
        Some(i) => (&line[..i], line[i..].trim()),
        None => (line, ""),
    })
}

pub(super) fn load(path: &Path, options: &AssetOptions) -> Result<Asset> {
    load_with(path, options, true)
}

/// The geometry of an OBJ file as one mesh (every part merged), without
/// reading its MTL libraries: `mesh = { file = "x.obj" }` in scene files.
pub(crate) fn load_geometry(path: &Path, options: &AssetOptions) -> Result<MeshData> {
    let asset = load_with(path, options, false)?;
    let mut out = MeshData::default();
    for p in asset.parts {
        let base = out.positions.len() as u32;
        out.positions.extend(p.mesh.positions);
        out.normals.extend(p.mesh.normals);
        out.uvs.extend(p.mesh.uvs);
        out.indices
            .extend(p.mesh.indices.iter().map(|t| t.map(|i| i + base)));
    }
    Ok(out)
}

fn load_with(path: &Path, options: &AssetOptions, with_materials: bool) -> Result<Asset> {
    let bytes = read_file(path, options.max_file_bytes)?;
    let text = String::from_utf8_lossy(&bytes);
    let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut asset = Asset {
        input_files: vec![path.to_path_buf()],
        ..Asset::default()
    };
    let obj_name = file_name(path);

    let mut positions: Vec<DVec3> = Vec::new();
    let mut uvs: Vec<DVec2> = Vec::new();
    let mut normals: Vec<DVec3> = Vec::new();
    let mut corners: Vec<Corner> = Vec::new();
    let mut faces: Vec<Face> = Vec::new();
    let mut parts: Vec<(String, Option<String>)> = Vec::new();
    let mut part_index: HashMap<(String, Option<String>), usize> = HashMap::new();
    let mut mtls: Vec<MtlMaterial> = Vec::new();
    let mut object = String::new();
    let mut group = String::new();
    let mut material: Option<String> = None;
    let mut smoothing = 0u32;
    let mut any_smoothing = false;
    let mut skipped_lines = 0usize;
    let mut skipped_points = 0usize;
    let mut unknown: Vec<String> = Vec::new();
    let mut short_faces: Vec<usize> = Vec::new();

    for (line, content) in logical_lines(&text) {
        let Some((kw, rest)) = split_keyword(&content) else {
            continue;
        };
        let tokens: Vec<&str> = rest.split_whitespace().collect();
        match kw {
            "v" => {
                let n = numbers(path, line, "v", &tokens, 3)?;
                positions.push(DVec3::new(n[0], n[1], n[2]));
            }
            "vt" => {
                let n = numbers(path, line, "vt", &tokens, 1)?;
                uvs.push(DVec2::new(n[0], 1.0 - n.get(1).copied().unwrap_or(0.0)));
            }
            "vn" => {
                let n = numbers(path, line, "vn", &tokens, 3)?;
                normals.push(DVec3::new(n[0], n[1], n[2]));
            }
            "f" => {
                let start = corners.len();
                for t in &tokens {
                    corners.push(corner(
                        path,
                        line,
                        t,
                        [positions.len(), uvs.len(), normals.len()],
                    )?);
                }
                let len = corners.len() - start;
                if len < 3 {
                    corners.truncate(start);
                    short_faces.push(line);
                    continue;
                }
                let name = match (object.is_empty(), group.is_empty()) {
                    (true, true) => obj_name.clone(),
                    (false, true) => object.clone(),
                    (true, false) => group.clone(),
                    (false, false) if object == group => object.clone(),
                    (false, false) => format!("{object}/{group}"),
                };
                let key = (name, material.clone());
                let part = *part_index.entry(key.clone()).or_insert_with(|| {
                    parts.push(key);
                    parts.len() - 1
                });
                faces.push(Face {
                    start,
                    len,
                    smoothing,
                    part,
                    line,
                });
            }
            "l" => skipped_lines += 1,
            "p" => skipped_points += 1,
            "o" => {
                object = rest.to_string();
                group.clear();
            }
            "g" => group = rest.to_string(),
            "s" => {
                any_smoothing = true;
                smoothing = match rest {
                    "off" | "" => 0,
                    "on" => 1,
                    n => n.parse().map_err(|_| {
                        scene_err(
                            path,
                            line,
                            format!("s: expected a group number or `off`, found `{n}`"),
                        )
                    })?,
                };
            }
            "usemtl" => material = Some(rest.to_string()),
            "mtllib" if !with_materials => {}
            "mtllib" => {
                for file in mtllib_files(&base, rest) {
                    let mtl_path = base.join(&file);
                    if !mtl_path.is_file() {
                        asset.warnings.push(format!(
                            "{}: line {line}: mtllib `{file}` not found ({}); its materials are replaced by the default material",
                            path.display(),
                            mtl_path.display()
                        ));
                        continue;
                    }
                    if asset.input_files.contains(&mtl_path) {
                        continue;
                    }
                    asset.input_files.push(mtl_path.clone());
                    parse_mtl(&mtl_path, options, &mut mtls, &mut asset.warnings)?;
                }
            }
            "vp" | "cstype" | "deg" | "bmat" | "step" | "curv" | "curv2" | "surf" | "parm"
            | "trim" | "hole" | "scrv" | "sp" | "end" | "con" | "mg" | "bevel" | "c_interp"
            | "d_interp" | "lod" | "shadow_obj" | "trace_obj" | "ctech" | "stech" | "maplib"
            | "usemap" => {
                if !unknown.iter().any(|u| u == "free-form") {
                    unknown.push("free-form".into());
                    asset.warnings.push(format!(
                        "{}: line {line}: free-form geometry and its attributes (`{kw}`) are not supported and are skipped",
                        path.display()
                    ));
                }
            }
            other => {
                if !unknown.iter().any(|u| u == other) {
                    unknown.push(other.to_string());
                    asset.warnings.push(format!(
                        "{}: line {line}: unknown statement `{other}` skipped",
                        path.display()
                    ));
                }
            }
        }
    }
    if !short_faces.is_empty() {
        let lines: Vec<String> = short_faces.iter().take(5).map(|l| l.to_string()).collect();
        asset.warnings.push(format!(
            "{}: {} face(s) with fewer than 3 vertices skipped (line {}{})",
            path.display(),
            short_faces.len(),
            lines.join(", "),
            if short_faces.len() > 5 { ", ..." } else { "" }
        ));
    }
    if skipped_lines + skipped_points > 0 {
        asset.warnings.push(format!(
            "{}: {skipped_lines} line and {skipped_points} point statement(s) skipped (only faces are rendered)",
            path.display()
        ));
    }
    if faces.is_empty() {
        return Err(Error::scene(
            path,
            None,
            format!(
                "no faces: the file defines {} vertices and no face (`f`) with 3 or more corners",
                positions.len()
            ),
        ));
    }

    // Forward references (positive indices past the vertices read so far)
    // are resolved against the totals.
    for f in &faces {
        for c in &corners[f.start..f.start + f.len] {
            let check = |i: u32, n: usize, what: &str| -> Result<()> {
                if i != NONE && i as usize >= n {
                    return Err(scene_err(
                        path,
                        f.line,
                        format!(
                            "face refers to {what} {}, but the file defines only {n}",
                            i as u64 + 1
                        ),
                    ));
                }
                Ok(())
            };
            check(c.v, positions.len(), "vertex")?;
            check(c.vt, uvs.len(), "texture coordinate")?;
            check(c.vn, normals.len(), "normal")?;
        }
    }

    // Materials: every one in the libraries, in order, then a default for
    // faces without a (known) material.
    let mut mat_index: HashMap<String, usize> = HashMap::new();
    let mut textures = TextureLoader::default();
    let diag = bbox_diagonal(&positions);
    for m in &mtls {
        if mat_index.contains_key(&m.name) {
            continue;
        }
        let mat = material_of(m, diag, &mut textures, options, &mut asset.warnings);
        mat_index.insert(m.name.clone(), asset.materials.len());
        asset.materials.push(mat);
        asset.material_names.push(m.name.clone());
    }
    let mut default_material = None;
    let mut part_material = Vec::with_capacity(parts.len());
    for (name, mat) in &parts {
        let known = mat.as_ref().and_then(|m| mat_index.get(m)).copied();
        if let (Some(m), None, true) = (mat, known, with_materials) {
            asset.warnings.push(format!(
                "{}: part `{name}` uses material `{m}`, which no MTL library defines; it gets the default material",
                path.display()
            ));
        }
        part_material.push(known.unwrap_or_else(|| {
            *default_material.get_or_insert_with(|| {
                asset.materials.push(default_obj_material());
                asset.material_names.push("default".into());
                asset.materials.len() - 1
            })
        }));
    }
    asset.textures = textures.textures;
    asset.texture_names = textures.names;
    asset.input_files.extend(textures.files);
    asset.warnings.extend(textures.warnings);

    // Triangulate, compute missing normals, weld vertices per part.
    let face_normals: Vec<DVec3> = faces
        .iter()
        .map(|f| newell(&corners[f.start..f.start + f.len], &positions))
        .collect();
    // Missing normals, and zero ones (`vn 0 0 0`), are computed.
    let needs_normals = faces.iter().any(|f| {
        corners[f.start..f.start + f.len]
            .iter()
            .any(|c| c.vn == NONE || normals[c.vn as usize].normalize_or_zero() == DVec3::ZERO)
    });
    let mut faces_at: Vec<Vec<u32>> = Vec::new();
    if needs_normals {
        faces_at = vec![Vec::new(); positions.len()];
        for (k, f) in faces.iter().enumerate() {
            for c in &corners[f.start..f.start + f.len] {
                let list = &mut faces_at[c.v as usize];
                if list.last() != Some(&(k as u32)) {
                    list.push(k as u32);
                }
            }
        }
    }
    let cos_limit = options.smooth_angle_deg.to_radians().cos();
    let computed_normal = |k: usize, v: u32| -> DVec3 {
        let f = &faces[k];
        let own = face_normals[k].normalize_or_zero();
        let mut sum = DVec3::ZERO;
        for &g in &faces_at[v as usize] {
            let g = g as usize;
            let other = face_normals[g];
            let joins = if g == k {
                true
            } else if any_smoothing {
                f.smoothing != 0 && faces[g].smoothing == f.smoothing
            } else {
                other.normalize_or_zero().dot(own) >= cos_limit
            };
            if joins {
                sum += other;
            }
        }
        let n = sum.normalize_or_zero();
        if n == DVec3::ZERO {
            own
        } else {
            n
        }
    };

    let mut meshes: Vec<MeshData> = vec![MeshData::default(); parts.len()];
    let mut welds: Vec<HashMap<WeldKey, u32>> = vec![HashMap::new(); parts.len()];
    let mut triangles = 0usize;
    let mut scratch = Vec::new();
    for (k, f) in faces.iter().enumerate() {
        let cs = &corners[f.start..f.start + f.len];
        triangulate(cs, &positions, face_normals[k], &mut scratch);
        triangles += scratch.len();
        if triangles > options.max_triangles {
            return Err(Error::Limits(format!(
                "{}: more than {} triangles (AssetOptions::max_triangles)",
                path.display(),
                options.max_triangles
            )));
        }
        let mesh = &mut meshes[f.part];
        let weld = &mut welds[f.part];
        let mut ids = [0u32; 3];
        for tri in &scratch {
            for (slot, &ci) in ids.iter_mut().zip(tri) {
                let c = cs[ci];
                let mut n = if c.vn != NONE {
                    normals[c.vn as usize].normalize_or_zero()
                } else {
                    DVec3::ZERO
                };
                if n == DVec3::ZERO {
                    n = computed_normal(k, c.v);
                }
                let key = (c.v, c.vt, n.to_array().map(f64::to_bits));
                *slot = *weld.entry(key).or_insert_with(|| {
                    mesh.positions.push(positions[c.v as usize]);
                    mesh.normals.push(n);
                    mesh.uvs.push(if c.vt == NONE {
                        DVec2::ZERO
                    } else {
                        uvs[c.vt as usize]
                    });
                    (mesh.positions.len() - 1) as u32
                });
            }
            mesh.indices.push(ids);
        }
    }
    for (k, ((name, _), mesh)) in parts.iter().zip(meshes).enumerate() {
        asset.parts.push(AssetPart {
            name: name.clone(),
            mesh,
            tangents: Vec::new(),
            material: part_material[k],
        });
    }
    // Part names unique: (name, material) pairs may share a name.
    let mut seen: HashMap<String, usize> = HashMap::new();
    for p in &mut asset.parts {
        let n = seen.entry(p.name.clone()).or_insert(0);
        *n += 1;
        if *n > 1 {
            p.name = format!("{}#{}", p.name, *n - 1);
        }
    }
    Ok(asset)
}

/// `mtllib` may name several files separated by spaces, or one file whose
/// name has spaces: the whole rest of the line is tried first.
fn mtllib_files(base: &Path, rest: &str) -> Vec<String> {
    let whole = rest.replace('\\', "/");
    if whole.is_empty() {
        return Vec::new();
    }
    if base.join(&whole).is_file() {
        return vec![whole];
    }
    let parts: Vec<String> = whole.split_whitespace().map(str::to_string).collect();
    if parts.len() > 1 && parts.iter().all(|p| base.join(p).is_file()) {
        return parts;
    }
    if parts.len() > 1 && parts.iter().any(|p| base.join(p).is_file()) {
        return parts;
    }
    vec![whole]
}

/// One face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`; `counts` are the
/// numbers of positions, uvs and normals read so far (for negative indices).
fn corner(path: &Path, line: usize, token: &str, counts: [usize; 3]) -> Result<Corner> {
    let mut fields = token.split('/');
    let what = ["vertex", "texture coordinate", "normal"];
    let mut out = [NONE; 3];
    for (k, slot) in out.iter_mut().enumerate() {
        let Some(f) = fields.next() else { break };
        if f.is_empty() {
            if k == 0 {
                return Err(scene_err(
                    path,
                    line,
                    format!("face corner `{token}`: the vertex index is missing"),
                ));
            }
            continue;
        }
        let i: i64 = f.parse().map_err(|_| {
            scene_err(
                path,
                line,
                format!("face corner `{token}`: `{f}` is not an index"),
            )
        })?;
        let n = counts[k] as i64;
        let resolved = if i > 0 {
            i - 1
        } else if i < 0 {
            n + i
        } else {
            return Err(scene_err(
                path,
                line,
                format!("face corner `{token}`: indices start at 1 (0 is not an index)"),
            ));
        };
        if resolved < 0 || resolved >= u32::MAX as i64 {
            return Err(scene_err(
                path,
                line,
                format!(
                    "face corner `{token}`: {} index {i} points before the first {} ({n} defined so far)",
                    what[k], what[k]
                ),
            ));
        }
        *slot = resolved as u32;
    }
    if fields.next().is_some() {
        return Err(scene_err(
            path,
            line,
            format!("face corner `{token}`: expected v, v/vt, v//vn or v/vt/vn"),
        ));
    }
    Ok(Corner {
        v: out[0],
        vt: out[1],
        vn: out[2],
    })
}

/// Newell's normal of a polygon (twice its area long; exact for planar ones).
fn newell(cs: &[Corner], positions: &[DVec3]) -> DVec3 {
    if cs.len() == 3 {
        let [a, b, c] = [0, 1, 2].map(|k| positions[cs[k].v as usize]);
        return face_normal(a, b, c);
    }
    let mut n = DVec3::ZERO;
    for k in 0..cs.len() {
        let p = positions[cs[k].v as usize];
        let q = positions[cs[(k + 1) % cs.len()].v as usize];
        n += DVec3::new(
            (p.y - q.y) * (p.z + q.z),
            (p.z - q.z) * (p.x + q.x),
            (p.x - q.x) * (p.y + q.y),
        );
    }
    n
}

/// Triangulates a face by ear clipping in the plane of its normal, keeping
/// the corner order's orientation; a polygon with no ear left (degenerate
/// or self-intersecting) is finished as a fan. Output: corner triples.
fn triangulate(cs: &[Corner], positions: &[DVec3], normal: DVec3, out: &mut Vec<[usize; 3]>) {
    out.clear();
    let n = cs.len();
    if n == 3 {
        out.push([0, 1, 2]);
        return;
    }
    // Project onto the plane of the two axes other than the normal's largest.
    let a = normal.abs();
    let (ix, iy) = if a.x >= a.y && a.x >= a.z {
        (1, 2)
    } else if a.y >= a.z {
        (2, 0)
    } else {
        (0, 1)
    };
    let sign = normal[3 - ix - iy].signum();
    let p2: Vec<DVec2> = cs
        .iter()
        .map(|c| {
            let p = positions[c.v as usize];
            DVec2::new(p[ix], p[iy])
        })
        .collect();
    let cross = |o: DVec2, a: DVec2, b: DVec2| sign * (a - o).perp_dot(b - o);
    let mut ring: Vec<usize> = (0..n).collect();
    let mut guard = 0;
    while ring.len() > 3 && guard < n * n {
        guard += 1;
        let m = ring.len();
        let mut clipped = false;
        for k in 0..m {
            let (i0, i1, i2) = (ring[(k + m - 1) % m], ring[k], ring[(k + 1) % m]);
            let (p, q, r) = (p2[i0], p2[i1], p2[i2]);
            if cross(p, q, r) <= 0.0 {
                continue;
            }
            let inside = ring.iter().any(|&j| {
                j != i0
                    && j != i1
                    && j != i2
                    && cross(p, q, p2[j]) >= 0.0
                    && cross(q, r, p2[j]) >= 0.0
                    && cross(r, p, p2[j]) >= 0.0
            });
            if !inside {
                out.push([i0, i1, i2]);
                ring.remove(k);
                clipped = true;
                break;
            }
        }
        if !clipped {
            break;
        }
    }
    for k in 1..ring.len() - 1 {
        out.push([ring[0], ring[k], ring[k + 1]]);
    }
}

fn bbox_diagonal(positions: &[DVec3]) -> f64 {
    let lo = positions
        .iter()
        .fold(DVec3::splat(f64::INFINITY), |a, &b| a.min(b));
    let hi = positions
        .iter()
        .fold(DVec3::splat(f64::NEG_INFINITY), |a, &b| a.max(b));
    let d = (hi - lo).length();
    if d.is_finite() && d > 0.0 {
        d
    } else {
        1.0
    }
}

/// The material of faces without a known `usemtl`: MTL's defaults, a light
/// grey diffuse surface.
fn default_obj_material() -> Material {
    Material {
        m_amb: Vec3::splat(0.8),
        m_diff: Vec3::splat(0.8),
        m_spec: Vec3::ZERO,
        m_shi: 1.0,
        alpha_mode: AlphaMode::Opaque,
        double_sided: true,
        ..Material::default()
    }
}

fn parse_mtl(
    path: &Path,
    options: &AssetOptions,
    out: &mut Vec<MtlMaterial>,
    warnings: &mut Vec<String>,
) -> Result<()> {
    let bytes = read_file(path, options.max_file_bytes)?;
    let text = String::from_utf8_lossy(&bytes);
    let base = path.parent().unwrap_or(Path::new(""));
    let mut unknown: Vec<String> = Vec::new();
    let mut current: Option<MtlMaterial> = None;
    for (line, content) in logical_lines(&text) {
        let Some((kw, rest)) = split_keyword(&content) else {
            continue;
        };
        if kw == "newmtl" {
            if let Some(m) = current.take() {
                out.push(m);
            }
            current = Some(MtlMaterial {
                name: rest.to_string(),
                place: format!("{}: line {line}", path.display()),
                dir: base.to_path_buf(),
                ..MtlMaterial::default()
            });
            continue;
        }
        let tokens: Vec<&str> = rest.split_whitespace().collect();
        let Some(m) = current.as_mut() else {
            return Err(scene_err(
                path,
                line,
                format!("`{kw}` before the first `newmtl`"),
            ));
        };
        let colour = |what: &str| -> Result<Option<Vec3>> {
            if matches!(tokens.first(), Some(&"spectral") | Some(&"xyz")) {
                return Ok(None);
            }
            let n = numbers(path, line, what, &tokens, 1)?;
            let g = n.get(1).copied().unwrap_or(n[0]);
            let b = n.get(2).copied().unwrap_or(g);
            Ok(Some(Vec3::new(n[0] as f32, g as f32, b as f32)))
        };
        let scalar =
            |what: &str| -> Result<f32> { Ok(numbers(path, line, what, &tokens, 1)?[0] as f32) };
        let mode = match kw {
            "Ka" => {
                m.ka = colour(kw)?;
                None
            }
            "Kd" => {
                m.kd = colour(kw)?;
                None
            }
            "Ks" => {
                m.ks = colour(kw)?;
                None
            }
            "Ke" => {
                m.ke = colour(kw)?;
                None
            }
            "Ns" => {
                m.ns = Some(scalar(kw)?);
                None
            }
            "d" => {
                // `d -halo f`: the halo form is read as plain dissolve.
                let t: Vec<&str> = tokens.iter().copied().filter(|t| *t != "-halo").collect();
                m.d = Some(numbers(path, line, kw, &t, 1)?[0] as f32);
                None
            }
            "Tr" => {
                m.tr = Some(scalar(kw)?);
                None
            }
            "illum" => {
                let v = scalar(kw)?;
                if !(0.0..=10.0).contains(&v) || v.fract() != 0.0 {
                    return Err(scene_err(
                        path,
                        line,
                        format!("illum: expected a model number 0 to 10, found {v}"),
                    ));
                }
                m.illum = Some(v as u32);
                None
            }
            "map_Kd" => Some(TextureMode::Diffuse),
            "map_Ka" => Some(TextureMode::Occlusion),
            "map_Ks" => Some(TextureMode::Specular),
            "map_Ns" => Some(TextureMode::Shininess),
            "map_d" => Some(TextureMode::Alpha),
            "map_bump" | "bump" | "map_Bump" => Some(TextureMode::Bump),
            "disp" | "map_disp" => Some(TextureMode::Displacement),
            "norm" | "map_norm" | "map_Kn" => Some(TextureMode::Normal),
            "map_Ke" => Some(TextureMode::Emission),
            _ => {
                if !unknown.iter().any(|u| u == kw) {
                    unknown.push(kw.to_string());
                    if !matches!(kw, "Ni" | "Tf") {
                        warnings.push(format!(
                            "{}: line {line}: `{kw}` is not used by parvo's material model; skipped",
                            path.display()
                        ));
                    }
                }
                None
            }
        };
        if let Some(mode) = mode {
            let place = format!("{}: line {line}: {kw}", path.display());
            m.maps.push(parse_map(path, line, kw, rest, mode, place)?);
        }
    }
    if let Some(m) = current.take() {
        out.push(m);
    }
    Ok(())
}

/// A map statement: options, then the file name (the rest of the line, so
/// names may hold spaces).
fn parse_map(
    path: &Path,
    line: usize,
    kw: &str,
    rest: &str,
    mode: TextureMode,
    place: String,
) -> Result<MapStatement> {
    let mut map = MapStatement {
        mode,
        file: String::new(),
        scale: Vec2::ONE,
        offset: Vec2::ZERO,
        clamp: false,
        bm: 1.0,
        channel: Channel::Auto,
        place,
    };
    let mut s = rest.trim_start();
    let next_token = |s: &str| -> (String, usize) {
        let s2 = s.trim_start();
        let skip = s.len() - s2.len();
        let end = s2.find(char::is_whitespace).unwrap_or(s2.len());
        (s2[..end].to_string(), skip + end)
    };
    loop {
        let (tok, used) = next_token(s);
        if !tok.starts_with('-') || tok.len() < 2 || tok[1..].parse::<f64>().is_ok() {
            break;
        }
        s = &s[used..];
        let opt = tok.as_str();
        // Numbers following the option (up to `max`, at least `min`).
        let mut take = |min: usize, max: usize| -> Result<Vec<f64>> {
            let mut vals = Vec::new();
            while vals.len() < max {
                let (t, used) = next_token(s);
                match t.parse::<f64>() {
                    Ok(v) if v.is_finite() => {
                        vals.push(v);
                        s = &s[used..];
                    }
                    _ => break,
                }
            }
            if vals.len() < min {
                return Err(scene_err(
                    path,
                    line,
                    format!("{kw} {opt}: expected {min} number(s)"),
                ));
            }
            Ok(vals)
        };
        match opt {
            "-s" => {
                let v = take(1, 3)?;
                map.scale = Vec2::new(v[0] as f32, v.get(1).copied().unwrap_or(1.0) as f32);
            }
            "-o" => {
                let v = take(1, 3)?;
                map.offset = Vec2::new(v[0] as f32, v.get(1).copied().unwrap_or(0.0) as f32);
            }
            "-t" => {
                take(1, 3)?;
            }
            "-bm" => map.bm = take(1, 1)?[0] as f32,
            "-boost" | "-texres" => {
                take(1, 1)?;
            }
            "-mm" => {
                take(2, 2)?;
            }
            "-clamp" | "-blendu" | "-blendv" | "-cc" | "-imfchan" | "-type" => {
                let (t, used) = next_token(s);
                s = &s[used..];
                match opt {
                    "-clamp" => map.clamp = t == "on",
                    "-imfchan" => {
                        map.channel = match t.as_str() {
                            "r" => Channel::R,
                            "g" => Channel::G,
                            "b" => Channel::B,
                            "m" => Channel::A,
                            "l" | "z" => Channel::Luminance,
                            other => {
                                return Err(scene_err(
                                    path,
                                    line,
                                    format!(
                                    "{kw} -imfchan: expected r, g, b, m, l or z, found `{other}`"
                                ),
                                ))
                            }
                        }
                    }
                    _ => {}
                }
            }
            other => {
                return Err(scene_err(
                    path,
                    line,
                    format!("{kw}: unknown option `{other}`"),
                ))
            }
        }
    }
    map.file = s.trim().replace('\\', "/");
    if map.file.is_empty() {
        return Err(scene_err(path, line, format!("{kw}: no file name")));
    }
    Ok(map)
}

/// Loads each (file, colour space, wrap) once.
#[derive(Default)]
struct TextureLoader {
    textures: Vec<crate::texture::Texture>,
    names: Vec<String>,
    files: Vec<PathBuf>,
    warnings: Vec<String>,
    index: HashMap<(PathBuf, bool, bool), Option<usize>>,
}

impl TextureLoader {
    /// The texture index, or `None` (with a warning) if it cannot be loaded.
    fn get(
        &mut self,
        file: &Path,
        linear: bool,
        clamp: bool,
        options: &AssetOptions,
        place: &str,
    ) -> Option<usize> {
        let key = (file.to_path_buf(), linear, clamp);
        if let Some(&k) = self.index.get(&key) {
            return k;
        }
        let result = if !file.is_file() {
            Err(format!("texture `{}` not found", file.display()))
        } else {
            self.files.push(file.to_path_buf());
            let opts = LoadOptions {
                color_space: Some(if linear {
                    ColorSpace::Linear
                } else {
                    ColorSpace::Srgb
                }),
                max_bytes: options.max_texture_bytes,
            };
            let wrap = if clamp {
                Wrap::ClampToEdge
            } else {
                Wrap::Repeat
            };
            Image::open(file, &opts)
                .and_then(|img| image_texture(img, [wrap; 2], Filter::Trilinear, None))
                .map_err(|e| format!("texture `{}` cannot be loaded: {e}", file.display()))
        };
        let out = match result {
            Ok(t) => {
                self.textures.push(t);
                self.names.push(file_name(file));
                Some(self.textures.len() - 1)
            }
            Err(msg) => {
                self.warnings
                    .push(format!("{place}: {msg}; the material renders without it"));
                None
            }
        };
        self.index.insert(key, out);
        out
    }
}

/// The MTL → Blinn-Phong rule of docs/assets.md.
fn material_of(
    m: &MtlMaterial,
    diag: f64,
    textures: &mut TextureLoader,
    options: &AssetOptions,
    warnings: &mut Vec<String>,
) -> Material {
    let kd = m.kd.unwrap_or(Vec3::splat(0.8));
    let mut mat = Material {
        m_amb: m.ka.unwrap_or(kd),
        m_diff: kd,
        m_spec: m.ks.unwrap_or(Vec3::ZERO),
        m_shi: m.ns.unwrap_or(0.0).max(0.0),
        m_emi: m.ke.unwrap_or(Vec3::ZERO),
        opacity: 1.0,
        alpha_mode: AlphaMode::Opaque,
        double_sided: true,
        ..Material::default()
    };
    // A Blinn exponent of 0 is no highlight but a constant Ks everywhere:
    // never what `Ns 0` means (Meshlab writes Ks 1, Ns 0).
    if mat.m_shi < 1.0 {
        mat.m_spec = Vec3::ZERO;
        mat.m_shi = 1.0;
    }
    // Opacity: `d` wins; `Tr` is a transparency (1 − d) except Tr = 1,
    // which exporters such as Meshlab write for opaque materials.
    let opacity = match (m.d, m.tr) {
        (Some(d), _) => d,
        (None, Some(tr)) if tr >= 1.0 => 1.0,
        (None, Some(tr)) => 1.0 - tr,
        (None, None) => 1.0,
    };
    if !(0.0..=1.0).contains(&opacity) {
        warnings.push(format!(
            "{}: material `{}`: opacity {opacity} clamped to [0, 1]",
            m.place, m.name
        ));
    }
    mat.opacity = opacity.clamp(0.0, 1.0);
    match m.illum {
        Some(0) => mat.unlit = true,
        Some(1) => mat.m_spec = Vec3::ZERO,
        _ => {}
    }
    let kd_file = m
        .maps
        .iter()
        .find(|x| x.mode == TextureMode::Diffuse)
        .map(|x| x.file.clone());
    for map in &m.maps {
        let mode = map.mode;
        // map_Ka equal to map_Kd is already covered by the diffuse layer
        // (which modulates ambient and diffuse).
        if mode == TextureMode::Occlusion && Some(&map.file) == kd_file.as_ref() {
            continue;
        }
        let linear = !matches!(
            mode,
            TextureMode::Diffuse | TextureMode::Specular | TextureMode::Emission
        );
        let file = m.dir.join(&map.file);
        let Some(t) = textures.get(&file, linear, map.clamp, options, &map.place) else {
            continue;
        };
        let mut layer = TextureLayer::new(t, mode);
        // OBJ's transform acts on the unflipped v: t = s·uv + o, v' = 1 − t_v.
        layer.uv = UvTransform::new(
            map.scale,
            Vec2::new(map.offset.x, 1.0 - map.scale.y - map.offset.y),
            0.0,
        );
        layer.channel = map.channel;
        match mode {
            TextureMode::Bump | TextureMode::Displacement => {
                // Heights in texture units scaled to 1% of the model's size, times -bm.
                layer.factor = map.bm * (0.01 * diag) as f32;
            }
            TextureMode::Normal => layer.factor = map.bm,
            TextureMode::Occlusion => {
                layer.channel = if map.channel == Channel::Auto {
                    Channel::Luminance
                } else {
                    map.channel
                };
            }
            TextureMode::Emission if mat.m_emi == Vec3::ZERO && m.ke.is_none() => {
                mat.m_emi = Vec3::ONE;
            }
            TextureMode::Alpha if mat.alpha_mode == AlphaMode::Opaque => {
                mat.alpha_mode = AlphaMode::Blend;
            }
            _ => {}
        }
        mat.layers.push(layer);
    }
    if mat.opacity < 1.0 {
        mat.alpha_mode = AlphaMode::Blend;
    }
    mat
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corners(n: usize) -> Vec<Corner> {
        (0..n as u32)
            .map(|v| Corner {
                v,
                vt: NONE,
                vn: NONE,
            })
            .collect()
    }

    fn area(tris: &[[usize; 3]], p: &[DVec3]) -> f64 {
        tris.iter()
            .map(|t| face_normal(p[t[0]], p[t[1]], p[t[2]]).length() / 2.0)
            .sum()
    }

    #[test]
    fn ear_clipping_keeps_a_concave_polygon_inside() {
        // An L shape (area 3) in the xz plane, counter-clockwise seen from +y.
        let p: Vec<DVec3> = [
            (2., 0.),
            (2., -1.),
            (1., -1.),
            (1., -2.),
            (0., -2.),
            (0., 0.),
        ]
        .iter()
        .map(|&(x, z)| DVec3::new(x, 0.0, z))
        .collect();
        let cs = corners(p.len());
        let n = newell(&cs, &p);
        assert!(n.y > 0.0, "{n}");
        assert!((n.length() / 2.0 - 3.0).abs() < 1e-12);
        let mut out = Vec::new();
        triangulate(&cs, &p, n, &mut out);
        assert_eq!(out.len(), 4);
        // Exact cover: the areas add up and every triangle faces +y.
        assert!((area(&out, &p) - 3.0).abs() < 1e-12);
        for t in &out {
            assert!(face_normal(p[t[0]], p[t[1]], p[t[2]]).y > 0.0, "{t:?}");
        }
    }

    #[test]
    fn map_options_and_names_with_spaces() {
        let m = parse_map(
            Path::new("a.mtl"),
            3,
            "map_Kd",
            "-s 2 3 1 -o 0.5 0.25 -clamp on -bm 0.5 my  texture.png",
            TextureMode::Diffuse,
            String::new(),
        )
        .unwrap();
        assert_eq!(m.scale, Vec2::new(2.0, 3.0));
        assert_eq!(m.offset, Vec2::new(0.5, 0.25));
        assert!(m.clamp);
        assert_eq!(m.bm, 0.5);
        assert_eq!(m.file, "my  texture.png");
        let e = parse_map(
            Path::new("a.mtl"),
            3,
            "map_Kd",
            "-zz 1 x.png",
            TextureMode::Diffuse,
            String::new(),
        )
        .unwrap_err();
        assert!(e.to_string().contains("a.mtl:line 3"), "{e}");
    }

    #[test]
    fn negative_and_zero_indices() {
        let c = corner(Path::new("m.obj"), 7, "-1/-2/-3", [4, 5, 6]).unwrap();
        assert_eq!((c.v, c.vt, c.vn), (3, 3, 3));
        let c = corner(Path::new("m.obj"), 7, "2//1", [4, 5, 6]).unwrap();
        assert_eq!((c.v, c.vt, c.vn), (1, NONE, 0));
        let e = corner(Path::new("m.obj"), 7, "0", [4, 5, 6]).unwrap_err();
        assert!(e.to_string().contains("m.obj:line 7"), "{e}");
        assert!(corner(Path::new("m.obj"), 7, "-5", [4, 0, 0]).is_err());
        assert!(corner(Path::new("m.obj"), 7, "1/2/3/4", [4, 0, 0]).is_err());
    }
}
