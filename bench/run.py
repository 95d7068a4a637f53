#!/usr/bin/env python3
"""parvo against Mesa llvmpipe on the two benchmark scenes of SCENES.md.

One command, one run, back to back on the same machine:

1. builds parvo (`cargo build --release -p parvo-cli`);
2. times llvmpipe (the peer scripts of ../shared/peers, LP_NUM_THREADS =
   --threads) and parvo (`parvo render ... --stats --repeat N`) on
   plane_grazing (parvo: nearest, bilinear, trilinear, fpa, ewa; llvmpipe:
   nearest, bilinear, trilinear, aniso16) and phong_spheres, scene by scene;
3. makes the ground truth of plane_grazing: by default bench/truth_exact.py,
   the SCENES.md integral computed almost exactly (numpy, ~1.5 min at 1080p;
   cached under bench/out/cache by a hash of the script, the size and the
   node count), with --truth parvo `parvo render --filter bilinear --spp
   --truth-spp` (cached by a hash of the binary, the scene folder and the
   arguments); --force-truth redoes it. Measures, with `parvo compare
   --json` (the one implementation of the metrics), the PSNR of every parvo
   filter and every llvmpipe mode against it over the SCENES.md mask and its
   far / mid / near bands, and parvo's phong_spheres against llvmpipe's; the
   truth's own error is measured against its refinement (the exact truth at
   twice the Gauss nodes, a parvo truth at 4x the samples; and, with
   --numpy-truth, against bench/truth_numpy.py; with --parvo-truth-check,
   parvo's sampled truth against the exact one);
4. writes a markdown table to stdout and bench/out/report.md, all figures
   to bench/out/report.json, and a bar plot of the frame times to
   bench/out/frame_times.png (matplotlib if present, else Pillow).

Times are medians over --frames frames (llvmpipe: after 3 warm-up frames;
parvo: after one warm-up render, --repeat frames, fewer for a mode slower
than --budget seconds in all, at least 3), in milliseconds; with --rounds K the whole timing
sequence is repeated K times and the median of the K medians is reported.
llvmpipe's "finish" time (draw + glFinish) is the one the ratios use; its
time with the framebuffer read back is shown beside it. A second ratio uses
the fastest frame of each side, which background load on a shared machine
disturbs less than the median.

    python3 bench/run.py                       # 1920x1080, 2 threads, 20 frames
    python3 bench/run.py --width 480 --height 270 --frames 3
    python3 bench/run.py --truth parvo --truth-spp 256   # parvo's own sampled truth
    python3 bench/run.py --skip-peers          # parvo only
"""
import argparse
import hashlib
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

REPO = Path(__file__).resolve().parent.parent
PARVO_FILTERS = ["nearest", "bilinear", "trilinear", "fpa", "ewa", "area"]
LLVMPIPE_MODES = ["nearest", "bilinear", "trilinear", "aniso16"]
# The llvmpipe mode each parvo filter is timed against.
PEER_OF = {"nearest": "nearest", "bilinear": "bilinear", "trilinear": "trilinear",
           "fpa": "aniso16", "ewa": "aniso16", "area": "aniso16"}
# Heat maps share one full scale (8-bit codes) per scene, so they compare.
PLANE_HEAT_SCALE = 64
PHONG_HEAT_SCALE = 8
MASKS = ["plane_grazing", "plane_grazing:far", "plane_grazing:mid", "plane_grazing:near"]


def log(msg):
    print(f"[bench] {msg}", file=sys.stderr, flush=True)


def run(cmd, env=None, cwd=None, check=True):
    """Runs cmd, returns CompletedProcess (text); raises with its output on failure."""
    p = subprocess.run([str(c) for c in cmd], env=env, cwd=cwd, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} exited {p.returncode}:\n{p.stdout}{p.stderr}")
    return p


def headline(text):
    """The line of a tool's error output worth quoting: the first that says
    "error", else the last."""
    lines = [ln.strip() for ln in (text or "").splitlines() if ln.strip()]
    for ln in lines:
        if "error" in ln.lower():
            return ln
    return lines[-1] if lines else "?"


def fnum(v):
    """A number from `parvo compare --json` ("inf" for identical images)."""
    if v is None:
        return None
    return float(v)


def jsonable(o):
    """Infinite floats as the string "inf" (JSON has no infinity)."""
    if isinstance(o, float) and math.isinf(o):
        return "inf" if o > 0 else "-inf"
    if isinstance(o, dict):
        return {k: jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [jsonable(v) for v in o]
    return o


def unjsonable(o):
    """The inverse of jsonable: "inf" back to float infinity."""
    if o == "inf":
        return math.inf
    if o == "-inf":
        return -math.inf
    if isinstance(o, dict):
        return {k: unjsonable(v) for k, v in o.items()}
    if isinstance(o, list):
        return [unjsonable(v) for v in o]
    return o


def median(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


# ---------------------------------------------------------------- parvo

def build_parvo(args):
    if args.parvo:
        return Path(args.parvo)
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    exe = target / "release" / "parvo"
    if not args.no_build:
        log("cargo build --release -p parvo-cli")
        p = subprocess.run(["cargo", "build", "--release", "-p", "parvo-cli"], cwd=REPO)
        if p.returncode != 0:
            sys.exit("bench: cargo build failed")
    if not exe.exists():
        sys.exit(f"bench: {exe} not found (build it, or pass --parvo)")
    # Pin this build for the whole run: the target folder may be rebuilt meanwhile.
    h = hashlib.sha256()
    file_digest(h, exe)
    pinned = args.out.resolve() / "cache" / f"parvo-{h.hexdigest()[:16]}"
    if not pinned.exists():
        tmp = pinned.with_suffix(".tmp")
        shutil.copy2(exe, tmp)
        os.replace(tmp, pinned)
    for old in pinned.parent.glob("parvo-*"):
        if old != pinned:
            old.unlink()
    return pinned


def parse_stats(text):
    """The `--stats` JSON line(s) of `parvo render`: the last JSON object
    with a render time, and the frame time in ms (the median when several
    frames are reported)."""
    found = []
    for line in text.splitlines():
        line = line.strip()
        if not (line.startswith("{") and line.endswith("}")):
            continue
        try:
            obj = json.loads(line)
        except ValueError:
            continue
        if isinstance(obj, dict) and any(k.startswith("render_ms") for k in obj):
            found.append(obj)
    if not found:
        return None, None
    last = found[-1]
    for key in ("render_ms_median", "median_render_ms"):
        if isinstance(last.get(key), (int, float)):
            return last, float(last[key])
    v = last.get("render_ms")
    if isinstance(v, list) and v:
        return last, float(statistics.median(v))
    if len(found) > 1 and all(isinstance(o.get("render_ms"), (int, float)) for o in found):
        return last, float(statistics.median(o["render_ms"] for o in found))
    if isinstance(v, (int, float)):
        return last, float(v)
    return last, None


def parvo_render(exe, scene, out_png, args, extra, repeat, stats=True):
    cmd = [exe, "render", scene, *extra, "--threads", args.threads,
           "--width", args.width, "--height", args.height, "-o", out_png]
    if stats:
        cmd[3:3] = ["--stats", "--repeat", repeat]
    env = dict(os.environ, RAYON_NUM_THREADS=str(args.threads))
    t0 = time.perf_counter()
    p = run(cmd, env=env, cwd=REPO, check=False)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        return {"ok": False, "cmd": " ".join(map(str, cmd)),
                "error": (p.stderr or p.stdout).strip()[-2000:]}
    obj, ms = parse_stats(p.stdout)
    if obj is None:
        obj, ms = parse_stats(p.stderr)
    return {"ok": True, "cmd": " ".join(map(str, cmd)), "stats": obj, "render_ms": ms,
            "wall_s": wall, "png": str(out_png)}


def parvo_timed(exe, scene, out_png, args, extra):
    """One warm-up render (as llvmpipe has warm-up frames), then --frames
    renders, fewer for slow modes: as many as fit in --budget seconds, at
    least 3."""
    warm = parvo_render(exe, scene, out_png, args, extra, 1)
    if not warm["ok"]:
        return warm
    n = args.frames
    if warm["render_ms"]:
        n = max(3, min(args.frames, int(args.budget * 1000.0 / warm["render_ms"])))
    r = parvo_render(exe, scene, out_png, args, extra, n)
    r["frames"] = n
    r["warmup_ms"] = warm["render_ms"]
    return r


def compare(exe, a, b, mask="all", ssim=False, heatmap=None, heat_scale=None):
    cmd = [exe, "compare", a, b, "--mask", mask, "--json"]
    if not ssim:
        cmd.append("--no-ssim")
    if heatmap:
        cmd += ["--heatmap", heatmap]
        if heat_scale:
            cmd += ["--heatmap-scale", heat_scale]
    p = run(cmd, check=False)
    if p.returncode != 0:
        return {"ok": False, "error": (p.stderr or p.stdout).strip()}
    r = json.loads(p.stdout.strip().splitlines()[-1])
    for k in ("psnr_srgb", "psnr_linear"):
        r[k] = fnum(r[k])
    r["ok"] = True
    return r


def file_digest(h, path):
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)


def truth_key(exe, scene, extra_args):
    """Hash of the parvo binary, every file of the scene's folder, and the arguments."""
    h = hashlib.sha256()
    file_digest(h, exe)
    folder = Path(scene).parent
    for f in sorted(folder.rglob("*")):
        if f.is_file():
            h.update(str(f.relative_to(folder)).encode())
            file_digest(h, f)
    h.update(json.dumps([str(a) for a in extra_args]).encode())
    return h.hexdigest()[:16]


# ---------------------------------------------------------------- ground truth

EXACT_SCRIPT = REPO / "bench" / "truth_exact.py"
TRUTH_KINDS = ("exact", "parvo")


def exact_default_nodes():
    """truth_exact.py's default Gauss points per piece (imports numpy)."""
    sys.path.insert(0, str(EXACT_SCRIPT.parent))
    import truth_exact
    return truth_exact.DEFAULT_NODES


def exact_key(width, height, nodes, script=EXACT_SCRIPT):
    """Cache key of an exact truth: the script's content, the size, the node count."""
    h = hashlib.sha256()
    file_digest(h, script)
    h.update(json.dumps([int(width), int(height), int(nodes)]).encode())
    return h.hexdigest()[:16]


def truth_label(kind, spp=None, nodes=None):
    return f"exact, {nodes} nodes" if kind == "exact" else f"parvo {spp} spp"


def make_truth(kind, exe, cache, width, height, threads, spp=256, nodes=None, force=False):
    """The plane_grazing ground truth, rendered or taken from `cache`:
    kind "exact" runs bench/truth_exact.py with `nodes` Gauss points per
    piece (key: the script's hash, the size, the node count); kind "parvo"
    runs `parvo render --filter bilinear --spp spp` (key: truth_key). The
    time it took is kept beside the PNG (.json), so a cached truth still
    says how long it took. Returns a dict: png (None on failure), kind,
    label, args, key, cached, seconds, error."""
    cache = Path(cache)
    scene = REPO / "scenes" / "bench" / "plane_grazing.toml"
    if kind == "exact":
        key = exact_key(width, height, nodes)
        png = cache / f"plane_grazing_exact_{width}x{height}_k{nodes}_{key}.png"
        args = f"python3 bench/truth_exact.py --width {width} --height {height} --nodes {nodes}"
    elif kind == "parvo":
        extra = ["--filter", "bilinear", "--spp", spp]
        key = truth_key(exe, scene, extra + ["--width", width, "--height", height, "--threads", threads])
        png = cache / f"plane_grazing_truth_{width}x{height}_spp{spp}_{key}.png"
        args = (f"parvo render scenes/bench/plane_grazing.toml --filter bilinear --spp {spp} "
                f"--width {width} --height {height}")
    else:
        raise ValueError(f"unknown truth kind {kind!r} (one of {', '.join(TRUTH_KINDS)})")
    info = {"kind": kind, "label": truth_label(kind, spp, nodes), "args": args, "key": key,
            "spp": spp if kind == "parvo" else None, "nodes": nodes if kind == "exact" else None}
    meta = png.with_name(png.stem + ".json")
    if png.exists() and not force:
        made = json.loads(meta.read_text()) if meta.exists() else {}
        log(f"truth ({info['label']}) cached: {png.name}")
        return dict(info, png=png, cached=True, seconds=made.get("seconds"))
    cache.mkdir(parents=True, exist_ok=True)
    tmp = png.with_name(png.stem + ".tmp.png")
    log(f"making the truth ({info['label']}): {args}")
    t0 = time.perf_counter()
    if kind == "exact":
        p = run([sys.executable, EXACT_SCRIPT, "--width", width, "--height", height, "--nodes", nodes,
                 "--quiet", "-o", tmp], check=False)
        error = None if p.returncode == 0 else headline(p.stderr or p.stdout)
    else:
        r = parvo_render(exe, scene, tmp, SimpleNamespace(threads=threads, width=width, height=height),
                         extra, 1, stats=False)
        error = None if r["ok"] else headline(r["error"])
    seconds = time.perf_counter() - t0
    if error or not tmp.exists():
        return dict(info, png=None, cached=False, seconds=seconds, error=error or "no image written")
    os.replace(tmp, png)
    meta.write_text(json.dumps({"seconds": seconds, "args": args,
                                "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}) + "\n")
    log(f"truth ({info['label']}) made in {seconds:.1f} s: {png.name}")
    return dict(info, png=png, cached=False, seconds=seconds)


def truth_check_spec(kind, spp, nodes):
    """The refinement that measures a truth's own accuracy: the exact truth
    at twice the nodes per piece, a parvo truth at 4x the samples. Returns
    (spp, nodes, check name)."""
    if kind == "exact":
        return spp, 2 * nodes, f"exact truth {nodes} nodes vs {2 * nodes} nodes"
    return 4 * spp, nodes, f"parvo truth {spp} spp vs {4 * spp} spp"


def truth_how(tr):
    """"made in 93.4 s" / "cached; made in 93.4 s" / "cached"."""
    s = tr.get("seconds")
    made = f"made in {s:.1f} s" if isinstance(s, (int, float)) else ""
    return ("cached; " + made if made else "cached") if tr.get("cached") else (made or "made")


# ---------------------------------------------------------------- llvmpipe

def peers_available(peers):
    """(True, renderer) if a headless llvmpipe context can be made, else (False, why)."""
    if not (peers / "plane_grazing_gl.py").exists():
        return False, f"no peer scripts in {peers}"
    probe = ("import sys; sys.path.insert(0, sys.argv[1]); "
             "from gl_context import create_context; "
             "ctx, b = create_context(); print(ctx.info['GL_RENDERER'] + ' via ' + b)")
    p = run([sys.executable, "-c", probe, peers], check=False)
    if p.returncode != 0:
        last = (p.stderr.strip().splitlines() or ["?"])[-1]
        return False, f"llvmpipe unavailable ({last}); run bench/install_peers.sh"
    return True, p.stdout.strip()


def peers_mask_pixels(peers, width, height):
    """The pixel count of the peers' own numpy version of the SCENES.md mask
    (common.PlaneGrazing.full_coverage_mask), as a cross-check; None if unavailable."""
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import common; "
            "print(int(common.PlaneGrazing.full_coverage_mask(int(sys.argv[2]), int(sys.argv[3])).sum()))")
    p = run([sys.executable, "-c", code, peers, width, height], check=False)
    try:
        return int(p.stdout.strip())
    except ValueError:
        return None


def run_peer(peers, script, out_dir, args, extra=()):
    env = dict(os.environ, LP_NUM_THREADS=str(args.threads), PEERS_OUT=str(out_dir))
    cmd = [sys.executable, peers / script, "--width", args.width, "--height", args.height,
           "--frames", args.frames, "--out", out_dir, *extra]
    p = run(cmd, env=env, check=False)
    if p.returncode != 0:
        return {"ok": False, "error": (p.stderr or p.stdout).strip()[-2000:]}
    return {"ok": True, "log": p.stdout.strip()}


# ---------------------------------------------------------------- report

def ms(v):
    return "—" if v is None else f"{v:.2f}"


def db(v):
    if v is None:
        return "—"
    return "inf" if math.isinf(v) else f"{v:.2f}"


def ss(v):
    return "—" if v is None else f"{v:.4f}"


def ratio(a, b):
    return "—" if a is None or b is None or b == 0 else f"{a / b:.2f}"


def quality_row(name, q, ceiling=None):
    """One table row; a PSNR within 3 dB of the truth's own accuracy
    (`ceiling`, per mask) gets a `*`."""
    ceiling = ceiling or {}

    def cell(mask, key="psnr_srgb"):
        v = q.get(mask, {}).get(key)
        c = ceiling.get((mask, key))
        mark = "*" if v is not None and c is not None and v >= c - 3.0 else ""
        return db(v) + mark
    m = q.get("plane_grazing", {})
    return (f"| {name} | {cell('plane_grazing')} | {cell('plane_grazing:far')} | {cell('plane_grazing:mid')} | "
            f"{cell('plane_grazing:near')} | {cell('plane_grazing', 'psnr_linear')} | {ss(m.get('ssim'))} | "
            f"{m.get('max_error', '—')} |")


def truth_ceiling(R):
    """The PSNRs of the truth against its refinement (the exact truth at 2x
    the nodes, a parvo truth at 4x the samples), per mask."""
    check = (R.get("truth") or {}).get("check")
    for name, q in R.get("truth_checks", {}).items():
        if isinstance(q, dict) and (name == check or (check is None and " spp vs " in name)):
            return {(mask, key): r.get(key) for mask, r in q.items() for key in ("psnr_srgb", "psnr_linear")
                    if r.get("ok")}
    return {}


def make_report(R):
    W, H, T = R["width"], R["height"], R["threads"]
    L = []
    L.append(f"# parvo vs Mesa llvmpipe, {W}x{H}, {T} threads")
    L.append("")
    L.append(f"{R['date']} · {R['cpu']} ({R['cpu_count']} CPUs) · parvo {R['git']} · "
             f"llvmpipe: {R.get('llvmpipe_renderer') or 'not run'} · load average "
             f"{R['load_before']} before, {R['load_after']} after")
    L.append("")
    for note in R["notes"]:
        L.append(f"> {note}")
    if R["notes"]:
        L.append("")
    L.append(f"## Frame times (median ms over {R['frames']} frames unless fewer are shown, {R['rounds']} round(s))")
    L.append("")
    L.append("| scene | parvo mode | parvo | (frames) | llvmpipe mode | llvmpipe (finish) | llvmpipe (readback) "
             "| parvo / llvmpipe (time; < 1: parvo faster) | same, fastest frames |")
    L.append("|---|---|---:|---:|---|---:|---:|---:|---:|")

    def min_ratio(pk, lk):
        return ratio(t.get("parvo_min", {}).get(pk), t.get("llvmpipe_finish_min", {}).get(lk))
    t = R["times"]

    def frames(key):
        return R["parvo_renders"].get(key, {}).get("frames", "—")
    for f in PARVO_FILTERS:
        p = t["parvo"].get(f"plane_grazing/{f}")
        peer = PEER_OF[f]
        lf = t["llvmpipe_finish"].get(f"plane_grazing/{peer}")
        lr = t["llvmpipe_readback"].get(f"plane_grazing/{peer}")
        L.append(f"| plane_grazing | {f} | {ms(p)} | {frames(f'plane_grazing/{f}')} | {peer} | {ms(lf)} | {ms(lr)} "
                 f"| {ratio(p, lf)} | {min_ratio(f'plane_grazing/{f}', f'plane_grazing/{peer}')} |")
    p = t["parvo"].get("phong_spheres")
    lf = t["llvmpipe_finish"].get("phong_spheres")
    lr = t["llvmpipe_readback"].get("phong_spheres")
    L.append(f"| phong_spheres | trilinear | {ms(p)} | {frames('phong_spheres')} | trilinear | {ms(lf)} | {ms(lr)} "
             f"| {ratio(p, lf)} | {min_ratio('phong_spheres', 'phong_spheres')} |")
    L.append("")
    tr = R.get("truth") or {}
    L.append("## plane_grazing quality: PSNR (dB, sRGB) against the ground truth"
             + (f" ({tr['label']})" if tr.get("label") else ""))
    L.append("")
    if tr:
        how = truth_how(tr) if "label" in tr else ("cached" if tr.get("cached") else
                                                  "rendered in %.1f s" % (tr.get("seconds") or 0))
        L.append(f"Ground truth: `{tr['args']}` ({how}, "
                 f"`{tr['png']}`). Mask of SCENES.md ({tr.get('mask_pixels', '?')} pixels; "
                 f"the peers' numpy mask: {tr.get('mask_pixels_peers') or '—'}); "
                 "bands far / mid / near; linear PSNR and SSIM (Gaussian 11x11, mean of R, G, B) over the whole mask.")
        if tr.get("check"):
            L.append("")
            L.append(f"Its own accuracy is measured against `{tr['check_args']}` ({tr.get('check_how', '?')}): "
                     f"the row \"{tr['check']}\" of the last table.")
        L.append("")
        L.append("| image | mask | far | mid | near | mask, linear | SSIM | max error |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---:|")
        ceiling = truth_ceiling(R)
        for name, q in R["quality"].items():
            L.append(quality_row(name, q, ceiling))
        finite = [v for v in ceiling.values() if v is not None and not math.isinf(v)]
        if finite:
            L.append("")
            L.append("`*`: within 3 dB of the truth's own accuracy (its PSNR against its refinement, below): "
                     "that figure measures the truth's error as much as the image's.")
        elif ceiling:
            L.append("")
            L.append("The truth is identical to its refinement over the whole mask (inf dB, below): these "
                     "figures are the images' own error.")
        checks = {k: v for k, v in R.get("truth_checks", {}).items() if isinstance(v, dict)}
        if checks:
            L.append("")
            L.append("Accuracy of the ground truth itself (PSNRs above it are not meaningful), and other truths "
                     "against it:")
            L.append("")
            L.append("| check | mask | far | mid | near | mask, linear | SSIM | max error |")
            L.append("|---|---:|---:|---:|---:|---:|---:|---:|")
            for name, q in checks.items():
                L.append(quality_row(name, q))
    else:
        L.append("No ground truth (not made or parvo renders skipped: see the notes above).")
    L.append("")
    if R.get("llvmpipe_cross"):
        L.append("## llvmpipe against its own aniso16 image (PSNR dB, sRGB)")
        L.append("")
        L.append("| llvmpipe mode | mask | far | mid | near | mask, linear | SSIM | max error |")
        L.append("|---|---:|---:|---:|---:|---:|---:|---:|")
        for name, q in R["llvmpipe_cross"].items():
            L.append(quality_row(name, q))
        L.append("")
    L.append("## phong_spheres: parvo against llvmpipe (whole image)")
    L.append("")
    ph = R.get("phong")
    if ph and ph.get("ok"):
        L.append("| PSNR (dB, on bytes/255) | SSIM | max error | pixels that differ |")
        L.append("|---:|---:|---:|---:|")
        diff = ph.get("differing")
        share = "—" if diff is None else f"{diff} of {ph['pixels']} ({100.0 * diff / ph['pixels']:.2f} %)"
        L.append(f"| {db(ph['psnr_srgb'])} | {ss(ph.get('ssim'))} | {ph['max_error']} | {share} |")
        L.append("")
        L.append(f"Heat map (full scale {PHONG_HEAT_SCALE} codes): `{ph.get('heatmap')}`.")
    else:
        L.append("Not compared (" + (ph or {}).get("error", "an image is missing") + ").")
    L.append("")
    L.append(f"Heat maps of every image against its reference (full scale {PLANE_HEAT_SCALE} codes for "
             f"plane_grazing): `{Path(R['json']).parent / 'heat'}/`.")
    L.append("")
    L.append(f"Plot: `{R.get('plot', '—')}`. All figures: `{R['json']}`.")
    return "\n".join(L) + "\n"


def plot(R, path):
    """Bar plot of the frame times: parvo and llvmpipe (finish) per mode, log scale."""
    t = R["times"]
    labels, pv, lv = [], [], []
    for f in PARVO_FILTERS:
        labels.append(f"plane {f}\n(llvmpipe {PEER_OF[f]})" if PEER_OF[f] != f else f"plane {f}")
        pv.append(t["parvo"].get(f"plane_grazing/{f}"))
        lv.append(t["llvmpipe_finish"].get(f"plane_grazing/{PEER_OF[f]}"))
    labels.append("phong_spheres")
    pv.append(t["parvo"].get("phong_spheres"))
    lv.append(t["llvmpipe_finish"].get("phong_spheres"))
    title = f"Median frame time, {R['width']}x{R['height']}, {R['threads']} threads (lower is better)"
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return plot_pillow(labels, pv, lv, title, path)
    fig, ax = plt.subplots(figsize=(10, 5), dpi=120)
    x = range(len(labels))
    w = 0.38
    for off, vals, name, col in ((-w / 2, pv, "parvo", "#d95f02"), (w / 2, lv, "llvmpipe (finish)", "#1b9e77")):
        xs = [i + off for i, v in zip(x, vals) if v]
        ys = [v for v in vals if v]
        bars = ax.bar(xs, ys, w, label=name, color=col)
        ax.bar_label(bars, labels=[f"{v:.1f}" for v in ys], fontsize=7, padding=2)
    ax.set_yscale("log")
    ax.set_ylabel("ms per frame (log scale)")
    ax.set_xticks(list(x))
    ax.set_xticklabels(labels, fontsize=8)
    ax.set_title(title, fontsize=10)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return "matplotlib"


def plot_pillow(labels, pv, lv, title, path):
    from PIL import Image, ImageDraw
    rows = len(labels)
    bar_h, gap, left, right, top = 16, 14, 250, 120, 40
    Wimg = 1000
    Himg = top + rows * (2 * bar_h + gap) + 30
    img = Image.new("RGB", (Wimg, Himg), "white")
    d = ImageDraw.Draw(img)
    d.text((10, 10), title + " (log scale)", fill="black")
    vals = [v for v in pv + lv if v]
    if not vals:
        img.save(path)
        return "pillow"
    lo = math.log10(min(vals)) - 0.3
    hi = math.log10(max(vals)) + 0.1
    span = Wimg - left - right

    def xlen(v):
        return max(2, int(span * (math.log10(v) - lo) / (hi - lo)))

    y = top
    for lab, p, q in zip(labels, pv, lv):
        d.text((10, y + bar_h // 2), lab.replace("\n", " "), fill="black")
        for k, (v, col, name) in enumerate(((p, (217, 95, 2), "parvo"), (q, (27, 158, 119), "llvmpipe"))):
            yy = y + k * bar_h
            if v:
                d.rectangle([left, yy, left + xlen(v), yy + bar_h - 3], fill=col)
                d.text((left + xlen(v) + 5, yy + 2), f"{name} {v:.1f} ms", fill="black")
            else:
                d.text((left + 5, yy + 2), f"{name}: not run", fill="grey")
        y += 2 * bar_h + gap
    img.save(path)
    return "pillow"


# ---------------------------------------------------------------- main

def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--threads", type=int, default=2, help="parvo --threads and LP_NUM_THREADS")
    ap.add_argument("--frames", type=int, default=20, help="frames timed per mode (llvmpipe --frames, parvo --repeat)")
    ap.add_argument("--rounds", type=int, default=1, help="repeat the timing sequence; report the median")
    ap.add_argument("--budget", type=float, default=30.0,
                    help="seconds of parvo renders per mode at most (slow modes get fewer frames, at least 3)")
    ap.add_argument("--truth", choices=TRUTH_KINDS, default="exact",
                    help="ground truth: exact (bench/truth_exact.py, the default; ~1.5 min at 1080p, cached) or "
                         "parvo (`parvo render --filter bilinear --spp --truth-spp`)")
    ap.add_argument("--truth-spp", type=int, default=256, help="samples per pixel of a parvo truth")
    ap.add_argument("--truth-nodes", type=int,
                    help="Gauss points per piece of the exact truth (default: truth_exact.py's)")
    ap.add_argument("--force-truth", action="store_true", help="re-make the ground truth even if cached")
    ap.add_argument("--no-truth-check", action="store_true",
                    help="skip the truth's refinement (the exact truth at 2x the nodes, a parvo truth at 4x "
                         "the samples) that measures its own error")
    ap.add_argument("--numpy-truth", action="store_true",
                    help="also check the truth against bench/truth_numpy.py at --truth-spp (independent, slow: "
                         "~1.5 min at 1080p, 256 spp)")
    ap.add_argument("--parvo-truth-check", action="store_true",
                    help="with the exact truth, also measure parvo's --truth-spp truth against it")
    ap.add_argument("--peers", type=Path, default=REPO.parent / "shared" / "peers")
    ap.add_argument("--out", type=Path, default=REPO / "bench" / "out")
    ap.add_argument("--parvo", help="use this parvo binary (no build)")
    ap.add_argument("--no-build", action="store_true")
    ap.add_argument("--skip-peers", action="store_true")
    ap.add_argument("--skip-parvo", action="store_true", help="llvmpipe only (metrics still use parvo compare)")
    ap.add_argument("--report-only", action="store_true",
                    help="rewrite report.md and the plot from the report.json of --out, run nothing")
    a = ap.parse_args()

    out = a.out.resolve()
    if a.report_only:
        R = unjsonable(json.load(open(out / "report.json")))
        plot(R, out / "frame_times.png")
        md = make_report(R)
        (out / "report.md").write_text(md)
        sys.stdout.write(md)
        return
    for sub in ("llvmpipe", "parvo", "heat", "cache"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    W, H = a.width, a.height
    scene_plane = REPO / "scenes" / "bench" / "plane_grazing.toml"
    scene_phong = REPO / "scenes" / "bench" / "phong_spheres.toml"
    notes = []

    exe = build_parvo(a)
    git = run(["git", "-C", REPO, "describe", "--always", "--dirty"], check=False).stdout.strip() or "?"
    cpu = platform.processor() or "?"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    R = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "width": W, "height": H,
         "threads": a.threads, "frames": a.frames, "rounds": a.rounds, "cpu": cpu,
         "cpu_count": os.cpu_count(), "git": git, "parvo_binary": str(exe),
         "load_before": " ".join(f"{x:.2f}" for x in os.getloadavg()), "notes": notes}

    peers_ok = False
    if a.skip_peers:
        notes.append("llvmpipe skipped (--skip-peers).")
    else:
        peers_ok, why = peers_available(a.peers.resolve())
        if peers_ok:
            R["llvmpipe_renderer"] = why
        else:
            notes.append(f"llvmpipe skipped: {why}.")
            log(notes[-1])
    parvo_ok = not a.skip_parvo
    if a.skip_parvo:
        notes.append("parvo renders skipped (--skip-parvo).")

    # 1-2. Timing, scene by scene, back to back.
    samples = {"parvo": {}, "llvmpipe_finish": {}, "llvmpipe_readback": {},
               "parvo_min": {}, "llvmpipe_finish_min": {}}
    renders = {}
    peer_json = {}

    def add(kind, key, v):
        if v is not None:
            samples[kind].setdefault(key, []).append(v)

    for rnd in range(a.rounds):
        if peers_ok:
            log(f"round {rnd + 1}: llvmpipe plane_grazing")
            r = run_peer(a.peers.resolve(), "plane_grazing_gl.py", out / "llvmpipe", a)
            if r["ok"]:
                j = json.load(open(out / "llvmpipe" / f"plane_grazing_gl_{W}x{H}.json"))
                peer_json["plane_grazing"] = j
                for m, v in j["modes"].items():
                    add("llvmpipe_finish", f"plane_grazing/{m}", v["time_finish"]["median_ms"])
                    add("llvmpipe_finish_min", f"plane_grazing/{m}", v["time_finish"].get("min_ms"))
                    add("llvmpipe_readback", f"plane_grazing/{m}", v["time_readback"]["median_ms"])
            else:
                notes.append("llvmpipe plane_grazing failed: " + headline(r["error"]))
        if parvo_ok:
            for f in PARVO_FILTERS:
                log(f"round {rnd + 1}: parvo plane_grazing {f}")
                png = out / "parvo" / f"plane_grazing_parvo_{f}_{W}x{H}.png"
                r = parvo_timed(exe, scene_plane, png, a, ["--filter", f])
                renders[f"plane_grazing/{f}"] = r
                if r["ok"]:
                    add("parvo", f"plane_grazing/{f}", r["render_ms"])
                    add("parvo_min", f"plane_grazing/{f}", (r["stats"] or {}).get("render_ms_min"))
                    if r["render_ms"] is None:
                        log(f"no render_ms in the --stats output of {r['cmd']}")
                else:
                    log(f"parvo render failed: {headline(r['error'])}")
        if peers_ok:
            log(f"round {rnd + 1}: llvmpipe phong_spheres")
            r = run_peer(a.peers.resolve(), "phong_spheres_gl.py", out / "llvmpipe", a)
            if r["ok"]:
                j = json.load(open(out / "llvmpipe" / f"phong_spheres_gl_{W}x{H}.json"))
                peer_json["phong_spheres"] = j
                add("llvmpipe_finish", "phong_spheres", j["time_finish"]["median_ms"])
                add("llvmpipe_finish_min", "phong_spheres", j["time_finish"].get("min_ms"))
                add("llvmpipe_readback", "phong_spheres", j["time_readback"]["median_ms"])
            else:
                notes.append("llvmpipe phong_spheres failed: " + headline(r["error"]))
        if parvo_ok:
            log(f"round {rnd + 1}: parvo phong_spheres")
            png = out / "parvo" / f"phong_spheres_parvo_{W}x{H}.png"
            r = parvo_timed(exe, scene_phong, png, a, [])
            renders["phong_spheres"] = r
            if r["ok"]:
                add("parvo", "phong_spheres", r["render_ms"])
                add("parvo_min", "phong_spheres", (r["stats"] or {}).get("render_ms_min"))
    R["load_after"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    R["times"] = {k: {kk: (min(vv) if k.endswith("_min") else median(vv)) for kk, vv in v.items()}
                  for k, v in samples.items()}
    R["time_samples"] = samples
    R["parvo_renders"] = renders
    R["llvmpipe_json"] = peer_json
    failed = sorted({k for k, r in renders.items() if not r["ok"]})
    if failed:
        notes.append(f"parvo render failed for {', '.join(failed)}: {headline(renders[failed[0]]['error'])}")

    # 3. Ground truth and PSNRs.
    truth_png = None
    nodes = a.truth_nodes
    if a.truth == "exact" and nodes is None:
        nodes = exact_default_nodes()
    if a.truth == "exact" or parvo_ok:
        tr = make_truth(a.truth, exe, out / "cache", W, H, a.threads, a.truth_spp, nodes, a.force_truth)
        if tr["png"]:
            truth_png = tr["png"]
            R["truth"] = dict(tr, png=str(tr["png"]))
        else:
            notes.append(f"ground truth ({tr['label']}) not made: {tr.get('error')}")
    R["truth_checks"] = {}
    if truth_png and not a.no_truth_check:
        spp2, nodes2, name = truth_check_spec(a.truth, a.truth_spp, nodes)
        ck = make_truth(a.truth, exe, out / "cache", W, H, a.threads, spp2, nodes2, a.force_truth)
        if ck["png"]:
            R["truth"]["check"] = name
            R["truth"]["check_args"] = ck["args"]
            R["truth"]["check_how"] = truth_how(ck)
            R["truth_checks"][name] = "truth_refinement", ck["png"]
        else:
            notes.append(f"truth check ({ck['label']}) not made: {ck.get('error')}")
    if truth_png and a.numpy_truth:
        script = REPO / "bench" / "truth_numpy.py"
        h = hashlib.sha256()
        file_digest(h, script)
        h.update(f"{W}x{H}x{a.truth_spp}".encode())
        npy = out / "cache" / f"plane_grazing_numpy_truth_{W}x{H}_spp{a.truth_spp}_{h.hexdigest()[:16]}.png"
        if not npy.exists() or a.force_truth:
            log(f"rendering the numpy truth ({a.truth_spp} spp)")
            r = run([sys.executable, script, "--width", W, "--height", H, "--spp", a.truth_spp, "-o", npy], check=False)
            if r.returncode != 0:
                notes.append("numpy truth failed: " + headline(r.stderr))
                npy = None
        if npy:
            R["truth_checks"][f"truth ({R['truth']['label']}) vs numpy truth ({a.truth_spp} spp)"] = \
                "truth_vs_numpy", npy
    if truth_png and a.truth == "exact" and a.parvo_truth_check and parvo_ok:
        pt = make_truth("parvo", exe, out / "cache", W, H, a.threads, a.truth_spp, None, a.force_truth)
        if pt["png"]:
            R["truth_checks"][f"parvo truth ({a.truth_spp} spp) vs the exact truth"] = "parvo_truth_vs_exact", \
                pt["png"]
        else:
            notes.append(f"parvo truth ({a.truth_spp} spp) not rendered: {pt.get('error')}")
    llv = {m: out / "llvmpipe" / f"plane_grazing_llvmpipe_{m}_{W}x{H}.png" for m in LLVMPIPE_MODES}
    llv = {m: p for m, p in llv.items() if peers_ok and p.exists()}

    def quality(img, ref, tag):
        q = {}
        for mask in MASKS:
            full = mask == "plane_grazing"
            heat = out / "heat" / f"{tag}.png" if full else None
            q[mask] = compare(exe, img, ref, mask, ssim=full, heatmap=heat, heat_scale=PLANE_HEAT_SCALE)
        return q

    R["quality"] = {}
    if truth_png:
        log("PSNRs against the ground truth")
        for f in PARVO_FILTERS:
            r = renders.get(f"plane_grazing/{f}")
            if r and r["ok"]:
                R["quality"][f"parvo {f}"] = quality(r["png"], truth_png, f"parvo_{f}_vs_truth")
        for m, p in llv.items():
            R["quality"][f"llvmpipe {m}"] = quality(p, truth_png, f"llvmpipe_{m}_vs_truth")
        for name, (tag, other) in list(R["truth_checks"].items()):
            # The parvo truth is the image under test against the exact truth;
            # the others are references for the truth.
            img, ref = (other, truth_png) if tag == "parvo_truth_vs_exact" else (truth_png, other)
            R["truth_checks"][name] = quality(img, ref, tag)
        first = next(iter(R["quality"].values()), {}).get("plane_grazing", {})
        R["truth"]["mask_pixels"] = first.get("pixels")
        R["truth"]["mask_pixels_peers"] = peers_mask_pixels(a.peers.resolve(), W, H)
        if None not in (R["truth"]["mask_pixels"], R["truth"]["mask_pixels_peers"]) and \
                R["truth"]["mask_pixels"] != R["truth"]["mask_pixels_peers"]:
            notes.append(f"mask mismatch: parvo compare counts {R['truth']['mask_pixels']} pixels, "
                         f"the peers' numpy mask {R['truth']['mask_pixels_peers']}")
    if "aniso16" in llv:
        log("llvmpipe against its aniso16 image")
        R["llvmpipe_cross"] = {m: quality(p, llv["aniso16"], f"llvmpipe_{m}_vs_aniso16")
                               for m, p in llv.items() if m != "aniso16"}
    phong_parvo = renders.get("phong_spheres")
    phong_llv = out / "llvmpipe" / f"phong_spheres_llvmpipe_{W}x{H}.png"
    if phong_parvo and phong_parvo["ok"] and peers_ok and phong_llv.exists():
        R["phong"] = compare(exe, phong_parvo["png"], phong_llv, "all", ssim=True,
                             heatmap=out / "heat" / "phong_spheres_parvo_vs_llvmpipe.png",
                             heat_scale=PHONG_HEAT_SCALE)
    else:
        R["phong"] = {"ok": False, "error": "parvo or llvmpipe image missing"}

    # 4. Report.
    R["json"] = str(out / "report.json")
    R["plot"] = str(out / "frame_times.png")
    try:
        R["plot_backend"] = plot(R, out / "frame_times.png")
    except Exception as e:  # the plot is a convenience; the tables are the result
        notes.append(f"plot failed: {e!r}")
        R["plot"] = None
    md = make_report(R)
    (out / "report.md").write_text(md)
    with open(out / "report.json", "w") as f:
        json.dump(jsonable(R), f, indent=2)
        f.write("\n")
    sys.stdout.write(md)


if __name__ == "__main__":
    main()
