"""Every Python snippet of README.md and docs/python.md runs as written.

The blocks of one document run in order in one namespace, from a scratch
folder that holds what the text assumes the reader has: the repository's
`scenes/` and `examples/` (links), `bricks.png`, `model.glb`, and the
inputs the snippets name without making (below)."""

import os
import re
import shutil

import numpy as np
import pytest

import parvo
from conftest import REPO, write_box_glb

DOCS = ["README.md", "docs/python.md"]


def python_blocks(path):
    text = (REPO / path).read_text(encoding="utf-8")
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def reader_inputs():
    """The names the snippets use as the reader's own data."""
    rng = np.random.default_rng(0)
    n = 1000
    u, v = rng.random(n, np.float32), rng.random(n, np.float32)
    d = rng.random((4, n), np.float32) * 0.01
    return {
        "scene": parvo.Scene.load(REPO / "scenes" / "showcase.toml"),
        "rgb_uint8": rng.integers(0, 256, (32, 32, 3), dtype=np.uint8),
        "a": rng.integers(0, 256, (16, 16, 4), dtype=np.uint8),
        "positions": np.array([[-1, 0, 0], [1, 0, 0], [0, 1.5, 0]], float),
        "indices": np.array([[0, 1, 2]]),
        "uvs": np.array([[0, 0], [1, 0], [0.5, 1]], float),
        "u": u, "v": v, "dudx": d[0], "dvdx": d[1], "dudy": d[2], "dvdy": d[3],
    }


@pytest.mark.parametrize("doc", DOCS)
def test_snippets_run_as_written(doc, tmp_path, monkeypatch):
    blocks = python_blocks(doc)
    assert blocks, f"{doc}: no python blocks found"
    for name in ("scenes", "examples"):
        os.symlink(REPO / name, tmp_path / name)
    shutil.copy(REPO / "examples" / "images" / "bricks_512.png", tmp_path / "bricks.png")
    write_box_glb(tmp_path / "model.glb")
    monkeypatch.chdir(tmp_path)
    ns = reader_inputs()
    try:
        import PIL  # noqa: F401

        have_pil = True
    except ImportError:
        have_pil = False
    for k, block in enumerate(blocks):
        if "to_pil" in block and not have_pil:
            continue  # Pillow is optional; CI installs it, so there the block runs
        try:
            exec(compile(block, f"{doc} block {k + 1}", "exec"), ns)
        except Exception as e:  # pragma: no cover - the failure message
            pytest.fail(f"{doc}, python block {k + 1} fails: {type(e).__name__}: {e}\n{block}")


def test_shapes_in_the_docs_are_right():
    # `img = parvo.render("scenes/showcase.toml"...)   # (H, W, 3)` comments.
    pattern = re.compile(r"parvo\.render\((\"scenes/showcase\.toml\"[^)]*)\)\s*#\s*\((\d+), (\d+), 3\)")
    found = 0
    for doc in DOCS:
        for call, h, w in pattern.findall((REPO / doc).read_text(encoding="utf-8")):
            kwargs = dict(re.findall(r"(\w+)=(\d+)", call))
            s = parvo.Scene.load(REPO / "scenes" / "showcase.toml").resolve()
            want = (int(kwargs.get("height", s.height)), int(kwargs.get("width", s.width)))
            assert want == (int(h), int(w)), f"{doc}: {call} is {want}, the text says ({h}, {w})"
            found += 1
    assert found >= 2
