"""The Ray cases of test_batch.py, run as a script inside a private network
namespace (Ray advertises the machine's address; `unshare -n` keeps it to
a loopback of its own):

    unshare -n sh -c 'ip link set lo up && python batch_ray_case.py WORKDIR'

Starts a 2-node `ray.cluster_utils.Cluster` (a head and a worker node of
1 CPU each), then: the Ray executor gives the local executor's bytes and
manifest; a resumed run renders nothing; a run whose worker node is
removed mid-run completes with every output correct, no partial or
duplicate file; the input files shipped through the object store (the
originals renamed away once the bundle is in: the workers read their
copies, with the same bytes and the same error message for a failed
input), and read by path with a warning over `max_bundle_bytes`. Exit
code 0 if all hold; the failed check on stderr else. Also the jobs files
of test_batch.py (`write_jobs`).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCENES = HERE.parents[1] / "scenes"


def write_jobs(folder: Path, frames: int = 4, width: int = 64, height: int = 48, spp: int = 2) -> Path:
    """A small jobs file in `folder`: a written textured box (a turntable of
    `frames`, two views), the showcase whole and in 3 bands (byte-identical
    outputs), transparent."""
    sys.path.insert(0, str(HERE))
    from conftest import write_box_glb

    folder.mkdir(parents=True, exist_ok=True)
    box = write_box_glb(folder / "box.glb")
    text = f"""# test jobs
[defaults]
width = {width}
height = {height}
spp = {spp}

[[render]]
model = "{box.name}"
turntable = {frames}
output = "turn/{{name}}_{{frame}}.png"

[[render]]
model = "{box.name}"
views = ["front", "30,20"]
ground = true
shadows = true

[[render]]
scene = "{SCENES / 'showcase.toml'}"
name = "tiled"
tiles = 3
background = "transparent"

[[render]]
scene = "{SCENES / 'showcase.toml'}"
name = "whole"
background = "transparent"
"""
    jobs = folder / "jobs.toml"
    jobs.write_text(text)
    return jobs


QUAD_OBJ = """mtllib quad.mtl
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl tex
f 1/1/1 2/2/1 3/3/1 4/4/1
"""


def write_ship_jobs(folder: Path) -> tuple[Path, list[Path]]:
    """Jobs whose inputs all live in `folder`, named relative to
    `folder/jobs/` through `..`: a textured scene (the repository's
    phong_spheres and its texture, copied), an OBJ with an MTL library
    and a texture, the written box (GLB), and an OBJ without faces (its
    output fails). Returns the jobs file and the input files."""
    sys.path.insert(0, str(HERE))
    from conftest import write_box_glb

    for d in ("jobs", "scenes", "obj", "models"):
        (folder / d).mkdir(parents=True, exist_ok=True)
    for f in ("phong_spheres.toml", "phong_spheres_texture_512.png"):
        shutil.copy(SCENES / "bench" / f, folder / "scenes" / f)
    shutil.copy(SCENES / "bench" / "phong_spheres_texture_512.png", folder / "obj" / "tex.png")
    (folder / "obj" / "quad.obj").write_text(QUAD_OBJ)
    (folder / "obj" / "quad.mtl").write_text("newmtl tex\nKd 1 1 1\nmap_Kd tex.png\n")
    (folder / "obj" / "empty.obj").write_text("# no faces\n")
    write_box_glb(folder / "models" / "box.glb")
    jobs = folder / "jobs" / "jobs.toml"
    jobs.write_text("""[defaults]
width = 48
height = 32

[[render]]
scene = "../scenes/phong_spheres.toml"
tiles = 2

[[render]]
model = "../obj/quad.obj"
views = ["front", "20,10"]

[[render]]
model = "../models/box.glb"
turntable = 3

[[render]]
model = "../obj/empty.obj"
""")
    inputs = sorted(p for p in folder.rglob("*") if p.is_file() and p != jobs)
    return jobs, inputs


def files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())


def manifest(folder: Path) -> dict[str, dict[str, object]]:
    lines = [json.loads(x) for x in (folder / "manifest.jsonl").read_text().splitlines()]
    by_id = {str(x["id"]): x for x in lines}
    assert len(by_id) == len(lines), f"duplicate manifest lines: {[x['id'] for x in lines]}"
    return by_id


def same_outputs(a: Path, b: Path, what: str) -> None:
    fa, fb = files(a), files(b)
    assert fa == fb, f"{what}: files differ: {fa} vs {fb}"
    for f in fa:
        if f != "manifest.jsonl":
            assert (a / f).read_bytes() == (b / f).read_bytes(), f"{what}: {f} differs"
    ma, mb = manifest(a), manifest(b)
    assert ma.keys() == mb.keys(), what
    for k in ma:
        assert set(ma[k]) == set(mb[k]), f"{what}: {k}: fields {sorted(ma[k])} vs {sorted(mb[k])}"
        for f in ("output", "status", "tasks", "sha256", "size", "width", "height", "error"):
            if f in ma[k]:
                assert ma[k][f] == mb[k][f], f"{what}: {k}: {f}: {ma[k][f]} vs {mb[k][f]}"


def main() -> int:
    work = Path(sys.argv[1])
    import ray
    from ray.cluster_utils import Cluster

    import parvo.batch as pb

    t0 = time.monotonic()
    log = lambda m: print(f"[{time.monotonic() - t0:6.1f} s] {m}", file=sys.stderr, flush=True)  # noqa: E731
    small = write_jobs(work / "small", frames=4)
    # The node-kill batch: more and slower tasks (~0.1 s), so that the worker
    # node has some in flight when it goes.
    big = write_jobs(work / "big", frames=8, width=160, height=120, spp=8)
    text = big.read_text()
    for i in range(16):
        text += f'\n[[render]]\nscene = "{SCENES / "showcase.toml"}"\nname = "show{i:02}"\nwidth = 320\nheight = 240\nspp = 4\n'
    big.write_text(text)
    pb.run(small, work / "local-small", progress=False)
    pb.run(big, work / "local-big", progress=False)
    log("local runs done")

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    worker = cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes(timeout=60)
    ray.init(address=cluster.address, log_to_driver=False)
    head_id, worker_id = cluster.head_node.node_id, worker.node_id
    log(f"cluster up: head {head_id[:8]}, worker {worker_id[:8]}")
    try:
        # 1. Ray gives the local executor's files and manifest.
        r = pb.run(small, work / "ray-small", ray=cluster.address, timeout=90, progress=False)
        assert r.ok and r.executor == "ray", r.summary() + " " + repr(r.failed[:3])
        same_outputs(work / "local-small", work / "ray-small", "ray vs local")
        # A tiled output whose bands came from both nodes names both.
        nodes = {n for v in manifest(work / "ray-small").values() for n in str(v["node"]).split(",")}
        assert nodes <= {head_id, worker_id}, f"nodes {nodes} are not the cluster's"
        sizes = [int(str(v["size"])) for v in manifest(work / "ray-small").values()]
        log(
            f"1. ray == local ({r.summary()}); nodes {sorted(n[:8] for n in nodes)}; shipped "
            f"{r.shipped_files} files, {r.shipped_bytes} bytes; outputs {min(sizes)} - {max(sizes)} bytes"
        )
        assert r.shipped_files == 2, "the box and the showcase scene (its textures are generated)"

        # 2. Resuming the finished batch renders nothing.
        r = pb.run(small, work / "ray-small", ray=cluster.address, resume=True, timeout=60, progress=False)
        assert r.ok and r.rendered == 0 and r.written == 0, r.summary()
        assert r.skipped == len(manifest(work / "local-small")), r.summary()
        log("2. resume rendered nothing")

        # 3. The worker node removed mid-run: its tasks run again on the head.
        # With SPREAD scheduling the worker node can be idle at any result
        # (its queued calls leased to the head's node): then nothing reruns,
        # and the run is tried again on a new worker node, up to 3 times;
        # the bytes are checked every time.
        node = {"handle": worker, "id": worker_id}
        removed: dict[str, object] = {}
        worker_results: list[object] = []

        def kill(info: dict[str, object]) -> None:
            # Once the worker node has rendered, at a result of the head's
            # with calls in flight beside it.
            if info["node"] == node["id"]:
                worker_results.append(info["id"])
                return
            if not removed and worker_results and int(str(info["running"])) >= 4:
                t = time.monotonic()
                cluster.remove_node(node["handle"], allow_graceful=False)
                removed.update(at=info["done"], running=info["running"], secs=time.monotonic() - t)

        for trial in range(1, 4):
            removed.clear()
            worker_results.clear()
            out = work / f"ray-big-{trial}"
            # In chunks of 2 tasks a call: a retry reruns the chunk.
            r = pb.run(big, out, ray=cluster.address, chunk=2, timeout=120, progress=False, on_result=kill)
            assert removed, "the worker node was never removed"
            assert r.ok, r.summary() + " " + repr(r.failed)
            same_outputs(work / "local-big", out, "node kill vs local")
            assert not [f for f in files(out) if f.endswith(".tmp")], "temporary files left"
            m = manifest(out)
            on_worker = [k for k, v in m.items() if str(v["node"]).find(str(node["id"])) >= 0]
            log(
                f"3. (trial {trial}) worker removed after {removed['at']} results, {removed['running']} in "
                f"flight ({removed['secs']:.1f} s): {r.summary()}; "
                f"outputs from the worker node {len(on_worker)}, retried tasks {r.retried}"
            )
            assert on_worker, "no output from the worker node"
            if r.retried >= 1:
                break
            added = cluster.add_node(num_cpus=1)
            cluster.wait_for_nodes(timeout=60)
            node.update(handle=added, id=added.node_id)
        assert r.retried >= 1, "no task ran again after the node went, in 3 trials"
        retried = r.retried

        # 4. The inputs through the object store. A worker node again, and
        # the jobs named relatively (this process's folder is `work`).
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes(timeout=60)
        ship_dir = work / "ship"
        ship_jobs, inputs = write_ship_jobs(ship_dir)
        rel = os.path.relpath(ship_jobs)
        pb.run(rel, work / "local-ship", progress=False)
        failed = manifest(work / "local-ship")["empty.png"]
        # Named as the jobs file names it, relative to this folder.
        assert failed["status"] == "failed" and ": ship/jobs/../obj/empty.obj: " in str(failed["error"]), failed

        # 4a. Over max_bundle_bytes: a warning, and the workers read the originals.
        seen: list[str] = []
        # The file each task was rendered from (failed tasks say none).
        note = lambda info: info["input"] is not None and seen.append(str(info["input"]))  # noqa: E731
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            r = pb.run(
                rel, work / "ray-paths", ray=cluster.address, max_bundle_bytes=1, timeout=90,
                progress=False, on_result=note,
            )
        assert any("max_bundle_bytes" in str(w.message) for w in caught), [str(w.message) for w in caught]
        assert (r.shipped_files, r.shipped_bytes) == (0, 0), r.summary()
        assert seen and all(x.startswith(str(ship_dir) + os.sep) for x in seen), seen
        same_outputs(work / "local-ship", work / "ray-paths", "read by path vs local")
        log(f"4a. over max_bundle_bytes: read by path ({r.summary()})")

        # 4b. Shipped: the originals are renamed away as soon as the bundle
        # is in the object store, so a worker reading them would fail.
        moved = work / "ship-moved"
        bundle: dict[str, object] = {}

        def hide(info: dict[str, object]) -> None:
            bundle.update(info)
            ship_dir.rename(moved)

        seen.clear()
        r = pb.run(rel, work / "ray-ship", ray=cluster.address, timeout=90, progress=False, on_result=note, on_bundle=hide)
        assert bundle and not ship_dir.exists(), bundle
        want_bytes = sum(p.stat().st_size for p in [moved / p.relative_to(ship_dir) for p in inputs])
        assert (r.shipped_files, r.shipped_bytes) == (len(inputs), want_bytes), (r.summary(), len(inputs), want_bytes)
        assert bundle["files"] == len(inputs) and bundle["bytes"] == want_bytes, bundle
        assert seen and all("parvo-bundle-" in x and not x.startswith(str(ship_dir)) for x in seen), seen
        assert [f for f, _ in r.failed] == ["empty.png"], r.failed
        same_outputs(work / "local-ship", work / "ray-ship", "shipped vs local")
        workers = {x[: x.index(str(ship_dir))] for x in seen}
        log(
            f"4b. shipped {r.shipped_files} files, {r.shipped_bytes} bytes, once; jobs spec "
            f"{bundle['spec_bytes']} bytes pickled; {len(workers)} worker copies; {r.summary()}"
        )
        print(json.dumps({
            "ok": True, "retried": retried, "on_worker": len(on_worker),
            "shipped_files": r.shipped_files, "shipped_bytes": r.shipped_bytes,
        }))
        return 0
    finally:
        ray.shutdown()
        cluster.shutdown()


if __name__ == "__main__":
    sys.exit(main())
