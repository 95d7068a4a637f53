#!/usr/bin/env python3
"""Regenerates the benchmark textures beside this script, exactly as
../../../shared/peers/common.py (checker_texture, sphere_texture) defines them:

    python3 scenes/bench/make_textures.py

plane_grazing_checker_1024.png: 1024x1024 RGB8, texel (i, j) white when
(i//8 + j//8) is even, else black.
phong_spheres_texture_512.png: 512x512 RGB8, (230,200,120) / (60,110,200)
checks of 64 texels, white where i % 128 < 4 or j % 128 < 4.
Row j = 0 is the first row in the file (v = 0).
"""
import os

import numpy as np
from PIL import Image

HERE = os.path.dirname(os.path.abspath(__file__))


def checker_texture(size=1024, check=8):
    i = np.arange(size)
    white = (((i // check)[None, :] + (i // check)[:, None]) % 2) == 0
    v = np.where(white, 255, 0).astype(np.uint8)
    return np.repeat(v[:, :, None], 3, axis=2)


def sphere_texture(size=512):
    i = np.arange(size)
    even = (((i // 64)[None, :] + (i // 64)[:, None]) % 2) == 0
    a = np.array([230, 200, 120], np.uint8)
    b = np.array([60, 110, 200], np.uint8)
    img = np.where(even[:, :, None], a[None, None, :], b[None, None, :]).astype(np.uint8)
    line = (i % 128) < 4
    img[line[None, :] | line[:, None]] = 255
    return np.ascontiguousarray(img)


def main():
    Image.fromarray(checker_texture(), "RGB").save(
        os.path.join(HERE, "plane_grazing_checker_1024.png"), optimize=True)
    Image.fromarray(sphere_texture(), "RGB").save(
        os.path.join(HERE, "phong_spheres_texture_512.png"), optimize=True)


if __name__ == "__main__":
    main()
