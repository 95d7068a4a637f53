//! Small model files the tests write themselves, so that they run on a bare
//! clone: OBJ/MTL text, glTF with its buffer embedded in base64, GLB built
//! here (header, JSON chunk, BIN chunk), and PNG/JPEG textures encoded with
//! the `image` crate. The library and the CLI tests share this file (the
//! CLI's common module includes it by path).

use std::fmt::Write as _;
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// A triangle mesh as the fixtures write it: one position, normal and uv
/// per corner (uvs in glTF's convention, v down from the image's top row).
#[derive(Clone, Debug)]
pub struct FixtureMesh {
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
    pub uvs: Vec<[f32; 2]>,
    pub indices: Vec<[u16; 3]>,
}

/// The faces of a box: (outward normal, u axis, v axis), u × v = normal.
const BOX_FACES: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
    ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]),
    ([-1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
    ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]),
    ([0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
    ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
    ([0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
];

/// Columns and rows of tiles in [`atlas`].
pub const ATLAS_TILES: (u32, u32) = (4, 2);

/// A box centred at the origin with half sizes `half`: 6 faces in the
/// order +x, −x, +y, −y, +z, −z, 4 corners and 2 counter-clockwise
/// triangles a face (24 vertices, 12 triangles); face k shows tile k of
/// [`atlas`].
pub fn box_mesh(half: [f32; 3]) -> FixtureMesh {
    let mut m = FixtureMesh {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        indices: Vec::new(),
    };
    let (cols, rows) = (ATLAS_TILES.0 as f32, ATLAS_TILES.1 as f32);
    for (k, (n, u, v)) in BOX_FACES.iter().enumerate() {
        let first = m.positions.len() as u16;
        let (col, row) = (
            (k as u32 % ATLAS_TILES.0) as f32,
            (k as u32 / ATLAS_TILES.0) as f32,
        );
        for (s, t) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            let p: [f32; 3] = std::array::from_fn(|i| (n[i] + s * u[i] + t * v[i]) * half[i]);
            m.positions.push(p);
            m.normals.push(*n);
            m.uvs.push([
                (col + (s + 1.0) / 2.0) / cols,
                (row + (1.0 - t) / 2.0) / rows,
            ]);
        }
        m.indices.push([first, first + 1, first + 2]);
        m.indices.push([first, first + 2, first + 3]);
    }
    m
}

/// The colours of the atlas tiles, one a face of [`box_mesh`] (and two spare).
pub const TILE_COLOURS: [[u8; 3]; 8] = [
    [230, 40, 40],
    [40, 200, 60],
    [50, 80, 230],
    [240, 220, 40],
    [220, 50, 220],
    [40, 220, 220],
    [250, 140, 30],
    [240, 240, 240],
];

/// A `4 t x 2 t` RGBA atlas of 8 tiles, each a 4 x 4 checker of its
/// [`TILE_COLOURS`] entry and a third of it, alpha 255.
pub fn atlas(t: u32) -> image::RgbaImage {
    image::RgbaImage::from_fn(ATLAS_TILES.0 * t, ATLAS_TILES.1 * t, |x, y| {
        let c = TILE_COLOURS[((y / t) * ATLAS_TILES.0 + x / t) as usize];
        let dark = ((x * 4 / t) + (y * 4 / t)) % 2 == 1;
        let [r, g, b] = c.map(|v| if dark { v / 3 } else { v });
        image::Rgba([r, g, b, 255])
    })
}

/// `img` encoded as PNG.
pub fn png(img: &image::RgbaImage) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png).unwrap();
    out.into_inner()
}

/// `img` without its alpha, encoded as JPEG (quality 90).
pub fn jpeg(img: &image::RgbaImage) -> Vec<u8> {
    let rgb = image::DynamicImage::ImageRgba8(img.clone()).to_rgb8();
    let mut out = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, 90)
        .encode_image(&rgb)
        .unwrap();
    out
}

/// Writes `bytes` to `dir/name` (creating folders) and returns the path.
pub fn write_file(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Standard base64 with padding (RFC 4648).
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::new();
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for k in 0..4 {
            if k <= c.len() {
                s.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// How an OBJ file is written from a [`FixtureMesh`].
pub struct ObjStyle<'a> {
    /// Text before the vertex statements (`mtllib`, comments, `o`).
    pub header: &'a str,
    /// `usemtl NAME` before face k (k counts quads when `quads`).
    pub materials: &'a [(usize, &'a str)],
    /// One `f` of 4 corners per pair of triangles (the box's faces).
    pub quads: bool,
    /// Length of the written normals (exporters write them unnormalised).
    pub normal_scale: f32,
}

/// The OBJ text of `mesh`: positions, uvs (v up, as OBJ has it) and normals
/// each written once and shared by index, like exporters do.
pub fn obj_text(mesh: &FixtureMesh, style: &ObjStyle) -> String {
    fn index<T: PartialEq + Copy>(list: &mut Vec<T>, x: T) -> usize {
        list.iter().position(|y| *y == x).unwrap_or_else(|| {
            list.push(x);
            list.len() - 1
        }) + 1
    }
    let (mut v, mut vt, mut vn) = (Vec::new(), Vec::new(), Vec::new());
    let corners: Vec<String> = (0..mesh.positions.len())
        .map(|i| {
            let [nx, ny, nz] = mesh.normals[i].map(|c| c * style.normal_scale);
            let [u, w] = mesh.uvs[i];
            let a = index(&mut v, mesh.positions[i]);
            let b = index(&mut vt, [u, 1.0 - w]);
            let c = index(&mut vn, [nx, ny, nz]);
            format!("{a}/{b}/{c}")
        })
        .collect();
    let mut s = style.header.to_string();
    for p in &v {
        writeln!(s, "v {} {} {}", p[0], p[1], p[2]).unwrap();
    }
    for t in &vt {
        writeln!(s, "vt {} {}", t[0], t[1]).unwrap();
    }
    for n in &vn {
        writeln!(s, "vn {} {} {}", n[0], n[1], n[2]).unwrap();
    }
    let faces: Vec<Vec<u16>> = if style.quads {
        mesh.indices
            .chunks(2)
            .map(|t| vec![t[0][0], t[0][1], t[0][2], t[1][2]])
            .collect()
    } else {
        mesh.indices.iter().map(|t| t.to_vec()).collect()
    };
    for (k, f) in faces.iter().enumerate() {
        for (_, name) in style.materials.iter().filter(|(at, _)| *at == k) {
            writeln!(s, "usemtl {name}").unwrap();
        }
        let f: Vec<&str> = f.iter().map(|&i| corners[i as usize].as_str()).collect();
        writeln!(s, "f {}", f.join(" ")).unwrap();
    }
    s
}

/// A glTF document under construction: one binary buffer with its views
/// and accessors, to which the caller adds the other members as JSON text.
#[derive(Default)]
pub struct GltfBuilder {
    bin: Vec<u8>,
    views: Vec<String>,
    accessors: Vec<String>,
}

impl GltfBuilder {
    /// A buffer view of `bytes` (4-byte aligned); its index.
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views.push(format!(
            r#"{{"buffer": 0, "byteOffset": {}, "byteLength": {}}}"#,
            self.bin.len(),
            bytes.len()
        ));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// An accessor of `n`-component float vectors; its index. `bounds`
    /// adds min and max (required for POSITION).
    pub fn floats(&mut self, data: &[f32], n: usize, bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let kind = ["SCALAR", "VEC2", "VEC3", "VEC4"][n - 1];
        let mut a = format!(
            r#"{{"bufferView": {view}, "componentType": 5126, "count": {}, "type": "{kind}""#,
            data.len() / n
        );
        if bounds {
            let fold = |f: fn(f32, f32) -> f32, init: f32| -> Vec<String> {
                (0..n)
                    .map(|i| {
                        let x = data.iter().skip(i).step_by(n).fold(init, |a, &b| f(a, b));
                        format!("{x:?}")
                    })
                    .collect()
            };
            write!(
                a,
                r#", "min": [{}], "max": [{}]"#,
                fold(f32::min, f32::INFINITY).join(", "),
                fold(f32::max, f32::NEG_INFINITY).join(", ")
            )
            .unwrap();
        }
        self.accessors.push(a + "}");
        self.accessors.len() - 1
    }

    /// The attributes and indices of a primitive drawing `mesh`, as JSON
    /// members (`"attributes": {...}, "indices": k`).
    pub fn primitive(&mut self, mesh: &FixtureMesh) -> String {
        let pos = self.floats(mesh.positions.as_flattened(), 3, true);
        let nrm = self.floats(mesh.normals.as_flattened(), 3, false);
        let uv = self.floats(mesh.uvs.as_flattened(), 2, false);
        let idx: Vec<u8> = mesh
            .indices
            .as_flattened()
            .iter()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let view = self.view(&idx);
        self.accessors.push(format!(
            r#"{{"bufferView": {view}, "componentType": 5123, "count": {}, "type": "SCALAR"}}"#,
            mesh.indices.len() * 3
        ));
        format!(
            r#""attributes": {{"POSITION": {pos}, "NORMAL": {nrm}, "TEXCOORD_0": {uv}}}, "indices": {}"#,
            self.accessors.len() - 1
        )
    }

    /// An accessor of unsigned 16-bit indices; its index.
    pub fn indices(&mut self, idx: &[u16]) -> usize {
        let bytes: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.accessors.push(format!(
            r#"{{"bufferView": {view}, "componentType": 5123, "count": {}, "type": "SCALAR"}}"#,
            idx.len()
        ));
        self.accessors.len() - 1
    }

    /// An entry of `images` holding `png` in a buffer view, named `name`.
    pub fn png_image(&mut self, png: &[u8], name: &str) -> String {
        let view = self.view(png);
        format!(r#"{{"bufferView": {view}, "mimeType": "image/png", "name": "{name}"}}"#)
    }

    /// Writes the document to `path`: a GLB (JSON and BIN chunks) when the
    /// name ends in `.glb`, else a `.gltf` with the buffer embedded as a
    /// base64 data URI. `members` are the other top-level JSON members
    /// (scenes, nodes, meshes, materials, ...), without a trailing comma.
    pub fn write(self, path: &Path, members: &str) -> PathBuf {
        let glb = path.extension().is_some_and(|e| e == "glb");
        let uri = if glb {
            String::new()
        } else {
            format!(
                r#", "uri": "data:application/octet-stream;base64,{}""#,
                base64(&self.bin)
            )
        };
        let json = format!(
            "{{\"asset\": {{\"version\": \"2.0\", \"generator\": \"parvo tests\"}},\n{members},\n\
             \"accessors\": [{}],\n\"bufferViews\": [{}],\n\"buffers\": [{{\"byteLength\": {}{uri}}}]}}\n",
            self.accessors.join(",\n "),
            self.views.join(",\n "),
            self.bin.len()
        );
        let bytes = if glb {
            glb_bytes(&json, &self.bin)
        } else {
            json.into_bytes()
        };
        write_file(
            path.parent().unwrap(),
            &path.file_name().unwrap().to_string_lossy(),
            bytes,
        )
    }
}

/// A binary glTF (GLB 2): the 12-byte header, the JSON chunk padded with
/// spaces and the BIN chunk padded with zeros to 4 bytes.
pub fn glb_bytes(json: &str, bin: &[u8]) -> Vec<u8> {
    let pad = |mut v: Vec<u8>, with: u8| {
        while !v.len().is_multiple_of(4) {
            v.push(with);
        }
        v
    };
    let json = pad(json.as_bytes().to_vec(), b' ');
    let bin = pad(bin.to_vec(), 0);
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    for (chunk, kind) in [(&json, b"JSON"), (&bin, b"BIN\0")] {
        out.extend((chunk.len() as u32).to_le_bytes());
        out.extend(kind);
        out.extend(chunk.iter());
    }
    out
}

/// A textured unit cube (half size 1/2) as `path` (`.glb` or `.gltf`, see
/// [`GltfBuilder::write`]): one material `atlas` whose base colour is a
/// 32 x 16 [`atlas`] PNG named `atlas.png`, every face a different colour
/// (so that every view differs); with `camera`, a perspective camera at
/// (0, 0, 4) looking down −z at it.
pub fn textured_cube_gltf(path: &Path, camera: bool) -> PathBuf {
    let mut g = GltfBuilder::default();
    let prim = g.primitive(&box_mesh([0.5; 3]));
    let image = g.png_image(&png(&atlas(8)), "atlas.png");
    let (camera_node, cameras) = if camera {
        (
            r#", {"name": "camera", "translation": [0, 0, 4], "camera": 0}"#,
            r#""cameras": [{"type": "perspective", "perspective": {"yfov": 0.7, "znear": 0.1, "zfar": 100}}],"#,
        )
    } else {
        ("", "")
    };
    let nodes = if camera { "[0, 1]" } else { "[0]" };
    let members = format!(
        r#""scene": 0,
"scenes": [{{"nodes": {nodes}}}],
"nodes": [{{"name": "cube", "mesh": 0}}{camera_node}],
{cameras}
"meshes": [{{"name": "cube", "primitives": [{{{prim}, "material": 0}}]}}],
"materials": [{{"name": "atlas", "pbrMetallicRoughness": {{"baseColorTexture": {{"index": 0}}, "metallicFactor": 0, "roughnessFactor": 0.6}}}}],
"textures": [{{"source": 0}}],
"images": [{image}]"#
    );
    g.write(path, &members)
}

/// A textured cube (half size 1/2) the way Meshlab writes one, in `dir`:
/// `cube.obj` triangles with normals 2π long, `cube.obj.mtl` holding
/// material `a-textured-material` (`Tr 1`, `Ns 0`, `illum 2`) whose
/// `map_Kd` is `cube uv.jpg` (a name with a space), a JPEG [`atlas`].
pub fn textured_cube_obj(dir: &Path) -> PathBuf {
    write_file(dir, "cube uv.jpg", jpeg(&atlas(16)));
    write_file(
        dir,
        "cube.obj.mtl",
        "# written by the parvo tests\n\nnewmtl\ta-textured-material\t\n\
         Ka 0.2 0.2 0.2\nKd 1 1 1\nKs 1 1 1\nTr 1.000000\nillum 2\nNs 0.000000\n\
         map_Kd cube uv.jpg\n",
    );
    let text = obj_text(
        &box_mesh([0.5; 3]),
        &ObjStyle {
            header: "# a textured cube\nmtllib ./cube.obj.mtl\n",
            materials: &[(0, "a-textured-material")],
            quads: false,
            normal_scale: std::f32::consts::TAU,
        },
    );
    write_file(dir, "cube.obj", text)
}

/// The two-material box of a Blender export, in `dir`: `box.obj` with six
/// quads of half size 1 with flat normals (`s off`), four in `Material` and
/// two in `SecondMaterial`, and `box.mtl` (Ns 323.999994, Ka 1, Kd 0.8,
/// Ks 0.5, Ke 0, d 1, no textures).
pub fn two_material_box_obj(dir: &Path) -> PathBuf {
    let mtl = |name: &str| {
        format!(
            "newmtl {name}\nNs 323.999994\nKa 1.000000 1.000000 1.000000\n\
             Kd 0.800000 0.800000 0.800000\nKs 0.500000 0.500000 0.500000\n\
             Ke 0.000000 0.000000 0.000000\nNi 1.450000\nd 1.000000\nillum 2\n"
        )
    };
    write_file(
        dir,
        "box.mtl",
        format!(
            "# Blender-style MTL\n# Material Count: 2\n\n{}\n{}",
            mtl("Material"),
            mtl("SecondMaterial")
        ),
    );
    let text = obj_text(
        &box_mesh([1.0; 3]),
        &ObjStyle {
            header: "# Blender-style OBJ\nmtllib box.mtl\no Cube\ns off\n",
            materials: &[(0, "Material"), (4, "SecondMaterial")],
            quads: true,
            normal_scale: 1.0,
        },
    );
    write_file(dir, "box.obj", text)
}

/// Broken OBJ files of the kinds found in the wild (and in
/// `../shared/assets/bad`, under the same names, with the same material,
/// group and library names): no face at all, an `f` inside a group name,
/// a pentagon and a missing MTL, a two-corner face on line 9, and vertices
/// in one group with the face in another under an unknown material.
pub const BAD_OBJS: [(&str, &str); 5] = [
    ("empty.obj", "# nothing but a comment\n"),
    ("face_in_group_name.obj", "g left f right\nv 1.5 2.5 3.5"),
    (
        "polygonfaces.obj",
        "mtllib surface.mtl\n\no pentagon\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv 0 1.5 0.5\n\
         v -1 1 0\nusemtl Material\nf 1// 2// 3// 4// 5//\n",
    ),
    (
        "notenoughindices.obj",
        "mtllib surface.mtl\n\no sheet\nv -2 0 2\nv 2 0 2\nv 2 2 2\nusemtl Material\ns 1\n\
         f 1// 2//\nf 1// 2// 3//\n",
    ),
    (
        "obj_with_no_face_in_chunk.obj",
        "g group1\nv 0 0 0\nv 2 0 0\nv 0 2 1\n\ng group2\nusemtl mat-1\nf 1 2 3",
    ),
];

/// Writes [`BAD_OBJS`] into `dir`; returns `dir`.
pub fn bad_objs(dir: &Path) -> PathBuf {
    for (name, text) in BAD_OBJS {
        write_file(dir, name, text);
    }
    dir.to_path_buf()
}
