//! MTL texture maps: the map statements and their options (`-s`, `-o`,
//! `-clamp`, `-bm`, `-imfchan`; the others are read and ignored), the file
//! name being the rest of the line.

use super::lex::scene_err;
use crate::error::Result;
use crate::material::{Channel, TextureMode};
use glam::Vec2;
use std::path::Path;

/// A map statement as written.
#[derive(Debug)]
pub(super) struct MapStatement {
    pub(super) mode: TextureMode,
    pub(super) file: String,
    pub(super) scale: Vec2,
    pub(super) offset: Vec2,
    pub(super) clamp: bool,
    pub(super) bm: f32,
    pub(super) channel: Channel,
    /// "mtl line N: map_Kd", for messages.
    pub(super) place: String,
}

/// The texture mode of a map statement (`map_Kd`, `bump`, `norm`, ...), or
/// `None` for other statements.
pub(super) fn map_mode(kw: &str) -> Option<TextureMode> {
    match kw {
        "map_Kd" => Some(TextureMode::Diffuse),
        "map_Ka" => Some(TextureMode::Occlusion),
        "map_Ks" => Some(TextureMode::Specular),
        "map_Ns" => Some(TextureMode::Shininess),
        "map_d" => Some(TextureMode::Alpha),
        "map_bump" | "bump" | "map_Bump" => Some(TextureMode::Bump),
        "disp" | "map_disp" => Some(TextureMode::Displacement),
        "norm" | "map_norm" | "map_Kn" => Some(TextureMode::Normal),
        "map_Ke" => Some(TextureMode::Emission),
        _ => None,
    }
}

/// A map statement: options, then the file name (the rest of the line, so
/// names may hold spaces).
pub(super) fn parse_map(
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
