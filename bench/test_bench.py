#!/usr/bin/env python3
"""Tests of the bench harness's own logic (no renderer, no GL needed):

    python3 -m unittest discover -s bench -p 'test_*.py'
"""
import math
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run  # noqa: E402

try:
    import numpy as np  # noqa: F401
    import truth_numpy  # noqa: E402
except ImportError:  # numpy is optional for run.py itself
    truth_numpy = None


class StatsParsing(unittest.TestCase):
    def test_render_stats_line(self):
        obj, ms = run.parse_stats('noise\n{"render_ms": 12.5, "setup_ms": 1}\n')
        self.assertEqual(ms, 12.5)
        self.assertEqual(obj["setup_ms"], 1)

    def test_lists_and_several_lines_give_the_median(self):
        self.assertEqual(run.parse_stats('{"render_ms": [3, 1, 2]}')[1], 2.0)
        self.assertEqual(run.parse_stats('{"render_ms": 1}\n{"render_ms": 5}\n{"render_ms": 3}')[1], 3.0)
        self.assertEqual(run.parse_stats('{"render_ms": 9, "render_ms_median": 4}')[1], 4.0)

    def test_no_stats(self):
        self.assertEqual(run.parse_stats("nothing {here}\n{not json}"), (None, None))


class Formatting(unittest.TestCase):
    def test_headline_prefers_the_error_line(self):
        text = "error: unexpected argument '--spp'\n\nUsage: parvo\n\nFor more information, try '--help'.\n"
        self.assertEqual(run.headline(text), "error: unexpected argument '--spp'")
        self.assertEqual(run.headline("a\nb\n"), "b")
        self.assertEqual(run.headline(""), "?")

    def test_infinity_is_a_string_in_json(self):
        self.assertEqual(run.jsonable({"a": [math.inf, 1.5]}), {"a": ["inf", 1.5]})
        self.assertEqual(run.fnum("inf"), math.inf)

    def test_quality_row(self):
        q = {"plane_grazing": {"psnr_srgb": 30.0, "psnr_linear": math.inf, "ssim": 0.5, "max_error": 7},
             "plane_grazing:far": {"psnr_srgb": 20.004}}
        self.assertEqual(run.quality_row("x", q), "| x | 30.00 | 20.00 | — | — | inf | 0.5000 | 7 |")
        self.assertEqual(run.ratio(2.0, 4.0), "0.50")
        self.assertEqual(run.ratio(None, 4.0), "—")

    def test_pillow_plot(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "p.png")
            self.assertEqual(run.plot_pillow(["a", "b"], [1.0, None], [2.0, 30.0], "t", path), "pillow")
            self.assertTrue(os.path.getsize(path) > 0)


@unittest.skipIf(truth_numpy is None, "numpy not installed")
class NumpyTruth(unittest.TestCase):
    def test_bilinear_at_texel_centres_and_between(self):
        N = truth_numpy.TEX
        u = (np.array([0.5, 7.5, 8.5, 8.0]) / N)
        v = np.full(4, 0.5 / N)
        # Texel (0, 0) white, (7, 0) white, (8, 0) black; halfway between 7 and 8: 0.5.
        np.testing.assert_allclose(truth_numpy.bilinear(u, v), [1.0, 1.0, 0.0, 0.5])
        # GL_REPEAT: u + 1 is the same.
        np.testing.assert_allclose(truth_numpy.bilinear(u + 1.0, v + 3.0), [1.0, 1.0, 0.0, 0.5])

    def test_sky_is_black_and_ground_is_grey_at_a_distance(self):
        img = truth_numpy.render(64, 36, 4)
        self.assertEqual(float(img[:10].max()), 0.0)  # above the horizon (row 10.7 at 36)
        self.assertTrue(0.3 < float(img[14:20].mean()) < 0.7)


if __name__ == "__main__":
    unittest.main()
