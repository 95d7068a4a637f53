"""Batch rendering of a jobs file (docs/batch.md), in this process or on a Ray cluster.

    python -m parvo.batch jobs.toml --out renders/                 # local, all cores
    python -m parvo.batch jobs.toml --out renders/ --ray auto      # the running Ray cluster
    python -m parvo.batch jobs.toml --out renders/ --ray local     # a Ray instance of its own
    python -m parvo.batch jobs.toml --out renders/ --resume

or from code: ``parvo.batch.run("jobs.toml", "renders/", ray="auto")``.

The library expands the jobs file into tasks (the same ids, in the same
order, as ``parvo batch``); the executors only schedule them. Either way
the driver (this process) writes every output atomically (a temporary
file renamed into place), stitches the bands of a tiled frame in order
through the library's band writer, and appends one line per output to
``OUT/manifest.jsonl`` with the fields of ``parvo batch``'s manifest: the
same jobs give the same files, byte for byte, locally, on Ray and from
the Rust CLI.

On Ray: the jobs (their text, expanded again once per worker process)
and the bundle of their input files (every model, scene, texture, MTL
library and glTF buffer they read, ``BatchJobs.input_files``) go into the
object store once each (``ray.put``); every worker process fetches the
bundle once, writes it under a private folder and expands the jobs over
it (``BatchJobs.from_toml(..., root=...)``), so workers need no access to
the driver's files. A bundle over ``max_bundle_bytes`` (2 GiB) is not
shipped: the workers then read the inputs by path (one machine, or
shared storage), with a warning. Each task is a remote call with
``max_retries`` (a worker or node that dies has its tasks run again
elsewhere); every worker process keeps its loaded inputs (a module-level
``InputCache``); tasks in flight are bounded (``ray.wait``).
"""

from __future__ import annotations

import argparse
import atexit
import concurrent.futures as cf
import hashlib
import importlib
import itertools
import os
import pickle
import shutil
import sys
import tempfile
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

from . import _parvo

__all__ = ["MANIFEST", "MAX_BUNDLE_BYTES", "BatchResult", "RayMissing", "main", "run"]

#: The manifest's name in the output folder (as ``parvo batch``'s).
MANIFEST: str = _parvo.MANIFEST

#: ``run``'s default ``max_bundle_bytes``: inputs shipped through Ray's
#: object store up to 2 GiB in all (the driver holds the bundle twice while
#: putting it: its files and their serialised copy).
MAX_BUNDLE_BYTES = 2 << 30

RAY_INSTALL = (
    'pip install "parvo[ray]"   (from a checkout of parvo: pip install "./python[ray]")'
)

Task = Dict[str, Any]
Result = Dict[str, Any]
PathLike = Union[str, "os.PathLike[str]"]


class RayMissing(RuntimeError):
    """``ray=...`` was asked for and Ray is not installed."""


@dataclass
class BatchResult:
    """What a run did."""

    jobs: Path
    out: Path
    manifest: Path
    executor: str
    #: Outputs written by this run.
    written: int = 0
    #: Outputs skipped by ``resume`` (already done).
    skipped: int = 0
    #: Tasks rendered.
    rendered: int = 0
    #: Failed outputs: (the failed task's id, the error).
    failed: List[Tuple[str, str]] = field(default_factory=list)
    #: Input loads over all worker processes.
    loads: int = 0
    #: Tasks that ran more than once (Ray's retries).
    retried: int = 0
    #: Ray: input files shipped through the object store, and their bytes
    #: (0, 0: read by path on the workers; always so locally).
    shipped_files: int = 0
    shipped_bytes: int = 0
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return not self.failed

    def summary(self) -> str:
        rate = self.rendered / max(self.seconds, 1e-3)
        return (
            f"parvo: batch {self.jobs} ({self.executor}): {self.written} output(s) written, "
            f"{self.skipped} already done (--resume), {len(self.failed)} failed; "
            f"{self.rendered} task(s) rendered in {self.seconds:.1f} s ({rate:.2f} renders/s), "
            f"{self.loads} input load(s), {self.retried} retried; manifest {self.manifest}"
        )


# ---------------------------------------------------------------------------
# Worker side: one task, with the process's inputs loaded once.

#: What the driver puts in the object store about the jobs: their text,
#: path, folder (absolute), the folder as the driver named it, and the
#: bundle's key ("": inputs read by path).
Spec = Tuple[str, str, str, str, str]

_WORKER_LOCK = threading.Lock()
#: The process's jobs: their key, what the driver sent, the jobs expanded
#: (over the bundle's copy if there is one), the copy's folder.
_WORKER_JOBS: Optional[Tuple[str, Spec, Any, Optional[str]]] = None
#: The process's loaded inputs (models, scenes).
_WORKER_CACHE: Optional[Any] = None
#: The bundle written by this process: (its key, the folder it is under).
_WORKER_BUNDLE: Optional[Tuple[str, str]] = None


def _under_root(root: str, path: str) -> str:
    """Where the copy of the absolute `path` is under `root` (as the
    library's ``Jobs::from_toml_under`` looks for it)."""
    return os.path.join(root, *Path(path).parts[1:])


def _remove_bundle_folder(root: str) -> None:
    shutil.rmtree(root, ignore_errors=True)


#: A bundle folder's name: its worker process's id after the prefix.
_BUNDLE_PREFIX = "parvo-bundle-"


def _sweep_stale_bundles(tmp: str) -> None:
    """Removes the bundle folders in `tmp` of worker processes that are
    gone: Ray ends its workers with a signal, so their ``atexit`` clean-up
    often never runs; the next worker on the machine does it."""
    try:
        names = os.listdir(tmp)
    except OSError:
        return
    for name in names:
        if not name.startswith(_BUNDLE_PREFIX):
            continue
        pid_text = name[len(_BUNDLE_PREFIX):].split("-", 1)[0]
        if not pid_text.isdigit() or int(pid_text) == os.getpid():
            continue
        try:
            os.kill(int(pid_text), 0)
        except ProcessLookupError:
            _remove_bundle_folder(os.path.join(tmp, name))
        except OSError:
            pass  # alive, another user's: not ours to remove


def _bundle_root(key: str, ref: Any) -> str:
    """The folder holding this process's copy of the bundle `key`: fetched
    from the object store (`ref`) and written out on the first task of the
    process, kept for the next ones (and the next batches on the same
    files); the copy of an earlier bundle is removed. Called under
    ``_WORKER_LOCK``."""
    global _WORKER_BUNDLE
    if _WORKER_BUNDLE is not None and _WORKER_BUNDLE[0] == key:
        return _WORKER_BUNDLE[1]
    ray: Any = importlib.import_module("ray")
    files: Dict[str, bytes] = ray.get(ref)
    _sweep_stale_bundles(tempfile.gettempdir())
    root = tempfile.mkdtemp(prefix=f"{_BUNDLE_PREFIX}{os.getpid()}-")
    atexit.register(_remove_bundle_folder, root)
    try:
        for path, data in files.items():
            dst = _under_root(root, path)
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            with open(dst, "wb") as f:
                f.write(data)
    except BaseException:
        _remove_bundle_folder(root)
        raise
    del files
    if _WORKER_BUNDLE is not None:
        _remove_bundle_folder(_WORKER_BUNDLE[1])
    _WORKER_BUNDLE = (key, root)
    return root


def _worker_state(key: str, refs: List[Any]) -> Tuple[Spec, Any, Any, Optional[str]]:
    """The jobs `key` (`refs`: the references of their spec and of the
    bundle, fetched on the process's first task of the batch only), the
    process's input cache, and the bundle's folder (None: read by path)."""
    global _WORKER_CACHE, _WORKER_JOBS
    with _WORKER_LOCK:
        if _WORKER_JOBS is None or _WORKER_JOBS[0] != key:
            ray: Any = importlib.import_module("ray")
            spec: Spec = ray.get(refs[0])
            text, path, base_dir, _, bundle_key = spec
            root = _bundle_root(bundle_key, refs[1]) if bundle_key else None
            if root is not None:
                # The jobs' folder, which inputs named through `..` go through.
                os.makedirs(_under_root(root, base_dir), exist_ok=True)
            jobs = _parvo.BatchJobs.from_toml(text, path, base_dir, root)
            _WORKER_JOBS = (key, spec, jobs, root)
        if _WORKER_CACHE is None:
            _WORKER_CACHE = _parvo.InputCache(16)
        _, spec, jobs, root = _WORKER_JOBS
        return spec, jobs, _WORKER_CACHE, root


def _driver_names(msg: str, spec: Spec, root: Optional[str]) -> str:
    """An error message naming files as ``parvo batch`` on the driver
    would: the bundle's folder `root` taken out of the paths, and the
    jobs' folder (absolute on the workers) back to the driver's spelling
    of it."""
    _, _, base_dir, named_base, _ = spec
    here = _under_root(root, base_dir) if root is not None else base_dir.rstrip(os.sep)
    msg = msg.replace(here + os.sep, named_base + os.sep if named_base else "")
    return msg.replace(root, "") if root is not None else msg


def _render_one(jobs: Any, cache: Any, index: int, threads: Optional[int]) -> Result:
    """Renders task `index`: the render's dict, or ``{"error": message}``."""
    try:
        r: Result = dict(_parvo.render_batch_task(jobs, index, cache, True, threads))
    except (ValueError, OSError) as e:
        return {"error": str(e), "loads": cache.loads}
    r["loads"] = cache.loads
    return r


def _ray_attempt() -> int:
    """This task's attempt (from 1). Ray has no public call for it; its core
    worker's is used when present, else 1."""
    try:
        rw: Any = importlib.import_module("ray._private.worker")
        n = rw.global_worker.core_worker.get_current_task_attempt_number()
        return int(n) + 1
    except Exception:  # noqa: BLE001 - a private API: any change means "unknown"
        return 1


def _ray_task(key: str, refs: List[Any], indices: List[int], threads: Optional[int]) -> List[Result]:
    """The body of the Ray task (``ray.remote`` wraps it in the driver): the
    tasks `indices` (one, or a chunk of consecutive ones) of the jobs
    `key`, in order. `refs` holds the references of the jobs' spec and of
    the input files' bundle (if shipped) in the object store: in a list,
    so that Ray passes them over instead of fetching them for every task;
    a worker process fetches them on its first task of the batch."""
    ray: Any = importlib.import_module("ray")
    spec, jobs, cache, root = _worker_state(key, refs)
    node, attempt = ray.get_runtime_context().get_node_id(), _ray_attempt()
    out = []
    for index in indices:
        r = _render_one(jobs, cache, index, threads)
        if "error" in r:
            r["error"] = _driver_names(str(r["error"]), spec, root)
        r.update(node=node, attempt=attempt, pid=os.getpid())
        out.append(r)
    return out


# ---------------------------------------------------------------------------
# Executors: submit a task, wait for some, take a result.


class _Local:
    """Tasks on threads of this process (the renders release the GIL)."""

    name = "local"

    def __init__(self, jobs: Any, threads: int) -> None:
        self.jobs = jobs
        self.cache = _parvo.InputCache(max(16, 4 * threads))
        self.pool = cf.ThreadPoolExecutor(max_workers=threads, thread_name_prefix="parvo-batch")
        self.node = _hostname()
        self.capacity = 2 * threads

    def submit(self, indices: List[int]) -> Any:
        return self.pool.submit(
            lambda: [_render_one(self.jobs, self.cache, i, None) for i in indices]
        )

    def wait(self, handles: Sequence[Any], timeout: float) -> List[Any]:
        done, _ = cf.wait(handles, timeout=timeout, return_when=cf.FIRST_COMPLETED)
        return list(done)

    def result(self, handle: Any, n: int) -> List[Result]:
        rs: List[Result] = handle.result()
        for r in rs:
            r.update(node=self.node, attempt=1, pid=os.getpid())
        return rs

    def cancel(self, handles: Sequence[Any]) -> None:
        for h in handles:
            h.cancel()

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


class _Ray:
    """Tasks on a Ray cluster."""

    name = "ray"

    def __init__(
        self,
        ray: Any,
        jobs: Any,
        address: str,
        max_retries: int,
        cpus_per_task: int,
        max_in_flight: Optional[int],
        max_bundle_bytes: int,
        on_bundle: Optional[Callable[[Dict[str, Any]], None]],
    ) -> None:
        self.ray = ray
        self.owns = False
        # The input files, read before Ray starts (an unreadable one stops the run).
        files = _bundle_files(jobs, max_bundle_bytes)
        bundle_key, data = _read_bundle(files) if files is not None else ("", None)
        if not ray.is_initialized():
            if address == "local":
                ray.init(address="local", include_dashboard=False, log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
            self.owns = True
        # The jobs and the input files once into the object store (or no
        # files: read by path); each task gets the references.
        base_dir = os.path.abspath(os.fspath(jobs.base_dir))
        named_base = os.path.dirname(os.fspath(jobs.path))
        spec: Spec = (jobs.text, os.fspath(jobs.path), base_dir, named_base, bundle_key)
        self.key = hashlib.sha256("\0".join(spec).encode()).hexdigest()
        self.shipped_files, self.shipped_bytes = 0, 0
        try:
            self.refs: List[Any] = [ray.put(spec)]
            if data is not None:
                self.refs.append(ray.put(data))
        except BaseException:
            self.close()
            raise
        if data is not None:
            self.shipped_files, self.shipped_bytes = len(data), sum(len(b) for b in data.values())
            del data
        if on_bundle is not None:
            on_bundle({
                "files": self.shipped_files, "bytes": self.shipped_bytes, "key": bundle_key,
                "spec_bytes": len(pickle.dumps(spec)),
            })
        # SPREAD: tasks go to every node (Ray's default fills the driver's
        # node first, while it is under half busy).
        self.remote = ray.remote(
            max_retries=max_retries, num_cpus=cpus_per_task, scheduling_strategy="SPREAD"
        )(_ray_task)
        self.threads = cpus_per_task
        self.max_retries = max_retries
        cpus = int(ray.cluster_resources().get("CPU", 1))
        self.capacity = max_in_flight or max(2, 2 * cpus // max(1, cpus_per_task))
        self.errors = (ray.exceptions.RayError,)

    def submit(self, indices: List[int]) -> Any:
        return self.remote.remote(self.key, self.refs, indices, self.threads)

    def wait(self, handles: Sequence[Any], timeout: float) -> List[Any]:
        ready, _ = self.ray.wait(list(handles), num_returns=1, timeout=timeout)
        if ready:
            # Whatever else is ready too, without waiting.
            more, _ = self.ray.wait(list(handles), num_returns=len(handles), timeout=0)
            return list(dict.fromkeys(list(ready) + list(more)))
        return list(ready)

    def result(self, handle: Any, n: int) -> List[Result]:
        try:
            rs: List[Result] = self.ray.get(handle, timeout=600)
        except self.errors as e:
            # The task's retries ran out (workers or nodes died each time), or
            # its result was lost: the output fails, the rest go on.
            cause = getattr(e, "cause", None)
            if isinstance(cause, Exception):
                # The task's own exception (a bug, not a render error: those are results).
                msg = f"{type(cause).__name__}: {cause}"
            else:
                lines = str(e).strip().splitlines()
                msg = f"{type(e).__name__}: {lines[-1] if lines else ''}"
            fail = {"error": f"ray: {msg}".strip(), "node": "?", "attempt": self.max_retries + 1}
            return [dict(fail) for _ in range(n)]
        return rs

    def cancel(self, handles: Sequence[Any]) -> None:
        for h in handles:
            try:
                self.ray.cancel(h)
            except Exception:  # noqa: BLE001 - best effort at exit
                pass

    def close(self) -> None:
        if self.owns:
            self.ray.shutdown()


def _import_ray() -> Any:
    # By name: Ray is optional (mypy sees it as Any, installed or not).
    try:
        ray: Any = importlib.import_module("ray")
    except ImportError as e:
        raise RayMissing(f"Ray is not installed ({e}); install it with: {RAY_INSTALL}") from e
    return ray


# ---------------------------------------------------------------------------
# The driver.


def _hostname() -> str:
    """This machine's name, as ``parvo batch`` writes it."""
    try:
        name = Path("/proc/sys/kernel/hostname").read_text().strip()
    except OSError:
        name = ""
    return name or "local"


_TMP_COUNTER = itertools.count()


def _write_atomically(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}-p{next(_TMP_COUNTER)}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _bundle_files(jobs: Any, max_bytes: int) -> Optional[List[str]]:
    """The input files to ship, or None: `max_bytes` 0 (read by path), or
    a bundle over `max_bytes` (a warning says so)."""
    if max_bytes <= 0:
        return None
    files: List[str] = jobs.input_files()
    total = 0
    for f in files:
        try:
            total += os.stat(f).st_size
        except OSError as e:
            raise OSError(f"{f}: an input of {jobs.path}: {e}") from e
    if total > max_bytes:
        warnings.warn(
            f"parvo: batch {jobs.path}: its {len(files)} input file(s) are {total} bytes, over "
            f"max_bundle_bytes ({max_bytes}): not shipped through Ray's object store; the "
            "workers read them by path (they must see the driver's files: one machine or "
            "shared storage)",
            RuntimeWarning,
            stacklevel=4,
        )
        return None
    return files


def _read_bundle(files: List[str]) -> Tuple[str, Dict[str, bytes]]:
    """The files' bytes by absolute path, and the sha256 of all (paths,
    sizes and bytes): the key a worker keeps its copy under."""
    h = hashlib.sha256()
    data: Dict[str, bytes] = {}
    for f in files:
        try:
            with open(f, "rb") as fh:
                b = fh.read()
        except OSError as e:
            raise OSError(f"{f}: cannot read an input: {e}") from e
        h.update(f"{f}\0{len(b)}\0".encode())
        h.update(b)
        data[f] = b
    return h.hexdigest(), data


def _same_file(a: Path, b: Path) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.abspath(a) == os.path.abspath(b)


class _Output:
    """One output being made: its tasks (bands), the bands arrived out of
    order, the band writer."""

    def __init__(self, name: str, tasks: List[Task]) -> None:
        self.name = name
        self.tasks = tasks
        self.next_band = 0
        self.pending: Dict[int, Result] = {}
        self.writer: Optional[Any] = None
        self.render_ms = 0.0
        self.nodes: List[str] = []
        self.attempt = 1
        self.failed = False
        self.size = (0, 0)


class _Progress:
    def __init__(self, total: int, stream: Any, enabled: bool) -> None:
        self.total = total
        self.stream = stream
        self.tty = enabled and hasattr(stream, "isatty") and stream.isatty()
        self.enabled = enabled
        self.t0 = time.monotonic()
        self.last = 0.0

    def show(self, done: int, failed: int, running: int, final: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not final and now - self.last < (0.2 if self.tty else 10.0):
            return
        self.last = now
        rate = done / max(now - self.t0, 1e-3)
        line = (
            f"batch: {done}/{self.total} tasks, done {done}, failed {failed}, "
            f"running {running}, {rate:.1f} renders/s"
        )
        if self.tty:
            self.stream.write("\r\x1b[K" + line + ("\n" if final else ""))
        elif not final:
            self.stream.write(line + "\n")
        self.stream.flush()


def run(
    jobs: PathLike,
    out: PathLike,
    ray: Optional[str] = None,
    resume: bool = False,
    threads: Optional[int] = None,
    max_retries: int = 3,
    cpus_per_task: int = 1,
    max_in_flight: Optional[int] = None,
    chunk: int = 1,
    timeout: Optional[float] = None,
    progress: bool = True,
    on_result: Optional[Callable[[Dict[str, Any]], None]] = None,
    max_bundle_bytes: int = MAX_BUNDLE_BYTES,
    on_bundle: Optional[Callable[[Dict[str, Any]], None]] = None,
) -> BatchResult:
    """Renders the jobs file `jobs` into the folder `out`.

    ray: None renders in this process (`threads` tasks at once, default the
    jobs' ``threads`` or all cores); ``"auto"`` on the running Ray cluster,
    ``"local"`` on a Ray instance started for the run, or a cluster's
    address (``"HOST:PORT"``, ``"ray://..."``). An already initialised Ray
    (``ray.init`` by the caller) is used as it is. On Ray every task asks
    for `cpus_per_task` CPUs and renders on as many threads, is run again up
    to `max_retries` times if its worker dies, and at most `max_in_flight`
    tasks (default: twice the cluster's CPUs) are submitted at once.
    `chunk` > 1 makes each call render up to that many consecutive tasks
    (fewer calls for small frames; a retry reruns the whole chunk).

    On Ray the input files go to the workers through the object store
    (once a batch, written out once a worker process) when they are at most
    `max_bundle_bytes` in all; over it, or with 0, the workers read them by
    path (over it with a ``RuntimeWarning``). `on_bundle` is called once
    the bundle is in the object store (before any task), with its ``files``,
    ``bytes`` and ``key`` (0, 0 and "" if nothing is shipped), and
    ``spec_bytes``, the pickled size of the jobs' spec put beside it.

    resume skips outputs whose manifest line and sha256 match the file.
    A jobs file error raises ``ValueError`` (``OSError`` if unreadable)
    before anything is written; render errors fail their output only (see
    ``BatchResult.failed``). `timeout` (seconds) bounds the whole run
    (``TimeoutError``); `on_result` is called after each finished task with
    the counts ``done``, ``failed``, ``running`` and the task's ``id``,
    ``node`` and ``input`` (the file the worker read it from).
    """
    t0 = time.monotonic()
    jobs_path = Path(os.fspath(jobs))
    out_dir = Path(os.fspath(out))
    if threads is not None and not 1 <= threads <= 1024:
        raise ValueError(f"threads {threads}: expected 1 to 1024")
    if max_retries < 0 or cpus_per_task < 1 or chunk < 1 or (max_in_flight is not None and max_in_flight < 1):
        raise ValueError(
            "expected max_retries >= 0, cpus_per_task >= 1, chunk >= 1 and max_in_flight >= 1"
        )
    ray_mod = _import_ray() if ray is not None else None
    address = ray or ""
    bj = _parvo.BatchJobs.load(jobs_path)
    tasks: List[Task] = bj.tasks()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OSError(f"{out_dir}: cannot create the output folder: {e}") from e
    inputs = [jobs_path] + sorted({Path(t["input"]) for t in tasks})
    outputs: List[str] = []
    for t in tasks:
        if not outputs or outputs[-1] != t["output"]:
            outputs.append(t["output"])
    for o in outputs:
        for i in inputs:
            if _same_file(out_dir / o, i):
                raise ValueError(
                    f"{out_dir / o}: the output would overwrite an input ({i}); "
                    "choose another output file"
                )
    manifest_path = out_dir / MANIFEST
    finished = _parvo.finished_outputs(manifest_path, out_dir) if resume else {}
    groups: Dict[str, _Output] = {}
    order: List[Task] = []
    skipped = 0
    for t in tasks:
        if t["output"] in finished:
            skipped += t["band"] == 0
            continue
        g = groups.get(t["output"])
        if g is None:
            g = groups[t["output"]] = _Output(t["output"], [])
        g.tasks.append(t)
        order.append(t)

    if ray_mod is None:
        n = threads or bj.threads or os.cpu_count() or 1
        executor: Union[_Local, _Ray] = _Local(bj, n)
    else:
        executor = _Ray(
            ray_mod, bj, address, max_retries, cpus_per_task, max_in_flight, max_bundle_bytes,
            on_bundle,
        )
    # Tasks submitted or waiting to be stitched, at most.
    executor.capacity = max_in_flight if max_in_flight is not None else executor.capacity * chunk
    result = BatchResult(
        jobs=jobs_path, out=out_dir, manifest=manifest_path, executor=executor.name,
        skipped=skipped,
    )
    if isinstance(executor, _Ray):
        result.shipped_files, result.shipped_bytes = executor.shipped_files, executor.shipped_bytes
    bar = _Progress(len(order), sys.stderr, progress)
    in_flight: Dict[Any, List[Task]] = {}
    queued = 0  # tasks in flight (over all calls)
    held = 0  # bands waiting for an earlier band of their output
    counts = {"done": 0, "failed": 0, "running": 0}
    loads: Dict[Tuple[str, int], int] = {}
    next_task = 0
    try:
        manifest = _parvo.Manifest(manifest_path)
    except OSError:
        executor.close()
        raise

    def fail(g: _Output, task_id: str, msg: str, node: str, attempt: int) -> None:
        nonlocal held
        g.failed = True
        held -= len(g.pending)
        g.pending.clear()
        if g.writer is not None:
            g.writer.close()
            g.writer = None
        result.failed.append((task_id, msg))
        counts["failed"] += 1
        manifest.failed(id=task_id, output=g.name, error=msg, node=node, attempt=attempt)

    def take(t: Task, r: Result) -> None:
        """A finished task: into its output (in band order)."""
        nonlocal held
        g = groups[t["output"]]
        node, attempt = str(r.get("node", "?")), int(r.get("attempt", 1))
        if "pid" in r and "loads" in r:
            loads[(node, int(r["pid"]))] = int(r["loads"])
        if attempt > 1:
            result.retried += 1
        if g.failed:
            return
        if "error" in r:
            fail(g, t["id"], str(r["error"]), node, attempt)
            return
        counts["done"] += 1
        result.rendered += 1
        g.pending[t["band"]] = r
        held += 1
        while not g.failed and g.next_band in g.pending:
            band = g.pending.pop(g.next_band)
            held -= 1
            bt = g.tasks[g.next_band]
            g.render_ms += float(band["render_ms"])
            if str(band["node"]) not in g.nodes:
                g.nodes.append(str(band["node"]))
            g.attempt = max(g.attempt, int(band.get("attempt", 1)))
            path = out_dir / g.name
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                if band["png"]:
                    _write_atomically(path, band["data"])
                    sha = hashlib.sha256(band["data"]).hexdigest()
                    size = len(band["data"])
                    g.size = (int(band["frame"][0]), int(band["frame"][1]))
                    g.next_band = len(g.tasks)
                else:
                    if g.writer is None:
                        w, h = band["frame"]
                        g.size = (w, h)
                        g.writer = _parvo.BandWriter(path, w, h, band["channels"])
                    g.writer.write_band(band["data"], band["rows"])
                    g.next_band += 1
                    if g.next_band < len(g.tasks):
                        continue
                    g.writer.finish()
                    g.writer = None
                    sha, size = _parvo.sha256_file(path)
            except (OSError, ValueError, RuntimeError) as e:
                fail(g, bt["id"], str(e), node, attempt)
                return
            result.written += 1
            manifest.ok(
                id=g.name, output=g.name, tasks=[x["id"] for x in g.tasks], sha256=sha,
                size=size, width=g.size[0], height=g.size[1], render_ms=g.render_ms,
                node=",".join(g.nodes), attempt=g.attempt,
            )

    try:
        while next_task < len(order) or in_flight:
            if timeout is not None and time.monotonic() - t0 > timeout:
                raise TimeoutError(f"batch {jobs_path}: not finished after {timeout} s")
            while next_task < len(order) and queued + held < executor.capacity:
                call: List[Task] = []
                while next_task < len(order) and len(call) < chunk:
                    t = order[next_task]
                    next_task += 1
                    if not groups[t["output"]].failed:  # else lost anyway
                        call.append(t)
                if call:
                    in_flight[executor.submit([t["index"] for t in call])] = call
                    queued += len(call)
            counts["running"] = queued
            bar.show(counts["done"], counts["failed"], counts["running"])
            if not in_flight:
                continue
            for h in executor.wait(list(in_flight), timeout=0.5):
                call = in_flight.pop(h)
                queued -= len(call)
                for t, r in zip(call, executor.result(h, len(call))):
                    take(t, r)
                    counts["running"] = queued
                    if on_result is not None:
                        on_result({
                            **counts, "id": t["id"], "node": r.get("node"), "input": r.get("input"),
                        })
        bar.show(counts["done"], counts["failed"], 0, final=True)
    except BaseException:
        executor.cancel(list(in_flight))
        raise
    finally:
        for g in groups.values():
            if g.writer is not None:
                g.writer.close()
        del manifest
        executor.close()
    if isinstance(executor, _Local):
        result.loads = executor.cache.loads
    else:
        result.loads = sum(loads.values())
    result.seconds = time.monotonic() - t0
    return result


def main(argv: Optional[Sequence[str]] = None) -> int:
    """``python -m parvo.batch``: the exit code (0, 1 if anything failed, 2 for usage)."""
    p = argparse.ArgumentParser(
        prog="python -m parvo.batch",
        description="Render a jobs file (docs/batch.md) into a folder, here or on a Ray cluster.",
    )
    p.add_argument("jobs", metavar="JOBS.toml", help="the jobs file")
    p.add_argument("--out", required=True, metavar="DIR", help="the output folder (gets manifest.jsonl)")
    p.add_argument(
        "--ray", metavar="auto|local|ADDRESS", default=None,
        help="run on Ray: the running cluster (auto), a Ray instance of its own (local), or ADDRESS",
    )
    p.add_argument("--resume", action="store_true", help="skip outputs whose manifest line and sha256 match")
    p.add_argument("--threads", type=int, metavar="N", help="local: tasks at once [default: all cores]")
    p.add_argument("--max-retries", type=int, default=3, metavar="N", help="Ray: retries of a task whose worker died [3]")
    p.add_argument("--cpus-per-task", type=int, default=1, metavar="N", help="Ray: CPUs (threads) a task [1]")
    p.add_argument("--max-in-flight", type=int, metavar="N", help="tasks submitted at once [twice the CPUs]")
    p.add_argument("--chunk", type=int, default=1, metavar="N", help="consecutive tasks a call renders [1]")
    p.add_argument(
        "--max-bundle-bytes", type=int, default=MAX_BUNDLE_BYTES, metavar="N",
        help="Ray: ship the input files through the object store up to N bytes in all; over it, "
        "or 0, workers read them by path [2 GiB]",
    )
    a = p.parse_args(argv)
    try:
        r = run(
            a.jobs, a.out, ray=a.ray, resume=a.resume, threads=a.threads, max_retries=a.max_retries,
            cpus_per_task=a.cpus_per_task, max_in_flight=a.max_in_flight, chunk=a.chunk,
            max_bundle_bytes=a.max_bundle_bytes,
        )
    except RayMissing as e:
        print(f"parvo: {e}", file=sys.stderr)
        return 2
    except (OSError, ValueError, TimeoutError) as e:
        print(f"parvo: {e}", file=sys.stderr)
        return 1
    print(r.summary(), file=sys.stderr)
    if r.ok:
        return 0
    for task_id, msg in sorted(r.failed):
        print(f"parvo: failed: {task_id}: {msg}", file=sys.stderr)
    total = r.written + len(r.failed)
    print(f"parvo: {len(r.failed)} of {total} output(s) failed (see {r.manifest})", file=sys.stderr)
    return 1


if __name__ == "__main__":
    # Through the package's module, so that Ray pickles the task function by
    # reference (workers import parvo.batch and keep its module-level cache).
    from parvo import batch as _batch

    sys.exit(_batch.main())
