#!/usr/bin/env python3
"""The plane_grazing ground truth of SCENES.md computed (almost) exactly,
with numpy and Pillow only (no parvo code).

pixel = (1 / pixel area) * integral over the pixel square of
texture_bilinear(u(x, y), v(x, y)) (GL_LINEAR, GL_REPEAT, texel centres at
((i + 0.5) / N, (j + 0.5) / N)), 0 where the ray misses the quad, in linear
space, encoded to 8-bit sRGB with floor(255 c + 0.5) as truth_numpy.py and
parvo do (the IEC 61966-2-1 curve evaluated in float64).

How. The camera has pitch only, so a film row at height py (sub-pixel) sees
a line of constant z on the plane, and along it x (so u) is linear in the
film x. With texel coordinates s = 1024 u - 0.5, t = 1024 v - 0.5
(z = (t + 0.5) / 512 - 100) and M(z) = sin 10° - z cos 10° (the ray
parameter of the hit; M is linear in z):

    x(px, z)  = (2 px / W - 1) * aspect * tan 30° * M(z)     (linear in z)
    py(z)     = H / 2 * (1 - w),  w = -(cos 10° + z sin 10°) / (tan 30° M(z))
    dpy / dt  = H / (2 tan 30° M(z)^2) / 512

1. At a fixed t, the mean over the pixel's x-extent [i, i + 1] is an exact
   1-D integral: the bilinear texture on texel row band [k, k + 1] is
   (1 - ft) R_k(s) + ft R_k+1(s), R_r the periodic piecewise-linear
   interpolation of texel row r, whose integral F_r(s) comes in closed form
   from per-row prefix sums of the trapezoids (exact, piecewise quadratic);
   the pixel's mean is [G(s(i + 1)) - G(s(i))] / (s(i + 1) - s(i)) with
   G = (1 - ft) F_k + ft F_k+1, clipped to the plane's extent in s.
2. The remaining integral over py becomes one over t (weight dpy/dt, in
   closed form), cut at every texel row boundary (integer t; --sub S cuts
   each cell into S more) and clipped to the pixel's t-range
   [t(py = j), t(py = j + 1)]. Inside a cell, G is linear in ft, and the
   limits s(i), s(i + 1) are linear in t (they move by at most ~1 texel
   per cell, at the image border), so the integrand is a cubic in t times
   the smooth weight (dpy/dt) / ds ~ M^-3 (which changes by < 0.5 % per
   cell) -- except where a limit crosses a texel centre (integer s), where
   F'' jumps. So each pixel edge's integral is also cut at those
   crossings, and each piece gets --nodes K Gauss-Legendre points (3: exact
   for the cubic, and to ~1e-9 for the weight). A pixel is the difference
   of its two edges' integrals. Rows are vectorised over their W + 1
   pixel edges (they share the y -> t mapping), in chunks of a few MB.

The whole image is computed this way: rows above the plane's far edge
(z = -100, row 384.71 at 1080) are black, the rows it crosses are clipped
to it in t and to x = +-100 in s (the clip's kink is not a cut, so those
pixels, outside the SCENES.md mask, are only good to ~1e-8: they are not
scored).

Accuracy (bench/README.md, docs/quality.md): at 1920x1080 the default
(--nodes 3) and its refinements (--nodes 6; --nodes 3 --sub 2) give the
same 8-bit code for every pixel of the mask (linear values within 1e-9).
Validated against dense stratified estimates (truth_numpy.py, and grids of
up to 1024 x 16384 samples per pixel) in bench/test_truth_exact.py.

    python3 bench/truth_exact.py -o truth.png [--width 1920 --height 1080 --nodes K --sub S --rows A..B]
"""
import argparse
import math
import sys
import time

import numpy as np

TEX = 1024
CHECK = 8
DEFAULT_NODES = 3
PITCH_DEG = 10.0
FOV_Y_DEG = 60.0
HALF = 100.0          # the quad is x, z in [-HALF, HALF]
REPEAT = 100.0        # the texture repeats 100 times over the quad: u = (x + 100) / 2
# Memory: a chunk holds CHUNK_ELEMS (cell, pixel edge) pairs, a few times
# that many Gauss points; its float64 temporaries take a few tens of MB (a
# size that stays in cache runs faster than larger chunks).
CHUNK_ELEMS = 1 << 15


def srgb_encode(c):
    """Linear [0, 1] -> 8-bit sRGB code, floor(255 srgb(c) + 0.5) in float64."""
    c = np.clip(c, 0.0, 1.0)
    s = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)
    return np.clip(np.floor(255.0 * s + 0.5), 0, 255).astype(np.uint8)


def checker_texels():
    """The SCENES.md texture as linear values: texel (column i, row j) is 1
    if (i // 8 + j // 8) is even, else 0; indexed [row j, column i]."""
    i = np.arange(TEX)
    return (((i[None, :] // CHECK) + (i[:, None] // CHECK)) % 2 == 0).astype(np.float64)


class BandIntegrals:
    """Exact integrals along s of the GL_LINEAR texture (texel centre i at
    s = i, GL_REPEAT) on the texel band k <= t <= k + 1, t = k + ft:

      G_k(s, ft) = (1 - ft) F_k(s) + ft F_k+1(s),

    F_r(s) the integral from 0 to s of the piecewise-linear interpolation
    of texel row r (rows mod N). On [n, n + 1] (n = q N + m, 0 <= m < N,
    f = s - n):

      F_r(s) = q P[r, N] + P[r, m] + T[r, m] f + (T[r, m + 1] - T[r, m]) f^2 / 2

    with P[r, m] the sum of the first m trapezoids (T[r, l] + T[r, l + 1]) / 2
    (per-row prefix sums). The coefficients of F_k and of F_k+1 - F_k are
    kept side by side, so one gather serves both rows."""

    def __init__(self, texels):
        t = np.asarray(texels, np.float64)
        self.rows, self.n = t.shape
        nxt = np.roll(t, -1, axis=1)
        p = np.zeros((self.rows, self.n + 1))
        p[:, 1:] = np.cumsum(0.5 * (t + nxt), axis=1)
        f = np.stack([p[:, :self.n], t, 0.5 * (nxt - t)], axis=-1)      # rows x N x 3
        self.coef = np.concatenate([f, np.roll(f, -1, axis=0) - f], axis=-1).reshape(-1, 6)
        self.period = p[:, self.n]
        self.dperiod = np.roll(self.period, -1) - self.period

    def __call__(self, k, ft, s):
        """G_k(s, ft); k (integers), ft and s broadcast together."""
        n = np.floor(s)
        f = s - n
        q, m = np.divmod(n.astype(np.int64), self.n)
        band = np.mod(k, self.rows)
        c = self.coef[band * self.n + m]
        return (q * (self.period[band] + ft * self.dperiod[band]) + (c[..., 0] + ft * c[..., 3])
                + f * ((c[..., 1] + ft * c[..., 4]) + f * (c[..., 2] + ft * c[..., 5])))


class Camera:
    """The plane_grazing camera: eye (0, 1, 0), pitch -10°, fov_y 60°."""

    def __init__(self, width, height):
        self.w, self.h = width, height
        self.sin = math.sin(math.radians(PITCH_DEG))
        self.cos = math.cos(math.radians(PITCH_DEG))
        self.tan = math.tan(math.radians(FOV_Y_DEG / 2))
        self.aspect = width / height
        self.py_far = self.py_of_z(-HALF)

    def m_of_z(self, z):
        return self.sin - z * self.cos

    def py_of_z(self, z):
        w = -(self.cos + z * self.sin) / (self.tan * self.m_of_z(z))
        return 0.5 * self.h * (1.0 - w)

    def z_of_py(self, py):
        w = 1.0 - 2.0 * py / self.h
        return -(self.cos + w * self.tan * self.sin) / (self.sin - w * self.tan * self.cos)

    def dpy_dz(self, z):
        return 0.5 * self.h / (self.tan * self.m_of_z(z) ** 2)


def t_of_z(z, rows=TEX):
    """Texel coordinate t = rows * v - 0.5 of world z, v = (z + 100) / 2."""
    return (z + HALF) * (rows * REPEAT / (2 * HALF)) - 0.5


def z_of_t(t, rows=TEX):
    return (t + 0.5) / (rows * REPEAT / (2 * HALF)) - HALF


def row_cells(cam, j, sub=1, rows=TEX):
    """The texel cells in t of pixel row j: (k, a, b), the cell [k, k + 1]
    clipped to the row's t-range [a, b]; each cut into `sub` equal parts
    (same k). None if the row misses the plane."""
    py0, py1 = max(float(j), cam.py_far), float(j + 1)
    if py1 <= py0:
        return None
    t0, t1 = t_of_z(cam.z_of_py(py0), rows), t_of_z(cam.z_of_py(py1), rows)
    ks = np.arange(math.floor(t0), math.ceil(t1))
    a = np.maximum(ks, t0)
    b = np.minimum(ks + 1, t1)
    keep = b > a
    ks, a, b = ks[keep], a[keep], b[keep]
    if sub > 1:
        frac = np.arange(sub + 1) / sub
        edges = a[:, None] + (b - a)[:, None] * frac[None, :]
        a, b = edges[:, :-1].ravel(), edges[:, 1:].ravel()
        ks = np.repeat(ks, sub)
    return ks, a, b


def render_row(cam, G, j, nodes, sub=1):
    """Linear values of pixel row j (length W).

    pixel i = E[i + 1] - E[i], E[e] = the integral over the row's t-range
    of G(s_e(t), ft) (dpy/dt) / ds(t), where s_e(t) is pixel edge e's s
    (linear in t), ds(t) the pixel's width in s and G the antiderivative
    along s of the bilinear texture on the cell's texel band. Per cell and
    edge, the t-range is cut where s_e(t) crosses an integer (a texel
    centre, where G'' may jump), so on each piece the integrand is a cubic
    in t times the smooth weight (dpy/dt) / ds ~ M^-3 (which varies by a
    few 1e-3 per cell at most): Gauss-Legendre with `nodes` points per
    piece is exact for the cubic, and nearly so for the weight."""
    cells = row_cells(cam, j, sub, G.rows)
    if cells is None:
        return np.zeros(cam.w)
    k_all, a_all, b_all = cells
    n_edges = cam.w + 1
    ndc_x = 2.0 * np.arange(n_edges) / cam.w - 1.0           # pixel edges
    s_per_x = G.n * REPEAT / (2 * HALF)                      # 512 texels per world unit
    t_per_z = G.rows * REPEAT / (2 * HALF)
    s_lo, s_hi = -0.5, G.n * REPEAT - 0.5                    # x = -100, +100
    xs = cam.aspect * cam.tan                                # x = ndc_x * xs * M
    # (dpy/dt) / ds = wconst / M^3: dpy/dz = H / (2 tan M^2), dz/dt = 1 / 512,
    # ds = 512 * xs * M * 2 / W.
    wconst = cam.h * cam.w / (4.0 * cam.tan * xs * s_per_x * t_per_z)
    xq, wq = np.polynomial.legendre.leggauss(nodes)
    xq01, wq01 = 0.5 * (xq + 1.0), 0.5 * wq                  # on [0, 1]

    def m_of_t(t):
        return cam.m_of_z(z_of_t(t, G.rows))

    E = np.zeros(n_edges)
    chunk = max(1, CHUNK_ELEMS // n_edges)
    for c0 in range(0, len(k_all), chunk):
        k, a, b = k_all[c0:c0 + chunk, None], a_all[c0:c0 + chunk, None], b_all[c0:c0 + chunk, None]
        sa = s_per_x * (ndc_x * xs * m_of_t(a) + HALF) - 0.5  # cells x edges
        sb = s_per_x * (ndc_x * xs * m_of_t(b) + HALF) - 0.5
        lo, hi = np.minimum(sa, sb), np.maximum(sa, sb)
        n0 = np.floor(lo) + 1.0                              # first integer above lo
        cnt = np.maximum(np.ceil(hi) - n0, 0.0)              # integers strictly inside (lo, hi)
        ncross = int(cnt.max())
        # Piece boundaries in lambda (t = a + (b - a) lambda), sorted.
        zero, one = np.zeros(sa.shape + (1,)), np.ones(sa.shape + (1,))
        if ncross:
            jj = np.arange(ncross)
            with np.errstate(divide="ignore", invalid="ignore"):
                lam = (n0[..., None] + jj - sa[..., None]) / (sb - sa)[..., None]
            lam = np.where(jj < cnt[..., None], np.clip(lam, 0.0, 1.0), 1.0)
            lam.sort(axis=-1)
            bounds = np.concatenate([zero, lam, one], axis=-1)
        else:
            bounds = np.concatenate([zero, one], axis=-1)
        l0, l1 = bounds[..., :-1], bounds[..., 1:]
        ci, ei, pi = np.nonzero(l1 > l0)                     # the pieces of nonzero length
        l0, dl = l0[ci, ei, pi], (l1 - l0)[ci, ei, pi]
        ak, bk, kk = a[ci, 0], b[ci, 0], k[ci, 0]
        lam = l0[:, None] + dl[:, None] * xq01               # pieces x nodes
        t = ak[:, None] + (bk - ak)[:, None] * lam
        s = np.clip(sa[ci, ei][:, None] + (sb - sa)[ci, ei][:, None] * lam, s_lo, s_hi)
        w = ((bk - ak) * dl * wconst)[:, None] * wq01 / m_of_t(t) ** 3
        g = G(kk[:, None], t - kk[:, None], s)
        E += np.bincount(np.repeat(ei, nodes), weights=(w * g).ravel(), minlength=n_edges)
    return np.diff(E)


def render(width, height, nodes=DEFAULT_NODES, rows=None, sub=1, texels=None, progress=False):
    """Linear image (height x width, float64); rows = (start, end exclusive)
    or None for all; other rows are 0. texels: the texture's linear values
    [row, column] (default: the SCENES.md checker), on the same plane with
    the same 100 repeats (t = rows v - 0.5, s = columns u - 0.5): the tests
    use small ones."""
    cam = Camera(width, height)
    G = BandIntegrals(checker_texels() if texels is None else texels)
    out = np.zeros((height, width))
    y0, y1 = rows if rows else (0, height)
    t_start = time.perf_counter()
    for j in range(y0, y1):
        out[j] = render_row(cam, G, j, nodes, sub)
        if progress and (j % 50 == 0 or j == y1 - 1):
            print(f"[truth_exact] row {j} ({time.perf_counter() - t_start:.0f} s)", file=sys.stderr, flush=True)
    return out


def parse_rows(text):
    s, e = text.split("..")
    return int(s), int(e) + 1


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--width", type=int, default=1920)
    ap.add_argument("--height", type=int, default=1080)
    ap.add_argument("--nodes", type=int, default=DEFAULT_NODES,
                    help="Gauss-Legendre points per piece of a texel cell in t (default "
                         f"{DEFAULT_NODES})")
    ap.add_argument("--sub", type=int, default=1,
                    help="cut every texel cell in t into this many equal parts (a refinement check; default 1)")
    ap.add_argument("--rows", help="START..END (inclusive) to compute; other rows are left black")
    ap.add_argument("--linear-out", help="also save the linear float64 image (.npy)")
    ap.add_argument("-q", "--quiet", action="store_true")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    from PIL import Image
    t0 = time.perf_counter()
    lin = render(a.width, a.height, a.nodes, parse_rows(a.rows) if a.rows else None, a.sub,
                 progress=not a.quiet)
    if a.linear_out:
        np.save(a.linear_out, lin)
    img = srgb_encode(lin)
    Image.fromarray(np.repeat(img[:, :, None], 3, axis=2), "RGB").save(a.output)
    if not a.quiet:
        print(f"[truth_exact] {a.width}x{a.height}, {a.nodes} nodes per piece, sub {a.sub}: "
              f"{time.perf_counter() - t0:.1f} s -> {a.output}", file=sys.stderr)


if __name__ == "__main__":
    main()
