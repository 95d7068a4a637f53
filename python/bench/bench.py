"""Measures the Python layer against the library, in one run.

    python python/bench/bench.py [--n 1000000] [--repeat 3] [--rounds 3] [--json OUT.json]

1. The overhead of `parvo.render` on a tiny scene: the time of the Python
   call minus the library's own `render_ms` for the same scene (medians of
   many calls), for a Scene object (resolved once, as when rendering the
   same scene repeatedly) and for scene text (parsed on every call).
2. `Texture.sample` throughput against the Rust batch API on the same
   texture and the same coordinates: the Rust numbers come from
   crates/parvo-py/examples/sample_timing.rs, built and run here
   (`cargo run --release --example sample_timing`), single-threaded; best
   of `--rounds` interleaved rounds of `--repeat` runs on both sides.
3. Concurrency: two Python threads each calling `render(threads=1)`
   against one such call (phong_spheres, 640x480, 4 spp), best of 5.
"""

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

import parvo
from parvo import _parvo

REPO = Path(__file__).resolve().parents[2]
CRATE = REPO / "crates" / "parvo-py"

TINY = """
[image]
width = 8
height = 8
[camera]
eye = [0, 0, 3]
[materials.m]
diffuse = [0.8, 0.4, 0.2]
[[objects]]
material = "m"
plane = { size = [1, 1] }
rotate = [90, 0, 0]
[[lights]]
type = "point"
position = [1, 1, 3]
"""


def median_ms(f, n):
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        f()
        ts.append((time.perf_counter() - t) * 1000)
    return statistics.median(ts)


def render_overhead(n=3000):
    scene = parvo.Scene.from_toml(TINY)
    resolved = scene.resolve()
    for _ in range(200):  # warm up
        parvo.render(scene)
    lib = statistics.median(_parvo.render_stats(resolved)["render_ms"] for _ in range(n))
    obj = median_ms(lambda: parvo.render(scene), n)
    obj8 = median_ms(lambda: parvo.render(scene, srgb8=True), n)
    threads = median_ms(lambda: parvo.render(scene, threads=1), n)
    text = median_ms(lambda: parvo.render(parvo.Scene.from_toml(TINY)), n // 3)
    return {
        "scene": "8x8, 2 triangles, 1 light",
        "library_render_ms": round(lib, 4),
        "python_render_scene_ms": round(obj, 4),
        "overhead_scene_ms": round(obj - lib, 4),
        "python_render_scene_srgb8_ms": round(obj8, 4),
        "python_render_scene_threads1_ms": round(threads, 4),
        "python_render_text_ms": round(text, 4),
        "overhead_text_ms": round(text - lib, 4),
    }


def checker(n=1024, cell=8):
    y, x = np.mgrid[0:n, 0:n]
    c = np.where((x // cell + y // cell) % 2 == 0, 255, 0).astype(np.uint8)
    return np.repeat(c[..., None], 3, axis=2)


def coords(n, seed=7):
    """Random positions over 4x4 repeats, footprints of 0.25 to 64 texels, aniso up to 16."""
    r = np.random.default_rng(seed)
    texel = 1.0 / 1024
    size = np.exp2(r.random(n) * 8 - 2) * texel
    aniso = 1 + 15 * r.random(n)
    a = r.random(n) * 2 * np.pi
    c, s = np.cos(a), np.sin(a)
    cols = [r.random(n) * 4, r.random(n) * 4, size * aniso * c, size * aniso * s, -size * s, size * c]
    return np.stack(cols, axis=1).astype(np.float32)


def sample_throughput(n, repeat, rounds):
    """Best of `rounds` interleaved rounds; each round runs the Rust example
    (best of `repeat` batches per filter) and then `repeat` Python calls per
    filter, so that both sides see the same load on the machine."""
    with tempfile.TemporaryDirectory() as tmp:
        tex_path, coord_path = Path(tmp) / "checker.png", Path(tmp) / "coords.f32"
        parvo.save_image(checker(), tex_path)
        xy = coords(n)
        xy.astype("<f4").tofile(coord_path)
        cmd = ["cargo", "run", "--quiet", "--release", "--manifest-path", str(CRATE / "Cargo.toml"),
               "--example", "sample_timing", "--", str(tex_path), str(coord_path), str(repeat)]
        tex = parvo.Texture.open(tex_path)
        cols = [np.ascontiguousarray(xy[:, k]) for k in range(6)]
        rust = {f: 0.0 for f in parvo.FILTERS}
        py = {f: 0.0 for f in parvo.FILTERS}
        for _ in range(rounds):
            out = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
            for f in parvo.FILTERS:
                rust[f] = max(rust[f], out[f]["samples_per_s"])
                for _ in range(repeat):
                    t = time.perf_counter()
                    rgba = tex.sample(*cols, filter=f)
                    py[f] = max(py[f], n / (time.perf_counter() - t))
                checksum = float(rgba[:, 0].astype(np.float64).sum())
                # Same texels on both sides (the sums agree to rounding).
                assert abs(checksum - out[f]["checksum"]) <= 1e-6 * abs(checksum) + 1e-3, f
    res = {"n": n, "texture": "1024x1024 sRGB8 RGB checker, box pyramid",
           "footprints": "random, 0.25 to 64 texels, anisotropy 1 to 16"}
    for f in parvo.FILTERS:
        res[f] = {
            "python_msamples_per_s": round(py[f] / 1e6, 2),
            "rust_msamples_per_s": round(rust[f] / 1e6, 2),
            "rust_over_python": round(rust[f] / py[f], 3),
        }
    return res


def concurrency(rounds=5):
    import threading

    scene = parvo.Scene.load(REPO / "scenes" / "bench" / "phong_spheres.toml")
    kw = dict(width=640, height=480, spp=4, threads=1)
    parvo.render(scene, **kw)
    ones, twos = [], []
    for _ in range(rounds):
        t = time.perf_counter()
        parvo.render(scene, **kw)
        ones.append(time.perf_counter() - t)
        ths = [threading.Thread(target=parvo.render, args=(scene,), kwargs=kw) for _ in range(2)]
        t = time.perf_counter()
        for th in ths:
            th.start()
        for th in ths:
            th.join()
        twos.append(time.perf_counter() - t)
    return {
        "one_call_ms": round(min(ones) * 1000, 1),
        "two_threads_ms": round(min(twos) * 1000, 1),
        "ratio": round(min(twos) / min(ones), 2),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json")
    a = ap.parse_args()
    report = {
        "parvo": parvo.__version__,
        "cores": os.cpu_count(),
        "render_overhead": render_overhead(),
        "load_average": os.getloadavg(),
        "sample": sample_throughput(a.n, a.repeat, a.rounds),
        "concurrency": concurrency(),
    }
    text = json.dumps(report, indent=2)
    print(text)
    if a.json:
        Path(a.json).write_text(text + "\n")


if __name__ == "__main__":
    main()
