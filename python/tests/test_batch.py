"""parvo.batch (issue 20): the local executor writes the Rust CLI's bytes and
manifest, bad jobs files name their line, failed inputs fail alone,
--resume renders nothing twice; the Ray executor on a 2-node cluster in a
network namespace of its own gives the same bytes, also when a node dies
mid-run (batch_ray_case.py)."""

import hashlib
import json
import os
import pickle
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import parvo.batch as pb
from parvo import _parvo
from batch_ray_case import files, manifest, same_outputs, write_jobs
from conftest import REPO, SCENES

EXPECTED = [
    "box_30_20.png",
    "box_front.png",
    "manifest.jsonl",
    "tiled.png",
    "turn/box_000.png",
    "turn/box_001.png",
    "turn/box_002.png",
    "turn/box_003.png",
    "whole.png",
]
FIELDS = {"id", "output", "status", "tasks", "sha256", "size", "width", "height", "render_ms", "node", "attempt"}


def test_local_run_writes_the_outputs_and_manifest(tmp_path):
    jobs = write_jobs(tmp_path / "in")
    r = pb.run(jobs, tmp_path / "out", progress=False)
    out = tmp_path / "out"
    assert r.ok and r.executor == "local", r.summary()
    assert files(out) == EXPECTED, "no temporary or partial files"
    assert (r.written, r.skipped, r.rendered) == (8, 0, 10)
    assert r.loads == 2, "the box and the scene loaded once each"
    # A frame in 3 bands is the whole frame, byte for byte.
    assert (out / "tiled.png").read_bytes() == (out / "whole.png").read_bytes()
    m = manifest(out)
    assert sorted(m) == [f for f in EXPECTED if f != "manifest.jsonl"]
    for k, v in m.items():
        assert set(v) == FIELDS, k
        data = (out / k).read_bytes()
        assert v["sha256"] == hashlib.sha256(data).hexdigest() and v["size"] == len(data)
        assert v["status"] == "ok" and v["attempt"] == 1 and v["output"] == k
    assert m["tiled.png"]["tasks"] == ["tiled.png#1/3", "tiled.png#2/3", "tiled.png#3/3"]
    assert (m["whole.png"]["width"], m["whole.png"]["height"]) == (64, 48)
    # The jobs' size overrides the scene's 1280 x 720; transparent: RGBA.
    from PIL import Image

    with Image.open(out / "whole.png") as img:
        assert (img.size, img.mode) == ((64, 48), "RGBA")
    with Image.open(out / "box_front.png") as img:
        assert (img.size, img.mode) == ((64, 48), "RGB")


def test_local_gives_the_cli_bytes_and_manifest(tmp_path, cli):
    jobs = write_jobs(tmp_path / "in")
    pb.run(jobs, tmp_path / "py", progress=False)
    o = subprocess.run(
        [cli, "batch", str(jobs), "--out", str(tmp_path / "rs"), "--threads", "2"],
        capture_output=True, text=True, timeout=300,
    )
    assert o.returncode == 0, o.stderr
    same_outputs(tmp_path / "rs", tmp_path / "py", "python vs parvo batch")
    rs, py = manifest(tmp_path / "rs"), manifest(tmp_path / "py")
    for k in rs:
        assert rs[k]["node"] == py[k]["node"] and rs[k]["attempt"] == py[k]["attempt"], k
    # The lines themselves: the same text but for render_ms (serde_json's
    # sorted keys, compact separators).
    def lines(d):
        out = {}
        for line in (tmp_path / d / "manifest.jsonl").read_text().splitlines():
            v = json.loads(line)
            out[v["id"]] = line.replace(f'"render_ms":{json.dumps(v["render_ms"])}', '"render_ms":0')
        return out

    assert lines("py") == lines("rs")
    assert list(json.loads(next(iter(lines("rs").values())))) == sorted(FIELDS)


def test_chunks_and_a_tight_bound_give_the_same_files(tmp_path):
    jobs = write_jobs(tmp_path / "in")
    pb.run(jobs, tmp_path / "a", progress=False)
    r = pb.run(jobs, tmp_path / "b", chunk=3, max_in_flight=2, threads=2, progress=False)
    assert r.ok and r.rendered == 10, r.summary()
    same_outputs(tmp_path / "a", tmp_path / "b", "chunk=3, max_in_flight=2")
    with pytest.raises(ValueError, match="chunk"):
        pb.run(jobs, tmp_path / "c", chunk=0)


def test_a_bad_jobs_file_names_its_line_and_writes_nothing(tmp_path, capsys):
    jobs = write_jobs(tmp_path / "in")
    text = jobs.read_text().replace("spp = 2", "spp = 2\nwidht = 4")
    jobs.write_text(text)
    line = text.splitlines().index("widht = 4") + 1
    with pytest.raises(ValueError, match=rf"jobs\.toml:line {line}, column 1 .*unknown field `widht`"):
        pb.run(jobs, tmp_path / "out", progress=False)
    assert pb.main([str(jobs), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert f"jobs.toml:line {line}," in err and "unknown field" in err, err
    assert not (tmp_path / "out").exists(), "nothing written"
    with pytest.raises(OSError):
        pb.run(tmp_path / "missing.toml", tmp_path / "out", progress=False)


def test_a_failed_input_fails_alone_and_the_exit_code_says_so(tmp_path, capsys):
    jobs = write_jobs(tmp_path / "in")
    (tmp_path / "in" / "empty.obj").write_text("# no faces\n")
    jobs.write_text(jobs.read_text() + '\n[[render]]\nmodel = "empty.obj"\n')
    assert pb.main([str(jobs), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "1 failed" in err and "parvo: failed: empty.png:" in err, err
    m = manifest(tmp_path / "out")
    assert m["empty.png"]["status"] == "failed" and "empty.obj" in str(m["empty.png"]["error"])
    assert set(m["empty.png"]) == {"id", "output", "status", "error", "node", "attempt"}
    assert sum(v["status"] == "ok" for v in m.values()) == 8
    assert not (tmp_path / "out" / "empty.png").exists()


def test_resume_renders_nothing_the_second_time_and_redoes_a_changed_output(tmp_path):
    jobs = write_jobs(tmp_path / "in")
    out = tmp_path / "out"
    first = pb.run(jobs, out, progress=False)
    before = {f: (out / f).read_bytes() for f in files(out) if f != "manifest.jsonl"}
    r = pb.run(jobs, out, resume=True, progress=False)
    assert (r.rendered, r.written, r.skipped) == (0, 0, first.written), r.summary()
    # A changed file (and a deleted one) are rendered again, the rest not.
    (out / "whole.png").write_bytes(b"not a png")
    (out / "turn" / "box_001.png").unlink()
    r = pb.run(jobs, out, resume=True, progress=False)
    assert (r.rendered, r.written) == (2, 2), r.summary()
    assert {f: (out / f).read_bytes() for f in before} == before
    # Without --resume everything is rendered again.
    assert pb.run(jobs, out, progress=False).rendered == 10


def test_outputs_never_overwrite_an_input(tmp_path):
    jobs = write_jobs(tmp_path / "in")
    jobs.write_text(jobs.read_text().replace('name = "whole"', 'name = "whole"\noutput = "../in/x.png"'))
    with pytest.raises(ValueError, match="output"):
        pb.run(jobs, tmp_path / "out", progress=False)


def test_the_bindings_tasks_pickles_and_band_writer(tmp_path):
    jobs = _parvo.BatchJobs.load(write_jobs(tmp_path / "in"))
    tasks = jobs.tasks()
    assert len(jobs) == len(tasks) == 10 and [t["index"] for t in tasks] == list(range(10))
    t = tasks[6]
    assert (t["id"], t["band"], t["bands"], t["kind"]) == ("tiled.png#1/3", 0, 3, "scene")
    again = pickle.loads(pickle.dumps(jobs))
    assert again.tasks() == tasks and again.text == jobs.text
    cache = _parvo.InputCache()
    bands = [_parvo.render_batch_task(jobs, i, cache) for i in (6, 7, 8)]
    whole = _parvo.render_batch_task(jobs, 9, cache)
    assert cache.loads == 1 and whole["png"] and not bands[0]["png"]
    assert [b["rows"] for b in bands] == [16, 16, 16] and bands[0]["frame"] == (64, 48)
    w = _parvo.BandWriter(tmp_path / "s.png", 64, 48, 4)
    with pytest.raises(ValueError, match="rows"):
        w.write_band(bands[0]["data"][:-1], 16)
    for b in bands:
        w.write_band(b["data"], b["rows"])
    assert w.rows == 48 and not (tmp_path / "s.png").exists()
    w.finish()
    assert (tmp_path / "s.png").read_bytes() == whole["data"]
    with pytest.raises(RuntimeError, match="finished"):
        w.finish()
    w = _parvo.BandWriter(tmp_path / "t.png", 64, 48, 4)
    w.write_band(bands[0]["data"], 16)
    with pytest.raises(ValueError, match="16 of 48 rows"):
        w.finish()
    w = _parvo.BandWriter(tmp_path / "u.png", 64, 48, 4)
    w.close()
    assert sorted(os.listdir(tmp_path)) == ["in", "s.png"], "no partial or temporary file"
    with pytest.raises(ValueError, match="task 10"):
        _parvo.render_batch_task(jobs, 10, cache)


def test_the_bindings_input_files_and_jobs_over_a_copy(tmp_path):
    jobs = _parvo.BatchJobs.load(write_jobs(tmp_path / "in"))
    files = jobs.input_files()
    # The showcase's textures are generated: no files besides the scene.
    assert files == sorted([str(tmp_path / "in" / "box.glb"), str(SCENES / "showcase.toml")])
    assert jobs.root is None
    # The copies under a root, as a Ray worker writes them: the same tasks,
    # read from there.
    root = tmp_path / "root"
    for f in files:
        to = root.joinpath(*Path(f).parts[1:])
        to.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(f, to)
    under = _parvo.BatchJobs.from_toml(jobs.text, jobs.path, jobs.base_dir, root)
    assert under.root == root and pickle.loads(pickle.dumps(under)).root == root
    assert [t["id"] for t in under.tasks()] == [t["id"] for t in jobs.tasks()]
    assert all(str(t["input"]).startswith(str(root) + os.sep) for t in under.tasks())
    cache = _parvo.InputCache()
    a, b = _parvo.render_batch_task(jobs, 9, cache), _parvo.render_batch_task(under, 9, cache)
    assert a["input"] == SCENES / "showcase.toml" and str(b["input"]) == str(root) + str(a["input"])
    assert a["data"] == b["data"] and cache.loads == 2
    with pytest.raises(ValueError, match="no such file"):
        _parvo.BatchJobs.from_toml(jobs.text, jobs.path, jobs.base_dir, tmp_path / "nothing")


def test_the_bindings_manifest_lines_and_resume(tmp_path):
    assert pb.MANIFEST == _parvo.MANIFEST == "manifest.jsonl"
    (tmp_path / "a.png").write_bytes(b"abc")
    sha, size = _parvo.sha256_file(tmp_path / "a.png")
    assert (sha, size) == (hashlib.sha256(b"abc").hexdigest(), 3)
    m = _parvo.Manifest(tmp_path / pb.MANIFEST)
    ok = m.ok(
        id="a.png", output="a.png", tasks=["a.png"], sha256=sha, size=size, width=4, height=2,
        render_ms=1.23449, node="n", attempt=1,
    )
    assert ok == (
        '{"attempt":1,"height":2,"id":"a.png","node":"n","output":"a.png","render_ms":1.234,'
        f'"sha256":"{sha}","size":3,"status":"ok","tasks":["a.png"],"width":4}}'
    )
    bad = m.failed(id="b.png#1/2", output="b.png", error="é \"x\"", node="n", attempt=2)
    assert bad == '{"attempt":2,"error":"é \\"x\\"","id":"b.png#1/2","node":"n","output":"b.png","status":"failed"}'
    assert m.path == tmp_path / pb.MANIFEST
    del m
    assert (tmp_path / pb.MANIFEST).read_text(encoding="utf-8") == ok + "\n" + bad + "\n"
    assert _parvo.finished_outputs(tmp_path / pb.MANIFEST, tmp_path) == {"a.png": sha}
    (tmp_path / "a.png").write_bytes(b"abd")
    assert _parvo.finished_outputs(tmp_path / pb.MANIFEST, tmp_path) == {}
    with pytest.raises(FileNotFoundError, match="missing"):
        _parvo.sha256_file(tmp_path / "missing")


def test_bundle_folders_of_dead_workers_are_swept(tmp_path):
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    dead = int(gone.stdout)
    for name in (f"parvo-bundle-{dead}-abc", f"parvo-bundle-{os.getpid()}-def", "parvo-bundle-x", "other"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "f").write_text("x")
    pb._sweep_stale_bundles(str(tmp_path))
    # The dead worker's copy goes; this process's, and names not of a pid, stay.
    left = sorted(os.listdir(tmp_path))
    assert left == sorted([f"parvo-bundle-{os.getpid()}-def", "parvo-bundle-x", "other"]), left


def test_ray_missing_says_how_to_install_it(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    jobs = write_jobs(tmp_path / "in")
    assert pb.main([str(jobs), "--out", str(tmp_path / "out"), "--ray", "auto"]) == 2
    err = capsys.readouterr().err
    assert 'pip install "parvo[ray]"' in err and 'pip install "./python[ray]"' in err, err
    assert not (tmp_path / "out").exists()


def test_ray_on_a_two_node_cluster_in_a_network_namespace(tmp_path):
    """batch_ray_case.py: Ray == local bytes and manifest, resume, a node removed mid-run."""
    try:
        import ray  # noqa: F401
    except ImportError as e:
        pytest.skip(f"ray is not installed ({e}): pip install 'ray>=2.60' to run the Ray tests")
    if shutil.which("unshare") is None or shutil.which("ip") is None:
        pytest.skip("needs unshare and ip (util-linux, iproute2) for a private network namespace")
    probe = subprocess.run(["unshare", "-n", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"unshare -n is not permitted here: {probe.stderr.strip()}")
    case = REPO / "python" / "tests" / "batch_ray_case.py"
    cmd = f"ip link set lo up && exec '{sys.executable}' '{case}' '{tmp_path}'"
    try:
        # From a scratch folder: Ray puts the driver's folder on its workers'
        # sys.path, and python/ holds the package's sources without the native module.
        o = subprocess.run(
            ["unshare", "-n", "sh", "-c", cmd], capture_output=True, text=True, timeout=240, cwd=tmp_path
        )
    except subprocess.TimeoutExpired as e:
        err = e.stderr.decode(errors="replace") if isinstance(e.stderr, bytes) else str(e.stderr)
        pytest.fail(f"the Ray cases did not finish in 240 s:\n{err[-4000:]}")
    (tmp_path / "case.stderr").write_text(o.stderr)
    steps = "\n".join(x for x in o.stderr.splitlines() if x.startswith("[ "))
    assert o.returncode == 0, f"exit {o.returncode}\n{steps}\nstdout: {o.stdout[-2000:]}\n{o.stderr[-6000:]}"
    print(steps)
    done = [x for x in o.stdout.splitlines() if x.startswith('{"ok"')]
    assert done and json.loads(done[-1])["ok"], o.stdout[-2000:]
