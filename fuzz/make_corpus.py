#!/usr/bin/env python3
"""Writes the seed corpus of the fuzz targets (fuzz/corpus/<target>/).

Seeds are tiny files written here, plus the repository's own scenes with
their file references pointed at the scratch files the harness provides
(t.png, m.obj). Nothing is copied from /work/shared/assets.
Run from anywhere: python3 fuzz/make_corpus.py (needs Pillow for JPEG).
"""

import io
import json
import pathlib
import re
import struct
import zlib

ROOT = pathlib.Path(__file__).resolve().parent
REPO = ROOT.parent
CORPUS = ROOT / "corpus"


def put(target, name, data):
    d = CORPUS / target
    d.mkdir(parents=True, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    (d / name).write_bytes(data)


# -- scene_toml: the repository's scenes, files redirected to the scratch ones
for p in sorted((REPO / "scenes").rglob("*.toml")):
    text = p.read_text()
    text = re.sub(r'file = "[^"]*\.(png|jpg|exr|hdr)"', 'file = "t.png"', text)
    text = re.sub(r'file = "[^"]*\.obj"', 'file = "m.obj"', text)
    name = str(p.relative_to(REPO / "scenes")).replace("/", "_")
    put("scene_toml", name, text)

put("scene_toml", "inline_mesh.toml", """
[image]
width = 8
height = 8
[materials.m]
m_diff = [0.5, 0.5, 0.5]
layers = [{ texture = "t", mode = "modulate" }]
[textures.t]
file = "t.png"
filter = "ewa"
[[objects]]
material = "m"
mesh = { positions = [[0,0,0],[1,0,0],[0,1,0]], uvs = [[0,0],[1,0],[0,1]], indices = [[0,1,2]] }
[[objects]]
file = "m.obj"
translate = [0, 0, -1]
[[lights]]
kind = "spot"
position = [0, 0, 4]
spot_direction = [0, 0, -1]
cutoff = 30
projector = { texture = "t", fov_y = 40 }
""")
put("scene_toml", "pattern_displace.toml", """
[textures.p]
pattern = { kind = "bricks", size = 32, cells = 4, line = 1 }
[materials.d]
tessellation = { edge_length = 0.5, space = "world", max_triangles = 2000 }
layers = [{ texture = "p", mode = "displacement", factor = 0.1 }, { texture = "p", mode = "normal" }]
[[objects]]
material = "d"
torus = { major_radius = 1, minor_radius = 0.3, slices = 8, sides = 6 }
[[lights]]
kind = "directional"
direction = [0, -1, -1]
""")

# -- obj: tiny OBJ files; bytes after the first NUL are m.mtl
MTL = """newmtl red
Kd 0.8 0.1 0.1
Ks 0.5 0.5 0.5
Ns 32
d 0.8
map_Kd -s 2 2 1 t.png
map_bump -bm 0.5 t.png
newmtl cut
Kd 1 1 1
map_d t.png
"""
put("obj", "triangle_mtl.obj", "mtllib m.mtl\nusemtl red\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n\0" + MTL)
put("obj", "quad_groups.obj", """o a
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
g front
s 1
f 1 2 3 4
g back
s off
usemtl missing
f -1 -2 -3
""")
put("obj", "concave_neg.obj", "v 0 0 0\nv 2 0 0\nv 2 2 0\nv 1 0.5 0\nv 0 2 0\nf 1 2 3 4 5\nf -5 -4 -3\nl 1 2\np 3\n")
put("obj", "continued_line.obj", "v 0 0 0 \\\n 1\nv 1 0 0 1\nv 0 1 0 1\nvn 0 0 1\nf 1//1 2//1 3//1\n")
put("obj", "two_mtl.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nusemtl red\nf 1 2 3\nusemtl cut\nf 2 4 3\n\0" + MTL)

# -- gltf: a triangle with an index buffer, as .gltf + b.bin, data URI and .glb
positions = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
normals = struct.pack("<9f", 0, 0, 1, 0, 0, 1, 0, 0, 1)
uvs = struct.pack("<6f", 0, 0, 1, 0, 0, 1)
indices = struct.pack("<3H", 0, 1, 2) + b"\0\0"
blob = positions + normals + uvs + indices


def gltf_doc(uri, with_texture=True):
    n = len(blob)
    doc = {
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": [0, 0, 0], "children": [1]}, {"camera": 0, "translation": [0, 0, 3]}],
        "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1, "zfar": 10}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": 3, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1, 0.5, 0.2, 1], "metallicFactor": 0.2, "roughnessFactor": 0.6}, "alphaMode": "MASK", "alphaCutoff": 0.4, "doubleSided": True}],
        "buffers": [{"byteLength": n} if uri is None else {"byteLength": n, "uri": uri}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 36},
            {"buffer": 0, "byteOffset": 36, "byteLength": 36},
            {"buffer": 0, "byteOffset": 72, "byteLength": 24},
            {"buffer": 0, "byteOffset": 96, "byteLength": 6},
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
            {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR"},
        ],
    }
    if with_texture:
        doc["images"] = [{"uri": "t.png"}]
        doc["samplers"] = [{"wrapS": 33648, "magFilter": 9729}]
        doc["textures"] = [{"source": 0, "sampler": 0}]
        doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    return doc


put("gltf", "triangle_bin.gltf", json.dumps(gltf_doc("b.bin")).encode() + b"\0" + blob)
import base64

put("gltf", "triangle_datauri.gltf", json.dumps(gltf_doc("data:application/octet-stream;base64," + base64.b64encode(blob).decode(), with_texture=False)))
doc = json.dumps(gltf_doc(None, with_texture=False)).encode()
doc += b" " * (-len(doc) % 4)
glb_bin = blob + b"\0" * (-len(blob) % 4)
glb = b"glTF" + struct.pack("<II", 2, 12 + 8 + len(doc) + 8 + len(glb_bin))
glb += struct.pack("<I", len(doc)) + b"JSON" + doc + struct.pack("<I", len(glb_bin)) + b"BIN\0" + glb_bin
put("gltf", "triangle.glb", glb)


# -- image: tiny PNG (8/16 bit, grey/RGBA), JPEG, EXR-free (the image crate
# writes EXR: done by parvo tests), Radiance HDR
def png(w, h, color_type, depth, raw_rows):
    def chunk(t, d):
        return struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", w, h, depth, color_type, 0, 0, 0)
    data = b"".join(b"\0" + r for r in raw_rows)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(data)) + chunk(b"IEND", b"")


put("image", "rgba8_2x2.png", png(2, 2, 6, 8, [bytes([255, 0, 0, 255, 0, 255, 0, 128]), bytes([0, 0, 255, 0, 9, 9, 9, 9])]))
put("image", "grey16_3x1.png", png(3, 1, 0, 16, [struct.pack(">3H", 0, 30000, 65535)]))
put("image", "grey_alpha_1x2.png", png(1, 2, 4, 8, [bytes([10, 20]), bytes([30, 40])]))
try:
    from PIL import Image

    buf = io.BytesIO()
    Image.new("RGB", (8, 8), (200, 100, 50)).save(buf, "JPEG", quality=50)
    put("image", "rgb_8x8.jpg", buf.getvalue())
    buf = io.BytesIO()
    Image.new("L", (4, 4), 77).save(buf, "JPEG", progressive=True)
    put("image", "grey_progressive_4x4.jpg", buf.getvalue())
except ImportError:
    print("no Pillow: JPEG seeds skipped")
hdr = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 2 +X 2\n" + bytes([128, 64, 32, 129] * 4)
put("image", "flat_2x2.hdr", hdr)

# -- parse-only targets. scene_parse, obj_parse and gltf_parse take the seeds
# of scene_toml, obj and gltf (run.sh passes both folders); these have their own.

# mtl_parse: the MTL halves of the obj seeds (after the NUL), and options.
for p in sorted((CORPUS / "obj").iterdir()):
    data = p.read_bytes()
    if b"\0" in data:
        put("mtl_parse", p.stem + ".mtl", data.split(b"\0", 1)[1])
put("mtl_parse", "options.mtl", """newmtl m
Ka 0.1 0.1 0.1
Kd 0.5 0.6 0.7
Ks 1 1 1
Ke 0.2 0 0
Ns 100
Ni 1.5
Tr 0.25
illum 2
map_Ka t.png
map_Kd -o 0.5 0.5 0 -s 2 2 1 -clamp on t.png
map_Ks t.png
map_Ns t.png
map_d -imfchan m t.png
bump -bm 2 t.png
disp t.png
norm t.png
newmtl n
d 1
map_Kd t.png
""")


# image_decode: format byte (0 PNG, 1 JPEG, 2 EXR, 3 HDR), then the file
# without its signature (the harness puts it back).
MAGIC = [b"\x89PNG\r\n\x1a\n", b"\xff\xd8", b"\x76\x2f\x31\x01", b"#?RADIANCE\n"]


def exr_2x2():
    """An uncompressed scanline OpenEXR, 2 x 2, float B, G, R."""
    def attr(name, kind, value):
        return name + b"\0" + kind + b"\0" + struct.pack("<i", len(value)) + value

    chlist = b"".join(c + b"\0" + struct.pack("<iB3xii", 2, 0, 1, 1) for c in [b"B", b"G", b"R"]) + b"\0"
    box = struct.pack("<4i", 0, 0, 1, 1)
    header = (MAGIC[2] + struct.pack("<I", 2)
              + attr(b"channels", b"chlist", chlist)
              + attr(b"compression", b"compression", b"\0")
              + attr(b"dataWindow", b"box2i", box)
              + attr(b"displayWindow", b"box2i", box)
              + attr(b"lineOrder", b"lineOrder", b"\0")
              + attr(b"pixelAspectRatio", b"float", struct.pack("<f", 1))
              + attr(b"screenWindowCenter", b"v2f", struct.pack("<2f", 0, 0))
              + attr(b"screenWindowWidth", b"float", struct.pack("<f", 1))
              + b"\0")
    rows = []
    for y in range(2):
        data = b"".join(struct.pack("<2f", 0.25 * c + y, 0.5 * c) for c in range(3))
        rows.append(struct.pack("<ii", y, len(data)) + data)
    first = len(header) + 16
    offsets = struct.pack("<QQ", first, first + len(rows[0]))
    return header + offsets + b"".join(rows)


for p in sorted((CORPUS / "image").iterdir()):
    data = p.read_bytes()
    for k, m in enumerate(MAGIC):
        if data.startswith(m):
            put("image_decode", p.name, bytes([k]) + data[len(m):])
put("image_decode", "rgb_2x2.exr", bytes([2]) + exr_2x2()[len(MAGIC[2]):])

# texture_set: a kind, then key=value lines as `parvo texture --set` takes them.
for name, text in [
    ("checker", "checker\nscale=4\ncolor_a=[1,0,0]\ncolor_b=[0,0,1]"),
    ("stripes", "stripes\nscale=8"),
    ("dots", "dots\nscale=6"),
    ("noise", "noise\noctaves=6\nfractal=ridged\nscale=3"),
    ("cellular", "cellular\nscale=5"),
    ("lecture_wood", "lecture_wood\nspace=uv\nscale=400"),
    ("wood", "wood\nscale=2"),
    ("marble", "marble\nspace=uv"),
]:
    put("texture_set", name + ".txt", text)
print("corpus:", {t.name: len(list(t.iterdir())) for t in sorted(CORPUS.iterdir())})
