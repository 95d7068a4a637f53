#!/usr/bin/env python3
"""Generates bricks_512.png: a 512x512 RGB8 sRGB brick texture that tiles
(GL_REPEAT), deterministic (no random module: a fixed integer hash).

    python3 examples/images/make_bricks.py   # needs numpy and Pillow

Bricks 64x32 texels with every other row offset by half a brick, 4-texel
mortar joints, per-brick colour variation and a faint per-texel grain (on a
coarse 2x2 grid, to keep the PNG small).
"""
from pathlib import Path

import numpy as np
from PIL import Image

N = 512
BRICK_W, BRICK_H, MORTAR = 64, 32, 4


def hash_u32(*keys):
    """Integer hash of uint32 arrays (same on every machine)."""
    h = np.uint32(0x811C9DC5)
    for k in keys:
        h = (h ^ np.asarray(k, dtype=np.uint32)) * np.uint32(0x01000193)
        h ^= h >> np.uint32(13)
        h *= np.uint32(0x5BD1E995)
        h ^= h >> np.uint32(15)
    return h


def main():
    y, x = np.mgrid[0:N, 0:N].astype(np.uint32)
    row = y // BRICK_H
    xs = (x + (row % 2) * (BRICK_W // 2)) % N
    col = xs // BRICK_W
    mortar = ((y % BRICK_H) < MORTAR) | ((xs % BRICK_W) < MORTAR)

    with np.errstate(over="ignore"):
        h = hash_u32(row, col)
        grain = hash_u32(x // 2, y // 2, 7)
    u = (h & 0xFF) / 255.0
    v = ((h >> 8) & 0xFF) / 255.0
    g = ((grain & 0xFF) / 255.0 - 0.5) * 0.08

    brick = np.stack(
        [0.55 + 0.25 * u, 0.22 + 0.10 * v + 0.05 * u, 0.15 + 0.06 * v], axis=-1
    )
    brick *= (1.0 + g)[..., None]
    mortar_rgb = np.array([0.78, 0.76, 0.72]) * (1.0 + 0.5 * g)[..., None]
    rgb = np.where(mortar[..., None], mortar_rgb, brick)
    img = np.clip(np.floor(rgb * 255.0 + 0.5), 0, 255).astype(np.uint8)

    out = Path(__file__).with_name("bricks_512.png")
    Image.fromarray(img, "RGB").save(out, optimize=True)
    print(f"wrote {out} ({out.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
