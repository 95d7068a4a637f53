//! MTL libraries: `newmtl` materials with their colours (`Ka`, `Kd`, `Ks`,
//! `Ke`), shininess, dissolve (`d`, `Tr`), illumination model and texture
//! maps (read by [`super::map`]), kept as written until the textures are
//! loaded.

use super::lex::{logical_lines, numbers, scene_err, split_keyword};
use super::map::{map_mode, parse_map, MapStatement};
use crate::assets::asset::AssetOptions;
use crate::assets::files::read_file;
use crate::error::Result;
use glam::Vec3;
use std::path::{Path, PathBuf};

/// A parsed MTL material before its textures are loaded.
#[derive(Default)]
pub(super) struct MtlMaterial {
    pub(super) name: String,
    pub(super) ka: Option<Vec3>,
    pub(super) kd: Option<Vec3>,
    pub(super) ks: Option<Vec3>,
    pub(super) ke: Option<Vec3>,
    pub(super) ns: Option<f32>,
    pub(super) d: Option<f32>,
    pub(super) tr: Option<f32>,
    pub(super) illum: Option<u32>,
    pub(super) maps: Vec<MapStatement>,
    /// File and line of `newmtl`, for messages.
    pub(super) place: String,
    /// The MTL file's folder: map file names are relative to it.
    pub(super) dir: PathBuf,
}

/// Reads the MTL library at `path`, appending its materials to `out`.
pub(super) fn parse_mtl(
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
        if let Some(mode) = map_mode(kw) {
            let place = format!("{}: line {line}: {kw}", path.display());
            m.maps.push(parse_map(path, line, kw, rest, mode, place)?);
            continue;
        }
        match kw {
            "Ka" => m.ka = colour(kw)?,
            "Kd" => m.kd = colour(kw)?,
            "Ks" => m.ks = colour(kw)?,
            "Ke" => m.ke = colour(kw)?,
            "Ns" => m.ns = Some(scalar(kw)?),
            "d" => {
                // `d -halo f`: the halo form is read as plain dissolve.
                let t: Vec<&str> = tokens.iter().copied().filter(|t| *t != "-halo").collect();
                m.d = Some(numbers(path, line, kw, &t, 1)?[0] as f32);
            }
            "Tr" => m.tr = Some(scalar(kw)?),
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
            }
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
            }
        }
    }
    if let Some(m) = current.take() {
        out.push(m);
    }
    Ok(())
}
