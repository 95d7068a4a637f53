"""Scene: built in code (primitives, arrays, layers, lights), loaded, edited."""

import numpy as np
import pytest

import parvo
from conftest import SCENES

QUAD = np.array([[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]], float)
QUAD_UV = np.array([[0, 0], [0, 1], [1, 1], [1, 0]], float)
QUAD_IDX = [[0, 1, 2], [0, 2, 3]]

HEADER = """
shading = "phong"
[image]
width = 48
height = 40
[camera]
eye = [0.5, 3, 2]
target = [0, 0, 0]
[[lights]]
type = "point"
position = [1, 4, 2]
"""


def base_scene():
    s = parvo.Scene(48, 40, shading="phong")
    s.set_camera(eye=[0.5, 3, 2], target=[0, 0, 0])
    s.add_point_light([1, 4, 2])
    return s


def test_array_mesh_renders_as_the_same_inline_mesh():
    placement = dict(translate=[0.1, -0.2, 0.3], rotate=[10, 20, 5], scale=[1.5, 1, 0.75])
    s = base_scene()
    s.add_material("m", diffuse=[0.7, 0.5, 0.3], specular=[0.3, 0.3, 0.3], shininess=20)
    s.add_mesh("m", QUAD, QUAD_IDX, uvs=QUAD_UV, **placement)
    text = HEADER + """
[materials.m]
diffuse = [0.7, 0.5, 0.3]
specular = [0.3, 0.3, 0.3]
shininess = 20
[[objects]]
material = "m"
translate = [0.1, -0.2, 0.3]
rotate = [10, 20, 5]
scale = [1.5, 1, 0.75]
mesh = { positions = [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]], uvs = [[0, 0], [0, 1], [1, 1], [1, 0]], indices = [[0, 1, 2], [0, 2, 3]] }
"""
    ours, theirs = parvo.render(s), parvo.render(parvo.Scene.from_toml(text))
    assert ours.max() > 0.1
    np.testing.assert_array_equal(ours, theirs)
    assert s.triangle_count == 2


def test_array_texture_renders_as_the_same_file_texture(tmp_path):
    rng = np.random.default_rng(3)
    a = rng.integers(0, 256, (32, 32, 3), dtype=np.uint8)
    parvo.save_image(a, tmp_path / "t.png")
    s = base_scene()
    s.add_texture("t", parvo.Texture.from_array(a), filter="ewa", wrap="mirror")
    s.add_material("m", layers=[parvo.layer("t", "replace", scale=[2, 3])])
    s.add_plane("m", size=[3, 3])
    text = HEADER + """
[textures.t]
file = "t.png"
filter = "ewa"
wrap = "mirror"
[materials.m]
layers = [{ texture = "t", mode = "replace", scale = [2, 3] }]
[[objects]]
material = "m"
plane = { size = [3, 3] }
"""
    ours = parvo.render(s)
    theirs = parvo.render(parvo.Scene.from_toml(text, base_dir=tmp_path))
    assert ours.std() > 0.01
    np.testing.assert_array_equal(ours, theirs)
    # A Texture object in a layer is added to the scene for you.
    s2 = base_scene()
    s2.add_material("m", layers=[parvo.layer(parvo.Texture.from_array(a), "replace", scale=[2, 3])])
    s2.add_plane("m", size=[3, 3])
    assert s2.resolve().texture_names == ["texture0"]


def test_primitives_procedurals_and_every_light_kind():
    s = base_scene()
    s.add_texture("wood", procedural={"kind": "wood", "seed": 2})
    s.add_texture("grid", pattern={"kind": "grid", "size": 64, "cells": 4})
    s.add_material("a", diffuse=[0.8, 0.8, 0.8], layers=[parvo.layer("wood")])
    s.add_material("b", layers=[parvo.layer("grid", "modulate")])
    s.add_box("a", size=[0.5, 0.5, 0.5], translate=[-0.8, 0.25, 0])
    s.add_sphere("b", radius=0.3, center=[0.6, 0.3, 0], slices=16, stacks=8)
    s.add_cylinder("a", radius=0.2, height=0.5, slices=12, translate=[0, 0.25, -0.8])
    s.add_torus("b", 0.3, 0.08, slices=16, sides=8, translate=[0, 0.1, 0.8])
    s.add_plane("b", size=[4, 4], uv_repeat=[4, 4], name="floor")
    s.add_directional_light([0, 1, 1], s_diff=[0.3, 0.3, 0.3])
    s.add_spot_light([0, 3, 0], [0, -1, 0], cutoff=40, exponent=2)
    r = s.resolve()
    assert r.object_names[-1] == "floor"
    assert r.light_count == 3
    assert sorted(r.material_names) == ["a", "b"]
    assert r.triangle_count > 200
    img = parvo.render(s)
    assert img.shape == (40, 48, 3) and img.max() > 0.2
    # The scene round-trips through its scene-file text.
    np.testing.assert_array_equal(img, parvo.render(parvo.Scene.from_toml(s.to_toml())))


def test_every_texture_mode_name_is_accepted():
    s = base_scene()
    s.add_texture("n", procedural={"kind": "noise"})
    for mode in parvo.TEXTURE_MODES:
        s.add_material(mode, layers=[parvo.layer("n", mode, factor=0.5)])
        s.add_plane(mode, size=[0.5, 0.5])
    assert len(s.resolve().material_names) == len(parvo.TEXTURE_MODES)
    assert {"replace", "modulate", "diffuse", "bump", "normal"} <= set(parvo.TEXTURE_MODES)
    with pytest.raises(ValueError, match="mode `glow`: expected one of replace"):
        parvo.layer("n", "glow")


def test_loaded_scene_can_be_edited():
    path = SCENES / "bench" / "phong_spheres.toml"
    s = parvo.Scene.load(path)
    r = s.resolve()
    assert path in [p if isinstance(p, type(path)) else type(path)(p) for p in r.input_files]
    s.set_image(64, 32)
    s.set_camera(fov_y=30)
    edited = parvo.render(s)
    assert edited.shape == (32, 64, 3)
    assert s.resolve() is s.resolve()  # resolved once until the next change
    assert not np.array_equal(edited, parvo.render(path, width=64, height=32))


def test_scene_errors_are_the_loaders():
    s = base_scene()
    s.add_sphere("nope")
    with pytest.raises(ValueError, match=r"<parvo.Scene>:.*objects\[0\].material: no material named `nope`"):
        s.resolve()
    s = base_scene()
    s.add_material("m", shininess=-1)
    with pytest.raises(ValueError, match="expected a shininess"):
        s.resolve()
    s = base_scene()
    s.add_material("m")
    s.add_sphere("m", radius=float("nan"))
    with pytest.raises(ValueError, match="expected a finite number, found NaN"):
        s.resolve()
    s = base_scene()
    s.add_material("m")
    s.add_sphere("m", slices=100000)
    with pytest.raises(ValueError, match="limit exceeded"):
        s.resolve()
    s = base_scene()
    s.add_light("laser", position=[0, 0, 0])
    with pytest.raises(ValueError, match="unknown variant `laser`"):
        s.resolve()
    s = base_scene()
    s.set_camera(eye=[0, 0, 0], target=[0, 0, 0])
    s.add_material("m")
    with pytest.raises(ValueError, match="camera.up"):
        s.render()
    s = base_scene()
    s.add_material("m", diffuse=object())
    with pytest.raises(TypeError, match="cannot use a value of type object"):
        s.resolve()


def test_mesh_errors():
    with pytest.raises(ValueError, match="triangle 1 uses vertex 7, but there are only 4 vertices"):
        parvo.Mesh(QUAD, [[0, 1, 2], [0, 2, 7]])
    with pytest.raises(ValueError, match="indices: -1 to 2"):
        parvo.Mesh(QUAD, [[0, 1, 2], [0, -1, 2]])
    with pytest.raises(ValueError, match=r"positions: expected shape \(n, 3\)"):
        parvo.Mesh(QUAD[:, :2], QUAD_IDX)
    with pytest.raises(ValueError, match="2 uvs for 4 positions"):
        parvo.Mesh(QUAD, QUAD_IDX, uvs=QUAD_UV[:2])
    with pytest.raises(ValueError, match="NaN or infinite"):
        parvo.Mesh(np.where(QUAD == 1, np.nan, QUAD), QUAD_IDX)
    with pytest.raises(ValueError, match="expected integers"):
        parvo.Mesh(QUAD, np.float64(QUAD_IDX))
    m = parvo.Mesh(QUAD, np.ravel(QUAD_IDX))  # a flat index list
    assert (m.vertex_count, m.triangle_count) == (4, 2)


def test_absurd_documents_are_refused():
    deep = [0.0]
    for _ in range(200):
        deep = [deep]
    s = base_scene()
    s.add_material("m", diffuse=deep)
    with pytest.raises(ValueError, match="nested more than 64 levels"):
        s.resolve()
    s = base_scene()
    s.add_material("m", shininess=2**70)
    with pytest.raises(ValueError, match="integer out of range"):
        s.resolve()
    s = base_scene()
    s.add_material("m", diffuse=np.float32([0.5, 0.25, 1.0]))  # NumPy values are fine
    s.add_sphere("m", radius=np.float64(0.5), slices=np.int64(12), stacks=np.int32(6))
    assert s.resolve().triangle_count == 12 * 6 * 2 - 2 * 12


def test_a_transparent_background_adds_coverage_as_alpha():
    s = base_scene()
    s.set_image(background="transparent")
    s.add_material("m", diffuse=[0.7, 0.5, 0.3])
    s.add_sphere("m", radius=0.5)
    lin = parvo.render(s)
    img = parvo.render(s, srgb8=True)
    assert lin.shape == (40, 48, 4) and img.shape == (40, 48, 4)
    # Nothing covers the corners; the sphere covers the centre.
    assert lin[0, 0, 3] == 0 and img[0, 0].tolist() == [0, 0, 0, 0]
    assert lin[20, 24, 3] == 1 and img[20, 24, 3] == 255
    # The RGB of an opaque render over black is the premultiplied colour.
    s.set_image(background=[0, 0, 0])
    opaque = parvo.render(s)
    assert opaque.shape == (40, 48, 3)
    np.testing.assert_allclose(lin[..., :3], opaque, atol=1e-6)
