"""Pickling and deepcopy of the public classes; a pickled scene renders
byte-identical (also in another process)."""

import copy
import multiprocessing
import pickle

import numpy as np
import pytest

import parvo
from conftest import REPO, SCENES


def roundtrips(obj):
    return [pickle.loads(pickle.dumps(obj)), copy.deepcopy(obj), copy.copy(obj)]


def test_textures_pickle_with_their_pyramid():
    rng = np.random.default_rng(3)
    a = rng.integers(0, 256, (13, 21, 4), dtype=np.uint8)
    for t in (
        parvo.Texture.from_array(a),
        parvo.Texture.from_array(a, "linear", kernel="kaiser", wrap_u="clamp", alpha_coverage=0.5),
        parvo.Texture.from_array(rng.random((9, 7), dtype=np.float32), kernel="lanczos"),
        parvo.Texture.open(REPO / "examples" / "images" / "bricks_512.png"),
    ):
        for c in roundtrips(t):
            assert isinstance(c, parvo.Texture) and c.shape == t.shape
            assert c.color_space == t.color_space and c.dtype == t.dtype
            for x, y in zip(c.levels(), t.levels()):
                np.testing.assert_array_equal(x, y)
            u = np.linspace(0, 1, 50, dtype=np.float32)
            np.testing.assert_array_equal(
                c.sample(u, u, 0.3, 0, 0, 0.1, filter="ewa"), t.sample(u, u, 0.3, 0, 0, 0.1, filter="ewa")
            )


def test_meshes_pickle():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    for m in (parvo.Mesh(p, [0, 1, 2]), parvo.Mesh(p, [0, 1, 2], normals=[[0, 0, 1]] * 3, uvs=p[:, :2])):
        for c in roundtrips(m):
            assert isinstance(c, parvo.Mesh)
            assert (c.vertex_count, c.triangle_count) == (3, 1)


def scene_in_code():
    rng = np.random.default_rng(5)
    s = parvo.Scene(48, 32, spp=2, background=[0.1, 0.1, 0.2])
    s.set_camera(eye=[0, 2, 4], target=[0, 0.3, 0])
    s.add_texture("photo", rng.integers(0, 256, (16, 16, 3), dtype=np.uint8), filter="ewa")
    s.add_texture("wood", procedural={"kind": "wood", "seed": 2})
    s.add_material("m", diffuse=[1, 1, 1], layers=[parvo.layer("photo"), parvo.layer("wood", "modulate")])
    s.add_plane("m", size=[4, 4])
    s.add_mesh("m", [[-1, 0.1, 0], [1, 0.1, 0], [0, 1.5, 0]], [0, 1, 2], uvs=[[0, 0], [1, 0], [0.5, 1]])
    s.add_point_light([1, 3, 2])
    return s


def test_scenes_pickle_and_render_byte_identical():
    for s in (scene_in_code(), parvo.Scene.load(SCENES / "bench" / "phong_spheres.toml")):
        want = s.render(width=48, height=32, srgb8=True)
        for c in roundtrips(s):
            assert c.to_toml() == s.to_toml()
            np.testing.assert_array_equal(c.render(width=48, height=32, srgb8=True), want)
        assert s.resolve() is s.resolve()  # the original keeps its resolved scene


def _render_pickled(blob):
    return parvo.render(pickle.loads(blob), srgb8=True)


def test_a_pickled_scene_renders_the_same_in_another_process():
    s = scene_in_code()
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        theirs = pool.apply(_render_pickled, (pickle.dumps(s),))
    np.testing.assert_array_equal(theirs, parvo.render(s, srgb8=True))


def test_images_pickle_and_resolved_scenes_say_what_to_pickle():
    img = parvo.Image(np.zeros((2, 3, 3), np.float32))
    for c in roundtrips(img):
        np.testing.assert_array_equal(np.asarray(c), np.asarray(img))
    with pytest.raises(TypeError, match="pickle the parvo.Scene"):
        pickle.dumps(scene_in_code().resolve())


def test_a_copied_scene_is_edited_on_its_own():
    s = scene_in_code()
    before = s.render(srgb8=True)
    for c in (copy.copy(s), copy.deepcopy(s)):
        c.add_sphere("m", radius=0.3, center=[0, 0.5, 1])
        assert c.triangle_count > s.triangle_count
    np.testing.assert_array_equal(s.render(srgb8=True), before)
    assert "sphere" not in s.to_toml()
