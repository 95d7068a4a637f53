"""Shared paths and helpers of the parvo Python tests."""

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

#: The repository root (python/tests/ is two levels below it).
REPO = Path(__file__).resolve().parents[2]
SCENES = REPO / "scenes"
#: The team's test assets, beside the repository (never copied into it).
ASSETS = REPO.parent / "shared" / "assets"


def srgb_encode(c):
    """IEC 61966-2-1 sRGB encoding of linear values in [0, 1] (float64, independent of parvo)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055)


def srgb_decode(s):
    """IEC 61966-2-1 sRGB decoding of encoded values in [0, 1]."""
    s = np.asarray(s, dtype=np.float64)
    return np.where(s <= 0.04045, s / 12.92, ((s + 0.055) / 1.055) ** 2.4)


def srgb8(c):
    """Linear values to sRGB 8-bit codes, round to nearest."""
    return np.floor(255.0 * srgb_encode(c) + 0.5).astype(np.uint8)


@pytest.fixture
def cli():
    """The `parvo` binary built by `cargo test`/`cargo build` (or $PARVO_CLI)."""
    for p in (
        os.environ.get("PARVO_CLI"),
        REPO / "target" / "debug" / "parvo",
        REPO / "target" / "release" / "parvo",
        shutil.which("parvo"),
    ):
        if p and Path(p).is_file() and os.access(p, os.X_OK):
            return str(p)
    pytest.skip("the parvo CLI is not built (cargo build -p parvo-cli)")
