#!/usr/bin/env python3
"""parvo's glTF metallic-roughness -> Blinn-Phong mapping beside a GGX reference.

Run from the repository root:  python3 docs/tools/pbr_reference.py
It writes one sphere glTF per material into a temporary directory, renders
each with `parvo render --view front` (160 x 160), shades the same sphere,
camera and studio rig independently with GGX Cook-Torrance, composes
docs/img/pbr_mapping.png and prints a markdown table of the differences.
Standard library only: the PNG codec and a 3x5 font are below.

Reference model, in the lecture's units (its diffuse term is pi times
Lambert's BRDF): per rig light of intensity s towards l,
  base (1 - metallic) (n.l) s  +  pi D V F (n.l) s
D = Trowbridge-Reitz with alpha = r^2, V = Smith height-correlated
visibility (G / (4 n.l n.v)), F = Schlick with F0 = mix(0.04, base, metallic);
plus a_glob * base and the emission, as parvo's ambient and emission are.
"""
import base64
import json
import math
import os
import struct
import subprocess
import tempfile
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PARVO = Path(os.environ.get("PARVO", ROOT / "target/release/parvo"))
OUT = ROOT / "docs/img/pbr_mapping.png"
SIZE = 160
# StageOptions::default (fov, margin, background) and Asset::stage (a_glob).
FOV_Y, MARGIN, BACKGROUND, A_GLOB = 35.0, 1.1, 0.05, 0.2
# assets::stage::light_rig: (right, up, back) weights towards each light, intensity.
RIG = [((-1.0, 1.0, 1.3), 0.8), ((1.3, 0.2, 1.0), 0.3), ((0.4, 1.0, -1.2), 0.5)]
ROUGH = [0.2, 0.4, 0.6, 0.8, 1.0]
# name, base colour, metallic, emission; base None = no pbrMetallicRoughness
# block (glTF defaults: base 1, metallic 1, roughness 1), drawn once.
ROWS = [("dielectric red", (0.8, 0.1, 0.1), 0.0, None),
        ("gold metal", (1.0, 0.78, 0.34), 1.0, None),
        ("dark metal", (0.05, 0.05, 0.05), 1.0, None),
        ("emissive only", None, None, (0.2, 0.6, 0.25))]


def add(a, b): return tuple(x + y for x, y in zip(a, b))
def sub(a, b): return tuple(x - y for x, y in zip(a, b))
def mul(a, s): return tuple(x * s for x in a)
def dot(a, b): return sum(x * y for x, y in zip(a, b))
def unit(a): return mul(a, 1.0 / math.sqrt(dot(a, a)))
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
def f32(x): return struct.unpack("<f", struct.pack("<f", x))[0]


def srgb8(c):
    """color::linear_to_srgb8: clamp, encode, floor(255 c + 0.5)."""
    c = min(max(c, 0.0), 1.0)
    c = 12.92 * c if c <= 0.0031308 else 1.055 * c ** (1 / 2.4) - 0.055
    return int(255 * c + 0.5)


def sphere(nlon=48, nlat=24):
    """A UV sphere of radius 1 (f32 positions = normals), CCW outside, no pole slivers."""
    pos, idx = [], []
    for i in range(nlat + 1):
        t = math.pi * i / nlat
        for j in range(nlon + 1):
            p = 2 * math.pi * j / nlon
            pos.append(tuple(f32(c) for c in (math.sin(t) * math.sin(p), math.cos(t), math.sin(t) * math.cos(p))))
    for i in range(nlat):
        for j in range(nlon):
            a = i * (nlon + 1) + j
            b = a + nlon + 1
            if i < nlat - 1:
                idx += [a, b, b + 1]
            if i > 0:
                idx += [a, b + 1, a + 1]
    return pos, idx


def write_gltf(path, pos, idx, base, metallic, rough, emissive):
    vb = b"".join(struct.pack("<3f", *p) for p in pos)
    blob = vb + vb + struct.pack(f"<{len(idx)}H", *idx)
    lo = [min(p[k] for p in pos) for k in range(3)]
    hi = [max(p[k] for p in pos) for k in range(3)]
    mat = {"doubleSided": False}
    if base is not None:
        mat["pbrMetallicRoughness"] = {"baseColorFactor": [*base, 1.0], "metallicFactor": metallic,
                                       "roughnessFactor": rough}
    if emissive:
        mat["emissiveFactor"] = list(emissive)
    n = len(vb)
    doc = {"asset": {"version": "2.0", "generator": "docs/tools/pbr_reference.py"},
           "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
           "materials": [mat],
           "buffers": [{"byteLength": len(blob),
                        "uri": "data:application/octet-stream;base64," + base64.b64encode(blob).decode()}],
           "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": n, "target": 34962},
                           {"buffer": 0, "byteOffset": n, "byteLength": n, "target": 34962},
                           {"buffer": 0, "byteOffset": 2 * n, "byteLength": 2 * len(idx), "target": 34963}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": len(pos), "type": "VEC3",
                          "min": lo, "max": hi},
                         {"bufferView": 1, "componentType": 5126, "count": len(pos), "type": "VEC3"},
                         {"bufferView": 2, "componentType": 5123, "count": len(idx), "type": "SCALAR"}]}
    path.write_text(json.dumps(doc))
    return lo, hi


def stage(lo, hi):
    """assets::stage::orbit_cameras for Orbit::FRONT, square image, and light_rig."""
    centre = tuple((a + b) / 2 for a, b in zip(lo, hi))
    half = tuple((b - a) / 2 for a, b in zip(lo, hi))
    ty = math.tan(math.radians(FOV_Y) / 2)
    tx = ty * 1.0
    back, up = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)  # eye_direction(), up() of the front orbit
    right = cross(up, back)
    dist = 0.0
    for k in range(8):
        q = tuple(half[i] if k >> i & 1 else -half[i] for i in range(3))
        z = dot(q, back)
        dist = max(dist, abs(dot(q, right)) * MARGIN / tx + z, abs(dot(q, up)) * MARGIN / ty + z)
    dist = max(dist, math.sqrt(dot(half, half)) * 1.05)
    eye = add(centre, mul(back, dist))
    b = unit(sub(eye, centre))
    r = unit(cross(up, b))
    u = cross(b, r)
    lights = [(unit(add(add(mul(r, w[0]), mul(u, w[1])), mul(b, w[2]))), s) for w, s in RIG]
    return eye, centre, (r, u, mul(b, -1.0)), ty, tx, lights


def ggx(n, v, lights, base, metallic, rough, emissive):
    """Linear radiance of the reference at a surface point."""
    a2 = max(rough * rough, 1e-4) ** 2
    f0 = [0.04 * (1 - metallic) + c * metallic for c in base]
    col = [A_GLOB * c + e for c, e in zip(base, emissive)]
    nv = max(dot(n, v), 1e-4)
    for l, s in lights:
        nl = dot(n, l)
        if nl <= 0:
            continue
        h = unit(add(l, v))
        nh, vh = max(dot(n, h), 0.0), max(dot(v, h), 0.0)
        d = a2 / (math.pi * (nh * nh * (a2 - 1) + 1) ** 2)
        vis = 0.5 / (nl * math.sqrt(nv * nv * (1 - a2) + a2) + nv * math.sqrt(nl * nl * (1 - a2) + a2))
        fw = (1 - vh) ** 5
        for k in range(3):
            f = f0[k] + (1 - f0[k]) * fw
            col[k] += s * nl * (base[k] * (1 - metallic) + math.pi * d * vis * f)
    return col


def reference(st, base, metallic, rough, emissive):
    """Rays through pixel centres onto the exact sphere; also the mask of pixels
    well inside the silhouette (a sphere of radius 0.99), where cells are compared."""
    eye, centre, (r, u, fwd), ty, tx, lights = st
    img, mask = bytearray(), []
    o = sub(eye, centre)
    for y in range(SIZE):
        for x in range(SIZE):
            d = unit(add(fwd, add(mul(r, (2 * (x + 0.5) / SIZE - 1) * tx), mul(u, (1 - 2 * (y + 0.5) / SIZE) * ty))))
            b, c = dot(o, d), dot(o, o)
            mask.append(b * b - c + 0.99 ** 2 > 0)
            if b * b - c + 1.0 < 0:
                img += bytes([srgb8(BACKGROUND)] * 3)
                continue
            t = -b - math.sqrt(b * b - c + 1.0)
            n = add(o, mul(d, t))  # the hit point relative to the centre = the unit normal
            img += bytes(srgb8(c) for c in ggx(n, mul(d, -1.0), lights, base, metallic, rough, emissive))
    return img, mask


def read_png(path):
    """8-bit RGB or RGBA PNG to packed RGB bytes."""
    data = path.read_bytes()
    pos, idat = 8, b""
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype in (2, 6), (depth, ctype)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    bpp = 3 if ctype == 2 else 4
    raw, stride, out, prev = zlib.decompress(idat), w * bpp, bytearray(), bytearray(w * bpp)
    for y in range(h):
        ft, row = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = row[i - bpp] if i >= bpp else 0
            b, c = prev[i], prev[i - bpp] if i >= bpp else 0
            if ft == 1:
                row[i] = (row[i] + a) & 255
            elif ft == 2:
                row[i] = (row[i] + b) & 255
            elif ft == 3:
                row[i] = (row[i] + (a + b) // 2) & 255
            elif ft == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                row[i] = (row[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        prev = row
        out += row if bpp == 3 else bytes(v for k, v in enumerate(row) if k % 4 != 3)
    return w, h, out


def write_png(path, w, h, rgb):
    raw = b"".join(b"\0" + bytes(rgb[y * w * 3:(y + 1) * w * 3]) for y in range(h))
    def chunk(kind, body): return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                     + chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b""))


# A 3x5 font: per glyph five rows of 3 bits (octal digits, 4 = left column).
FONT = dict(zip("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789.=-(),:/+' ", (
    "25755 65656 34443 65556 74647 74644 34553 55755 72227 11152 55655 44447 57755 65555 25552 65644 "
    "25563 65655 34216 72222 55557 55552 55775 55255 55222 71247 75557 26227 61247 61216 55711 74616 "
    "34757 71222 75757 75716 00002 07070 00700 12221 42224 00024 02020 11244 02720 22000 00000").split()))


def text(canvas, cw, x, y, s, colour=(220, 220, 220), scale=2):
    for ch in s.upper():
        for row, bits in enumerate(FONT.get(ch, "00000")):
            for col in range(3):
                if int(bits) >> (2 - col) & 1:
                    for dy in range(scale):
                        for dx in range(scale):
                            k = ((y + row * scale + dy) * cw + x + col * scale + dx) * 3
                            canvas[k:k + 3] = bytes(colour)
        x += 4 * scale


def blit(canvas, cw, x, y, img):
    for row in range(SIZE):
        k = ((y + row) * cw + x) * 3
        canvas[k:k + SIZE * 3] = img[row * SIZE * 3:(row + 1) * SIZE * 3]


def main():
    if not PARVO.exists():
        subprocess.run(["cargo", "build", "--release", "-p", "parvo-cli"], cwd=ROOT, check=True)
    label_w, head, gap = 124, 26, 10
    cw, ch = label_w + len(ROUGH) * (SIZE + 4), head + len(ROWS) * (2 * SIZE + gap)
    canvas = bytearray([24] * (cw * ch * 3))
    for j, r in enumerate(ROUGH):
        text(canvas, cw, label_w + j * (SIZE + 4) + 56, 8, f"R = {r:.1f}")
    table = []
    pos, idx = sphere()
    with tempfile.TemporaryDirectory(prefix="pbr_reference_") as tmp:
        for i, (name, base, metallic, emissive) in enumerate(ROWS):
            y0 = head + i * (2 * SIZE + gap)
            text(canvas, cw, 6, y0 + 8, name)
            text(canvas, cw, 6, y0 + 24, "parvo", (150, 150, 150))
            text(canvas, cw, 6, y0 + SIZE + 8, "GGX reference", (150, 150, 150))
            cells = []
            for j, rough in enumerate(ROUGH if base is not None else [1.0]):
                gl, png = Path(tmp) / f"m{i}{j}.gltf", Path(tmp) / f"m{i}{j}.png"
                lo, hi = write_gltf(gl, pos, idx, base, metallic, rough, emissive)
                subprocess.run([str(PARVO), "render", str(gl), "-o", str(png), "--width", str(SIZE),
                                "--height", str(SIZE), "--view", "front"], check=True, capture_output=True)
                w, h, ours = read_png(png)
                assert (w, h) == (SIZE, SIZE)
                ref, mask = reference(stage(lo, hi), base or (1.0, 1.0, 1.0), 1.0 if base is None else metallic,
                                      rough, emissive or (0.0, 0.0, 0.0))
                px = [k for k, m in enumerate(mask) if m]
                diffs = [ours[3 * k + c] - ref[3 * k + c] for k in px for c in range(3)]
                mad, bias = sum(map(abs, diffs)) / len(diffs), sum(diffs) / len(diffs)
                cells.append(f"{mad:.1f} ({bias:+.1f})")
                x0 = label_w + (j if base is not None else len(ROUGH) - 1) * (SIZE + 4)
                blit(canvas, cw, x0, y0, ours)
                blit(canvas, cw, x0, y0 + SIZE, ref)
                text(canvas, cw, x0 + 4, y0 + 2 * SIZE - 14, f"MAD {mad:.1f}", (170, 170, 170))
                print(f"{name:15s} r {rough:.1f}: mean |parvo - GGX| {mad:5.2f} sRGB codes, "
                      f"mean parvo - GGX {bias:+6.2f} over {len(px)} pixels", flush=True)
            table.append((name, cells))
    x0 = label_w + 8
    for k, line in enumerate(["No pbrMetallicRoughness block:", "glTF's defaults, base 1,",
                              "metallic 1, roughness 1 (drawn once, right).", "",
                              "MAD: mean absolute difference,", "parvo - GGX, in sRGB codes, over",
                              "the pixels inside radius 0.99."]):
        text(canvas, cw, x0, head + 3 * (2 * SIZE + gap) + 20 + 18 * k, line, (150, 150, 150))
    write_png(OUT, cw, ch, canvas)
    print(f"\nwrote {OUT.relative_to(ROOT)} ({cw} x {ch})\n")
    print("| material | " + " | ".join(f"r = {r:.1f}" for r in ROUGH) + " |")
    print("|---|" + "---|" * len(ROUGH))
    for name, cells in table:
        cells = cells if len(cells) == len(ROUGH) else ["—"] * (len(ROUGH) - 1) + cells
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
