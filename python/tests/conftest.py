"""Shared paths and helpers of the parvo Python tests."""

import json
import os
import shutil
import struct
import zlib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

#: The repository root (python/tests/ is two levels below it).
REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"
#: The team's test assets, beside the repository (never copied into it);
#: a bare clone has none, and the tests on them skip (see `shared_assets`).
ASSETS = REPO.parent / "shared" / "assets"


def shared_assets():
    """The shared assets folder, or skip the calling test, saying why, on a bare clone.

    With PARVO_REQUIRE_SHARED=1 (for CI) a missing folder fails the test instead.
    """
    if not ASSETS.is_dir():
        if os.environ.get("PARVO_REQUIRE_SHARED") == "1":
            pytest.fail(f"{ASSETS} not found and PARVO_REQUIRE_SHARED=1")
        pytest.skip(
            "../shared/assets not found (a bare clone); the same checks ran on models the tests write"
        )
    return ASSETS


def srgb_encode(c):
    """IEC 61966-2-1 sRGB encoding of linear values in [0, 1] (float64, independent of parvo)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def srgb_decode(s):
    """IEC 61966-2-1 sRGB decoding of encoded values in [0, 1]."""
    s = np.asarray(s, dtype=np.float64)
    return np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)


def srgb8(c):
    """Linear values to sRGB 8-bit codes, round to nearest."""
    return np.floor(255.0 * srgb_encode(c) + 0.5).astype(np.uint8)


@pytest.fixture
def cli():
    """The `parvo` binary built by `cargo test`/`cargo build` (or $PARVO_CLI)."""
    for p in (
        os.environ.get("PARVO_CLI"),
        REPO / "target" / "debug" / "parvo",
        REPO / "target" / "release" / "parvo",
        shutil.which("parvo"),
    ):
        if p and Path(p).is_file() and os.access(p, os.X_OK):
            return str(p)
    pytest.skip("the parvo CLI is not built (cargo build -p parvo-cli)")


# Models the tests write themselves (so that they run on a bare clone).

#: The faces of a box: (outward normal, u axis, v axis), u x v = normal.
_BOX_FACES = [
    ((1, 0, 0), (0, 0, -1), (0, 1, 0)),
    ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
    ((0, 1, 0), (1, 0, 0), (0, 0, -1)),
    ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
    ((0, 0, 1), (1, 0, 0), (0, 1, 0)),
    ((0, 0, -1), (-1, 0, 0), (0, 1, 0)),
]


def box_mesh(half):
    """A box centred at the origin, 4 corners and 2 counter-clockwise triangles a face.

    Returns (positions, normals, uvs, triangles) as lists; face k shows the k-th
    eighth of a 4 x 2 texture atlas (uvs in glTF's convention, v down).
    """
    pos, nrm, uvs, tris = [], [], [], []
    for k, (n, u, v) in enumerate(_BOX_FACES):
        first = len(pos)
        col, row = k % 4, k // 4
        for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            pos.append([(n[i] + s * u[i] + t * v[i]) * half for i in range(3)])
            nrm.append(list(n))
            uvs.append([(col + (s + 1) / 2) / 4, (row + (1 - t) / 2) / 2])
        tris += [[first, first + 1, first + 2], [first, first + 2, first + 3]]
    return pos, nrm, uvs, tris


def png_bytes(rgb):
    """An (h, w, 3) uint8 array as PNG bytes (8-bit RGB, no filtering)."""
    rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
    h, w, _ = rgb.shape

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    raw = b"".join(b"\x00" + rgb[y].tobytes() for y in range(h))
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )


def atlas(tile=8):
    """A 4 x 2 atlas of differently coloured checkered tiles, (2 tile, 4 tile, 3) uint8."""
    colours = np.array(
        [[230, 40, 40], [40, 200, 60], [50, 80, 230], [240, 220, 40],
         [220, 50, 220], [40, 220, 220], [250, 140, 30], [240, 240, 240]], np.uint8
    )
    y, x = np.mgrid[0 : 2 * tile, 0 : 4 * tile]
    img = colours[(y // tile) * 4 + x // tile]
    dark = ((x * 4 // tile) + (y * 4 // tile)) % 2 == 1
    img[dark] //= 3
    return img


def write_box_glb(path, half=0.5):
    """A textured box (the atlas PNG in the binary chunk, like BoxTextured.glb) as a GLB file."""
    pos, nrm, uvs, tris = box_mesh(half)
    parts = [
        np.array(pos, "<f4").tobytes(),
        np.array(nrm, "<f4").tobytes(),
        np.array(uvs, "<f4").tobytes(),
        np.array(tris, "<u2").tobytes(),
        png_bytes(atlas()),
    ]
    bin_, views = b"", []
    for p in parts:
        bin_ += b"\x00" * (-len(bin_) % 4)
        views.append({"buffer": 0, "byteOffset": len(bin_), "byteLength": len(p)})
        bin_ += p
    lo, hi = np.min(pos, axis=0).tolist(), np.max(pos, axis=0).tolist()
    doc = {
        "asset": {"version": "2.0", "generator": "parvo tests"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "box", "mesh": 0}],
        "meshes": [{"primitives": [{
            "attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
            "indices": 3, "material": 0,
        }]}],
        "materials": [{"name": "atlas", "pbrMetallicRoughness": {
            "baseColorTexture": {"index": 0}, "metallicFactor": 0}}],
        "textures": [{"source": 0}],
        "images": [{"bufferView": 4, "mimeType": "image/png", "name": "atlas.png"}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 24, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": 24, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5126, "count": 24, "type": "VEC2"},
            {"bufferView": 3, "componentType": 5123, "count": 36, "type": "SCALAR"},
        ],
        "bufferViews": views,
        "buffers": [{"byteLength": len(bin_)}],
    }
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    bin_ += b"\x00" * (-len(bin_) % 4)
    total = 12 + 8 + len(js) + 8 + len(bin_)
    Path(path).write_bytes(
        b"glTF" + struct.pack("<II", 2, total)
        + struct.pack("<I", len(js)) + b"JSON" + js
        + struct.pack("<I", len(bin_)) + b"BIN\x00" + bin_
    )
    return Path(path)


def write_box_obj(folder, half=1.0):
    """A Blender-style box (box.obj + box.mtl): six quads, four in `Material`, two in `SecondMaterial`."""
    folder = Path(folder)
    pos, nrm, _, _ = box_mesh(half)
    mtl = "".join(
        f"newmtl {m}\nNs 323.999994\nKa 1 1 1\nKd 0.8 0.8 0.8\nKs 0.5 0.5 0.5\nKe 0 0 0\nd 1\nillum 2\n\n"
        for m in ("Material", "SecondMaterial")
    )
    (folder / "box.mtl").write_text(mtl)
    v, vn, faces = [], [], []
    for face in range(6):
        corners = []
        for i in range(4 * face, 4 * face + 4):
            p, n = tuple(pos[i]), tuple(nrm[i])
            if p not in v:
                v.append(p)
            if n not in vn:
                vn.append(n)
            corners.append(f"{v.index(p) + 1}//{vn.index(n) + 1}")
        faces.append("f " + " ".join(corners))
    text = "# Blender-style OBJ\nmtllib box.mtl\no Cube\ns off\n"
    text += "".join(f"v {x} {y} {z}\n" for x, y, z in v)
    text += "".join(f"vn {x} {y} {z}\n" for x, y, z in vn)
    text += "usemtl Material\n" + "\n".join(faces[:4]) + "\n"
    text += "usemtl SecondMaterial\n" + "\n".join(faces[4:]) + "\n"
    (folder / "box.obj").write_text(text)
    return folder / "box.obj"


@pytest.fixture(params=["written", "shared"])
def models(request, tmp_path):
    """The models of the model tests: written by the test, then the shared ones.

    `glb` a textured box, `obj` a two-material OBJ box, `empty_obj` an OBJ
    without faces. The "shared" run skips on a bare clone.
    """
    if request.param == "shared":
        a = shared_assets()
        return SimpleNamespace(
            glb=a / "gltf" / "BoxTextured.glb", obj=a / "obj" / "box.obj", empty_obj=a / "bad" / "empty.obj"
        )
    (tmp_path / "empty.obj").write_text("# nothing but a comment\n")
    return SimpleNamespace(
        glb=write_box_glb(tmp_path / "box.glb"),
        obj=write_box_obj(tmp_path),
        empty_obj=tmp_path / "empty.obj",
    )
