"""Concurrent calls run concurrently; results do not depend on threads."""

import threading
import time

import numpy as np
import pytest

import parvo
from conftest import SCENES

SPHERES = SCENES / "bench" / "phong_spheres.toml"


def test_a_render_does_not_wait_for_another_with_the_same_threads():
    # Every call with the same `threads` once shared one kept pool: a small
    # render started while a large one ran waited for the large one to end.
    # Now each call has a pool of its own, so the small one ends first.
    scene = parvo.Scene.load(SPHERES)
    scene.resolve()
    started, big_done = threading.Event(), threading.Event()

    def big():
        started.set()
        parvo.render(scene, width=1280, height=960, spp=16, threads=1)
        big_done.set()

    t = threading.Thread(target=big)
    t.start()
    started.wait()
    time.sleep(0.05)
    small = parvo.render(scene, width=32, height=24, threads=1)
    small_first = not big_done.is_set()
    t.join()
    assert small.shape == (24, 32, 3)
    assert small_first, "the small render waited for the large one"


def test_two_threads_render_the_same_bytes_as_one():
    scene = parvo.Scene.load(SPHERES)
    alone = parvo.render(scene, width=96, height=64, threads=1)
    out = [None, None]

    def work(k):
        out[k] = parvo.render(scene, width=96, height=64, threads=1 + k)

    ts = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    for o in out:
        np.testing.assert_array_equal(o, alone)


@pytest.mark.parametrize("filter", ["nearest", "bilinear", "trilinear", "fpa", "ewa", "area"])
def test_sample_is_bit_identical_on_any_thread_count(filter):
    rng = np.random.default_rng(7)
    tex = parvo.Texture.from_array(rng.integers(0, 256, (64, 48, 4), dtype=np.uint8))
    n = 100_003  # several parallel chunks and a ragged end
    u, v = rng.random(n, np.float32) * 3, rng.random(n, np.float32) * 3
    d = rng.random((4, n), np.float32) * 0.05
    one = tex.sample(u, v, *d, filter=filter, threads=1)
    for threads in (2, 3, None):
        np.testing.assert_array_equal(tex.sample(u, v, *d, filter=filter, threads=threads), one)
    # Broadcast columns take the same path.
    np.testing.assert_array_equal(
        tex.sample(u, v, 0.01, 0.0, 0.0, 0.01, filter=filter, threads=2),
        tex.sample(u, v, 0.01, 0.0, 0.0, 0.01, filter=filter, threads=1),
    )
