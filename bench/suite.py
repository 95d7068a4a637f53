#!/usr/bin/env python3
"""The benchmark suite: every filter and shading mode, and how cost grows.

One command, one run, parvo and Mesa llvmpipe back to back where llvmpipe is
installed (bash bench/install_peers.sh):

    python3 bench/suite.py                     # all parts, a few minutes on 2 cores
    python3 bench/suite.py --only matrix       # one part (comma list)
    python3 bench/suite.py --quick             # smoke test: small sizes, 2 frames
    python3 bench/suite.py --docs              # also copy the plots to docs/img/perf_*.png

Parts (--only):

- matrix: plane_grazing for every filter (nearest bilinear trilinear fpa
  ewa) and phong_spheres for every filter (phong shading) and every shading
  mode (flat gouraud gouraud-separate phong, trilinear), at --width x
  --height, beside llvmpipe's plane_grazing modes (nearest, bilinear,
  trilinear, aniso16) and its phong_spheres (per-pixel Blinn-Phong,
  trilinear, the only mode its script has), in rounds.
- resolution: 854x480 .. 3840x2160, plane_grazing trilinear and fpa and
  phong_spheres, parvo and llvmpipe at each size.
- triangles: one lit, textured UV sphere of 1k .. 1M triangles (slices x
  stacks) with phong_spheres' lights, phong and gouraud shading.
- finer: phong_spheres with every sphere's slices and stacks multiplied by
  K = 1, 2, 4, 8 (19,842 to 1,305,602 triangles), parvo and llvmpipe
  (the peer's `--subdiv K`: the same meshes), at --width x --height.
  With matrix or finer, the report gives issue 18's table after the
  matrix's: with both, every row of it from this one run.
- texture: plane_grazing with a generated checker of 256 .. 8192 texels
  (PNG files in a temp dir, 8-texel checks, uv repeat scaled so the picture
  stays the same: only the texture's size changes), trilinear and fpa;
  load_ms (decode + pyramid) beside the frame time.
- lights: phong_spheres with 1 .. 16 point lights, phong and gouraud.
- aniso: plane_grazing at 960x540, fpa and ewa with --max-aniso 1 .. 16
  (trilinear for reference).

parvo's times are `render_ms` of `parvo render --stats --repeat N` (loaded
scene to finished 8-bit framebuffer; the median of N renders, after one
warm-up invocation in the matrix), with the setup / raster / shade split of
the median render. llvmpipe's are the peers' draw + glFinish medians
(framebuffer not read back). Ratios are parvo / llvmpipe within this run.
The machine is shared and noisy: quote medians and ratios of one run.

Writes bench/out/suite/ (--out): suite.md (tables, also printed), suite.json
(every figure), perf_*.png (matplotlib; skipped with a message if it is
missing), the generated scenes and textures in a temp dir (deleted after).
--report-only redraws suite.md and the plots from suite.json.
"""
import argparse
import json
import math
import os
import re
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run as bench  # noqa: E402  (build_parvo, parvo_render, run_peer, peers_available)

REPO = Path(__file__).resolve().parent.parent
SCENES = REPO / "scenes" / "bench"
PLANE = SCENES / "plane_grazing.toml"
PHONG = SCENES / "phong_spheres.toml"
FILTERS = ["nearest", "bilinear", "trilinear", "fpa", "ewa", "area"]
SHADINGS = ["flat", "gouraud", "gouraud-separate", "phong"]
PEER_OF = {"nearest": "nearest", "bilinear": "bilinear", "trilinear": "trilinear",
           "fpa": "aniso16", "ewa": "aniso16", "area": "aniso16"}
PARTS = ["matrix", "resolution", "triangles", "finer", "texture", "lights", "aniso"]
# phong_spheres with every sphere's slices and stacks times K (the peer's --subdiv K).
SUBDIVS = [1, 2, 4, 8]
RESOLUTIONS = [(854, 480), (1280, 720), (1920, 1080), (2560, 1440), (3840, 2160)]
# (slices, stacks) of a UV sphere: 2 * slices * (stacks - 1) triangles.
SPHERES = [(32, 16), (64, 32), (128, 64), (256, 128), (512, 256), (1024, 512)]
TEXTURE_SIZES = [256, 512, 1024, 2048, 4096, 8192]
LIGHT_COUNTS = [1, 2, 4, 8, 16]
ANISO = [1, 2, 4, 8, 16]
PHASES = ["setup_ms", "raster_ms", "shade_ms", "other_ms"]


def log(msg):
    print(f"[suite] {msg}", file=sys.stderr, flush=True)


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def sphere_triangles(slices, stacks):
    """Triangles of the SCENES.md UV sphere: slices x stacks quads, one
    triangle of each quad dropped on the top and the bottom row."""
    return 2 * slices * (stacks - 1)


def scene_triangles(text):
    """Triangles of a scene's sphere and plane objects (two a plane), read
    from its TOML."""
    import tomllib
    n = 0
    for o in tomllib.loads(text).get("objects", []):
        if "sphere" in o:
            n += sphere_triangles(o["sphere"]["slices"], o["sphere"]["stacks"])
        elif "plane" in o:
            n += 2
        else:
            raise ValueError(f"cannot count the triangles of object {o.get('name', '?')}")
    return n


# ---------------------------------------------------------------- generated scenes

def set_shading(text, shading):
    """The scene text with its top-level `shading = "..."` replaced."""
    new, n = re.subn(r'(?m)^shading\s*=\s*"[^"]*"', f'shading = "{shading}"', text, count=1)
    if n != 1:
        raise ValueError("no top-level `shading = ...` line")
    return new


def strip_lights(text):
    """The scene text up to its first [[lights]] table (and the comment
    lines right above it)."""
    i = text.find("[[lights]]")
    if i < 0:
        return text
    head = text[:i].rstrip("\n").split("\n")
    while head and head[-1].lstrip().startswith("#"):
        head.pop()
    return "\n".join(head) + "\n"


def lights_block(n):
    """n point lights on a circle of radius 5 at height 5 around the
    phong_spheres scene, white, dimmed by 1.5/n so the picture stays in range."""
    out = []
    for k in range(n):
        a = 2.0 * math.pi * k / n
        x, z = 5.0 * math.cos(a), 5.0 * math.sin(a)
        d = 1.5 / n
        out.append("\n".join([
            "[[lights]]", 'type = "point"', f"position = [{x:.6f}, 5.0, {z:.6f}]",
            f"s_diff = [{d:.6f}, {d:.6f}, {d:.6f}]", "s_spec = [1.0, 1.0, 1.0]",
            "kc = 1.0", "kl = 0.05", "kq = 0.01", ""]))
    return "\n".join(out)


def absolute_files(text, folder):
    """`file = "x"` made absolute against folder (the generated scenes live elsewhere)."""
    return re.sub(r'(?m)^(file\s*=\s*)"([^"/][^"]*)"',
                  lambda m: f'{m.group(1)}"{(Path(folder) / m.group(2)).as_posix()}"', text)


def a_posteriori(text, shading):
    """Plain `gouraud` interpolates only the total colour, so a texture can
    only modulate it afterwards (the lecture's a-posteriori texturing): its
    `diffuse` layers become `modulate` (parvo refuses `diffuse` there)."""
    if shading == "gouraud":
        text = re.sub(r'mode\s*=\s*"diffuse"', 'mode = "modulate"', text)
    return text


def phong_variant(shading="phong", lights=None):
    """phong_spheres with another shading mode and/or n generated lights."""
    text = absolute_files(PHONG.read_text(), SCENES)
    text = a_posteriori(set_shading(text, shading), shading)
    if lights is not None:
        text = strip_lights(text) + "\n" + lights_block(lights)
    return text


def finer_spheres(k):
    """phong_spheres with every sphere's slices and stacks multiplied by k,
    as the llvmpipe peer's `--subdiv k` makes them."""
    text = phong_variant("phong")
    new, n = re.subn(r"slices = 64, stacks = 32", f"slices = {64 * k}, stacks = {32 * k}", text)
    if n != 5:
        raise ValueError(f"expected five 64 x 32 spheres in {PHONG}, found {n}")
    return new


def sphere_scene(slices, stacks, shading):
    """One textured UV sphere (radius 2.6, two thirds of the picture's
    height) and phong_spheres' camera, lights and texture."""
    text = strip_lights(absolute_files(PHONG.read_text(), SCENES))
    text = a_posteriori(set_shading(text, shading), shading)
    lights = PHONG.read_text()[PHONG.read_text().find("[[lights]]"):]
    cut = text.find("[[objects]]")
    head = text[:cut] if cut >= 0 else text
    obj = ("[[objects]]\nname = \"sphere\"\nmaterial = \"sphere1\"\n"
           f"sphere = {{ center = [0.0, 1.0, 0.0], radius = 2.6, slices = {slices}, stacks = {stacks} }}\n")
    return head.rstrip("\n") + "\n\n" + obj + "\n" + lights


def plane_texture_scene(texture_png, size):
    """plane_grazing with an N x N checker of 8-texel checks: uv repeat
    100 * 1024 / N keeps one check = 1/64 world unit, so the picture is the
    same for every N."""
    text = PLANE.read_text()
    text = re.sub(r'(?m)^file\s*=\s*"[^"]*"', f'file = "{Path(texture_png).as_posix()}"', text, count=1)
    rep = 100.0 * 1024.0 / size
    text, n = re.subn(r"uv_repeat\s*=\s*\[[^\]]*\]", f"uv_repeat = [{rep:g}, {rep:g}]", text, count=1)
    if n != 1:
        raise ValueError("plane_grazing.toml has no uv_repeat")
    return text


def write_checker_png(path, size, check=8):
    """The plane_grazing checker at any size (texel (0, 0) white)."""
    import numpy as np
    from PIL import Image
    i = np.arange(size) // check
    white = ((i[None, :] + i[:, None]) % 2) == 0
    v = np.where(white, 255, 0).astype(np.uint8)
    Image.fromarray(np.repeat(v[:, :, None], 3, axis=2), "RGB").save(path, compress_level=1)


# ---------------------------------------------------------------- running

class Runner:
    """Runs parvo and the llvmpipe peers with one set of settings and keeps
    every sample."""

    def __init__(self, a, exe, peers_ok):
        self.a, self.exe, self.peers_ok = a, exe, peers_ok
        self.scratch = Path(tempfile.mkdtemp(prefix="parvo-suite-"))
        self.images = a.out / "images"
        self.images.mkdir(parents=True, exist_ok=True)

    def parvo(self, scene, tag, width, height, frames, extra=(), warmup=False):
        """render_ms median and the phase split of one `parvo render --stats --repeat frames`."""
        args = SimpleNamespace(threads=self.a.threads, width=width, height=height)
        png = self.images / f"{tag}.png"
        if warmup:
            bench.parvo_render(self.exe, scene, png, args, list(extra), 1)
        r = bench.parvo_render(self.exe, scene, png, args, list(extra), frames)
        if not r["ok"]:
            log(f"parvo failed ({tag}): {bench.headline(r['error'])}")
            return {"ok": False, "error": bench.headline(r["error"])}
        st = r["stats"] or {}
        out = {"ok": True, "render_ms": r["render_ms"], "render_ms_min": st.get("render_ms_min"),
               "load_ms": st.get("load_ms"), "triangles": st.get("triangles"), "frames": frames}
        for k in ("setup_ms", "raster_ms", "shade_ms"):
            out[k] = st.get(k)
        if None not in (out["render_ms"], out["setup_ms"], out["raster_ms"], out["shade_ms"]):
            out["other_ms"] = max(0.0, out["render_ms"] - out["setup_ms"] - out["raster_ms"] - out["shade_ms"])
        return out

    def peer(self, script, width, height, frames, extra=(), tag=""):
        """{mode: finish median ms} of one peer script run ("phong" for phong_spheres);
        `tag` is what `extra` adds to the name of its JSON file (`_subdiv2`)."""
        if not self.peers_ok:
            return {}
        args = SimpleNamespace(threads=self.a.threads, width=width, height=height, frames=frames)
        out_dir = self.a.out / "llvmpipe"
        out_dir.mkdir(parents=True, exist_ok=True)
        r = bench.run_peer(self.a.peers, script, out_dir, args, list(extra))
        if not r["ok"]:
            log(f"llvmpipe {script} failed: {bench.headline(r['error'])}")
            return {}
        j = json.load(open(out_dir / f"{script[:-3]}_{width}x{height}{tag}.json"))
        if "modes" in j:
            return {m: v["time_finish"]["median_ms"] for m, v in j["modes"].items()}
        return {"phong": j["time_finish"]["median_ms"]}

    def scene_file(self, name, text):
        p = self.scratch / f"{name}.toml"
        p.write_text(text)
        return p

    def close(self):
        shutil.rmtree(self.scratch, ignore_errors=True)


def collect(rounds_results):
    """Median over rounds of each parvo figure, per key."""
    keys = {k for r in rounds_results for k in r}
    out = {}
    for k in keys:
        rs = [r[k] for r in rounds_results if k in r and r[k].get("ok")]
        if not rs:
            out[k] = next(r[k] for r in rounds_results if k in r)
            continue
        m = {"ok": True}
        for f in ("render_ms", "render_ms_min", "load_ms", "setup_ms", "raster_ms", "shade_ms", "other_ms"):
            m[f] = median([r.get(f) for r in rs])
        m["triangles"] = rs[0].get("triangles")
        m["frames"] = rs[0].get("frames")
        out[k] = m
    return out


def merge(runs):
    """Several runs of one sweep, point by point: the median of every
    timing (parvo result dicts through `collect`, llvmpipe floats directly);
    everything else from the first run."""
    first = runs[0]
    if isinstance(first, dict) and "render_ms" in first:
        return collect([{"k": r} for r in runs])["k"]
    if isinstance(first, dict):
        return {k: merge([r[k] for r in runs]) if all(isinstance(r, dict) and k in r for r in runs) else v
                for k, v in first.items()}
    if isinstance(first, list) and all(isinstance(r, list) and len(r) == len(first) for r in runs):
        return [merge([r[i] for r in runs]) for i in range(len(first))]
    if isinstance(first, float) and all(isinstance(r, (int, float)) for r in runs):
        return median(runs)
    return first


def part_matrix(rn, a):
    W, H = a.width, a.height
    parvo_rounds, peer_rounds = [], []
    for rnd in range(a.rounds):
        P, L = {}, {}
        log(f"matrix round {rnd + 1}/{a.rounds}: llvmpipe plane_grazing")
        L.update({f"plane_grazing/{m}": v for m, v in rn.peer("plane_grazing_gl.py", W, H, a.frames).items()})
        for f in FILTERS:
            log(f"matrix: parvo plane_grazing {f}")
            frames = a.frames if f != "ewa" else max(3, a.frames // 2)
            P[f"plane_grazing/{f}"] = rn.parvo(PLANE, f"matrix_plane_{f}", W, H, frames, ["--filter", f], warmup=True)
        log("matrix: llvmpipe phong_spheres")
        L.update({"phong_spheres": v for v in rn.peer("phong_spheres_gl.py", W, H, a.frames).values()})
        for f in FILTERS:
            log(f"matrix: parvo phong_spheres {f}")
            frames = a.frames if f != "ewa" else max(3, a.frames // 2)
            P[f"phong_spheres/phong/{f}"] = rn.parvo(PHONG, f"matrix_phong_{f}", W, H, frames, ["--filter", f],
                                                    warmup=True)
        for s in SHADINGS:
            if s == "phong":
                continue  # the trilinear row above
            log(f"matrix: parvo phong_spheres {s}")
            scene = rn.scene_file(f"phong_{s}", phong_variant(s))
            P[f"phong_spheres/{s}/trilinear"] = rn.parvo(scene, f"matrix_phong_{s}", W, H, a.frames,
                                                        ["--filter", "trilinear"], warmup=True)
        parvo_rounds.append(P)
        peer_rounds.append(L)
    parvo = collect(parvo_rounds)
    peer = {k: median([r.get(k) for r in peer_rounds]) for k in {k for r in peer_rounds for k in r}}
    rows = []
    for f in FILTERS:
        rows.append({"scene": "plane_grazing", "shading": "—", "filter": f,
                     "parvo": parvo.get(f"plane_grazing/{f}"), "peer_mode": PEER_OF[f],
                     "llvmpipe_ms": peer.get(f"plane_grazing/{PEER_OF[f]}")})
    for s in SHADINGS:
        for f in (FILTERS if s == "phong" else ["trilinear"]):
            rows.append({"scene": "phong_spheres", "filter": f,
                         "shading": s + (" (layers: modulate)" if s == "gouraud" else ""),
                         "parvo": parvo.get(f"phong_spheres/{s}/{f}"), "peer_mode": "phong, trilinear",
                         "llvmpipe_ms": peer.get("phong_spheres")})
    return {"width": W, "height": H, "frames": a.frames, "rounds": a.rounds, "rows": rows}


def part_resolution(rn, a):
    pts = []
    for (W, H) in a.resolutions:
        log(f"resolution {W}x{H}")
        L = rn.peer("plane_grazing_gl.py", W, H, a.sweep_frames)
        Lp = rn.peer("phong_spheres_gl.py", W, H, a.sweep_frames)
        pt = {"width": W, "height": H, "pixels": W * H,
              "llvmpipe": {"plane trilinear": L.get("trilinear"), "plane aniso16": L.get("aniso16"),
                           "phong_spheres": Lp.get("phong")},
              "parvo": {}}
        for f in ("trilinear", "fpa"):
            pt["parvo"][f"plane {f}"] = rn.parvo(PLANE, f"res_plane_{f}_{W}x{H}", W, H, a.sweep_frames,
                                                 ["--filter", f])
        pt["parvo"]["phong_spheres"] = rn.parvo(PHONG, f"res_phong_{W}x{H}", W, H, a.sweep_frames)
        pts.append(pt)
    return {"points": pts, "frames": a.sweep_frames}


def part_triangles(rn, a):
    pts = []
    W, H = a.width, a.height
    for (sl, st) in a.spheres:
        n = sphere_triangles(sl, st)
        log(f"triangles {n} ({sl}x{st})")
        pt = {"slices": sl, "stacks": st, "triangles": n, "parvo": {}}
        for shading in ("phong", "gouraud"):
            scene = rn.scene_file(f"sphere_{sl}x{st}_{shading}", sphere_scene(sl, st, shading))
            pt["parvo"][shading] = rn.parvo(scene, f"tri_{sl}x{st}_{shading}", W, H, a.sweep_frames)
        pts.append(pt)
    return {"points": pts, "width": W, "height": H, "frames": a.sweep_frames}


def part_finer(rn, a):
    """phong_spheres with K times finer spheres, parvo and llvmpipe."""
    pts = []
    W, H = a.width, a.height
    for k in a.subdivs:
        text = finer_spheres(k)
        n = scene_triangles(text)
        log(f"finer spheres x{k} ({n:,} triangles)")
        L = rn.peer("phong_spheres_gl.py", W, H, a.sweep_frames, ["--subdiv", str(k)],
                    f"_subdiv{k}" if k != 1 else "")
        scene = rn.scene_file(f"finer_{k}", text)
        pts.append({"subdiv": k, "triangles": n, "llvmpipe": L.get("phong"),
                    "parvo": rn.parvo(scene, f"finer_{k}", W, H, a.sweep_frames)})
    return {"points": pts, "width": W, "height": H, "frames": a.sweep_frames}


def part_texture(rn, a):
    pts = []
    W, H = a.width, a.height
    for n in a.texture_sizes:
        log(f"texture {n}x{n}")
        png = rn.scratch / f"checker_{n}.png"
        write_checker_png(png, n)
        scene = rn.scene_file(f"plane_tex_{n}", plane_texture_scene(png, n))
        pt = {"size": n, "png_bytes": png.stat().st_size, "parvo": {}}
        for f in ("trilinear", "fpa"):
            pt["parvo"][f] = rn.parvo(scene, f"tex_{n}_{f}", W, H, a.sweep_frames, ["--filter", f])
        png.unlink()
        pts.append(pt)
    return {"points": pts, "width": W, "height": H, "frames": a.sweep_frames}


def part_lights(rn, a):
    pts = []
    W, H = a.width, a.height
    for n in a.light_counts:
        log(f"lights {n}")
        pt = {"lights": n, "parvo": {}}
        for shading in ("phong", "gouraud"):
            scene = rn.scene_file(f"lights_{n}_{shading}", phong_variant(shading, n))
            pt["parvo"][shading] = rn.parvo(scene, f"lights_{n}_{shading}", W, H, a.sweep_frames)
        pts.append(pt)
    return {"points": pts, "width": W, "height": H, "frames": a.sweep_frames}


def part_aniso(rn, a):
    W, H = a.aniso_width, a.aniso_height
    base = rn.parvo(PLANE, "aniso_trilinear", W, H, a.sweep_frames, ["--filter", "trilinear"])
    pts = []
    for m in a.aniso:
        log(f"max anisotropy {m}")
        pt = {"max_aniso": m, "parvo": {}}
        for f in ("fpa", "ewa"):
            frames = a.sweep_frames if f == "fpa" else max(2, min(a.sweep_frames, 3))
            pt["parvo"][f] = rn.parvo(PLANE, f"aniso_{f}_{m}", W, H, frames,
                                      ["--filter", f, "--max-aniso", m])
        pts.append(pt)
    return {"points": pts, "trilinear": base, "width": W, "height": H, "frames": a.sweep_frames}


# ---------------------------------------------------------------- report

def fms(v):
    if v is None:
        return "—"
    return f"{v:.1f}" if v >= 10 else f"{v:.2f}"


def fratio(a, b):
    return "—" if a is None or not b else f"{a / b:.2f}"


def g(p, k="render_ms"):
    return (p or {}).get(k) if (p or {}).get("ok") else None


def split(p):
    """`setup / raster / shade / other` in ms."""
    if not g(p):
        return "—"
    return " / ".join(fms(p.get(k)) for k in PHASES)


# Issue 18's table: (label, where the parvo figure is, where llvmpipe's is, target ratio).
ISSUE18_ROWS = [
    ("plane_grazing trilinear", ("matrix", "plane_grazing", "trilinear"), ("matrix", "trilinear"), 0.5),
    ("plane_grazing fpa (16x) vs llvmpipe **trilinear**", ("matrix", "plane_grazing", "fpa"),
     ("matrix", "trilinear"), 1.5),
    ("phong_spheres (19,842 triangles, 3 lights)", ("matrix", "phong_spheres", "trilinear"),
     ("matrix", "phong"), 0.5),
    ("phong_spheres with 8x finer spheres (1.3 M triangles)", ("finer", 8), ("finer", 8), 0.5),
    ("same, 4x finer (325 k triangles)", ("finer", 4), ("finer", 4), 0.5),
]


def issue18_row(P, where):
    """(parvo ms, llvmpipe ms) of one row of ISSUE18_ROWS, None where not run."""
    (pw, lw) = where
    if pw[0] == "matrix":
        m = P.get("matrix")
        if not m:
            return None, None
        scene, f = pw[1], pw[2]
        row = next((r for r in m["rows"] if r["scene"] == scene and r["filter"] == f
                    and r["shading"] in ("—", "phong")), None)
        if row is None:
            return None, None
        peer = row["llvmpipe_ms"]
        if lw[1] == "trilinear":
            peer = next((r["llvmpipe_ms"] for r in m["rows"]
                         if r["scene"] == "plane_grazing" and r["filter"] == "trilinear"), None)
        return g(row["parvo"]), peer
    t = P.get("finer")
    pt = next((p for p in (t or {}).get("points", []) if p["subdiv"] == pw[1]), None)
    if pt is None:
        return None, None
    return g(pt["parvo"]), pt["llvmpipe"]


def issue18_table(P):
    L = ["## Issue 18: parvo against llvmpipe, every row from this run", "",
         "| work | parvo ms | llvmpipe ms | parvo / llvmpipe | target |", "|---|---:|---:|---:|---:|"]
    for label, pw, lw, target in ISSUE18_ROWS:
        p, lv = issue18_row(P, (pw, lw))
        L.append(f"| {label} | {fms(p)} | {fms(lv)} | {fratio(p, lv)} | <= {target} |")
    return L + [""]


def report(S):
    L = [f"# parvo benchmark suite ({S['date']})", "",
         f"{S['cpu']} ({S['cpu_count']} CPUs), {S['threads']} threads, parvo {S['git']}, "
         f"llvmpipe: {S.get('llvmpipe') or 'not run'}; load average {S['load_before']} before, "
         f"{S.get('load_after', '?')} after. Command: `{S['command']}`.", ""]
    sw = [v for k, v in S["parts"].items() if k != "matrix"]
    if sw:
        L += [f"Sweeps: parvo only unless a llvmpipe column is shown; the median of {sw[0].get('frames')} "
              f"frames per point, then the median over {sw[0].get('rounds', 1)} pass(es) of the sweep; "
              "split = setup / raster / shade / other ms of the median frame.", ""]
    for n in S["notes"]:
        L += [f"> {n}", ""]
    P = S["parts"]
    if "matrix" in P:
        m = P["matrix"]
        L += [f"## Every filter and shading mode, {m['width']}x{m['height']}", "",
              f"Median ms per frame ({m['frames']} frames, ewa half as many, median of {m['rounds']} round(s)); "
              "split = setup / raster / shade / other (8-bit resolve) of parvo's median frame.", "",
              "| scene | shading | filter | parvo ms | split | llvmpipe mode | llvmpipe ms | parvo / llvmpipe |",
              "|---|---|---|---:|---|---|---:|---:|"]
        for r in m["rows"]:
            p = r["parvo"]
            L.append(f"| {r['scene']} | {r['shading']} | {r['filter']} | {fms(g(p))} | {split(p)} | "
                     f"{r['peer_mode']} | {fms(r['llvmpipe_ms'])} | {fratio(g(p), r['llvmpipe_ms'])} |")
        L.append("")
    if "matrix" in P or "finer" in P:
        L += issue18_table(P)
    if "resolution" in P:
        L += ["## Frame time against resolution", "",
              "| size | Mpixel | parvo plane trilinear | llvmpipe | ratio | parvo plane fpa | llvmpipe aniso16 "
              "| ratio | parvo phong_spheres | llvmpipe | ratio | phong_spheres split |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
        for pt in P["resolution"]["points"]:
            pv, lv = pt["parvo"], pt["llvmpipe"]
            cells = []
            for pk, lk in (("plane trilinear", "plane trilinear"), ("plane fpa", "plane aniso16"),
                           ("phong_spheres", "phong_spheres")):
                cells += [fms(g(pv.get(pk))), fms(lv.get(lk)), fratio(g(pv.get(pk)), lv.get(lk))]
            L.append(f"| {pt['width']}x{pt['height']} | {pt['pixels'] / 1e6:.2f} | " + " | ".join(cells)
                     + f" | {split(pv.get('phong_spheres'))} |")
        L.append("")
    if "triangles" in P:
        t = P["triangles"]
        L += [f"## Frame time against triangle count ({t['width']}x{t['height']}, one sphere)", "",
              "| slices x stacks | triangles | phong ms | phong split | gouraud ms | gouraud split |",
              "|---|---:|---:|---|---:|---|"]
        for pt in t["points"]:
            ph, go = pt["parvo"]["phong"], pt["parvo"]["gouraud"]
            L.append(f"| {pt['slices']} x {pt['stacks']} | {pt['triangles']:,} | {fms(g(ph))} | {split(ph)} | "
                     f"{fms(g(go))} | {split(go)} |")
        L.append("")
    if "finer" in P:
        t = P["finer"]
        L += [f"## phong_spheres with finer spheres ({t['width']}x{t['height']}, parvo and llvmpipe)", "",
              "| spheres | triangles | parvo ms | split | llvmpipe ms | parvo / llvmpipe |",
              "|---|---:|---:|---|---:|---:|"]
        for pt in t["points"]:
            p = pt["parvo"]
            L.append(f"| {64 * pt['subdiv']} x {32 * pt['subdiv']} (x{pt['subdiv']}) | {pt['triangles']:,} | "
                     f"{fms(g(p))} | {split(p)} | {fms(pt['llvmpipe'])} | {fratio(g(p), pt['llvmpipe'])} |")
        L.append("")
    if "texture" in P:
        t = P["texture"]
        L += [f"## Frame time against texture size ({t['width']}x{t['height']}, plane_grazing, same picture)", "",
              "| texture | trilinear ms | fpa ms | fpa split | load ms (decode + pyramid) |",
              "|---|---:|---:|---|---:|"]
        for pt in t["points"]:
            tr, fp = pt["parvo"]["trilinear"], pt["parvo"]["fpa"]
            L.append(f"| {pt['size']}² | {fms(g(tr))} | {fms(g(fp))} | {split(fp)} | {fms(g(tr, 'load_ms'))} |")
        L.append("")
    if "lights" in P:
        t = P["lights"]
        L += [f"## Frame time against the number of lights ({t['width']}x{t['height']}, phong_spheres)", "",
              "| lights | phong ms | phong split | gouraud ms | gouraud split |", "|---:|---:|---|---:|---|"]
        for pt in t["points"]:
            ph, go = pt["parvo"]["phong"], pt["parvo"]["gouraud"]
            L.append(f"| {pt['lights']} | {fms(g(ph))} | {split(ph)} | {fms(g(go))} | {split(go)} |")
        L.append("")
    if "aniso" in P:
        t = P["aniso"]
        L += [f"## Frame time against max anisotropy ({t['width']}x{t['height']}, plane_grazing; "
              f"trilinear: {fms(g(t['trilinear']))} ms)", "",
              "| --max-aniso | fpa ms | fpa / trilinear | ewa ms | ewa / trilinear |", "|---:|---:|---:|---:|---:|"]
        tri = g(t["trilinear"])
        for pt in t["points"]:
            fp, ew = g(pt["parvo"]["fpa"]), g(pt["parvo"]["ewa"])
            L.append(f"| {pt['max_aniso']} | {fms(fp)} | {fratio(fp, tri)} | {fms(ew)} | {fratio(ew, tri)} |")
        L.append("")
    return "\n".join(L) + "\n"


def plots(S, out):
    """The perf_*.png plots; a message and nothing else without matplotlib."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        log("matplotlib is not installed: plots skipped (pip install matplotlib)")
        return []
    made = []
    P = S["parts"]
    sub = f"{S['threads']} threads, {S['date']}"

    def save(fig, name):
        fig.tight_layout()
        path = out / f"perf_{name}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        made.append(path)

    def stacked(ax, xs, pts, title, xlabel, labels=None):
        """Phase split of one series as stacked bars (ms)."""
        colors = {"setup_ms": "#7570b3", "raster_ms": "#1b9e77", "shade_ms": "#d95f02", "other_ms": "#999999"}
        pos = range(len(xs))
        bottom = [0.0] * len(xs)
        for k in PHASES:
            vals = [(p or {}).get(k) or 0.0 for p in pts]
            ax.bar(pos, vals, 0.6, bottom=bottom, label=k[:-3], color=colors[k])
            bottom = [b + v for b, v in zip(bottom, vals)]
        ax.set_xticks(list(pos))
        ax.set_xticklabels(labels or [str(x) for x in xs], fontsize=7, rotation=30)
        ax.set_ylabel("ms (median frame)")
        ax.set_xlabel(xlabel)
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=7)

    def lines(ax, xs, series, xlabel, title, logx=True, ticks=None):
        for name, ys, style in series:
            pairs = [(x, y) for x, y in zip(xs, ys) if y]
            if pairs:
                ax.plot([p[0] for p in pairs], [p[1] for p in pairs], style, label=name, markersize=4)
        if logx:
            ax.set_xscale("log", base=2)
        ax.set_xticks(xs)
        ax.set_xticklabels(ticks or [f"{x:g}" for x in xs], fontsize=7)
        ax.minorticks_off()
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("ms per frame (median)")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)

    if "matrix" in P:
        m = P["matrix"]
        rows = m["rows"]
        fig, ax = plt.subplots(figsize=(11, 4.2))
        labels = [("plane " if r["scene"] == "plane_grazing" else "spheres ")
                  + (r["filter"] if r["scene"] == "plane_grazing" else
                     (r["shading"].split(" ")[0] if r["filter"] == "trilinear" else f"phong {r['filter']}"))
                  for r in rows]
        x = list(range(len(rows)))
        pv = [g(r["parvo"]) for r in rows]
        lv = [r["llvmpipe_ms"] for r in rows]
        w = 0.4
        b1 = ax.bar([i - w / 2 for i, v in zip(x, pv) if v], [v for v in pv if v], w, label="parvo",
                    color="#d95f02")
        b2 = ax.bar([i + w / 2 for i, v in zip(x, lv) if v], [v for v in lv if v], w,
                    label="llvmpipe (plane: same filter, aniso16 for fpa/ewa; spheres: its phong trilinear)",
                    color="#1b9e77")
        ax.bar_label(b1, labels=[fms(v) for v in pv if v], fontsize=6, padding=1)
        ax.bar_label(b2, labels=[fms(v) for v in lv if v], fontsize=6, padding=1)
        ax.set_yscale("log")
        ax.set_xticks(x)
        ax.set_xticklabels(labels, fontsize=7, rotation=35, ha="right")
        ax.set_ylabel("ms per frame (median, log)")
        ax.set_title(f"Bench scenes, every filter and shading mode, {m['width']}x{m['height']}, {sub}", fontsize=9)
        ax.legend(fontsize=7)
        save(fig, "matrix")
    if "resolution" in P:
        pts = P["resolution"]["points"]
        xs = [p["pixels"] / 1e6 for p in pts]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
        series = []
        for key, lkey, col in (("plane trilinear", "plane trilinear", "C0"), ("plane fpa", "plane aniso16", "C1"),
                               ("phong_spheres", "phong_spheres", "C2")):
            series.append((f"parvo {key}", [g(p["parvo"].get(key)) for p in pts], f"{col}o-"))
            series.append((f"llvmpipe {lkey}", [p["llvmpipe"].get(lkey) for p in pts], f"{col}s--"))
        lines(a1, xs, series, "resolution (log of the pixel count)", f"Frame time vs resolution, {sub}",
              ticks=[f"{p['width']}x{p['height']}" for p in pts])
        stacked(a2, xs, [p["parvo"].get("phong_spheres") for p in pts], "parvo phong_spheres: where the time goes",
                "resolution", [f"{p['height']}p" for p in pts])
        save(fig, "resolution")
    if "triangles" in P:
        t = P["triangles"]
        pts = t["points"]
        xs = [p["triangles"] for p in pts]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
        lines(a1, xs, [("phong", [g(p["parvo"]["phong"]) for p in pts], "C0o-"),
                       ("gouraud", [g(p["parvo"]["gouraud"]) for p in pts], "C1s-")],
              "triangles (one UV sphere)", f"Frame time vs triangle count, {t['width']}x{t['height']}, {sub}",
              ticks=[f"{n / 1000:.0f}k" for n in xs])
        stacked(a2, xs, [p["parvo"]["phong"] for p in pts], "phong: where the time goes", "triangles",
                [f"{n / 1000:.0f}k" for n in xs])
        save(fig, "triangles")
    if "texture" in P:
        t = P["texture"]
        pts = t["points"]
        xs = [p["size"] for p in pts]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
        lines(a1, xs, [("render, trilinear", [g(p["parvo"]["trilinear"]) for p in pts], "C0o-"),
                       ("render, fpa", [g(p["parvo"]["fpa"]) for p in pts], "C1s-"),
                       ("load: decode + pyramid", [g(p["parvo"]["trilinear"], "load_ms") for p in pts], "C7^--")],
              "texture side (texels)", f"Frame time vs texture size, plane_grazing {t['width']}x{t['height']}, {sub}")
        stacked(a2, xs, [p["parvo"]["fpa"] for p in pts], "fpa: where the time goes", "texture side")
        save(fig, "texture")
    if "lights" in P:
        t = P["lights"]
        pts = t["points"]
        xs = [p["lights"] for p in pts]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
        lines(a1, xs, [("phong (per pixel)", [g(p["parvo"]["phong"]) for p in pts], "C0o-"),
                       ("gouraud (per vertex)", [g(p["parvo"]["gouraud"]) for p in pts], "C1s-")],
              "point lights", f"Frame time vs lights, phong_spheres {t['width']}x{t['height']}, {sub}")
        stacked(a2, xs, [p["parvo"]["phong"] for p in pts], "phong: where the time goes", "lights")
        save(fig, "lights")
    if "aniso" in P:
        t = P["aniso"]
        pts = t["points"]
        xs = [p["max_aniso"] for p in pts]
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
        tri = g(t["trilinear"])
        lines(a1, xs, [("fpa", [g(p["parvo"]["fpa"]) for p in pts], "C0o-"),
                       ("ewa", [g(p["parvo"]["ewa"]) for p in pts], "C3s-"),
                       ("trilinear (no anisotropy)", [tri] * len(xs), "k:")],
              "--max-aniso", f"Frame time vs max anisotropy, plane_grazing {t['width']}x{t['height']}, {sub}")
        stacked(a2, xs, [p["parvo"]["fpa"] for p in pts], "fpa: where the time goes", "--max-aniso")
        save(fig, "aniso")
    return made


# ---------------------------------------------------------------- main

def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", default=",".join(PARTS), help="comma list of parts: " + " ".join(PARTS))
    ap.add_argument("--width", type=int, default=1920, help="matrix, triangles, texture, lights")
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--aniso-width", type=int, default=960)
    ap.add_argument("--aniso-height", type=int, default=540)
    ap.add_argument("--threads", type=int, default=2, help="parvo --threads and LP_NUM_THREADS")
    ap.add_argument("--frames", type=int, default=7, help="frames per mode in the matrix")
    ap.add_argument("--sweep-frames", type=int, default=3, help="frames per point of the sweeps")
    ap.add_argument("--rounds", type=int, default=1, help="matrix rounds (median of the round medians)")
    ap.add_argument("--sweep-rounds", type=int, default=1,
                    help="passes over each sweep (median of the pass medians, point by point)")
    ap.add_argument("--quick", action="store_true", help="smoke test: small images, few points, 2 frames")
    ap.add_argument("--docs", action="store_true", help="copy the plots to docs/img/perf_*.png")
    ap.add_argument("--peers", type=Path, default=REPO.parent / "shared" / "peers")
    ap.add_argument("--skip-peers", action="store_true")
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "out" / "suite")
    ap.add_argument("--parvo", help="use this parvo binary (no build)")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--report-only", action="store_true", help="redraw suite.md and the plots from suite.json")
    a = ap.parse_args()
    a.out = a.out.resolve()
    a.out.mkdir(parents=True, exist_ok=True)
    a.peers = a.peers.resolve()
    parts = [p.strip() for p in a.only.split(",") if p.strip()]
    bad = [p for p in parts if p not in PARTS]
    if bad:
        sys.exit(f"suite: unknown part(s) {bad}; expected {PARTS}")
    a.resolutions, a.spheres, a.texture_sizes = RESOLUTIONS, SPHERES, TEXTURE_SIZES
    a.subdivs = SUBDIVS
    a.light_counts, a.aniso = LIGHT_COUNTS, ANISO
    if a.quick:
        a.width, a.height, a.aniso_width, a.aniso_height = 480, 270, 320, 180
        a.frames = a.sweep_frames = 2
        a.resolutions = [(320, 180), (640, 360)]
        a.spheres = SPHERES[:2]
        a.subdivs = [1, 2]
        a.texture_sizes = [256, 512]
        a.light_counts = [1, 4]
        a.aniso = [1, 4]

    if a.report_only:
        S = json.load(open(a.out / "suite.json"))
    else:
        (a.out / "cache").mkdir(exist_ok=True)
        exe = bench.build_parvo(SimpleNamespace(parvo=a.parvo, no_build=a.no_build, out=a.out))
        git = bench.run(["git", "-C", REPO, "describe", "--always", "--dirty"], check=False).stdout.strip() or "?"
        cpu = "?"
        try:
            cpu = next(ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo") if ln.startswith("model name"))
        except (OSError, StopIteration):
            pass
        S = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "cpu": cpu, "cpu_count": os.cpu_count(),
             "threads": a.threads, "git": git, "notes": [], "parts": {},
             "command": "python3 bench/suite.py " + " ".join(sys.argv[1:]),
             "load_before": " ".join(f"{x:.2f}" for x in os.getloadavg())}
        peers_ok = False
        if a.skip_peers:
            S["notes"].append("llvmpipe skipped (--skip-peers).")
        else:
            peers_ok, why = bench.peers_available(a.peers)
            if peers_ok:
                S["llvmpipe"] = why
            else:
                S["notes"].append(f"llvmpipe skipped: {why}.")
                log(S["notes"][-1])
        rn = Runner(a, exe, peers_ok)
        t0 = time.perf_counter()
        try:
            for part in parts:
                t1 = time.perf_counter()
                fn = globals()[f"part_{part}"]
                if part == "matrix":
                    S["parts"][part] = fn(rn, a)  # has its own --rounds
                else:
                    S["parts"][part] = merge([fn(rn, a) for _ in range(a.sweep_rounds)])
                    S["parts"][part]["rounds"] = a.sweep_rounds
                log(f"{part}: {time.perf_counter() - t1:.0f} s")
        finally:
            rn.close()
        S["seconds"] = time.perf_counter() - t0
        S["load_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
        with open(a.out / "suite.json", "w") as f:
            json.dump(S, f, indent=1)
            f.write("\n")
    md = report(S)
    (a.out / "suite.md").write_text(md)
    sys.stdout.write(md)
    made = plots(S, a.out)
    if made:
        log("plots: " + " ".join(str(p) for p in made))
    if a.docs:
        dst = REPO / "docs" / "img"
        for p in made:
            shutil.copy2(p, dst / p.name)
            log(f"copied {p.name} to docs/img ({p.stat().st_size // 1024} KB)")


if __name__ == "__main__":
    main()
