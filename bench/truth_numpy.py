#!/usr/bin/env python3
"""An independent numpy estimate of the plane_grazing ground truth of
SCENES.md, to check parvo's own (`parvo render ... --filter bilinear --spp N`).

pixel = (1 / pixel area) * integral of texture_bilinear(u, v) over the pixel
square (0 where the ray misses the quad), in linear space, estimated on an
n x n grid of sample positions per pixel (the centres of n x n strata,
deterministic), encoded to 8-bit sRGB with floor(255 c + 0.5).

    python3 bench/truth_numpy.py -o truth.png [--width 1920 --height 1080 --spp 256]
"""
import argparse
import math

import numpy as np
from PIL import Image

TEX = 1024
CHECK = 8


def srgb_encode(c):
    c = np.clip(c, 0.0, 1.0)
    s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return np.clip(np.floor(255.0 * s + 0.5), 0, 255).astype(np.uint8)


def texel(i, j):
    """Checker texel (column i, row j), GL_REPEAT: 1 (white) or 0 (black), linear."""
    i = np.mod(i, TEX)
    j = np.mod(j, TEX)
    return (((i // CHECK) + (j // CHECK)) % 2 == 0).astype(np.float64)


def bilinear(u, v):
    """GL_LINEAR with texel centres at ((i + 0.5) / N, (j + 0.5) / N), GL_REPEAT."""
    s = u * TEX - 0.5
    t = v * TEX - 0.5
    i0 = np.floor(s)
    j0 = np.floor(t)
    fs = s - i0
    ft = t - j0
    i0 = i0.astype(np.int64)
    j0 = j0.astype(np.int64)
    a = texel(i0, j0) * (1 - fs) + texel(i0 + 1, j0) * fs
    b = texel(i0, j0 + 1) * (1 - fs) + texel(i0 + 1, j0 + 1) * fs
    return a * (1 - ft) + b * ft


def camera(width, height):
    """eye, and the ray direction as a function of NDC (x, y): the inverse of
    gluPerspective(60, W/H) * gluLookAt(eye, eye + forward, +y)."""
    pitch = math.radians(-10.0)
    eye = np.array([0.0, 1.0, 0.0])
    f = np.array([0.0, math.sin(pitch), -math.cos(pitch)])
    r = np.cross(f, [0.0, 1.0, 0.0])
    r /= np.linalg.norm(r)
    u = np.cross(r, f)
    t = math.tan(math.radians(30.0))
    aspect = width / height
    return eye, f, r * t * aspect, u * t


def render(width, height, spp, rows=None):
    n = int(round(math.sqrt(spp)))
    if n * n != spp:
        raise SystemExit(f"--spp {spp}: must be a square (n x n strata)")
    eye, f, rx, uy = camera(width, height)
    offs = (np.arange(n) + 0.5) / n
    y0, y1 = rows if rows else (0, height)
    out = np.zeros((height, width), np.float64)
    xs = np.arange(width, dtype=np.float64)
    for y in range(y0, y1):
        # samples: width x n x n
        px = xs[:, None, None] + offs[None, None, :]
        py = y + offs[None, :, None]
        ndc_x = 2.0 * px / width - 1.0
        ndc_y = 1.0 - 2.0 * py / height
        dx = f[0] + ndc_x * rx[0] + ndc_y * uy[0]
        dy = f[1] + ndc_x * rx[1] + ndc_y * uy[1]
        dz = f[2] + ndc_x * rx[2] + ndc_y * uy[2]
        dx, dy, dz = np.broadcast_arrays(dx, dy, dz)
        hit = dy < 0
        with np.errstate(divide="ignore", invalid="ignore"):
            tt = np.where(hit, -eye[1] / dy, 0.0)
        x = eye[0] + tt * dx
        z = eye[2] + tt * dz
        inside = hit & (np.abs(x) <= 100.0) & (np.abs(z) <= 100.0)
        val = np.where(inside, bilinear((x + 100.0) / 2.0, (z + 100.0) / 2.0), 0.0)
        out[y] = val.reshape(width, -1).mean(axis=1)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--spp", type=int, default=256, help="samples per pixel, a square")
    ap.add_argument("--rows", help="START..END (inclusive) to render; other rows are left black")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    rows = None
    if a.rows:
        s, e = a.rows.split("..")
        rows = (int(s), int(e) + 1)
    lin = render(a.width, a.height, a.spp, rows)
    img = srgb_encode(lin)
    Image.fromarray(np.repeat(img[:, :, None], 3, axis=2), "RGB").save(a.output)


if __name__ == "__main__":
    main()
