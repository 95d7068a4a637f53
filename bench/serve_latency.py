#!/usr/bin/env python3
"""Render latency through `parvo serve`'s API against `parvo render --stats`
for the same settings: the overhead per request (query parsing, the job
queue, PNG encoding, HTTP on loopback).

    python3 bench/serve_latency.py [--parvo target/release/parvo] [--n 15]

For each case it prints the CLI's median render_ms (`--repeat N`), the
server's median render time (its `x-render-ms` header), the median round
trip of a request as the client sees it, and the overhead (round trip -
server render time). Each request differs by a negligible LOD bias
(1e-6 steps) so that the server's image cache never answers it.
"""

import argparse
import json
import statistics
import subprocess
import time
import urllib.request

CASES = [
    ("builtin:bench/plane_grazing", 640, 360, "trilinear"),
    ("builtin:bench/plane_grazing", 1280, 720, "trilinear"),
    ("builtin:bench/plane_grazing", 1280, 720, "fpa"),
    ("builtin:bench/phong_spheres", 1280, 720, "trilinear"),
]


def cli_render_ms(parvo, scene_file, w, h, flt, n):
    out = subprocess.run(
        [parvo, "render", scene_file, "-o", "/tmp/parvo-serve-bench.png", "--width", str(w),
         "--height", str(h), "--filter", flt, "--stats", "--repeat", str(n)],
        check=True, capture_output=True, text=True, timeout=600,
    ).stdout
    return json.loads(out.strip().splitlines()[-1])["render_ms"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--parvo", default="target/release/parvo")
    ap.add_argument("--n", type=int, default=15)
    args = ap.parse_args()
    server = subprocess.Popen([args.parvo, "serve", "--port", "0"], stdout=subprocess.PIPE, text=True)
    try:
        url = server.stdout.readline().strip()
        rows = []
        for scene, w, h, flt in CASES:
            base = f"{url}api/render?scene={scene}&width={w}&height={h}&filter={flt}"
            urllib.request.urlopen(base, timeout=120).read()  # load the scene once
            trips, renders = [], []
            for i in range(args.n):
                t0 = time.perf_counter()
                with urllib.request.urlopen(f"{base}&lod_bias={(i + 1) * 1e-6:.6f}", timeout=120) as r:
                    r.read()
                    renders.append(float(r.headers["x-render-ms"]))
                trips.append((time.perf_counter() - t0) * 1000)
            scene_file = "scenes/" + scene.split(":", 1)[1] + ".toml"
            cli = cli_render_ms(args.parvo, scene_file, w, h, flt, args.n)
            trip, rend = statistics.median(trips), statistics.median(renders)
            rows.append((scene.split("/")[-1], f"{w}x{h}", flt, cli, rend, trip, trip - rend))
        print("| scene | size | filter | CLI render_ms | server render_ms | API round trip ms | overhead ms |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.1f} | {r[4]:.1f} | {r[5]:.1f} | {r[6]:.1f} |")
    finally:
        server.terminate()
        server.wait(10)


if __name__ == "__main__":
    main()
