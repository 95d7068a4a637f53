#!/usr/bin/env python3
"""Renders the pictures of docs/debugging.md: the `parvo render --debug`
views and `parvo mipmap --sheet`.

    python3 bench/debug_views.py               # into bench/out/debug/
    python3 bench/debug_views.py --docs        # and copy them to docs/img/ (debug_*.png, mip_sheet*.png)

Pictures (960x540 unless said):

- debug_mip_level.png: plane_grazing, `--debug mip-level` (trilinear, the
  scene's filter);
- debug_mip_level_filters.png: the same view for trilinear, fpa and ewa side
  by side (480x270 each, the plane's rows only);
- debug_anisotropy.png: plane_grazing, `--debug anisotropy`;
- debug_uv.png: plane_grazing, `--debug uv`;
- debug_normals.png: the showcase, `--debug normals` (1 spp);
- mip_sheet.png: `parvo mipmap examples/images/bricks_512.png --sheet`;
- mip_sheet_checker.png: the same for plane_grazing's 1024² checker.

Every PNG is re-saved with Pillow's optimizer (same pixels) and must stay
under 300 KB for the docs.
"""
import argparse
import os
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run as bench  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
PLANE = "scenes/bench/plane_grazing.toml"
SHOWCASE = "scenes/showcase.toml"
LIMIT = 300 * 1024


def log(msg):
    print(f"[debug_views] {msg}", file=sys.stderr, flush=True)


def parvo(exe, *args):
    cmd = [str(exe), *map(str, args)]
    log(" ".join(["parvo", *map(str, args)]))
    p = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"debug_views: {' '.join(cmd)} failed:\n{p.stderr.strip()}")
    return p


def optimise(path):
    from PIL import Image
    Image.open(path).save(path, optimize=True)
    return path.stat().st_size


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "out" / "debug")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--parvo", help="use this parvo binary (no build)")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--docs", action="store_true", help="copy the pictures to docs/img/")
    a = ap.parse_args()
    out = a.out.resolve()
    (out / "cache").mkdir(parents=True, exist_ok=True)
    exe = bench.build_parvo(SimpleNamespace(parvo=a.parvo, no_build=a.no_build, out=out))
    t = ["--threads", a.threads]
    size = ["--width", 960, "--height", 540]
    made = []

    def render(name, scene, *extra):
        png = out / f"{name}.png"
        parvo(exe, "render", scene, "-o", png, *size, *t, *extra)
        made.append(png)
        return png

    render("debug_mip_level", PLANE, "--debug", "mip-level")
    render("debug_anisotropy", PLANE, "--debug", "anisotropy")
    render("debug_uv", PLANE, "--debug", "uv")
    render("debug_normals", SHOWCASE, "--debug", "normals", "--spp", 1)

    # The mip-level view for three filters, the plane's rows only.
    from PIL import Image, ImageDraw
    tiles = []
    for f in ("trilinear", "fpa", "ewa"):
        png = out / f"mip_level_{f}_480.png"
        parvo(exe, "render", PLANE, "-o", png, "--width", 480, "--height", 270, *t,
              "--debug", "mip-level", "--filter", f)
        img = Image.open(png).convert("RGB")
        tiles.append((f, img.crop((0, 96, 480, 270))))  # the plane starts at row 96.2 of 270
    label_h, pad = 14, 4
    sheet = Image.new("RGB", (3 * 480 + 4 * pad, 174 + label_h + 2 * pad), "white")
    d = ImageDraw.Draw(sheet)
    for k, (f, img) in enumerate(tiles):
        x = pad + k * (480 + pad)
        d.text((x, pad), f"--filter {f}", fill="black")
        sheet.paste(img, (x, pad + label_h))
    p = out / "debug_mip_level_filters.png"
    sheet.save(p)
    made.append(p)

    for name, src in (("mip_sheet", "examples/images/bricks_512.png"),
                      ("mip_sheet_checker", "scenes/bench/plane_grazing_checker_1024.png")):
        png = out / f"{name}.png"
        parvo(exe, "mipmap", src, "--sheet", png)
        made.append(png)

    too_big = []
    for p in made:
        n = optimise(p)
        log(f"{p.name}: {n // 1024} KB")
        if n > LIMIT:
            too_big.append(p.name)
        if a.docs and p.name not in too_big:
            shutil.copy2(p, REPO / "docs" / "img" / p.name)
    if too_big:
        raise SystemExit(f"debug_views: over {LIMIT // 1024} KB, not copied: {too_big}")


if __name__ == "__main__":
    main()
