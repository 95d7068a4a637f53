"""The Ray cases of test_batch.py, run as a script inside a private network
namespace (Ray advertises the machine's address; `unshare -n` keeps it to
a loopback of its own):

    unshare -n sh -c 'ip link set lo up && python batch_ray_case.py WORKDIR'

Starts a 2-node `ray.cluster_utils.Cluster` (a head and a worker node of
1 CPU each), then: the Ray executor gives the local executor's bytes and
manifest; a resumed run renders nothing; a run whose worker node is
removed mid-run completes with every output correct, no partial or
duplicate file. Exit code 0 if all hold; the failed check on stderr else.
Also the jobs files of test_batch.py (`write_jobs`).
"""

from __future__ import annotations

import json
import sys
import time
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
        for f in ("output", "status", "tasks", "sha256", "size", "width", "height"):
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
        log(f"1. ray == local ({r.summary()}); nodes {sorted(n[:8] for n in nodes)}")

        # 2. Resuming the finished batch renders nothing.
        r = pb.run(small, work / "ray-small", ray=cluster.address, resume=True, timeout=60, progress=False)
        assert r.ok and r.rendered == 0 and r.written == 0, r.summary()
        assert r.skipped == len(manifest(work / "local-small")), r.summary()
        log("2. resume rendered nothing")

        # 3. The worker node removed mid-run: its tasks run again on the head.
        removed: dict[str, object] = {}

        def kill(info: dict[str, object]) -> None:
            # At the worker node's first result: it has more tasks in flight.
            if not removed and info["node"] == worker_id:
                t = time.monotonic()
                cluster.remove_node(worker, allow_graceful=False)
                removed.update(at=info["done"], running=info["running"], secs=time.monotonic() - t)

        # In chunks of 2 tasks a call: a retry reruns the chunk.
        r = pb.run(
            big, work / "ray-big", ray=cluster.address, chunk=2, timeout=120, progress=False, on_result=kill
        )
        assert removed, "the worker node was never removed"
        assert r.ok, r.summary() + " " + repr(r.failed)
        same_outputs(work / "local-big", work / "ray-big", "node kill vs local")
        assert not [f for f in files(work / "ray-big") if f.endswith(".tmp")], "temporary files left"
        m = manifest(work / "ray-big")
        on_worker = [k for k, v in m.items() if str(v["node"]).find(worker_id) >= 0]
        log(
            f"3. worker removed after {removed['at']} results, {removed['running']} in flight "
            f"({removed['secs']:.1f} s): {r.summary()}; "
            f"outputs from the worker node {len(on_worker)}, retried tasks {r.retried}"
        )
        assert on_worker, "no output from the worker node"
        assert r.retried >= 1, "no task ran again after the node went"
        print(json.dumps({"ok": True, "retried": r.retried, "on_worker": len(on_worker)}))
        return 0
    finally:
        ray.shutdown()
        cluster.shutdown()


if __name__ == "__main__":
    sys.exit(main())
