"""The Ray executor against the local one (docs/scale.md): run inside a
network namespace of its own (Ray advertises the machine's address):

    bash bench/batch_ray.sh [REPEAT]      # = unshare -n sh -c 'ip link set lo up && python bench/batch_ray.py'

Needs the parvo package with Ray (pip install "./python[ray]"). Two
batches, written to a temporary folder (no files needed):
  thumbs: 48 frames of a turntable of a textured box, 320x240, 1 spp;
  bands:  the showcase, 640x360, 4 spp, 4 frames of it in 8 bands each.
Each runs REPEAT times with the local executor (2 threads) and on a
2-node Ray cluster (one task a call, and chunks of 8 tasks a call) (`ray.cluster_utils.Cluster`, a head and a worker node
of 1 CPU each), into fresh folders; the outputs are checked to be the same
bytes. Also the cost of an empty Ray task through the same driver pattern
(bounded in flight, ray.wait), and the `parvo batch` CLI if built.
Prints medians (and min - max): the machine is shared and noisy.
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "python" / "tests"))

import parvo.batch as pb  # noqa: E402
from conftest import write_box_glb  # noqa: E402


def jobs_files(tmp: Path) -> dict[str, Path]:
    box = write_box_glb(tmp / "box.glb")
    thumbs = tmp / "thumbs.toml"
    thumbs.write_text(
        f'[defaults]\nwidth = 320\nheight = 240\nspp = 1\n\n[[render]]\nmodel = "{box}"\nturntable = 48\n'
    )
    bands = tmp / "bands.toml"
    text = "[defaults]\nwidth = 640\nheight = 360\nspp = 4\ntiles = 8\n"
    for i in range(4):
        text += f'\n[[render]]\nscene = "{REPO / "scenes" / "showcase.toml"}"\nname = "frame{i}"\n'
    bands.write_text(text)
    return {"thumbs": thumbs, "bands": bands}


def med(xs: list[float]) -> str:
    return f"{statistics.median(xs):.3f} ({min(xs):.3f} - {max(xs):.3f})"


def same(a: Path, b: Path) -> None:
    for p in a.rglob("*.png"):
        q = b / p.relative_to(a)
        assert p.read_bytes() == q.read_bytes(), f"{q} differs from {p}"


def main() -> int:
    repeat = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    import ray
    from ray.cluster_utils import Cluster

    tmp = Path(tempfile.mkdtemp(prefix="parvo-bench-ray-"))
    try:
        jobs = jobs_files(tmp)
        cli = REPO / "target" / "release" / "parvo"
        print(f"{os.cpu_count()} cores, repeat {repeat}, ray {ray.__version__}")
        rows: dict[str, dict[str, list[float]]] = {}

        def record(what: str, key: str, secs: float) -> None:
            rows.setdefault(what, {}).setdefault(key, []).append(secs)

        tasks = {k: len(pb._parvo.BatchJobs.load(p)) for k, p in jobs.items()}
        for name, path in jobs.items():
            for i in range(repeat):
                out = tmp / f"local-{name}"
                shutil.rmtree(out, ignore_errors=True)
                t = time.perf_counter()
                r = pb.run(path, out, threads=2, progress=False)
                record(name, "python local, 2 threads", time.perf_counter() - t)
                assert r.ok
                if cli.is_file():
                    o = tmp / f"cli-{name}"
                    shutil.rmtree(o, ignore_errors=True)
                    t = time.perf_counter()
                    subprocess.run([str(cli), "batch", str(path), "--out", str(o), "--threads", "2"],
                                   check=True, capture_output=True)
                    record(name, "parvo batch (CLI), 2 threads", time.perf_counter() - t)
                    same(out, o)

        t = time.perf_counter()
        cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes(timeout=60)
        ray.init(address=cluster.address, log_to_driver=False)
        print(f"2-node cluster up in {time.perf_counter() - t:.1f} s")
        shipped: dict[str, tuple[int, int]] = {}
        try:
            for name, path in jobs.items():
                for chunk in (1, 8):
                    for i in range(repeat + (chunk == 1)):  # the very first run starts the workers
                        out = tmp / f"ray-{name}"
                        shutil.rmtree(out, ignore_errors=True)
                        t = time.perf_counter()
                        r = pb.run(path, out, ray=cluster.address, chunk=chunk, progress=False, timeout=600)
                        secs = time.perf_counter() - t
                        assert r.ok, r.failed
                        same(tmp / f"local-{name}", out)
                        shipped[name] = (r.shipped_files, r.shipped_bytes)
                        key = "ray, 2 nodes x 1 CPU" + (f", chunk {chunk}" if chunk > 1 else "")
                        if chunk == 1 and i == 0:
                            key += " (first run)"
                        record(name, key, secs)

            @ray.remote(max_retries=3, num_cpus=1)
            def empty(spec: object, i: int) -> int:
                return i

            spec = ray.put(("x" * 200,))
            n = 400
            for i in range(repeat):
                t = time.perf_counter()
                pending: list[object] = []
                sent = 0
                while sent < n or pending:
                    while sent < n and len(pending) < 4:
                        pending.append(empty.remote(spec, sent))
                        sent += 1
                    ready, pending = ray.wait(pending, num_returns=1, timeout=10)
                    ray.get(ready)
                record("empty", "ray empty task, 4 in flight", (time.perf_counter() - t))
        finally:
            ray.shutdown()
            cluster.shutdown()

        tasks["empty"] = n
        print()
        print("| batch | tasks | executor | wall s, median (min - max) | renders/s (median) |")
        print("|---|---|---|---|---|")
        for name, by in rows.items():
            for key, xs in by.items():
                rate = tasks[name] / statistics.median(xs)
                print(f"| {name} | {tasks[name]} | {key} | {med(xs)} | {rate:.1f} |")
        for name in jobs:
            loc = statistics.median(rows[name]["python local, 2 threads"])
            ray_s = statistics.median(rows[name]["ray, 2 nodes x 1 CPU"])
            per = (ray_s - loc) * 2 / tasks[name] * 1000
            print(f"{name}: Ray - local = {ray_s - loc:+.3f} s wall, {per:+.1f} ms of core time a task")
        e = statistics.median(rows["empty"]["ray empty task, 4 in flight"]) / n * 1000
        print(f"empty Ray task through the driver loop: {e:.2f} ms a task (median of {repeat})")
        for name, (files, size) in shipped.items():
            print(f"{name}: {files} input file(s), {size} bytes shipped through the object store once a batch")
        return 0
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
