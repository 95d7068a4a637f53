#!/usr/bin/env python3
"""Tests of suite.py and quality.py's own logic (no renderer, no GL):

    python3 -m unittest discover -s bench -p 'test_*.py'
"""
import os
import sys
import tempfile
import tomllib
import unittest
from pathlib import Path
from unittest import mock

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import quality  # noqa: E402
import suite  # noqa: E402


class GeneratedScenes(unittest.TestCase):
    def test_sphere_triangles_match_scenes_md(self):
        # SCENES.md: 64 x 32 spheres have 3,968 triangles; five and a floor 19,842.
        self.assertEqual(suite.sphere_triangles(64, 32), 3968)
        self.assertEqual(5 * suite.sphere_triangles(64, 32) + 2, 19842)
        self.assertEqual(suite.sphere_triangles(1024, 512), 1_046_528)

    def test_set_shading_replaces_the_top_level_line_only(self):
        text = 'shading = "phong"\n[a]\nx = 1\n'
        self.assertEqual(suite.set_shading(text, "flat"), 'shading = "flat"\n[a]\nx = 1\n')
        with self.assertRaises(ValueError):
            suite.set_shading("[a]\n", "flat")

    def test_phong_variant_has_n_lights_and_the_mode(self):
        for n in (1, 16):
            doc = tomllib.loads(suite.phong_variant("gouraud", n))
            self.assertEqual(doc["shading"], "gouraud")
            self.assertEqual(len(doc["lights"]), n)
            self.assertEqual(len(doc["objects"]), 6)  # five spheres and the floor
            for light in doc["lights"]:
                x, y, z = light["position"]
                self.assertAlmostEqual(x * x + z * z, 25.0, places=4)
                self.assertEqual(y, 5.0)
            # The texture path is absolute, so the scene works from a temp dir.
            self.assertTrue(Path(doc["textures"]["albedo"]["file"]).is_absolute())
            self.assertTrue(Path(doc["textures"]["albedo"]["file"]).is_file())

    def test_gouraud_textures_a_posteriori(self):
        modes = {lay["mode"] for m in tomllib.loads(suite.phong_variant("gouraud"))["materials"].values()
                 for lay in m["layers"]}
        self.assertEqual(modes, {"modulate"})
        modes = {lay["mode"] for m in tomllib.loads(suite.phong_variant("gouraud-separate"))["materials"].values()
                 for lay in m["layers"]}
        self.assertEqual(modes, {"diffuse"})

    def test_phong_variant_keeps_the_three_lights_without_n(self):
        doc = tomllib.loads(suite.phong_variant("flat"))
        self.assertEqual([light["type"] for light in doc["lights"]], ["point", "directional", "spot"])

    def test_finer_spheres_multiply_every_sphere(self):
        doc = tomllib.loads(suite.finer_spheres(8))
        spheres = [o["sphere"] for o in doc["objects"] if "sphere" in o]
        self.assertEqual(len(spheres), 5)
        self.assertTrue(all((s["slices"], s["stacks"]) == (512, 256) for s in spheres))
        # Counted from the scenes: phong_spheres' 19,842 triangles
        # (SCENES.md), the peer's --subdiv 8 scene's 1,305,602.
        self.assertEqual(suite.scene_triangles(suite.finer_spheres(1)), 19_842)
        self.assertEqual(suite.scene_triangles(suite.finer_spheres(8)), 1_305_602)

    def test_issue18_table_takes_each_row_from_its_part(self):
        ok = lambda ms: {"ok": True, "render_ms": ms}  # noqa: E731
        P = {"matrix": {"rows": [
                {"scene": "plane_grazing", "shading": "—", "filter": "trilinear", "parvo": ok(10.0),
                 "llvmpipe_ms": 20.0},
                {"scene": "plane_grazing", "shading": "—", "filter": "fpa", "parvo": ok(30.0),
                 "llvmpipe_ms": 60.0},
                {"scene": "phong_spheres", "shading": "phong", "filter": "trilinear", "parvo": ok(5.0),
                 "llvmpipe_ms": 4.0}]},
             "finer": {"points": [{"subdiv": 4, "parvo": ok(9.0), "llvmpipe": 3.0},
                                  {"subdiv": 8, "parvo": {"ok": False}, "llvmpipe": 7.0}]}}
        rows = [ln for ln in suite.issue18_table(P) if ln.startswith("| ") and "work" not in ln]
        self.assertEqual(len(rows), 5)
        self.assertIn("| 10.0 | 20.0 | 0.50 |", rows[0])
        self.assertIn("| 30.0 | 20.0 | 1.50 |", rows[1])  # fpa against llvmpipe's trilinear
        self.assertIn("| 5.00 | 4.00 | 1.25 |", rows[2])
        self.assertIn("| — | 7.00 | — |", rows[3])  # 8x: parvo failed
        self.assertIn("| 9.00 | 3.00 | 3.00 |", rows[4])

    def test_sphere_scene(self):
        doc = tomllib.loads(suite.sphere_scene(256, 128, "phong"))
        self.assertEqual(len(doc["objects"]), 1)
        sph = doc["objects"][0]["sphere"]
        self.assertEqual((sph["slices"], sph["stacks"]), (256, 128))
        self.assertIn(doc["objects"][0]["material"], doc["materials"])
        self.assertEqual(len(doc["lights"]), 3)

    def test_plane_texture_scene_keeps_the_check_size(self):
        for n, rep in ((1024, 100.0), (256, 400.0), (8192, 12.5)):
            doc = tomllib.loads(suite.plane_texture_scene(f"/tmp/t{n}.png", n))
            self.assertEqual(doc["objects"][0]["plane"]["uv_repeat"], [rep, rep])
            self.assertEqual(doc["textures"]["checker"]["file"], f"/tmp/t{n}.png")
            # Checks per world unit: n / 8 checks per repeat, rep / 200 repeats per unit.
            self.assertAlmostEqual(n / 8 * rep / 200.0, 64.0)

    def test_checker_png_matches_the_peers_texture(self):
        import numpy as np
        from PIL import Image
        with tempfile.TemporaryDirectory() as d:
            p = Path(d) / "c.png"
            suite.write_checker_png(p, 32)
            a = np.asarray(Image.open(p))
        self.assertEqual(a.shape, (32, 32, 3))
        self.assertEqual(int(a[0, 0, 0]), 255)   # texel (0, 0) white
        self.assertEqual(int(a[0, 8, 0]), 0)     # next check black
        self.assertEqual(int(a[8, 8, 1]), 255)


class Reporting(unittest.TestCase):
    def sample(self):
        p = {"ok": True, "render_ms": 20.0, "setup_ms": 1.0, "raster_ms": 2.0, "shade_ms": 16.0, "other_ms": 1.0}
        rows = [{"scene": "plane_grazing", "shading": "—", "filter": "trilinear", "parvo": p,
                 "peer_mode": "trilinear", "llvmpipe_ms": 10.0}]
        return {"date": "d", "cpu": "c", "cpu_count": 2, "threads": 2, "git": "g", "notes": [],
                "load_before": "1", "command": "x",
                "parts": {"matrix": {"width": 4, "height": 2, "frames": 1, "rounds": 1, "rows": rows},
                          "aniso": {"width": 4, "height": 2, "frames": 1, "trilinear": p,
                                    "points": [{"max_aniso": 4, "parvo": {"fpa": p, "ewa": {"ok": False}}}]}}}

    def test_tables(self):
        md = suite.report(self.sample())
        self.assertIn("| plane_grazing | — | trilinear | 20.0 | 1.00 / 2.00 / 16.0 / 1.00 | trilinear | 10.0 | 2.00 |", md)
        self.assertIn("| 4 | 20.0 | 1.00 | — | — |", md)

    def test_collect_takes_the_median_over_rounds(self):
        rs = [{"k": {"ok": True, "render_ms": v}} for v in (5.0, 1.0, 3.0)]
        self.assertEqual(suite.collect(rs)["k"]["render_ms"], 3.0)
        self.assertFalse(suite.collect([{"k": {"ok": False, "error": "e"}}])["k"]["ok"])

    def test_merge_sweep_rounds_point_by_point(self):
        def run(v, lv):
            return {"points": [{"size": 256, "parvo": {"x": {"ok": True, "render_ms": v, "setup_ms": v / 2}},
                                "llvmpipe": {"y": lv}}], "width": 4}
        m = suite.merge([run(3.0, 1.0), run(1.0, 5.0), run(2.0, 3.0)])
        pt = m["points"][0]
        self.assertEqual(pt["parvo"]["x"]["render_ms"], 2.0)
        self.assertEqual(pt["parvo"]["x"]["setup_ms"], 1.0)
        self.assertEqual(pt["llvmpipe"]["y"], 3.0)
        self.assertEqual((pt["size"], m["width"]), (256, 4))

    def test_plots_are_skipped_without_matplotlib(self):
        with tempfile.TemporaryDirectory() as d, mock.patch.dict(sys.modules, {"matplotlib": None}):
            self.assertEqual(suite.plots(self.sample(), Path(d)), [])
            self.assertEqual(os.listdir(d), [])

    def test_plots_with_matplotlib(self):
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            self.skipTest("matplotlib not installed")
        with tempfile.TemporaryDirectory() as d:
            made = suite.plots(self.sample(), Path(d))
            self.assertEqual(sorted(p.name for p in made), ["perf_aniso.png", "perf_matrix.png"])


class QualityReport(unittest.TestCase):
    def test_the_report_names_the_truth_and_its_accuracy(self):
        def q(v):
            return {m: {"ok": True, "psnr_srgb": v, "psnr_linear": v, "max_error": 0} for m in quality.MASKS}
        Q = {"width": 4, "height": 2, "date": "d", "git": "g", "command": "c", "notes": [], "images": {},
             "truth": "python3 bench/truth_exact.py --width 4 --height 2 --nodes 3", "truth_label": "exact, 3 nodes",
             "truth_how": "made in 1.0 s", "truth_check": "python3 bench/truth_exact.py --nodes 6",
             "truth_check_how": "cached", "quality": {"parvo ewa": q(30.0)},
             "truth_checks": {"exact truth 3 nodes vs 6 nodes": q(float("inf"))}}
        md = quality.report(Q)
        self.assertIn("Truth (exact, 3 nodes): `python3 bench/truth_exact.py --width 4 --height 2 --nodes 3` "
                      "(made in 1.0 s)", md)
        self.assertIn("measured against `python3 bench/truth_exact.py --nodes 6` (cached)", md)
        self.assertIn("| exact truth 3 nodes vs 6 nodes | — | inf | inf | inf | inf | inf |", md)
        self.assertIn("| parvo ewa | — | 30.00 | 30.00 | 30.00 | 30.00 | 30.00 |", md)


class Crops(unittest.TestCase):
    def test_crop_boxes_lie_in_their_bands_at_1080p(self):
        b = quality.crop_boxes(1920, 1080)
        left, top, right, bottom = b["far"]
        # SCENES.md at 1080: far = rows 385..453, mid = 454..647.
        self.assertTrue(385 <= top and bottom - 1 <= 453, b["far"])
        self.assertEqual((left, right), (880, 1040))
        self.assertEqual(b["far"][1:4:2], (387, 451))
        self.assertEqual(b["mid"][1:4:2], (584, 648))    # the last 64 rows of 454..647
        self.assertEqual(b["near"][1:4:2], (648, 712))   # the first 64 rows of 648..1079

    def test_compose_grid_size(self):
        from PIL import Image
        tiles = [(str(k), Image.new("RGB", (10, 5), (k, k, k))) for k in range(4)]
        with tempfile.TemporaryDirectory() as d:
            p = quality.compose(tiles, Path(d) / "s.png", 2, columns=3)
            img = Image.open(p)
            # 3 columns of 20 + 4 padding, 2 rows of (10 + 14 label + 4).
            self.assertEqual(img.size, (3 * 24 + 4, 2 * 28 + 4))
            self.assertEqual(img.mode, "L")
            self.assertEqual(img.getpixel((4 + 24 + 1, 4 + 14 + 1)), 1)  # tile 1's grey


if __name__ == "__main__":
    unittest.main()
