"""Baking procedural textures into arrays."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from . import _parvo
from ._common import _count


def procedural(kind: str, size: int = 512, *, srgb8: bool = False, **params: Any) -> np.ndarray:
    """Bakes a procedural texture over uv [0, 1]² into a ``size`` x ``size``
    image, as ``parvo texture KIND --size N`` does: each texel evaluated at
    its centre over its own footprint. ``params`` are the kind's fields
    (see docs/procedural.md), e.g. ``procedural("noise", 256, octaves=6,
    seed=3, tileable=True)``. Returns (N, N, 3): float32 linear, or uint8
    sRGB (the CLI's bytes) with ``srgb8=True``. Solid kinds are baked as
    their z = 0 slice, with a warning."""
    n = _count("procedural: size", size)
    array, solid = _parvo.procedural(kind, n, params, srgb8)
    if solid:
        warnings.warn(f"`{kind}` is a solid texture: baking its z = 0 slice", stacklevel=2)
    return array
