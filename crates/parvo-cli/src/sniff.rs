//! What a file given to `parvo render` is, from its name and its first
//! bytes: a scene file, a model, or a format parvo does not read. Decided
//! before the library parses it, so a PNG or an STL gets "unsupported
//! format" and the list of what is supported, not a TOML parse error.

use crate::CliError;
use std::io::Read;
use std::path::Path;

/// What `parvo render` reads, said after every refusal.
pub const SUPPORTED: &str = "parvo render reads scene files (.toml, see docs/scene-format.md) \
     and models (.obj with its .mtl, .gltf, .glb, see docs/assets.md)";

/// What the renderer makes of its input file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// A scene file (TOML), also anything that is not recognised otherwise:
    /// the scene parser then says what is wrong.
    Scene,
    /// A model (`.obj`, `.gltf`, `.glb`).
    Model,
}

/// A kind of file that is not a scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// An image format, by name.
    Image(&'static str),
    /// A 3D format parvo does not read, by name.
    Model3d(&'static str),
    /// A Wavefront material library.
    Mtl,
    /// A format parvo reads as a model, but under another extension.
    Renamed(&'static str, &'static str),
}

const IMAGE_HINT: &str = "an image is not a scene: use it as a texture in a scene file, \
     or describe it with `parvo info`";
const CONVERT_HINT: &str = "convert it to glTF (.glb) or OBJ, e.g. with Blender or assimp";

/// How many first bytes are read to tell the format.
const HEAD: u64 = 512;

/// The kind of `path` by its extension.
fn by_extension(ext: &str) -> Option<Kind> {
    use Kind::*;
    Some(match ext {
        "png" => Image("a PNG"),
        "jpg" | "jpeg" => Image("a JPEG"),
        "exr" => Image("an OpenEXR"),
        "hdr" | "pic" | "rgbe" => Image("a Radiance HDR"),
        "gif" => Image("a GIF"),
        "bmp" => Image("a BMP"),
        "tga" => Image("a TGA"),
        "tif" | "tiff" => Image("a TIFF"),
        "webp" => Image("a WebP"),
        "dds" => Image("a DDS"),
        "ktx" | "ktx2" => Image("a KTX"),
        "psd" => Image("a Photoshop"),
        "qoi" => Image("a QOI"),
        "stl" => Model3d("an STL"),
        "ply" => Model3d("a PLY"),
        "fbx" => Model3d("an FBX"),
        "dae" => Model3d("a COLLADA"),
        "3ds" => Model3d("a 3DS"),
        "blend" => Model3d("a Blender"),
        "usd" | "usda" | "usdc" | "usdz" => Model3d("a USD"),
        "abc" => Model3d("an Alembic"),
        "x3d" | "wrl" | "vrml" => Model3d("an X3D/VRML"),
        "3mf" => Model3d("a 3MF"),
        "off" => Model3d("an OFF"),
        "step" | "stp" | "iges" | "igs" => Model3d("a CAD (STEP/IGES)"),
        "mtl" => Mtl,
        _ => return None,
    })
}

/// The kind of a file from its first bytes (`head`) and its length.
fn by_content(head: &[u8], len: u64) -> Option<Kind> {
    use Kind::*;
    let starts = |m: &[u8]| head.starts_with(m);
    if starts(b"\x89PNG\r\n\x1a\n") {
        return Some(Image("a PNG"));
    }
    if starts(&[0xFF, 0xD8, 0xFF]) {
        return Some(Image("a JPEG"));
    }
    if starts(&[0x76, 0x2F, 0x31, 0x01]) {
        return Some(Image("an OpenEXR"));
    }
    if starts(b"#?RADIANCE") || starts(b"#?RGBE") {
        return Some(Image("a Radiance HDR"));
    }
    if starts(b"GIF87a") || starts(b"GIF89a") {
        return Some(Image("a GIF"));
    }
    if starts(b"II*\0") || starts(b"MM\0*") {
        return Some(Image("a TIFF"));
    }
    if starts(b"RIFF") && head.get(8..12) == Some(b"WEBP") {
        return Some(Image("a WebP"));
    }
    if starts(b"qoif") {
        return Some(Image("a QOI"));
    }
    if starts(b"DDS ") {
        return Some(Image("a DDS"));
    }
    if starts(b"\xABKTX") {
        return Some(Image("a KTX"));
    }
    if starts(b"8BPS") {
        return Some(Image("a Photoshop"));
    }
    // BMP: "BM" and the file size in the header.
    if starts(b"BM") && head.len() >= 6 && u32_le(&head[2..6]) as u64 == len {
        return Some(Image("a BMP"));
    }
    if starts(b"glTF") {
        return Some(Renamed("a binary glTF", ".glb"));
    }
    if starts(b"Kaydara FBX Binary") || starts(b"; FBX") {
        return Some(Model3d("an FBX"));
    }
    if starts(b"ply\n") || starts(b"ply\r\n") {
        return Some(Model3d("a PLY"));
    }
    if starts(b"BLENDER") {
        return Some(Model3d("a Blender"));
    }
    if starts(b"PXR-USDC") || starts(b"#usda") {
        return Some(Model3d("a USD"));
    }
    // Binary STL: an 80-byte header, a triangle count, 50 bytes a triangle.
    if head.len() >= 84 && 84 + 50 * u32_le(&head[80..84]) as u64 == len {
        return Some(Model3d("a binary STL"));
    }
    let text = String::from_utf8_lossy(head.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(head));
    let body = text.trim_start();
    if body.starts_with("solid") && (text.contains("facet") || text.contains("endsolid")) {
        return Some(Model3d("an ASCII STL"));
    }
    if (body.starts_with("<?xml") || body.starts_with('<')) && text.contains("COLLADA") {
        return Some(Model3d("a COLLADA"));
    }
    if body.starts_with('{') && text.contains("\"asset\"") {
        return Some(Renamed("a glTF (JSON)", ".gltf"));
    }
    // The first line that is not blank or a comment: OBJ and MTL statements
    // have no `=`, TOML keys and tables always do or start with `[`.
    let first = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))?;
    if first.contains('=') || first.starts_with('[') {
        return None;
    }
    let keyword = first.split_whitespace().next()?;
    match keyword {
        "newmtl" => Some(Mtl),
        "v" | "vt" | "vn" | "f" | "o" | "g" | "s" | "mtllib" | "usemtl" => {
            Some(Renamed("a Wavefront OBJ", ".obj"))
        }
        _ => None,
    }
}

fn u32_le(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}

/// The message for a file of `kind`.
fn refusal(path: &Path, kind: Kind) -> CliError {
    let p = path.display();
    CliError::Msg(match kind {
        Kind::Image(name) => {
            format!("{p}: unsupported format: {name} image ({IMAGE_HINT}); {SUPPORTED}")
        }
        Kind::Model3d(name) => {
            format!("{p}: unsupported format: {name} model ({CONVERT_HINT}); {SUPPORTED}")
        }
        Kind::Mtl => format!(
            "{p}: unsupported format: a Wavefront material library (.mtl) is read through the \
             .obj that names it with `mtllib`: render the .obj; {SUPPORTED}"
        ),
        Kind::Renamed(name, ext) => format!(
            "{p}: {name} model, but its name does not end in {ext}: models are told by their \
             extension, rename it to {ext}; {SUPPORTED}"
        ),
    })
}

/// Decides what `path` is. Files that cannot be read here (missing, a
/// folder, a device) are left to the loaders, which say what is wrong.
pub fn classify(path: &Path) -> Result<Input, CliError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let model_ext = matches!(ext.as_str(), "obj" | "gltf" | "glb");
    let fallback = if model_ext {
        Input::Model
    } else {
        Input::Scene
    };
    let Ok(meta) = std::fs::metadata(path) else {
        return Ok(fallback);
    };
    if !meta.is_file() {
        return Ok(fallback);
    }
    let mut head = Vec::with_capacity(HEAD as usize);
    if let Ok(f) = std::fs::File::open(path) {
        let _ = f.take(HEAD).read_to_end(&mut head);
    }
    match by_content(&head, meta.len()) {
        // Content in a format parvo reads, under that format's extension.
        Some(Kind::Renamed(_, ".obj")) if ext == "obj" => Ok(Input::Model),
        Some(Kind::Renamed(_, ".glb" | ".gltf")) if ext == "glb" || ext == "gltf" => {
            Ok(Input::Model)
        }
        Some(kind) => Err(refusal(path, kind)),
        None if model_ext => Ok(Input::Model),
        None => match by_extension(&ext) {
            Some(kind) => Err(refusal(path, kind)),
            None => Ok(Input::Scene),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn magic_numbers_name_the_format() {
        let png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR";
        assert_eq!(by_content(png, 100), Some(Kind::Image("a PNG")));
        assert_eq!(
            by_content(&[0xFF, 0xD8, 0xFF, 0xE0], 4),
            Some(Kind::Image("a JPEG"))
        );
        assert_eq!(
            by_content(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n", 40),
            Some(Kind::Image("a Radiance HDR"))
        );
        assert_eq!(
            by_content(b"ply\nformat ascii 1.0\n", 20),
            Some(Kind::Model3d("a PLY"))
        );
        assert_eq!(
            by_content(b"Kaydara FBX Binary  \0\x1a\0", 100),
            Some(Kind::Model3d("an FBX"))
        );
        assert_eq!(
            by_content(b"solid cube\n facet normal 0 0 1\n", 40),
            Some(Kind::Model3d("an ASCII STL"))
        );
        let mut stl = vec![0u8; 84 + 50];
        stl[80] = 1;
        assert_eq!(by_content(&stl, 134), Some(Kind::Model3d("a binary STL")));
        assert_eq!(by_content(&stl, 135), None);
        assert_eq!(
            by_content(b"# made by hand\nnewmtl red\nKd 1 0 0\n", 40),
            Some(Kind::Mtl)
        );
        assert_eq!(
            by_content(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", 40),
            Some(Kind::Renamed("a Wavefront OBJ", ".obj"))
        );
    }

    #[test]
    fn scene_files_are_not_mistaken() {
        for text in [
            "[image]\nwidth = 32\n",
            "# a scene\nsolid = 1\n",
            "v = 3\n",
            "",
            "[[[ not toml",
        ] {
            assert_eq!(
                by_content(text.as_bytes(), text.len() as u64),
                None,
                "{text}"
            );
        }
    }
}
