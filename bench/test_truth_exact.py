#!/usr/bin/env python3
"""Tests of bench/truth_exact.py (numpy only; a few seconds):

    python3 -m pytest bench -q
"""
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

try:
    import numpy as np
    import truth_exact
    import truth_numpy
except ImportError:  # numpy is optional for run.py itself
    truth_exact = None

W, H = 96, 54   # the plane's far edge at row 19.2; rows 20.. lie fully on it


def brute_force(i, j, nx, ny, width=W, height=H):
    """Pixel (i, j) on an nx x ny grid of stratum centres, through
    truth_numpy's camera and bilinear lookup (independent of truth_exact)."""
    eye, f, rx, uy = truth_numpy.camera(width, height)
    px = i + (np.arange(nx) + 0.5) / nx
    py = j + (np.arange(ny) + 0.5) / ny
    ndc_x = 2.0 * px[None, :] / width - 1.0
    ndc_y = 1.0 - 2.0 * py[:, None] / height
    d = [f[a] + ndc_x * rx[a] + ndc_y * uy[a] for a in range(3)]
    tt = -eye[1] / d[1]
    x, z = eye[0] + tt * d[0], eye[2] + tt * d[2]
    return float(truth_numpy.bilinear((x + 100.0) / 2.0, (z + 100.0) / 2.0).mean())


@unittest.skipIf(truth_exact is None, "numpy not installed")
class ExactTruth(unittest.TestCase):
    def test_encoding_matches_truth_numpy(self):
        c = np.concatenate([np.linspace(0.0, 1.0, 100_001), [-0.1, 1.2, 0.0031308]])
        np.testing.assert_array_equal(truth_exact.srgb_encode(c), truth_numpy.srgb_encode(c))

    def test_band_integrals_are_exact_for_a_row(self):
        # G_k(s, 0) is the integral of texel row k's interpolation: texels 0..7
        # of row 0 are white, 8..15 black, and the ramp 7 -> 8 is half white.
        G = truth_exact.BandIntegrals(truth_exact.checker_texels())
        self.assertAlmostEqual(float(G(0, 0.0, 7.0)), 7.0)
        self.assertAlmostEqual(float(G(0, 0.0, 8.0)), 7.5)
        self.assertAlmostEqual(float(G(0, 0.0, 7.5)) - float(G(0, 0.0, 7.0)), 0.5 - 0.125)
        # One period (1024 texels) of a checker row is half white; GL_REPEAT.
        self.assertAlmostEqual(float(G(3, 0.0, 1024.0 + 7.0)), 512.0 + 7.0)
        self.assertAlmostEqual(float(G(1024 + 3, 0.0, -1024.0 + 7.0)), -512.0 + 7.0)
        # Row 8 is the other phase: ft = 1 on band 7 is row 8 (black at s = 0..7).
        self.assertAlmostEqual(float(G(7, 1.0, 7.0)), 0.0)
        self.assertAlmostEqual(float(G(7, 0.5, 7.0)), 3.5)

    def test_constant_texture_gives_the_covered_fraction(self):
        # A constant 64 x 4 texture (the same plane and repeats: 6,400 cells in
        # t, each 1/32 of a world unit, so cheap) integrates to the part of
        # each pixel on the plane.
        img = truth_exact.render(W, H, texels=np.ones((64, 4)))
        cam = truth_exact.Camera(W, H)
        far = math.floor(cam.py_far)
        self.assertEqual(float(np.abs(img[:far]).max()), 0.0)          # sky and beyond the far edge
        # The row the far edge crosses (the plane is wider than the image
        # there, but for its corners): the part of the pixel below the edge.
        np.testing.assert_allclose(img[far, W // 4: 3 * W // 4], far + 1 - cam.py_far, rtol=0, atol=1e-12)
        np.testing.assert_allclose(img[far + 1:], 1.0, rtol=0, atol=1e-8)

    def test_any_texture_along_u(self):
        # Texel column i = i / 3 of a 64 x 4 texture (constant along v): the
        # interpolation along s ramps 0 .. 1 over texels 0..3, then back to 0
        # (GL_REPEAT); against a dense grid of samples of that function.
        tex = np.tile(np.arange(4.0) / 3.0, (64, 1))
        cam = truth_exact.Camera(W, H)
        for j in (30, H - 1):
            img = truth_exact.render(W, H, rows=(j, j + 1), texels=tex)[j]
            for i in (5, 48, 81):
                px = i + (np.arange(512) + 0.5) / 512
                py = j + (np.arange(2048) + 0.5) / 2048
                m = cam.m_of_z(cam.z_of_py(py))[:, None]
                x = (2.0 * px[None, :] / W - 1.0) * cam.aspect * cam.tan * m
                s = np.mod(4 * (x + 100.0) / 2.0 - 0.5, 4.0)
                expected = float(np.interp(s, [0, 1, 2, 3, 4], [0, 1 / 3, 2 / 3, 1, 0]).mean())
                self.assertAlmostEqual(img[i], expected, delta=2e-6, msg=f"pixel ({i}, {j})")

    def test_refinement_changes_nothing(self):
        for j in (23, 30, 53):   # far, mid and near (row 20 alone holds a third of the cells)
            a = truth_exact.render(W, H, truth_exact.DEFAULT_NODES, rows=(j, j + 1))[j]
            b = truth_exact.render(W, H, 2 * truth_exact.DEFAULT_NODES, rows=(j, j + 1), sub=2)[j]
            self.assertLess(float(np.abs(a - b).max()), 1e-9, msg=f"row {j}")
            np.testing.assert_array_equal(truth_exact.srgb_encode(a), truth_exact.srgb_encode(b))

    def test_against_a_dense_stratified_estimate(self):
        # A far, a mid and a near row; at this size a far pixel spans ~1000
        # checks along v, so the stratified estimate converges slowly there.
        for j, (nx, ny), tol in ((21, (64, 4096), 2e-3), (30, (64, 1024), 3e-4), (50, (64, 256), 5e-5)):
            exact = truth_exact.render(W, H, rows=(j, j + 1))[j]
            for i in (0, 31, 70, W - 1):
                self.assertAlmostEqual(exact[i], brute_force(i, j, nx, ny), delta=tol, msg=f"pixel ({i}, {j})")

    def test_against_truth_numpy_on_rows(self):
        rows = (50, 54)
        exact = truth_exact.render(W, H, rows=rows)[rows[0]:rows[1]]
        est = truth_numpy.render(W, H, 96 * 96, rows=rows)[rows[0]:rows[1]]
        err = exact - est
        self.assertLess(float(np.abs(err).max()), 1e-3)
        self.assertLess(float(np.sqrt(np.mean(err ** 2))), 2e-4)


if __name__ == "__main__":
    unittest.main()
