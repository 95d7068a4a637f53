//! The OBJ statements: vertex data (`v`, `vt`, `vn`), faces as corner
//! lists with resolved indices, parts by `o`/`g` and `usemtl`, smoothing
//! groups (`s`) and the `mtllib` libraries; what parvo does not draw is
//! counted and reported as warnings.

use super::lex::{logical_lines, numbers, scene_err, split_keyword};
use super::mtl::{parse_mtl, MtlMaterial};
use crate::assets::asset::{Asset, AssetOptions};
use crate::assets::files::file_name;
use crate::error::{Error, Result};
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use std::path::Path;

/// One corner of a face: position, uv and normal indices (resolved, 0-based;
/// `NONE` when absent).
#[derive(Clone, Copy, Debug)]
pub(super) struct Corner {
    pub(super) v: u32,
    pub(super) vt: u32,
    pub(super) vn: u32,
}

/// An absent uv or normal index.
pub(super) const NONE: u32 = u32::MAX;

/// A uv or normal index that points before the first one (a negative
/// index too large), or past any count: always out of range.
const BEFORE_FIRST: u32 = u32::MAX - 1;

/// A face: its corners in the file's corner list, its smoothing group, the
/// part it belongs to and its line.
pub(super) struct Face {
    /// Range into the corner list.
    pub(super) start: usize,
    pub(super) len: usize,
    pub(super) smoothing: u32,
    pub(super) part: usize,
    pub(super) line: usize,
}

/// An OBJ file as read, its indices checked.
pub(super) struct ObjFile {
    pub(super) positions: Vec<DVec3>,
    pub(super) uvs: Vec<DVec2>,
    pub(super) normals: Vec<DVec3>,
    pub(super) corners: Vec<Corner>,
    pub(super) faces: Vec<Face>,
    /// (name, `usemtl` material) of each part, in the order first used.
    pub(super) parts: Vec<(String, Option<String>)>,
    /// The materials of the `mtllib` libraries, in order.
    pub(super) mtls: Vec<MtlMaterial>,
    /// The file has smoothing groups (`s`): they, not the angle, join normals.
    pub(super) any_smoothing: bool,
}

impl ObjFile {
    /// The corners of face `f`.
    pub(super) fn face_corners(&self, f: &Face) -> &[Corner] {
        &self.corners[f.start..f.start + f.len]
    }
}

/// Reads the statements of the OBJ `text` (from `path`); the `mtllib`
/// libraries too when `with_materials`. Warnings and the files read go to
/// `asset`.
pub(super) fn parse(
    path: &Path,
    text: &str,
    options: &AssetOptions,
    with_materials: bool,
    asset: &mut Asset,
) -> Result<ObjFile> {
    let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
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
    // The first `v` line whose columns after x y z hold a non-number.
    let mut bad_extra: Option<(usize, String)> = None;

    for (line, content) in logical_lines(text) {
        let Some((kw, rest)) = split_keyword(&content) else {
            continue;
        };
        let tokens: Vec<&str> = rest.split_whitespace().collect();
        match kw {
            "v" => {
                let (xyz, extra) = tokens.split_at(tokens.len().min(3));
                let n = numbers(path, line, "v", xyz, 3)?;
                positions.push(DVec3::new(n[0], n[1], n[2]));
                // `v x y z [w]` or `v x y z r g b`: the columns after the
                // position are not used, so a bad value there is a warning.
                if bad_extra.is_none() {
                    if let Some(t) = extra
                        .iter()
                        .find(|t| !t.parse::<f64>().is_ok_and(f64::is_finite))
                    {
                        bad_extra = Some((line, t.to_string()));
                    }
                }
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
    if let Some((line, t)) = bad_extra {
        asset.warnings.push(format!(
            "{}: line {line}: `v` has `{t}` after its position (a vertex colour or weight, which parvo does not use); ignored",
            path.display()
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
    // are resolved against the totals. A position index past the end is an
    // error; a texture coordinate or normal index past the end (an exporter
    // bug seen in the wild) drops that attribute for the whole file, with
    // one warning.
    let mut bad_uv: Option<(usize, u32)> = None;
    let mut bad_normal: Option<(usize, u32)> = None;
    for f in &faces {
        for c in &corners[f.start..f.start + f.len] {
            if c.v as usize >= positions.len() {
                return Err(scene_err(
                    path,
                    f.line,
                    format!(
                        "face refers to vertex {}, but the file defines only {}",
                        c.v as u64 + 1,
                        positions.len()
                    ),
                ));
            }
            if c.vt != NONE && c.vt as usize >= uvs.len() && bad_uv.is_none() {
                bad_uv = Some((f.line, c.vt));
            }
            if c.vn != NONE && c.vn as usize >= normals.len() && bad_normal.is_none() {
                bad_normal = Some((f.line, c.vn));
            }
        }
    }
    let dropped = |bad: Option<(usize, u32)>, what: &str, n: usize, instead: &str| {
        bad.map(|(line, i)| {
            let refers = if i == BEFORE_FIRST {
                format!("a {what} before the first")
            } else {
                format!("{what} {}", i as u64 + 1)
            };
            format!(
                "{}: line {line}: a face refers to {refers}, but the file defines {n}: the file's {what}s are ignored ({instead})",
                path.display()
            )
        })
    };
    if let Some(w) = dropped(
        bad_uv,
        "texture coordinate",
        uvs.len(),
        "textures sample at (0, 0)",
    ) {
        asset.warnings.push(w);
        corners.iter_mut().for_each(|c| c.vt = NONE);
    }
    if let Some(w) = dropped(
        bad_normal,
        "normal",
        normals.len(),
        "normals are computed from the faces",
    ) {
        asset.warnings.push(w);
        corners.iter_mut().for_each(|c| c.vn = NONE);
    }
    Ok(ObjFile {
        positions,
        uvs,
        normals,
        corners,
        faces,
        parts,
        mtls,
        any_smoothing,
    })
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
        if k > 0 && (resolved < 0 || resolved >= BEFORE_FIRST as i64) {
            // Checked with the totals in `parse`: the attribute is dropped.
            *slot = BEFORE_FIRST;
            continue;
        }
        if resolved < 0 || resolved >= BEFORE_FIRST as i64 {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_and_zero_indices() {
        let c = corner(Path::new("m.obj"), 7, "-1/-2/-3", [4, 5, 6]).unwrap();
        assert_eq!((c.v, c.vt, c.vn), (3, 3, 3));
        let c = corner(Path::new("m.obj"), 7, "2//1", [4, 5, 6]).unwrap();
        assert_eq!((c.v, c.vt, c.vn), (1, NONE, 0));
        let e = corner(Path::new("m.obj"), 7, "0", [4, 5, 6]).unwrap_err();
        assert!(e.to_string().contains("m.obj:line 7"), "{e}");
        assert!(corner(Path::new("m.obj"), 7, "-5", [4, 0, 0]).is_err());
        // A uv or normal before the first: marked, dropped later with a warning.
        let c = corner(Path::new("m.obj"), 7, "1/-9/-9", [4, 1, 1]).unwrap();
        assert_eq!((c.vt, c.vn), (BEFORE_FIRST, BEFORE_FIRST));
        assert!(corner(Path::new("m.obj"), 7, "1/2/3/4", [4, 0, 0]).is_err());
    }
}
