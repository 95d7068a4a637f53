#!/usr/bin/env python3
"""Frame time against texture-cache size (issue 21, docs/performance.md).

Renders the tiled scene of bench/texture_cache.sh (six 4096² textures,
`six_exr.toml` in its work folder) through caches of growing size and
reports, per cap, the median render time (--stats, --repeat), the tiles
read and the cache's peak; with matplotlib, also a plot.

    WIDTH=3840 HEIGHT=2160 bench/texture_cache.sh /tmp/tc   # makes the scene
    bench/cache_scaling.py /tmp/tc [--caps 2,4,...] [--repeat 5] [--plot out.png]

Needs target/release/parvo (cargo build --release).
"""

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PARVO = ROOT / "target" / "release" / "parvo"


def render(scene, cap_mib, repeat, threads, out):
    cmd = [str(PARVO), "render", str(scene), "-o", str(out), "--threads", str(threads),
           "--repeat", str(repeat), "--stats", "--texture-cache-mib", str(cap_mib)]
    line = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.splitlines()[0]
    s = json.loads(line)
    c = s["texture_cache"]
    return {"cap_mib": cap_mib, "render_ms": s["render_ms"], "tiles_read": c["tiles_read"],
            "peak_resident_bytes": c["peak_resident_bytes"]}


def plot(rows, title, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot (pip install matplotlib)", file=sys.stderr)
        return
    xs = [r["cap_mib"] for r in rows]
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    ax.plot(xs, [r["render_ms"] for r in rows], "o-", color="#d95f02", label="frame (median ms)")
    ax.set_xscale("log", base=2)
    ax.set_xticks(xs)
    ax.set_xticklabels([f"{x:g}" for x in xs], fontsize=7)
    ax.minorticks_off()
    ax.set_xlabel("texture cache (MiB)")
    ax.set_ylabel("ms per frame (median)")
    ax.grid(True, alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(xs, [r["tiles_read"] for r in rows], "s--", color="#7570b3", label="tiles read")
    ax2.set_ylabel("tiles read (all frames of the run)")
    lines = ax.get_legend_handles_labels()
    more = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + more[0], lines[1] + more[1], fontsize=7)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    print(f"plot: {path}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("work", type=Path, help="bench/texture_cache.sh's work folder")
    ap.add_argument("--caps", default="2,4,8,16,32,64,128,256,1024")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--plot", type=Path)
    a = ap.parse_args()
    scene = a.work / "six_exr.toml"
    if not PARVO.exists() or not scene.exists():
        sys.exit(f"needs {PARVO} (cargo build --release) and {scene} (bench/texture_cache.sh)")
    # The first render of each cap is `--repeat` frames in one process: the
    # first frame reads the tiles, the median is of frames after it.
    rows = [render(scene, int(c), a.repeat, a.threads, a.work / "scaling.png") for c in a.caps.split(",")]
    print("| cache MiB | frame ms (median) | tiles read (all frames) | peak cache MiB |")
    print("|---:|---:|---:|---:|")
    for r in rows:
        print(f"| {r['cap_mib']} | {r['render_ms']:.1f} | {r['tiles_read']} | "
              f"{r['peak_resident_bytes'] / 2**20:.1f} |")
    if a.plot:
        plot(rows, f"six 4096² tiled textures, {a.threads} threads", a.plot)


if __name__ == "__main__":
    main()
