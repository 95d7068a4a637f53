"""Ctrl-C: a render stops within milliseconds with KeyboardInterrupt, also
the first render of a process (no PanicException)."""

import subprocess
import sys
import textwrap

from conftest import REPO

# Sends SIGINT to itself `delay` seconds into a render and prints how long the
# KeyboardInterrupt took to arrive, or how long the render took if it was not
# interrupted.
PROBE = textwrap.dedent(
    """
    import os, signal, sys, threading, time
    import parvo
    # Python's own handler even where SIGINT came ignored from the parent
    # (a shell's background job: `cmd &` without job control).
    signal.signal(signal.SIGINT, signal.default_int_handler)
    scene = parvo.Scene.load("scenes/showcase.toml")
    width, height, spp, delay = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
    sent = []
    def fire():
        time.sleep(delay)
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)
    if delay >= 0:
        threading.Thread(target=fire, daemon=True).start()
    t0 = time.perf_counter()
    try:
        parvo.render(scene, width=width, height=height, spp=spp)
        print("finished", time.perf_counter() - t0)
    except KeyboardInterrupt:
        print("interrupted", time.perf_counter() - sent[0])
    """
)


def probe(width, height, spp, delay):
    out = subprocess.run(
        [sys.executable, "-c", PROBE, str(width), str(height), str(spp), str(delay)],
        capture_output=True, text=True, cwd=REPO, timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert "PanicException" not in out.stderr, out.stderr
    what, seconds = out.stdout.split()
    return what, float(seconds)


def test_ctrl_c_during_the_first_render_raises_keyboard_interrupt():
    # At once, while the first render of the process starts (NumPy's C API
    # was once loaded lazily by the first result array: a pending signal
    # made that fail with a panic).
    what, _ = probe(1920, 1080, 16, 0.0)
    assert what == "interrupted"


def test_ctrl_c_stops_a_render_long_before_its_end():
    what, full = probe(1280, 720, 16, -1)
    assert what == "finished"
    what, latency = probe(1280, 720, 16, 0.05)
    print(f"render {full * 1000:.0f} ms, Ctrl-C latency {latency * 1000:.1f} ms")
    assert what == "interrupted"
    # Relative, not a wall-clock limit: the interrupt arrives well before
    # the render would have ended (it used to arrive only at the end).
    assert latency < full / 2, (latency, full)
