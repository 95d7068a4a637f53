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


class Truths(unittest.TestCase):
    def test_exact_key_follows_the_script_the_size_and_the_nodes(self):
        with tempfile.TemporaryDirectory() as d:
            script = os.path.join(d, "t.py")
            with open(script, "w") as f:
                f.write("a")
            k = run.exact_key(1920, 1080, 3, script)
            self.assertEqual(k, run.exact_key(1920, 1080, 3, script))
            self.assertNotEqual(k, run.exact_key(1920, 1080, 6, script))
            self.assertNotEqual(k, run.exact_key(960, 1080, 3, script))
            with open(script, "w") as f:
                f.write("b")
            self.assertNotEqual(k, run.exact_key(1920, 1080, 3, script))

    def test_refinement_of_each_kind(self):
        self.assertEqual(run.truth_check_spec("exact", 256, 3), (256, 6, "exact truth 3 nodes vs 6 nodes"))
        self.assertEqual(run.truth_check_spec("parvo", 256, None), (1024, None, "parvo truth 256 spp vs 1024 spp"))

    def test_a_cached_exact_truth_is_reused_with_its_time(self):
        with tempfile.TemporaryDirectory() as d:
            key = run.exact_key(64, 36, 5)
            png = os.path.join(d, f"plane_grazing_exact_64x36_k5_{key}.png")
            open(png, "wb").close()
            with open(png[:-4] + ".json", "w") as f:
                f.write('{"seconds": 12.5}')
            tr = run.make_truth("exact", None, d, 64, 36, 2, nodes=5)
            self.assertTrue(tr["cached"])
            self.assertEqual((str(tr["png"]), tr["seconds"], tr["label"]), (png, 12.5, "exact, 5 nodes"))
            self.assertEqual(run.truth_how(tr), "cached; made in 12.5 s")
            self.assertIn("--nodes 5", tr["args"])

    @unittest.skipIf(truth_numpy is None, "numpy not installed")
    def test_make_an_exact_truth_then_reuse_it(self):
        with tempfile.TemporaryDirectory() as d:
            tr = run.make_truth("exact", None, d, 32, 18, 2, nodes=1)
            self.assertFalse(tr["cached"], tr.get("error"))
            self.assertTrue(tr["png"].exists())
            self.assertEqual(sorted(os.listdir(d)), sorted([tr["png"].name, tr["png"].stem + ".json"]))
            again = run.make_truth("exact", None, d, 32, 18, 2, nodes=1)
            self.assertTrue(again["cached"])
            self.assertAlmostEqual(again["seconds"], tr["seconds"])

    def test_the_report_names_the_truth_and_stars_against_its_refinement(self):
        def q(v):
            return {m: {"ok": True, "psnr_srgb": v, "psnr_linear": v} for m in run.MASKS}
        empty = {k: {} for k in ("parvo", "llvmpipe_finish", "llvmpipe_readback", "parvo_min", "llvmpipe_finish_min")}
        R = {"width": 4, "height": 2, "threads": 2, "date": "d", "cpu": "c", "cpu_count": 2, "git": "g",
             "load_before": "0", "load_after": "0", "notes": [], "frames": 1, "rounds": 1, "times": empty,
             "parvo_renders": {}, "phong": {"ok": False, "error": "x"}, "json": "/o/report.json", "plot": None,
             "truth": {"kind": "exact", "label": "exact, 3 nodes", "args": "python3 bench/truth_exact.py --nodes 3",
                       "png": "/c/t.png", "cached": True, "seconds": 80.0, "check": "exact truth 3 nodes vs 6 nodes",
                       "check_args": "python3 bench/truth_exact.py --nodes 6", "check_how": "made in 170.0 s"},
             "quality": {"parvo ewa": q(38.0)},
             "truth_checks": {"exact truth 3 nodes vs 6 nodes": q(40.0)}}
        md = run.make_report(R)
        self.assertIn("against the ground truth (exact, 3 nodes)", md)
        self.assertIn("Ground truth: `python3 bench/truth_exact.py --nodes 3` (cached; made in 80.0 s", md)
        self.assertIn("measured against `python3 bench/truth_exact.py --nodes 6` (made in 170.0 s)", md)
        self.assertIn("| parvo ewa | 38.00* | 38.00* |", md)
        self.assertIn("| exact truth 3 nodes vs 6 nodes | 40.00 | 40.00 |", md)

    def test_the_ceiling_is_the_named_check(self):
        q = {"plane_grazing:far": {"ok": True, "psnr_srgb": 80.0, "psnr_linear": 90.0}}
        other = {"plane_grazing:far": {"ok": True, "psnr_srgb": 33.0, "psnr_linear": 30.0}}
        R = {"truth": {"check": "exact truth 3 nodes vs 6 nodes"},
             "truth_checks": {"parvo truth (256 spp) vs the exact truth": other,
                              "exact truth 3 nodes vs 6 nodes": q}}
        self.assertEqual(run.truth_ceiling(R)[("plane_grazing:far", "psnr_srgb")], 80.0)
        # A report.json of before the exact truth: the "N spp vs 4N spp" row.
        old = {"truth": {"cached": True}, "truth_checks": {"parvo truth 256 spp vs 1024 spp": other}}
        self.assertEqual(run.truth_ceiling(old)[("plane_grazing:far", "psnr_linear")], 30.0)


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
