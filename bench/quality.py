#!/usr/bin/env python3
"""plane_grazing quality: every filter and supersampled renders against the
ground truth, overall and in the far / mid / near bands, with crops of the
same regions side by side.

    python3 bench/quality.py                   # 1920x1080, ~1 min on 2 cores (+ ~4.5 min once for the truths)
    python3 bench/quality.py --docs            # also write docs/img/quality_*.png
    python3 bench/quality.py --width 480 --height 270 --no-truth-check   # smoke test
    python3 bench/quality.py --truth parvo --truth-spp 256   # parvo's own sampled truth instead

What it does, in one run:

1. renders plane_grazing with parvo for nearest, bilinear, trilinear, fpa
   and ewa (1 spp), and supersampled: bilinear (no mip-maps) at --spp 4 and
   16, trilinear at --spp 4 (each sample's footprint is 1/sqrt(spp) of a
   pixel per axis, so its mip level drops by log2(sqrt(spp)));
2. makes the ground truth (SCENES.md: a box pixel filter over the bilinear
   texture): by default bench/truth_exact.py, the integral computed almost
   exactly (cached in bench/out/cache by a hash of the script, the size and
   the node count), or with --truth parvo `parvo render --filter bilinear
   --spp --truth-spp` (cached by a hash of the binary, the scene folder and
   the arguments, as run.py does); unless --no-truth-check, its refinement
   (the exact truth at twice the Gauss nodes, a parvo truth at 4x the
   samples) measures the truth's own error; --parvo-truth-check also
   measures parvo's --truth-spp and 4x --truth-spp truths against the exact
   one;
3. where llvmpipe is installed (bash bench/install_peers.sh), renders its
   nearest, bilinear, trilinear and aniso16 images with the peer script;
4. measures every image with `parvo compare --json` over the SCENES.md mask
   and its far / mid / near bands (PSNR sRGB and linear, SSIM on the mask,
   max error);
5. composes crops of the same far-, mid- and near-band regions of every
   image (nearest-neighbour enlarged, grey: the scene is black and white)
   into quality_far.png, quality_mid.png and quality_near.png, labelled
   with the band's PSNR, the truth first.

Writes bench/out/quality/ (--out): quality.md (also printed), quality.json,
the renders, the crop sheets; --docs copies the sheets to docs/img/.
"""
import argparse
import json
import math
import os
import shutil
import sys
import time
from pathlib import Path
from types import SimpleNamespace

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run as bench  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
PLANE = REPO / "scenes" / "bench" / "plane_grazing.toml"
MASKS = ["plane_grazing", "plane_grazing:far", "plane_grazing:mid", "plane_grazing:near"]
# (label, parvo arguments)
PARVO_IMAGES = [
    ("nearest", ["--filter", "nearest"]),
    ("bilinear", ["--filter", "bilinear"]),
    ("trilinear", ["--filter", "trilinear"]),
    ("fpa", ["--filter", "fpa"]),
    ("ewa", ["--filter", "ewa"]),
    ("area", ["--filter", "area"]),
    ("bilinear 4 spp", ["--filter", "bilinear", "--spp", "4"]),
    ("bilinear 16 spp", ["--filter", "bilinear", "--spp", "16"]),
    ("trilinear 4 spp", ["--filter", "trilinear", "--spp", "4"]),
]
PEER_MODES = ["nearest", "bilinear", "trilinear", "aniso16"]


def log(msg):
    print(f"[quality] {msg}", file=sys.stderr, flush=True)


def crop_boxes(width, height, crop_w=160):
    """The crop rectangles (left, top, right, bottom; right/bottom exclusive)
    in the far, mid and near bands of SCENES.md, centred horizontally, at
    most 64 rows high: far from just below the plane's far edge (0.3565 H)
    down; mid the last rows of its band (0.42 H .. 0.60 H), where the checks
    are about to be resolved; near the first rows of its band (0.60 H ..)."""
    w = min(crop_w, width)
    left = (width - w) // 2

    def box(top, bottom):
        top, bottom = int(math.ceil(top)), int(math.ceil(bottom))  # bottom exclusive
        top = max(top, bottom - 64)
        return (left, top, left + w, max(top + 1, bottom))
    far_top = int(math.ceil(0.3565 * height + 1))
    mid_end = int(math.ceil(0.60 * height))
    return {"far": box(far_top, min(far_top + 64, math.ceil(0.42 * height))),
            "mid": box(max(math.ceil(0.42 * height), mid_end - 64), mid_end),
            "near": box(mid_end, min(height, mid_end + 64))}


def compose(tiles, path, scale, columns=3):
    """Labelled crops in a grid, grey, nearest-neighbour enlarged by scale."""
    from PIL import Image, ImageDraw
    label_h = 14
    tw = max(t.width for _, t in tiles) * scale
    th = max(t.height for _, t in tiles) * scale
    rows = (len(tiles) + columns - 1) // columns
    pad = 4
    sheet = Image.new("L", (columns * (tw + pad) + pad, rows * (th + label_h + pad) + pad), 255)
    d = ImageDraw.Draw(sheet)
    for k, (label, t) in enumerate(tiles):
        r, c = divmod(k, columns)
        x = pad + c * (tw + pad)
        y = pad + r * (th + label_h + pad)
        d.text((x, y), label, fill=0)
        sheet.paste(t.convert("L").resize((t.width * scale, t.height * scale), Image.NEAREST), (x, y + label_h))
    sheet.save(path, optimize=True)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--truth", choices=bench.TRUTH_KINDS, default="exact",
                    help="ground truth: exact (bench/truth_exact.py, the default) or parvo (--filter bilinear "
                         "--spp --truth-spp)")
    ap.add_argument("--truth-spp", type=int, default=256, help="samples per pixel of a parvo truth")
    ap.add_argument("--truth-nodes", type=int, help="Gauss points per piece of the exact truth (default: the script's)")
    ap.add_argument("--no-truth-check", action="store_true",
                    help="skip the truth's refinement (exact: 2x the nodes; parvo: 4x the samples)")
    ap.add_argument("--parvo-truth-check", action="store_true",
                    help="with the exact truth, also measure parvo's --truth-spp and 4x --truth-spp truths against it")
    ap.add_argument("--force-truth", action="store_true")
    ap.add_argument("--crop-scale", type=int, default=2)
    ap.add_argument("--peers", type=Path, default=REPO.parent / "shared" / "peers")
    ap.add_argument("--skip-peers", action="store_true")
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "out" / "quality")
    ap.add_argument("--cache", type=Path, default=REPO / "bench" / "out" / "cache",
                    help="where ground truths are kept (shared with run.py)")
    ap.add_argument("--parvo", help="use this parvo binary (no build)")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--docs", action="store_true", help="copy the crop sheets to docs/img/quality_*.png")
    a = ap.parse_args()
    out = a.out.resolve()
    cache = a.cache.resolve()
    for d in (out, cache, out / "parvo", out / "llvmpipe", out / "cache"):
        d.mkdir(parents=True, exist_ok=True)
    W, H = a.width, a.height
    exe = bench.build_parvo(SimpleNamespace(parvo=a.parvo, no_build=a.no_build, out=out))
    rargs = SimpleNamespace(threads=a.threads, width=W, height=H)
    Q = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "width": W, "height": H,
         "git": bench.run(["git", "-C", REPO, "describe", "--always", "--dirty"], check=False).stdout.strip(),
         "command": "python3 bench/quality.py " + " ".join(sys.argv[1:]), "notes": [], "images": {}}

    # 1. parvo renders.
    images = {}
    for label, extra in PARVO_IMAGES:
        png = out / "parvo" / f"plane_{label.replace(' ', '_')}_{W}x{H}.png"
        log(f"parvo {label}")
        r = bench.parvo_render(exe, PLANE, png, rargs, extra, 1, stats=True)
        if r["ok"]:
            images[f"parvo {label}"] = png
            Q["images"][f"parvo {label}"] = {"args": " ".join(extra), "render_ms": r["render_ms"]}
        else:
            Q["notes"].append(f"parvo {label} failed: {bench.headline(r['error'])}")

    # 2. Ground truth (and its own accuracy).
    nodes = a.truth_nodes
    if a.truth == "exact" and nodes is None:
        nodes = bench.exact_default_nodes()
    tr = bench.make_truth(a.truth, exe, cache, W, H, a.threads, a.truth_spp, nodes, a.force_truth)
    if not tr["png"]:
        sys.exit(f"quality: no ground truth ({tr['label']}): {tr.get('error')}")
    truth_png = tr["png"]
    Q["truth"] = tr["args"]
    Q["truth_label"] = tr["label"]
    Q["truth_how"] = bench.truth_how(tr)
    checks = {}   # name -> (image, reference)
    if not a.no_truth_check:
        spp2, nodes2, name = bench.truth_check_spec(a.truth, a.truth_spp, nodes)
        ck = bench.make_truth(a.truth, exe, cache, W, H, a.threads, spp2, nodes2, a.force_truth)
        if ck["png"]:
            checks[name] = (truth_png, ck["png"])
            Q["truth_check_name"] = name
            Q["truth_check"] = ck["args"]
            Q["truth_check_how"] = bench.truth_how(ck)
        else:
            Q["notes"].append(f"truth check ({ck['label']}) failed: {ck.get('error')}")
    if a.parvo_truth_check and a.truth == "exact":
        for spp in (a.truth_spp, 4 * a.truth_spp):
            pt = bench.make_truth("parvo", exe, cache, W, H, a.threads, spp, None, a.force_truth)
            if pt["png"]:
                checks[f"parvo truth {spp} spp vs the exact truth"] = (pt["png"], truth_png)
            else:
                Q["notes"].append(f"parvo truth {spp} spp failed: {pt.get('error')}")

    # 3. llvmpipe.
    if not a.skip_peers:
        ok, why = bench.peers_available(a.peers.resolve())
        if ok:
            Q["llvmpipe"] = why
            log("llvmpipe plane_grazing")
            r = bench.run_peer(a.peers.resolve(), "plane_grazing_gl.py", out / "llvmpipe",
                               SimpleNamespace(threads=a.threads, width=W, height=H, frames=1))
            if r["ok"]:
                for m in PEER_MODES:
                    p = out / "llvmpipe" / f"plane_grazing_llvmpipe_{m}_{W}x{H}.png"
                    if p.exists():
                        images[f"llvmpipe {m}"] = p
            else:
                Q["notes"].append("llvmpipe failed: " + bench.headline(r["error"]))
        else:
            Q["notes"].append(f"llvmpipe skipped: {why}")
    else:
        Q["notes"].append("llvmpipe skipped (--skip-peers)")

    # 4. Metrics.
    def measure(img, ref):
        res = {}
        for mask in MASKS:
            res[mask] = bench.compare(exe, img, ref, mask, ssim=(mask == "plane_grazing"))
        return res
    Q["quality"] = {}
    for name, png in images.items():
        log(f"compare {name}")
        Q["quality"][name] = measure(png, truth_png)
    Q["truth_checks"] = {}
    for name, (img, ref) in checks.items():
        log(f"compare {name}")
        Q["truth_checks"][name] = measure(img, ref)
    Q["mask_pixels"] = {m: Q["quality"][next(iter(Q["quality"]))][m].get("pixels") for m in MASKS} \
        if Q["quality"] else {}

    # 5. Crops.
    try:
        from PIL import Image
        boxes = crop_boxes(W, H)
        Q["crops"] = {}
        for band, bx in boxes.items():
            tiles = [(f"truth ({Q['truth_label']})", Image.open(truth_png).crop(bx))]
            for name, png in images.items():
                q = Q["quality"][name][f"plane_grazing:{band}"]
                psnr = bench.db(q.get("psnr_srgb")) if q.get("ok") else "?"
                tiles.append((f"{name}: {psnr} dB ({band})", Image.open(png).crop(bx)))
            path = compose(tiles, out / f"quality_{band}.png", a.crop_scale)
            Q["crops"][band] = {"box": bx, "png": str(path), "bytes": path.stat().st_size}
            log(f"crops {band}: {path} ({path.stat().st_size // 1024} KB), box {bx}")
            if a.docs:
                shutil.copy2(path, REPO / "docs" / "img" / path.name)
    except ImportError:
        Q["notes"].append("Pillow is not installed: crop sheets skipped")

    md = report(Q)
    (out / "quality.md").write_text(md)
    with open(out / "quality.json", "w") as f:
        json.dump(bench.jsonable(Q), f, indent=1)
        f.write("\n")
    sys.stdout.write(md)


def report(Q):
    L = [f"# plane_grazing quality, {Q['width']}x{Q['height']} ({Q['date']}, parvo {Q['git']})", "",
         f"Command: `{Q['command']}`. Truth ({Q.get('truth_label', '?')}): `{Q['truth']}` "
         f"({Q.get('truth_how', '?')}). llvmpipe: {Q.get('llvmpipe', 'not run')}.", ""]
    if Q.get("truth_check"):
        L += [f"The truth's own accuracy is measured against `{Q['truth_check']}` ({Q.get('truth_check_how', '?')}).",
              ""]
    for n in Q["notes"]:
        L += [f"> {n}", ""]
    px = Q.get("mask_pixels", {})
    L += [f"PSNR in dB (sRGB codes / 255) over the SCENES.md mask ({px.get('plane_grazing', '?')} pixels) and its "
          f"bands (far {px.get('plane_grazing:far', '?')}, mid {px.get('plane_grazing:mid', '?')}, "
          f"near {px.get('plane_grazing:near', '?')} pixels); SSIM (gaussian 11x11) and max error (8-bit codes) "
          "over the mask.", "",
          "| image | render ms | mask | far | mid | near | mask, linear | SSIM | max error |",
          "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]

    def row(name, q, ms=None):
        c = [bench.db(q[m].get("psnr_srgb")) if q[m].get("ok") else "—" for m in MASKS]
        full = q["plane_grazing"]
        return (f"| {name} | {'—' if ms is None else f'{ms:.0f}'} | " + " | ".join(c) +
                f" | {bench.db(full.get('psnr_linear'))} | {bench.ss(full.get('ssim'))} | "
                f"{full.get('max_error', '—')} |")
    for name, q in Q["quality"].items():
        L.append(row(name, q, Q["images"].get(name, {}).get("render_ms")))
    if Q.get("truth_checks"):
        L += ["", "The truth's own accuracy (against its refinement; figures near these measure the truth's "
              "error as much as the image's), and other truths against it:", "",
              "| check | render ms | mask | far | mid | near | mask, linear | SSIM | max error |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        L += [row(name, q) for name, q in Q["truth_checks"].items()]
    if Q.get("crops"):
        L += [""]
        for band, c in Q["crops"].items():
            L.append(f"Crops, {band} band: columns {c['box'][0]}..{c['box'][2] - 1}, rows {c['box'][1]}.."
                     f"{c['box'][3] - 1}: `{c['png']}` ({c['bytes'] // 1024} KB).")
    return "\n".join(L) + "\n"


if __name__ == "__main__":
    main()
